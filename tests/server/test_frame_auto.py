"""Sessions whose frame the robot works out with the task (frame "auto", issue 24) through the
API: created open, answered with words or any frame's buttons, undone, rebuilt from the stored
steps, exported and imported, their words reused in the frame they settled on; and another
teacher is refused all of it (server/teaching/service.py, views.py, host.py, imports.py). One
lesson that the frame known learns and the frame inferred gets confidently wrong is pinned
(strict xfail)."""

from __future__ import annotations

import pytest

from parlance.server.cli.scripted import ScriptedTeacher
from tests.server.conftest import account_client, answer, new_session, snapshot

GUIDANCE = ("left", "right", "grasp", "release")
GOAL = 250


def teach(client, session, database, steps, *, seed, press=False, speak=True):
    """``steps`` answers of a guidance teacher of GOAL (words of the shipped database)."""
    teacher = ScriptedTeacher(client, "guidance", GOAL, database=database if speak else None,
                              speak=speak, press=press, seed=seed)
    return teacher.teach(session, until=None, max_steps=steps).last


def test_an_auto_session_starts_open_takes_every_frames_buttons_and_is_listed_as_auto(client):
    s = new_session(client, frame="auto", modality="both")
    assert s["frame"] == "auto"
    assert s["buttons"] == ["correct", "wrong", *GUIDANCE]
    assert s["belief"]["frames"] == pytest.approx({"feedback": 0.5, "guidance": 0.5})
    assert s["belief"]["settled_frame"] is None
    assert [x["frame"] for x in client.get("/api/sessions").json() if x["id"] == s["id"]] == ["auto"]
    known = new_session(client, frame="guidance")
    assert known["belief"]["settled_frame"] == "guidance"
    assert known["belief"]["frames"] == {"guidance": 1.0} and known["buttons"] == list(GUIDANCE)


def test_two_guidance_buttons_settle_the_frame_and_a_button_of_no_frame_changes_nothing(client):
    s = new_session(client, frame="auto", modality="buttons", seed=5)
    before = snapshot(client, s["id"])
    r = answer(client, s, button="up")
    assert r.status_code == 422 and "'up' is not a known button" in r.json()["detail"]
    assert snapshot(client, s["id"]) == before
    s = answer(client, s, button="left").json()
    assert 0.9 < s["belief"]["frames"]["guidance"] < 0.99  # one press tells the frame (Eq. 6)
    assert s["belief"]["settled_frame"] is None
    s = answer(client, s, button="grasp").json()
    assert s["belief"]["frames"]["guidance"] > 0.99 and s["belief"]["settled_frame"] == "guidance"
    steps = client.get(f"/api/sessions/{s['id']}/steps").json()
    assert [set(st["meaning_p"]) for st in steps] == [set(GUIDANCE)] * 2  # read in guidance
    assert [st["meaning"] for st in steps] == ["left", "grasp"]


def test_a_rebuilt_auto_learner_has_exactly_the_live_belief_and_teaches_on_the_same(
        client, database):
    rebuilt, live = (teach(client, new_session(client, frame="auto", modality="words", seed=2),
                           database, 10, seed=2) for _ in range(2))
    assert rebuilt["belief"] == live["belief"]  # twins: the same seeds, the same words
    client.app.state.service.learners.forget(rebuilt["id"])  # replayed from the stored steps
    again = client.get(f"/api/sessions/{rebuilt['id']}").json()
    assert again == rebuilt  # bit for bit: q, unknown, q(frame), the settled frame, the move
    a, b = teach(client, again, database, 1, seed=9), teach(client, live, database, 1, seed=9)
    assert a["belief"] == b["belief"]
    assert (a["step"], a["action"], a["state"]) == (b["step"], b["action"], b["state"])


def test_undo_in_an_auto_session_gives_the_belief_of_a_session_never_given_the_answer(
        client, database):
    undone = teach(client, new_session(client, frame="auto", modality="both", seed=4), database,
                   6, seed=4, press=True)
    never = teach(client, new_session(client, frame="auto", modality="both", seed=4), database,
                  5, seed=4, press=True)
    r = client.post(f"/api/sessions/{undone['id']}/undo", json={"step": undone["step"]})
    assert r.status_code == 200, r.text
    after = r.json()
    assert after["belief"] == never["belief"] and after["belief"]["settled_frame"] == "guidance"
    for key in ("step", "previous_state", "action", "state", "belief_history"):
        assert after[key] == never[key], key


