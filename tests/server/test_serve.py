"""`parlance serve` as a real process: it says where it listens only once it answers, a busy
port is reported with what to do, and a refused upload's 413 reaches clients that send the
whole body before reading (server/cli/serve.py, server/http/limits.py)."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import urllib.error
import urllib.request

import threading
import time

import httpx
import pytest
import uvicorn

from parlance.server.http.app import create_app
from parlance.server.cli.process import free_port, stop_server
from parlance.server.cli.serve import listen
from parlance.server.teaching.service import TeachingService
from parlance.server.settings import Settings
from parlance.sessions import SessionStore

BIG = 6 * 2**20  # over the 5 MB cap of a recording
TOKEN = "test-serve-url-token-0123456789"
AUTH = {"Authorization": f"Bearer {TOKEN}"}  # the printed URL's token works as a Bearer token


def serve(port: int, data_dir, *extra: str) -> list[str]:
    return [sys.executable, "-m", "parlance.server.cli", "serve", "--no-scene", "--port", str(port),
            "--data-dir", str(data_dir), *extra]


def test_the_address_is_printed_only_once_the_server_answers(tmp_path):
    port = free_port()
    proc = subprocess.Popen(serve(port, tmp_path / "data"), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline()  # blocks until the server prints
        url = line.split()[line.split().index("open") + 1]
        assert url.startswith(f"http://127.0.0.1:{port}/?token=")
        r = httpx.get(f"http://127.0.0.1:{port}/api/config", timeout=5)  # at once, no retry
        assert r.status_code == 200
        token = url.partition("?token=")[2]  # the printed URL signs its opener in
        assert httpx.get(f"http://127.0.0.1:{port}/api/sessions", timeout=5).status_code == 401
        signed = httpx.post(f"http://127.0.0.1:{port}/api/auth/link", json={"token": token},
                            headers={"Origin": f"http://127.0.0.1:{port}"}, timeout=5)
        assert signed.status_code == 200 and signed.json()["name"] == "owner"
        assert httpx.get(f"http://127.0.0.1:{port}/api/sessions", cookies=signed.cookies,
                         timeout=5).json() == []
    finally:
        stop_server(proc)


def test_a_busy_port_is_reported_with_the_option_to_use_and_a_non_zero_exit(tmp_path):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen(1)
        port = taken.getsockname()[1]
        done = subprocess.run(serve(port, tmp_path / "data"), capture_output=True, text=True,
                              timeout=60)
    assert done.returncode == 1
    assert f"port {port}" in done.stderr and "already in use" in done.stderr
    assert f"--port {port + 1}" in done.stderr and "Traceback" not in done.stderr
    assert done.stdout == ""


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    """The app under uvicorn (as `parlance serve` runs it) in a thread, on a real socket;
    no speech is needed to refuse an upload."""
    store = SessionStore(tmp_path_factory.mktemp("data")).open()
    app = create_app(Settings(data_dir=store.data_dir, warm_up=False, url_token=TOKEN),
                     service=TeachingService(store, extractor=None))
    sock = listen("127.0.0.1", 0)
    server = uvicorn.Server(uvicorn.Config(app, log_level="warning"))
    thread = threading.Thread(target=server.run, kwargs={"sockets": [sock]})
    thread.start()
    for _ in range(500):
        if server.started:
            break
        time.sleep(0.01)
    yield f"http://127.0.0.1:{sock.getsockname()[1]}"
    server.should_exit = True
    thread.join(timeout=10)
    sock.close()
    store.close()


@pytest.fixture(scope="module")
def session(server):
    r = httpx.post(f"{server}/api/sessions", json={"frame": "feedback", "modality": "both"},
                   headers=AUTH)
    assert r.status_code == 201
    return r.json()


def _multipart(step: int, size: int) -> tuple[bytes, str]:
    boundary = "parlance-test-boundary"
    body = (f"--{boundary}\r\nContent-Disposition: form-data; name=\"step\"\r\n\r\n{step}\r\n"
            f"--{boundary}\r\nContent-Disposition: form-data; name=\"audio\"; filename=\"w.wav\"\r\n"
            "Content-Type: audio/wav\r\n\r\n").encode() + b"\0" * size + f"\r\n--{boundary}--\r\n".encode()
    return body, f"multipart/form-data; boundary={boundary}"


def test_urllib_sending_6_mb_reads_the_413_message(server, session):
    body, content_type = _multipart(session["step"], BIG)
    request = urllib.request.Request(f"{server}/api/sessions/{session['id']}/instructions",
                                     data=body, headers={"Content-Type": content_type, **AUTH})
    with pytest.raises(urllib.error.HTTPError) as info:
        urllib.request.urlopen(request, timeout=30)
    assert info.value.code == 413
    assert "5 MB" in json.loads(info.value.read())["detail"]


def test_httpx_sending_6_mb_with_or_without_a_length_reads_the_413_message(server, session):
    body, content_type = _multipart(session["step"], BIG)
    url = f"{server}/api/sessions/{session['id']}/instructions"

    def chunks():
        for i in range(0, len(body), 2**16):
            yield body[i:i + 2**16]

    for content in (body, chunks()):
        r = httpx.post(url, content=content, headers={"Content-Type": content_type, **AUTH},
                       timeout=30)
        assert r.status_code == 413 and "5 MB" in r.json()["detail"]
    after = httpx.get(f"{server}/api/sessions/{session['id']}", headers=AUTH).json()
    assert after["step"] == session["step"]
