"""Issue 24's targets, from the per-run data in this folder (nothing is rerun here).

    python docs/results/frame/frame_checks.py digest RUN.json OUT.csv   # simulate --json -> per-run rows
    python docs/results/frame/frame_checks.py check [docs/results/frame]

``check`` reads runs.csv (`parlance experiment frame --runs 40`) and identical-*.csv and
switch.csv (``digest`` of `parlance simulate ... --json`; commands in README.md) and prints
each target with its figure.
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import numpy as np

FRAMES = ("feedback", "guidance")


def read_runs(path: Path) -> dict[str, np.ndarray]:
    rows: dict[str, list] = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            rows.setdefault(row["curve"], []).append([float(row[k]) for k in row if k.startswith("q")])
    return {label: np.array(v) for label, v in rows.items()}


def first_at_least(q: np.ndarray, level: float) -> np.ndarray:
    """Per run, the first answer (1-based) after which q >= level; inf if never."""
    hit = q >= level
    return np.where(hit.any(axis=1), hit.argmax(axis=1) + 1.0, np.inf)


def first_above(q: np.ndarray, level: float) -> np.ndarray:
    hit = q > level
    return np.where(hit.any(axis=1), hit.argmax(axis=1) + 1.0, np.inf)


def experiment_checks(runs: dict[str, np.ndarray]) -> list[str]:
    out = []
    for frame in FRAMES:
        qf = runs[f"{frame}, frame inferred: q({frame})"]
        by60 = first_at_least(qf, 0.99) <= 60
        out.append(f"{frame}: q(true frame) >= 0.99 by answer 60 in {by60.sum()}/{len(qf)} runs "
                   f"({by60.mean():.1%}; target >= 95 %); median answers to it "
                   f"{np.median(first_at_least(qf, 0.99)):g}")
        known = first_above(runs[f"{frame}, frame known: q(ξ*)"], 0.9)
        inferred = first_above(runs[f"{frame}, frame inferred: q(ξ*)"], 0.9)
        ratio = np.median(inferred) / np.median(known)
        out.append(f"{frame}: median answers to q(ξ*) > 0.9: known {np.median(known):g} "
                   f"({np.isfinite(known).sum()}/{len(known)} got there), inferred {np.median(inferred):g} "
                   f"({np.isfinite(inferred).sum()}/{len(inferred)}): x{ratio:.2f} (target <= 1.25); "
                   f"per run inferred - known: median {np.median(inferred - known):g}")
        for how in ("known", "inferred"):
            wrong = runs[f"{frame}, frame {how}: q(wrong top task)"][:, 10:] >= 0.9
            out.append(f"{frame}, frame {how}: after answer 10 a wrong task held q >= 0.9 at "
                       f"{wrong.sum()}/{wrong.size} steps ({wrong.mean():.2%}; target <= 1 % inferred), "
                       f"in {wrong.any(axis=1).sum()}/{len(wrong)} runs")
    return out


DIGEST = ("run", "start", "goal", "top_goal_end", "q_top_end", "q_true_end", "q_unknown_end",
          "q_feedback_end", "q_guidance_end", "max_q_top", "max_q_feedback", "max_q_guidance",
          "max_q_wrong_after10", "wrong_confident_steps_after10", "steps_after10", "first_q_true_above_0.9")


def digest(path: Path, out: Path) -> None:
    """One row a run of a `parlance simulate --json` file: what the checks need, small enough
    to commit (the whole trajectories are the seeded command's to remake)."""
    data = json.loads(path.read_text())
    with open(out, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(DIGEST)
        for r, goal in enumerate(data["goals"]):
            q_true, q_top, top = (np.array(data[k][r]) for k in ("q_true", "q_top", "top_goal"))
            frames = {k: np.array(v) for k, v in data["q_frames"][r].items()}
            wrong = np.where(top != goal, q_top, 0.0)[10:]
            first = np.flatnonzero(q_true > 0.9)
            w.writerow([r, data["starts"][r], goal, int(top[-1]), f"{q_top[-1]:.4g}", f"{q_true[-1]:.4g}",
                        f"{data['q_unknown'][r][-1]:.4g}", f"{frames['feedback'][-1]:.4g}",
                        f"{frames['guidance'][-1]:.4g}", f"{q_top.max():.4g}",
                        f"{frames['feedback'].max():.4g}", f"{frames['guidance'].max():.4g}",
                        f"{wrong.max() if wrong.size else 0:.4g}", int((wrong >= 0.9).sum()), wrong.size,
                        int(first[0]) + 1 if first.size else ""])


def read_digest(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def identical_checks(path: Path) -> list[str]:
    rows = read_digest(path)
    top = max(float(r["max_q_top"]) for r in rows)
    frame = max(max(float(r["max_q_feedback"]), float(r["max_q_guidance"])) for r in rows)
    above = sum(max(float(r[k]) for k in ("max_q_top", "max_q_feedback", "max_q_guidance")) > 0.9
                for r in rows)
    return [f"{path.name}: {len(rows)} runs: highest task q at any step {top:.3f}, highest q(frame) "
            f"{frame:.3f} (target: both < 0.9); runs with either above 0.9: {above}; \"I can't tell "
            f"yet\" at the end: min {min(float(r['q_unknown_end']) for r in rows):.3f}"]


def switch_checks(path: Path) -> list[str]:
    """The teacher gives feedback, then guidance. Confidently wrong: at the end a wrong task above
    0.9, or feedback (the frame they left) above 0.9."""
    rows = read_digest(path)
    n = len(rows)
    wrong_task = sum(r["top_goal_end"] != r["goal"] and float(r["q_top_end"]) > 0.9 for r in rows)
    wrong_frame = sum(float(r["q_feedback_end"]) > 0.9 for r in rows)
    follows = sum(float(r["q_guidance_end"]) > 0.9 and float(r["q_true_end"]) > 0.9 for r in rows)
    ever = sum(int(r["wrong_confident_steps_after10"]) > 0 for r in rows)
    steps = sum(int(r["wrong_confident_steps_after10"]) for r in rows)
    total = sum(int(r["steps_after10"]) for r in rows)
    q_g = np.median([float(r["q_guidance_end"]) for r in rows])
    return [f"{path.name}: {n} runs: at the end a wrong task > 0.9 in {wrong_task}, feedback > 0.9 in "
            f"{wrong_frame}; following the later frame (q(guidance) > 0.9 and the taught task > 0.9) "
            f"{follows}; the rest ({n - follows - wrong_task - wrong_frame}) cannot tell; median "
            f"q(guidance) at the end {q_g:.3f}; a wrong task >= 0.9 at {steps}/{total} steps after "
            f"answer 10, in {ever} runs"]


def check(folder: Path) -> None:
    lines = experiment_checks(read_runs(folder / "runs.csv"))
    for name in ("identical-feedback.csv", "identical-guidance.csv"):
        if (folder / name).exists():
            lines += identical_checks(folder / name)
    if (folder / "switch.csv").exists():
        lines += switch_checks(folder / "switch.csv")
    print("\n".join(lines))


if __name__ == "__main__":
    if sys.argv[1:2] == ["digest"]:
        digest(Path(sys.argv[2]), Path(sys.argv[3]))
    else:
        check(Path(sys.argv[2] if len(sys.argv) > 2 else Path(__file__).parent))