def test_an_auto_session_exports_and_imports_as_auto_with_the_same_belief(client, database):
    s = teach(client, new_session(client, frame="auto", modality="both", seed=6), database, 4,
              seed=6, press=True)
    data = client.get(f"/api/sessions/{s['id']}/export").content
    r = client.post("/api/sessions/import", files={"archive": ("s.zip", data, "application/zip")})
    assert r.status_code == 201, r.text
    copy = r.json()
    assert copy["frame"] == "auto" and copy["buttons"] == s["buttons"]
    assert copy["belief"] == s["belief"]


def test_an_auto_sessions_words_are_reused_once_its_frame_is_settled_in_that_frame(
        client, database):
    source = teach(client, new_session(client, frame="auto", modality="both", seed=3), database,
                   3, seed=3)  # three words: the frame is still open
    assert source["belief"]["settled_frame"] is None
    count = len(client.get("/api/sessions").json())
    reuse = {"frame": "auto", "modality": "words", "seed": 1, "reuse_from": source["id"]}
    r = client.post("/api/sessions", json=reuse)
    assert r.status_code == 422
    assert "not yet worked out how you teach" in r.json()["detail"], r.json()["detail"]
    assert len(client.get("/api/sessions").json()) == count  # nothing was made

    source = teach(client, source, database, 2, seed=3, press=True)  # buttons tell the frame
    assert source["belief"]["settled_frame"] == "guidance"
    r = client.post("/api/sessions", json={**reuse, "frame": "feedback"})
    assert r.status_code == 422 and "taught in the guidance frame" in r.json()["detail"]
    r = client.post("/api/sessions", json=reuse)
    assert r.status_code == 201, r.text
    new = r.json()
    assert new["frame"] == "guidance" and new["reused_from"] == source["id"]  # the words' frame
    assert new["belief"]["settled_frame"] == "guidance" and new["buttons"] == []
    store = client.app.state.service.store
    assert store.model(store.get(new["id"]).reused_model_id)["frame"] == "guidance"
    r = client.post("/api/sessions", json={**reuse, "frame": "guidance", "modality": "both"})
    assert r.status_code == 201 and r.json()["buttons"] == list(GUIDANCE)


def test_another_teacher_can_neither_read_answer_undo_export_nor_reuse_an_auto_session(
        client, database):
    s = teach(client, new_session(client, frame="auto", modality="both", seed=8), database, 2,
              seed=8, press=True)
    before = snapshot(client, s["id"])
    bob = account_client(client.app, "bob")
    path = f"/api/sessions/{s['id']}"
    refused = [bob.get(path), bob.get(f"{path}/steps"), bob.get(f"{path}/export"),
               bob.get(f"{path}/steps/0/audio"),
               bob.post(f"{path}/instructions", data={"step": "2", "button": "left"}),
               bob.post(f"{path}/undo", json={"step": 2}), bob.post(f"{path}/goal")]
    assert [r.status_code for r in refused] == [404] * len(refused)
    r = bob.post("/api/sessions", json={"frame": "auto", "modality": "words", "reuse_from": s["id"]})
    assert r.status_code == 422 and "There is no session" in r.json()["detail"]
    assert [x["id"] for x in bob.get("/api/sessions").json()] == []
    assert snapshot(client, s["id"]) == before


def wrong_and_sure(session: dict) -> list[int]:
    """The answers after the 10th at which a goal other than the secret one held q >= 0.9."""
    return [p["step"] for p in session["belief_history"]
            if p["step"] > 10 and p["confidence"] >= 0.9 and p["secret_p"] < 0.5]


def test_with_the_frame_known_the_pinned_lesson_is_learnt_and_never_confidently_wrong(
        client, database):
    s = new_session(client, frame="guidance", modality="words", seed=1, secret_goal=GOAL)
    last = teach(client, s, database, 60, seed=1)
    assert last["secret_p"] > 0.9 and wrong_and_sure(last) == []


def test_with_the_frame_inferred_the_same_lesson_is_never_confidently_wrong(client, database):
    """Under the batch score (before the frame inferred was scored prequentially, 839fcf0) this
    lesson held a wrong goal at q >= 0.9 from answer 28 on, 18 of the 50 answers after the 10th."""
    s = new_session(client, frame="auto", modality="words", seed=1, secret_goal=GOAL)
    assert wrong_and_sure(teach(client, s, database, 60, seed=1)) == []
