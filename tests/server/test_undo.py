"""Withdrawing the latest answer: POST /api/sessions/{id}/undo (server/teaching/service.py)."""

from __future__ import annotations

import pytest

from tests.server.conftest import answer, new_session

BUTTONS = ("correct", "wrong", "wrong", "correct", "correct", "wrong")


def teach(client, session, buttons, audio):
    for b in buttons:
        r = answer(client, session, button=b, audio=audio)
        assert r.status_code == 200, r.text
        session = r.json()
    return session


def assert_beliefs_equal(a: dict, b: dict) -> None:
    assert [g["goal"] for g in a["top"]] == [g["goal"] for g in b["top"]]
    assert [g["p"] for g in a["top"]] == pytest.approx([g["p"] for g in b["top"]], abs=1e-9)
    assert a["confidence"] == pytest.approx(b["confidence"], abs=1e-9)
    assert a["unknown"] == pytest.approx(b["unknown"], abs=1e-9)


def test_after_undo_the_belief_and_the_pending_move_are_those_of_a_session_never_given_the_answer(
        client, word):
    undone = teach(client, new_session(client, seed=21), BUTTONS, word)
    never = teach(client, new_session(client, seed=21), BUTTONS[:-1], word)
    r = client.post(f"/api/sessions/{undone['id']}/undo", json={"step": undone["step"]})
    assert r.status_code == 200, r.text
    after = r.json()
    assert after["step"] == never["step"] == len(BUTTONS) - 1
    assert_beliefs_equal(after["belief"], never["belief"])
    for key in ("previous_state", "action", "state", "belief_history", "secret_p"):
        assert after[key] == never[key], key
    assert after == client.get(f"/api/sessions/{undone['id']}").json()
    # the withdrawn step and its recording are gone
    steps = client.get(f"/api/sessions/{undone['id']}/steps").json()
    assert [s["n"] for s in steps] == list(range(len(BUTTONS) - 1))
    assert client.get(f"/api/sessions/{undone['id']}/steps/{len(BUTTONS) - 1}/audio").status_code == 404
    # teaching goes on from there exactly as in the other session
    a = answer(client, after, button="correct", audio=word).json()
    b = answer(client, never, button="correct", audio=word).json()
    assert_beliefs_equal(a["belief"], b["belief"])
    assert (a["step"], a["action"], a["state"]) == (b["step"], b["action"], b["state"])


def test_undo_twice_goes_back_two_answers(client, word):
    s = teach(client, new_session(client, seed=2), BUTTONS[:3], word)
    once = client.post(f"/api/sessions/{s['id']}/undo", json={"step": 3}).json()
    twice = client.post(f"/api/sessions/{s['id']}/undo", json={"step": 2}).json()
    never = teach(client, new_session(client, seed=2), BUTTONS[:1], word)
    assert once["step"] == 2 and twice["step"] == 1
    assert_beliefs_equal(twice["belief"], never["belief"])


def test_undo_of_a_step_that_is_not_the_current_one_is_409_and_changes_nothing(client, word):
    s = teach(client, new_session(client, seed=4), BUTTONS[:2], word)
    before = client.get(f"/api/sessions/{s['id']}").json()
    for stale in (1, 3):
        r = client.post(f"/api/sessions/{s['id']}/undo", json={"step": stale})
        assert r.status_code == 409 and "step" in r.json()["detail"]
    assert client.get(f"/api/sessions/{s['id']}").json() == before


def test_undo_at_step_0_is_422_nothing_to_undo(client):
    s = new_session(client, seed=4)
    r = client.post(f"/api/sessions/{s['id']}/undo", json={"step": 0})
    assert r.status_code == 422 and "nothing to undo" in r.json()["detail"]
    assert client.get(f"/api/sessions/{s['id']}").json() == s


def test_undo_of_an_unknown_session_is_404_and_a_malformed_body_422(client):
    assert client.post("/api/sessions/nope/undo", json={"step": 1}).status_code == 404
    s = new_session(client, seed=4)
    for body in ({}, {"step": -1}, {"step": "two"}, {"step": 1, "extra": 1}):
        r = client.post(f"/api/sessions/{s['id']}/undo", json=body)
        assert r.status_code == 422, body
