"""Issue 20's calibration and result targets from per-run data, with bootstrap 5-95 % intervals.

    python docs/results/calibration/targets.py [--raw /tmp/parlance-calibration] [--out DIR]

With --raw, first turns targets_run.py's JSON lines (RAW/CASE.jsonl) into the committed CSVs
(targets/CASE-runs.csv: one row a run; targets/CASE-steps.csv: one row a run, with whether the
most likely task was the taught one after every answer, one character each, and its q, four
digits each, space-separated). Then, from the CSVs alone, prints every target with
its figure and a bootstrap 5-95 % interval (runs resampled with replacement: they are the
independent units, the steps within a run are not), writes targets/targets.md and a
reliability diagram per case (targets/CASE-reliability.png).

The measures are learner/calibration.py's, after answer 10: precision at 0.9 (pooled over
runs), runs confidently wrong at some step, flips (confident on the taught task, later on
another); "to 0.9" is the first answer after which q(ξ*) > 0.9 (learner.simulation.first_above),
a run that never gets there counting as later than all.
"""

from __future__ import annotations

import argparse
import csv
import json
import pathlib
import sys

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
OUT = HERE / "targets"
AFTER, LEVEL = 10, 0.9
EDGES = np.array([0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.99, 1.0])  # learner.calibration.EDGES
RESAMPLES = 2000

FIGURES = {"feedback": "Fig. 4 Gaussian / Fig. 5 ε-greedy (feedback, truthful)",
           "guidance": "Fig. 6 ε-greedy (guidance, truthful)",
           "words3": "Table I Gaussian 3 words (feedback, truthful)",
           "words6": "Table I Gaussian 6 words (feedback, truthful)",
           "mistakes10": "Fig. 7 full EM 10 % mistakes (feedback)",
           "mistakes20": "Fig. 7 full EM 20 % mistakes (feedback)",
           "buttons": "buttons only (feedback, truthful, the default selection)"}
FIGURES.update({f"units-{case}": f"{FIGURES[case]}, --score units" for case in ("feedback", "guidance", "words3", "words6")})
FIGURES.update({f"units-same-{f}": f"identical words, frame inferred, {f} teacher, --score units" for f in ("feedback", "guidance")})
RESTARTED = ("feedback", "guidance", "words3", "words6", "mistakes10", "mistakes20")
FIGURES.update({f"restart-{case}": f"{FIGURES[case]}, --em-restart" for case in RESTARTED})
FIGURES.update({f"restart-same-{f}": f"identical words, {f} frame known, --em-restart" for f in ("feedback", "guidance")})
FIGURES.update({f"gate-{case}": f"{FIGURES[case]}, --units-gate 2" for case in RESTARTED})
FIGURES.update({f"gate-same-{f}": f"identical words, {f} frame known, --units-gate 2" for f in ("feedback", "guidance")})
FIGURES.update({f"both-{case}": f"{FIGURES[case]}, --em-restart --units-gate 2" for case in RESTARTED})
FIGURES.update({f"both-same-{f}": f"identical words, {f} frame known, --em-restart --units-gate 2" for f in ("feedback", "guidance")})

# (case, measure, comparison, target, what)
TARGETS = [
    ("feedback", "precision", ">=", 0.99, "precision at 0.9"),
    ("feedback", "flips", "<=", 0, "flips over 300 answers"),
    ("guidance", "precision", ">=", 0.99, "precision at 0.9"),
    ("guidance", "flips", "<=", 0, "flips over 300 answers"),
    ("words3", "precision", ">=", 0.99, "precision at 0.9"),
    ("words6", "precision", ">=", 0.99, "precision at 0.9"),
    ("mistakes10", "precision", ">=", 0.97, "precision at 0.9"),
    ("mistakes10", "flips", "<=", 2, "flips over 300 answers"),
    ("mistakes20", "precision", ">=", 0.97, "precision at 0.9"),
    ("mistakes20", "flips", "<=", 2, "flips over 300 answers"),
    ("words6", "q100", ">=", 0.95, "mean q(ξ*) after answer 100"),
    ("mistakes20", "median", "<=", 60, "median answers to q(ξ*) > 0.9"),
    ("feedback", "median", "<=", 34, "median answers to q(ξ*) > 0.9"),
    ("buttons", "median", "<=", 26, "median answers to q(ξ*) > 0.9"),
]
TARGETS += [(f"{score}-{case}", *rest) for case, *rest in list(TARGETS) for score in ("units", "restart", "gate", "both")
            if f"{score}-{case}" in FIGURES]
