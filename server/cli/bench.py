"""`parlance bench server` (one teacher, answer after answer) and `parlance bench load` (many
teachers at once, `server.cli.loadbench`), each against a real `parlance serve` child process."""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import shlex
import sys
import tempfile

from parlance.server.cli.process import auth_headers, free_port, start_server, stop_server


def bench_command(args: argparse.Namespace) -> int:
    import httpx
    import numpy as np

    from parlance.server.cli.scripted import ScriptedTeacher
    from parlance.speech.database import SpeechDatabase, shipped_database_dir

    database = SpeechDatabase(shipped_database_dir())
    with tempfile.TemporaryDirectory(prefix="parlance-bench-") as tmp:
        port = free_port()
        proc, startup = start_server(pathlib.Path(tmp), port)
        try:
            with httpx.Client(base_url=f"http://127.0.0.1:{port}", timeout=60.0,
                              headers=auth_headers(proc)) as client:
                goal = 17
                session = client.post("/api/sessions", json={
                    "frame": "feedback", "modality": "words", "seed": 0, "secret_goal": goal,
                }).raise_for_status().json()
                teacher = ScriptedTeacher(client, "feedback", goal, database=database, seed=0)
                lesson = teacher.teach(session, until=None, max_steps=args.steps)
        finally:
            stop_server(proc)
    ms = np.array(lesson.seconds) * 1000.0
    figures = {
        "steps": len(ms),
        "p50_ms": round(float(np.median(ms)), 2),
        "p95_ms": round(float(np.percentile(ms, 95)), 2),
        "max_ms": round(float(ms.max()), 2),
        "last50_p95_ms": round(float(np.percentile(ms[-50:], 95)), 2),
        "startup_s": round(startup, 3),
        "final_confidence": round(float(lesson.last["belief"]["confidence"]), 4),
        "final_secret_p": round(float(lesson.last["secret_p"]), 4),
        "cpus": os.cpu_count(),
    }
    print(f"parlance bench server: {figures['steps']} answers through the HTTP API "
          "(feedback frame, words, recordings from the shipped speech database)")
    print(f"  instruction POST -> response: median {figures['p50_ms']:.1f} ms, "
          f"p95 {figures['p95_ms']:.1f} ms (target <= 150 ms), max {figures['max_ms']:.1f} ms, "
          f"p95 of the last 50 {figures['last50_p95_ms']:.1f} ms")
    print(f"  start-up until /api/config answers: {figures['startup_s']:.2f} s (target <= 10 s)")
    print(f"  after {figures['steps']} steps: confidence {figures['final_confidence']:.3f}, "
          f"p(secret goal) {figures['final_secret_p']:.3f}")
    if args.json:
        args.json.write_text(json.dumps(figures, indent=2) + "\n")
    return 0


