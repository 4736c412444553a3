"""Fixtures for the server tests: an app on a temporary data dir (scene off), recordings from
the shipped speech database, and a snapshot of a session to check that bad input changed
nothing."""

from __future__ import annotations

import io
import warnings

import numpy as np
import pytest
import soundfile as sf

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    from fastapi.testclient import TestClient

from parlance.server.http.app import create_app
from parlance.server.settings import Settings
from parlance.speech.database import SpeechDatabase, shipped_database_dir


BASE_URL = "http://127.0.0.1"
"""What the test clients ask for: a name the server answers to (TestClient's default,
"testserver", is refused by the Host check of server/http/boundary.py)."""


@pytest.fixture(scope="session")
def database() -> SpeechDatabase:
    return SpeechDatabase(shipped_database_dir())


@pytest.fixture(scope="session")
def word(database) -> bytes:
    """One real recording (FLAC) of a word."""
    return database.recordings("good")[0].read_bytes()


@pytest.fixture
def client(tmp_path):
    app = create_app(Settings(data_dir=tmp_path / "data", warm_up=False))
    with TestClient(app, base_url=BASE_URL) as c:
        yield c


def wav(samples: np.ndarray, rate: int = 16000) -> bytes:
    buffer = io.BytesIO()
    sf.write(buffer, samples, rate, format="WAV", subtype="FLOAT")
    return buffer.getvalue()


def new_session(client, **body) -> dict:
    body = {"frame": "feedback", "modality": "both", "seed": 3, **body}
    response = client.post("/api/sessions", json=body)
    assert response.status_code == 201, response.text
    return response.json()


def answer(client, session: dict, *, button=None, audio=None, step=None):
    data = {"step": str(session["step"] if step is None else step)}
    if button is not None:
        data["button"] = button
    files = None if audio is None else {"audio": ("word.flac", audio, "audio/flac")}
    return client.post(f"/api/sessions/{session['id']}/instructions", data=data, files=files)


def snapshot(client, session_id: str) -> tuple[dict, list]:
    """Everything the API says about a session, minus nothing: compare before and after."""
    s = client.get(f"/api/sessions/{session_id}")
    assert s.status_code == 200, s.text
    steps = client.get(f"/api/sessions/{session_id}/steps")
    return s.json(), steps.json()


def assert_same_belief(a: dict, b: dict, rel: float = 1e-6) -> None:
    """The same belief: the same top goals in the same order, the same probabilities up to
    floating-point noise (a replayed learner runs its EM from a different history of calls)."""
    import pytest

    assert [g["goal"] for g in a["top"]] == [g["goal"] for g in b["top"]]
    assert [g["p"] for g in a["top"]] == pytest.approx([g["p"] for g in b["top"]], rel=rel, abs=1e-12)
    assert a["confidence"] == pytest.approx(b["confidence"], rel=rel)
