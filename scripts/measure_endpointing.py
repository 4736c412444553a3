"""Measure our endpointing (speech/endpoint.py) against an independent detector, WebRTC's VAD.

    pip install webrtcvad-wheels      # ships its model; only this script needs it
    python scripts/measure_endpointing.py [DIR ...] [--csv FILE]

DIR: a development set (DIR/<speaker>/<word>/*.wav, scripts/make_dev_set.py; default
$PARLANCE_DEVSET_DIR or ~/.cache/parlance/devset/speakers) or a single database. For every take
the reference word is the span from the first to the last 10 ms frame WebRTC's VAD
(aggressiveness MODE) calls speech, on the 16 kHz int16 samples; ours is `word_frames` without
the padding. Reported per speaker: median and 90th percentile of |start error| and |end error|
in ms, and the share of takes where ours starts more than 50 ms late or ends more than 50 ms
early (a weak onset or coda cut off). Sign convention: error = ours - reference.

The VAD is not the truth either: it holds its decision for some frames after speech stops (its
"overhang"), so its end is late by design. The script measures that bias first, on the shipped
base words (clean synthetic words in digital silence, whose true edges are the first and last
sample above 1 % of the peak), and reports errors against the reference shifted by it
("corrected"), as well as raw.
"""

from __future__ import annotations

import argparse
import csv
import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))
from make_dev_set import default_out  # noqa: E402
from speech import endpoint  # noqa: E402
from speech.decode import decode  # noqa: E402
from speech.params import FRAME_LENGTH, HOP_LENGTH, SAMPLE_RATE  # noqa: E402

MODE = 3
"""WebRTC VAD aggressiveness 0-3; 3, the strictest, because at 2 it calls the added room noise
of the perturbed takes speech (median start error 98 ms at 2, 22 ms at 3)."""
VAD_FRAME = 160
"""10 ms frames at 16 kHz (the VAD takes 10, 20 or 30 ms)."""
CUT_MS = 50.0


def reference_bounds(samples: np.ndarray) -> tuple[int, int] | None:
    """The VAD's word: first to last speech frame. A fresh VAD per take: it adapts its noise
    estimate as it goes, and one take must not change the next one's boundaries."""
    import webrtcvad

    vad = webrtcvad.Vad(MODE)
    pcm = (np.clip(samples, -1, 1) * 32767).astype("<i2")
    n = len(pcm) // VAD_FRAME
    voiced = [vad.is_speech(pcm[k * VAD_FRAME:(k + 1) * VAD_FRAME].tobytes(), SAMPLE_RATE) for k in range(n)]
    frames = np.flatnonzero(voiced)
    if frames.size == 0:
        return None
    return int(frames[0] * VAD_FRAME), int((frames[-1] + 1) * VAD_FRAME)


def our_bounds(samples: np.ndarray) -> tuple[int, int] | None:
    frames = endpoint.word_frames(samples)
    if frames is None:
        return None
    centre = FRAME_LENGTH // 2
    return frames[0] * HOP_LENGTH + centre - HOP_LENGTH // 2, frames[1] * HOP_LENGTH + centre + HOP_LENGTH // 2


def vad_bias() -> tuple[float, float]:
    """(start, end) median offset in samples of the VAD's word from the true word, on the
    shipped base words padded with 0.5 s of digital silence."""
    import soundfile as sf

    from speech.features import BASE_DIR

    offsets = []
    for path in sorted(BASE_DIR.glob("*/*.flac")):
        x = sf.read(path, dtype="float64")[0]
        loud = np.flatnonzero(np.abs(x) > 0.01 * np.abs(x).max())
        pad = SAMPLE_RATE // 2
        x = np.concatenate([np.zeros(pad), x[loud[0]:loud[-1] + 1], np.zeros(pad)])
        ref = reference_bounds(x)
        offsets.append((ref[0] - pad, ref[1] - (pad + loud[-1] + 1 - loud[0])))
    return tuple(float(v) for v in np.median(offsets, axis=0))


def measure(root: pathlib.Path, bias: tuple[float, float] = (0.0, 0.0)) -> list[dict]:
    speakers = [p for p in sorted(root.iterdir()) if p.is_dir()]
    if speakers and any(f.is_file() for f in speakers[0].iterdir()):
        speakers = [root]
    rows = []
    for speaker in speakers:
        for path in sorted(speaker.rglob("*")):
            if path.suffix.lower() not in (".wav", ".flac"):
                continue
            samples = decode(path)[0].astype(np.float64)
            ref, ours = reference_bounds(samples), our_bounds(samples)
            if ref is None or ours is None:
                continue
            rows.append({"speaker": speaker.name, "path": str(path.relative_to(root)),
                         "start_error_ms": 1000 * (ours[0] - ref[0]) / SAMPLE_RATE,
                         "end_error_ms": 1000 * (ours[1] - ref[1]) / SAMPLE_RATE,
                         "start_error_corrected_ms": 1000 * (ours[0] - ref[0] + bias[0]) / SAMPLE_RATE,
                         "end_error_corrected_ms": 1000 * (ours[1] - ref[1] + bias[1]) / SAMPLE_RATE,
                         "reference_s": (ref[1] - ref[0]) / SAMPLE_RATE,
                         "ours_s": (ours[1] - ours[0]) / SAMPLE_RATE})
    return rows


def summary(rows: list[dict], kind: str = "") -> dict:
    start = np.array([r[f"start_error{kind}_ms"] for r in rows])
    end = np.array([r[f"end_error{kind}_ms"] for r in rows])
    return {"takes": len(rows),
            "start_median_abs_ms": float(np.median(np.abs(start))),
            "start_p90_abs_ms": float(np.percentile(np.abs(start), 90)),
            "end_median_abs_ms": float(np.median(np.abs(end))),
            "end_p90_abs_ms": float(np.percentile(np.abs(end), 90)),
            "onset_cut": float(np.mean(start > CUT_MS)), "coda_cut": float(np.mean(end < -CUT_MS))}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dirs", nargs="*", type=pathlib.Path)
    parser.add_argument("--csv", type=pathlib.Path, help="write every take's errors")
    args = parser.parse_args()
    bias = vad_bias()
    print(f"WebRTC VAD (mode {MODE}) on clean base words: starts {1000 * bias[0] / SAMPLE_RATE:+.0f} ms, "
          f"ends {1000 * bias[1] / SAMPLE_RATE:+.0f} ms from the true word (median); corrected below")
    rows = [r for d in (args.dirs or [default_out()]) for r in measure(d, bias)]
    for kind, title in (("", "raw"), ("_corrected", "corrected for the VAD's bias")):
        print(f"\n{title}:")
        print(f"{'speaker':12s} {'takes':>5s} {'start |err| ms':>15s} {'end |err| ms':>14s} "
              f"{'onset cut':>9s} {'coda cut':>8s}   (median / p90; cut: > {CUT_MS:g} ms)")
        for speaker in sorted({r["speaker"] for r in rows}):
            s = summary([r for r in rows if r["speaker"] == speaker], kind)
            print(f"{speaker:12s} {s['takes']:5d} {s['start_median_abs_ms']:7.0f} / {s['start_p90_abs_ms']:4.0f}"
                  f"   {s['end_median_abs_ms']:6.0f} / {s['end_p90_abs_ms']:4.0f} "
                  f"{s['onset_cut']:9.2f} {s['coda_cut']:8.2f}")
    if args.csv:
        with open(args.csv, "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows({k: (round(v, 1) if isinstance(v, float) else v) for k, v in r.items()}
                             for r in rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
