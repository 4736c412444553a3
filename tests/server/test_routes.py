"""Every route of the API, as a client uses it (server/http/routes.py, server/http/app.py)."""

from __future__ import annotations

import io
import zipfile

from tests.server.conftest import answer, assert_same_belief, new_session, snapshot


def test_config_names_frames_actions_limits_and_no_scene_port(client):
    config = client.get("/api/config").json()
    assert config["frames"] == {"feedback": ["correct", "wrong"],
                                "guidance": ["left", "right", "grasp", "release"]}
    assert config["actions"] == ["left", "right", "grasp", "release"]
    assert config["limits"]["max_upload_bytes"] == 5 * 2**20
    assert config["limits"]["max_audio_seconds"] == 10.0
    assert config["viser_port"] is None
    assert config["version"]


def test_openapi_page_documents_the_api(client):
    assert client.get("/docs").status_code == 200
    paths = client.get("/openapi.json").json()["paths"]
    for path in ("/api/sessions", "/api/sessions/{session_id}",
                 "/api/sessions/{session_id}/instructions", "/api/sessions/{session_id}/steps",
                 "/api/sessions/{session_id}/steps/{n}/audio", "/api/sessions/{session_id}/goal",
                 "/api/sessions/{session_id}/export", "/api/sessions/import", "/api/config"):
        assert path in paths


def test_creating_a_session_performs_the_first_action(client):
    s = new_session(client, frame="guidance", modality="words", secret_goal=42, name="  Mine ")
    assert s["name"] == "Mine"
    assert s["frame"] == "guidance" and s["modality"] == "words"
    assert s["step"] == 0
    assert s["action"] in ("left", "right", "grasp", "release")
    for key in ("previous_state", "state"):
        state = s[key]
        assert set(state) == {"index", "arm", "held", "stacks"}
        assert 0 <= state["arm"] <= 3 and len(state["stacks"]) == 4
    assert len(s["belief"]["top"]) == 5
    # before any answer every task is equally likely; the rest is "I can't tell yet"
    uniform = (1 - s["belief"]["unknown"]) / 624
    assert abs(s["belief"]["confidence"] - uniform) < 1e-9
    assert s["secret_goal"]["index"] == 42 and abs(s["secret_p"] - uniform) < 1e-9
    assert s["buttons"] == [] and s["words"] is True
    assert s["reused_from"] is None and s["belief_history"] == []


def test_a_secret_goal_can_be_given_as_a_state(client):
    goal = {"arm": 1, "held": None, "stacks": [["red", "green"], ["blue"], [], []]}
    s = new_session(client, secret_goal=goal)
    assert {k: s["secret_goal"][k] for k in goal} == goal


def test_same_seed_same_start_and_first_action(client):
    a, b = new_session(client, seed=11), new_session(client, seed=11)
    assert (a["previous_state"], a["action"]) == (b["previous_state"], b["action"])
    assert a["id"] != b["id"]


def test_list_get_rename_delete(client):
    a, b = new_session(client), new_session(client, frame="guidance")
    listed = client.get("/api/sessions").json()
    assert [s["id"] for s in listed] == [a["id"], b["id"]]
    assert listed[0]["confidence"] is None
    assert client.get(f"/api/sessions/{a['id']}").json()["id"] == a["id"]
    renamed = client.patch(f"/api/sessions/{a['id']}", json={"name": "Tower"})
    assert renamed.status_code == 200 and renamed.json()["name"] == "Tower"
    assert client.delete(f"/api/sessions/{a['id']}").status_code == 204
    assert client.get(f"/api/sessions/{a['id']}").status_code == 404
    assert [s["id"] for s in client.get("/api/sessions").json()] == [b["id"]]


def test_an_answer_moves_the_robot_on_and_updates_the_belief(client, word):
    s = new_session(client, secret_goal=7)
    r = answer(client, s, audio=word, button="correct")
    assert r.status_code == 200, r.text
    t = r.json()
    assert t["step"] == 1
    assert t["previous_state"] == s["state"]  # the robot acts from where it was
    assert len(t["belief_history"]) == 1 and t["belief_history"][0]["step"] == 1
    assert t["belief_history"][0]["confidence"] == t["belief"]["confidence"]
    listed = client.get("/api/sessions").json()[0]
    assert listed["step"] == 1 and listed["confidence"] == t["belief"]["confidence"]


