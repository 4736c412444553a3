"""`parlance bench servers`: several `parlance serve` processes on one PostgreSQL database, and
simulated teachers who answer each time through a randomly chosen one (what a reverse proxy
without session affinity does), against one server on SQLite in the same run for comparison.

Each teacher is a thread (feedback frame, recorded words from the shipped speech database, a
think time between answers, `server.cli.loadbench`'s pacing). After every run the store is
checked: every acknowledged answer is stored with the confidence the teacher was told (none
lost), and every session's belief as a server serves it equals a fresh replay of its stored
steps in this process. A last run SIGKILLs one server ``--kills`` times while the teachers go
on (each time it is started again on its port): the teachers' answers through the other server
must all succeed, and nothing acknowledged by either may be lost.

Every request carries the token of the URL the last server printed (`process.auth_headers`):
sign-in state is in the shared database, so the other servers accept it too.

Without ``--database`` a throwaway cluster is started in a temporary directory
(`server.cli.pgcluster`, fsync on). Everything runs on loopback and every loop is bounded.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import signal
import sys
import tempfile
import threading
import time
from collections import Counter
from typing import TYPE_CHECKING

from parlance.server.cli.process import auth_headers, free_port, start_server, stop_server

# httpx, numpy and the teachers are imported where used: `parlance --help` stays instant
if TYPE_CHECKING:
    from parlance.server.cli.loadbench import Sample

KILL_RUN_LIMIT_S = 900.0
"""The kill run stops after this long even if its kills are not all done."""


def register(bench) -> None:
    b = bench.add_parser(
        "servers", help="several servers on one PostgreSQL, teachers spread over them",
        description="Start --servers `parlance serve` processes on one PostgreSQL database and "
        "one on SQLite; let N simulated teachers answer, each answer through a randomly chosen "
        "server; check that nothing acknowledged was lost and every belief equals a replay of "
        "the stored steps; then SIGKILL one server --kills times during the load.",
    )
    b.add_argument("--servers", type=int, default=2, help="servers on PostgreSQL (default: 2)")
    b.add_argument("--database", metavar="URL",
                   help="an empty PostgreSQL database (default: a throwaway cluster)")
    b.add_argument("--teachers", type=int, default=40, help="teachers at once (default: 40)")
    b.add_argument("--think", type=float, default=2.0,
                   help="mean seconds between a response and the next answer (default: 2)")
    b.add_argument("--seconds", type=float, default=20.0, help="length of a run (default: 20)")
    b.add_argument("--repeat", type=int, default=3, help="runs of each kind (default: 3)")
    b.add_argument("--workers", type=int, default=1,
                   help="--workers of each PostgreSQL server (default: 1)")
    b.add_argument("--sqlite-workers", type=int, default=2,
                   help="--workers of the SQLite server (default: 2, `parlance serve`'s here)")
    b.add_argument("--kills", type=int, default=10,
                   help="SIGKILLs of one server in the last run (default: 10; 0: no such run)")
    b.add_argument("--pg-restarts", type=int, default=0, metavar="N",
                   help="then a run where the bench's PostgreSQL crashes and restarts N times "
                        "(each down 3 s) under the load (default: 0, no such run)")
    b.add_argument("--json", type=pathlib.Path, help="also write the figures to this JSON file")
    b.set_defaults(func=servers_command)


class Fleet:
    """The servers on one database, each on its own port, each killable and restartable."""

    def __init__(self, n: int, database: str, workers: int, root: pathlib.Path):
        self.extra = ("--no-scene", "--workers", str(workers), "--database", database)
        self.root = root
        self.ports = [free_port() for _ in range(n)]
        self.bases = [f"http://127.0.0.1:{p}" for p in self.ports]
        self.procs = [self._start(i) for i in range(n)]
        self.up = [True] * n
        """Which servers the teachers may choose: as a reverse proxy's health check would, a
        server is taken out just before it is killed and put back once it answers again (the
        answers in flight when it dies are the ones that test the store)."""

    def _start(self, i: int):
        proc, _ = start_server(self.root / f"server-{i}", self.ports[i], extra=self.extra,
                               timeout=300.0)
        return proc

    def choose(self, rng) -> int:
        live = [i for i, up in enumerate(self.up) if up] or list(range(len(self.up)))
        return live[int(rng.integers(len(live)))]

    def kill(self, i: int) -> None:
        self.up[i] = False
        os.kill(self.procs[i].pid, signal.SIGKILL)
        self.procs[i].wait()

    def restart(self, i: int) -> None:
        self.procs[i] = self._start(i)
        self.up[i] = True

    @property
    def headers(self) -> dict[str, str]:
        """Signed in as the owner, through the last server (never the one killed)."""
        return auth_headers(self.procs[-1])

    def cpu(self) -> float:
        from parlance.server.cli.loadbench import cpu_seconds

        return sum(cpu_seconds(p.pid) for p in self.procs)

    def stop(self) -> None:
        for proc in self.procs:
            stop_server(proc)


class Run:
    """What the teachers of one run did: samples by server, acknowledged answers, sessions."""

    def __init__(self):
        self.lock = threading.Lock()
        self.samples: list[tuple[int, Sample]] = []
        self.failures: Counter = Counter()  # (server, what) -> count
        self.acknowledged: list[tuple[str, int, float]] = []
        self.sessions: list[str] = []

    def add(self, server: int, sample: Sample, what: str | None = None) -> None:
        with self.lock:
            self.samples.append((server, sample))
            if what is not None:
                self.failures[server, what] += 1


def teacher(fleet: Fleet, speech, run: Run, *, think: float, seed: int, ready: threading.Barrier,
            stop: threading.Event) -> None:
    """Create a session through a random server, then answer through a random server each time;
    after a failed answer, read the session again (through the next chosen server) first."""
    import httpx
    import numpy as np

    from parlance.server.cli.loadbench import Sample, server_timing
    from parlance.server.cli.scripted import ScriptedTeacher

    rng = np.random.default_rng([seed, 1])
    goal = int(rng.integers(624))
    clients = [httpx.Client(base_url=b, timeout=30.0, headers=fleet.headers) for b in fleet.bases]
    session = None
    try:
        for k in rng.permutation(len(clients)):
            try:
                session = clients[k].post("/api/sessions", json={
                    "frame": "feedback", "modality": "words", "seed": seed, "secret_goal": goal,
                }).raise_for_status().json()
                break
            except httpx.HTTPError:
                continue
        scripted = ScriptedTeacher(clients[0], "feedback", goal, database=speech, seed=seed)
        if session is not None:
            with run.lock:
                run.sessions.append(session["id"])
        ready.wait()
        if session is None:
            run.add(-1, Sample(0.0, False), "create")
            return
        stop.wait(float(rng.uniform(0, think)))
        stale = False
        while not stop.is_set():
            k = fleet.choose(rng)
            scripted.client = clients[k]
            if stale:
                try:
                    session = clients[k].get(f"/api/sessions/{session['id']}").raise_for_status().json()
                    stale = False
                except httpx.HTTPError:
                    stop.wait(0.2)
                    continue
            try:
                response, took = scripted.answer(session)
            except httpx.HTTPError as exc:
                run.add(k, Sample(0.0, False), type(exc).__name__)
                stale = True
            else:
                if response.status_code == 200:
                    session = response.json()
                    run.add(k, Sample(took, True, server_timing(response.headers.get("server-timing"))))
                    with run.lock:
                        run.acknowledged.append((session["id"], session["step"],
                                                 session["belief"]["confidence"]))
                else:
                    run.add(k, Sample(took, False), str(response.status_code))
                    stale = True
            stop.wait(float(rng.uniform(0.5, 1.5)) * think)
    finally:
        for c in clients:
            c.close()


def run_fleet(fleet: Fleet, speech, *, teachers: int, think: float, seconds: float, seed: int,
              kills: int = 0, victim: int = 0, disrupt=None) -> tuple[dict, Run]:
    """One run: ``seconds`` of teaching, or as long as ``kills`` SIGKILLs and restarts of
    server ``victim`` take, or as ``disrupt(stop, run)`` takes (it returns more figures)."""
    import numpy as np

    from parlance.server.cli.loadbench import summarise

    run, stop = Run(), threading.Event()
    ready = threading.Barrier(teachers + 1)
    threads = [threading.Thread(target=teacher, args=(fleet, speech, run), kwargs=dict(
        think=think, seed=seed * 10_000 + i, ready=ready, stop=stop), daemon=True)
        for i in range(teachers)]
    for t in threads:
        t.start()
    ready.wait()
    start, cpu = time.perf_counter(), fleet.cpu()
    restarts: list[float] = []
    extra: dict = {}
    try:
        if kills:
            rng = np.random.default_rng([seed, 2])
            for _ in range(kills):
                if time.perf_counter() - start > KILL_RUN_LIMIT_S:
                    break
                stop.wait(float(rng.uniform(1.0, 3.0)))
                fleet.kill(victim)
                t0 = time.perf_counter()
                fleet.restart(victim)
                restarts.append(round(time.perf_counter() - t0, 2))
            stop.wait(3.0)
        elif disrupt is not None:
            extra = disrupt(stop, run)
        else:
            stop.wait(seconds)
    finally:
        stop.set()  # the teachers stop even if the run is interrupted
    for t in threads:
        t.join()
    wall = time.perf_counter() - start
    cpu = fleet.cpu() - cpu  # (a killed server's CPU is lost: a lower bound in the kill run)
    figures = summarise([s for _, s in run.samples], teachers=teachers, think=think, wall=wall)
    per_server = {}
    for k in range(len(fleet.bases)):
        mine = [s for server, s in run.samples if server == k]
        per_server[k] = {"answers": sum(s.ok for s in mine),
                         "errors": sum(not s.ok for s in mine),
                         "failures": {what: n for (server, what), n in run.failures.items()
                                      if server == k}}
    figures["servers"] = per_server
    failed = [s.seconds for _, s in run.samples if not s.ok and s.seconds > 0]
    figures["failed_max_ms"] = round(max(failed, default=0.0) * 1000, 1)  # how long a refusal took
    if disrupt is not None:
        figures.update(extra)
    if figures["answers"]:
        figures["server_cpu_ms_per_answer"] = round(cpu * 1000 / figures["answers"], 2)
    if kills:
        figures["kills"] = len(restarts)
        figures["restart_s"] = restarts
    return figures, run


def check(url: str, run: Run, bases: list[str], headers: dict[str, str]) -> dict:
    """Nothing acknowledged lost; every session's belief, as the servers serve it, equal to a
    replay of its stored steps by a fresh learner here."""
    import httpx

    from parlance.server.teaching.service import TeachingService
    from parlance.sessions import SessionStore

    with SessionStore("unused", database=url, pool_size=2) as store:
        histories = {sid: store.history(sid) for sid in run.sessions}
        lost = sum(1 for sid, step, confidence in run.acknowledged
                   if len(histories[sid]) < step or histories[sid][step - 1][1] != confidence)
        service = TeachingService(store, extractor=None)
        differ, worst = 0, 0.0
        for i, sid in enumerate(run.sessions):
            replay = service.get(sid).belief
            served = httpx.get(f"{bases[i % len(bases)]}/api/sessions/{sid}", headers=headers,
                               timeout=30.0)
            served = served.raise_for_status().json()["belief"]
            same_goals = [g.goal.index for g in replay.top] == [g["goal"]["index"] for g in served["top"]]
            gap = max(abs(g.p - h["p"]) / max(g.p, 1e-300) for g, h in zip(replay.top, served["top"]))
            worst = max(worst, gap)
            differ += not same_goals or gap > 1e-6
    return {"acknowledged": len(run.acknowledged), "lost": lost, "sessions": len(run.sessions),
            "beliefs_unlike_replay": differ, "max_relative_gap": float(f"{worst:.3g}")}


def servers_command(args: argparse.Namespace) -> int:
    from parlance.server.cli.bench import _median_runs, code_version
    from parlance.server.cli.loadbench import load_average, run_load
    from parlance.speech.database import SpeechDatabase, shipped_database_dir

    if min(args.servers, args.teachers, args.repeat) < 1 or args.seconds <= 0 or args.think < 0 \
            or args.kills < 0:
        print("parlance bench servers: counts must be at least 1 and times positive",
              file=sys.stderr)
        return 2
    speech = SpeechDatabase(shipped_database_dir())
    figures: dict = {"cpus": os.cpu_count(), "servers": args.servers, "workers": args.workers,
                     "sqlite_workers": args.sqlite_workers, "load_before": load_average(),
                     **code_version()}
    cluster = None
    with tempfile.TemporaryDirectory(prefix="parlance-servers-") as tmp:
        root = pathlib.Path(tmp)
        url = args.database
        if url is None:
            from parlance.server.cli.pgcluster import TemporaryCluster

            cluster = TemporaryCluster(durable=True).start()
            url = cluster.create_database("parlance_bench")
        fleet = sqlite = None
        try:
            fleet = Fleet(args.servers, url, args.workers, root)
            sqlite_port = free_port()
            sqlite, _ = start_server(root / "sqlite", sqlite_port, timeout=300.0, extra=(
                "--no-scene", "--workers", str(args.sqlite_workers)))
            runs, checks, references = [], [], []
            for r in range(args.repeat):  # alternated, so that both see the same machine
                references.append(run_load(f"http://127.0.0.1:{sqlite_port}", speech,
                                           teachers=args.teachers, think=args.think,
                                           seconds=args.seconds, seed=500 + r,
                                           server_pid=sqlite.pid, headers=auth_headers(sqlite)))
                result, run = run_fleet(fleet, speech, teachers=args.teachers, think=args.think,
                                        seconds=args.seconds, seed=r)
                runs.append(result)
                checks.append(check(url, run, fleet.bases, fleet.headers))
            figures["postgresql"] = _median_runs(runs)
            figures["postgresql_checks"] = checks
            figures["sqlite_one_server"] = _median_runs(references)
            if args.kills:
                result, run = run_fleet(fleet, speech, teachers=args.teachers, think=args.think,
                                        seconds=args.seconds, seed=900, kills=args.kills)
                figures["kill_run"] = {**result, "check": check(url, run, fleet.bases,
                                                                fleet.headers)}
            if args.pg_restarts and cluster is not None:
                from parlance.server.cli.pgcluster import crashing

                result, run = run_fleet(fleet, speech, teachers=args.teachers, think=args.think,
                                        seconds=args.seconds, seed=950,
                                        disrupt=crashing(cluster, args.pg_restarts, seed=950))
                figures["pg_restart_run"] = {**result, "check": check(url, run, fleet.bases,
                                                                      fleet.headers)}
        finally:
            if sqlite is not None:
                stop_server(sqlite)
            if fleet is not None:
                fleet.stop()
            if cluster is not None:
                cluster.cleanup()
    figures["load_after"] = load_average()
    _print(figures, args)
    if args.json:
        args.json.write_text(json.dumps(figures, indent=2) + "\n")
    return 0


def _print(f: dict, args: argparse.Namespace) -> None:
    def line(name: str, run: dict) -> None:
        print(f"  {name}: p50 {run.get('p50_ms', 0):.0f} ms, p95 {run.get('p95_ms', 0):.0f} ms, "
              f"p99 {run.get('p99_ms', 0):.0f} ms, errors {run['errors']:.0f}, "
              f"{run['answers']:.0f} answers in {run['wall_s']:.0f} s "
              f"({run['achieved_per_s']:.1f}/s), server CPU "
              f"{run.get('server_cpu_ms_per_answer', 0):.1f} ms per answer")

    def by_server(run: dict) -> None:
        for i, s in run["servers"].items():
            print(f"    server {i}: {s['answers']} answers, {s['errors']} errors {s['failures']}")
        c = run["check"]
        print(f"    {c['acknowledged']} acknowledged, {c['lost']} lost; "
              f"{c['sessions'] - c['beliefs_unlike_replay']} of {c['sessions']} beliefs equal "
              f"to a replay")

    print(f"parlance bench servers: {args.teachers} teachers, words, think {args.think:g} s, "
          f"{args.seconds:g} s runs, median of {args.repeat} (load average before "
          f"{f['load_before']}, after {f['load_after']}, {f['cpus']} CPUs)")
    line(f"{args.servers} servers on PostgreSQL (--workers {args.workers} each), a random "
         "server per answer", f["postgresql"])
    for i, c in enumerate(f["postgresql_checks"]):
        print(f"    run {i}: {c['acknowledged']} acknowledged, {c['lost']} lost; "
              f"{c['sessions'] - c['beliefs_unlike_replay']} of {c['sessions']} beliefs equal to "
              f"a replay (largest relative gap {c['max_relative_gap']:g})")
    line(f"1 server on SQLite (--workers {args.sqlite_workers}), same run", f["sqlite_one_server"])
    ratio = f["postgresql"].get("p95_ms", 0) / max(f["sqlite_one_server"].get("p95_ms", 0), 1e-9)
    print(f"  p95 PostgreSQL servers / SQLite server: {ratio:.2f}")
    if "kill_run" in f:
        k = f["kill_run"]
        print(f"  kill run: {k['kills']} SIGKILLs of server 0 (restarts took {k['restart_s']} s)")
        line("  all answers", k)
        by_server(k)
    if "pg_restart_run" in f:
        k = f["pg_restart_run"]
        print(f"  PostgreSQL restart run: {k['pg_restarts']} crashes, each down {k['down_s']} s; "
              f"the slowest refusal {k['failed_max_ms']:.0f} ms; {k['answers_after_last_restart']} "
              "answers acknowledged after the last restart")
        line("  all answers", k)
        by_server(k)
