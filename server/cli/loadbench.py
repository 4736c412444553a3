"""`parlance bench load`: many simulated teachers at once against a real `parlance serve`.

Each teacher is a thread with its own HTTP connection and session (feedback frame, words: a
recording of its word from the shipped speech database, as `server.cli.scripted` chooses it). It
answers, thinks for ``think`` seconds (uniform in [0.5, 1.5] x think, seeded), and answers
again, until the run's time is up. The figures: latency percentiles of the instruction POST,
errors, the offered rate (teachers / think time) and the achieved one, and where a step's time
went on the server (its ``Server-Timing`` header: decode+features, learner, SQLite commit,
view; the rest is HTTP, multipart parsing, waiting for the interpreter and the client), and
the CPU time per answer of the server (with its workers) and of this client process: on a
shared machine these move far less with the load than the latencies do. A saturation run
then has a few clients answer without pause: the most answers per second the server gives.

With ``--auth on`` every teacher has an account of their own and signs in with its password
before the run (the cookie then rides on every answer, as a browser's does); with
``--auth off`` the server asks no one (`serve --auth off`), the reference the cost of
authentication is measured against. `time_sign_ins` times sign-ins one at a time.

Everything runs on loopback, and every loop is bounded by a duration.
"""

from __future__ import annotations

import os
import pathlib
import threading
import time
from dataclasses import dataclass, field

import httpx
import numpy as np

from parlance.server.cli.scripted import ScriptedTeacher

PARTS = ("decode", "learner", "commit", "view")


@dataclass
class Sample:
    """One answer as the client saw it."""

    seconds: float
    ok: bool
    parts: dict[str, float] = field(default_factory=dict)


def server_timing(header: str | None) -> dict[str, float]:
    """``decode;dur=12.3, learner;dur=4.5`` -> {"decode": 0.0123, "learner": 0.0045}."""
    out = {}
    for item in (header or "").split(","):
        name, _, rest = item.strip().partition(";dur=")
        if name and rest:
            try:
                out[name] = float(rest) / 1000.0
            except ValueError:
                pass
    return out


PASSWORD = "load-bench-password"


def make_accounts(data_dir: pathlib.Path, teachers: int) -> list[tuple[str, str]]:
    """``teachers`` accounts in a data dir (before its server starts): (name, password)."""
    from parlance.sessions import SessionStore

    with SessionStore(data_dir) as store:
        known = {u.name for u in store.accounts.list()}
        names = [f"teacher-{i:03d}" for i in range(teachers)]
        for name in names:
            if name not in known:
                store.accounts.add(name, password=PASSWORD)
    return [(name, PASSWORD) for name in names]


def sign_in(client: httpx.Client, name: str, password: str) -> float:
    """Sign ``client`` in (its cookie jar keeps the cookie); the seconds it took."""
    t0 = time.perf_counter()
    client.post("/api/auth/sign-in", json={"name": name, "password": password}).raise_for_status()
    return time.perf_counter() - t0


def time_sign_ins(base: str, credentials: list[tuple[str, str]], count: int = 10) -> dict:
    """Sign-ins one after the other (a person signing in, not 40 at once): milliseconds."""
    ms = []
    for i in range(count):
        with httpx.Client(base_url=base, timeout=60.0, headers={"Origin": base}) as client:
            ms.append(sign_in(client, *credentials[i % len(credentials)]) * 1000.0)
    return {"count": count, "p50_ms": round(float(np.median(ms)), 1),
            "p95_ms": round(float(np.percentile(ms, 95)), 1), "max_ms": round(max(ms), 1),
            "ms": [round(v, 1) for v in ms]}


