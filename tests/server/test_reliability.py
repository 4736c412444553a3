"""The teacher's reliability in the API: the belief says how often the answers agree with each
other, the history flags the answers the robot believes were mistakes, and a known button
pressed alone is shown as known (server/teaching/host.py, views.py)."""

from __future__ import annotations

import pytest

from parlance.learner.planning import optimal_actions
from parlance.learner.world import ACTIONS, default_world
from tests.server.conftest import answer, new_session

GOAL = 100
OPTIMAL = optimal_actions(default_world())


def truthful(session: dict) -> str:
    a = ACTIONS.index(session["action"])
    return "correct" if OPTIMAL[GOAL, session["previous_state"]["index"], a] else "wrong"


def teach_until_confident(client, session: dict, most: int = 150) -> dict:
    """Truthful presses until the robot believes GOAL above 0.99 (so that one wrong press,
    9 times likelier under another task, leaves it above 0.9)."""
    for _ in range(most):
        r = answer(client, session, button=truthful(session))
        assert r.status_code == 200, r.text
        session = r.json()
        if session["belief"]["top"][0]["goal"]["index"] == GOAL and session["belief"]["confidence"] > 0.99:
            return session
    pytest.fail(f"the robot was not sure of goal {GOAL} after {most} truthful presses")


@pytest.fixture
def taught(client):
    """A buttons-only session taught until confident, then one press wrong on purpose."""
    session = teach_until_confident(client, new_session(client, modality="buttons", seed=5))
    wrong = {"correct": "wrong", "wrong": "correct"}[truthful(session)]
    r = answer(client, session, button=wrong)
    assert r.status_code == 200, r.text
    return r.json()


def test_the_history_flags_the_press_the_teacher_got_wrong_on_purpose(client, taught):
    steps = client.get(f"/api/sessions/{taught['id']}/steps").json()
    mistake = steps[-1]
    assert mistake["flagged"] and mistake["mistake"] > 0.9
    assert not any(s["flagged"] for s in steps[:-1])   # the truthful presses before it
    # a button pressed alone is known: its own meaning, not the robot's guess of it
    assert all(s["known"] and s["meaning"] == s["button"] for s in steps)


def test_the_belief_says_how_often_the_answers_agree_with_each_other(client, taught):
    r = taught["belief"]["reliability"]
    n = taught["step"]
    assert r["shown"] and r["buttons"] == n and r["words"] == 0
    # one press in n contradicts the task, under a Beta(1, 9) prior: (1 + 1) / (10 + n) is the
    # believed error if the robot is sure of the task; it is near that
    assert 1 - r["agreement"] == pytest.approx(2 / (10 + n), abs=0.02)
    assert r == client.get(f"/api/sessions/{taught['id']}").json()["belief"]["reliability"]


def test_undoing_the_flagged_answer_removes_the_flag_and_restores_the_reliability(client, taught):
    before = client.get(f"/api/sessions/{taught['id']}/steps").json()
    r = client.post(f"/api/sessions/{taught['id']}/undo", json={"step": taught["step"]})
    assert r.status_code == 200, r.text
    after = r.json()
    steps = client.get(f"/api/sessions/{taught['id']}/steps").json()
    assert len(steps) == len(before) - 1 and not any(s["flagged"] for s in steps)
    assert after["belief"]["reliability"]["agreement"] > taught["belief"]["reliability"]["agreement"]


def test_before_ten_answers_the_reliability_is_not_shown_and_nothing_is_flagged(client, word):
    session = new_session(client, modality="both", seed=7)
    assert session["belief"]["reliability"]["shown"] is False
    for b in ("correct", "wrong", "wrong", "correct"):
        session = answer(client, session, audio=word, button=b).json()
    r = session["belief"]["reliability"]
    assert r["shown"] is False and r["words"] == 4 and r["buttons"] == 0
    steps = client.get(f"/api/sessions/{session['id']}/steps").json()
    assert not any(s["flagged"] or s["known"] for s in steps)  # a word with a button is not "known"
    assert all(0.0 <= s["mistake"] <= 1.0 for s in steps)
