"""A real server killed with SIGKILL in the middle of teaching restarts on the same data dir
with every acknowledged step and the same belief (sessions/store.py, server/teaching/service.py)."""

from __future__ import annotations

import os
import signal
import threading
import time

import httpx
import pytest

from parlance.server.cli.process import auth_headers, free_port, start_server, stop_server
from parlance.server.cli.scripted import ScriptedTeacher
from tests.server.conftest import assert_same_belief

pytestmark = pytest.mark.slow


def test_sigkill_mid_teaching_then_restart_keeps_every_acknowledged_step(tmp_path, database):
    data = tmp_path / "data"
    port = free_port()
    proc, _ = start_server(data, port)
    base = f"http://127.0.0.1:{port}"
    acknowledged: list[dict] = []
    try:
        with httpx.Client(base_url=base, timeout=30, headers=auth_headers(proc)) as http:
            s = http.post("/api/sessions", json={"frame": "feedback", "modality": "both",
                                                 "seed": 8, "secret_goal": 77}).json()
            teacher = ScriptedTeacher(http, "feedback", 77, database=database, press=True, seed=8)
            quiet = teacher.teach(s, until=None, max_steps=6).last
            acknowledged.append(quiet)
            before = (http.get(f"/api/sessions/{s['id']}").json(),
                      http.get(f"/api/sessions/{s['id']}/steps").json())

            stop = threading.Event()

            def keep_teaching():
                session = quiet
                while not stop.is_set():
                    try:
                        r, _ = teacher.answer(session)
                    except httpx.TransportError:
                        return
                    if r.status_code != 200:
                        return
                    session = r.json()
                    acknowledged.append(session)

            worker = threading.Thread(target=keep_teaching)
            worker.start()
            time.sleep(1.0)
            os.kill(proc.pid, signal.SIGKILL)  # mid-teaching, no chance to clean up
            proc.wait()
            stop.set()
            worker.join()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    last = acknowledged[-1]
    assert last["step"] > quiet["step"], "the kill came before any answer in flight"

    proc, _ = start_server(data, port)
    try:
        with httpx.Client(base_url=base, timeout=30, headers=auth_headers(proc)) as http:
            after = http.get(f"/api/sessions/{s['id']}").json()
            steps = http.get(f"/api/sessions/{s['id']}/steps").json()
            # every acknowledged step is there (one more may have committed unacknowledged)
            assert after["step"] in (last["step"], last["step"] + 1)
            # what was stored (meanings are re-read under the current best hypothesis)
            stored = lambda rows: [{k: st[k] for k in STORED} for st in rows]
            assert stored(steps[: len(before[1])]) == stored(before[1])
            assert after["belief_history"][: last["step"]] == last["belief_history"]
            if after["step"] == last["step"]:  # the same belief, pending action and state
                assert_same_belief(after["belief"], last["belief"])
                assert after["secret_p"] == pytest.approx(last["secret_p"], rel=1e-6)
                for key in ("step", "previous_state", "action", "state", "belief_history"):
                    assert after[key] == last[key], key
            assert after["belief"]["confidence"] == pytest.approx(
                after["belief_history"][-1]["confidence"], rel=1e-6)
            # and teaching goes on where it stopped
            r, _ = teacher_for(http, database).answer(after)
            assert r.status_code == 200 and r.json()["step"] == after["step"] + 1
    finally:
        stop_server(proc)


STORED = ("n", "action", "previous_state", "state", "button", "has_audio", "time", "confidence",
          "secret_p")


def teacher_for(http, database):
    return ScriptedTeacher(http, "feedback", 77, database=database, press=True, seed=9)
