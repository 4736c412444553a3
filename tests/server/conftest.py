"""Fixtures for the server tests: an app on a temporary data dir (scene off), signed in as its
loopback owner through the printed URL's token (as a browser is), recordings from the shipped
speech database, and a snapshot of a session to check that bad input changed nothing."""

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
    with signed_in(TestClient(app, base_url=BASE_URL)) as c:
        yield c


class signed_in:
    """``with signed_in(TestClient(app)) as c``: the app started, and ``c`` signed in as the
    loopback owner by trading the printed URL's token for the cookie, as the page does."""

    def __init__(self, client: TestClient):
        self.client = client

    def __enter__(self) -> TestClient:
        c = self.client.__enter__()
        c.headers["Origin"] = str(c.base_url).rstrip("/")  # a same-origin page's requests
        token = c.app.state.identity.url_token
        r = c.post("/api/auth/link", json={"token": token})
        assert r.status_code == 200, r.text
        return c

    def __exit__(self, *exc):
        return self.client.__exit__(*exc)


def account_client(app, name: str, role: str = "teacher", password: str = "a long password"):
    """A second TestClient on the same running app, signed in with a new account's password."""
    app.state.service.store.accounts.add(name, role, password)
    c = TestClient(app, base_url=BASE_URL)
    c.headers["Origin"] = BASE_URL
    r = c.post("/api/auth/sign-in", json={"name": name, "password": password})
    assert r.status_code == 200, r.text
    return c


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