def teach_for(base: str, database, *, seconds: float, think: float, seed: int,
              ready: threading.Barrier, samples: list[Sample], lock: threading.Lock,
              frame: str = "feedback", credentials: tuple[str, str] | None = None,
              headers: dict | None = None) -> None:
    """One teacher: sign in (``credentials``: name, password), create a session, wait for
    the others (``ready``), then answer and think for ``seconds``."""
    rng = np.random.default_rng([seed, 1])
    goal = int(rng.integers(624))
    with httpx.Client(base_url=base, timeout=60.0,
                      headers={"Origin": base, **(headers or {})}) as client:
        try:
            if credentials is not None:
                sign_in(client, *credentials)
            session = client.post("/api/sessions", json={
                "frame": frame, "modality": "words", "seed": seed, "secret_goal": goal,
            }).raise_for_status().json()
            teacher = ScriptedTeacher(client, frame, goal, database=database, seed=seed)
        except httpx.HTTPError:
            session = None
        ready.wait()
        stop_at = time.perf_counter() + seconds
        if session is None:
            with lock:
                samples.append(Sample(0.0, False))
            return
        if think > 0:  # start spread over one think time, not all at once
            time.sleep(float(rng.uniform(0, think)))
        while time.perf_counter() < stop_at:
            try:
                response, took = teacher.answer(session)
                ok = response.status_code == 200
            except httpx.HTTPError:
                response, took, ok = None, 0.0, False
            sample = Sample(took, ok, server_timing(response.headers.get("server-timing"))
                            if ok else {})
            with lock:
                samples.append(sample)
            if ok:
                session = response.json()
            elif response is not None and response.status_code == 409:
                session = client.get(f"/api/sessions/{session['id']}").json()
            if think > 0:
                pause = float(rng.uniform(0.5, 1.5)) * think
                time.sleep(max(0.0, min(pause, stop_at - time.perf_counter())))


def run_load(base: str, database, *, teachers: int, think: float, seconds: float,
             seed: int = 0, server_pid: int | None = None,
             credentials: list[tuple[str, str]] | None = None,
             headers: dict | None = None) -> dict:
    """``teachers`` threads for ``seconds`` (after all have their session); the figures of
    their answers (and the CPU they cost the server ``server_pid`` and this client).
    ``credentials``: each teacher signs in with its own (name, password); else ``headers``
    (e.g. the owner's Bearer token) ride on every request."""
    from parlance.learner.planning import optimal_actions
    from parlance.learner.world import default_world

    optimal_actions(default_world())  # the teachers' planning, once, before the clock starts
    samples: list[Sample] = []
    lock = threading.Lock()
    ready = threading.Barrier(teachers + 1)
    threads = [threading.Thread(target=teach_for, args=(base, database), kwargs=dict(
        seconds=seconds, think=think, seed=seed * 10_000 + i, ready=ready, samples=samples,
        lock=lock, headers=headers,
        credentials=None if credentials is None else credentials[i % len(credentials)]))
        for i in range(teachers)]
    for t in threads:
        t.start()
    ready.wait()
    start = time.perf_counter()
    cpu = (cpu_seconds(server_pid), cpu_seconds(server_pid, tree=False), _own_cpu())
    for t in threads:
        t.join()
    wall = time.perf_counter() - start  # the run's seconds, plus the answers then in flight
    cpu = (cpu_seconds(server_pid) - cpu[0], cpu_seconds(server_pid, tree=False) - cpu[1],
           _own_cpu() - cpu[2])
    figures = summarise(samples, teachers=teachers, think=think, wall=wall)
    if figures["answers"]:
        per_answer = [round(c * 1000 / figures["answers"], 2) for c in cpu]
        if server_pid is not None:  # all its processes, and the HTTP process alone
            figures["server_cpu_ms_per_answer"] = per_answer[0]
            figures["http_process_cpu_ms_per_answer"] = per_answer[1]
        figures["client_cpu_ms_per_answer"] = per_answer[2]
    return figures


