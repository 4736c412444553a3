"""One simulated teaching session (paper Fig. 2 with a simulated teacher)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from parlance.learner.agent import AUTO, Learner, LearnerConfig
from parlance.learner.frame_teacher import ScheduledTeacher, parse_schedule, vocabulary_frame
from parlance.learner.planning import goal_at_distance
from parlance.learner.reuse import ReusedModel
from parlance.learner.teacher import FreshTakes, assign_words


@dataclass(frozen=True)
class RunConfig:
    learner: LearnerConfig = field(default_factory=LearnerConfig)
    iterations: int = 100
    words_per_meaning: int = 1
    mistakes: float = 0.0      # the teacher's mistake rate
    buttons: float = 0.0       # probability the teacher presses the known button instead of speaking
    goal_distance: int | None = None  # the goal this many moves from the start (0: the start); None: any
    teacher_frame: str = ""    # how the teacher teaches (learner.frame_teacher): "" the learner's frame

    @property
    def schedule(self) -> tuple[tuple[str, int | None], ...]:
        """The teacher's frames in turn (learner.frame_teacher.parse_schedule)."""
        spec = self.teacher_frame or self.learner.frame
        if spec == AUTO:
            raise ValueError("with the frame inferred (auto) the teacher's frame must be given "
                             "(teacher_frame, --teacher-frame feedback|guidance)")
        return parse_schedule(spec)


@dataclass
class RunResult:
    q_true: np.ndarray         # (iterations,) q(goal) after every iteration
    actions: np.ndarray        # (iterations,)
    q_top: np.ndarray          # (iterations,) q of the most likely task after every iteration
    top_goal: np.ndarray       # (iterations,) that task
    q_unknown: np.ndarray      # (iterations,) the null hypothesis's mass ("I can't tell yet")
    start: int
    goal: int
    words: dict[str, tuple[str, ...]]
    model: ReusedModel | None  # instruction model of the final most likely hypothesis
    best_goal: int
    final_confidence: float
    takes: FreshTakes | None = None  # the takes the teacher has not spoken (for a next session)
    q_frames: dict[str, np.ndarray] = field(default_factory=dict)  # (iterations,) q(frame) per frame
    q_frame: np.ndarray | None = None  # (iterations,) q of the frame the teacher used for that answer
    taught_frames: tuple[str, ...] = ()  # (iterations,) that frame
    mistakes: np.ndarray | None = None   # (iterations,) whether the answer contradicted the task

    @property
    def confidently_wrong(self) -> bool:
        return self.best_goal != self.goal and self.final_confidence > 0.9


def run(config: RunConfig, source, rng: np.random.Generator, *, start: int | None = None,
        goal: int | None = None, words: dict | None = None, reused: ReusedModel | None = None,
        each_step: Callable[[Learner, tuple], None] | None = None,
        takes: FreshTakes | None = None) -> RunResult:
    """Teach a random (or given) goal from a random (or given) start for ``iterations`` steps.

    ``each_step(learner, step)`` is called after every answered step (state, action,
    next_state, signal, button): measurement scripts read the learner there. ``takes``: what
    the teacher has left unspoken in an earlier session (a reuse run's second task), so that
    no signal the reused model was fitted on comes back; default: every take of ``source``."""
    learner = Learner(config.learner, reused=reused)
    schedule = config.schedule
    n = learner.world.n_states
    start = int(rng.integers(n)) if start is None else start
    if goal is None:
        goal = (int(rng.integers(n)) if config.goal_distance is None
                else goal_at_distance(learner.world, start, config.goal_distance, rng))
    if words is None:
        words = assign_words(vocabulary_frame(schedule), source.words, config.words_per_meaning, rng)
    teacher = ScheduledTeacher(schedule, learner.optimal[goal], words, source,
                               mistakes=config.mistakes, buttons=config.buttons, takes=takes)
    q_true, q_top, q_unknown, q_frame = (np.empty(config.iterations) for _ in range(4))
    q_frames = {name: np.empty(config.iterations) for name in learner.frame_probabilities()}
    taught: list[str] = []
    mistakes = np.zeros(config.iterations, dtype=bool)
    actions, top_goal = (np.empty(config.iterations, dtype=np.int64) for _ in range(2))
    state = start
    for t in range(config.iterations):
        action = learner.choose_action(state, rng)
        next_state = int(learner.world.next_state[state, action])
        answer = teacher.answer(state, action, next_state, rng)
        step = (state, action, next_state, answer.signal, answer.button)
        learner.observe(*step)
        if each_step is not None:
            each_step(learner, step)
        q = learner.posterior()
        q_true[t], top_goal[t] = q[goal], int(np.argmax(q))
        q_top[t], q_unknown[t] = q[top_goal[t]], learner.unknown_probability()
        by_frame = learner.frame_probabilities()
        for name in q_frames:
            q_frames[name][t] = by_frame[name]
        taught.append(teacher.frame_at(t).name)
        q_frame[t] = by_frame.get(taught[-1], 0.0)
        mistakes[t] = answer.mistake
        actions[t] = action
        state = next_state
    posterior = learner.posterior()
    model = learner.reusable_model() if learner.posterior_.observed else None
    return RunResult(q_true, actions, q_top, top_goal, q_unknown, start, goal, words, model,
                     int(np.argmax(posterior)), float(posterior.max()), takes=teacher.takes,
                     q_frames=q_frames, q_frame=q_frame, taught_frames=tuple(taught), mistakes=mistakes)


