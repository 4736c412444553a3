"""A simulated speaker: takes of a word made with espeak-ng and sox, each take perturbed.

The shell around two programs (espeak-ng and sox must be on PATH; only building a database
needs them): scripts/make_speech_database.py writes the shipped database's FLAC files with it,
and `speech.simulation_set` the simulation set's signals. Deterministic: every random choice
of take k of a word comes from a generator seeded by (seed, voice, word, k), and sox runs
without dither, so take k is the same file whoever makes it, and whatever else is made.

Why the perturbations: espeak-ng says a word identically every time (the DTW distance between
two takes was ~0.2 of the distance between two words), far easier than a person. Each take
therefore draws, independently:
  * espeak-ng: speed 125-195 wpm, pitch 25-75, and the word said plainly, as a statement (.),
    an exclamation (!) or a question (?), which changes its intonation;
  * sox: tempo x0.88-1.15, pitch shift -150..+150 cents, a microphone band (high-pass
    60-250 Hz, low-pass 3.5-7.5 kHz), and on one take in three a small room reverb;
  * numpy: leading and trailing silence of 0.05-0.30 s, a level of -26..-6 dBFS peak, and
    pink-ish background noise at 15-35 dB SNR (relative to the word's RMS).
Takes are 16 kHz mono 16-bit FLAC. Words are short teaching words, none of them a base word.
"""

from __future__ import annotations

import io
import shutil
import subprocess
import zlib

import numpy as np

from parlance.speech.errors import DatabaseError
from parlance.speech.params import BASE_WORDS, SAMPLE_RATE

WORDS = (
    "yes", "no", "good", "bad", "left", "right", "grasp", "release",
    "correct", "wrong", "great", "stop", "okay", "nope", "west", "east",
    "take", "drop", "up", "down", "north", "south", "forward", "wait",
)
"""24 words: enough for 4 guidance meanings x 6 words; yes/no and left/right/grasp/release are
the pairs the checks report on."""
VOICE = "en-us+m3"
"""The shipped simulated teacher. Other voices (en+f2, en-gb+m1, en-us+f4, ...) via --voice."""
SEED = 2013
TOOLS = ("espeak-ng", "sox")

assert not set(WORDS) & set(BASE_WORDS)


def check_tools() -> None:
    """Raise `DatabaseError` naming the missing program if espeak-ng or sox is not on PATH."""
    for tool in TOOLS:
        if shutil.which(tool) is None:
            raise DatabaseError(f"{tool} is not on PATH; install it (apt-get install espeak-ng sox).")


def tool_versions() -> str:
    """'espeak-ng X; sox Y': recorded beside what was built with them."""
    out = []
    for tool, flag in (("espeak-ng", "--version"), ("sox", "--version")):
        try:
            text = subprocess.run([tool, flag], capture_output=True, text=True).stdout.strip()
        except OSError:
            text = "missing"
        line = text.splitlines()[0].split("Data at")[0] if text else tool
        out.append(" ".join(line.split()))
    return "; ".join(out)


def take_rng(word: str, k: int, voice: str = VOICE, seed: int = SEED) -> np.random.Generator:
    """The generator of take k of `word`: a function of (seed, voice, word, k) alone."""
    return np.random.default_rng([seed, zlib.crc32(voice.encode()), zlib.crc32(word.encode()), k])


def draws(rng: np.random.Generator) -> dict:
    """A take's random choices, before its noise (whose draws depend on the take's length): the
    speaking style, the sox effects, and the silence before and after the word in samples (so
    docs/speech/measure_endpointing.py knows each shipped take's true word edges)."""
    d = {"ending": str(rng.choice(["", ".", "!", "?"])), "speed": int(rng.integers(125, 196)),
         "pitch": int(rng.integers(25, 76))}
    d["effects"] = [
        "tempo", "-s", f"{rng.uniform(0.88, 1.15):.3f}",
        "pitch", f"{rng.uniform(-150, 150):.0f}",
        "highpass", f"{rng.uniform(60, 250):.0f}",
        "lowpass", f"{rng.uniform(3500, 7500):.0f}",
    ]
    if rng.random() < 1 / 3:
        d["effects"] += ["reverb", f"{rng.uniform(10, 40):.0f}", "50", f"{rng.uniform(10, 40):.0f}"]
    d["lead"], d["tail"] = (int(rng.uniform(0.05, 0.30) * SAMPLE_RATE) for _ in range(2))
    return d


def take(word: str, voice: str, rng: np.random.Generator) -> np.ndarray:
    """One perturbed take of `word`: float32 samples at 16 kHz."""
    d = draws(rng)
    wav = subprocess.run(
        ["espeak-ng", "-v", voice, "-s", str(d["speed"]), "-p", str(d["pitch"]), "-a", "100", "--stdout",
         word + d["ending"]],
        check=True, capture_output=True,
    ).stdout
    raw = subprocess.run(
        ["sox", "-D", "-t", "wav", "-", "-t", "f32", "-c", "1", "-", *d["effects"],
         "rate", "-v", str(SAMPLE_RATE)],
        input=wav, check=True, capture_output=True,
    ).stdout
    word_samples = np.frombuffer(raw, dtype=np.float32).astype(np.float64)
    # espeak-ng pads its output with silence of its own; cut it so the padding is ours.
    loud = np.flatnonzero(np.abs(word_samples) > 1e-3 * np.abs(word_samples).max())
    word_samples = word_samples[loud[0] : loud[-1] + 1]
    active = word_samples[np.abs(word_samples) > 0.01 * np.abs(word_samples).max()]
    word_rms = np.sqrt(np.mean(active**2))
    x = np.concatenate([np.zeros(d["lead"]), word_samples, np.zeros(d["tail"])])
    snr_db = rng.uniform(15, 35)
    x = x + pink_noise(len(x), rng) * word_rms * 10 ** (-snr_db / 20)
    peak_dbfs = rng.uniform(-26, -6)
    x = x * (10 ** (peak_dbfs / 20) / np.abs(x).max())
    return x.astype(np.float32)


def take_flac(word: str, k: int, voice: str = VOICE, seed: int = SEED) -> bytes:
    """Take k of `word` as the bytes of its 16-bit FLAC file."""
    import soundfile as sf

    buffer = io.BytesIO()
    sf.write(buffer, take(word, voice, take_rng(word, k, voice, seed)), SAMPLE_RATE, format="FLAC",
             subtype="PCM_16")
    return buffer.getvalue()


def pink_noise(n: int, rng: np.random.Generator) -> np.ndarray:
    """Unit-RMS noise with a 1/f power spectrum (closer to room noise than white noise)."""
    spectrum = np.fft.rfft(rng.standard_normal(n))
    f = np.fft.rfftfreq(n, 1 / SAMPLE_RATE)
    spectrum /= np.sqrt(np.maximum(f, 20.0))
    noise = np.fft.irfft(spectrum, n)
    return noise / np.sqrt(np.mean(noise**2))
