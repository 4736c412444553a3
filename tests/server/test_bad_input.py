"""Every bad input gets a 4xx with a sentence for the person, and leaves the session exactly
as it was (server/http/routes.py, server/teaching/service.py, server/http/limits.py, server/http/app.py)."""

from __future__ import annotations

import io
import json
import zipfile

import numpy as np
import pytest

from tests.server.conftest import answer, new_session, snapshot, wav


@pytest.fixture
def taught(client, word):
    """A feedback session (words and buttons) with two answered steps."""
    s = new_session(client, secret_goal=5)
    s = answer(client, s, audio=word).json()
    s = answer(client, s, button="correct").json()
    return s


def refused(response, status: int, phrase: str) -> None:
    assert response.status_code == status, response.text
    detail = response.json()["detail"]
    assert isinstance(detail, str) and phrase.lower() in detail.lower(), detail


@pytest.mark.parametrize("method, path", [
    ("GET", "/api/sessions/nope"), ("PATCH", "/api/sessions/nope"),
    ("DELETE", "/api/sessions/nope"), ("GET", "/api/sessions/nope/steps"),
    ("GET", "/api/sessions/nope/steps/0/audio"), ("POST", "/api/sessions/nope/goal"),
    ("GET", "/api/sessions/nope/export"),
])
def test_unknown_session_is_404(client, taught, method, path):
    before = snapshot(client, taught["id"])
    kwargs = {"json": {"name": "x"}} if method == "PATCH" else {}
    refused(client.request(method, path, **kwargs), 404, "no session 'nope'")
    assert snapshot(client, taught["id"]) == before


def test_answer_to_unknown_session_is_404(client, taught):
    refused(answer(client, {"id": "nope", "step": 0}, button="correct"), 404, "no session")


def with_unchanged(client, session, response, status, phrase):
    before = snapshot(client, session["id"])
    refused(response(), status, phrase)
    assert snapshot(client, session["id"]) == before


def test_a_button_of_another_frame_is_refused(client, taught):
    with_unchanged(client, taught, lambda: answer(client, taught, button="left"), 422,
                   "not a button of the feedback frame")


def test_a_guidance_session_refuses_feedback_buttons(client):
    s = new_session(client, frame="guidance", modality="buttons")
    with_unchanged(client, s, lambda: answer(client, s, button="correct"), 422,
                   "'left', 'right', 'grasp' or 'release'")


def test_no_audio_and_no_button_is_refused(client, taught):
    with_unchanged(client, taught, lambda: answer(client, taught), 422, "recording")
    with_unchanged(client, taught, lambda: answer(client, taught, button="  "), 422, "recording")


def test_a_words_only_session_refuses_buttons_and_vice_versa(client, word):
    words = new_session(client, modality="words")
    with_unchanged(client, words, lambda: answer(client, words, button="correct"), 422,
                   "words only")
    buttons = new_session(client, modality="buttons")
    with_unchanged(client, buttons, lambda: answer(client, buttons, audio=word), 422,
                   "buttons only")


@pytest.mark.parametrize("audio, phrase", [
    (b"this is not audio at all", "not a recording we can read"),
    (b"", "empty"),
    (wav(np.zeros(16000)), "silent"),
    (wav(0.1 * np.random.default_rng(0).standard_normal(16000 * 11)), "under 10 s"),
])
def test_unusable_audio_is_422(client, taught, audio, phrase):
    with_unchanged(client, taught, lambda: answer(client, taught, audio=audio), 422, phrase)


def test_audio_over_5_mb_is_413_before_it_is_read(client, taught):
    big = b"RIFF" + bytes(5 * 2**20 + 10)
    with_unchanged(client, taught, lambda: answer(client, taught, audio=big), 413, "5 MB")


def test_audio_over_5_mb_without_content_length_is_413(client, taught):
    boundary = "xyzzy"
    head = (f"--{boundary}\r\nContent-Disposition: form-data; name=\"step\"\r\n\r\n"
            f"{taught['step']}\r\n--{boundary}\r\nContent-Disposition: form-data; name=\"audio\"; "
            f"filename=\"a.wav\"\r\nContent-Type: audio/wav\r\n\r\n").encode()

    def chunks():  # streamed: the client cannot announce a length
        yield head
        for _ in range(6):
            yield bytes(2**20)
        yield f"\r\n--{boundary}--\r\n".encode()

    def post():
        return client.post(f"/api/sessions/{taught['id']}/instructions", content=chunks(),
                           headers={"content-type": f"multipart/form-data; boundary={boundary}"})

    with_unchanged(client, taught, post, 413, "5 MB")


def test_a_malformed_multipart_body_is_400(client, taught):
    def post():
        return client.post(f"/api/sessions/{taught['id']}/instructions", content=b"garbage",
                           headers={"content-type": "multipart/form-data; boundary=xx"})

    with_unchanged(client, taught, post, 400, "multipart")


def test_json_instead_of_a_form_is_422(client, taught):
    def post():
        return client.post(f"/api/sessions/{taught['id']}/instructions",
                           json={"step": taught["step"], "button": "correct"})

    with_unchanged(client, taught, post, 422, "'step' is missing")


