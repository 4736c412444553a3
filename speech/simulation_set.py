"""The simulation set: signals of 300 distinct takes of each of 24 words by one simulated
speaker, built at first use into the user cache, so that no simulated answer replays a signal.

Why: a real teacher never says a word the same way twice, and replayed takes make the robot
confidently wrong (docs/design.md, "Replayed recordings defeat it"). The shipped database has
12 takes a word; a run of 300 answers can need one word 300 times (one word a meaning, a
teacher who keeps saying "wrong"), so the set holds `TAKES` = 300 of each: no run of up to 300
answers can run out. Takes are made by `speech.synthesis` (espeak-ng + sox, the shipped
speaker en-us+m3 and seed, so its first 12 takes are the shipped database's), turned into
signals by the default front-end, and only the signals are kept (24 x 300 x 20 float64,
about 1 MB), in one file keyed by the recipe, the synthesis version and the front-end's
fingerprint: a changed front-end builds a new set instead of reusing stale signals. Building
takes a few minutes, once (docs/results/calibration/README.md has the time measured).
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
import pathlib
import sys
import time
import zipfile

import numpy as np

from parlance.speech.errors import AudioError, DatabaseError
from parlance.speech.synthesis import SEED, VOICE, WORDS, check_tools, take_flac, tool_versions

TAKES = 300
"""Distinct takes a word: at least the longest experiment's answers (Fig. 6, 300), so one word
for every answer of a run still never repeats."""
SYNTHESIS_VERSION = 1
"""Bump when speech.synthesis makes different takes for the same recipe."""


@dataclasses.dataclass(frozen=True)
class Recipe:
    """What a simulation set is made of; with the front-end, what names it in the cache."""

    voice: str = VOICE
    seed: int = SEED
    takes: int = TAKES
    words: tuple[str, ...] = WORDS


DEFAULT = Recipe()


@dataclasses.dataclass(frozen=True)
class SimulationSet:
    """signals: word -> (takes, 20), take k in row k (unusable takes replaced by later ones,
    listed in `replaced`); path: the cache file; about: recipe, tools and build time, a line."""

    signals: dict[str, np.ndarray]
    path: pathlib.Path
    about: str
    replaced: tuple[str, ...] = ()


def frontend_key() -> str:
    """The default front-end's inputs: its parameters, its settings, its base recordings."""
    from parlance.speech.features import BASE_DIR
    from parlance.speech.frontend import DEFAULT as FRONTEND
    from parlance.speech.params import AUDIO_SUFFIXES, FINGERPRINT

    digest = hashlib.sha256(repr((FINGERPRINT, FRONTEND)).encode())
    for voice in FRONTEND.voices:
        for path in sorted(p for p in (BASE_DIR / voice).iterdir() if p.suffix.lower() in AUDIO_SUFFIXES):
            digest.update(path.name.encode() + path.read_bytes())
    return digest.hexdigest()


def cache_path(recipe: Recipe = DEFAULT, root: pathlib.Path | None = None) -> pathlib.Path:
    """The set's file: ROOT/simulation-set/<voice>-<seed>-<words>x<takes>-<key>.npz."""
    from parlance.speech.cache import cache_root

    key = hashlib.sha256(repr((recipe, SYNTHESIS_VERSION, frontend_key())).encode()).hexdigest()[:16]
    name = f"{recipe.voice}-{recipe.seed}-{len(recipe.words)}x{recipe.takes}-{key}.npz"
    return (root or cache_root()) / "simulation-set" / name


def load(recipe: Recipe = DEFAULT, *, build_if_missing: bool = True, jobs: int = -1,
         progress: bool = True, root: pathlib.Path | None = None) -> SimulationSet:
    """The set from the cache, built first if it is not there (needs espeak-ng and sox)."""
    path = cache_path(recipe, root=root)
    loaded = _read(path, recipe)
    if loaded is not None:
        return loaded
    if not build_if_missing:
        raise DatabaseError(f"The simulation set is not built yet ({path}); build it with "
                            "python scripts/make_speech_database.py --simulation-set")
    build(recipe, jobs=jobs, progress=progress, root=root)
    loaded = _read(path, recipe)
    if loaded is None:
        raise DatabaseError(f"The simulation set built into {path} cannot be read back.")
    return loaded


