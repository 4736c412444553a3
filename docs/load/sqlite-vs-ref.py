"""Issue 23's "SQLite behaviour and figures unchanged": `parlance bench load` of this checkout
against the same bench of a reference commit, alternated in one session so that both see the
same machine.

    git worktree add /tmp/parlance-ref 0e60e30
    python docs/load/sqlite-vs-ref.py /tmp/parlance-ref OUT_DIR [PAIRS]

The reference (0e60e30, before the store's backends) had no sign-in, so this checkout runs
`--auth off`: the comparison is the store and the learner host, not the cost of sign-in (that
is `bench load --auth compare`, docs/load/README.md). Each side runs its own `bench load
--repeat 1` (its own server, its own load generator) PAIRS times, alternated; OUT_DIR gets
every run's JSON and the medians' ratios are printed.
"""

from __future__ import annotations

import json
import os
import pathlib
import statistics
import subprocess
import sys

FIGURES = (("load", "p50_ms"), ("load", "p95_ms"), ("load", "p99_ms"), ("load", "server_cpu_ms_per_answer"),
           ("saturation", "achieved_per_s"))


def bench(side: str, ref: pathlib.Path, out: pathlib.Path) -> dict:
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    if side == "ref":  # the flat layout of the time: `server.cli` on PYTHONPATH
        command = [sys.executable, "-m", "server.cli", "bench", "load"]
        env["PYTHONPATH"] = str(ref)
        cwd = ref
    else:
        command = [sys.executable, "-m", "parlance.server.cli", "bench", "load", "--auth", "off"]
        cwd = pathlib.Path(__file__).resolve().parents[2]
    subprocess.run(command + ["--repeat", "1", "--json", str(out)], check=True, env=env, cwd=cwd)
    return json.loads(out.read_text())


def main(ref: str, out_dir: str, pairs: int = 3) -> None:
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    runs: dict[str, list[dict]] = {"ref": [], "this": []}
    for i in range(pairs):
        for side in ("ref", "this") if i % 2 == 0 else ("this", "ref"):
            runs[side].append(bench(side, pathlib.Path(ref), out / f"{side}-{i}.json"))
    for section, figure in FIGURES:
        values = {side: [r[section][figure] for r in rs] for side, rs in runs.items()}
        ratio = statistics.median(values["this"]) / statistics.median(values["ref"])
        print(f"{section} {figure}: this {values['this']} ref {values['ref']}, ratio of medians {ratio:.3f}")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], *(int(a) for a in sys.argv[3:4]))
