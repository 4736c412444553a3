"""One simulated teaching session (paper Fig. 2 with a simulated teacher)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from learner.agent import Learner, LearnerConfig
from learner.frames import get_frame
from learner.reuse import ReusedModel
from learner.teacher import SimulatedTeacher, assign_words


@dataclass(frozen=True)
class RunConfig:
    learner: LearnerConfig = field(default_factory=LearnerConfig)
    iterations: int = 100
    words_per_meaning: int = 1
    mistakes: float = 0.0      # the teacher's mistake rate
    buttons: float = 0.0       # probability the teacher presses the known button instead of speaking


@dataclass
class RunResult:
    q_true: np.ndarray         # (iterations,) q(goal) after every iteration
    actions: np.ndarray        # (iterations,)
    start: int
    goal: int
    words: dict[str, tuple[str, ...]]
    model: ReusedModel | None  # instruction model of the final most likely hypothesis
    best_goal: int
    final_confidence: float

    @property
    def confidently_wrong(self) -> bool:
        return self.best_goal != self.goal and self.final_confidence > 0.9


def run(config: RunConfig, source, rng: np.random.Generator, *, start: int | None = None,
        goal: int | None = None, words: dict | None = None,
        reused: ReusedModel | None = None) -> RunResult:
    """Teach a random (or given) goal from a random (or given) start for ``iterations`` steps."""
    learner = Learner(config.learner, reused=reused)
    frame = get_frame(config.learner.frame)
    n = learner.world.n_states
    start = int(rng.integers(n)) if start is None else start
    goal = int(rng.integers(n)) if goal is None else goal
    words = assign_words(frame, source.words, config.words_per_meaning, rng) if words is None else words
    teacher = SimulatedTeacher(frame, learner.optimal[goal], words, source,
                               mistakes=config.mistakes, buttons=config.buttons)
    q_true = np.empty(config.iterations)
    actions = np.empty(config.iterations, dtype=np.int64)
    state = start
    for t in range(config.iterations):
        action = learner.choose_action(state, rng)
        next_state = int(learner.world.next_state[state, action])
        answer = teacher.answer(state, action, next_state, rng)
        learner.observe(state, action, next_state, answer.signal, answer.button)
        q_true[t] = learner.posterior()[goal]
        actions[t] = action
        state = next_state
    posterior = learner.posterior()
    model = learner.reusable_model() if learner.posterior_.observed else None
    return RunResult(q_true, actions, start, goal, words, model, int(np.argmax(posterior)),
                     float(posterior.max()))