def build(recipe: Recipe = DEFAULT, *, jobs: int = -1, progress: bool = True,
          root: pathlib.Path | None = None) -> pathlib.Path:
    """Make every take, keep its signal, and write the set atomically; returns its path."""
    from joblib import Parallel, delayed
    from tqdm import tqdm

    check_tools()
    path = cache_path(recipe, root=root)
    if progress:
        print(f"Building the simulation set once: {len(recipe.words)} words x {recipe.takes} takes "
              f"(espeak-ng {recipe.voice} + sox), a few minutes, into {path}", file=sys.stderr)
    clock = time.perf_counter()
    tasks = (delayed(_word_signals)(word, recipe) for word in recipe.words)
    results = {}
    bar = tqdm(total=len(recipe.words), desc="simulation set", unit="word", disable=not progress)
    for word, signals, replaced in Parallel(n_jobs=jobs, return_as="generator_unordered")(tasks):
        results[word] = (signals, replaced)
        bar.update()
    bar.close()
    seconds = time.perf_counter() - clock
    signals = np.stack([results[w][0] for w in recipe.words])
    replaced = [f"{w}-{k}" for w in recipe.words for k in results[w][1]]
    about = (f"{len(recipe.words)} words x {recipe.takes} takes, {recipe.voice}, seed {recipe.seed}, "
             f"synthesis v{SYNTHESIS_VERSION}; {tool_versions()}; built in {seconds:.0f} s "
             f"on {jobs if jobs > 0 else os.cpu_count()} process(es)")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")
    with open(tmp, "wb") as f:
        np.savez(f, signals=signals, words=np.array(recipe.words), recipe=repr(recipe), about=about,
                 replaced=np.array(replaced, dtype=str))
    os.replace(tmp, path)  # atomic: a second process never reads a half-written set
    return path


def _word_signals(word: str, recipe: Recipe) -> tuple[str, np.ndarray, list[int]]:
    """`recipe.takes` distinct signals of `word`: takes 0, 1, ..., a take whose audio the
    front-end refuses (or whose signal equals an earlier one) replaced by the next one."""
    from threadpoolctl import threadpool_limits

    from parlance.speech.features import SignalExtractor

    rows, seen, replaced, k = [], set(), [], 0
    with threadpool_limits(1):  # the base words' MFCC too: their last bits depend on the threads
        extractor = SignalExtractor.default()
        while len(rows) < recipe.takes:
            try:
                signal = extractor.signal(take_flac(word, k, recipe.voice, recipe.seed))
            except AudioError:
                signal = None
            if signal is None or signal.tobytes() in seen:
                replaced.append(k)
            else:
                rows.append(signal)
                seen.add(signal.tobytes())
            k += 1
    return word, np.stack(rows), replaced


def _read(path: pathlib.Path, recipe: Recipe) -> SimulationSet | None:
    """The set at `path` if it is there, whole and of this recipe; else None (rebuilt)."""
    try:
        with np.load(path, allow_pickle=False) as data:
            signals, words = data["signals"], tuple(str(w) for w in data["words"])
            ok = str(data["recipe"]) == repr(recipe) and words == recipe.words
            about, replaced = str(data["about"]), tuple(str(r) for r in data["replaced"])
    except (OSError, ValueError, KeyError, zipfile.BadZipFile):
        return None
    if not ok or signals.shape != (len(words), recipe.takes, signals.shape[-1]) or not np.isfinite(signals).all():
        return None
    return SimulationSet({w: signals[i] for i, w in enumerate(words)}, path, about, replaced)