def test_steps_give_history_with_meanings_and_audio(client, word):
    s = new_session(client)
    s1 = answer(client, s, audio=word).json()
    answer(client, s1, button="wrong")
    steps = client.get(f"/api/sessions/{s['id']}/steps").json()
    assert [st["n"] for st in steps] == [0, 1]
    first, second = steps
    assert first["action"] == s["action"] and first["state"] == s["state"]
    assert first["has_audio"] and first["button"] is None
    assert second["button"] == "wrong" and not second["has_audio"] and second["audio_url"] is None
    for st in steps:
        assert st["meaning"] in ("correct", "wrong")
        assert set(st["meaning_p"]) == {"correct", "wrong"}
        assert abs(sum(st["meaning_p"].values()) - 1) < 1e-6
    audio = client.get(first["audio_url"])
    assert audio.status_code == 200 and audio.content == word
    assert audio.headers["content-type"] == "audio/flac"
    assert client.get(f"/api/sessions/{s['id']}/steps/1/audio").status_code == 404
    assert client.get(f"/api/sessions/{s['id']}/steps/9/audio").status_code == 404


def test_show_me_goes_to_the_most_likely_goal(client):
    s = new_session(client, modality="buttons")
    for _ in range(3):
        s = answer(client, s, button="correct").json()
    r = client.post(f"/api/sessions/{s['id']}/goal")
    assert r.status_code == 200, r.text
    shown = r.json()["shown"]
    best = r.json()["belief"]["top"][0]["goal"]
    assert shown["start"] == s["state"] and shown["goal"] == best
    assert r.json()["previous_state"] == best  # the next action starts from the goal
    assert r.json()["step"] == s["step"]  # nothing was answered
    again = client.get(f"/api/sessions/{s['id']}").json()
    assert again["action"] == r.json()["action"] and again["state"] == r.json()["state"]
    # the step after a show is answered as usual
    assert answer(client, again, button="correct").status_code == 200


def test_export_then_import_gives_the_same_session_under_a_new_id(client, word):
    s = new_session(client, secret_goal=9, name="Exported")
    s = answer(client, s, audio=word).json()
    s = answer(client, s, button="correct", audio=word).json()
    r = client.get(f"/api/sessions/{s['id']}/export")
    assert r.status_code == 200 and r.headers["content-type"] == "application/zip"
    assert "attachment" in r.headers["content-disposition"]
    with zipfile.ZipFile(io.BytesIO(r.content)) as zf:
        assert "manifest.json" in zf.namelist()
        assert zf.read("audio/00000.flac") == word
    imported = client.post("/api/sessions/import",
                           files={"archive": ("s.zip", r.content, "application/zip")})
    assert imported.status_code == 201, imported.text
    t = imported.json()
    assert t["id"] != s["id"] and t["name"] == "Exported"
    original, steps = snapshot(client, s["id"])
    copy, copy_steps = snapshot(client, t["id"])
    for key in ("step", "previous_state", "action", "state", "belief", "secret_p",
                "belief_history", "frame", "modality", "seed"):
        assert copy[key] == original[key], key
    strip = lambda rows: [{k: v for k, v in st.items() if k != "audio_url"} for st in rows]
    assert strip(copy_steps) == strip(steps)
    assert client.get(f"/api/sessions/{t['id']}/steps/0/audio").content == word


def test_the_page_is_served_at_the_root_after_the_api(client):
    import pathlib

    from parlance import webui

    index = pathlib.Path(webui.__file__).parent / "index.html"
    r = client.get("/")
    if index.exists():
        assert r.status_code == 200 and "html" in r.headers["content-type"]
    else:
        assert r.status_code == 404
    assert client.get("/api/config").status_code == 200  # not shadowed by the static mount


def test_a_session_reusing_words_exports_and_imports_with_its_frozen_model(client, database):
    good = database.recordings("good")[1].read_bytes()
    bad = database.recordings("bad")[1].read_bytes()
    first = new_session(client, modality="words", seed=2)
    for audio in (good, bad, good):
        first = answer(client, first, audio=audio).json()
    second = new_session(client, modality="both", seed=3, reuse_from=first["id"])
    second = answer(client, second, audio=bad).json()
    data = client.get(f"/api/sessions/{second['id']}/export").content
    client.delete(f"/api/sessions/{first['id']}")
    copy = client.post("/api/sessions/import",
                       files={"archive": ("s.zip", data, "application/zip")}).json()
    assert copy["reused_from"] == first["id"]
    assert copy["belief"] == second["belief"]
    client.app.state.service.learners.forget(copy["id"])  # replay from the store, model included
    assert_same_belief(client.get(f"/api/sessions/{copy['id']}").json()["belief"], second["belief"])
