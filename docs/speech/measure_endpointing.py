"""Measure our endpointing (speech/endpoint.py), with and without its weak edges, against word
boundaries we know and against an independent detector, WebRTC's VAD.

    python docs/speech/measure_endpointing.py [DIR ...] [--csv FILE]    # needs webrtcvad-wheels (test extra)

DIR: a development set (DIR/<speaker>/<word>/*.wav, scripts/make_dev_set.py; default
$PARLANCE_DEVSET_DIR or ~/.cache/parlance/devset/speakers) or a database (the shipped one:
speech/data/database). Every take is measured with both endpointers ("weak": the default, weak
edges kept; "strong": without them, the endpointer before issue 12), on the same samples.

The reference word, per take:
  * the shipped espeak database: exact. scripts/make_speech_database.py replays each take's
    draws (the seed is in its name), so the silence before and after the word is known;
  * the development set: WebRTC's VAD (aggressiveness MODE, 10 ms frames, a fresh detector per
    take) on the same take made again without its room noise (make_dev_set.take(noise=False):
    same tempo, pitch and silences), less the VAD's own bias. The first take of each word is the
    recording itself (no added noise): the VAD on it.
The VAD holds its decision for a while after speech stops (its "overhang"): on the shipped base
words (clean synthetic words in digital silence, true edges at 1 % of the peak) it ends 64 ms
late and starts on time; that bias is measured first and subtracted.

Reported per speaker and endpointer: signed median and |error| median / 90th percentile of the
start and the end (ours - reference, ms), the share of takes cut (ours starts > 50 ms late or
ends > 50 ms early), the share of the reference word kept, and the noise kept: ms of ours inside
the silence the script added around the word (known exactly for every take but the recordings
themselves). Also, for comparison with the previous measurement, the |error| against the VAD on
the take itself (noise included). The CSV has every take's boundaries, in ms.
"""

from __future__ import annotations

import argparse
import csv
import pathlib
import sys
import zlib

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "scripts"))  # the build tools
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2]))
import make_dev_set  # noqa: E402
import make_speech_database  # noqa: E402
from parlance.speech import endpoint  # noqa: E402
from parlance.speech.database import shipped_database_dir  # noqa: E402
from parlance.speech.decode import decode  # noqa: E402
from parlance.speech.params import FRAME_LENGTH, HOP_LENGTH, SAMPLE_RATE  # noqa: E402

MODE = 3
"""WebRTC VAD aggressiveness 0-3; 3, the strictest, because at 2 it calls the added room noise
of the perturbed takes speech (median start error 98 ms at 2, 22 ms at 3)."""
VAD_FRAME = 160
"""10 ms frames at 16 kHz (the VAD takes 10, 20 or 30 ms)."""
CUT_MS = 50.0
ENDPOINTERS = {"weak": True, "strong": False}
"""name -> `weak_edges` of speech.endpoint.word_frames."""


def vad_bounds(samples: np.ndarray) -> tuple[int, int] | None:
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


def our_bounds(samples: np.ndarray, weak_edges: bool) -> tuple[int, int] | None:
    """The word's first to last frame, without the trimming's padding: each frame stands for
    the 10 ms around its centre."""
    frames = endpoint.word_frames(samples, weak_edges)
    if frames is None:
        return None
    centre = FRAME_LENGTH // 2
    half = HOP_LENGTH // 2
    return frames[0] * HOP_LENGTH + centre - half, frames[1] * HOP_LENGTH + centre + half


def vad_bias() -> tuple[int, int]:
    """(start, end) median offset in samples of the VAD's word from the true word, on the
    shipped base words padded with 0.5 s of digital silence."""
    import soundfile as sf

    from parlance.speech.features import BASE_DIR

    offsets = []
    for path in sorted(BASE_DIR.glob("*/*.flac")):
        x = sf.read(path, dtype="float64")[0]
        loud = np.flatnonzero(np.abs(x) > 0.01 * np.abs(x).max())
        pad = SAMPLE_RATE // 2
        x = np.concatenate([np.zeros(pad), x[loud[0]:loud[-1] + 1], np.zeros(pad)])
        ref = vad_bounds(x)
        offsets.append((ref[0] - pad, ref[1] - (pad + loud[-1] + 1 - loud[0])))
    return tuple(int(v) for v in np.median(offsets, axis=0))


