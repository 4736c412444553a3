"""Every store test runs against both backends: the SQLite file (the default) and a real
PostgreSQL database (a fresh schema of the test run's cluster, tests/conftest.py)."""

from __future__ import annotations

import pytest

from parlance.sessions import SessionStore


@pytest.fixture(params=["sqlite", "postgresql"])
def new_store(request, tmp_path):
    """A callable giving a new, unopened store on this test's file or database (the same one
    at every call: what a restarted server, or another server, would open)."""
    url = None
    if request.param == "postgresql":
        url = request.getfixturevalue("postgres_cluster").create_schema()
    return lambda: SessionStore(tmp_path / "data", database=url)


@pytest.fixture
def store(new_store):
    with new_store() as s:
        yield s
