"""Make the development set of real people: DIR/<speaker>/<word>/<word>-NN.wav, 7 speakers.

    python scripts/make_dev_set.py [--out DIR] [--cache DIR] [--takes 8]

Default DIR: $PARLANCE_DEVSET_DIR, else ~/.cache/parlance/devset/speakers; the Debian packages
are fetched (`apt-get download`, no root needed) and extracted under --cache (default: DIR's
parent). Nothing of it goes into git: the packages are GPL/CC telephone prompts we may use but
do not ship. Needs apt-get, dpkg-deb and sox (with GSM support, as Debian's sox has).

The sources are human recordings of isolated words: the numbers 0-20, 30, 40 and 50 (24 words,
like the shipped database) spoken by seven professional voices, in four languages, recorded
for telephone systems (8 kHz, band 300-3400 Hz):
    fr-june      asterisk-core-sounds-fr-wav      fr_CA_f_June       (female, Canadian French)
    es-allison   asterisk-core-sounds-es-wav      es_MX_f_Allison    (female, Mexican Spanish)
    it-carlo     asterisk-core-sounds-it-wav      it_IT_m_Carlo      (male, Italian)
    ru-ivr       asterisk-core-sounds-ru-wav      ru_RU_f_IvrvoiceRU (female, Russian)
    it-menardi   asterisk-prompt-it-menardi-wav   it_IT_f_Menardi    (female, Italian)
    fr-armelle   asterisk-prompt-fr-armelle       fr (GSM)           (female, French)
    es-co        asterisk-prompt-es-co            es (GSM)           (Colombian Spanish)
Each source holds one take per word, so each word gets `--takes` takes made from it, take 0
the recording itself and the others each drawing independently (seeded by speaker, word, take):
  * sox: tempo x0.90-1.12, pitch shift -120..+120 cents (a person never says a word twice the
    same way; the range is that of one speaker's repetitions, not of two speakers);
  * numpy: leading and trailing silence 0.05-0.30 s, a level of -26..-6 dBFS peak, and
    pink-ish background noise at 20-40 dB SNR (mild room noise).
Takes are resampled to 16 kHz (sox `rate -v`) and written as 16-bit WAV. Deterministic.
"""

from __future__ import annotations

import argparse
import os
import pathlib
import shutil
import subprocess
import sys
import zlib

import numpy as np
import soundfile as sf

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))
from make_speech_database import pink_noise  # noqa: E402
from parlance.speech.params import SAMPLE_RATE  # noqa: E402

SOUNDS = "usr/share/asterisk/sounds"
SPEAKERS = {
    "fr-june": ("asterisk-core-sounds-fr-wav", f"{SOUNDS}/fr_CA_f_June/digits"),
    "es-allison": ("asterisk-core-sounds-es-wav", f"{SOUNDS}/es_MX_f_Allison/digits"),
    "it-carlo": ("asterisk-core-sounds-it-wav", f"{SOUNDS}/it_IT_m_Carlo/digits"),
    "ru-ivr": ("asterisk-core-sounds-ru-wav", f"{SOUNDS}/ru_RU_f_IvrvoiceRU/digits"),
    "it-menardi": ("asterisk-prompt-it-menardi-wav", f"{SOUNDS}/it_IT_f_Menardi/digits"),
    "fr-armelle": ("asterisk-prompt-fr-armelle", f"{SOUNDS}/fr/digits"),
    "es-co": ("asterisk-prompt-es-co", f"{SOUNDS}/es/digits"),
}
"""speaker -> (Debian package, folder of its digit recordings inside the package)."""
WORDS = tuple(str(n) for n in (*range(21), 30, 40, 50))
TAKES = 8
SEED = 12


def default_out() -> pathlib.Path:
    env = os.environ.get("PARLANCE_DEVSET_DIR")
    return pathlib.Path(env) if env else pathlib.Path.home() / ".cache/parlance/devset/speakers"