def load_command(args: argparse.Namespace) -> int:
    """`parlance bench load`: see `server.cli.loadbench`."""
    from parlance.server.cli.loadbench import (
        load_average, make_accounts, memory_of, run_load, store_sessions, time_sign_ins,
    )
    from parlance.speech.database import SpeechDatabase, shipped_database_dir

    if min(args.teachers, args.saturation_clients, args.repeat) < 1 or args.seconds <= 0 \
            or args.saturation_seconds <= 0 or args.think < 0 or args.stored < 0:
        print("parlance bench load: counts must be at least 1 and times positive",
              file=sys.stderr)
        return 2
    database = SpeechDatabase(shipped_database_dir())
    figures: dict = {"cpus": os.cpu_count(), "workers": args.workers,
                     "load_before": load_average(), **code_version()}
    extra = ("--no-scene", "--workers", str(args.workers), *shlex.split(args.serve_args))
    if args.auth == "compare":
        return compare_auth(args, database, figures, extra)
    if args.auth == "off":
        extra = (*extra, "--auth", "off")
    figures["serve_args"] = list(extra)
    figures["auth"] = args.auth
    with tempfile.TemporaryDirectory(prefix="parlance-load-") as tmp:
        credentials = None
        if args.auth == "on":  # every teacher signs in with an account of their own
            credentials = make_accounts(pathlib.Path(tmp) / "data", args.teachers)
        port = free_port()
        if args.startup:  # a first start with an empty numba cache (as after an install)
            cache = {"NUMBA_CACHE_DIR": str(pathlib.Path(tmp) / "numba-cache")}
            startups = []
            for _ in range(2):
                proc, seconds = start_server(pathlib.Path(tmp) / "data", port, env=cache,
                                             extra=extra, timeout=600.0)
                startups.append(seconds)
                stop_server(proc)
            figures["startup_s"] = {"first": round(startups[0], 2), "later": round(startups[1], 2)}
        proc, figures["ready_s"] = start_server(pathlib.Path(tmp) / "data", port, extra=extra)
        base = f"http://127.0.0.1:{port}"
        who = dict(credentials=credentials, headers=None if credentials else auth_headers(proc))
        try:
            if credentials:
                figures["sign_in"] = time_sign_ins(base, credentials)
            figures["load"] = _median_runs([
                run_load(base, database, teachers=args.teachers, think=args.think,
                         seconds=args.seconds, seed=r, server_pid=proc.pid, **who)
                for r in range(args.repeat)])
            figures["saturation"] = _median_runs([
                run_load(base, database, teachers=args.saturation_clients, think=0.0,
                         seconds=args.saturation_seconds, seed=100 + r, server_pid=proc.pid,
                         **who)
                for r in range(args.repeat)])
            figures["memory"] = memory_of(proc.pid)
            if args.stored:
                # The reference for "with stored sessions" is measured just before storing them,
                # after the saturation runs: the machine's own drift over the minutes of a bench
                # (every part of an answer, decoding included, got 10-15 % slower late in a run)
                # is then not counted as the stored sessions' cost.
                figures["load_before_stored"] = _median_runs([
                    run_load(base, database, teachers=args.teachers, think=args.think,
                             seconds=args.seconds, seed=300 + r, server_pid=proc.pid, **who)
                    for r in range(args.repeat)])
                store_sessions(base, database, sessions=args.stored, steps=args.stored_steps,
                               seed=7, headers=auth_headers(proc))
                figures["stored"] = {"sessions": args.stored, "steps": args.stored_steps}
                figures["load_with_stored"] = _median_runs([
                    run_load(base, database, teachers=args.teachers, think=args.think,
                             seconds=args.seconds, seed=200 + r, server_pid=proc.pid, **who)
                    for r in range(args.repeat)])
                figures["memory_with_stored"] = memory_of(proc.pid)
        finally:
            stop_server(proc)
    figures["load_after"] = load_average()
    after = code_version()
    if after.get("commit") != figures.get("commit") or \
            after.get("changed_files") != figures.get("changed_files"):
        figures["code_after"] = after  # the checkout changed during the run
    _print_load(figures, args)
    if args.json:
        args.json.write_text(json.dumps(figures, indent=2) + "\n")
    return 0


