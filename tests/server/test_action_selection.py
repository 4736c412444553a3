"""The robot's action selection chosen per session (server/teaching/service.py, sessions/store.py)."""

from __future__ import annotations

import sqlite3

from fastapi.testclient import TestClient

from parlance.learner.selection import STRATEGIES
from parlance.server.http.app import create_app
from parlance.server.settings import DEFAULT_ACTION_SELECTION, Settings
from tests.server.conftest import answer, new_session
from tests.server.conftest import BASE_URL, signed_in


def test_config_lists_the_action_selections_and_the_default(client):
    config = client.get("/api/config").json()
    assert config["action_selections"] == list(STRATEGIES)
    assert config["default_action_selection"] == DEFAULT_ACTION_SELECTION in STRATEGIES


def test_a_session_keeps_the_action_selection_it_was_created_with(client):
    s = new_session(client, action_selection="random")
    assert s["action_selection"] == "random"
    assert client.get(f"/api/sessions/{s['id']}").json()["action_selection"] == "random"
    assert new_session(client)["action_selection"] == DEFAULT_ACTION_SELECTION


def test_the_action_selection_decides_the_robots_actions(client):
    """Greedy never takes the random ε branch; with one seed and many steps it differs from random."""
    actions = {}
    for name in ("greedy", "random"):
        s = new_session(client, seed=9, action_selection=name)
        seen = []
        for _ in range(12):
            s = answer(client, s, button="wrong").json()
            seen.append((s["action"], s["state"]["index"]))
        actions[name] = seen
    assert actions["greedy"] != actions["random"]


def test_an_unknown_action_selection_is_422_naming_the_choices(client):
    r = client.post("/api/sessions", json={"frame": "feedback", "modality": "both",
                                           "action_selection": "clever"})
    assert r.status_code == 422
    assert "clever" in r.json()["detail"] and "egreedy" in r.json()["detail"]
    assert client.get("/api/sessions").json() == []


def test_a_session_stored_without_an_action_selection_replays_and_goes_on_as_egreedy(tmp_path, word):
    """Sessions stored before the choice existed have none: they were taught with ε-greedy and
    must replay, and go on, exactly as before (as a twin taught with "egreedy" named)."""
    settings = Settings(data_dir=tmp_path / "data", warm_up=False)
    buttons = ("correct", "wrong", "wrong", "correct")
    with signed_in(TestClient(create_app(settings), base_url=BASE_URL)) as client:
        old = new_session(client, seed=13)
        twin = new_session(client, seed=13, action_selection="egreedy")
        for b in buttons:
            old = answer(client, old, button=b, audio=word).json()
            twin = answer(client, twin, button=b, audio=word).json()
    conn = sqlite3.connect(tmp_path / "data" / "parlance.sqlite3")
    conn.execute("UPDATE sessions SET action_selection = NULL WHERE id = ?", (old["id"],))
    conn.commit()
    conn.close()
    with signed_in(TestClient(create_app(settings), base_url=BASE_URL)) as client:  # a new process: the learners are replayed
        assert client.get(f"/api/sessions/{old['id']}").json() == old
        for b in ("wrong", "wrong", "correct", "wrong", "correct", "correct"):
            old = answer(client, old, button=b, audio=word).json()
            twin = answer(client, twin, button=b, audio=word).json()
            assert (old["action"], old["state"], old["belief"]) == (
                twin["action"], twin["state"], twin["belief"])
        assert old["action_selection"] == "egreedy"


def test_an_exported_session_imports_with_its_action_selection(client):
    s = new_session(client, seed=5, action_selection="greedy")
    s = answer(client, s, button="wrong").json()
    data = client.get(f"/api/sessions/{s['id']}/export").content
    r = client.post("/api/sessions/import", files={"archive": ("s.zip", data, "application/zip")})
    assert r.status_code == 201, r.text
    copy = r.json()
    assert copy["action_selection"] == "greedy" and copy["belief"] == s["belief"]
    assert answer(client, copy, button="correct").json()["action"] == \
        answer(client, s, button="correct").json()["action"]
