"""A session as a zip and back (sessions/archive.py)."""

from __future__ import annotations

import io
import json
import zipfile

import numpy as np
import pytest

from parlance.sessions import ArchiveError, Pending
from parlance.sessions.archive import read_archive, write_archive
from tests.sessions.test_store import make, step


def test_write_then_read_gives_back_the_session_steps_recordings_and_model(store):
    r = make(store, secret_goal=4, name="Zip me")
    r = store.record_step(r.id, step(0, audio=b"RIFF-one"), Pending(10, 2, 10))
    r = store.record_step(r.id, step(1, audio=None, button="correct", prev=10, action=2, state=10),
                          Pending(10, 3, 10))
    model = {"frame": "feedback", "goal": 4, "source_session": "abc", "model": {"w": [0.5]}}
    data = write_archive(r, store.steps(r.id), store.recordings(r.id), model)
    archive = read_archive(data)
    assert archive.record.name == "Zip me" and archive.record.secret_goal == 4
    assert archive.record.step == 2 and archive.record.pending == r.pending
    assert [s.n for s in archive.steps] == [0, 1]
    assert archive.steps[0].audio == b"RIFF-one" and archive.steps[1].audio is None
    assert np.array_equal(archive.steps[0].signal, store.steps(r.id)[0].signal)
    assert archive.steps[1].button == "correct"
    assert archive.model == model


def _manifest(store):
    r = make(store)
    r = store.record_step(r.id, step(0), Pending(10, 2, 10))
    data = write_archive(r, store.steps(r.id), store.recordings(r.id), None)
    with zipfile.ZipFile(io.BytesIO(data)) as zf:
        return {n: zf.read(n) for n in zf.namelist()}


def _rezip(files):
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as zf:
        for n, d in files.items():
            zf.writestr(n, d)
    return buffer.getvalue()


@pytest.mark.parametrize("change, phrase", [
    (lambda m: m["steps"][0].update(n=3), "numbered"),
    (lambda m: m["steps"][0].update(signal=[1.0, "x"]), "malformed"),
    (lambda m: m["session"].update(step=5), "step count"),
    (lambda m: m["session"].update(seed="one"), "integer"),
    (lambda m: m.update(format="other"), "wrong manifest format"),
    (lambda m: m.update(instruction_model=[1]), "instruction model"),
])
def test_malformed_manifests_are_refused_with_a_reason(store, change, phrase):
    files = _manifest(store)
    manifest = json.loads(files["manifest.json"])
    change(manifest)
    files["manifest.json"] = json.dumps(manifest).encode()
    with pytest.raises(ArchiveError, match=phrase):
        read_archive(_rezip(files))


def test_not_a_zip_is_refused():
    with pytest.raises(ArchiveError, match="not a zip"):
        read_archive(b"hello")


def test_the_action_selection_goes_through_the_archive_and_is_absent_in_old_ones(store):
    r = make(store, action_selection="greedy")
    data = write_archive(r, [], {}, None)
    assert read_archive(data).record.action_selection == "greedy"
    with zipfile.ZipFile(io.BytesIO(data)) as zf:
        manifest = json.loads(zf.read("manifest.json"))
    del manifest["session"]["action_selection"]  # an archive written before the choice
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as zf:
        zf.writestr("manifest.json", json.dumps(manifest))
    assert read_archive(buffer.getvalue()).record.action_selection is None
