"""The feature cache: signals keyed by (file content, extractor fingerprint), so experiments do
not recompute features and an edited recording or a changed parameter never reuses a stale one.

It lives in the user cache directory (platformdirs; override with PARLANCE_CACHE_DIR), outside
git. One small .npy per recording; a missing, corrupt or unwritable cache only costs time.
"""

from __future__ import annotations

import hashlib
import os
import pathlib

import numpy as np


def cache_root() -> pathlib.Path:
    """Parlance's cache: $PARLANCE_CACHE_DIR, else the platform's user cache dir."""
    override = os.environ.get("PARLANCE_CACHE_DIR")
    if override:
        return pathlib.Path(override)
    import platformdirs

    return pathlib.Path(platformdirs.user_cache_dir("parlance"))


def cache_dir() -> pathlib.Path:
    """Where cached signals live: cache_root()/speech-signals."""
    return cache_root() / "speech-signals"


class SignalCache:
    """get/put a (20,) signal by the bytes of a recording and an extractor fingerprint."""

    def __init__(self, fingerprint: str, root: pathlib.Path | None = None):
        self.fingerprint = fingerprint
        self.root = (root or cache_dir()) / fingerprint

    def key(self, content: bytes) -> str:
        return hashlib.sha256(content).hexdigest()

    def get(self, key: str) -> np.ndarray | None:
        try:
            value = np.load(self.root / key[:2] / f"{key}.npy", allow_pickle=False)
        except (OSError, ValueError):
            return None
        return value if value.ndim == 1 and np.all(np.isfinite(value)) else None

    def put(self, key: str, value: np.ndarray) -> None:
        path = self.root / key[:2] / f"{key}.npy"
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_suffix(f".{os.getpid()}.tmp")
            with open(tmp, "wb") as f:
                np.save(f, np.asarray(value, dtype=np.float64), allow_pickle=False)
            os.replace(tmp, path)  # atomic: parallel workers never read a half-written file
        except OSError:
            pass
