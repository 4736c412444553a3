"""Measure per-recording transforms of the signal (issue 12): how each recording's 20 log DTW
distances are normalised before the classifier sees them.

    python docs/speech/explore_signal_transforms.py [--devset DIR] [--seeds 5] [--out FILE]

The signals are made once per speaker with the default front-end (log distances as they are,
speech/frontend.py); each transform is then scored as `parlance speech check` scores (per-word
Gaussian, 5-fold cross-validation, mean over --seeds seeds), on the development set
(scripts/make_dev_set.py) and the shipped espeak database. `z` is the `standardised` setting
(speech/params.py STANDARDISE_SIGNAL, measured and left out of the default).
"""

from __future__ import annotations

import argparse
import pathlib
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scripts"))  # the build tools (make_dev_set, ...)
from make_dev_set import default_out  # noqa: E402
from parlance.speech.check import separability, speaker_dirs, within_between  # noqa: E402
from parlance.speech.database import SpeechDatabase, shipped_database_dir  # noqa: E402
from parlance.speech.features import SignalExtractor  # noqa: E402
from parlance.speech.frontend import SETTINGS  # noqa: E402


def softmin(x: np.ndarray, temperature: float = 0.1) -> np.ndarray:
    e = np.exp(-(x - x.min(axis=1, keepdims=True)) / temperature)
    return np.log(e / e.sum(axis=1, keepdims=True) + 1e-9)


TRANSFORMS = {
    "none (log distances)": lambda x: x,
    "z: minus mean, over sd": lambda x: (x - x.mean(axis=1, keepdims=True)) / x.std(axis=1, keepdims=True),
    "minus mean": lambda x: x - x.mean(axis=1, keepdims=True),
    "distance over mean distance": lambda x: np.expm1(x) / np.expm1(x).mean(axis=1, keepdims=True),
    "minus minimum": lambda x: x - x.min(axis=1, keepdims=True),
    "ranks": lambda x: np.argsort(np.argsort(x, axis=1), axis=1).astype(float),
    "softmin (T 0.1)": softmin,
}
"""name -> f((takes, 20) log distances) -> (takes, 20), applied to each recording (row) alone."""


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--devset", type=pathlib.Path, default=None)
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--out", type=pathlib.Path, help="also write the table here")
    args = parser.parse_args()
    speakers = {**speaker_dirs(args.devset or default_out()), "espeak": shipped_database_dir()}
    extractor = SignalExtractor.default(SETTINGS["default"])
    signals = {s: SpeechDatabase(p, extractor, cache=False).load().signals for s, p in speakers.items()}
    lines = [f"accuracy (mean of {args.seeds} cross-validation seeds) / same-over-different ratio",
             f"{'transform':28s} " + " ".join(f"{s:>11s}" for s in speakers) + "  people: mean worst ratio"]
    for name, f in TRANSFORMS.items():
        acc, ratio = {}, {}
        for s, sig in signals.items():
            t = {w: f(x) for w, x in sig.items()}
            acc[s] = np.mean([separability(t, seed)["accuracy"] for seed in range(args.seeds)])
            within, between = within_between(t)
            ratio[s] = within / between
        people = [s for s in speakers if s != "espeak"]
        lines.append(f"{name:28s} " + " ".join(f"{acc[s]:.3f}/{ratio[s]:.2f}" for s in speakers)
                     + f"  {np.mean([acc[s] for s in people]):.3f} {min(acc[s] for s in people):.3f} "
                       f"{max(ratio[s] for s in people):.2f}")
        print(lines[-1] if len(lines) > 3 else "\n".join(lines), flush=True)
    if args.out:
        args.out.write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
