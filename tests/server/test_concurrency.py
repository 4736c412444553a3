"""Answers arriving at once, against a real server process (uvicorn runs the routes in a
thread pool): one answer per step wins; sessions taught at the same time stay apart."""

from __future__ import annotations

import threading

import httpx
import pytest

from parlance.server.cli.process import free_port, start_server, stop_server
from parlance.server.cli.scripted import ScriptedTeacher


TOKEN = "test-concurrency-token-0123456789"
AUTH = {"Authorization": f"Bearer {TOKEN}"}  # the printed URL's token: the server's owner


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    port = free_port()
    proc, _ = start_server(tmp_path_factory.mktemp("data"), port, env={"PARLANCE_TOKEN": TOKEN})
    yield f"http://127.0.0.1:{port}"
    stop_server(proc)


def create(http, **body):
    r = http.post("/api/sessions", json={"frame": "feedback", "modality": "both", **body})
    assert r.status_code == 201, r.text
    return r.json()


def test_two_answers_to_the_same_step_at_once_one_wins_the_other_gets_409(server, word):
    with httpx.Client(base_url=server, timeout=30, headers=AUTH) as http:
        s = create(http, seed=5)
        for round_ in range(4):
            barrier = threading.Barrier(3)
            results = []

            def post(button):
                with httpx.Client(base_url=server, timeout=30, headers=AUTH) as own:
                    barrier.wait()
                    r = own.post(f"/api/sessions/{s['id']}/instructions",
                                 data={"step": str(s["step"]), "button": button},
                                 files={"audio": ("w.flac", word, "audio/flac")})
                    results.append(r)

            threads = [threading.Thread(target=post, args=(b,)) for b in ("correct", "wrong", "correct")]
            for t in threads:
                t.start()
            for t in threads:
                t.join()
            codes = sorted(r.status_code for r in results)
            assert codes == [200, 409, 409], [r.text for r in results]
            winner = next(r for r in results if r.status_code == 200).json()
            s = http.get(f"/api/sessions/{s['id']}").json()
            assert s == winner and s["step"] == round_ + 1
            steps = http.get(f"/api/sessions/{s['id']}/steps").json()
            assert len(steps) == round_ + 1


def test_two_sessions_taught_at_once_never_see_each_others_steps(server, database):
    def teach(http, frame, seed, goal):
        s = create(http, frame=frame, seed=seed, secret_goal=goal, modality="both")
        teacher = ScriptedTeacher(http, frame, goal, database=database, press=True, seed=seed)
        return teacher.teach(s, until=None, max_steps=12)

    out = {}
    def run(key, *args):
        with httpx.Client(base_url=server, timeout=30, headers=AUTH) as http:
            out[key] = teach(http, *args)

    threads = [threading.Thread(target=run, args=("a", "feedback", 1, 30)),
               threading.Thread(target=run, args=("b", "guidance", 2, 400))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    with httpx.Client(base_url=server, timeout=30, headers=AUTH) as http:
        for key, frame, seed, goal in (("a", "feedback", 1, 30), ("b", "guidance", 2, 400)):
            together = out[key].last
            alone = teach(http, frame, seed, goal).last  # the same lesson, on its own
            assert together["step"] == alone["step"] == 12
            for field in ("belief", "state", "action", "secret_p", "belief_history"):
                assert together[field] == alone[field], field
            steps = http.get(f"/api/sessions/{together['id']}/steps").json()
            buttons = FRAME_BUTTONS[frame]
            assert len(steps) == 12 and all(st["button"] in buttons for st in steps)


FRAME_BUTTONS = {"feedback": {"correct", "wrong"}, "guidance": {"left", "right", "grasp", "release"}}
