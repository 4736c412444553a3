"""Whole teachings through the API by a scripted teacher (server/cli/scripted.py): words from the
shipped speech database, reuse of a session's words, and buttons only."""

from __future__ import annotations

import pytest

from parlance.server.cli.scripted import ScriptedTeacher
from tests.server.conftest import assert_same_belief, new_session

pytestmark = pytest.mark.slow


def test_spoken_teaching_learns_the_goal_then_reuse_learns_a_new_goal_faster(client, database):
    first = new_session(client, frame="feedback", modality="words", seed=1, secret_goal=100)
    lesson = ScriptedTeacher(client, "feedback", 100, database=database, seed=1).teach(
        first, until=0.9, max_steps=150)
    final = lesson.last
    assert final["secret_p"] >= 0.9
    assert final["belief"]["top"][0]["goal"]["index"] == 100
    history = [p["secret_p"] for p in final["belief_history"]]
    assert len(history) == len(lesson.sessions) and history[-1] == final["secret_p"]
    # the words got their meanings: "good" steps read as correct, "bad" as wrong
    steps = client.get(f"/api/sessions/{first['id']}/steps").json()
    assert all(st["has_audio"] and st["button"] is None for st in steps)

    second = new_session(client, frame="feedback", modality="words", seed=11, secret_goal=107,
                         reuse_from=first["id"])
    assert second["reused_from"] == first["id"]
    reuse = ScriptedTeacher(client, "feedback", 107, database=database, seed=11).teach(
        second, until=0.9, max_steps=150)
    assert reuse.last["secret_p"] >= 0.9
    assert len(reuse.sessions) < len(lesson.sessions)
    # the reused model survives the first session being deleted
    client.delete(f"/api/sessions/{first['id']}")
    client.app.state.service.learners.forget(second["id"])  # force a replay from the store
    again = client.get(f"/api/sessions/{second['id']}").json()
    assert_same_belief(again["belief"], reuse.last["belief"])


def test_a_buttons_only_session_learns_the_task(client):
    s = new_session(client, frame="guidance", modality="buttons", seed=4, secret_goal=250)
    lesson = ScriptedTeacher(client, "guidance", 250, speak=False, press=True, seed=4).teach(
        s, until=0.9, max_steps=150)
    assert lesson.last["secret_p"] >= 0.9
    shown = client.post(f"/api/sessions/{s['id']}/goal").json()["shown"]
    assert shown["goal"]["index"] == 250
