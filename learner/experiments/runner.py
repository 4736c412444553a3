"""Running an experiment: every curve x every run, spread over processes with joblib.

Seeds. A run is a function of ``(seed, r, configuration)``: run ``r`` draws its start and goal
states (and, per frame and number of words per meaning, the teacher's words) from
``SeedSequence([seed, r])``, so every curve compared in a figure, and in every figure, shares
them run by run (a paired comparison); the run's own randomness (actions, which take of a
word is spoken, mistakes) comes from ``SeedSequence([seed, configuration, r])``. So the same
configuration gives the same runs wherever it appears (Table I's one-word column is Fig. 4 at
iteration 100; Fig. 5's ε-greedy curve is Fig. 4's Gaussian one), and a ``cache`` shared
between experiments computes them once: a run of n iterations is the prefix of a longer one.

Parallelism. The runs are independent tasks. Locally they go to
``joblib.Parallel(n_jobs=jobs)`` without naming a backend, so the caller's joblib
configuration decides where they run (loky processes by default; ``--backend ray`` registers
Ray's). On a cluster, ``scheduler="tcp://host:8786"`` (``parlance experiment NAME --scheduler
ADDRESS``) submits them to a ``dask.distributed`` scheduler: the signal source is sent to the
workers once, each run is one task, and the results are gathered as they finish. A run is a
pure function of its task and the source, so the results are identical to the local ones for
the same seed. Workers use one BLAS thread each (start them with ``--nthreads 1``).
"""

from __future__ import annotations

import os
import time
import zlib
from dataclasses import dataclass, replace

import numpy as np

from parlance.learner.experiments.specs import Experiment
from parlance.learner.frame_teacher import vocabulary_frame
from parlance.learner.planning import goal_at_distance
from parlance.learner.simulation import RunConfig, RunResult, run
from parlance.learner.teacher import assign_words
from parlance.learner.world import default_world

THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def _key(text: str) -> int:
    return zlib.crc32(text.encode())


LATE_OPTIONS = ("learn_reliability", "reliability_strength", "evidence", "frame_switch", "known_selection",
                "discriminative_focus", "em_restart", "units_gate")
"""Learner options added after the results in docs/results were made: in a run's key only when
they differ from their defaults, so that adding an option leaves the moves and takes of every
configuration that does not use it as they were (each new field used to change them all)."""
KEYED_AS = {"null_prior": 0.5}
"""Options whose default became the frame's own after the results were made: at its frame's
default a run's key reads the value every frame had then (the frame inferred's null prior,
learner.agent.FRAME_NULL_PRIOR, keeps the moves and takes it had at ½), and that old value,
where it is no longer the default, is marked as a late option is (so the keys stay distinct)."""


def config_key(config: RunConfig) -> str:
    """What a run depends on, besides the seed and its index: the configuration, less its length."""
    learner = config.learner
    defaults = type(learner)(frame=learner.frame, score=learner.score)  # the frame's own defaults
    text = repr(replace(config, iterations=0))
    late = []
    for name in LATE_OPTIONS:
        value = getattr(learner, name)
        text = text.replace(f", {name}={value!r}", "", 1)
        if value != getattr(defaults, name):
            late.append(f"{name}={value!r}")
    for name, then in KEYED_AS.items():
        value, default = getattr(learner, name), getattr(defaults, name)
        if value == default:
            text = text.replace(f", {name}={value!r}", f", {name}={then!r}", 1)
        elif value == then:
            late.append(f"{name}={value!r}")
    return text + (f" +({', '.join(late)})" if late else "")


def shared_rng(seed: int, r: int, *extra: int) -> np.random.Generator:
    """What every curve of run ``r`` shares: start, goal and (per ``extra``) the words."""
    return np.random.default_rng(np.random.SeedSequence([seed, r, *extra]))


def run_rng(seed: int, key: str, r: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([seed, _key(key), r]))


def run_words(config: RunConfig, source, seed: int, r: int) -> dict:
    frame = vocabulary_frame(config.schedule)  # the teacher's: a known-frame curve's words too
    rng = shared_rng(seed, r, _key(frame.name), config.words_per_meaning)
    return assign_words(frame, source.words, config.words_per_meaning, rng)


