"""The frame as one more unknown: hypotheses (task, frame), and the null (issue 24).

The paper leaves the frame known (II-A). Here the learner does not know whether the teacher
judges each move (feedback: two meanings) or names the next one (guidance: four), and keeps
one :class:`learner.posterior.TaskPosterior` per frame of :mod:`learner.frames`, each with its
own instruction model and its own equivalence classes, on the same steps. Each gives, for every
task, the penalised evidence that the signals mean something in that frame and the evidence
that they mean nothing; the hypotheses are

    (xi_k, f, the signals mean something), prior (1 - null_prior) / (K F)
    (xi_k, f, the signals mean nothing),   prior null_prior / (K F)

normalised together. q(xi_k) sums over frames and over both versions, q(f) over tasks, and
"I can't tell yet" is the mass of every "mean nothing" version.

**Why the scores compare across frames.** Every frame's "mean nothing" score is the same
object: one Gaussian fitted to every learnt signal with the same prior (the same signals, the
same origin, the same centre; :func:`learner.engines.gaussian.null_score` does not see the
number of meanings), times what the known buttons say (below). Each frame's "mean something"
score is a density of the same signals, carrying the Schwarz (BIC) penalty for its (M - 1) D
extra parameters over that null (:func:`learner.posterior.extra_parameters`): 20 for feedback,
60 for guidance with 20-dim signals. So a four-meaning model that labels noise better than a
two-meaning one pays for the 40 parameters it used to do so, and the two frames meet through
the one null they are both measured against. (SVM and logistic regression score a ratio
against "no meaning" without a penalty, so there the comparison is between two ratios; the
measured targets are for the Gaussian.)

**A known button and the frame (Eq. 6).** A button carries its meaning on its face, and that
meaning belongs to one frame: "correct"/"wrong" are feedback, "left"/"right"/"grasp"/"release"
guidance. Under its own frame a button is Eq. 6's known signal, p(d | z = j) = 1 - button_error
for its meaning. Under another frame the teacher, by hypothesis, does not teach that way: the
press says nothing of the task and can only be a slip onto a button of a way of teaching they do
not use, which we take as a tenth as likely as a wrong button of their own (``FOREIGN_SHARE``):
p(d | xi, f) = button_error / 10 = 0.01 whatever xi. Before the task is known a button of the
teacher's frame is what they mean about a quarter (guidance) to a half (feedback) of the time,
so one press moves q(frame) from 1/2 to about 0.96-0.98 and two past 0.999: buttons tell the
frame at once, as the page promises. A teacher who mixes ways of teaching (feedback buttons,
guidance words) is not one of the hypotheses; the words, once learnt, outweigh a few presses.
A frozen reused model carries its frame (:class:`learner.reuse.ReusedModel`): a session that
reuses one has its frame known and does not come here.

**Cost: focus across frames.** One posterior per frame on the same steps costs the sum of
what each frame's posterior costs on its own, and in the frame the teacher does not use that is
most of it: focused EM (:mod:`learner.posterior.refresh`) runs full EM for the classes within
``focus`` nats of *its own* best, and there the scores are flat, so nearly every class runs
full EM at every step (`parlance bench learner`, feedback-taught, m = 400: guidance ~1355
class-iterations of EM a step against feedback's 15; the pair costs 1.00 x the two frames
alone, 20 x the known frame, 30-35 x at m = 1000: docs/results/frame/bench.txt).
What matters is the distance to the best of *all* hypotheses: with ``focus_across_frames``
each frame's posterior gets the focus ``FOCUS_NATS`` less the gap between its best and the
overall best (0 when the gap is wider: its best class alone runs full EM, the others keep
focused EM's lower bound; every class still runs full EM at each refresh). The gap is that of
the previous step's scores, and a step is scored as it is added, so the belief stays a function
of the steps alone. It is the default again: the narrowed focus reached the engine only until
the posterior's split into :mod:`learner.posterior` (249e82d, merged with this at a8a8935, after
which it set an attribute nothing read), so docs/results/frame/fresh (183a597) was measured
with every frame's own focus; it moves the belief by the classes it leaves at their bound (on
seeded runs only the wrong frame's q, ~1e-37, in its 12th digit), and saves ~90 % of the time.
"""

from __future__ import annotations

import numpy as np

from parlance.learner.frames import FRAMES, Frame
from parlance.learner.posterior import FOCUS_NATS, TaskPosterior
from parlance.learner.posterior.batch import SharedSignals
from parlance.learner.posterior.units import UnitsScore

FOREIGN_SHARE = 0.1  # a button of another frame, against a wrong button of one's own (above)


def button_frame(button: str, frames: dict[str, Frame] = FRAMES) -> tuple[str, int]:
    """The frame a button's meaning belongs to, and its index there."""
    for name, frame in frames.items():
        if button in frame.meanings:
            return name, frame.meaning_index(button)
    known = ", ".join(m for f in frames.values() for m in f.meanings)
    raise ValueError(f"'{button}' is not a known button ({known})")


