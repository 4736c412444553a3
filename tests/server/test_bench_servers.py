"""`parlance bench servers` (server/cli/multibench.py) end to end, small: two servers on its own
PostgreSQL, a SIGKILL of one, then a crash of the database under the load. The figures are the
bench's to print; what is checked here is what must hold at any size: nothing acknowledged lost,
every belief equal to a replay, the other server unharmed, refusals fast and only 503s while
the database is down, and answers again once it is back."""

from __future__ import annotations

import json

import pytest

from parlance.server.cli import pgcluster
from parlance.server.cli.main import main


@pytest.mark.slow
def test_a_small_bench_of_two_servers_loses_nothing_through_a_kill_and_a_database_crash(tmp_path, capsys):
    import os

    if not pgcluster.available():
        if os.environ.get("CI"):
            pytest.fail("PostgreSQL is not installed (apt-get install postgresql)")
        pytest.skip("PostgreSQL is not installed")
    out = tmp_path / "servers.json"
    assert main(["bench", "servers", "--teachers", "4", "--think", "0.5", "--seconds", "3",
                 "--repeat", "1", "--kills", "1", "--pg-restarts", "1", "--json", str(out)]) == 0
    f = json.loads(out.read_text())
    for c in f["postgresql_checks"] + [f["kill_run"]["check"], f["pg_restart_run"]["check"]]:
        assert c["lost"] == 0 and c["acknowledged"] > 0
        assert c["beliefs_unlike_replay"] == 0
    kill = f["kill_run"]
    assert kill["kills"] == 1 and kill["servers"]["1"]["errors"] == 0
    crash = f["pg_restart_run"]
    assert crash["pg_restarts"] == 1 and crash["answers_after_last_restart"] > 0
    for server in crash["servers"].values():   # refused, not hung, and only as "unavailable"
        assert set(server["failures"]) <= {"503"}, server["failures"]
    assert crash["failed_max_ms"] < 5000
    assert "PostgreSQL restart run: 1 crashes" in capsys.readouterr().out