@pytest.mark.parametrize("step", ["-1", "two"])
def test_a_malformed_step_is_422(client, taught, step):
    def post():
        return client.post(f"/api/sessions/{taught['id']}/instructions",
                           data={"step": step, "button": "correct"})

    with_unchanged(client, taught, post, 422, "step")


@pytest.mark.parametrize("offset, phrase", [(-1, "already answered"), (1, "waits for")])
def test_an_answer_to_another_step_is_409(client, taught, offset, phrase):
    with_unchanged(client, taught,
                   lambda: answer(client, taught, button="correct", step=taught["step"] + offset),
                   409, phrase)


@pytest.mark.parametrize("body, phrase", [
    ({"frame": "dance", "modality": "words"}, "frame"),
    ({"frame": "feedback", "modality": "telepathy"}, "modality"),
    ({"modality": "words"}, "'frame' is missing"),
    ({"frame": "feedback", "modality": "words", "secret_goal": 624}, "not a state"),
    ({"frame": "feedback", "modality": "words",
      "secret_goal": {"arm": 0, "held": None, "stacks": [["red", "red"], ["blue"], [], []]}},
     "not a possible state"),
    ({"frame": "feedback", "modality": "words", "reuse_from": "nope"}, "no session 'nope'"),
    ({"frame": "feedback", "modality": "words", "colour": "red"}, "colour"),
    ({"frame": "feedback", "modality": "words", "name": "   "}, "empty"),
])
def test_bad_session_creation_is_422_and_creates_nothing(client, body, phrase):
    refused(client.post("/api/sessions", json=body), 422, phrase)
    assert client.get("/api/sessions").json() == []


def test_reuse_needs_the_same_frame_and_words(client, word, taught):
    guidance = new_session(client, frame="guidance", modality="words")
    buttons = new_session(client, modality="buttons")
    buttons = answer(client, buttons, button="correct").json()
    silent = new_session(client, modality="words")
    count = len(client.get("/api/sessions").json())
    for body, phrase in [
        ({"reuse_from": guidance["id"], "frame": "feedback"}, "guidance frame"),
        ({"reuse_from": buttons["id"], "frame": "feedback"}, "buttons only"),
        ({"reuse_from": silent["id"], "frame": "feedback"}, "no recorded words"),
        ({"reuse_from": taught["id"], "frame": "feedback", "modality": "buttons"}, "no words to reuse"),
    ]:
        refused(client.post("/api/sessions", json={"modality": "words", **body}), 422, phrase)
    assert len(client.get("/api/sessions").json()) == count


@pytest.mark.parametrize("body", [{"name": ""}, {"name": "   "}, {"name": "x" * 101}, {}])
def test_a_bad_rename_is_422(client, taught, body):
    with_unchanged(client, taught,
                   lambda: client.patch(f"/api/sessions/{taught['id']}", json=body), 422, "name")


def _zip(files: dict[str, bytes]) -> bytes:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as zf:
        for name, data in files.items():
            zf.writestr(name, data)
    return buffer.getvalue()


def _tampered(client, session, change) -> bytes:
    data = client.get(f"/api/sessions/{session['id']}/export").content
    with zipfile.ZipFile(io.BytesIO(data)) as zf:
        files = {n: zf.read(n) for n in zf.namelist()}
    manifest = json.loads(files["manifest.json"])
    change(manifest)
    files["manifest.json"] = json.dumps(manifest).encode()
    return _zip(files)


def _set_step_state(m):
    m["steps"][0]["state"] = (m["steps"][0]["state"] + 1) % 624


def _set_button(m):
    m["steps"][1]["button"] = "left"


def _drop_audio(m):
    m["steps"][0]["audio"] = "audio/missing.flac"


@pytest.mark.parametrize("make, phrase", [
    (lambda c, s: b"not a zip", "not a zip"),
    (lambda c, s: _zip({"hello.txt": b"hi"}), "no manifest.json"),
    (lambda c, s: _zip({"manifest.json": b"{"}), "not json"),
    (lambda c, s: _zip({"manifest.json": b'{"format": "parlance-session", "version": 99}'}),
     "version"),
    (lambda c, s: _tampered(c, s, _set_step_state), "not a move"),
    (lambda c, s: _tampered(c, s, _set_button), "does not know"),
    (lambda c, s: _tampered(c, s, _drop_audio), "lacks the recording"),
    (lambda c, s: _tampered(c, s, lambda m: m["steps"][0].update(signal=[1.0, 2.0])), "20"),
    (lambda c, s: _tampered(c, s, lambda m: m["session"].pop("seed")), "malformed"),
])
def test_a_bad_archive_is_422_and_imports_nothing(client, taught, make, phrase):
    before = client.get("/api/sessions").json()
    data = make(client, taught)
    refused(client.post("/api/sessions/import", files={"archive": ("s.zip", data, "application/zip")}),
            422, phrase)
    assert client.get("/api/sessions").json() == before


def test_an_import_without_a_file_is_422(client):
    refused(client.post("/api/sessions/import", data={"x": "1"}), 422, "'archive' is missing")
