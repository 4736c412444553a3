"""Fixtures shared by the whole suite: a real PostgreSQL server (the store's second backend).

One throwaway cluster per test run (`server.cli.pgcluster`), started on first use and stopped
at the end; each test that asks for ``postgres_url`` gets a database of its own. Where
PostgreSQL is not installed the tests that need it are skipped, except in CI (``CI`` set),
where `.ci/run` installs it and its absence fails them.
"""

from __future__ import annotations

import os

import pytest


@pytest.fixture(scope="session")
def postgres_cluster():
    from parlance.server.cli import pgcluster

    if not pgcluster.available():
        message = "PostgreSQL is not installed (apt-get install postgresql)"
        if os.environ.get("CI"):
            pytest.fail(message)
        pytest.skip(message)
    cluster = pgcluster.TemporaryCluster(durable=False).start()
    try:
        yield cluster
    finally:
        cluster.cleanup()


@pytest.fixture
def postgres_url(postgres_cluster) -> str:
    """The URL of a new, empty database on the test run's cluster."""
    return postgres_cluster.create_database()
