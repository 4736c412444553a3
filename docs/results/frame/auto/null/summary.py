"""The null prior's table from fixed.py's JSON lines (nothing is rerun); bootstrap 5-95 % over
runs (2,000 resamples, seed 0), the known and inferred runs resampled together (paired).

    python docs/results/frame/auto/null/summary.py [FOLDER]   # identical-*.jsonl, closed-*.jsonl

The known frame's answers to q(xi*) > 0.9 are those of ../runs.csv (the same runs: start,
goal, words).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1]))
from frame_checks import first_above, read_runs  # noqa: E402

FRAMES = ("feedback", "guidance")
B = 2000
STEPS = 100  # answers a closed-loop run (parlance experiment frame)


def lines(path: Path) -> list[dict]:
    return [json.loads(s) for s in path.read_text().splitlines() if s.strip()]


def interval(stat, n: int, rng) -> tuple[float, float]:
    values = np.array([stat(rng.integers(0, n, n)) for _ in range(B)])
    return tuple(np.percentile(values[np.isfinite(values)], [5, 95]))


def priors_of(rows: list[dict]) -> list[str]:
    return [k for k in rows[0] if k[:1].isdigit()]


def crit(row: dict, name: str) -> float:
    return float(row[f"crit_{name}"])


def clopper_pearson_upper(k: int, n: int, level: float = 0.95) -> float:
    from scipy.stats import beta

    return 1.0 if k == n else float(beta.ppf(level, k + 1, n - k))


def identical(folder: Path) -> None:
    data = {t: lines(folder / f"identical-{t}.jsonl") for t in FRAMES if (folder / f"identical-{t}.jsonl").exists()}
    if not data:
        return
    runs = {t: len(v) for t, v in data.items()}
    n = sum(runs.values())
    print(f"Identical words (separation 0), runs: {runs}")
    print("| null prior | runs with a frame > 0.9: feedback / guidance teacher | of all (one-sided 95 % upper) | "
          "20 runs a teacher pass (both) | first 20 a teacher | runs with a task > 0.9 | highest q(frame) | highest q(task) |")
    print("|---|---|---|---|---|---|---|---|")
    for p in priors_of(next(iter(data.values()))):
        lo = np.log(float(p) / (1 - float(p)))
        frame = {t: [max(r[p]["max_f"].values()) for r in rows] for t, rows in data.items()}
        task = {t: [r[p]["max_top"] for r in rows] for t, rows in data.items()}
        k = {t: sum(v > 0.9 for v in frame[t]) for t in data}
        for t, rows in data.items():  # the closed form agrees with the rescored belief
            assert k[t] == sum(crit(r, "frame") > lo for r in rows), (p, t)
        k20 = {t: sum(v > 0.9 for v in frame[t][:20]) for t in data}
        kt = sum(sum(v > 0.9 for v in task[t]) for t in data)
        share = sum(k.values()) / n
        both = np.prod([(1 - k[t] / runs[t]) ** 20 for t in data])
        print(f"| {p} | {' / '.join(str(k[t]) for t in data)} | {sum(k.values())}/{n} = {share:.2%} "
              f"(<= {clopper_pearson_upper(sum(k.values()), n):.2%}) | {both:.0%} | "
              f"{' / '.join(str(k20[t]) for t in data)} | {kt} | "
              f"{max(max(v) for v in frame.values()):.3f} | {max(max(v) for v in task.values()):.3f} |")
    every = sorted((crit(r, "frame"), t, r["run"]) for t, rows in data.items() for r in rows)[::-1]
    print("\nThe runs whose frame claim needs the highest null prior to go (p* = the prior below "
          "which some frame passes 0.9 at some answer; a task's in brackets):")
    tasks = {(t, r["run"]): crit(r, "task") for t, rows in data.items() for r in rows}
    p_of = lambda c: 1 / (1 + np.exp(-c))  # noqa: E731
    print(", ".join(f"{t} {r}: {p_of(c):.4f} ({p_of(tasks[t, r]):.3f})" for c, t, r in every[:12]))


def closed(folder: Path) -> None:
    data = {t: lines(folder / f"closed-{t}.jsonl") for t in FRAMES if (folder / f"closed-{t}.jsonl").exists()}
    if not data:
        return
    runs_csv = read_runs(HERE.parent / "runs.csv")
    rng = np.random.default_rng(0)
    print("\nClosed-loop histories of the null prior 0.5 learner, rescored (runs: "
          + ", ".join(f"{t} {len(v)}" for t, v in data.items()) + ")")
    for t, rows in data.items():  # fixed.py writes q_goal_own; the committed files leave it out
        n = len(rows)
        if "q_goal_own" not in rows[0]:
            continue
        own = np.array([r["q_goal_own"] for r in rows])
        stored = runs_csv[f"{t}, frame inferred: q(ξ*)"][:n]
        print(f"{t}: the steps' own q(xi*) against runs.csv: max |diff| {np.abs(own - stored).max():.2g}")
    print("| teacher | null prior | median to q(ξ*) > 0.9, inferred / known (5-95 %) | q(true frame) >= 0.99 by 60 "
          "(5-95 %) | wrong task q >= 0.9 after answer 10 (5-95 %), runs | runs with the wrong frame > 0.9 |")
    print("|---|---|---|---|---|---|")
    for t, rows in data.items():
        n = len(rows)
        known = first_above(runs_csv[f"{t}, frame known: q(ξ*)"][:n], 0.9)
        for p in priors_of(rows):
            inf = np.array([np.inf if r[p]["first_goal"] is None else r[p]["first_goal"] for r in rows], float)
            fr = np.array([np.inf if r[p]["first_frame"] is None else r[p]["first_frame"] for r in rows], float)
            wrong = np.array([r[p]["wrong_after10"] for r in rows], float)
            steps = STEPS - 10
            ratio = lambda i: np.median(inf[i]) / np.median(known[i])  # noqa: E731
            lo, hi = interval(ratio, n, rng)
            by60 = fr <= 60
            flo, fhi = interval(lambda i: by60[i].mean(), n, rng)
            wlo, whi = interval(lambda i: wrong[i].sum() / (len(i) * steps), n, rng)
            print(f"| {t} | {p} | {np.median(inf):g} / {np.median(known):g} = x{ratio(np.arange(n)):.2f} "
                  f"(x{lo:.2f}-x{hi:.2f}) | {by60.sum()}/{n} ({flo:.0%}-{fhi:.0%}), median {np.median(fr):g} | "
                  f"{int(wrong.sum())}/{n * steps} = {wrong.sum() / (n * steps):.2%} ({wlo:.2%}-{whi:.2%}), "
                  f"{int((wrong > 0).sum())} | {sum(v > 0.9 for r in rows for f, v in r[p]['max_f'].items() if f != t)} |")


if __name__ == "__main__":
    folder = Path(sys.argv[1]) if len(sys.argv) > 1 else HERE
    identical(folder)
    closed(folder)
