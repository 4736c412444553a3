"""The learning agent of Fig. 2: the task posterior, its interpretation of the steps, and the
choice of the next action. This is what the server and the simulations talk to."""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import numpy as np

from parlance.learner.frame_posterior import FramePosterior, button_frame
from parlance.learner.frames import FRAMES, Frame, get_frame
from parlance.learner.planning import optimal_actions
from parlance.learner.posterior import TaskPosterior
from parlance.learner.posterior.reliability import Reliability
from parlance.learner.reuse import ReusedModel
from parlance.learner.selection import get_strategy, guarded
from parlance.learner.world import default_world


AUTO = "auto"          # LearnerConfig.frame: the learner infers the frame with the task
FRAME_SETTLED = 0.99   # q(frame) from which the robot reads the teacher in that frame only (issue 24)
KNOWN_SCORE = {"score": "batch", "em": "full"}
AUTO_SCORE = {"score": "prequential", "em": "none"}
"""The score of a learner that infers the frame. The batch score's Schwarz penalty charges each of
a meaning's means D/2 log n however few signals it explains, so a guidance teacher who has mostly
named one action (three of four meanings with 1-7 signals) was read as a feedback teacher and a
wrong task held q >= 0.9 at 3.4 % of the steps (docs/results/frame/evidence). The prequential score
charges a meaning only for the signals it fails to predict."""
KNOWN_SELECTION = "uncertainty"
"""While every answer so far is a known button (or the words are ignored) the robot
has no word to learn, so ε-greedy's exploration, which is for the words, only costs answers: it
asks where the answer tells it most (``uncertainty``) until it hears the first word. Buttons
only, 200 runs (docs/results/calibration/targets): 26 answers to q > 0.9 against ε-greedy's 30.
A teacher who speaks from the first answer gets ε-greedy's moves exactly as before."""
FRAME_SWITCH = 0.001
"""The frame inferred: the prior chance per answer that the teacher changes how they teach (fixed
share, learner.frame_posterior). A teacher who switched from feedback to guidance after 40
answers was read in the first frame to the end in 82 of 100 runs; on the same stored steps this
rate took q(taught task) at answer 150 from 0.56 to 0.84 and left teachers who keep one frame
where they were, q(frame) >= 0.998 at the end (docs/results/frame/auto/share). Larger rates cap
q(frame) lower (0.98 at 0.01), below the 0.99 at which the app settles the frame."""
NULL_PRIOR = 0.5
"""A known frame's prior probability that the signals mean nothing (the paper has no null)."""
UNITS_GATE = 2.0
"""A known frame's belief is the word units' (learner.posterior.units) while the signals fall in
more than this many units a meaning: one Gaussian a meaning misreads several words a meaning
(a wrong labelling regroups them), the units do not, but they are slower to learn one word a
meaning. The gate alone, 100 closed-loop runs a case (docs/results/calibration/gate): 6 words a
meaning, precision at 0.9 0.9806 -> 0.9996, q(ξ*) at 100 0.88 -> 0.98, flips 7 -> 0; 3 words,
flips 13 -> 0; one word a meaning mostly as before (the gate opens for a few answers in some
runs: feedback 85 of 100 runs reach 0.9 at the same answer, median 32 -> 33; guidance 99)."""
FRAME_NULL_PRIOR = 0.98
"""The frame inferred: the prior probability that the signals mean nothing (a known frame keeps
NULL_PRIOR). With words that mean nothing each frame's Bayes factor against the null behaves as
a fair test's (Ville: it passes c in about 1/c of the runs at most), and q(frame) > 0.9 needs a
factor of 8 p / (1 - p): 8 at ½, where 57 of 800 runs of identical words put a frame above 0.9
for a while (3 of the issue's 20 x 200). At 0.98 (a factor of ~400) 3 of 800 did (all guidance
teachers; 0 of the 20 x 200), no task passed 0.72, and on the closed loop's own steps q(ξ*) >
0.9 came as soon as at ½ (the null has lost long before); the frame settles (q >= 0.99) ~7
answers later for a feedback teacher. 0.99 halved the claims, but on the same closed-loop runs
a feedback teacher paid ×1.19 (×1.16-1.28) the known frame, against ×1.16 (×1.08-1.23)
(docs/results/frame/auto/null)."""


