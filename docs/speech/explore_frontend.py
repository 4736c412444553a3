"""Measure front-end candidates for issue 12 on the development set and the espeak database.

    python docs/speech/explore_frontend.py [--out docs/speech/candidates.txt]

A prototype of speech/features.py with every candidate as a switch (mel band, cepstral mean or
mean-and-variance normalisation, deltas, base words in several espeak-ng voices reduced by mean
or minimum, per-base-word standardisation, DTW slope band and symmetric2 steps), scored with
`speech.check` exactly as `parlance speech check` scores. It is how the values in
speech/params.py were chosen; the kept settings are then re-measured with the product itself
(`parlance speech check --frontend NAME`, docs/speech.md). Its DTW is a plain numba loop (slow,
obviously correct): D[0, 0] = c[0, 0] where speech/dtw.py has 2 c[0, 0] for symmetric2, a
difference of one frame's cost in n + m. Extra base voices are synthesised into --voices-dir
(needs espeak-ng and sox); the development set is read from $PARLANCE_DEVSET_DIR or
~/.cache/parlance/devset/speakers (scripts/make_dev_set.py).
"""

from __future__ import annotations

import argparse
import functools
import pathlib
import subprocess
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scripts"))  # the build tools (make_dev_set, ...)
import librosa  # noqa: E402
import scipy.fft  # noqa: E402
from numba import njit  # noqa: E402

from make_dev_set import default_out  # noqa: E402
from parlance.speech import endpoint  # noqa: E402
from parlance.speech.check import separability, within_between  # noqa: E402
from parlance.speech.decode import decode  # noqa: E402
from parlance.speech.features import BASE_DIR  # noqa: E402
from parlance.speech.params import BASE_WORDS  # noqa: E402

V3 = ["en-gb", "en-us", "en+f3"]
V7 = V3 + ["en-us+f2", "en-sc", "en+m7", "en-gb+f4"]
F4K = {"fmax": 4000}
BEST = {"fmax": 4000, "fmin": 100, "cmvn": "mean", "voices": V3}
CANDIDATES = {
    "paper (before issue 12)": {},
    "band 20-4000 Hz": F4K,
    "band 300-3400 Hz": {"fmax": 3400, "fmin": 300},
    "cepstral mean": {"cmvn": "mean"},
    "cepstral mean+variance": {"cmvn": "meanvar"},
    "4 kHz + mean": {**F4K, "cmvn": "mean"},
    "4 kHz + mean+variance": {**F4K, "cmvn": "meanvar"},
    "4 kHz + deltas": {**F4K, "deltas": True},
    "4 kHz + mean + deltas": {**F4K, "cmvn": "mean", "deltas": True},
    "4 kHz + 3 voices (min)": {**F4K, "voices": V3, "reduce": "min"},
    "4 kHz + 3 voices (mean)": {**F4K, "voices": V3},
    "4 kHz + mean + 3 voices (mean)": {**F4K, "cmvn": "mean", "voices": V3},
    "4 kHz + mean + 7 voices (mean)": {**F4K, "cmvn": "mean", "voices": V7},
    "100-4000 Hz + mean + 3 voices": BEST,
    "  + per-base-word standardisation": {**BEST, "standardise": True},
    "  + symmetric2": {**BEST, "symmetric2": True},
    "  + band 0.2": {**BEST, "band": 0.2},
    "  + band 0.1": {**BEST, "band": 0.1},
    "  + band 0.1 + symmetric2 (kept)": {**BEST, "band": 0.1, "symmetric2": True},
    "  + band 0.07 + symmetric2": {**BEST, "band": 0.07, "symmetric2": True},
    "  + band 0.15 + symmetric2": {**BEST, "band": 0.15, "symmetric2": True},
    "kept, 1 voice": {**BEST, "voices": ["en-gb"], "band": 0.1, "symmetric2": True},
    "kept, 7 voices": {**BEST, "voices": V7, "band": 0.1, "symmetric2": True},
    "kept, 200-4000 Hz": {**BEST, "fmin": 200, "band": 0.1, "symmetric2": True},
    "kept, 26 mel bands": {**BEST, "n_mels": 26, "band": 0.1, "symmetric2": True},
    "kept + deltas": {**BEST, "deltas": True, "band": 0.1, "symmetric2": True},
    "kept, mean+variance": {**BEST, "cmvn": "meanvar", "band": 0.1, "symmetric2": True},
    "kept, no mean normalisation": {**BEST, "cmvn": None, "band": 0.1, "symmetric2": True},
}


