"""How few answers could any robot need? Bounds behind docs/design.md ("Active teaching"), issue 10.
From the repository root, with OMP_NUM_THREADS=1:

    python docs/results/active/active_bounds.py ideal [TRIALS] [SEED]   # docs/results/active/bounds.txt, bounds.json
    python docs/results/active/active_bounds.py no-null [RUNS] [FILE]   # docs/results/active/bounds-no-null.json

``ideal``: a questioner free of the world. Each answer may split the 624 task hypotheses in any
way it likes (not only "is action a optimal in state s", which is all the world offers): it gives
every hypothesis a *code* (feedback: "this move is optimal" or not; guidance: which one action is
optimal), the truthful teacher answers by the code of the taught task (the experiments' teacher
makes no mistakes), and the belief is updated by Bayes with the learner's own likelihood of that
answer under each code (learner.frames, learner.agent.LearnerConfig's alpha and button_error).
Answers until q(truth) > 0.9, per seeded trial, for a few ways of splitting the belief. It is
the best of the strategies tried, an estimate of the ideal, not a proof of one.

``no-null``: the real learner on the ``active`` experiment's feedback and guidance words runs
(same starts, goals, words and random streams as ``parlance experiment active``), with and
without the null hypothesis, ε-greedy and uncertainty: how much of the gap to the ideal is
"I can't tell yet"; and feedback with one word for both meanings, which the null is for.
"""

from __future__ import annotations

import json
import math
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

N_TASKS = 624
LEVEL = 0.9
CAP = 200          # answers after which a trial counts as never
OUT = Path(__file__).resolve().parents[3] / "docs" / "results" / "active"


# -- the learner's likelihood of an answer under each code ---------------------------------------

def likelihoods() -> dict[str, np.ndarray]:
    """p(answer | code), shape (codes, answers), per case, from the learner's own frames.

    buttons: a feedback button (Eq. 6 on Eq. 2: the teacher's alpha, then the button's error);
    word: a perfectly recognised feedback word (Eq. 2 alone; the best case of a reused or learnt
    word model, which in truth is less certain); guidance: a perfectly recognised guidance word
    naming an action, one optimal action per code (Eq. 5); guidance-pairs: two optimal actions."""
    from parlance.learner.agent import LearnerConfig
    from parlance.learner.frames import FEEDBACK, GUIDANCE, known_signal_likelihood

    config = LearnerConfig()
    z = FEEDBACK.code_table(config.alpha)                  # rows: code 0 (not optimal), 1 (optimal)
    button = np.stack([known_signal_likelihood(FEEDBACK, d, config.button_error) for d in range(2)], axis=1)
    guidance = GUIDANCE.code_table(config.alpha)
    one = [1 << j for j in range(4)]                       # codes with exactly one optimal action
    pairs = [(1 << i) | (1 << j) for i in range(4) for j in range(i + 1, 4)]
    return {"buttons": z @ button, "word": z, "guidance": guidance[one], "guidance-pairs": guidance[pairs]}


def teacher_answers(case: str) -> np.ndarray:
    """p(answer | the taught task's code) for the truthful teacher: the meaning of its code
    (feedback: code 1 means "correct", answer 0), one of its optimal actions at random."""
    if case in ("buttons", "word"):
        return np.array([[0.0, 1.0], [1.0, 0.0]])
    if case == "guidance":
        return np.eye(4)
    pairs = [(i, j) for i in range(4) for j in range(i + 1, 4)]
    out = np.zeros((len(pairs), 4))
    for c, (i, j) in enumerate(pairs):
        out[c, [i, j]] = 0.5
    return out


# -- the ideal questioner --------------------------------------------------------------------------

def split(w: np.ndarray, shares: tuple[float, ...], rng: np.random.Generator) -> np.ndarray:
    """Codes for the hypotheses: ranked by mass (ties in random order), cut into len(shares)
    consecutive groups whose masses are nearest to ``shares`` (group g gets code g)."""
    order = rng.permutation(len(w))
    order = order[np.argsort(-w[order], kind="stable")]
    mass = np.cumsum(w[order])
    cuts = [int(np.argmin(np.abs(mass - t))) + 1 for t in np.cumsum(shares)[:-1]]
    codes = np.empty(len(w), dtype=np.int64)
    codes[order] = np.searchsorted(np.array(cuts), np.arange(len(w)), side="right")
    return codes