@dataclass(frozen=True)
class LearnerConfig:
    frame: str = "feedback"            # "feedback" | "guidance" | "auto" (inferred: learner.frame_posterior)
    classifier: str = "gaussian"       # "gaussian" | "svm" | "logreg"
    em: str | None = None              # "full" | "none" (the paper's one step); None: the frame's default
    score: str | None = None           # "batch" (the paper's) | "prequential" | "units"; None: the frame's default
    alpha: float = 0.1                 # assumed teacher error rate in the frames
    button_error: float = 0.1          # assumed error rate of the known buttons (Eq. 6)
    action_selection: str = "egreedy"  # "egreedy" | "random" | "greedy" | "uncertainty" | "separate"
    epsilon: float = 0.1
    stall_guard: bool = True           # a stalled belief makes the most separating move (learner.separation)
    use_words: bool = True             # False: the learner ignores words (buttons only)
    use_buttons: bool = True           # False: the learner ignores buttons (words only)
    adapt_reused: bool = False         # keep adapting a reused model on the new task
    null: bool = True                  # the null hypothesis "signals carry no meaning" (I can't tell yet)
    null_prior: float | None = None    # prior probability the signals mean nothing; None: the frame's default
    em_start: str = "unambiguous"      # theta^0 from the "unambiguous" steps only | "z" (Algorithm 2)
    em_max_iter: int = 5               # EM's cap on iterations per step
    em_tol: float = 1e-3               # EM stops when no score moves by more (nats)
    em_warm_start: bool = False        # also try the previous step's EM weights (Gaussian)
    learn_reliability: bool = False    # the score learns alpha and button_error per session (their priors' means)
    reliability_strength: float = 10.0 # pseudo-answers of the teacher's reliability's Beta priors
    evidence: str = "schwarz"          # "schwarz" (plug-in EM, BIC penalty) | "bayes" (parameters integrated out: learner.posterior.bayes)
    frame_switch: float | None = None  # frame auto: per answer, the prior chance the teacher changes frame; None: FRAME_SWITCH
    known_selection: str | None = KNOWN_SELECTION  # with "egreedy": the strategy until a word is heard; None: ε-greedy throughout
    discriminative_focus: bool = True  # SVM/logreg: focused EM after FOCUS_FROM signals, as the Gaussian's (.posterior.refresh)
    em_restart: bool = True            # Gaussian full EM: the classes near the best go on and also start from the signals' own groups (.posterior.batch)
    units_gate: float | None = UNITS_GATE  # known frame: the word units' belief once the signals fall in more units a meaning; None: never

    def __post_init__(self):  # score, em, null_prior left None: the frame's default (KNOWN_SCORE, AUTO_SCORE)
        if self.score == "units" and self.em is None:  # word units: no per-hypothesis EM (.posterior.units)
            object.__setattr__(self, "em", "none")
        for name, value in (AUTO_SCORE if self.frame == AUTO else KNOWN_SCORE).items():
            if getattr(self, name) is None:
                object.__setattr__(self, name, value)
        if self.null_prior is None:
            object.__setattr__(self, "null_prior", FRAME_NULL_PRIOR if self.frame == AUTO else NULL_PRIOR)
        if self.frame_switch is None:  # fixed share needs the prequential score's per-answer terms
            shared = self.frame == AUTO and self.score == "prequential"
            object.__setattr__(self, "frame_switch", FRAME_SWITCH if shared else 0.0)

    def to_dict(self) -> dict:
        return asdict(self)