class FramePosterior:
    """Algorithm 2 over (task, frame) hypotheses and the null; ``**options`` are those of
    :class:`learner.posterior.TaskPosterior`, shared by every frame. ``focus_across_frames``:
    focused EM measured against the best of all frames (above; it changes the belief slightly).
    ``low_rank``: the prequential score's tied Gaussians from one pooled scatter
    (:mod:`learner.posterior.statistics`): the same numbers up to rounding, ~3x faster a step."""

    def __init__(self, optimal: np.ndarray, frames: dict[str, Frame] = FRAMES, *,
                 null: bool = True, null_prior: float = 0.5, button_error: float = 0.1,
                 focus_across_frames: bool = True, switch_rate: float = 0.0, low_rank: bool = True,
                 **options):
        if not frames:
            raise ValueError("at least one frame is needed")
        if not 0.0 <= switch_rate < 1.0:
            raise ValueError(f"switch_rate must be in [0, 1), got {switch_rate}")
        if switch_rate and options.get("score") != "prequential":
            raise ValueError("a teacher who may switch frames needs score='prequential' "
                             "(its terms are per answer; the batch score refits them all)")
        self.frames = dict(frames)
        self.null, self.null_prior, self.button_error = null, float(null_prior), float(button_error)
        self.by_frame: dict[str, TaskPosterior] = {
            name: TaskPosterior(optimal, frame, null=null, null_prior=null_prior,
                                button_error=button_error, **options)
            for name, frame in self.frames.items()}
        shared = SharedSignals()  # the same steps: the same signals' data and null in every frame
        for tp in self.by_frame.values():
            tp._plugin.shared = shared
            if isinstance(tp._prequential, UnitsScore):  # one set of word units for every frame
                tp._prequential.units = next(iter(self.by_frame.values()))._prequential.units
            elif low_rank and tp._prequential is not None and tp._stats.tied:
                tp._stats.low_rank = True
        self._foreign = {name: 0 for name in self.frames}  # buttons of other frames, per frame
        self._cached = None
        self._focus = {name: tp.focus for name, tp in self.by_frame.items()  # each frame's own,
                       if focus_across_frames and tp.focus is not None}      # narrowed each step
        self._last_scores: dict | None = None  # log_scores() of the last step
        self.switch_rate = float(switch_rate)
        self._shared: dict[str, np.ndarray] | None = None  # fixed share's log weights (below)
        self._raw: dict[str, np.ndarray] | None = None     # each frame's own score at the last step

    # -- bookkeeping ----------------------------------------------------------------------------

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self.frames)

    @property
    def n_steps(self) -> int:
        return self._first.n_steps

    @property
    def n_learnt(self) -> int:
        return self._first.n_learnt

    @property
    def n_hypotheses(self) -> int:
        return self._first.n_hypotheses

    @property
    def n_classes(self) -> int:
        """Equivalence classes summed over frames (the cost of a step grows with it)."""
        return sum(tp.n_classes for tp in self.by_frame.values())

    @property
    def observed(self) -> list:
        return self._first.observed

    @property
    def _first(self) -> TaskPosterior:
        return next(iter(self.by_frame.values()))

    def add_step(self, state: int, action: int, next_state: int, signal: np.ndarray | None = None,
                 button: str | None = None) -> None:
        """One answered step; ``button`` a meaning's name (its frame tells itself). Checked
        before anything changes: every frame's posterior takes the step or none does."""
        owner = index = None
        if button is not None:
            owner, index = button_frame(button, self.frames)
            if self.button_error == 0.0 and all(
                    self._foreign[f] + (f != owner) > 0 for f in self.frames):
                raise ValueError("buttons of two frames with button_error = 0: no way of teaching "
                                 "explains both; the answer is refused")
        if signal is not None:
            signal = np.asarray(signal, dtype=float).ravel()
            if self.observed and signal.size != self.observed[0][1].size:
                raise ValueError(f"a signal must have {self.observed[0][1].size} values, got {signal.size}")
            if not np.all(np.isfinite(signal)):
                raise ValueError("a signal must be finite")
        # Only the button's own frame can refuse the step (alpha = 0 contradictions): try it first.
        order = sorted(self.frames, key=lambda f: f != owner)
        done = []
        try:
            for name in order:
                self.by_frame[name].add_step(state, action, next_state, signal,
                                             index if name == owner else None)
                done.append(name)
        except ValueError:
            if done:  # cannot happen: a step without a button refuses nothing another frame took
                raise RuntimeError("the frames' posteriors disagree on the steps") from None
            raise
        if owner is not None:
            for name in self.frames:
                self._foreign[name] += name != owner
        if self.switch_rate:
            self._share()
        if self._focus:
            gaps = self._gaps()
            for name, nats in self._focus.items():
                self.by_frame[name].focus = max(0.0, nats - gaps[name])
        self._cached = None
        self.joint()  # scored now, so that the next step's focus is a function of the steps

    def _gaps(self) -> dict[str, float]:
        """Per frame, how far its best "mean something" score was below the best of all, at the
        last step (0 for every frame before any score)."""
        if self._last_scores is None:
            return {name: 0.0 for name in self.frames}
        best = {name: a.max() for name, (a, _) in self._last_scores.items()}
        top = max(best.values())
        return {name: float(top - b) if np.isfinite(b) else np.inf for name, b in best.items()}

    # -- a teacher who may switch frames ---------------------------------------------------------

    def _foreign_log(self, name: str) -> float:
        """log p(the buttons of other frames | frame ``name``): each a slip (FOREIGN_SHARE, above)."""
        if not self._foreign[name]:
            return 0.0
        with np.errstate(divide="ignore"):
            return self._foreign[name] * np.log(FOREIGN_SHARE * self.button_error)

    def _own_scores(self) -> dict[str, np.ndarray]:
        """Per frame, log p(steps | xi_k, f, mean something) for every task, buttons of other
        frames included: what each frame's experts alone say."""
        return {name: tp.log_likelihood() + self._foreign_log(name) for name, tp in self.by_frame.items()}

    def _share(self) -> None:
        """Fixed share (Herbster and Warmuth 1998) over each task's frames: before an answer is
        scored, a share ``switch_rate`` of the task's mass moves evenly over its frames, so a
        teacher who changes how they teach pays log(1 / switch_rate) once instead of every answer
        the old frame's words no longer explain. The prequential score makes it exact: a frame's
        score grows by one term per answer (its prediction of that answer), never revised."""
        raw = self._own_scores()
        if self._shared is None:
            self._shared, self._raw = raw, raw
            return
        names, F, g = list(raw), len(raw), self.switch_rate
        with np.errstate(divide="ignore", invalid="ignore"):
            total = np.logaddexp.reduce([self._shared[f] for f in names], axis=0)
            shared = {}
            for f in names:
                gain = np.where(np.isneginf(raw[f]), -np.inf, raw[f] - self._raw[f])
                kept = np.logaddexp(np.log1p(-g) + self._shared[f], np.log(g / F) + total)
                shared[f] = kept + gain
        self._shared, self._raw = shared, raw

    # -- scores ---------------------------------------------------------------------------------

    def log_scores(self) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Per frame, log p(steps, xi_k, f, mean something) and log p(steps, xi_k, f, mean
        nothing) for every task, priors included, on one scale (up to one shared constant)."""
        F, K = len(self.frames), self.n_hypotheses
        out = {}
        for name, tp in self.by_frame.items():
            base = self._foreign_log(name) - np.log(K * F)
            if self._shared is not None:  # a teacher who may switch: the shared weights
                meaningful = self._shared[name] - np.log(K * F)
            else:
                meaningful = tp.log_likelihood() + base
            if not self.null or not tp.n_learnt:  # no null (or nothing to be null about yet)
                out[name] = (meaningful, np.full(K, -np.inf))
            else:
                out[name] = (meaningful + np.log1p(-self.null_prior),
                             tp.null_log_likelihood() + base + np.log(self.null_prior))
        return out

    def joint(self) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Per frame, q(xi_k, f, mean something) and q(xi_k, f, mean nothing): all sum to 1."""
        if self._cached is None:
            scores = self._last_scores = self.log_scores()
            top = max(max(a.max(), b.max()) for a, b in scores.values())
            if not np.isfinite(top):  # cannot happen: add_step refuses such a step
                raise ValueError("no task is possible")
            mass = {f: (np.exp(a - top), np.exp(b - top)) for f, (a, b) in scores.items()}
            total = sum(a.sum() + b.sum() for a, b in mass.values())
            self._cached = {f: (a / total, b / total) for f, (a, b) in mass.items()}
        return self._cached

    def posterior(self) -> np.ndarray:
        """q(xi_k) for every task, summed over frames and over both versions (sums to 1)."""
        return sum(a + b for a, b in self.joint().values())

    def frame_probabilities(self) -> dict[str, float]:
        """q(f): the belief that the teacher teaches in frame f, whatever the task. While the
        signals may mean nothing their mass splits as the buttons say (evenly without any)."""
        return {f: float(a.sum() + b.sum()) for f, (a, b) in self.joint().items()}

    def null_probability(self) -> float:
        """The mass of "the signals carry no meaning" ("I can't tell yet"), all frames."""
        return float(sum(b.sum() for _, b in self.joint().values()))

    def best_frame(self) -> str:
        """The most likely frame; ties go to the first (feedback)."""
        q = self.frame_probabilities()
        return max(self.frames, key=lambda f: q[f])

    def frame_posterior(self, name: str | None = None) -> TaskPosterior:
        """One frame's posterior (default: the most likely frame's), e.g. for active teaching,
        which reads a frame's instruction model."""
        return self.by_frame[self.best_frame() if name is None else name]
