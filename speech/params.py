"""Every parameter of the speech pipeline, in one place, each with the reason for its value.

Changing any value here changes the signals, so `FINGERPRINT` (part of the feature-cache key)
covers them all: a cached signal is only reused if it was computed with exactly these values.
"""

from __future__ import annotations

import hashlib

# --- Decoding and checks (speech/decode.py) ----------------------------------------------
SAMPLE_RATE = 16000
"""Everything is resampled to 16 kHz: speech lives below 8 kHz, and the MFCC windows below are
defined in samples at this rate."""
MAX_SECONDS = 10.0
"""A teaching word is a word, not a speech; longer clips are rejected before any processing."""
MIN_SPEECH_SECONDS = 0.1
"""After trimming silence, less than this is a click or a breath, not a word."""
SILENCE_DBFS = -60.0
"""A clip whose RMS (after removing DC) is below -60 dBFS holds no usable speech."""
RESAMPLE_TYPE = "soxr_hq"
"""librosa's default resampler (soxr, high quality); fast and band-limited."""

# --- Endpointing (speech/endpoint.py) ------------------------------------------------------
FRAME_LENGTH = 400
"""25 ms energy frames, the same window as the MFCC."""
HOP_LENGTH = 160
"""10 ms hop, the same as the MFCC."""
NOISE_PERCENTILE = 10.0
"""The clip's own noise floor is the 10th percentile of its frame energies: words are short and
recordings are padded, so at least a tenth of the frames is background."""
FLOOR_MARGIN_DB = 9.0
"""High threshold: the word's core is every frame whose (smoothed) energy is 9 dB above the
noise floor; stationary noise frames of 25 ms fluctuate by a dB or two, so 9 dB is clear of
it."""
LOW_MARGIN_DB = 4.0
"""Low threshold: the core is extended outwards while the energy stays 4 dB above the floor,
to keep weak onsets and final fricatives ("kinds") that sit close to the noise at 20 dB SNR."""
MAX_RANGE_DB = 45.0
"""On a clean (near-digital-silence) clip the noise floor is meaningless; the threshold is then
held at no more than 45 dB below the loudest frame."""
MIN_DROP_DB = 12.0
"""If the clip is nearly all speech (no floor to speak of), the threshold is at least 12 dB
below the loudest frame, so the word is never cut into."""
SMOOTH_FRAMES = 3
"""Frame energies are averaged over 3 frames (30 ms) so a single noise spike does not count as
speech onset."""
WEAK_EDGES = True
EDGE_BAND_HZ = 2000.0
EDGE_MARGIN_DB = 4.0
EDGE_GAP_FRAMES = 8
EDGE_RUN_FRAMES = 2
EDGE_MAX_FRAMES = 10
"""Weak edges (issue 12): beyond where the whole band's energy falls under the low threshold,
the word goes on over frames whose energy above 2 kHz (4th-order Butterworth high-pass) is 4 dB
over that band's own floor, and across a gap of up to 8 frames (80 ms, a stop's closure) to 2
such frames in a row, by at most 10 frames (100 ms) each side. Room noise is mostly
low-frequency and, above 2 kHz, weak and steady (a 25 ms frame varies by about a dB), while
fricatives and releases are strongest there and sit in the noise of the whole band. The band's
threshold has no cap under its peak (unlike the whole band's, `MIN_DROP_DB`): if the band never
stands out of its noise, nothing is a weak edge. Measured with docs/speech/measure_endpointing.py
(docs/speech.md), without -> with: on the shipped espeak database, against exact word edges,
takes whose end is cut by more than 50 ms 0.56 -> 0.42, share of the word kept 0.855 -> 0.891;
on the real recordings against WebRTC's VAD, codas cut 0.15 -> 0.10, onsets 0.06 -> 0.01;
noise kept of the silence around the word 18 -> 21 ms (espeak), 16 -> 17 ms (noisy real
takes). `parlance speech check --compare first-round` over 5 cross-validation seeds: people
mean 0.916 -> 0.930, worst speaker 0.873 -> 0.879, worst ratio 0.48 -> 0.47, espeak 0.967 ->
0.965 (less than a take of 288); the learner (3 words per meaning, 30 paired runs on each of 4
speakers) in the docs. Without the 100 ms limit, breath and the long weak tails of some
telephone prompts came in and accuracy fell on fr-armelle (0.969 -> 0.911 with standardised
signals). Bridging gaps without the band cut more codas (0.49) for about the same accuracy."""
PAD_SECONDS = 0.03
"""30 ms of context kept on each side of the detected word (soft onsets and releases)."""
TARGET_RMS = 0.1
"""Level normalisation: the trimmed word is scaled to RMS 0.1 (-20 dBFS) after removing DC."""