class Learner:
    """Learns a task and the meaning of the teacher's signals at once (Algorithm 2)."""

    def __init__(self, config: LearnerConfig = LearnerConfig(), reused: ReusedModel | None = None):
        self.config = config
        self.world = default_world()
        self.optimal = optimal_actions(self.world)
        self._strategy = get_strategy(config.action_selection)
        if config.frame == AUTO:
            if reused is not None:  # a saved word model carries its frame: that one is known
                config = replace(config, frame=reused.frame)
        else:
            get_frame(config.frame)  # fail early on an unknown name
        self._guarded = guarded(self._strategy, config.action_selection) if config.stall_guard else None
        self._known = None  # KNOWN_SELECTION's strategy, guarded as the configured one is
        if config.known_selection is not None and config.action_selection == "egreedy":
            known = get_strategy(config.known_selection)
            self._known = (known, guarded(known, config.known_selection) if config.stall_guard else None)
        self.trace_: list[float] = []  # the top task's mass after every step: the stall guard's record
        if reused is not None and reused.frame != config.frame:
            raise ValueError(f"a model learnt in the {reused.frame} frame cannot be reused in the {config.frame} frame")
        self.reused = reused
        known = fixed = None
        if reused is not None:
            if config.adapt_reused:
                fixed = (reused.signals, reused.weights)
            else:
                known = reused
        options = dict(
            classifier=config.classifier, em=config.em, score=config.score, alpha=config.alpha,
            button_error=config.button_error, null=config.null, null_prior=config.null_prior,
            start=config.em_start, max_iter=config.em_max_iter, tol=config.em_tol,
            warm_start=config.em_warm_start, learn_reliability=config.learn_reliability,
            reliability_strength=config.reliability_strength, evidence=config.evidence,
            discriminative_focus=config.discriminative_focus, em_restart=config.em_restart,
            units_gate=None if config.frame == AUTO else config.units_gate)
        self.frames: FramePosterior | None = None  # with the frame inferred: every frame's belief
        if config.frame == AUTO:
            self.frames = FramePosterior(self.optimal, FRAMES, switch_rate=config.frame_switch, **options)
            self.posterior_ = self.frames.frame_posterior()
        else:
            self.posterior_ = TaskPosterior(self.optimal, get_frame(config.frame), known=known,
                                            fixed=fixed, **options)

    @property
    def frame(self) -> Frame:
        """The frame the robot reads the teacher in: the known one, or the most likely one."""
        return self.posterior_.frame

    def frame_probabilities(self) -> dict[str, float]:
        """q(frame): how the robot thinks the teacher teaches (1 for a known frame)."""
        if self.frames is None:
            return {self.posterior_.frame.name: 1.0}
        return self.frames.frame_probabilities()

    def settled_frame(self) -> str | None:
        """The frame once known or believed above FRAME_SETTLED; None while it is open (the
        page then asks for either way of teaching)."""
        name, q = max(self.frame_probabilities().items(), key=lambda item: item[1])
        return name if q >= FRAME_SETTLED else None

    @property
    def n_steps(self) -> int:
        return self.posterior_.n_steps

    def observe(self, state: int, action: int, next_state: int, signal: np.ndarray | None = None,
                button: str | None = None, *, trace: bool = True) -> None:
        """One answered step. The arguments are checked before anything changes. ``trace``:
        record the belief after it for the stall guard (:meth:`replay` leaves out the steps the
        guard never reads)."""
        n = self.world.n_states
        if not (0 <= state < n and 0 <= next_state < n and 0 <= action < self.world.n_actions):
            raise ValueError("state or action out of range")
        if int(self.world.next_state[state, action]) != next_state:
            raise ValueError("that action does not lead from that state to that next state")
        if signal is None and button is None:
            raise ValueError("a step needs a signal, a button, or both")
        if self.frames is not None:  # a button's name: its frame tells itself (Eq. 6)
            if button is not None:
                button_frame(button)  # an unknown name is refused here, before anything changes
            b = button
        else:
            b = self.frame.meaning_index(button) if button is not None else None
        if signal is not None:
            signal = np.asarray(signal, dtype=float)
            if signal.ndim != 1 or not np.all(np.isfinite(signal)):
                raise ValueError("a signal must be a vector of finite numbers")
        belief = self.frames if self.frames is not None else self.posterior_
        belief.add_step(
            state, action, next_state,
            signal if self.config.use_words else None,
            b if self.config.use_buttons else None)
        if self.frames is not None:
            self.posterior_ = self.frames.frame_posterior()
        self.trace_.append(float(self.posterior().max()) if trace else float("nan"))

    def replay(self, steps) -> None:
        """Observe stored steps (state, action, next_state, signal, button) to rebuild a session:
        the belief is computed only after the last STALL_WINDOW of them, all the stall guard
        reads, so a long session rebuilds at the cost of a few updates, not one a step, and
        then chooses exactly as the live learner did."""
        from parlance.learner.separation import STALL_WINDOW

        steps = list(steps)
        for i, step in enumerate(steps):
            self.observe(*step, trace=i >= len(steps) - STALL_WINDOW)

    def posterior(self) -> np.ndarray:
        """q(task): with the frame inferred, summed over frames."""
        return (self.frames or self.posterior_).posterior()

    def unknown_probability(self) -> float:
        """The belief's mass on "the signals carry no meaning" ("I can't tell yet"); the tasks'
        masses (:meth:`posterior`) sum to 1 whatever it is. 0 before the first learnt signal."""
        return (self.frames or self.posterior_).null_probability()

    def reliability(self) -> Reliability:
        """What the robot believes of this teacher (:mod:`learner.posterior.reliability`):
        ``agreement``, the share of their answers that agree with the task. With the frame
        inferred, as the most likely frame reads them."""
        return self.posterior_.reliability()

    def mistake_probabilities(self) -> np.ndarray:
        """(steps,) per answer the probability that it contradicts the task (the robot believes
        it was a mistake), mixed over the belief in the task."""
        return self.posterior_.mistake_probabilities()

    def best_goal(self) -> int:
        return int(np.argmax(self.posterior()))

    def choose_action(self, state: int, rng: np.random.Generator) -> int:
        """By the belief over tasks (frame-mixed while the frame is open, the settled frame's own
        once it is); active teaching reads the words as the most likely frame's instruction model
        reads them. Why the settled frame's own: fixed share keeps a thousandth of each task's
        mass on the other frame, whose finer distinctions would break, always the same way, the
        ties among the tasks the teacher's frame cannot tell apart yet (greedy draws among them):
        a feedback teacher's median to 0.9 went from 37 to 43 on 20 runs, 38 with this."""
        strategy, guard = self._strategy, self._guarded
        if self._known is not None and self.n_steps and not self.posterior_.observed:
            strategy, guard = self._known  # no word heard yet: none to learn (KNOWN_SELECTION)
        q = self.posterior()
        if self.frames is not None and self.settled_frame() is not None:
            q = self.posterior_.posterior()  # the settled frame's own belief: ties stay ties (above)
        if guard is not None:
            return guard(q, self.optimal, state, rng, self.config.epsilon,
                         self.posterior_, self.trace_, self.unknown_probability())
        return strategy(q, self.optimal, state, rng, self.config.epsilon,
                        belief=self.posterior_)

    def step_meanings(self, goal: int | None = None) -> np.ndarray:
        """p(meaning | step), (steps, meanings): what the robot believes each answer meant, the
        mixture over hypotheses weighted by their posterior (near uniform until it knows the
        words); with ``goal``, under that one hypothesis. With the frame inferred, the meanings
        of the most likely frame (:attr:`frame`)."""
        if self.n_steps == 0:
            return np.zeros((0, len(self.frame.meanings)))
        if goal is None:
            return self.posterior_.meaning_probabilities()
        return self.posterior_.hypothesis_fit(goal)[1]

    def reusable_model(self, goal: int | None = None) -> ReusedModel:
        """Freeze the instruction model of one hypothesis (default: the most likely), in the
        frame it was read in (with the frame inferred, the most likely one): it carries it."""
        tp = self.posterior_
        if not tp.observed:
            raise ValueError("the teacher spoke no word in this session, so there is nothing to reuse")
        steps = [i for i, _ in tp.observed]
        X = np.stack([x for _, x in tp.observed])
        W = self.step_meanings(self.best_goal() if goal is None else goal)[steps]
        earlier = tp.fixed if tp.fixed is not None else (
            (tp.known.signals, tp.known.weights) if tp.known is not None else None)
        if earlier is not None:  # a chain of reuses keeps every session's words
            X, W = np.vstack([earlier[0], X]), np.vstack([earlier[1], W])
        return ReusedModel(self.frame.name, self.config.classifier, X, W)