# reported beside the targets, not targets themselves
REPORTED = [("mistakes10", "flips200", "flips in the first 200 answers (Fig. 7's length)"),
            ("mistakes20", "flips200", "flips in the first 200 answers (Fig. 7's length)"),
            ("words3", "flips", "flips over 300 answers"), ("words6", "flips", "flips over 300 answers"),
            ("buttons", "precision", "precision at 0.9"), ("buttons", "flips", "flips")]
REPORTED += [(f"{score}-{case}", *rest) for case, *rest in list(REPORTED) for score in ("units", "restart", "gate", "both")
             if f"{score}-{case}" in FIGURES]
RUN_FIELDS = ["run", "start", "goal", "answers", "mistakes", "to_0.9", "q_true_100", "q_true_end",
              "confident_steps", "confident_right", "confident_wrong_steps", "confidently_wrong",
              "first_wrong", "last_wrong",
              "flip", "flip_200", "cpu_s"]


# -- JSON lines -> CSV ------------------------------------------------------------------------

def _flip(q_top: np.ndarray, right: np.ndarray) -> bool:
    """learner.calibration.flips for one run."""
    confident = q_top[AFTER:] >= LEVEL
    ok = right[AFTER:]
    if not (confident & ok).any():
        return False
    first = int((confident & ok).argmax())
    return bool((confident & ~ok)[first + 1:].any())


def _q(value: float) -> str:
    """Four digits, unless that would move the value across a bin edge or the 0.9 level."""
    short = f"{value:.4g}"
    bin_of = lambda v: min(int(np.searchsorted(EDGES, v, side="right")) - 1, len(EDGES) - 2)  # last bin closed
    same_bin = bin_of(float(short)) == bin_of(value)
    return short if same_bin and ((float(short) >= LEVEL) == (value >= LEVEL)) else repr(float(value))


def to_csv(raw: pathlib.Path) -> None:
    from parlance.learner import calibration  # the CSVs' figures are checked against it (report())

    OUT.mkdir(exist_ok=True)
    meta = {}
    for path in sorted(raw.glob("*.jsonl")):
        lines = path.read_text().split("\n")[:-1]  # a line still being written has no newline yet
        rows = sorted((json.loads(line) for line in lines), key=lambda r: r["run"])
        case = path.stem
        exact = calibration.summary(np.array([r["q_top"] for r in rows]),
                                    np.array([np.array(r["top_goal"]) == r["goal"] for r in rows]))
        meta[case] = {"options": rows[0]["options"], "seed": rows[0]["seed"], "runs": len(rows),
                      "cpu_s": round(sum(r["cpu_s"] for r in rows), 1),
                      "exact": {k: exact[k] for k in ("precision", "confident_steps", "flips", "confidently_wrong_runs")}}
        with open(OUT / f"{case}-runs.csv", "w", newline="") as f_runs, \
                open(OUT / f"{case}-steps.csv", "w", newline="") as f_steps:
            runs, steps = csv.writer(f_runs), csv.writer(f_steps)
            runs.writerow(RUN_FIELDS)
            steps.writerow(["run", "right", "q_top"])
            for r in rows:
                q_true, q_top = np.array(r["q_true"]), np.array(r["q_top"])
                right = np.array(r["top_goal"]) == r["goal"]
                above = q_true > LEVEL
                late_conf = q_top[AFTER:] >= LEVEL
                wrong = np.flatnonzero(late_conf & ~right[AFTER:])  # the answers (after 10) confidently wrong
                n = len(q_true)
                runs.writerow([r["run"], r["start"], r["goal"], n, sum(r["mistakes"]),
                               int(above.argmax()) + 1 if above.any() else "",
                               f"{q_true[99]:.6g}" if n >= 100 else "", f"{q_true[-1]:.6g}",
                               int(late_conf.sum()), int((late_conf & right[AFTER:]).sum()),
                               int((late_conf & ~right[AFTER:]).sum()), int((late_conf & ~right[AFTER:]).any()),
                               *((wrong[0] + AFTER + 1, wrong[-1] + AFTER + 1) if len(wrong) else ("", "")),
                               int(_flip(q_top, right)), int(_flip(q_top[:200], right[:200])), r["cpu_s"]])
                steps.writerow([r["run"], "".join("01"[int(v)] for v in right), " ".join(map(_q, q_top))])
    old = json.loads((OUT / "cases.json").read_text()) if (OUT / "cases.json").exists() else {}
    (OUT / "cases.json").write_text(json.dumps({**old, **meta}, indent=1) + "\n")


