"""`parlance experiment`: the runner, the seeds and a smoke run of every experiment.

The smoke run checks that the outputs exist and are well formed, not the paper's numbers
(those come from a full run, committed under docs/results/).
"""

import argparse
import csv
from dataclasses import replace

import numpy as np
import pytest

from parlance.learner.experiments import cli
from parlance.learner.experiments.report import CURVE_COLUMNS, TABLE_COLUMNS, first_above, mean_sem, median_first_above
from parlance.learner.experiments.runner import run_experiment
from parlance.learner.experiments.specs import EXPERIMENTS, NAMES, get_experiment
from parlance.learner.teacher import SyntheticSource


def _parse(argv):
    parser = argparse.ArgumentParser(prog="parlance")
    cli.register(parser.add_subparsers(dest="command", required=True))
    return parser.parse_args(argv)


def test_every_result_of_section_III_B_is_an_experiment():
    assert NAMES == ("table1", "fig4", "fig5", "fig6", "fig7", "fig8", "fig9", "active", "active-reuse",
                     "frame", "goal-distance")
    assert len(EXPERIMENTS["table1"].curves) == 9 and len(EXPERIMENTS["fig7"].curves) == 10
    assert EXPERIMENTS["fig4"].iterations >= 200 and EXPERIMENTS["fig8"].iterations == 250
    with pytest.raises(ValueError, match="unknown experiment"):
        get_experiment("fig10")


def test_the_subcommand_has_the_documented_options():
    args = _parse(["experiment", "fig4"])
    assert (args.runs, args.jobs, args.seed, args.out, args.speech_dir) == (20, -1, 0, None, None)
    assert callable(args.func)
    with pytest.raises(SystemExit):
        _parse(["experiment", "fig10"])


def test_a_run_depends_on_seed_index_and_configuration_only_so_figures_share_runs():
    source = SyntheticSource()
    fig4 = get_experiment("fig4").with_iterations(6)
    table1 = get_experiment("table1").with_iterations(4)
    a = run_experiment(fig4, source, runs=2, seed=1, jobs=1, progress=False)
    b = run_experiment(table1, source, runs=2, seed=1, jobs=1, progress=False)
    assert np.array_equal(a.q["SVM"][:, :4], b.q["SVM, 1 word"])  # computed twice, same runs
    cache = {}
    run_experiment(fig4, source, runs=2, seed=1, jobs=1, progress=False, cache=cache)
    c = run_experiment(table1, source, runs=2, seed=1, jobs=1, progress=False, cache=cache)
    assert c.reused["SVM, 1 word"] == 2 and c.reused["SVM, 3 words"] == 0
    assert np.array_equal(c.q["SVM, 1 word"], b.q["SVM, 1 word"])


@pytest.mark.parametrize("jobs", [1, 2])
def test_one_pool_for_several_experiments_gives_their_results_one_by_one(jobs):
    from parlance.learner.experiments.runner import run_experiments

    source = SyntheticSource()
    # table1 first: fig4 then needs longer runs of its one-word configurations; fig5 reuses fig4's
    exps = [get_experiment("table1").with_iterations(3), get_experiment("fig4").with_iterations(5),
            get_experiment("fig5").with_iterations(4), get_experiment("fig9").with_iterations(3)]
    cache = {}
    one_by_one = [run_experiment(e, source, runs=2, seed=2, jobs=1, progress=False, cache=cache) for e in exps]
    pooled = list(run_experiments(exps, source, runs=2, seed=2, jobs=jobs, progress=False))
    assert [r.experiment.name for r in pooled] == [e.name for e in exps]
    for a, b in zip(one_by_one, pooled):
        assert a.reused == b.reused and a.cpu.keys() == b.cpu.keys() and b.pooled == len(exps)
        for label in a.q:
            assert np.array_equal(a.q[label], b.q[label]) and np.array_equal(a.q_top[label], b.q_top[label])
            assert np.array_equal(a.right[label], b.right[label])
    assert pooled[1].reused["SVM"] == 0 and pooled[2].reused["ε-greedy"] == 2
    assert all(c > 0 for c in pooled[1].cpu.values()) and pooled[2].cpu["ε-greedy"] == 0


