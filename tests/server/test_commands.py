"""`parlance serve` and the benchmarks `parlance bench server` and `load` (server/cli/serve.py,
server/cli/bench.py), and the scene wiring of the app's lifespan (server/http/app.py)."""

from __future__ import annotations

import json
import warnings

import pytest

from parlance.server.cli import serve as commands
from parlance.server.cli.process import free_port
from parlance.server.http.app import create_app
from parlance.server.cli.main import build_parser, main
from parlance.server.settings import Settings
from tests.server.conftest import BASE_URL, answer, new_session, signed_in

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    from fastapi.testclient import TestClient


def test_serve_defaults_to_loopback_port_8000_and_parlance_data():
    args = build_parser().parse_args(["serve"])
    assert (args.host, args.port, str(args.data_dir)) == ("127.0.0.1", 8000, "parlance-data")
    assert args.viser_port == 8080 and not args.no_scene


@pytest.fixture
def no_uvicorn(monkeypatch):
    """Serve records what it would run (the app, its bound socket, the ready line) instead."""
    calls = []

    def record(app, sock, ready, args):
        calls.append((app, {"address": sock.getsockname(), "ready": ready,
                            "ssl_keyfile": None if args.ssl_keyfile is None else str(args.ssl_keyfile),
                            "ssl_certfile": None if args.ssl_certfile is None else str(args.ssl_certfile)}))
        sock.close()
        return 0

    monkeypatch.setattr(commands, "run_until_stopped", record)
    return calls


def test_serve_runs_the_app_on_loopback_and_says_where_once_ready(no_uvicorn, tmp_path, capsys):
    port = free_port()
    assert main(["serve", "--no-scene", "--data-dir", str(tmp_path), "--port", str(port)]) == 0
    (app, kw), = no_uvicorn
    assert kw["address"] == ("127.0.0.1", port) and kw["ssl_keyfile"] is None
    assert app.state.settings.scene is False and app.state.settings.data_dir == tmp_path
    assert app.state.settings.workers == commands.DEFAULT_WORKERS
    out = capsys.readouterr()
    assert "http://" not in out.out and "sign in" not in out.err  # printed only once it answers
    with TestClient(app):  # started: the printed URL carries the token that signs its owner in
        url = kw["ready"]().split()[2]
        token = app.state.identity.url_token
        assert url == f"http://127.0.0.1:{port}/?token={token}" and len(token) >= 40


def test_serve_passes_the_workers_and_the_learners_memory_and_refuses_negative_ones(
        no_uvicorn, tmp_path, capsys):
    assert main(["serve", "--no-scene", "--data-dir", str(tmp_path), "--workers", "3",
                 "--learner-memory-mb", "64", "--port", str(free_port())]) == 0
    settings = no_uvicorn[0][0].state.settings
    assert settings.workers == 3 and settings.learner_memory_bytes == 64 * 2**20
    assert main(["serve", "--no-scene", "--data-dir", str(tmp_path), "--workers", "-1",
                 "--port", str(free_port())]) == 2
    assert "--workers" in capsys.readouterr().err


def test_serving_on_the_network_warns_about_https_and_strangers(no_uvicorn, tmp_path, capsys):
    main(["serve", "--no-scene", "--host", "0.0.0.0", "--data-dir", str(tmp_path),
          "--port", str(free_port())])
    err = capsys.readouterr().err
    assert "must sign in" in err and "parlance users add" in err
    assert "HTTPS" in err and "--ssl-keyfile" in err
    (app, kw), = no_uvicorn
    with TestClient(app):  # no token on the network: the printed URL signs no one in
        assert app.state.identity.url_token is None and "token" not in kw["ready"]()


def test_https_needs_both_files(no_uvicorn, tmp_path, capsys):
    key = tmp_path / "key.pem"
    key.write_text("k")
    assert main(["serve", "--ssl-keyfile", str(key)]) == 2
    assert "both" in capsys.readouterr().err
    cert = tmp_path / "cert.pem"
    cert.write_text("c")
    main(["serve", "--no-scene", "--host", "0.0.0.0", "--ssl-keyfile", str(key),
          "--ssl-certfile", str(cert), "--data-dir", str(tmp_path),
          "--port", str(free_port())])
    (_, kw), = no_uvicorn
    assert kw["ssl_keyfile"] == str(key) and kw["ssl_certfile"] == str(cert)
    assert kw["ready"]().startswith("Parlance: open https://")
    err = capsys.readouterr().err
    assert "must sign in" in err and "microphone" not in err


def test_loopback_addresses():
    assert all(map(commands.is_loopback, ["127.0.0.1", "::1", "localhost", "127.0.0.2"]))
    assert not any(map(commands.is_loopback, ["0.0.0.0", "192.168.1.5", "example.org"]))


class FakeScene:
    instances: list["FakeScene"] = []

    def __init__(self, port=8080, host="127.0.0.1"):
        self.port, self.host, self.shown, self.stopped = port, host, [], False
        FakeScene.instances.append(self)

    def start(self):
        return self.port + 1  # as if the port was busy

    def stop(self):
        self.stopped = True

    def show(self, session_id, previous_state, action, state, ghost_goal):
        self.shown.append((session_id, previous_state, action, state, ghost_goal))


