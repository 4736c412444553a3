"""`parlance bench speech`: time from a 1.5 s recording to its signal, and the import cost.

cold: the first `signal()` in a fresh process, without `warm_up()` (what a teacher would wait
for if the server skipped warm-up); first after warm-up: the first word after `warm_up()`, and
whether numba compiled anything for it (it must not); warm: later calls, beside the same calls
with the paper's front-end (one base voice: a third of the DTW work) as a reference measured in
the same run, alternating, so the ratio holds whatever the machine's load, and the CPU time
of the warm calls (what waiting for another process on a busy machine does not inflate); import: `import
speech.features`. Fresh processes run with OMP_NUM_THREADS=1 (as does the CLI). Figures are
medians.
"""

from __future__ import annotations

import io
import os
import statistics
import subprocess
import sys
import time

import numpy as np

_CHILD_COLD = """
import sys, time
clip = sys.stdin.buffer.read()
t = time.perf_counter()
from parlance.speech.features import signal_of
t_import = time.perf_counter() - t
t = time.perf_counter()
signal_of(clip)
print(t_import, time.perf_counter() - t)
"""


def bench_clip() -> bytes:
    """A 1.5 s FLAC: a shipped take of "release" centred in pink-ish noise 30 dB down."""
    import soundfile as sf

    from parlance.speech.database import shipped_database_dir
    from parlance.speech.params import SAMPLE_RATE

    word, _ = sf.read(shipped_database_dir() / "release" / "release-00.flac", dtype="float64")
    n = int(1.5 * SAMPLE_RATE)
    rng = np.random.default_rng(0)
    x = rng.standard_normal(n) * np.sqrt(np.mean(word**2)) * 10 ** (-30 / 20)
    start = (n - len(word)) // 2
    x[start : start + len(word)] += word[: n - start]
    buffer = io.BytesIO()
    sf.write(buffer, x, SAMPLE_RATE, format="FLAC", subtype="PCM_16")
    return buffer.getvalue()


def run(runs: int = 5, warm_runs: int = 50) -> dict:
    clip = bench_clip()
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
           "MKL_NUM_THREADS": "1"}
    imports, colds = [], []
    for _ in range(runs):
        out = subprocess.run([sys.executable, "-c", _CHILD_COLD], input=clip, env=env,
                             check=True, capture_output=True).stdout.split()
        imports.append(float(out[0]))
        colds.append(float(out[1]))

    from parlance.speech.dtw import _dtw_many
    from parlance.speech.features import SignalExtractor
    from parlance.speech.frontend import SETTINGS

    start = time.perf_counter()
    extractor = SignalExtractor.default()
    extractor.warm_up()
    warm_up_s = time.perf_counter() - start
    signatures = len(_dtw_many.signatures)
    t = time.perf_counter()
    extractor.signal(clip)
    first_ms = 1000 * (time.perf_counter() - t)
    compiled = len(_dtw_many.signatures) != signatures
    reference = SignalExtractor.default(SETTINGS["paper"])
    reference.warm_up()
    warms, references, cpu, reference_cpu = [], [], [], []
    for _ in range(warm_runs):
        for timed, times in ((extractor, warms), (reference, references)):
            t, c = time.perf_counter(), time.process_time()
            timed.signal(clip)
            times.append(time.perf_counter() - t)
            (cpu if timed is extractor else reference_cpu).append(time.process_time() - c)
    return {
        "warm_ms": 1000 * statistics.median(warms),
        "warm_cpu_ms": 1000 * statistics.median(cpu),
        "reference_cpu_ms": 1000 * statistics.median(reference_cpu),
        "reference_warm_ms": 1000 * statistics.median(references),
        "warm_over_reference": statistics.median(warms) / statistics.median(references),
        "first_after_warm_up_ms": first_ms,
        "compiled_after_warm_up": compiled,
        "cold_ms": 1000 * statistics.median(colds),
        "import_s": statistics.median(imports),
        "warm_up_s": warm_up_s,
        "runs": runs,
        "warm_runs": warm_runs,
        "load_average_1min": os.getloadavg()[0],
    }