def purest_split(w: np.ndarray, likelihood: np.ndarray, rng: np.random.Generator,
                 fractions: tuple[float, ...] = (0.1, 0.2, 0.3, 0.4, 0.5)) -> np.ndarray:
    """Binary codes, the top share chosen per answer: the fraction whose split leaves the
    purest belief expected after the answer (largest expected sum of squared masses)."""
    best, best_codes = -1.0, None
    for f in fractions:
        codes = split(w, (f, 1 - f), rng)
        joint = w[:, None] * likelihood[codes]           # (hypotheses, answers)
        p = joint.sum(axis=0)
        value = float(((joint / p) ** 2).sum(axis=0) @ p)
        if value > best:
            best, best_codes = value, codes
    return best_codes


def answers_needed(likelihood: np.ndarray, teacher: np.ndarray, shares: tuple[float, ...] | None,
                   rng: np.random.Generator, n: int = N_TASKS, cap: int = CAP) -> int:
    """One trial: a uniformly drawn truth, a uniform belief; answers until q(truth) > 0.9
    (``cap`` + 1 if never). ``likelihood``/``teacher``: (codes, answers); ``shares``: the mass
    the questioner gives each code (None: chosen per answer, :func:`purest_split`)."""
    truth = int(rng.integers(n))
    w = np.full(n, 1.0 / n)
    for t in range(1, cap + 1):
        codes = split(w, shares, rng) if shares else purest_split(w, likelihood, rng)
        answer = int(rng.choice(teacher.shape[1], p=teacher[codes[truth]]))
        w = w * likelihood[codes, answer]
        w /= w.sum()
        if w[truth] > LEVEL:
            return t
    return cap + 1


def strategies() -> dict[str, tuple[str, tuple[float, ...] | None]]:
    """Name -> (likelihood case, shares). Binary: the top group's share f, or chosen per answer
    ("adaptive"); four-way: the top group's share f and the rest in equal thirds (f = 0.25:
    four equal groups)."""
    out: dict[str, tuple[str, tuple[float, ...] | None]] = {}
    for case in ("buttons", "word"):
        for f in (0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.5):
            out[f"{case} f={f}"] = (case, (f, 1 - f))
        out[f"{case} adaptive"] = (case, None)
    for f in (0.1, 0.15, 0.2, 0.25, 0.4):
        out[f"guidance f={f}"] = ("guidance", (f, *(3 * [(1 - f) / 3])))
    out["guidance-pairs equal"] = ("guidance-pairs", 6 * (1 / 6,))
    return out


def run_ideal(trials: int = 400, seed: int = 0) -> dict[str, list[int]]:
    """Per strategy, the answers needed in each of ``trials`` trials, each strategy with its own
    Generator from the same seed."""
    like = likelihoods()
    out = {}
    for name, (case, shares) in strategies().items():
        rng = np.random.default_rng(seed)
        out[name] = [answers_needed(like[case], teacher_answers(case), shares, rng) for _ in range(trials)]
    return out


# -- the table ------------------------------------------------------------------------------------

# The experiment's cases: the ideal's likelihood case and strategies, the target, the
# measured medians (uncertainty / ε-greedy, 20 runs: docs/results/active*/summary.md) and the
# oracle walking the taught task's shortest path (40 runs, docs/design.md).
CASES = (
    ("buttons only", "buttons", 12, "25.5 / 31.5", "18"),
    ("second task, reused words", "word", 10, "26.5 / 28", "–"),
    ("feedback words", "word", 15, "31 / 31", "never"),
    ("guidance words", "guidance", 12, "28.5 / 35", "–"),
)
LIKELIHOOD = {"buttons": "α ⊕ button error", "word": "α; a perfect word", "guidance": "α, 1 of 4"}
NOTES = {"second task, reused words": "best case: a real reused model is less certain than a perfect word",
         "feedback words": "best case: the words already known; unknown words must first beat the null",
         "guidance words": "best case, words known; 6 two-action groups instead: median {pairs}"}


def summary(counts: list[int]) -> tuple[float, float, float]:
    return float(np.median(counts)), float(np.percentile(counts, 10)), float(np.percentile(counts, 90))


