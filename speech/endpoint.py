"""Endpointing: find the spoken word inside a clip, then normalise its level.

librosa's `trim` uses a threshold fixed relative to the loudest frame, which keeps the whole clip
when background noise is within ~20 dB of the speech. Here the threshold is set from the clip's
own noise floor (a low percentile of frame energies), bounded so that clean and all-speech clips
also work. The word's weak edges (fricatives, a stop's release after its closure, breathy ends)
are found in the band above 2 kHz, where room noise is weak and steady and a fricative is not.
Parameters and their reasons: `speech.params`.
"""

from __future__ import annotations

import functools

import numpy as np
import scipy.signal

from parlance.speech.params import (
    EDGE_BAND_HZ, EDGE_GAP_FRAMES, EDGE_MARGIN_DB, EDGE_MAX_FRAMES, EDGE_RUN_FRAMES, FLOOR_MARGIN_DB,
    FRAME_LENGTH, HOP_LENGTH, LOW_MARGIN_DB, MAX_RANGE_DB, MIN_DROP_DB, NOISE_PERCENTILE, PAD_SECONDS,
    SAMPLE_RATE, SMOOTH_FRAMES, TARGET_RMS, WEAK_EDGES,
)


def frame_power(samples: np.ndarray) -> np.ndarray:
    """Mean power of each 25 ms frame (10 ms hop); frame k starts at sample k*hop."""
    x = np.asarray(samples, dtype=np.float64)
    x = x - x.mean()
    if len(x) < FRAME_LENGTH:
        x = np.pad(x, (0, FRAME_LENGTH - len(x)))
    n_frames = 1 + (len(x) - FRAME_LENGTH) // HOP_LENGTH
    # Power per frame from a cumulative sum of squares: O(n), no frame matrix.
    c = np.concatenate(([0.0], np.cumsum(x * x)))
    starts = np.arange(n_frames) * HOP_LENGTH
    return np.maximum((c[starts + FRAME_LENGTH] - c[starts]) / FRAME_LENGTH, 0.0)


def _smoothed_db(power: np.ndarray) -> np.ndarray:
    if SMOOTH_FRAMES > 1 and len(power) >= SMOOTH_FRAMES:
        half = SMOOTH_FRAMES // 2
        padded = np.pad(power, (half, SMOOTH_FRAMES - 1 - half), mode="edge")
        power = np.convolve(padded, np.ones(SMOOTH_FRAMES) / SMOOTH_FRAMES, mode="valid")
    return 10.0 * np.log10(np.maximum(power, 1e-12))


def _threshold(db: np.ndarray, margin_db: float) -> float:
    """`margin_db` over the noise floor (a low percentile of the frame energies), but no more
    than `MAX_RANGE_DB` under the loudest frame (a clean clip's floor means nothing)."""
    floor = float(np.percentile(db, NOISE_PERCENTILE))
    return max(floor + margin_db, float(db.max()) - MAX_RANGE_DB)


@functools.cache
def _edge_filter() -> np.ndarray:
    return scipy.signal.butter(4, EDGE_BAND_HZ, "highpass", fs=SAMPLE_RATE, output="sos")


def _extend(active: np.ndarray, i: int, step: int) -> int:
    """From frame i, walk in direction step over active frames; across a gap of at most
    `EDGE_GAP_FRAMES` inactive frames if `EDGE_RUN_FRAMES` active ones follow it (a stop's
    release after its closure, a fricative after a pause in the voicing)."""
    n = len(active)
    while True:
        while 0 <= i + step < n and active[i + step]:
            i += step
        run, j = 0, i + step
        while 0 <= j < n and abs(j - i) <= EDGE_GAP_FRAMES + EDGE_RUN_FRAMES:
            run = run + 1 if active[j] else 0
            if run == EDGE_RUN_FRAMES:
                break
            j += step
        if run < EDGE_RUN_FRAMES:
            return i
        i = j


def word_frames(samples: np.ndarray, weak_edges: bool = WEAK_EDGES) -> tuple[int, int] | None:
    """(first, last) frame of the word, or None if no frame stands out of the noise.

    Two thresholds (after Rabiner & Sambur): the word's core is every frame above the high
    threshold; its edges are then extended outwards while the energy stays above the low one.
    With weak_edges they go on, by at most `EDGE_MAX_FRAMES`, over frames whose energy above
    2 kHz stands `EDGE_MARGIN_DB` over that band's own floor, and across short gaps to such
    frames: the fricatives and releases that sit in the noise of the whole band ("six", "stop").
    """
    db = _smoothed_db(frame_power(samples))
    high = min(_threshold(db, FLOOR_MARGIN_DB), float(db.max()) - MIN_DROP_DB)
    low = min(_threshold(db, LOW_MARGIN_DB), high)
    core = np.flatnonzero(db > high)
    if core.size == 0:
        return None
    first, last = int(core[0]), int(core[-1])
    while first > 0 and db[first - 1] > low:
        first -= 1
    while last < len(db) - 1 and db[last + 1] > low:
        last += 1
    if weak_edges:
        band = _smoothed_db(frame_power(scipy.signal.sosfilt(_edge_filter(), samples)))
        # No cap under the band's peak here: if the band never stands out, nothing is a weak edge.
        active = (db > low) | (band > _threshold(band, EDGE_MARGIN_DB))
        first = max(_extend(active, first, -1), first - EDGE_MAX_FRAMES)
        last = min(_extend(active, last, 1), last + EDGE_MAX_FRAMES)
    return first, last


def speech_seconds(samples: np.ndarray) -> float:
    """Duration of the word without padding: the span of its frames, less what the frame
    length and the smoothing add to it (so a 0.1 s tone measures ~0.1 s)."""
    frames = word_frames(samples)
    if frames is None:
        return 0.0
    span = (frames[1] - frames[0] + 1) * HOP_LENGTH
    span -= (FRAME_LENGTH - HOP_LENGTH) + (SMOOTH_FRAMES - 1) * HOP_LENGTH
    return max(span, 0) / SAMPLE_RATE


def speech_bounds(samples: np.ndarray, weak_edges: bool = WEAK_EDGES) -> tuple[int, int]:
    """(start, stop) sample indices of the word: its first to its last frame, plus
    `PAD_SECONDS` each side. (0, 0) if there is no word."""
    frames = word_frames(samples, weak_edges)
    if frames is None:
        return 0, 0
    pad = int(round(PAD_SECONDS * SAMPLE_RATE))
    centre = FRAME_LENGTH // 2  # a frame stands for the sound at its centre
    start = max(0, frames[0] * HOP_LENGTH + centre - pad)
    stop = min(len(samples), frames[1] * HOP_LENGTH + centre + pad)
    return start, stop


def trim(samples: np.ndarray, weak_edges: bool = WEAK_EDGES) -> np.ndarray:
    """The word alone: samples between `speech_bounds`."""
    start, stop = speech_bounds(samples, weak_edges)
    return np.asarray(samples)[start:stop]


def normalise(samples: np.ndarray) -> np.ndarray:
    """Remove DC and scale to RMS `TARGET_RMS`, so the signal does not depend on how loud the
    teacher spoke or how far the microphone was."""
    x = np.asarray(samples, dtype=np.float64)
    x = x - x.mean()
    rms = np.sqrt(np.mean(x * x))
    return x * (TARGET_RMS / rms) if rms > 0 else x