@njit(cache=True)
def dtw(x, y, band, symmetric2):
    n, m = x.shape[0], y.shape[0]
    D = np.full((n, m), np.inf)
    for i in range(n):
        centre = i * (m - 1) / max(n - 1, 1)
        for j in range(m):
            if band > 0 and abs(j - centre) > band * max(n, m):
                continue
            c = np.sqrt(np.sum((x[i] - y[j]) ** 2))
            if i == 0 and j == 0:
                D[i, j] = c
                continue
            best = np.inf
            if i > 0 and j > 0:
                best = D[i - 1, j - 1] + (2 * c if symmetric2 else c)
            if i > 0:
                best = min(best, D[i - 1, j] + c)
            if j > 0:
                best = min(best, D[i, j - 1] + c)
            D[i, j] = best
    return D[n - 1, m - 1] / (n + m)


def features(y, fe):
    spec = np.abs(librosa.stft(np.asarray(y, np.float32), n_fft=400, hop_length=160, win_length=400)) ** 2
    mel = librosa.filters.mel(sr=16000, n_fft=400, n_mels=fe.get("n_mels", 40),
                              fmin=fe.get("fmin", 20.0), fmax=fe.get("fmax", 8000.0))
    c = scipy.fft.dct(librosa.power_to_db(mel @ spec), axis=-2, type=2, norm="ortho")[1:13].T
    c = c.astype(np.float64)
    if fe.get("cmvn"):
        c = c - c.mean(0)
    if fe.get("cmvn") == "meanvar":
        c = c / (c.std(0) + 1e-8)
    if fe.get("deltas"):
        c = np.hstack([c, librosa.feature.delta(c.T, width=5, mode="nearest").T])
    return c


def word(path):
    return endpoint.normalise(endpoint.trim(decode(path)[0]))


def base_words(voice, voices_dir):
    folder = BASE_DIR / voice if (BASE_DIR / voice).is_dir() else voices_dir / voice
    if not folder.is_dir():
        subprocess.run([sys.executable, str(ROOT / "scripts/make_base_words.py"), "--out",
                        str(voices_dir), "--voice", voice], check=True, capture_output=True)
    return [word(folder / f"{w}.flac") for w in BASE_WORDS]


def signals_function(fe, voices_dir):
    voices = fe.get("voices", ["en-gb"])
    bases = [features(y, fe) for v in voices for y in base_words(v, voices_dir)]
    band, symmetric2 = fe.get("band", 0.0), fe.get("symmetric2", False)

    def signal(y):
        x = features(y, fe)
        if band or symmetric2:
            d = np.array([dtw(x, b, band, symmetric2) for b in bases])
        else:  # the paper's pattern: path-length normalisation, the product's kernel
            from parlance.speech.dtw import dtw_distances

            d = dtw_distances(x, np.concatenate(bases), np.cumsum([0] + [len(b) for b in bases]))
        d = d.reshape(len(voices), len(BASE_WORDS))
        return np.log1p(d.min(0) if fe.get("reduce") == "min" else d.mean(0))

    if not fe.get("standardise"):
        return signal
    # Per-base-word standardisation by the base words' own distances to each other.
    own = np.stack([signal(y) for v in voices for y in base_words(v, voices_dir)])
    mask = ~np.tile(np.eye(len(BASE_WORDS), dtype=bool), (len(voices), 1))
    shift = np.array([own[mask[:, k], k].mean() for k in range(len(BASE_WORDS))])
    scale = np.array([own[mask[:, k], k].std() for k in range(len(BASE_WORDS))])
    return lambda y: (signal(y) - shift) / scale


@functools.cache
def takes(db: pathlib.Path):
    return {w.name: [word(f) for f in sorted(w.iterdir())] for w in sorted(db.iterdir()) if w.is_dir()}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=pathlib.Path, help="also write the table here")
    parser.add_argument("--voices-dir", type=pathlib.Path,
                        default=pathlib.Path.home() / ".cache/parlance/base-voices")
    args = parser.parse_args()
    dbs = {p.name: p for p in sorted(default_out().iterdir()) if p.is_dir()}
    dbs["espeak"] = ROOT / "speech/data/database"
    header = f"{'candidate':36s} {'people: acc worst / mean':>24s} {'ratio worst / mean':>18s}   espeak acc / ratio"
    lines = [header]
    print(header, flush=True)
    for name, fe in CANDIDATES.items():
        signal = signals_function(fe, args.voices_dir)
        result = {}
        for db, path in dbs.items():
            s = {w: np.stack([signal(y) for y in ys]) for w, ys in takes(path).items()}
            within, between = within_between(s)
            result[db] = (separability(s)["accuracy"], within / between)
        people = [v for k, v in result.items() if k != "espeak"]
        acc, ratio = [p[0] for p in people], [p[1] for p in people]
        line = (f"{name:36s} {min(acc):12.3f} / {np.mean(acc):.3f} {max(ratio):11.3f} / {np.mean(ratio):.3f}"
                f"   {result['espeak'][0]:.3f} / {result['espeak'][1]:.3f}")
        lines.append(line)
        print(line, flush=True)
    if args.out:
        args.out.write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