def best(results: dict[str, list[int]], case: str) -> str:
    """The strategy of ``case`` with the lowest median (then the lowest mean)."""
    names = [k for k in results if k.split(" ")[0] == case]
    return min(names, key=lambda k: (np.median(results[k]), np.mean(results[k])))


def table(results: dict[str, list[int]], noiseless: dict[str, list[int]], trials: int, seed: int) -> str:
    rows = [f"Ideal world-free questioner: answers until q(truth) > {LEVEL}, {trials} trials, seed {seed}",
            "(python docs/results/active/active_bounds.py ideal; per-trial counts in bounds.json).",
            "Each answer may split the 624 hypotheses in any way; truthful teacher; the learner's likelihoods.",
            "", "| case | target | likelihood of the answer: agreeing / contradicted | best split "
            "| ideal median (p10–p90) | measured uncertainty / ε-greedy (20 runs) | oracle (40 runs) |",
            "|---|---|---|---|---|---|---|"]
    pairs = np.median(results["guidance-pairs equal"])
    like = likelihoods()
    for label, case, target, measured, oracle in CASES:
        name = best(results, case)
        m, lo, hi = summary(results[name])
        rows.append(f"| {label} | ≤ {target} | {like[case].max():.2g} / {like[case].min():.2g} ({LIKELIHOOD[case]}) | {name.split(' ', 1)[1]} | "
                    f"{m:g} ({lo:g}–{hi:g}) | {measured} | {oracle} |")
    rows += ["", "Notes:"] + [f"- {k}: {v.format(pairs=f'{pairs:g}')}" for k, v in NOTES.items()]
    odds = math.log(LEVEL / (1 - LEVEL) * (N_TASKS - 1))   # from 1 : 623 to 9 : 1
    need = {case: math.ceil(odds / math.log(like[case].max() / like[case].min())) for case in LIKELIHOOD}
    rows.append(f"- q(truth) > {LEVEL} needs every rival contradicted about this often (if all equally): "
                + ", ".join(f"{case} {k}" for case, k in need.items()) + ".")
    rows += ["- f: the share of the belief's mass (most likely hypotheses first) given the first code;",
             "  four-way: the rest in equal thirds; adaptive: f in 0.1-0.5 chosen per answer for the",
             "  largest expected sum of squared masses after it. All strategies, median (p10–p90):"]
    rows += [f"    {k:22s} {summary(v)[0]:5g} ({summary(v)[1]:g}–{summary(v)[2]:g})" for k, v in results.items()]
    binary, four = noiseless["binary"], noiseless["four-way"]
    rows += [f"- Check, no noise (contradicted hypotheses drop out): halving needs {min(binary)}–{max(binary)} "
             f"answers (ceil log2 624 = {math.ceil(math.log2(N_TASKS))}; {binary.count(10)} of {trials} "
             f"trials 10), four equal groups {min(four)}–{max(four)} (ceil log4 624 = "
             f"{math.ceil(math.log(N_TASKS, 4))})."]
    return "\n".join(rows) + "\n"


def write_json(path: Path, meta: dict, rows: dict) -> None:
    """``meta`` and ``rows`` (under "rows"), one line per row: small and diffable."""
    lines = [f"{json.dumps(k, ensure_ascii=False)}: {json.dumps(v, ensure_ascii=False)}" for k, v in rows.items()]
    Path(path).write_text(json.dumps(meta, ensure_ascii=False)[:-1] + ', "rows": {\n' + ",\n".join(lines) + "}}\n")


def run_noiseless(trials: int, seed: int) -> dict[str, list[int]]:
    """Contradicted hypotheses drop out: halving and quartering by mass, the counting check."""
    binary, four = np.eye(2), np.eye(4)
    out = {}
    for name, exact, shares in (("binary", binary, (0.5, 0.5)), ("four-way", four, 4 * (0.25,))):
        rng = np.random.default_rng(seed)
        out[name] = [answers_needed(exact, exact, shares, rng) for _ in range(trials)]
    return out