def curve_run(config: RunConfig, source, seed: int, r: int, *, words: dict | None = None,
              key: RunConfig | None = None, each_step=None) -> RunResult:
    """Run ``r`` of a curve exactly as :func:`simulate` runs it (its start, goal, words and
    random stream), with the whole :class:`RunResult`, for scripts that read more than q(xi*).
    ``key``: the configuration whose random stream the run draws from (default ``config``),
    so that a variant of a curve can be taught with the curve's own moves and takes."""
    start, goal = (int(v) for v in shared_rng(seed, r).integers(default_world().n_states, size=2))
    if config.goal_distance is not None:  # shared by every curve of run r at this distance
        goal = goal_at_distance(default_world(), start, config.goal_distance,
                                shared_rng(seed, r, _key("goal distance"), config.goal_distance))
    words = run_words(config, source, seed, r) if words is None else words
    return run(config, source, run_rng(seed, config_key(key or config), r), start=start, goal=goal,
               words=words, each_step=each_step)


MEASURES = {"goal": lambda result: result.q_true,      # q(xi*), the paper's measure
            "frame": lambda result: result.q_frame,    # q(the teacher's frame), issue 24
            # q of the most likely task when it is not the taught one, else 0 (confidently wrong: >= 0.9)
            "wrong": lambda result: np.where(result.top_goal != result.goal, result.q_top, 0.0)}


@dataclass(frozen=True)
class Task:
    """One run of one curve (fig9: one run of both phases), or of several curves that read
    different measures (:data:`MEASURES`) of the same run (one configuration)."""
    curves: tuple[str, ...]
    configs: tuple[RunConfig, ...]
    r: int
    seed: int
    measures: tuple[str, ...] = ()   # per curve; () all "goal"

    def measure(self, k: int) -> str:
        return self.measures[k] if self.measures else "goal"

    @property
    def cost(self) -> float:
        """A rough guess of the CPU seconds it takes (fitted to the timings of docs/results), to
        start the longest tasks first: an SVM run refits a model per class each step."""
        def seconds(c: RunConfig) -> float:
            n, learner = c.iterations, c.learner
            if learner.classifier == "svm":
                return 6e-5 * n ** 2.5
            if learner.classifier == "logreg":
                return 3e-4 * n ** 2
            mistaken = 1 + 6 * c.mistakes * (learner.em == "full")  # EM iterates longer
            return 4e-4 * n ** 1.5 * mistaken * (2 if learner.frame == "auto" else 1)
        return sum(seconds(c) for c in self.configs)

    @property
    def cache_key(self) -> tuple | None:
        if len(self.configs) > 1 or len(self.curves) > len(self.configs) or self.measure(0) != "goal":
            return None  # a reuse run: its second phase depends on the first's model
        return (self.seed, self.r, config_key(self.configs[0]))


@dataclass(frozen=True)
class Trace:
    """One run of one curve, after every iteration: q(xi*), the q of the most likely task, and
    whether that task was the taught one (what :mod:`learner.calibration` reads)."""
    q_true: np.ndarray
    q_top: np.ndarray
    right: np.ndarray

    @classmethod
    def of(cls, result: RunResult, measure: str = "goal") -> "Trace":
        """``measure``: which of :data:`MEASURES` the curve plots (calibration always reads the tasks)."""
        return cls(MEASURES[measure](result), result.q_top, result.top_goal == result.goal)

    def __getitem__(self, steps: slice) -> "Trace":
        return Trace(self.q_true[steps], self.q_top[steps], self.right[steps])

    def __len__(self) -> int:
        return len(self.q_true)


def simulate_traces(task: Task, source) -> tuple[Task, dict[str, Trace], float]:
    """Run one task: a :class:`Trace` for each of its curves, and the CPU seconds it took."""
    from threadpoolctl import threadpool_limits

    clock = time.process_time()
    n_states = default_world().n_states
    with threadpool_limits(1):
        first, *rest = task.configs
        result = curve_run(first, source, task.seed, task.r)
        goal, out = result.goal, {task.curves[0]: Trace.of(result, task.measure(0))}
        if not rest:  # curves reading other measures of the same run
            out.update((label, Trace.of(result, task.measure(k))) for k, label in enumerate(task.curves))
        share = shared_rng(task.seed, task.r)
        share.integers(n_states, size=2)  # past the first task's start and goal
        for label, config in zip(task.curves[1:], rest):  # fig9: a new task, the classifier reused
            new_start, new_goal = (int(v) for v in share.integers(n_states, size=2))
            while new_goal == goal:
                new_goal = int(share.integers(n_states))
            # The same teacher goes on: the takes it spoke for the first task do not come back.
            second = run(config, source, run_rng(task.seed, "reused " + config_key(config), task.r),
                         start=new_start, goal=new_goal, words=result.words, reused=result.model,
                         takes=result.takes.copy())
            out[label] = Trace.of(second)
    return task, out, time.process_time() - clock


