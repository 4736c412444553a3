"""Make a speech database for simulated teachers: DIR/<word>/<word>-NN.flac, one speaker.

    python scripts/make_speech_database.py                      # the shipped one (en-us+m3)
    python scripts/make_speech_database.py --voice en+f2 --out /tmp/speaker-f2 --seed 2
    python scripts/make_speech_database.py --simulation-set     # the simulation set, into the cache

Needs espeak-ng and sox on PATH (only building a database does). The takes and why they are
perturbed: speech/synthesis.py. With --simulation-set it builds what `parlance simulate` and
`parlance experiment` otherwise build at their first use: the signals of 300 distinct takes of
every word (the shipped 12 are its first 12), in the user cache (speech/simulation_set.py).
"""

from __future__ import annotations

import argparse
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))
from parlance.speech.errors import DatabaseError  # noqa: E402
from parlance.speech.synthesis import SEED, VOICE, WORDS, check_tools, draws, pink_noise, take, take_flac  # noqa: E402, F401

TAKES = 12
"""The shipped database's takes a word (about 4 MB of FLAC in git)."""


def make(out: pathlib.Path, voice: str, takes: int, seed: int, words=WORDS) -> None:
    for word in words:
        folder = out / word
        folder.mkdir(parents=True, exist_ok=True)
        for k in range(takes):
            (folder / f"{word}-{k:02d}.flac").write_bytes(take_flac(word, k, voice, seed))


def main() -> int:
    root = pathlib.Path(__file__).resolve().parents[1]
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=pathlib.Path, default=root / "speech/data/database")
    parser.add_argument("--voice", default=VOICE, help=f"espeak-ng voice (default {VOICE})")
    parser.add_argument("--takes", type=int, default=None,
                        help=f"takes per word (default {TAKES}; with --simulation-set its 300)")
    parser.add_argument("--seed", type=int, default=SEED)
    parser.add_argument("--simulation-set", action="store_true",
                        help="build the simulation set's signals into the user cache instead")
    parser.add_argument("--jobs", type=int, default=-1, help="processes for --simulation-set (all cores)")
    args = parser.parse_args()
    try:
        check_tools()
        if args.simulation_set:
            from parlance.speech import simulation_set

            recipe = simulation_set.Recipe(voice=args.voice, seed=args.seed,
                                           takes=args.takes or simulation_set.TAKES)
            path = simulation_set.build(recipe, jobs=args.jobs)
            print(f"wrote {len(recipe.words)} words x {recipe.takes} takes' signals ({args.voice}) to {path}")
            return 0
    except DatabaseError as exc:
        sys.exit(str(exc))
    make(args.out, args.voice, args.takes or TAKES, args.seed)
    print(f"wrote {len(WORDS)} words x {args.takes or TAKES} takes ({args.voice}) to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