def test_a_run_is_deterministic_given_its_seed():
    source = SyntheticSource()
    exp = get_experiment("fig9").with_iterations(4)
    a = run_experiment(exp, source, runs=2, seed=3, jobs=1, progress=False)
    b = run_experiment(exp, source, runs=2, seed=3, jobs=1, progress=False)
    for label in a.q:
        assert np.array_equal(a.q[label], b.q[label])
    c = run_experiment(exp, source, runs=2, seed=4, jobs=1, progress=False)
    assert not all(np.array_equal(a.q[k], c.q[k]) for k in a.q)


def test_the_goal_distance_curves_share_each_run_s_start_and_goal_at_each_distance():
    from parlance.learner.experiments.runner import curve_run
    from parlance.learner.planning import distances_from
    from parlance.learner.world import default_world

    exp = get_experiment("goal-distance")
    assert {c.config.goal_distance for c in exp.curves} == {0, 1, 2, 3, 4, None}
    assert len(exp.curves) == 6 * len(exp.panels) and exp.by_distance
    source = SyntheticSource()
    by_label = {c.label: c.config for c in exp.curves}
    for r in range(3):
        runs = {label: curve_run(replace(config, iterations=1), source, 0, r) for label, config in by_label.items()
                if config.goal_distance in (0, 2)}
        for d in (0, 2):
            pairs = {(x.start, x.goal) for label, x in runs.items() if by_label[label].goal_distance == d}
            assert len(pairs) == 1   # every selection teaches the same start and goal
            start, goal = pairs.pop()
            assert distances_from(default_world(), start)[goal] == d


def test_iterations_to_a_level_are_counted_from_one_and_never_is_infinite():
    q = np.array([[0.1, 0.6, 0.95], [0.1, 0.2, 0.3], [0.7, 0.8, 0.91]])
    assert list(first_above(q, 0.5)) == [2, np.inf, 1]
    assert median_first_above(q, 0.5) == 2
    assert median_first_above(q, 0.9) == 3
    mean, sem = mean_sem(q)
    assert np.allclose(mean, q.mean(0)) and np.allclose(sem, q.std(0, ddof=1) / np.sqrt(3))