def cpu_seconds(pid: int | None, tree: bool = True) -> float:
    """User + system CPU seconds of a process (and its descendants) so far (Linux /proc)."""
    if pid is None:
        return 0.0
    total = 0
    for p in process_tree(pid) if tree else [pid]:
        try:
            fields = pathlib.Path(f"/proc/{p}/stat").read_text().rpartition(")")[2].split()
            total += int(fields[11]) + int(fields[12])  # utime, stime (fields 14, 15)
        except (OSError, IndexError, ValueError):
            pass
    return total / os.sysconf("SC_CLK_TCK")


def _own_cpu() -> float:
    t = os.times()
    return t.user + t.system


def summarise(samples: list[Sample], *, teachers: int, think: float, wall: float) -> dict:
    ok = [s for s in samples if s.ok]
    ms = np.array([s.seconds for s in ok]) * 1000.0
    figures = {
        "teachers": teachers, "think_s": think, "wall_s": round(wall, 2),
        "answers": len(ok), "errors": len(samples) - len(ok),
        "offered_per_s": round(teachers / think, 2) if think > 0 else None,
        "achieved_per_s": round(len(ok) / wall, 2),
    }
    if len(ms):
        figures.update({f"p{q}_ms": round(float(np.percentile(ms, q)), 1) for q in (50, 95, 99)})
        figures["max_ms"] = round(float(ms.max()), 1)
        where = {}
        for part in PARTS:
            values = np.array([s.parts.get(part, 0.0) for s in ok]) * 1000.0
            where[part] = {"median_ms": round(float(np.median(values)), 2),
                           "mean_ms": round(float(values.mean()), 2)}
        server = np.array([sum(s.parts.values()) for s in ok]) * 1000.0
        rest = ms - server
        where["http_and_client"] = {"median_ms": round(float(np.median(rest)), 2),
                                    "mean_ms": round(float(rest.mean()), 2)}
        figures["where"] = where
    return figures


def store_sessions(base: str, database, *, sessions: int, steps: int, seed: int,
                   clients: int = 2, headers: dict | None = None) -> None:
    """Fill the server with ``sessions`` taught sessions of ``steps`` answers (words and
    buttons), before the measured runs (their learners stay in the server's cache)."""
    def work(indices):
        with httpx.Client(base_url=base, timeout=60.0, headers=headers) as client:
            for i in indices:
                goal = int(np.random.default_rng([seed, 2, i]).integers(624))
                s = client.post("/api/sessions", json={
                    "frame": "feedback", "modality": "both", "seed": 50_000 + i,
                    "secret_goal": goal}).raise_for_status().json()
                ScriptedTeacher(client, "feedback", goal, database=database, press=True,
                                seed=i).teach(s, until=None, max_steps=steps)

    threads = [threading.Thread(target=work, args=(range(c, sessions, clients),))
               for c in range(clients)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()


def memory_of(pid: int) -> dict[str, float]:
    """Resident memory of a process and its descendants (worker processes), now and the sum
    of their peaks, in MB (Linux /proc)."""
    rss = peak = 0
    for p in process_tree(pid):
        try:
            for line in pathlib.Path(f"/proc/{p}/status").read_text().splitlines():
                key, _, value = line.partition(":")
                if key == "VmRSS":
                    rss += int(value.split()[0])
                elif key == "VmHWM":
                    peak += int(value.split()[0])
        except OSError:
            pass
    return {"rss_mb": round(rss / 1024.0, 1), "peak_rss_mb": round(peak / 1024.0, 1),
            "processes": len(process_tree(pid))}


def process_tree(pid: int) -> list[int]:
    """``pid`` and every process below it (Linux /proc: no third-party process library)."""
    out, todo = [], [pid]
    while todo:
        p = todo.pop()
        out.append(p)
        try:
            for task in pathlib.Path(f"/proc/{p}/task").iterdir():
                todo.extend(int(c) for c in (task / "children").read_text().split())
        except OSError:
            pass
    return out


def load_average() -> list[float]:
    return [round(v, 2) for v in os.getloadavg()]
