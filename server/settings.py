"""The server's settings: what `parlance serve` is told, in one typed object."""

from __future__ import annotations

import ipaddress
import pathlib
from dataclasses import dataclass

MAX_UPLOAD_BYTES = 5 * 2**20
"""A recording larger than 5 MB is refused before it is read (a word is ~100 kB as WAV)."""
MAX_IMPORT_BYTES = 200 * 2**20
"""A session archive holds every recording of a session: allow a few thousand words."""
MAX_FORM_OVERHEAD = 64 * 2**10
"""Room for the multipart boundaries and the small fields next to the recording."""
MAX_JSON_BYTES = 1 * 2**20
LEARNER_MEMORY_BYTES = 512 * 2**20
"""Learners kept in memory, in bytes of their arrays: a 300-step session's learner holds ~6 MB,
so 40 such sessions at once fit twice over, and the server stays well under 1.5 GB."""
DEFAULT_ACTION_SELECTION = "egreedy"
"""How the robot of a new session chooses its actions when the request does not say (one of
`learner.selection.STRATEGIES`)."""


@dataclass(frozen=True)
class Settings:
    data_dir: pathlib.Path = pathlib.Path("parlance-data")
    database: str | None = None
    """A PostgreSQL URL (postgresql://USER@HOST/DATABASE) that several servers share; None:
    SQLite in ``data_dir``."""
    host: str = "127.0.0.1"
    allowed_hosts: tuple[str, ...] = ()
    """More names the server answers to besides loopback names, IP addresses and ``host``
    (``--allowed-host``; ``.example.org`` also allows its subdomains, ``*`` any name)."""
    scene: bool = False
    """Start the viser 3D scene (``parlance serve`` does; tests do not)."""
    viser_port: int = 8080
    warm_up: bool = True
    """Compile the speech kernels before answering (the first word is then as fast as the rest)."""
    workers: int = 0
    """Worker processes for the learners and speech (0: in the HTTP process itself)."""
    learner_memory_bytes: int = LEARNER_MEMORY_BYTES
    """Learners kept in memory (their arrays); beyond it the least recently taught are dropped
    and replayed from the store when needed."""
    auth: bool = True
    """Ask who is asking. Off (``serve --auth off``, loopback only) every request is the
    owner's: the reference `parlance bench load --auth off` compares against."""
    allow_sign_up: bool = False
    """Let anyone who reaches the page make a teacher account (``serve --allow-sign-up``)."""
    keep_audio: bool = True
    """Keep the recordings (``serve --keep-audio no``: only their 20-dim signals are stored)."""
    url_token: str | None = None
    """The token of the URL a loopback server prints (random when None; $PARLANCE_TOKEN)."""


def is_loopback(host: str) -> bool:
    """Whether an address reaches this computer only (a loopback server's URL signs in)."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False