@pytest.mark.slow
def test_smoke_run_of_all_writes_well_formed_outputs(tmp_path):
    # The shipped 12 takes a word: 6 answers a task (12 for fig9's two) never run out of them,
    # and the simulation set is never built by a test.
    args = _parse(["experiment", "all", "--runs", "2", "--iterations", "6", "--jobs", "2",
                   "--speech-dir", "shipped", "--out", str(tmp_path), "--no-progress"])
    assert args.func(args) == 0
    assert (tmp_path / "timing.md").exists()
    with open(tmp_path / "timing-runs.csv") as f:  # every run computed once, with its CPU time
        timed = list(csv.DictReader(f))
    assert {r["experiment"] for r in timed} <= set(NAMES) and all(float(r["cpu_s"]) >= 0 for r in timed)
    assert sum(r["experiment"] == "fig4" for r in timed) == 2 * len(EXPERIMENTS["fig4"].curves)
    assert not any(r["experiment"] == "fig5" and r["curve"] == "ε-greedy" for r in timed)  # fig4's runs
    for name in NAMES:
        out = tmp_path / name
        with open(out / "curves.csv") as f:
            rows = list(csv.DictReader(f))
        assert tuple(rows[0]) == CURVE_COLUMNS
        labels = {c.label for c in EXPERIMENTS[name].curves}
        assert {r["curve"] for r in rows} == labels
        assert len(rows) == 6 * len(labels)
        assert all(r["n_runs"] == "2" and 0 <= float(r["mean"]) <= 1 and float(r["sem"]) >= 0 for r in rows)
        assert (out / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        summary = (out / "summary.md").read_text()
        assert f"parlance experiment all --runs 2 --seed 0 --speech-dir shipped --out {tmp_path} --iterations 6" in summary
        assert "to q > 0.5" in summary and "to q > 0.9" in summary and "Commit: " in summary
        with open(out / "runs.csv") as f:
            runs = list(csv.reader(f))
        assert runs[0][:3] == ["curve", "run", "q1"] and len(runs) == 1 + 2 * len(labels)
        assert all(0 <= float(v) <= 1 for row in runs[1:] for v in row[2:] if v)
        with open(out / "top.csv") as f:
            tops = list(csv.reader(f))
        assert tops[0][:4] == ["curve", "run", "series", "t1"] and len(tops) == 1 + 2 * 2 * len(labels)
        assert {row[2] for row in tops[1:]} == {"q_top", "right"}
        assert "precision at 0.9" in summary and f"](../calibration/{name}.png)" in summary
        assert (tmp_path / "calibration" / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    calibration = (tmp_path / "calibration" / "summary.md").read_text()
    assert all(f"[{name}](../{name}/summary.md)" in calibration for name in NAMES)
    with open(tmp_path / "table1" / "table.csv") as f:
        table = list(csv.DictReader(f))
    assert tuple(table[0]) == TABLE_COLUMNS and len(table) == 9
    assert {(r["classifier"], r["words_per_meaning"]) for r in table} == {
        (c, str(w)) for c in ("gaussian", "svm", "logreg") for w in (1, 3, 6)}


def test_an_option_added_later_changes_no_run_that_does_not_use_it():
    """A run's moves and takes are seeded by its configuration's key: the options added after the
    published results are in it only when set, so those results stay reproducible."""
    from parlance.learner.agent import LearnerConfig
    from parlance.learner.experiments.runner import LATE_OPTIONS, config_key
    from parlance.learner.simulation import RunConfig

    plain = RunConfig()
    assert not any(name in config_key(plain) for name in LATE_OPTIONS)
    assert "em_warm_start=False" in config_key(plain)   # the others stay, set or not
    learning = replace(plain, learner=replace(plain.learner, learn_reliability=True))
    stronger = replace(plain, learner=replace(plain.learner, reliability_strength=3.0))
    keys = {config_key(c) for c in (plain, learning, stronger)}
    assert len(keys) == 3 and config_key(replace(plain, iterations=7)) == config_key(plain)
    assert LearnerConfig().learn_reliability is False


def test_the_frame_inferred_null_prior_keeps_the_runs_it_had():
    """The frame inferred got its own null prior (FRAME_NULL_PRIOR) after its results were made:
    at that default its runs keep the key, so the moves and takes, they had at ½; ½ set by hand
    is another configuration, so another key (the in-process cache holds runs by key)."""
    from parlance.learner.agent import FRAME_NULL_PRIOR, NULL_PRIOR, LearnerConfig
    from parlance.learner.experiments.runner import config_key
    from parlance.learner.simulation import RunConfig

    auto = RunConfig(LearnerConfig(frame="auto"), teacher_frame="guidance")
    half = replace(auto, learner=replace(auto.learner, null_prior=NULL_PRIOR))
    other = replace(auto, learner=replace(auto.learner, null_prior=0.8))
    assert auto.learner.null_prior == FRAME_NULL_PRIOR != NULL_PRIOR == RunConfig().learner.null_prior
    assert config_key(half) == config_key(auto) + " +(null_prior=0.5)"
    assert f"null_prior={FRAME_NULL_PRIOR}" not in config_key(auto)
    assert len({config_key(c) for c in (auto, half, other)}) == 3
    assert "null_prior=0.5" in config_key(RunConfig())
