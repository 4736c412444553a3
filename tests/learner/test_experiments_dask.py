"""`parlance experiment NAME --scheduler ADDRESS`: the runs on a dask.distributed cluster give
exactly the local results for the same seed (learner/experiments/runner.py, cli.py)."""

from __future__ import annotations

import argparse

import numpy as np
import pytest

from parlance.learner.experiments import cli, runner
from parlance.learner.experiments.specs import get_experiment
from parlance.learner.teacher import SyntheticSource

distributed = pytest.importorskip("distributed")


def _parse(argv):
    parser = argparse.ArgumentParser(prog="parlance")
    cli.register(parser.add_subparsers(dest="command", required=True))
    return parser.parse_args(argv)


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None, silence_logs=40) as c:
        yield c


def test_runs_on_a_two_worker_cluster_are_exactly_the_local_runs(cluster):
    experiment = get_experiment("fig7").with_iterations(6)
    source = SyntheticSource()
    local = runner.run_experiment(experiment, source, runs=2, seed=5, jobs=1, progress=False)
    dask = runner.run_experiment(experiment, source, runs=2, seed=5, progress=False,
                                 scheduler=cluster.scheduler_address)
    assert set(dask.q) == set(local.q) and len(local.q) > 1
    for label in local.q:
        assert np.array_equal(dask.q[label], local.q[label]), label
    with distributed.Client(cluster.scheduler_address) as client:
        assert len(client.scheduler_info()["workers"]) == 2


def test_the_command_with_a_scheduler_writes_the_local_results(tmp_path, cluster):
    def run(out, *extra):
        args = _parse(["experiment", "fig5", "--runs", "2", "--iterations", "4", "--seed", "3",
                       "--out", str(out), "--no-progress", *extra])
        return args.func(args)

    assert run(tmp_path / "local", "--jobs", "1") == 0
    assert run(tmp_path / "dask", "--scheduler", cluster.scheduler_address) == 0
    local = (tmp_path / "local" / "curves.csv").read_text()
    assert (tmp_path / "dask" / "curves.csv").read_text() == local


def test_an_unreachable_scheduler_is_a_message_and_exit_1(tmp_path, capsys, monkeypatch):
    from parlance.server.cli.process import free_port

    monkeypatch.setattr(runner, "CONNECT_TIMEOUT", "1s")
    address = f"tcp://127.0.0.1:{free_port()}"
    args = _parse(["experiment", "fig5", "--runs", "1", "--iterations", "2", "--out",
                   str(tmp_path), "--no-progress", "--scheduler", address])
    assert args.func(args) == 1
    assert f"cannot run on the cluster at {address}" in capsys.readouterr().err
