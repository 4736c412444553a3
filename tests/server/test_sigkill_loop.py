"""SIGKILL at random moments while four teachers answer, 20 times over on one data dir: no
acknowledged answer is lost, and each belief after the restart is the acknowledged one
(sessions/store.py: one step, one transaction, committed before the answer returns;
server/teaching/service.py: the belief is a pure function of the stored steps).

The server is a forked child running the service directly (no HTTP, buttons only), so a
cycle costs a fraction of a second; tests/server/test_restart.py does one kill through HTTP.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import signal
import threading
import time

import numpy as np
import pytest

from parlance.server.teaching.service import TeachingService
from parlance.server.teaching import schemas
from parlance.sessions import SessionStore, StepConflict

KILLS = 20
TEACHERS = 4


def _serve_and_acknowledge(data_dir, write_fd: int, seed: int) -> None:
    """The child: answer each session's pending step over and over; after each answer the
    service returned (= acknowledged), write what it said as one JSON line."""
    store = SessionStore(data_dir).open()
    service = TeachingService(store, extractor=None)
    out = os.fdopen(write_fd, "w", buffering=1)
    guard = threading.Lock()

    def teach(session_id: str, k: int) -> None:
        rng = np.random.default_rng([seed, k])
        while True:
            s = service.get(session_id)
            try:
                v = service.answer(session_id, s.step, None, str(rng.choice(["correct", "wrong"])))
            except StepConflict:
                continue
            line = json.dumps({"id": v.id, "step": v.step, "confidence": v.belief.confidence,
                               "top": [g.goal.index for g in v.belief.top],
                               "p": [g.p for g in v.belief.top]})
            with guard:
                out.write(line + "\n")

    threads = [threading.Thread(target=teach, args=(r.id, k), daemon=True)
               for k, r in enumerate(store.list())]
    for t in threads:
        t.start()
    for t in threads:
        t.join()


def test_twenty_random_sigkills_lose_no_acknowledged_answer_and_change_no_belief(tmp_path):
    data = tmp_path / "data"
    with SessionStore(data) as store:
        service = TeachingService(store, extractor=None)
        for k in range(TEACHERS):
            service.create(schemas.SessionCreate(frame="feedback", modality="buttons", seed=k))
    rng = np.random.default_rng(0)
    fork = multiprocessing.get_context("fork")
    acknowledged: dict[tuple[str, int], dict] = {}  # (session, answered steps) -> what it said
    for cycle in range(KILLS):
        read_fd, write_fd = os.pipe()
        child = fork.Process(target=_serve_and_acknowledge, args=(data, write_fd, cycle))
        child.start()
        os.close(write_fd)
        reader = os.fdopen(read_fd, "r")
        first = reader.readline()  # the child is answering
        assert first, "the child died before its first answer"
        time.sleep(float(rng.uniform(0.0, 0.25)))
        os.kill(child.pid, signal.SIGKILL)
        child.join()
        lines = [first, *reader.readlines()]  # everything acknowledged before the kill
        reader.close()
        for line in lines:
            if line.endswith("\n"):  # a line cut by the kill was never acknowledged
                ack = json.loads(line)
                acknowledged[ack["id"], ack["step"]] = ack

        with SessionStore(data) as store:  # the restart: a new service replays the store
            service = TeachingService(store, extractor=None)
            histories = {r.id: store.history(r.id) for r in store.list()}
            for (session_id, step), ack in acknowledged.items():
                history = histories[session_id]
                assert len(history) >= step, (cycle, session_id, step)  # not lost
                assert history[step - 1][1] == ack["confidence"]
            for session_id, history in histories.items():
                belief = service.get(session_id).belief  # replayed from the stored steps
                if not history:
                    continue
                assert belief.confidence == pytest.approx(history[-1][1], abs=1e-9)
                ack = acknowledged.get((session_id, len(history)))
                if ack is not None:  # the last stored answer was acknowledged: the same belief
                    assert [g.goal.index for g in belief.top] == ack["top"]
                    assert [g.p for g in belief.top] == pytest.approx(ack["p"], abs=1e-9)
    assert len(acknowledged) >= KILLS and len({sid for sid, _ in acknowledged}) == TEACHERS