def fetch(package: str, cache: pathlib.Path) -> pathlib.Path:
    """The package's files, extracted under cache/extract/<package> (downloaded once)."""
    debs, target = cache / "debs", cache / "extract" / package
    if target.is_dir():
        return target
    debs.mkdir(parents=True, exist_ok=True)
    if not list(debs.glob(f"{package}_*.deb")):
        result = subprocess.run(["apt-get", "download", package], cwd=debs, capture_output=True, text=True)
        if result.returncode:
            raise SystemExit(f"apt-get download {package} failed ({result.stderr.strip()}); "
                             "are the package lists there (apt-get update)?")
    (deb,) = debs.glob(f"{package}_*.deb")
    partial = target.with_name(target.name + ".partial")
    shutil.rmtree(partial, ignore_errors=True)
    partial.mkdir(parents=True)
    subprocess.run(["dpkg-deb", "-x", str(deb), str(partial)], check=True)
    partial.rename(target)
    return target


def source_file(folder: pathlib.Path, word: str) -> pathlib.Path:
    (path,) = [p for p in folder.glob(f"{word}.*") if p.suffix in (".wav", ".gsm")]
    return path


def take(source: pathlib.Path, rng: np.random.Generator | None, noise: bool = True) -> np.ndarray:
    """One take at 16 kHz: the recording itself (rng None) or a perturbed copy of it. With
    noise False, the same take without its room noise (the same draws, so the same tempo,
    pitch and silences): the reference docs/speech/measure_endpointing.py measures boundaries on."""
    effects = [] if rng is None else [
        "tempo", "-s", f"{rng.uniform(0.90, 1.12):.3f}", "pitch", f"{rng.uniform(-120, 120):.0f}",
    ]
    raw = subprocess.run(
        ["sox", "-D", str(source), "-t", "f32", "-c", "1", "-", *effects, "rate", "-v", str(SAMPLE_RATE)],
        check=True, capture_output=True,
    ).stdout
    x = np.frombuffer(raw, dtype=np.float32).astype(np.float64)
    if rng is None:
        return x
    lead, tail = (int(rng.uniform(0.05, 0.30) * SAMPLE_RATE) for _ in range(2))
    loud = np.abs(x) > 0.05 * np.abs(x).max()
    word_rms = np.sqrt(np.mean(x[loud] ** 2))
    x = np.concatenate([np.zeros(lead), x, np.zeros(tail)])
    x = x + pink_noise(len(x), rng) * word_rms * 10 ** (-rng.uniform(20, 40) / 20) * noise
    return x * (10 ** (rng.uniform(-26, -6) / 20) / np.abs(x).max())


def make(out: pathlib.Path, cache: pathlib.Path, takes: int = TAKES, seed: int = SEED,
         speakers=tuple(SPEAKERS), words=WORDS) -> None:
    for speaker in speakers:
        package, folder = SPEAKERS[speaker]
        sources = fetch(package, cache) / folder
        for word in words:
            target = out / speaker / word
            target.mkdir(parents=True, exist_ok=True)
            for k in range(takes):
                rng = None if k == 0 else np.random.default_rng(
                    [seed, zlib.crc32(speaker.encode()), zlib.crc32(word.encode()), k])
                samples = take(source_file(sources, word), rng)
                sf.write(target / f"{word}-{k:02d}.wav", samples.astype(np.float32), SAMPLE_RATE,
                         subtype="PCM_16")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=pathlib.Path, default=None,
                        help="where to write DIR/<speaker>/<word>/*.wav (default $PARLANCE_DEVSET_DIR "
                             "or ~/.cache/parlance/devset/speakers)")
    parser.add_argument("--cache", type=pathlib.Path, default=None,
                        help="where the .deb files and their contents go (default: OUT's parent)")
    parser.add_argument("--takes", type=int, default=TAKES, help=f"takes per word (default {TAKES})")
    parser.add_argument("--seed", type=int, default=SEED)
    parser.add_argument("--speakers", default=",".join(SPEAKERS),
                        help="comma-separated subset of: " + ", ".join(SPEAKERS))
    args = parser.parse_args()
    for tool in ("apt-get", "dpkg-deb", "sox"):
        if shutil.which(tool) is None:
            sys.exit(f"{tool} is not on PATH (the development set needs apt-get, dpkg-deb and sox).")
    speakers = tuple(args.speakers.split(","))
    unknown = set(speakers) - set(SPEAKERS)
    if unknown:
        sys.exit(f"unknown speaker(s) {', '.join(sorted(unknown))}; known: {', '.join(SPEAKERS)}")
    out = args.out or default_out()
    make(out, args.cache or out.parent, args.takes, args.seed, speakers)
    print(f"wrote {len(speakers)} speakers x {len(WORDS)} words x {args.takes} takes to {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