def _seed_of(path: pathlib.Path) -> tuple[str, int]:
    return path.parent.name, int(path.stem.rsplit("-", 1)[1])


def database_truth(path: pathlib.Path, n: int) -> tuple[tuple[int, int], tuple[int, int]]:
    """(word, silence-free span) of a shipped take: both the exact word, from its draws."""
    word, k = _seed_of(path)
    voice, seed = make_speech_database.VOICE, make_speech_database.SEED
    d = make_speech_database.draws(np.random.default_rng([seed, zlib.crc32(voice.encode()),
                                                          zlib.crc32(word.encode()), k]))
    return ((d["lead"], n - d["tail"]),) * 2


def dev_set_reference(speaker: str, path: pathlib.Path, samples: np.ndarray, bias, cache: pathlib.Path):
    """(reference word, span outside the added silence) of a development-set take, or None if
    its sources are not extracted under cache (scripts/make_dev_set.py --cache)."""
    word, k = _seed_of(path)
    n = len(samples)
    if k == 0:
        clean, added = samples, (0, n)
    else:
        package, folder = make_dev_set.SPEAKERS[speaker]
        sources = cache / "extract" / package / folder
        if not sources.is_dir():
            return None
        seed = [make_dev_set.SEED, zlib.crc32(speaker.encode()), zlib.crc32(word.encode()), k]
        clean = make_dev_set.take(make_dev_set.source_file(sources, word), np.random.default_rng(seed), noise=False)
        rng = np.random.default_rng(seed)
        rng.uniform(size=2)  # tempo, pitch: the draws before the silences, as make_dev_set.take
        lead, tail = (int(rng.uniform(0.05, 0.30) * SAMPLE_RATE) for _ in range(2))
        added = (lead, n - tail)
    ref = vad_bounds(clean)
    return None if ref is None else ((ref[0] - bias[0], ref[1] - bias[1]), added)


def measure(root: pathlib.Path, bias) -> list[dict]:
    speakers = [p for p in sorted(root.iterdir()) if p.is_dir()]
    if speakers and any(f.is_file() for f in speakers[0].iterdir()):
        speakers = [root]
    shipped = root.resolve() == shipped_database_dir().resolve()
    rows = []
    for speaker in speakers:
        name = "espeak" if shipped else speaker.name
        for path in sorted(speaker.rglob("*")):
            if path.suffix.lower() not in (".wav", ".flac"):
                continue
            samples = decode(path)[0].astype(np.float64)
            if shipped:
                ref = database_truth(path, len(samples))
            elif speaker.name in make_dev_set.SPEAKERS:
                ref = dev_set_reference(speaker.name, path, samples, bias, root.parent)
            else:
                ref = None
            vad = vad_bounds(samples)
            row = {"speaker": name, "path": str(path.relative_to(root)), "reference": "",
                   "ref_start": "", "ref_end": "", "silence_until": "", "silence_from": "",
                   "vad_start": "", "vad_end": ""}
            if ref is not None:
                row.update(reference="exact" if shipped else "vad-noise-free", ref_start=ref[0][0],
                           ref_end=ref[0][1], silence_until=ref[1][0], silence_from=ref[1][1])
            if vad is not None:
                row.update(vad_start=vad[0] - bias[0], vad_end=vad[1] - bias[1])
            for label, weak in ENDPOINTERS.items():
                ours = our_bounds(samples, weak)
                row[f"{label}_start"], row[f"{label}_end"] = ours if ours else ("", "")
            rows.append({k: (round(1000 * v / SAMPLE_RATE) if isinstance(v, (int, np.integer)) else v)
                         for k, v in row.items()})
    return rows