def simulate(task: Task, source) -> tuple[Task, dict[str, np.ndarray], float]:
    """Run one task: q(xi*) per iteration for each of its curves, and the CPU seconds it took."""
    task, traces, seconds = simulate_traces(task, source)
    return task, {label: trace.q_true for label, trace in traces.items()}, seconds


@dataclass
class ExperimentResult:
    experiment: Experiment
    q: dict[str, np.ndarray]          # curve label -> (runs, iterations) q(xi*)
    cpu: dict[str, float]             # curve label -> CPU seconds summed over runs
    wall: float                       # seconds
    runs: int
    seed: int
    jobs: int
    reused: dict | None = None        # curve label -> runs taken from the cache, not rerun
    q_top: dict | None = None         # curve label -> (runs, iterations) q of the most likely task
    right: dict | None = None         # curve label -> (runs, iterations) bool: that task is xi*
    pooled: int = 1                   # experiments whose runs shared one pool (wall: until its last run)
    cpu_runs: dict | None = None      # curve label -> (runs,) CPU seconds of each run it computed (NaN: reused)


def tasks_of(experiment: Experiment, runs: int, seed: int) -> list[Task]:
    if experiment.reuse:
        labels = tuple(c.label for c in experiment.curves)
        configs = tuple(c.config for c in experiment.curves)
        return [Task(labels, configs, r, seed) for r in range(runs)]
    groups: dict[str, list] = {}  # curves of one configuration read one run
    for c in experiment.curves:
        groups.setdefault(repr(c.config), []).append(c)
    return [Task(tuple(c.label for c in group), (group[0].config,), r, seed,
                 tuple(c.measure for c in group) if len(group) > 1 or group[0].measure != "goal" else ())
            for group in groups.values() for r in range(runs)]


def limit_threads() -> None:
    """One BLAS thread per worker: set before the workers start, which inherit the environment."""
    for var in THREAD_VARIABLES:
        os.environ.setdefault(var, "1")


def run_experiment(experiment: Experiment, source, runs: int = 20, seed: int = 0, jobs: int = -1,
                   progress: bool = True, cache: dict | None = None,
                   scheduler: str | None = None) -> ExperimentResult:
    """Every run of every curve of ``experiment``. ``cache`` (a dict, kept by the caller across
    experiments) holds finished runs by (seed, run, configuration): those are not rerun.
    ``scheduler``: the address of a dask.distributed scheduler to run them on."""
    (result,) = run_experiments([experiment], source, runs, seed, jobs, progress, cache, scheduler)
    return result


LONG_RUN = 3.0
"""Runs whose :attr:`Task.cost` (a guess in CPU seconds) is at least this start first, across
all experiments; shorter ones fill the rest of the pool."""


class _Filling:
    """One experiment's result while its runs come in."""

    def __init__(self, experiment: Experiment, runs: int):
        self.experiment, self.pending = experiment, 0
        self.q, self.q_top, self.right = ({c.label: np.zeros((runs, c.config.iterations), dtype=dtype)
                                           for c in experiment.curves} for dtype in (float, float, bool))
        self.cpu = {c.label: 0.0 for c in experiment.curves}
        self.reused = {c.label: 0 for c in experiment.curves}
        self.cpu_runs = {c.label: np.full(runs, np.nan) for c in experiment.curves}

    def keep(self, label: str, r: int, trace: Trace) -> None:
        self.q[label][r], self.q_top[label][r], self.right[label][r] = trace.q_true, trace.q_top, trace.right