# -- figures ----------------------------------------------------------------------------------

FIRST: int | None = None  # --first N: runs 0..N-1 only (the figures of a shorter series, printed only)


def rows_of(path: pathlib.Path) -> list[dict]:
    with open(path) as f:
        return [r for r in csv.DictReader(f) if FIRST is None or int(r["run"]) < FIRST]


def read_runs(case: str) -> dict[str, np.ndarray]:
    rows = rows_of(OUT / f"{case}-runs.csv")
    col = lambda name, empty=np.nan: np.array([float(r[name]) if r[name] != "" else empty for r in rows])
    return {"to_0.9": col("to_0.9", np.inf), "q100": col("q_true_100"), "conf": col("confident_steps"),
            "conf_right": col("confident_right"), "wrong": col("confidently_wrong"),
            "flips": col("flip"), "flips200": col("flip_200"), "cpu_s": col("cpu_s")}


def statistic(runs: dict, measure: str, picks: np.ndarray | None = None) -> float:
    """The measure over the runs (``picks``: indices, for a resample)."""
    take = (lambda a: a) if picks is None else (lambda a: a[picks])
    if measure == "precision":
        conf = take(runs["conf"]).sum()
        return float(take(runs["conf_right"]).sum() / conf) if conf else np.nan
    if measure == "median":
        return float(np.median(take(runs["to_0.9"])))
    if measure == "q100":
        return float(np.mean(take(runs["q100"])))
    return float(take(runs[measure]).sum())  # counts: flips, flips200, wrong


def bootstrap(runs: dict, measure: str) -> tuple[float, float]:
    """Every interval from its own stream of the same seed: a row does not move when a case is added."""
    rng, n = np.random.default_rng(1218), len(runs["flips"])
    values = np.array([statistic(runs, measure, rng.integers(n, size=n)) for _ in range(RESAMPLES)])
    low, high = np.nanpercentile(values, (5, 95), method="nearest")  # a resample's value; inf sorts last
    return float(low), float(high)


def fmt(measure: str, value: float, n: int) -> str:
    if not np.isfinite(value):
        return "never" if measure == "median" else "–"
    if measure in ("precision", "q100"):
        return f"{value:.4f}"
    if measure in ("flips", "flips200", "wrong"):
        return f"{value:g}/{n}" + ("" if n == 100 else f" ({value * 100 / n:.3g} a 100)")
    return f"{value:g}"


def meets(value: float, op: str, target: float) -> bool:
    return bool(np.isfinite(value) and (value >= target if op == ">=" else value <= target))


def reliability_png(case: str, runs: int) -> list[tuple]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = rows_of(OUT / f"{case}-steps.csv")
    q = np.concatenate([np.array(r["q_top"].split(), dtype=float)[AFTER:] for r in rows])
    ok = np.concatenate([np.array([c == "1" for c in r["right"]])[AFTER:] for r in rows])
    bins = np.clip(np.searchsorted(EDGES, q, side="right") - 1, 0, len(EDGES) - 2)
    table = []
    for b in range(len(EDGES) - 1):
        sel = bins == b
        table.append((EDGES[b], EDGES[b + 1], int(sel.sum()),
                      float(q[sel].mean()) if sel.any() else np.nan, float(ok[sel].mean()) if sel.any() else np.nan))
    fig, ax = plt.subplots(figsize=(5.2, 4.6), dpi=90)
    ax.plot([0, 1], [0, 1], color="0.7", lw=1, label="calibrated")
    ax.axvline(LEVEL, color="0.85", lw=1, ls="--")
    filled = [t for t in table if t[2]]
    ax.plot([t[3] for t in filled], [t[4] for t in filled], "o-", color="C0", label="measured")
    for lo, hi, steps, mq, share in filled:
        ax.annotate(f"{steps}", (mq, share), textcoords="offset points", xytext=(4, -11), fontsize=7, color="0.3")
    ax.set(xlim=(0, 1.02), ylim=(0, 1.02), xlabel="q of the most likely task (bin mean)",
           ylabel="share of steps where it was the taught task",
           title=f"{FIGURES[case]}\n{runs} runs, steps after answer {AFTER} (labels: steps a bin)")
    ax.title.set_fontsize(8)
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    if FIRST is None:
        fig.savefig(OUT / f"{case}-reliability.png")
    plt.close(fig)
    return table


