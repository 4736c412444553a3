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


LATE_OPTIONS = ("learn_reliability", "reliability_strength", "evidence", "frame_switch", "known_selection")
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
    def cost(self) -> float:  # a rough guess, to start the longest tasks first
        weight = {"gaussian": 1.0, "svm": 6.0, "logreg": 2.0}
        return sum(weight[c.learner.classifier] * (1 + 2 * (c.learner.frame == "guidance"))
                   * c.iterations ** 1.5 for c in self.configs)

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
    from joblib import Parallel, delayed
    from tqdm import tqdm

    limit_threads()
    cache = {} if cache is None else cache
    q, q_top, right = ({c.label: np.zeros((runs, c.config.iterations), dtype=dtype) for c in experiment.curves}
                       for dtype in (float, float, bool))
    cpu = {c.label: 0.0 for c in experiment.curves}
    todo, reused = [], {c.label: 0 for c in experiment.curves}

    def keep(label: str, r: int, trace: Trace) -> None:
        q[label][r], q_top[label][r], right[label][r] = trace.q_true, trace.q_top, trace.right

    for task in tasks_of(experiment, runs, seed):
        hit = cache.get(task.cache_key) if task.cache_key else None
        if hit is not None and len(hit) >= task.configs[0].iterations:
            keep(task.curves[0], task.r, hit[: task.configs[0].iterations])
            reused[task.curves[0]] += 1
        else:
            todo.append(task)
    todo.sort(key=lambda t: -t.cost)
    clock = time.perf_counter()
    bar = tqdm(total=len(todo), desc=experiment.name, unit="run", disable=not progress, leave=True)
    if scheduler is not None:
        results = on_dask(scheduler, todo, source)
    elif jobs == 1 or len(todo) <= 1:
        results = (simulate_traces(t, source) for t in todo)
    else:
        results = Parallel(n_jobs=jobs, return_as="generator_unordered")(
            delayed(simulate_traces)(t, source) for t in todo)
    for task, curves, seconds in results:
        for label, trace in curves.items():
            keep(label, task.r, trace)
            cpu[label] += seconds / len(curves)
        if task.cache_key:
            cache[task.cache_key] = curves[task.curves[0]]
        bar.update()
    bar.close()
    return ExperimentResult(experiment, q, cpu, time.perf_counter() - clock, runs, seed,
                            jobs if jobs > 0 else (os.cpu_count() or 1), reused, q_top, right)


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