def summary(rows: list[dict], label: str) -> dict:
    """Figures of one endpointer over rows (ms, as in the CSV)."""
    r = [x for x in rows if x["reference"] != "" and x[f"{label}_start"] != ""]
    s = np.array([x[f"{label}_start"] - x["ref_start"] for x in r], dtype=float)
    e = np.array([x[f"{label}_end"] - x["ref_end"] for x in r], dtype=float)
    kept = [max(0, min(x[f"{label}_end"], x["ref_end"]) - max(x[f"{label}_start"], x["ref_start"]))
            / (x["ref_end"] - x["ref_start"]) for x in r]
    noise = [max(0, x["silence_until"] - x[f"{label}_start"]) + max(0, x[f"{label}_end"] - x["silence_from"])
             for x in r]
    v = [x for x in rows if x["vad_start"] != "" and x[f"{label}_start"] != ""]
    vs = np.array([x[f"{label}_start"] - x["vad_start"] for x in v], dtype=float)
    ve = np.array([x[f"{label}_end"] - x["vad_end"] for x in v], dtype=float)
    return {"takes": len(r), "start_median": np.median(s), "start_abs_median": np.median(abs(s)),
            "start_abs_p90": np.percentile(abs(s), 90), "end_median": np.median(e),
            "end_abs_median": np.median(abs(e)), "end_abs_p90": np.percentile(abs(e), 90),
            "onset_cut": np.mean(s > CUT_MS), "coda_cut": np.mean(e < -CUT_MS), "kept": np.mean(kept),
            "noise_ms": np.mean(noise), "vad_start_abs_median": np.median(abs(vs)),
            "vad_end_abs_median": np.median(abs(ve))}


def report(rows: list[dict]) -> str:
    groups = {s: [r for r in rows if r["speaker"] == s] for s in dict.fromkeys(r["speaker"] for r in rows)}
    people = [r for r in rows if r["speaker"] != "espeak"]
    if people and len(groups) > 2:
        groups["people: recordings"] = [r for r in people if r["path"].endswith("-00.wav")]
        groups["people: noisy takes"] = [r for r in people if not r["path"].endswith("-00.wav")]
    lines = [f"{'':22s} {'':6s} {'takes':>5s}  {'start: med |med| p90':>21s}  {'end: med |med| p90':>19s}  "
             f"{'cut: on coda':>12s}  {'kept':>5s} {'noise':>5s}  {'vs VAD: start end':>17s}"]
    for name, g in groups.items():
        for label in ENDPOINTERS:
            f = summary(g, label)
            if not f["takes"]:
                continue
            lines.append(
                f"{name:22s} {label:6s} {f['takes']:5d}  {f['start_median']:+5.0f} "
                f"{f['start_abs_median']:5.0f} {f['start_abs_p90']:5.0f}    {f['end_median']:+5.0f} "
                f"{f['end_abs_median']:5.0f} {f['end_abs_p90']:5.0f}"
                f"  {f['onset_cut']:5.2f} {f['coda_cut']:5.2f}  {f['kept']:5.3f} {f['noise_ms']:5.0f}"
                f"  {f['vad_start_abs_median']:9.0f} {f['vad_end_abs_median']:5.0f}")
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dirs", nargs="*", type=pathlib.Path)
    parser.add_argument("--csv", type=pathlib.Path, help="write every take's boundaries (ms)")
    args = parser.parse_args()
    bias = vad_bias()
    print(f"WebRTC VAD (mode {MODE}) on clean base words: starts {1000 * bias[0] / SAMPLE_RATE:+.0f} ms, "
          f"ends {1000 * bias[1] / SAMPLE_RATE:+.0f} ms from the true word (median); subtracted below.")
    print("ms, ours - reference; weak: the default endpointer, strong: without weak edges; cut: > "
          f"{CUT_MS:g} ms; kept: share of the reference word; noise: ms kept of the added silence\n")
    rows = [r for d in (args.dirs or [make_dev_set.default_out()]) for r in measure(d, bias)]
    print(report(rows))
    if args.csv:
        with open(args.csv, "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