def test_the_scene_starts_with_the_app_and_is_shown_every_move(monkeypatch, tmp_path, word):
    from parlance.server.scene import robots

    monkeypatch.setattr(robots, "SceneServer", FakeScene)
    app = create_app(Settings(data_dir=tmp_path, scene=True, viser_port=9000, warm_up=False))
    with signed_in(TestClient(app, base_url=BASE_URL)) as client:
        scene = FakeScene.instances[-1]
        assert client.get("/api/config").json()["viser_port"] == 9001
        s = new_session(client, secret_goal=12)
        assert scene.shown[-1] == (s["id"], s["previous_state"]["index"],
                                   ["left", "right", "grasp", "release"].index(s["action"]),
                                   s["state"]["index"], None)
        t = answer(client, s, audio=word).json()
        assert scene.shown[-1][1:] == (t["previous_state"]["index"],
                                       ["left", "right", "grasp", "release"].index(t["action"]),
                                       t["state"]["index"], t["belief"]["top"][0]["goal"]["index"])
        before = len(scene.shown)
        g = client.post(f"/api/sessions/{s['id']}/goal").json()
        assert len(scene.shown) == before + len(g["shown"]["actions"]) + 1
    assert scene.stopped


@pytest.mark.slow
def test_bench_server_prints_and_writes_the_figures(tmp_path, capsys):
    out = tmp_path / "bench.json"
    assert main(["bench", "server", "--steps", "5", "--json", str(out)]) == 0
    figures = json.loads(out.read_text())
    assert {"p50_ms", "p95_ms", "startup_s"} <= set(figures) and figures["steps"] == 5
    assert "median" in capsys.readouterr().out


@pytest.mark.slow
def test_bench_load_teaches_a_real_server_with_several_teachers_and_writes_the_figures(tmp_path, capsys):
    out = tmp_path / "load.json"
    assert main(["bench", "load", "--teachers", "3", "--think", "0.2", "--seconds", "2",
                 "--repeat", "1", "--saturation-clients", "2", "--saturation-seconds", "1",
                 "--stored", "2", "--stored-steps", "2", "--json", str(out)]) == 0
    figures = json.loads(out.read_text())
    load, saturation = figures["load"], figures["saturation"]
    # the stored sessions' runs, and their reference measured just before storing them
    assert figures["load_before_stored"]["answers"] > 0 and figures["load_with_stored"]["answers"] > 0
    assert figures["stored"] == {"sessions": 2, "steps": 2}
    assert load["teachers"] == 3 and load["errors"] == 0 and load["answers"] >= 3
    assert load["p50_ms"] <= load["p95_ms"] <= load["p99_ms"]
    assert set(load["where"]) == {"decode", "learner", "commit", "view", "http_and_client"}
    assert load["where"]["decode"]["median_ms"] > 0  # the server's Server-Timing was read
    assert saturation["think_s"] == 0 and saturation["answers"] > 0
    assert figures["memory"]["rss_mb"] > 0 and len(figures["load_before"]) == 3
    # CPU per answer: the server's processes (workers by default) include its HTTP process
    assert figures["memory"]["processes"] >= 1 + commands.DEFAULT_WORKERS
    assert 0 < load["http_process_cpu_ms_per_answer"] <= load["server_cpu_ms_per_answer"]
    assert load["client_cpu_ms_per_answer"] > 0
    printed = capsys.readouterr().out
    assert "p95" in printed and "saturation" in printed and "just before" in printed


@pytest.mark.slow
def test_bench_load_auth_compare_loads_a_server_with_and_one_without_sign_in(tmp_path, capsys):
    out = tmp_path / "auth.json"
    assert main(["bench", "load", "--auth", "compare", "--teachers", "2", "--think", "0.2",
                 "--seconds", "1.5", "--repeat", "1", "--workers", "0", "--json", str(out)]) == 0
    figures = json.loads(out.read_text())
    for mode in ("off", "on"):
        run = figures[f"load_{mode}"]
        assert run["teachers"] == 2 and run["errors"] == 0 and run["answers"] >= 2
    assert figures["p95_on_over_off"]["per_pair"][0] > 0
    assert figures["sign_in"]["count"] == 10 and figures["sign_in"]["p50_ms"] > 0
    assert "p95 on / off" in capsys.readouterr().out


def _descendants(pid: int) -> set[int]:
    from parlance.server.cli.loadbench import process_tree

    return set(process_tree(pid)) - {pid}


def _alive(pid: int) -> bool:
    import pathlib

    try:  # a zombie has exited; it only waits to be reaped
        return "\nState:\tZ" not in pathlib.Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False


@pytest.mark.slow
def test_a_terminated_bench_stops_the_servers_it_started(tmp_path):
    """SIGTERM (a CI timeout, `kill`) used to leave a bench's child servers running: the
    default action skipped the `finally` that stops them."""
    import signal
    import subprocess
    import sys
    import time

    bench = subprocess.Popen([sys.executable, "-m", "parlance.server.cli", "bench", "load",
                              "--teachers", "2", "--seconds", "120", "--repeat", "1"],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=tmp_path)
    try:
        deadline = time.monotonic() + 120
        while not (below := _descendants(bench.pid)) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert below, "the bench started no server"
        time.sleep(3)  # into the server's start-up (or its load run)
        below = _descendants(bench.pid)
        bench.send_signal(signal.SIGTERM)
        assert bench.wait(timeout=60) == 128 + signal.SIGTERM
        deadline = time.monotonic() + 20
        while (left := {p for p in below if _alive(p)}) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert not left, f"processes the bench started are still running: {sorted(left)}"
    finally:
        bench.kill()
