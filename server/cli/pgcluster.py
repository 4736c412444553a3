"""A throwaway PostgreSQL cluster in a temporary directory, for the tests and the multi-server
benchmark: `initdb` (trust authentication, loopback only), `pg_ctl start`, one database per
caller, `pg_ctl stop`, and the directory removed.

PostgreSQL refuses to run as root, so as root (CI) the cluster runs as the unprivileged user
``postgres`` (created by Debian's package) or ``nobody``, through ``runuser``. The binaries are
found on PATH or in Debian's ``/usr/lib/postgresql/<version>/bin``.
"""

from __future__ import annotations

import glob
import os
import pathlib
import pwd
import shutil
import subprocess
import tempfile
import time

from parlance.server.cli.process import free_port

SUPERUSER = "parlance"


def binary(name: str) -> str | None:
    """The path of a PostgreSQL program (``initdb``, ``pg_ctl``), or None if not installed."""
    found = shutil.which(name)
    if found:
        return found
    for folder in sorted(glob.glob("/usr/lib/postgresql/*/bin"), reverse=True):
        candidate = pathlib.Path(folder) / name
        if candidate.is_file():
            return str(candidate)
    return None


def available() -> bool:
    return binary("initdb") is not None and binary("pg_ctl") is not None


def _run_as() -> list[str]:
    """The prefix that runs a command as an unprivileged user when we are root."""
    if os.geteuid() != 0:
        return []
    for user in ("postgres", "nobody"):
        try:
            pwd.getpwnam(user)
        except KeyError:
            continue
        return ["runuser", "-u", user, "--"]
    raise RuntimeError("running as root and no unprivileged user (postgres, nobody) to run "
                       "PostgreSQL as")


class TemporaryCluster:
    """A PostgreSQL server on 127.0.0.1:``port`` with its data in a temporary directory.
    ``durable=False`` turns off fsync (faster tests; a killed server still loses nothing that
    was committed, only an OS crash could)."""

    def __init__(self, port: int | None = None, durable: bool = True):
        self.port = port or free_port()
        self.durable = durable
        self.root = pathlib.Path(tempfile.mkdtemp(prefix="parlance-pg-"))
        self.data = self.root / "data"
        self.log = self.root / "server.log"
        self._prefix = _run_as()
        self._databases = 0
        if self._prefix:
            user = pwd.getpwnam(self._prefix[2])
            os.chown(self.root, user.pw_uid, user.pw_gid)

    def _pg(self, *args: str, timeout: float = 120.0) -> None:
        name, *rest = args
        program = binary(name)
        if program is None:
            raise RuntimeError(f"PostgreSQL's {name} is not installed (apt-get install postgresql)")
        result = subprocess.run([*self._prefix, program, *rest], capture_output=True, text=True,
                                timeout=timeout, cwd=self.root)
        if result.returncode != 0:
            log = self.log.read_text(errors="replace")[-2000:] if self.log.exists() else ""
            raise RuntimeError(f"{name} failed ({result.returncode}): {result.stderr[-2000:]}"
                               f"{result.stdout[-500:]}\n{log}")

    def init(self) -> "TemporaryCluster":
        self._pg("initdb", "-D", str(self.data), "-A", "trust", "-U", SUPERUSER, "-E", "UTF8",
                 "--no-sync", "--no-instructions")
        return self

    def start(self) -> "TemporaryCluster":
        """Start the server (initialising the cluster the first time) and wait until it
        accepts connections."""
        if not (self.data / "PG_VERSION").exists():
            self.init()
        options = (f"-c listen_addresses=127.0.0.1 -p {self.port} "
                   f"-c unix_socket_directories={self.root} -c max_connections=200 "
                   f"-c fsync={'on' if self.durable else 'off'}")
        self._pg("pg_ctl", "-D", str(self.data), "-l", str(self.log), "-w", "-t", "60",
                 "-o", options, "start")
        return self

    def stop(self, mode: str = "fast") -> None:
        """``fast`` (disconnect clients, shut down cleanly) or ``immediate`` (as a crash: the
        next start recovers from the WAL)."""
        if (self.data / "postmaster.pid").exists():
            self._pg("pg_ctl", "-D", str(self.data), "-m", mode, "-w", "stop")

    def url(self, database: str = "postgres") -> str:
        return f"postgresql://{SUPERUSER}@127.0.0.1:{self.port}/{database}"

    def create_database(self, name: str | None = None) -> str:
        """A new empty database; its URL."""
        import psycopg

        self._databases += 1
        name = name or f"parlance_{os.getpid()}_{self._databases}"
        with psycopg.connect(self.url(), autocommit=True, connect_timeout=10) as conn:
            conn.execute(f'CREATE DATABASE "{name}"')
        return self.url(name)

    def create_schema(self, database: str = "postgres") -> str:
        """A new empty schema in ``database``, and a URL whose connections use it: an empty
        database for a test in a few milliseconds (a CREATE DATABASE takes ~0.3 s)."""
        import psycopg

        self._databases += 1
        name = f"parlance_{os.getpid()}_{self._databases}"
        with psycopg.connect(self.url(database), autocommit=True, connect_timeout=10) as conn:
            conn.execute(f'CREATE SCHEMA "{name}"')
        return f"{self.url(database)}?options=-csearch_path%3D{name}"

    def wait_ready(self, timeout: float = 30.0) -> None:
        import psycopg

        deadline = time.monotonic() + timeout
        while True:
            try:
                psycopg.connect(self.url(), connect_timeout=2).close()
                return
            except psycopg.OperationalError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.1)

    def cleanup(self) -> None:
        try:
            self.stop("immediate")
        finally:
            shutil.rmtree(self.root, ignore_errors=True)

    def __enter__(self) -> "TemporaryCluster":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.cleanup()


def crashing(cluster: TemporaryCluster, times: int, seed: int, down_s: float = 3.0):
    """A ``disrupt`` for `multibench.run_fleet`: ``times`` crashes of the database (``pg_ctl
    stop -m immediate``, recovered from its WAL at the next start), each after 2-4 s of load
    and down ``down_s``, then 5 s more of load to show the servers recover by themselves."""
    import time

    import numpy as np

    def disrupt(stop, run) -> dict:
        rng = np.random.default_rng([seed, 3])
        for _ in range(times):
            stop.wait(float(rng.uniform(2.0, 4.0)))
            cluster.stop("immediate")
            time.sleep(down_s)
            cluster.start()
        with run.lock:
            before = len(run.acknowledged)
        stop.wait(5.0)
        with run.lock:
            after = len(run.acknowledged)
        return {"pg_restarts": times, "down_s": down_s, "answers_after_last_restart": after - before}

    return disrupt