def report() -> str:
    meta = json.loads((OUT / "cases.json").read_text())
    runs = {case: read_runs(case) for case in meta}
    for case, m in meta.items() if FIRST is None else ():  # the CSVs give learner.calibration's figures of the exact q
        r, exact = runs[case], m["exact"]
        assert (int(r["conf"].sum()), int(r["flips"].sum()), int(r["wrong"].sum())) == (
            exact["confident_steps"], exact["flips"], exact["confidently_wrong_runs"]), case
        assert exact["precision"] is None or abs(statistic(r, "precision") - exact["precision"]) < 1e-12, case
    learner = "default learner" if OUT == HERE / "targets" else f"the cases in {OUT.name}/"
    lines = [f"# Issue 20's targets over 100 runs or more (fresh signals, {learner})", "",
             "Made by `python docs/results/calibration/targets.py` from the CSVs beside this file; "
             "how they were run: [../README.md](../README.md), section \"Targets over 100 runs\". "
             f"Intervals: bootstrap 5-95 % over runs ({RESAMPLES} resamples, seed 1218). "
             "\"met\": the figure meets the target; \"interval\": whether the whole interval does too.", "",
             "| target | case (figure) | runs | figure | 5-95 % | target | met | interval |", "|---|---|---|---|---|---|---|---|"]
    for case, measure, op, target, what in TARGETS:
        if case not in runs and (OUT != HERE / "targets" or case.startswith(("units-", "restart-", "gate-", "both-"))):  # --out: its own
            continue
        if case not in runs:
            lines.append(f"| {what} | {case}: {FIGURES[case]} | 0 | not run | | {op} {target:g} | – | – |")
            continue
        r = runs[case]
        n = len(r["flips"])
        value, (low, high) = statistic(r, measure), bootstrap(r, measure)
        tgt = f"{op} {target:g}" + (" a 100 runs" if measure == "flips" else "") + (
            "" if n >= 100 else f" (only {n} runs: a report)")
        per = 100 / n if measure == "flips" else 1  # the flips targets are counts in 100 runs
        both, either = (f(meets(v * per, op, target) for v in (low, high)) for f in (all, any))
        lines.append(f"| {what} | {case}: {FIGURES[case]} | {n} | {fmt(measure, value, n)} | "
                     f"[{fmt(measure, low, n)}, {fmt(measure, high, n)}] | {tgt} | "
                     f"{'met' if meets(value * per, op, target) else 'MISSED'} | {'inside' if both else 'straddles' if either else 'outside'} |")
    lines += ["", "A count of 0 (or a share of 1) in every run resamples to 0 (1) only: its bootstrap interval is "
              "a point. What 0 flips in n runs bounds is the per-run rate: below 3/n at 95 % (the rule of three).",
              "", "Reported beside the targets:", "", "| case | measure | runs | figure | 5-95 % |", "|---|---|---|---|---|"]
    for case, measure, what in REPORTED + [(c, "wrong", "runs confidently wrong at some step") for c in meta] \
            + [(c, "median", "median answers to q(ξ*) > 0.9") for c in meta]:
        if case in runs:
            r = runs[case]
            n = len(r["flips"])
            value, (low, high) = statistic(r, measure), bootstrap(r, measure)
            lines.append(f"| {case} | {what} | {n} | {fmt(measure, value, n)} | [{fmt(measure, low, n)}, {fmt(measure, high, n)}] |")
    lines += ["", "| case | `parlance simulate` options (+ `--runs RUNS --seed 1218 --jobs 1`) | runs | CPU s (runs only) | confident steps |",
              "|---|---|---|---|---|"]
    for case, m in meta.items():
        r = runs[case]
        lines.append(f"| {case} | `{m['options']}` | {len(r['flips'])} | {r['cpu_s'].sum():.0f} | {int(r['conf'].sum())} |")
    lines += ["", "The runs confidently wrong at some step after answer 10 (per run in CASE-runs.csv: "
              "confident_wrong_steps, first_wrong, last_wrong):", ""]
    for case in meta:
        wrong = [r for r in rows_of(OUT / f"{case}-runs.csv") if r["confidently_wrong"] == "1"]
        ends_wrong = {r["run"] for r in rows_of(OUT / f"{case}-steps.csv") if r["right"][-1] == "0"}
        if wrong:
            steps = [int(r["confident_wrong_steps"]) for r in wrong]
            firsts = [int(r["first_wrong"]) for r in wrong]
            lines.append(f"* {case}: {len(wrong)} runs, {sum(steps)} steps; {sum(s <= 3 for s in steps)} of the runs for "
                         f"at most 3 steps, {sum(f > 100 for f in firsts)} first wrong after answer 100, "
                         f"{sum(r['run'] in ends_wrong for r in wrong)} with a wrong top task at the last answer; "
                         f"first wrong answer median {np.median(firsts):g}")
        else:
            lines.append(f"* {case}: none")
    lines += ["", "The flips: the answer at which the run was first confidently right and at which it first flipped, "
              "the confidently wrong steps after the first right one, and whether its top task at the last answer is "
              "the taught one (from CASE-steps.csv):", ""]
    for case in meta:
        flips = []
        for r in rows_of(OUT / f"{case}-steps.csv"):
            q, ok = np.array(r["q_top"].split(), dtype=float)[AFTER:], np.array([c == "1" for c in r["right"]])[AFTER:]
            confident = q >= LEVEL
            if (confident & ok).any():
                first = int((confident & ok).argmax())
                later = np.flatnonzero(confident & ~ok)
                later = later[later > first]
                if len(later):
                    flips.append((first + AFTER + 1, later[0] + AFTER + 1, len(later), bool(ok[-1])))
        if flips:
            a_, b_, n_, e_ = zip(*flips)
            lines.append(f"* {case}: {len(flips)} flips; first right at answer {np.median(a_):g}, flipped at "
                         f"{np.median(b_):g} (medians); {sum(n <= 3 for n in n_)} wrong for at most 3 steps after "
                         f"(median {np.median(n_):g}); {sum(e_)} end on the taught task")
        else:
            lines.append(f"* {case}: none")
    lines += ["", "Reliability diagrams (after answer 10; bin, steps, mean q, share right):", ""]
    for case, m in meta.items():
        table = reliability_png(case, len(runs[case]["flips"]))
        cells = "; ".join(f"[{lo:g},{hi:g}) {steps}: {mq:.3f} → {share:.3f}" for lo, hi, steps, mq, share in table if steps)
        lines += [f"* {case} ([png]({case}-reliability.png)): {cells}"]
    lines.append("")
    text = "\n".join(lines)
    if FIRST is None:
        (OUT / "targets.md").write_text(text)
    return text


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--raw", type=pathlib.Path, default=None,
                        help="targets_run.py's output folder: rewrite the CSVs from its JSON lines first")
    parser.add_argument("--first", type=int, default=None, metavar="N",
                        help="the figures of runs 0..N-1 only, printed (targets.md and the diagrams stay)")
    parser.add_argument("--out", type=pathlib.Path, default=None,
                        help="the folder of the CSVs, cases.json and targets.md (default: targets/)")
    args = parser.parse_args()
    global FIRST, OUT
    FIRST = args.first
    OUT = OUT if args.out is None else args.out.resolve()
    if args.raw is not None:
        to_csv(args.raw)
    print(report())
    return 0


if __name__ == "__main__":
    sys.exit(main())