# --- Features (speech/features.py) -----------------------------------------------------
N_MFCC = 12
"""12 MFCC per frame, as in the paper; c0 (overall level) is dropped."""
N_FFT = 400
"""FFT size = window length (25 ms): no zero padding, 201 frequency bins."""
WIN_LENGTH = 400
"""25 ms analysis window at 16 kHz."""
MFCC_HOP = 160
"""10 ms hop: librosa's default (512 samples = 32 ms) leaves a short word with ~10 frames."""
N_MELS = 40
"""40 mel bands, the usual choice for 16 kHz speech."""
FMIN = 100.0
FMAX = 4000.0
"""Mel bands span 100 Hz to 4 kHz, the band every microphone and telephone line carries. Measured
with `parlance speech check --compare` on the development set of real people (7 speakers,
telephone recordings; docs/speech.md): with the full 20-8000 Hz band, the base words' energy
above 4 kHz, absent from a telephone recording, dominates the distance, and accuracy was
0.64-0.79; with 20-4000 Hz it was 0.73-0.92 (and 0.955 instead of 0.927 on the shipped
espeak database); raising the lower edge to 100 Hz (mains hum, telephone high-pass) added
about 0.01 more on the people."""
CEPSTRAL_MEAN_NORMALISATION = True
"""Per-utterance cepstral mean subtraction: on. It removes the channel (microphone, line) that
the base words and the teacher do not share. With the 4 kHz band and one base voice, mean
accuracy over the 7 real speakers went 0.829 -> 0.873 (espeak database 0.955 -> 0.944). With
everything else kept (three voices, DTW band), it is worth 0.823 -> 0.875 on the worst speaker,
0.909 -> 0.914 on the mean and 0.555 -> 0.476 on the worst ratio, for 0.972 -> 0.969 on espeak
(docs/speech/explore_frontend.py). Mean-and-variance normalisation has the best mean (0.935) but
the worst speaker falls to 0.844, the worst ratio rises to 0.55 and espeak to 0.941; delta
features changed nothing (within a take): both left out. Before issue 12 (one espeak speaker
only) it was off: on the shipped database alone it made no difference."""
DTW_SYMMETRIC2 = True
DTW_BAND = 0.1
"""DTW (speech/dtw.py) with the symmetric2 step pattern (a diagonal step weighs 2, the
distance is divided by n + m) and a slope constraint: cells within 0.1 x the longer word's
length of the diagonal. Measured on the development set and the espeak database (4 kHz band,
mean normalisation, three base voices; the unconstrained symmetric1 pattern before): people
0.908 mean / 0.854 worst accuracy, worst ratio 0.549, espeak 0.941 / ratio 0.515 ->
band 0.2 alone 0.920 / 0.870, ratio 0.508, espeak 0.965; band 0.1 alone 0.920 / 0.859, ratio
0.509, espeak 0.958 / 0.537; symmetric2 alone 0.895 / 0.839, espeak 0.979; band 0.1 with
symmetric2 0.915 / 0.875, worst ratio 0.475, espeak 0.976 / 0.481 (band 0.07 and 0.15 with
symmetric2: within 0.005 of it); with the product's kernel (`--frontend no-slope` against
the default): 0.908 / 0.854, worst ratio 0.55, espeak 0.941 -> 0.914 / 0.875, worst ratio
0.48, espeak 0.969 / 0.48. Without a constraint, the warping folds long stretches of a
recording onto a few frames of a base word whatever their content, which makes all distances
alike; the band also skips ~70 % of the cells, paying for the three voices."""
LOG_SIGNAL = True
"""The signal is log(1 + DTW distance). DTW distances are positive and their spread grows with
their size (a far word varies more in absolute terms than a near one); the log evens that out
and makes each dimension closer to Gaussian, which the paper's Gaussian classifier assumes.
The 1 keeps the signal finite for a recording identical to a base word (distance 0); distances
between different words are ~50-100, so it barely matters otherwise. Measured on the shipped
database the check's accuracy is the same either way (0.941 log vs 0.944 raw)."""

