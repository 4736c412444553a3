"""A `parlance serve` as a child process: start it on a free port, wait until it answers, stop it
(for the benchmarks in `server.cli.bench` and the tests)."""

from __future__ import annotations

import os
import pathlib
import secrets
import socket
import subprocess
import sys
import tempfile
import time


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_server(data_dir: pathlib.Path, port: int, timeout: float = 60.0,
                 extra: tuple[str, ...] = ("--no-scene",),
                 env: dict | None = None) -> tuple[subprocess.Popen, float]:
    """Start ``parlance serve`` as a child process; return it and the seconds until
    /api/config answered. Raises RuntimeError if it dies or does not answer in time.
    The process's ``token`` is the token of the URL it prints (chosen here, through
    $PARLANCE_TOKEN): `auth_headers` signs a client in as the server's owner with it."""
    import httpx

    command = [sys.executable, "-m", "parlance.server.cli", "serve", "--port", str(port),
               "--data-dir", str(data_dir), *extra]
    token = (env or {}).get("PARLANCE_TOKEN") or secrets.token_urlsafe(32)
    t0 = time.perf_counter()
    # stderr into a file, not a pipe: nobody reads a pipe while the server runs, and a server
    # that wrote 64 kB to one (psycopg_pool's reconnection warnings) blocked for good.
    log = tempfile.TemporaryFile()
    proc = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=log,
                            env={**os.environ, **(env or {}), "PARLANCE_TOKEN": token})
    proc.token, proc.log = token, log
    url = f"http://127.0.0.1:{port}/api/config"
    try:
        while True:
            if proc.poll() is not None:
                raise RuntimeError(f"the server exited with code {proc.returncode}: {server_log(proc)}")
            try:
                if httpx.get(url, timeout=1.0).status_code == 200:
                    return proc, time.perf_counter() - t0
            except httpx.TransportError:
                pass
            if time.perf_counter() - t0 > timeout:
                raise RuntimeError(f"the server did not answer {url} within {timeout:.0f} s")
            time.sleep(0.05)
    except BaseException:  # timed out, or the caller was interrupted: no server left behind
        proc.kill()
        proc.wait()
        raise


def server_log(proc: subprocess.Popen, tail: int = 2000) -> str:
    """The last ``tail`` characters the server wrote to its stderr."""
    proc.log.seek(0)
    return proc.log.read().decode(errors="replace")[-tail:]


def auth_headers(proc: subprocess.Popen) -> dict[str, str]:
    """Headers that sign a request in as the owner of a server `start_server` started."""
    return {"Authorization": f"Bearer {proc.token}"}


def stop_server(proc: subprocess.Popen) -> None:
    proc.terminate()
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
