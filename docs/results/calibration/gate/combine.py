"""Fixed data: the belief of each score and of ways of combining them, on histories.py's kept scores.

    python docs/results/calibration/gate/combine.py DIR CASE [CASE ...] [--weights 0.5] [--gates 2]
        [--tempers 0.9] [--products 1]

A variant's belief after each answer is null.joint of its meaningful and meaningless scores
(null prior 1/2, the known-frame learner's). With g_plain(k) = plain(k) - plain_null(k) and
g_units(k) = units(k) - units_null(k), each score's gain over its own null, every combined
variant's meaningless score is plain_null(k) and its meaningful one plain_null(k) plus:

* ``mix W``: log(W exp g_plain + (1 - W) exp g_units), the two averaged as models of the
  signals, each against its own null ("the words mean nothing" taken as one hypothesis);
* ``mix bB``: the same at W = 1/2 with B g_plain (the plug-in score tempered);
* ``prod W``: g_plain + W g_units (a product of the two, counting the signals twice);
* ``gate G``: g_units once the units learner has more than G units a meaning (n_units > G M),
  g_plain before (what LearnerConfig.units_gate does, but for the units' update schedule);
* ``gmix G``: the same with ``mix 0.5`` before.

Prints per case and variant: median answers to q(taught) > 0.9, mean q(100), precision at 0.9
after answer 10 (confident steps), flips, runs confidently wrong.
"""

from __future__ import annotations

import argparse
import pathlib

import numpy as np

from parlance.learner import calibration
from parlance.learner.posterior import null as null_hypothesis
from parlance.learner.simulation import first_above

NULL_PRIOR = 0.5


def beliefs(meaningful: np.ndarray, meaningless: np.ndarray) -> np.ndarray:
    return np.array([sum(null_hypothesis.joint(a, b, NULL_PRIOR, True)) for a, b in zip(meaningful, meaningless)])


def variants(d, options, meanings: int = 2) -> dict[str, np.ndarray]:
    """Each variant's meaningful score (its meaningless one is plain_null)."""
    out = {"plain": d["plain"], "units": d["units"] - d["units_null"] + d["plain_null"]}
    gain_p, gain_u = d["plain"] - d["plain_null"], d["units"] - d["units_null"]
    half = np.log(0.5)
    for w in options.weights:
        out[f"mix {w:g}"] = np.logaddexp(np.log(w) + gain_p, np.log1p(-w) + gain_u)
    for b in options.tempers:
        out[f"mix b{b:g}"] = np.logaddexp(half + b * gain_p, half + gain_u)
    for w in options.products:
        out[f"prod {w:g}"] = gain_p + w * gain_u
    for g in options.gates:
        several = (d["n_units"] > g * meanings)[:, None]
        out[f"gate {g:g}"] = np.where(several, gain_u, gain_p)
        out[f"gmix {g:g}"] = np.where(several, gain_u, np.logaddexp(half + gain_p, half + gain_u))
    return {name: (v if name in ("plain", "units") else v + d["plain_null"]) for name, v in out.items()}


def floats(text: str) -> list[float]:
    return [float(v) for v in text.split(",") if v]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dir", type=pathlib.Path)
    parser.add_argument("cases", nargs="+")
    for name, default in (("weights", "0.5"), ("gates", "2"), ("tempers", ""), ("products", "")):
        parser.add_argument(f"--{name}", type=floats, default=floats(default))
    args = parser.parse_args()
    for case in args.cases:
        files = sorted(args.dir.glob(f"{case}-*.npz"))
        q_true, q_top, right = {}, {}, {}
        for f in files:
            d = np.load(f)
            for name, a in variants(d, args, 4 if "guidance" in case else 2).items():
                q = beliefs(a, d["plain_null"])
                q_true.setdefault(name, []).append(q[:, d["goal"]])
                q_top.setdefault(name, []).append(q.max(axis=1))
                right.setdefault(name, []).append(q.argmax(axis=1) == d["goal"])
        print(f"{case}: {len(files)} histories")
        for name in q_true:
            qt, qm, ok = (np.array(x[name]) for x in (q_true, q_top, right))
            s = calibration.summary(qm, ok)
            print(f"  {name:9s} median to 0.9 {np.median(first_above(qt, 0.9)):5g}  q(100) {qt[:, min(99, qt.shape[1] - 1)].mean():.4f}"
                  f"  precision {s['precision']:.4f} ({s['confident_steps']})  flips {s['flips']}"
                  f"  wrong runs {s['confidently_wrong_runs']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