STANDARDISE_SIGNAL = False
"""Standardising each signal's 20 log distances across the base words (minus their mean, over
their standard deviation; `--frontend standardised`): off. It separates words better in
`parlance speech check`, but the learner does not need fewer answers with it. The idea: how
far a recording is from all base words grows with whatever it does not share with them
(channel, noise, voice); which base words it is nearer to than to the others is the word.
Measured (issue 12, docs/speech.md), without -> with: `speech check` accuracy over 5
cross-validation seeds, people mean 0.930 -> 0.956, worst speaker 0.879 -> 0.911, speakers at
0.93 or more 3 -> 6 of 7, worst same/different ratio 0.47 -> 0.42, espeak 0.965 -> 0.976; but
answers until q > 0.9 (docs/speech/speech_learning.py, guidance, 3 words per meaning, 30 paired
runs on each of es-co, it-carlo, fr-june and espeak) 47.0 -> 49.9 mean, 44 -> 46 median, 58
runs of 120 slower and 50 faster (Wilcoxon p 0.08; fr-june 46.1 -> 54.9, p 0.01); with one word
per meaning both 35. Other per-recording transforms (docs/speech/explore_signal_transforms.py,
docs/speech/signal-transforms.txt; check accuracy, people mean / worst): minus the mean only
0.955 / 0.916 (the learner, 10 runs: no better than without), distances over their mean 0.956 /
0.914, a softmin 0.955 / 0.914; minus the minimum 0.945 / 0.900 and ranks 0.938 / 0.900.
(Standardising each dimension over a database instead changes nothing for the check: the
per-word Gaussian is invariant to a shift and scale per dimension.)"""

# --- Base words (paper III-A.3) ----------------------------------------------------------
BASE_WORDS = (
    "error", "acquisition", "difficulties", "semantic", "track", "computer", "explored",
    "distribution", "century", "reinforcement", "almost", "language", "alone", "kinds",
    "humans", "axons", "primitives", "vision", "nature", "building",
)
"""The paper's 20 base words, in the paper's order (= the order of the signal's dimensions)."""
N_BASE = len(BASE_WORDS)
BASE_VOICES = ("en-gb", "en-us", "en+f3")
"""The base words are spoken by three espeak-ng voices (British male, American male, a female
variant); the distance to a base word is the mean of the distances to its three takes, so the
signal depends less on one synthetic voice's quirks. Measured with the product (`parlance speech
check --frontend one-voice`, docs/speech.md): one voice, people 0.907 mean / 0.865 worst,
espeak 0.972; three voices 0.914 / 0.875, espeak 0.969: small, but 5 of 7 speakers gain and
one loses a take. Seven voices (docs/speech/explore_frontend.py) added nothing (0.914 / 0.870);
the minimum over voices instead of the mean scored the same on people (0.865 vs 0.863 mean,
before the DTW band) but lost on espeak (0.934 vs 0.962). Per-base-word standardisation of the distances
(by the base words' distances to each other) changed nothing: the per-word Gaussian is
invariant to a shift and scale per dimension."""

AUDIO_SUFFIXES = (".wav", ".flac", ".ogg")

_VERSION = 2
"""Bump when the algorithm changes in a way the values above do not capture."""

FINGERPRINT = hashlib.sha256(
    repr((
        _VERSION, SAMPLE_RATE, MAX_SECONDS, MIN_SPEECH_SECONDS, SILENCE_DBFS, RESAMPLE_TYPE,
        FRAME_LENGTH, HOP_LENGTH, NOISE_PERCENTILE, FLOOR_MARGIN_DB, LOW_MARGIN_DB, MAX_RANGE_DB, MIN_DROP_DB,
        SMOOTH_FRAMES, WEAK_EDGES, EDGE_BAND_HZ, EDGE_MARGIN_DB, EDGE_GAP_FRAMES, EDGE_RUN_FRAMES,
        EDGE_MAX_FRAMES, PAD_SECONDS, TARGET_RMS, N_MFCC, N_FFT, WIN_LENGTH, MFCC_HOP, N_MELS, FMIN, FMAX,
        CEPSTRAL_MEAN_NORMALISATION, LOG_SIGNAL, STANDARDISE_SIGNAL, BASE_VOICES, DTW_SYMMETRIC2, DTW_BAND,
    )).encode()
).hexdigest()[:16]