def compare_auth(args: argparse.Namespace, database, figures: dict, extra: tuple) -> int:
    """`bench load --auth compare`: two servers, one asking who is asking (each teacher signs
    in with an account of their own) and one not (``--auth off``), loaded in turn (off, on,
    off, on, ...) so that the machine's drift falls on both; the p95 of on over off."""
    from parlance.server.cli.loadbench import load_average, make_accounts, run_load, time_sign_ins

    runs: dict[str, list] = {"off": [], "on": []}
    with tempfile.TemporaryDirectory(prefix="parlance-load-") as tmp:
        credentials = make_accounts(pathlib.Path(tmp) / "on", args.teachers)
        procs = {}
        try:
            for mode in ("off", "on"):
                port = free_port()
                procs[mode] = (start_server(pathlib.Path(tmp) / mode, port, extra=(
                    *extra, "--auth", mode))[0], f"http://127.0.0.1:{port}")
            figures["sign_in"] = time_sign_ins(procs["on"][1], credentials)
            for r in range(args.repeat):
                for mode in ("off", "on"):
                    proc, base = procs[mode]
                    runs[mode].append(run_load(
                        base, database, teachers=args.teachers, think=args.think,
                        seconds=args.seconds, seed=r, server_pid=proc.pid,
                        credentials=credentials if mode == "on" else None))
        finally:
            for proc, _ in procs.values():
                stop_server(proc)
    figures.update({"auth": "compare", "serve_args": list(extra), "load_after": load_average(),
                    "load_off": _median_runs(runs["off"]), "load_on": _median_runs(runs["on"])})
    ratios = [on["p95_ms"] / off["p95_ms"] for on, off in zip(runs["on"], runs["off"])]
    figures["p95_on_over_off"] = {"per_pair": [round(x, 3) for x in ratios],
                                  "median": round(float(sorted(ratios)[len(ratios) // 2]), 3),
                                  "of_medians": round(figures["load_on"]["p95_ms"]
                                                      / figures["load_off"]["p95_ms"], 3)}
    print(f"parlance bench load --auth compare: {args.teachers} teachers, think {args.think:g} s, "
          f"{args.seconds:g} s runs, --workers {args.workers}, {args.repeat} pairs (load average "
          f"before {figures['load_before']}, after {figures['load_after']}, {figures['cpus']} CPUs)")
    for mode in ("off", "on"):
        run = figures[f"load_{mode}"]
        print(f"  auth {mode}: p50 {run.get('p50_ms', 0):.1f} ms, p95 {run.get('p95_ms', 0):.1f} ms, "
              f"p99 {run.get('p99_ms', 0):.1f} ms, errors {run['errors']:.0f}, "
              f"{run['answers']:.0f} answers (median of {args.repeat})")
    q = figures["p95_on_over_off"]
    print(f"  p95 on / off: {q['of_medians']:.3f} (medians), per pair {q['per_pair']} "
          "(target <= 1.05)")
    si = figures["sign_in"]
    print(f"  sign-in (one at a time, {si['count']}): median {si['p50_ms']:.0f} ms, "
          f"p95 {si['p95_ms']:.0f} ms, max {si['max_ms']:.0f} ms (target <= 300 ms)")
    if args.json:
        args.json.write_text(json.dumps(figures, indent=2) + "\n")
    return 0


def code_version() -> dict:
    """The commit measured and the tracked files changed since (a shared checkout moves)."""
    import subprocess

    root = pathlib.Path(__file__).resolve().parent.parent
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root, text=True,
                              capture_output=True, timeout=10, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               cwd=root, text=True, capture_output=True, timeout=10,
                               check=True).stdout.split("\n")
    except (OSError, subprocess.SubprocessError):
        return {}
    return {"commit": head, "changed_files": [line[3:] for line in dirty if line.strip()]}


def _median_runs(runs: list[dict]) -> dict:
    """The median over repeated runs of every number (nested), and the runs themselves."""
    import numpy as np

    def merge(values):
        first = values[0]
        if isinstance(first, dict):
            return {k: merge([v[k] for v in values]) for k in first}
        if isinstance(first, (int, float)) and not isinstance(first, bool):
            return round(float(np.median(values)), 2)
        return first

    return {**merge(runs), "runs": runs}


def _print_load(f: dict, args: argparse.Namespace) -> None:
    def line(name: str, run: dict) -> None:
        print(f"  {name}: p50 {run.get('p50_ms', 0):.0f} ms, p95 {run.get('p95_ms', 0):.0f} ms, "
              f"p99 {run.get('p99_ms', 0):.0f} ms, errors {run['errors']:.0f}, "
              f"offered {run['offered_per_s'] or 0:.1f}/s, achieved {run['achieved_per_s']:.1f}/s "
              f"({run['answers']:.0f} answers in {run['wall_s']:.0f} s)")

    print(f"parlance bench load: {args.teachers} teachers, words, auth {args.auth}, think {args.think:g} s, "
          f"{args.seconds:g} s runs, --workers {args.workers}, median of {args.repeat} (load average before "
          f"{f['load_before']}, after {f['load_after']}, {f['cpus']} CPUs)")
    line("teachers", f["load"])
    where = f["load"].get("where", {})
    if where:
        print("  where a step's time goes (median ms): " + ", ".join(
            f"{k} {v['median_ms']:.1f}" for k, v in where.items()))
    sat = f["saturation"]
    print(f"  saturation, {args.saturation_clients} clients without pause: "
          f"{sat['achieved_per_s']:.1f} answers/s (p50 {sat.get('p50_ms', 0):.0f} ms, "
          f"errors {sat['errors']:.0f})")
    for name, run in (("teachers", f["load"]), ("saturation", sat)):
        print(f"  CPU per answer, {name}: server {run.get('server_cpu_ms_per_answer', 0):.1f} ms "
              f"(its HTTP process {run.get('http_process_cpu_ms_per_answer', 0):.1f}), this "
              f"client {run.get('client_cpu_ms_per_answer', 0):.1f} ms")
    print(f"  server memory (with its worker processes): {f['memory']}")
    if "sign_in" in f:
        si = f["sign_in"]
        print(f"  sign-in (one at a time, {si['count']}): median {si['p50_ms']:.0f} ms, "
              f"p95 {si['p95_ms']:.0f} ms (target <= 300 ms)")
    if "load_with_stored" in f:
        if "load_before_stored" in f:
            line("teachers again, just before storing", f["load_before_stored"])
        line(f"with {args.stored} stored sessions", f["load_with_stored"])
        if "load_before_stored" in f:
            ratio = f["load_with_stored"]["p95_ms"] / max(f["load_before_stored"]["p95_ms"], 1e-9)
            print(f"  p95 with the stored sessions / just before: {ratio:.2f}")
        print(f"  server memory with them: {f['memory_with_stored']}")
    if "startup_s" in f:
        print(f"  start-up until /api/config answers: first {f['startup_s']['first']:.1f} s "
              f"(empty numba cache), later {f['startup_s']['later']:.1f} s")