def _one_run(config: RunConfig, source, seed_seq: np.random.SeedSequence) -> RunResult:
    from threadpoolctl import threadpool_limits

    with threadpool_limits(1):  # small matrices on few cores: threaded BLAS only fights itself
        result = run(config, source, np.random.default_rng(seed_seq))
    result.takes = None  # not sent back: it holds the whole source
    return result


def simulate_runs(config: RunConfig, source, runs: int, seed: int = 0, jobs: int = -1) -> list[RunResult]:
    """``runs`` independent runs, spread over processes with joblib (any joblib backend works)."""
    from joblib import Parallel, delayed

    seeds = np.random.SeedSequence(seed).spawn(runs)
    if jobs == 1 or runs == 1:
        return [_one_run(config, source, s) for s in seeds]
    return Parallel(n_jobs=jobs)(delayed(_one_run)(config, source, s) for s in seeds)


def first_above(q: np.ndarray, level: float) -> np.ndarray:
    """Per run (last axis: iterations), the first iteration (1-based) after which q exceeds
    ``level``; inf if never, so that a median over runs counts the runs that never got there."""
    above = np.asarray(q) > level
    return np.where(above.any(axis=-1), above.argmax(axis=-1) + 1.0, np.inf)


def summarise(results: list[RunResult]) -> dict:
    """q(goal) at checkpoints, the iterations to 0.5 and 0.9, and the belief's calibration
    after answer 10 (:mod:`learner.calibration`)."""
    from parlance.learner import calibration

    q = np.array([r.q_true for r in results])
    n, T = q.shape
    checkpoints = sorted({c for c in (10, 25, 50, 100, 200, 400, T) if c <= T})
    sem = lambda x: float(x.std(ddof=1) / np.sqrt(len(x))) if len(x) > 1 else 0.0
    out = {"q_at": {c: (float(q[:, c - 1].mean()), sem(q[:, c - 1])) for c in checkpoints},
           "first_above": {}, "confidently_wrong": int(sum(r.confidently_wrong for r in results)),
           "calibration": calibration.summary(np.array([r.q_top for r in results]),
                                              np.array([r.top_goal == r.goal for r in results]))}
    if results and len(results[0].q_frames) > 1:
        out["frame"] = frame_summary(results)
    for level in (0.5, 0.9):
        hits = first_above(q, level)
        median = float(np.median(hits))
        out["first_above"][str(level)] = {
            "median": median if np.isfinite(median) else None,  # None: most runs never got there
            "reached": int(np.isfinite(hits).sum()),
            "per_run": [int(h) if np.isfinite(h) else None for h in hits]}
    return out


def frame_summary(results: list[RunResult], after: int = 10) -> dict:
    """With the frame inferred: q(the teacher's frame) at the end and the answers until it
    passes 0.99; runs that end with another frame above 0.9 (confidently wrong about how the
    teacher teaches); and, after answer ``after``, the share of steps where a wrong task held
    q >= 0.9 (issue 24's trust target)."""
    qf = np.array([r.q_frame for r in results])
    hits = first_above(qf, 0.99)
    median = float(np.median(hits))
    wrong_frame = sum(max(q[-1] for name, q in r.q_frames.items() if name != r.taught_frames[-1]) > 0.9
                      for r in results)
    wrong = np.array([(r.top_goal[after:] != r.goal) & (r.q_top[after:] >= 0.9) for r in results])
    return {"q_end": float(qf[:, -1].mean()),
            "first_above_0.99": {"median": median if np.isfinite(median) else None,
                                 "reached": int(np.isfinite(hits).sum()),
                                 "per_run": [int(h) if np.isfinite(h) else None for h in hits]},
            "confidently_wrong_frame": int(wrong_frame),
            "wrong_task_confident_share": float(wrong.mean()) if wrong.size else 0.0}

