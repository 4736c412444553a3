"""The store alone on SQLite, one commit against another: the store calls of one answer (the
session read three times, the step recorded, the history read) in a loop, each side in its own
process importing its own checkout (as docs/load/sqlite-vs-ref.py runs them), alternated for
several rounds; microseconds per answer, medians and their ratio. No server, no learner: what
`bench load`'s comparison cannot separate from the rest of an answer.

    python docs/load/sqlite-store-calls.py 643970d --this e0d4e3b [--rounds 5] [--steps 300]
"""

from __future__ import annotations

import argparse
import importlib.util
import pathlib
import statistics
import subprocess
import sys

_spec = importlib.util.spec_from_file_location(
    "sqlite_vs_ref", pathlib.Path(__file__).with_name("sqlite-vs-ref.py"))
sqlite_vs_ref = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(sqlite_vs_ref)

TIMED = r'''
import statistics, sys, tempfile, time
import numpy as np
{imports}
steps = int(sys.argv[1])
with tempfile.TemporaryDirectory() as d, SessionStore(d) as store:
    blocks, signal, audio = [], np.arange(20, dtype=float), bytes(range(256)) * 80
    for k in range(5):
        r = store.create(frame="feedback", modality="words", seed=1, start_state=10,
                         pending=Pending(10, 1, 11))
        t0 = time.perf_counter()
        for n in range(steps):
            store.get(r.id); store.get(r.id); store.get(r.id)
            r = store.record_step(r.id, NewStep(
                n=n, previous_state=11, action=0, state=10, button=None, signal=signal,
                audio=audio, audio_type="audio/flac", time=1000.0 + n, confidence=0.5,
                secret_p=None), Pending(10, 1, 11))
            store.history(r.id)
        blocks.append((time.perf_counter() - t0) / steps * 1e6)
    print(statistics.median(blocks))
'''


def timed(side, steps: int, nice: int) -> float:
    package = "sessions" if side.flat else "parlance.sessions"
    code = TIMED.format(imports=f"from {package} import NewStep, Pending, SessionStore")
    command = [sys.executable, "-c", code, str(steps)]
    if nice:
        command = ["nice", "-n", str(nice), *command]
    done = subprocess.run(command, env=side.env, cwd=side.folder, check=True,
                          capture_output=True, text=True)
    return float(done.stdout.strip())


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("ref", help="the reference: a commit or a checkout's directory")
    p.add_argument("--this", default=str(sqlite_vs_ref.HERE), help="default: this checkout")
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--steps", type=int, default=300, help="answers per timed block")
    p.add_argument("--nice", type=int, default=0)
    args = p.parse_args()
    sides = {name: sqlite_vs_ref.Side(name, sqlite_vs_ref.checkout(where))
             for name, where in (("ref", args.ref), ("this", args.this))}
    times: dict[str, list[float]] = {"ref": [], "this": []}
    for i in range(args.rounds):
        for name in ("ref", "this") if i % 2 == 0 else ("this", "ref"):
            times[name].append(round(timed(sides[name], args.steps, args.nice), 1))
    ratio = statistics.median(times["this"]) / statistics.median(times["ref"])
    print(f"store calls of one answer on SQLite, µs (median of 5 blocks of {args.steps}), "
          f"{args.rounds} rounds alternated:")
    print(f"  ref {sides['ref'].commit}: {times['ref']}")
    print(f"  this {sides['this'].commit}: {times['this']}")
    print(f"  this / ref, ratio of medians: {ratio:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
