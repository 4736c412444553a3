"""What the API shows of a session's belief (server/teaching/views.py)."""

from __future__ import annotations

import pytest

from tests.server.conftest import answer, new_session


def test_the_belief_shows_the_learners_mass_on_no_task_as_unknown(client, word):
    s = new_session(client, seed=6)
    for b in ("correct", "wrong", "correct"):
        s = answer(client, s, button=b, audio=word).json()
    service = client.app.state.service
    learner = service.learners.get(service.store.get(s["id"]))
    assert 0.0 <= s["belief"]["unknown"] <= 1.0
    assert s["belief"]["unknown"] == pytest.approx(learner.unknown_probability(), abs=1e-12)