def ideal(trials: str = "400", seed: str = "0") -> int:
    trials_, seed_ = int(trials), int(seed)
    results, noiseless = run_ideal(trials_, seed_), run_noiseless(trials_, seed_)
    text = table(results, noiseless, trials_, seed_)
    print(text, end="")
    (OUT / "bounds.txt").write_text(text)
    rows = {**results, **{f"no noise, {k}": v for k, v in noiseless.items()}}
    write_json(OUT / "bounds.json", {"trials": trials_, "seed": seed_, "level": LEVEL, "cap": CAP,
                                     "strategies": strategies()}, rows)
    return 0


# -- the null's floor, measured --------------------------------------------------------------------

NO_NULL_CURVES = ("feedback words, ε-greedy", "feedback words, uncertainty",
                  "guidance words, ε-greedy", "guidance words, uncertainty")
SAME_WORD = ("feedback words, ε-greedy", "feedback words, uncertainty")   # also with one word for both meanings


def no_null(runs: str = "20", path: str | None = None) -> int:
    """Each curve of NO_NULL_CURVES with the null hypothesis (as shipped) and without it, on the
    runner's runs: the same start, goal, words and random stream (keyed by the shipped
    configuration), so the two differ only by the null. Then SAME_WORD's curves with the
    teacher saying the word of "correct" for both meanings (issue 11: never above 0.9)."""
    from parlance.learner.experiments.specs import EXPERIMENTS
    from parlance.speech.source import DatabaseSource

    source = DatabaseSource.from_dir(None, replay=True)
    curves = {c.label: c.config for c in EXPERIMENTS["active"].curves}
    out: dict[str, dict] = {}
    todo = [(label, False) for label in NO_NULL_CURVES] + [(label, True) for label in SAME_WORD]
    for label, same_word in todo:
        for null in (True, False):
            per_run = [_traced_run(curves[label], null, same_word, r, source) for r in range(int(runs))]
            hits = [p["to_0.9"] for p in per_run]
            key = f"{label}{', one word for both meanings' if same_word else ''}, null={null}"
            out[key] = {"median_to_0.9": float(np.median([np.inf if h is None else h for h in hits])),
                        "reached": sum(h is not None for h in hits),
                        "runs_confidently_wrong": sum(bool(p["confidently_wrong_steps"]) for p in per_run),
                        "per_run": per_run}
            print(f"{key:64s} median {out[key]['median_to_0.9']:5} reached {out[key]['reached']}/{runs} "
                  f"confidently wrong after 10: {out[key]['runs_confidently_wrong']} runs", flush=True)
    write_json(path or OUT / "bounds-no-null.json", {"runs": int(runs), "seed": 0, "iterations": 100}, out)
    return 0


def _traced_run(shipped, null: bool, same_word: bool, r: int, source) -> dict:
    """Run ``r`` of the runner's curve ``shipped``, its null set to ``null``: answers to
    q(xi*) > 0.9 and the answers after the 10th at which another task was above 0.9."""
    from threadpoolctl import threadpool_limits

    from parlance.learner.experiments.runner import curve_run, run_words
    from parlance.learner.simulation import first_above

    config = replace(shipped, learner=replace(shipped.learner, null=null))
    words = run_words(shipped, source, 0, r)
    if same_word:
        words = {meaning: words["correct"] for meaning in words}
    with threadpool_limits(1):
        result = curve_run(config, source, 0, r, words=words, key=shipped)
    goal = result.goal
    hit = first_above(result.q_true, LEVEL)
    wrong = [t for t in range(10, len(result.q_true)) if result.top_goal[t] != goal and result.q_top[t] > LEVEL]
    return {"run": r, "to_0.9": int(hit) if np.isfinite(hit) else None, "q_end": round(float(result.q_true[-1]), 4),
            "top_end": round(float(result.q_top[-1]), 4), "unknown_end": round(float(result.q_unknown[-1]), 4),
            "confidently_wrong_steps": len(wrong), "first_wrong": wrong[0] + 1 if wrong else None,
            "wrong_tasks": sorted({int(result.top_goal[t]) for t in wrong})}

if __name__ == "__main__":
    command, *rest = sys.argv[1:] or ["ideal"]
    commands = {"ideal": ideal, "no-null": no_null}
    if command not in commands or len(rest) > 2:
        sys.exit("usage: python docs/results/active/active_bounds.py ideal [TRIALS] [SEED] | no-null [RUNS] [FILE.json]")
    sys.exit(commands[command](*rest))
