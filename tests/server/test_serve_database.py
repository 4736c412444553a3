"""`parlance serve --database` (server/cli/serve.py): a URL that is not PostgreSQL's, or a
database that cannot be reached, is a sentence and an exit status before anything starts, from
the option or from $PARLANCE_DATABASE_URL; a reachable one is where the sessions go."""

from __future__ import annotations

import os
import subprocess
import sys

import httpx
import pytest

from parlance.server.cli.process import auth_headers, free_port, start_server, stop_server
from parlance.sessions import SessionStore


def serve(*extra: str, env: dict | None = None) -> subprocess.CompletedProcess:
    command = [sys.executable, "-m", "parlance.server.cli", "serve", "--no-scene", "--port",
               str(free_port()), *extra]
    environment = {k: v for k, v in os.environ.items() if k != "PARLANCE_DATABASE_URL"}
    return subprocess.run(command, capture_output=True, text=True, timeout=60,
                          env={**environment, **(env or {})})


def test_a_database_url_that_is_not_postgresql_is_refused_with_what_to_do(tmp_path):
    done = serve("--data-dir", str(tmp_path), "--database", "sqlite:///sessions.db")
    assert done.returncode == 2
    assert "PostgreSQL URL" in done.stderr and "Traceback" not in done.stderr


def test_a_database_that_cannot_be_reached_is_a_sentence_and_exit_1(tmp_path):
    url = f"postgresql://parlance:secret@127.0.0.1:{free_port()}/nowhere"
    for done in (serve("--data-dir", str(tmp_path), "--database", url),
                 serve("--data-dir", str(tmp_path), env={"PARLANCE_DATABASE_URL": url})):
        assert done.returncode == 1, done.stderr
        assert "Cannot use the database postgresql://parlance@127.0.0.1:" in done.stderr
        assert "refused" in done.stderr and "Check that PostgreSQL is running" in done.stderr
        assert "secret" not in done.stderr and "Traceback" not in done.stderr


@pytest.mark.slow
def test_the_sessions_of_a_server_started_with_the_environment_variable_are_in_the_database(
        tmp_path, postgres_url):
    port = free_port()
    proc, _ = start_server(tmp_path / "data", port, env={"PARLANCE_DATABASE_URL": postgres_url},
                           extra=("--no-scene", "--workers", "0"), timeout=180.0)
    try:
        r = httpx.post(f"http://127.0.0.1:{port}/api/sessions", timeout=30, headers=auth_headers(proc),
                       json={"frame": "feedback", "modality": "buttons", "seed": 1})
        assert r.status_code == 201, r.text
    finally:
        stop_server(proc)
    with SessionStore(tmp_path / "elsewhere", database=postgres_url) as store:
        assert [s.id for s in store.list()] == [r.json()["id"]]
    assert not (tmp_path / "data" / "parlance.sqlite3").exists()
