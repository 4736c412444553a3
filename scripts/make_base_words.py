"""Make the 20 base words (paper III-A.3) shipped in speech/data/base/<voice>/ as 16 kHz mono FLAC.

    python scripts/make_base_words.py [--out speech/data/base] [--voice V ...]

One folder per voice of `speech.params.BASE_VOICES` (default), or of the voices given.

Synthesised with espeak-ng, converted with sox; needs both on PATH (Debian: apt-get install
espeak-ng sox). Only this script needs them; the product reads the FLAC files. The output is
deterministic: fixed voice and settings, no dither.

Voice and settings (recorded here, not in the files):
    espeak-ng -v en-gb -s 150 -p 50 -a 100 --stdout WORD
    sox -D -t wav - -r 16000 -c 1 -b 16 WORD.flac rate -v
The base words are spoken by other voices (en-gb, en-us, en+f3) than the shipped simulated
teacher (en-us+m3, scripts/make_speech_database.py), as they would be in the paper's setting;
why three voices: speech/params.py (BASE_VOICES).
"""

from __future__ import annotations

import argparse
import pathlib
import shutil
import subprocess
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))
from parlance.speech.params import BASE_VOICES, BASE_WORDS  # noqa: E402

VOICE = BASE_VOICES[0]
SPEED_WPM = 150
PITCH = 50
AMPLITUDE = 100


def synthesise(word: str, out: pathlib.Path, voice: str = VOICE) -> None:
    """One base word, spoken once, to a 16 kHz mono 16-bit FLAC file."""
    wav = subprocess.run(
        ["espeak-ng", "-v", voice, "-s", str(SPEED_WPM), "-p", str(PITCH), "-a", str(AMPLITUDE),
         "--stdout", word],
        check=True, capture_output=True,
    ).stdout
    subprocess.run(
        ["sox", "-D", "-t", "wav", "-", "-r", "16000", "-c", "1", "-b", "16", str(out),
         "rate", "-v"],
        input=wav, check=True, capture_output=True,
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=pathlib.Path,
                        default=pathlib.Path(__file__).resolve().parents[1] / "speech/data/base")
    parser.add_argument("--voice", nargs="+", default=list(BASE_VOICES),
                        help=f"espeak-ng voices (default {' '.join(BASE_VOICES)})")
    args = parser.parse_args()
    for tool in ("espeak-ng", "sox"):
        if shutil.which(tool) is None:
            sys.exit(f"{tool} is not on PATH; install it (apt-get install espeak-ng sox).")
    for voice in args.voice:
        (args.out / voice).mkdir(parents=True, exist_ok=True)
        for word in BASE_WORDS:
            synthesise(word, args.out / voice / f"{word}.flac", voice)
    print(f"wrote {len(BASE_WORDS)} base words x {len(args.voice)} voices to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
