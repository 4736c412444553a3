"""The closed loop, run by run: each case with ``--em-restart`` (or VARIANT's option) against the committed default's
same runs (docs/results/calibration/targets/CASE-runs.csv: run i has the same start, goal and
words; the moves differ once the beliefs do).

    python docs/results/calibration/restart/paired.py [CASE ...] > docs/results/calibration/restart/paired.md
    VARIANT=gate RESTART_DIR=docs/results/calibration/gate/targets python docs/results/calibration/restart/paired.py

Per case, over the runs in both: median answers to q(ξ*) > 0.9 (never: after every answer) and
the paired difference of medians, precision at 0.9 (pooled), flips, runs confidently wrong, mean
q(ξ*) at answer 100, each with a bootstrap 5-95 % interval (runs resampled in pairs, 2000 times,
seed 1218), and the runs that flip in one and not the other.
"""

from __future__ import annotations

import csv
import os
import pathlib
import sys

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
DEFAULT = HERE.parent / "targets"
RESTART = pathlib.Path(os.environ.get("RESTART_DIR", HERE / "targets"))   # RESTART_DIR: CSVs not committed yet
VARIANT = os.environ.get("VARIANT", "restart")   # the cases' prefix: restart, gate or both (their options below)
OPTION = {"restart": "--em-restart", "gate": "--units-gate 2", "both": "--em-restart --units-gate 2"}.get(VARIANT, VARIANT)
CASES = ("mistakes20", "mistakes10", "feedback", "guidance", "words3", "words6")
RESAMPLES = 2000


def runs(path: pathlib.Path) -> dict[int, dict]:
    with open(path) as f:
        return {int(r["run"]): r for r in csv.DictReader(f)}


def columns(rows: list[dict]) -> dict[str, np.ndarray]:
    n = np.array([int(r["answers"]) for r in rows])
    to = np.array([int(r["to_0.9"]) if r["to_0.9"] else int(r["answers"]) + 1 for r in rows], float)
    return {"to": to, "never": np.array([not r["to_0.9"] for r in rows]), "answers": n,
            "conf": np.array([int(r["confident_steps"]) for r in rows], float),
            "right": np.array([int(r["confident_right"]) for r in rows], float),
            "flip": np.array([int(r["flip"]) for r in rows], float),
            "wrong": np.array([int(r["confidently_wrong"]) for r in rows], float),
            "q100": np.array([float(r["q_true_100"]) if r["q_true_100"] else np.nan for r in rows])}


STATS = {"median to 0.9": lambda c, i: np.median(c["to"][i]),
         "precision at 0.9": lambda c, i: c["right"][i].sum() / max(c["conf"][i].sum(), 1),
         "flips": lambda c, i: c["flip"][i].sum(),
         "runs confidently wrong": lambda c, i: c["wrong"][i].sum(),
         "mean q(ξ*) at 100": lambda c, i: np.nanmean(c["q100"][i])}


def compare(case: str) -> list[str]:
    old_path, new_path = DEFAULT / f"{case}-runs.csv", RESTART / f"{VARIANT}-{case}-runs.csv"
    if not (old_path.exists() and new_path.exists()):
        return []
    old, new = runs(old_path), runs(new_path)
    common = sorted(set(old) & set(new))
    assert all((old[i]["start"], old[i]["goal"]) == (new[i]["start"], new[i]["goal"]) for i in common), case
    a, b = columns([old[i] for i in common]), columns([new[i] for i in common])
    rng = np.random.default_rng(1218)
    boots = rng.integers(len(common), size=(RESAMPLES, len(common)))
    lines = [f"## {case}: {len(common)} runs (runs {common[0]}-{common[-1]}), default vs {OPTION}", "",
             f"| measure | default | 5-95 % | {OPTION} | 5-95 % | {VARIANT} - default | 5-95 % |", "|---|---|---|---|---|---|---|"]
    everyone = np.arange(len(common))
    for name, f in STATS.items():
        va, vb = f(a, everyone), f(b, everyone)
        ba = np.array([f(a, i) for i in boots])
        bb = np.array([f(b, i) for i in boots])
        d = bb - ba
        q = lambda x: (np.quantile(x, 0.05), np.quantile(x, 0.95))
        fmt = (lambda v: f"{v:.4f}") if "precision" in name or "q(" in name else (lambda v: f"{v:g}")
        lines.append(f"| {name} | {fmt(va)} | [{fmt(q(ba)[0])}, {fmt(q(ba)[1])}] | {fmt(vb)} | "
                     f"[{fmt(q(bb)[0])}, {fmt(q(bb)[1])}] | {fmt(vb - va)} | [{fmt(q(d)[0])}, {fmt(q(d)[1])}] |")
    only_old = [common[i] for i in np.flatnonzero((a["flip"] > 0) & (b["flip"] == 0))]
    only_new = [common[i] for i in np.flatnonzero((a["flip"] == 0) & (b["flip"] > 0))]
    both = [common[i] for i in np.flatnonzero((a["flip"] > 0) & (b["flip"] > 0))]
    diff = b["to"] - a["to"]
    lines += ["", f"Answers to 0.9, run by run: earlier {int((diff < 0).sum())}, later {int((diff > 0).sum())}, "
              f"same {int((diff == 0).sum())}; never reached: default {int(a['never'].sum())}, {VARIANT} {int(b['never'].sum())}.",
              f"Flips in the default only: runs {only_old or 'none'}; with {OPTION} only: {only_new or 'none'}; "
              f"in both: {both or 'none'}.", ""]
    return lines


def main(argv: list[str]) -> int:
    out = [f"# `{OPTION}` against the default, the same closed-loop runs", "",
           "Made by `python docs/results/calibration/restart/paired.py` from the committed per-run CSVs.", ""]
    for case in argv or CASES:
        out += compare(case)
    print("\n".join(out))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