def run_experiments(experiments, source, runs: int = 20, seed: int = 0, jobs: int = -1,
                    progress: bool = True, cache: dict | None = None, scheduler: str | None = None):
    """The runs of several experiments in one pool, the longest first across them all, so that
    no experiment waits for the stragglers of the one before and the last minutes do not run on
    one core. A run an earlier experiment also needs (same seed, run and configuration, at least
    as many iterations) is computed once, as ``cache`` does between calls. Yields each
    :class:`ExperimentResult`, in order, once its runs are in; its ``wall`` is the time from the
    start until then. A run is a pure function of its task, so the results are those of
    :func:`run_experiment` called experiment by experiment."""
    from tqdm import tqdm

    limit_threads()
    cache = {} if cache is None else cache
    filling = [_Filling(e, runs) for e in experiments]
    todo: list[Task] = []
    readers: list[list] = []          # per task of todo: (experiment, curve, run, iterations) reading its run
    planned: dict = {}                # cache key -> (iterations, index in todo)
    for f in filling:
        for task in tasks_of(f.experiment, runs, seed):
            key, n = task.cache_key, task.configs[0].iterations
            hit = cache.get(key) if key else None
            if hit is not None and len(hit) >= n:
                f.keep(task.curves[0], task.r, hit[:n])
                f.reused[task.curves[0]] += 1
                continue
            f.pending += 1
            if key in planned and planned[key][0] >= n:   # an earlier experiment's run, reused
                readers[planned[key][1]].append((f, task.curves[0], task.r, n))
                continue
            if key:
                planned[key] = (n, len(todo))
            todo.append(task)
            readers.append([(f, None, task.r, n)])
    # The long runs first, longest first; then the short ones experiment by experiment, so that
    # the experiments finish one after another and are written while the rest runs.
    rank = {id(f): k for k, f in enumerate(filling)}
    order = sorted(range(len(todo)), key=lambda i: (0, -todo[i].cost) if todo[i].cost >= LONG_RUN
                   else (1 + rank[id(readers[i][0][0])], -todo[i].cost))
    where: dict = {}                  # task -> its indices in todo (equal tasks give equal runs)
    for i in order:
        where.setdefault(todo[i], []).append(i)
    clock = time.perf_counter()
    name = experiments[0].name if len(experiments) == 1 else "all"
    bar = tqdm(total=len(todo), desc=name, unit="run", disable=not progress, leave=True)
    done = 0
    workers = jobs if jobs > 0 else (os.cpu_count() or 1)
    for task, curves, seconds in _results([todo[i] for i in order], source, jobs, scheduler):
        i = where[task].pop()
        for f, label, r, n in readers[i]:
            if label is None:         # the experiment that runs it
                for own, trace in curves.items():
                    f.keep(own, r, trace)
                    f.cpu[own] += seconds / len(curves)
                    f.cpu_runs[own][r] = seconds / len(curves)
            else:
                f.keep(label, r, curves[task.curves[0]][:n])
                f.reused[label] += 1
            f.pending -= 1
        if task.cache_key and len(cache.get(task.cache_key, ())) < len(curves[task.curves[0]]):
            cache[task.cache_key] = curves[task.curves[0]]
        bar.update()
        while done < len(filling) and not filling[done].pending:
            yield _result(filling[done], time.perf_counter() - clock, runs, seed, workers, len(filling))
            done += 1
    bar.close()
    for f in filling[done:]:
        yield _result(f, time.perf_counter() - clock, runs, seed, workers, len(filling))


def _result(f: _Filling, wall: float, runs: int, seed: int, workers: int, pooled: int) -> ExperimentResult:
    return ExperimentResult(f.experiment, f.q, f.cpu, wall, runs, seed, workers, f.reused, f.q_top, f.right,
                            pooled, f.cpu_runs)


def _results(todo: list[Task], source, jobs: int, scheduler: str | None):
    """(task, traces, CPU seconds) of every task, as they finish, in the given order of start."""
    from joblib import Parallel, delayed

    if scheduler is not None:
        return on_dask(scheduler, todo, source)
    if jobs == 1 or len(todo) <= 1:
        return (simulate_traces(t, source) for t in todo)
    return Parallel(n_jobs=jobs, return_as="generator_unordered")(
        delayed(simulate_traces)(t, source) for t in todo)


CONNECT_TIMEOUT = "30s"
"""How long to wait for the dask scheduler before giving up."""


def on_dask(address: str, todo: list[Task], source):
    """Run the tasks on the dask.distributed cluster at ``address``, yielding results as they
    finish (longest tasks submitted first). Needs ``pip install "parlance[cluster]"``."""
    try:
        from distributed import Client, as_completed
    except ImportError as exc:
        raise RuntimeError('running on a cluster needs dask.distributed: pip install '
                           '"parlance[cluster]"') from exc
    with Client(address, timeout=CONNECT_TIMEOUT) as client:
        shared = client.scatter(source, broadcast=True)
        futures = [client.submit(simulate_traces, t, shared, pure=False, priority=-i)
                   for i, t in enumerate(todo)]
        for future in as_completed(futures):
            yield future.result()
            future.release()
