"""The per-speaker tables of docs/speech.md: every front-end setting on the development set and
the shipped espeak database, scored exactly as `parlance speech check` scores.

    python docs/speech/speech_check_tables.py [--devset DIR] [--seeds 5] [--out docs/speech]

Writes OUT/per_speaker.csv (one row per setting and speaker: takes, skipped, accuracy with
cross-validation seed 0, as `speech check` prints it, and its mean over --seeds seeds; the same
with a covariance per word (`own_covariance`) and with the learner's own instruction model,
`learner.models.gaussian.GaussianModel` fitted on the known words (`learner_model`, a check that
the check's shared covariance stands for the learner's); the same/different distances and
their ratio) and OUT/check.json (the full reports, per word).
Equivalent, one setting at a time: `parlance speech check DIR --frontend S --json FILE`.
"""

from __future__ import annotations

import argparse
import csv
import json
import pathlib
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scripts"))  # the build tools (make_dev_set, ...)
from make_dev_set import default_out  # noqa: E402
from parlance.learner.models.gaussian import GaussianModel  # noqa: E402
from parlance.speech.check import check_database, speaker_dirs  # noqa: E402
from parlance.speech.database import shipped_database_dir  # noqa: E402
from parlance.speech.features import SignalExtractor  # noqa: E402
from parlance.speech.frontend import SETTINGS  # noqa: E402


class LearnerWords:
    """The learner's Gaussian instruction model (its defaults: tied covariance, the shrinkage
    prior) fitted with each take's word known, as a classifier for the check's folds."""

    def fit(self, X: np.ndarray, y: np.ndarray) -> "LearnerWords":
        self.classes_ = np.unique(y)
        self.model = GaussianModel().fit(X, (y[:, None] == self.classes_).astype(float))
        return self

    def predict(self, X: np.ndarray) -> np.ndarray:
        return self.classes_[self.model.log_likelihood(X).argmax(axis=1)]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--devset", type=pathlib.Path, default=None, help="default: make_dev_set's")
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--out", type=pathlib.Path, default=ROOT / "docs" / "speech")
    args = parser.parse_args()
    devset = args.devset or default_out()
    speakers = {**speaker_dirs(devset), "espeak": shipped_database_dir()}
    reports, rows = {}, []
    for setting, frontend in SETTINGS.items():
        extractor = SignalExtractor.default(frontend)
        reports[setting] = {}
        for speaker, path in speakers.items():
            r = check_database(path, extractor, args.seeds, also={"accuracy_learner_model": LearnerWords})
            r.pop("extraction_ms_per_recording")  # a timing, not a result: `parlance bench speech`
            r["database"] = r["database"].replace(str(devset), "DEVSET").replace(str(ROOT) + "/", "")
            reports[setting][speaker] = r
            rows.append({"setting": setting, "speaker": speaker, "takes": r["recordings"],
                         "skipped": len(r["skipped"]), "accuracy": round(r["accuracy"], 4),
                         f"accuracy_mean_{args.seeds}_seeds": round(float(np.mean(r["accuracy_by_seed"])), 4),
                         "own_covariance": round(r["accuracy_own_covariance"], 4),
                         "learner_model": round(r["accuracy_learner_model"], 4),
                         "within": round(r["within"], 4), "between": round(r["between"], 4),
                         "ratio": round(r["within_between_ratio"], 4)})
            print(" ".join(str(v) for v in rows[-1].values()), flush=True)
    args.out.mkdir(parents=True, exist_ok=True)
    with open(args.out / "per_speaker.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    commands = {s: [f"parlance speech check ~/.cache/parlance/devset/speakers --frontend {s} --json FILE",
                    f"parlance speech check --frontend {s} --json FILE"] for s in SETTINGS}
    (args.out / "check.json").write_text(json.dumps({"commands": commands, "reports": reports}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
