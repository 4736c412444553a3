"""TaskPosterior: Algorithm 2 over every task hypothesis, and the null, behind one small API.

It owns the steps (:mod:`.classes`) and asks a score for each class's log evidence: plug-in EM
(:mod:`.batch`, the paper's) or prequential (:mod:`.prequential`), against the null
(:mod:`.null`). Adding a step is the only thing that changes it; every query is a function
of the steps, computed once per step count and kept.
"""

from __future__ import annotations

import numpy as np

from parlance.learner.em import e_step, fit_em, normalise
from parlance.learner.frames import Frame, known_signal_likelihood
from parlance.learner.models import GaussianModel
from parlance.learner.posterior import bayes, null as null_hypothesis, units
from parlance.learner.posterior.batch import EMScores, PluginEM
from parlance.learner.posterior.classes import Classes, Columns
from parlance.learner.posterior.options import check_options
from parlance.learner.posterior.prequential import PrequentialScore
from parlance.learner.posterior.refresh import FOCUS_NATS
from parlance.learner.posterior.reliability import (AnswerCounts, Reliability, Report, WordRates,
                                                    report_classes, report_masses)
from parlance.learner.posterior.statistics import RunningStatistics


class TaskPosterior:
    """Algorithm 2 over ``optimal.shape[0]`` hypotheses (one per goal state), and the null.

    ``known`` is a frozen instruction model whose p(n | z) acts as a known signal source (reuse
    without adaptation, III-B.5): words are then interpreted, not learnt. ``fixed`` is
    labelled data ``(X, W)`` that every hypothesis's model is also fitted on (reuse with
    adaptation): the old session's signals with the meanings its best hypothesis gave them.

    :meth:`reliability` and :meth:`mistake_probabilities` say what the robot believes of the
    teacher (:mod:`.reliability`); with ``learn_reliability`` the score too integrates the
    error rates (``alpha`` for words, ``button_error`` for buttons pressed alone) out under
    Beta priors of those means and ``reliability_strength`` pseudo-answers, instead of fixing them.
    """

    def __init__(self, optimal: np.ndarray, frame: Frame, classifier: str = "gaussian",
                 em: str = "full", score: str = "batch", alpha: float = 0.1,
                 button_error: float = 0.1, model_params: dict | None = None, known=None,
                 fixed: tuple[np.ndarray, np.ndarray] | None = None, tol: float = 1e-3,
                 max_iter: int = 5, warm_start: bool = False, start: str = "z", null: bool = True,
                 null_prior: float = 0.5, focus: float | None = FOCUS_NATS, learn_reliability: bool = False,
                 reliability_strength: float = 10.0, evidence="schwarz", discriminative_focus=False, em_restart=False,
                 units_gate: float | None = None):
        check_options(em=em, score=score, start=start, alpha=alpha, button_error=button_error,
                      classifier=classifier, known=known, fixed=fixed, max_iter=max_iter,
                      null_prior=null_prior, learn_reliability=learn_reliability)
        self.optimal, self.frame, self.classifier = optimal, frame, classifier
        self.em, self.score, self.alpha, self.button_error = em, score, alpha, button_error
        self.model_params = dict(model_params or {})
        self.known, self.fixed, self.tol, self.max_iter = known, fixed, tol, max_iter
        self.warm_start, self.start, self.null = warm_start, start, null
        self.null_prior, self.evidence = float(null_prior), evidence  # evidence: .bayes
        self._warm = warm_start and classifier == "gaussian" and em == "full"
        focus = None if focus is None or self._warm else float(focus)
        self.n_hypotheses = optimal.shape[0]
        self.n_meanings = len(frame.meanings)
        self._code_table = frame.code_table(alpha)
        defaults = GaussianModel()
        self._tied = bool(self.model_params.get("tied", defaults.tied))
        bayes.check(evidence, classifier=classifier, em=em, score=score, fixed=fixed, tied=self._tied)
        kappa, nu = (float(self.model_params.get(k, getattr(defaults, k))) for k in ("kappa", "nu"))
        self._classes = Classes(self.n_hypotheses, self.n_meanings, frame.n_codes)
        self.observed: list[tuple[int, np.ndarray]] = []  # (step, signal) of every signal
        self._X = np.zeros((16, 0))
        self._origin = None                       # the first learnt signal (or reused one)
        self._weights = Columns(self.n_meanings)  # where EM starts: z, or the last step's weights (warm)
        self._classes.on_split(self._weights.take)
        self._stats = None                        # per class one-step (N, S, SS), from the origin
        if classifier == "gaussian" and em == "none" and score != "units":
            self._stats = RunningStatistics(self.n_meanings, fixed, kappa, nu, self._tied)
            self._classes.on_split(self._stats.take)
        self._prequential = self._units = None   # units: a meaning a mixture of word units (.units)
        if score in ("prequential", "units"):
            self._prequential = (units.UnitsScore if score == "units" else PrequentialScore)(null)
            self._classes.on_split(self._prequential.take)
        elif (units_gate is not None and classifier == "gaussian" and fixed is None and not learn_reliability
              and evidence == "schwarz"):
            self._units = units.UnitsScore(null, gate=units_gate * self.n_meanings)   # several words a meaning
            self._classes.on_split(self._units.take)
        self._plugin = PluginEM(classifier, em, self.model_params, fixed, tol=tol, max_iter=max_iter,
                                start=start, warm=self._warm, null=null, focus=focus,
                                tied=self._tied, kappa=kappa, nu=nu, n_meanings=self.n_meanings,
                                discriminative_focus=discriminative_focus, restart=em_restart)
        self._classes.on_split(self._plugin.take)
        self.learn_reliability = bool(learn_reliability)
        self._counts = AnswerCounts(frame, alpha, button_error, reliability_strength)
        self._answers: list[tuple[bool, int | None]] = []   # per step: a word?, the button
        self._teacher: dict[str, tuple[int, object]] = {}    # what is read of the teacher, per step count
        self._result: tuple[int, np.ndarray, np.ndarray, EMScores | None] | None = None

    # -- the steps ------------------------------------------------------------------------------

    @property
    def n_steps(self) -> int:
        return self._classes.n_steps

    focus = property(lambda self: None if self._plugin.focused is None else self._plugin.focused.focus,
                     lambda self, nats: setattr(self._plugin.focused, "focus", float(nats)),
                     doc="Focused EM's width in nats (None: every class runs full EM), set between steps.")

    @property
    def n_classes(self) -> int:
        return self._classes.n_classes

    @property
    def n_learnt(self) -> int:
        return self._classes.n_learnt

    @property
    def class_of(self) -> np.ndarray:
        """(hypotheses,) the equivalence class of every hypothesis."""
        return self._classes.class_of

    @property
    def signals(self) -> np.ndarray:
        """The learnt signals, (n, D)."""
        return self._X[: self.n_learnt]

    def add_step(self, state: int, action: int, next_state: int, signal: np.ndarray | None = None,
                 button: int | None = None) -> None:
        """One answered step: ``signal`` a feature vector or None, ``button`` a meaning index or None.

        Checked before anything changes. A step that leaves no task possible (alpha = 0 and
        button_error = 0 with contradicting answers) is refused: no posterior is defined then."""
        known_row = np.ones(self.n_meanings)  # p(d | j) of a button, p(n | j) of a frozen model
        if button is not None:
            known_row = known_row * known_signal_likelihood(self.frame, int(button), self.button_error)
        if signal is not None:
            signal = np.asarray(signal, dtype=float).ravel()
            if self.observed and signal.size != self.observed[0][1].size:
                raise ValueError(f"a signal must have {self.observed[0][1].size} values, got {signal.size}")
            if not np.all(np.isfinite(signal)):
                raise ValueError("a signal must be finite")
            if self.known is not None:
                ll = self.known.log_likelihood(signal[None, :])[0]
                known_row = known_row * np.exp(ll - ll.max())
        table = self._code_table * known_row          # p(d | j) z_ij per code: Eq. 6
        codes = self.frame.codes(self.optimal, state, action, next_state)
        if not self._classes.admits(table, codes):
            raise ValueError("this answer contradicts every task the robot can imagine (with "
                                 "alpha = 0 and button_error = 0 no answer may be wrong); it is refused")
        learn = signal is not None and self.known is None

        z = self._classes.add(table, known_row, codes)
        self._answers.append((signal is not None, None if button is None else int(button)))
        if signal is not None:
            self.observed.append((self.n_steps - 1, signal))
        self._result = None
        if not learn:
            self._classes.keep(z)
        else:
            for kept in filter(None, (self._prequential, self._units)):   # the scores kept per signal
                kept.add(signal, z, self._stats, self._earlier_signals())
            if self._origin is None:
                self._origin = (self.fixed[0][0] if self.fixed is not None else signal).copy()
            if self._X.shape[1] == 0:
                self._X = np.zeros((16, signal.size))
            if self.n_learnt == len(self._X):
                self._X = np.vstack([self._X, np.zeros_like(self._X)])
            self._X[self.n_learnt] = signal
            self._classes.learn(z)
            with np.errstate(invalid="ignore"):
                self._weights.append(np.nan_to_num(normalise(z), nan=1.0 / self.n_meanings))
            if self._stats is not None:  # full EM refits from its weights
                self._stats.add(signal, normalise(z))
        if self._warm and self.n_learnt:
            # Warm-started EM makes the weights depend on the steps at which it ran: running it
            # at every step makes them a function of the steps alone, so a replay reproduces them.
            self._weights.data[:, :, : self.n_learnt] = self._scores()[3].weights

    def _earlier_signals(self) -> np.ndarray | None:
        """The signals learnt before this one, the reused ones included (None if there are none)."""
        if not self.n_learnt:
            return None if self.fixed is None else self.fixed[0]
        return self.signals if self.fixed is None else np.vstack([self.fixed[0], self.signals])

    # -- queries: functions of the steps, computed once per step count --------------------------

    def log_likelihood(self) -> np.ndarray:
        """log L(xi_k, the signals mean something) for every task (up to a shared constant)."""
        return self._scores()[1]

    def null_log_likelihood(self) -> np.ndarray:
        """log L(xi_k, the learnt signals mean nothing) for every task, on the same scale: the
        known signals' evidence under xi_k times one model for every learnt signal."""
        return self._scores()[2]

    def posterior(self) -> np.ndarray:
        """q(xi_k) for every task, whether or not the signals mean something (sums to 1)."""
        meaningful, meaningless = self._joint()
        return meaningful + meaningless

    def null_probability(self) -> float:
        """The mass of "the signals carry no meaning" ("I can't tell yet"); 0 before the first
        learnt signal (nothing to tell yet) and when the null is off."""
        return float(self._joint()[1].sum())

    @property
    def em_iterations_(self) -> list[int]:
        """Active classes per EM iteration of the last update (empty without full Gaussian EM)."""
        return [] if (em := self._scores()[3]) is None else em.em_iterations

    @property
    def discriminative_fits_(self) -> int | None:
        """Distinct scikit-learn fits of the last update (SVM, logistic regression)."""
        return None if (em := self._scores()[3]) is None else em.fits

    def em_weights(self) -> np.ndarray:
        """(classes, M, learnt signals): the weights each class's model was last fitted on."""
        return self._weights.view.copy() if (em := self._scores()[3]) is None else em.weights

    def meaning_probabilities(self) -> np.ndarray:
        """p(meaning | step) as the robot believes it, (steps, meanings): the mixture over
        hypotheses sum_xi q(xi) p(meaning | step, xi); where the signals mean nothing, a
        step's meaning is only what the task and the known signals say of it."""
        if not self.n_steps:
            return np.zeros((0, self.n_meanings))
        classes = self._classes
        mass, mass_null = self._class_masses()
        out = np.empty((self.n_steps, self.n_meanings))
        for t in range(self.n_steps):   # what the task and the known signals say of each step
            with np.errstate(invalid="ignore"):
                out[t] = np.nan_to_num(normalise(classes.step_rows(t))).T @ (mass + mass_null)
        if self.n_learnt and self.score == "batch":  # where the words mean something: the models'
            z = np.exp(classes.log_z.view)                                          # (C, M, n)
            with np.errstate(invalid="ignore"):
                known = np.nan_to_num(z / z.sum(axis=1, keepdims=True))
            meanings = self._scores()[3].meanings
            out[classes.learnt_steps] += np.einsum("c,cmn->nm", mass, meanings - known)
        return out

    def hypothesis_z(self, hypothesis: int, learnt: bool = False) -> np.ndarray:
        """z of one hypothesis times the known likelihoods (Eq. 6), (steps, meanings); with
        ``learnt``, only the steps whose signal is learnt, the rows of :attr:`signals`."""
        Z = self._classes.hypothesis_rows(hypothesis)
        return Z[self._classes.learnt_steps] if learnt else Z

    def hypothesis_fit(self, hypothesis: int):
        """(model, W) of one hypothesis by the plain Algorithm 1 (with ``warm_start``, from the
        weights the engine ended this step with).

        ``W`` (steps, meanings) is the meaning each step gets under that hypothesis: the EM
        weights for learnt signals, z times the known likelihoods for the other steps.
        """
        c = self.class_of[hypothesis]
        Z = self.hypothesis_z(hypothesis)
        with np.errstate(invalid="ignore"):
            W = np.nan_to_num(normalise(Z), nan=1.0 / self.n_meanings)
        model = None
        if self.n_learnt:
            learnt = self._classes.learnt_steps
            Zl = Z[learnt]
            X, Wl = (self.signals, Zl) if self.fixed is None else (
                np.vstack([self.fixed[0], self.signals]), np.vstack([self.fixed[1], Zl]))
            model, _, _ = fit_em(self._plugin.new_model(), X, Wl, em=self.em, tol=self.tol,
                                 max_iter=self.max_iter, n_fixed=self._n_fixed, start=self.start,
                                 init=self.em_weights()[c].T if self._warm else None)
            with np.errstate(divide="ignore"):
                W[learnt] = e_step(model.log_likelihood(self.signals), np.log(Zl))
        return model, W

    def meaning_agreement(self, reference: int) -> np.ndarray:
        """(hypotheses, M, M), for active teaching (:mod:`learner.active`): row j of hypothesis
        k is how hypothesis ``reference`` reads the learnt signals that k takes to mean j (the
        share of them it gives each meaning), by the EM weights of the last update.

        It says which word, in the reference's reading, each hypothesis expects for each meaning
        (two hypotheses that swap the meanings of the same two words expect the same words), and
        how well its model tells the meanings apart (identity rows: fully; even rows: not at
        all). Even rows where no signal has been learnt from.
        """
        K, M = self.n_hypotheses, self.n_meanings
        if not self.n_learnt:
            return np.full((K, M, M), 1.0 / M)
        weights = self.em_weights()                                    # (C, M, n)
        counts = weights @ weights[self.class_of[reference]].T        # (C, M, M)
        total = counts.sum(axis=2, keepdims=True)
        with np.errstate(invalid="ignore", divide="ignore"):
            agreement = np.where(total > 1e-12, counts / total, 1.0 / M)
        return agreement[self.class_of]

    # -- the teacher's reliability: queries, computed when first asked at a step count ----------

    def reliability(self) -> Reliability:
        """What the robot believes of this teacher (Beta posterior means), mixed over the belief
        in the task given that the signals mean something: under "they mean nothing" (its mass
        is :meth:`null_probability`) a word says nothing of the teacher."""
        return self._kept("reliability", lambda: self._counts.reliability(self._report(), self.n_steps))

    def mistake_probabilities(self) -> np.ndarray:
        """(steps,) the probability that each answer contradicts the task, as the robot believes
        it: mixed over the belief in the task, a word read by its meaning's probability under
        each hypothesis's model (or by z alone where the signals mean nothing)."""
        return self._kept("mistakes", lambda: self._counts.mistake_probabilities(
            self._classes, self._report())).copy()

    def _kept(self, name: str, compute):
        """``compute()``, once per step count: a query is a function of the steps."""
        kept = self._teacher.get(name)
        if kept is None or kept[0] != self.n_steps:
            kept = self._teacher[name] = (self.n_steps, compute())
        return kept[1]

    def _report(self) -> Report:
        """What both queries read, of the classes :func:`.report_masses` keeps."""
        def compute():
            mass = self._class_masses()
            rows, joint, believed = report_masses(*mass)
            counts = self._counts.counts(self._classes, self._answers, rows)
            given = mass[0] / mass[0].sum() if mass[0].sum() > 0 else mass[0]   # q(class | they mean something)
            return Report(rows, counts, self._report_meanings(rows, given), joint, believed)
        return self._kept("report", compute)

    def _class_masses(self) -> tuple[np.ndarray, np.ndarray]:
        meaningful, meaningless = self._joint()
        by_class = lambda q: np.bincount(self.class_of, weights=q, minlength=self.n_classes)
        return by_class(meaningful), by_class(meaningless)

    def _report_meanings(self, rows: np.ndarray, given: np.ndarray) -> np.ndarray | None:
        """The score's EM meanings of the classes ``rows``; the most likely given that the signals mean
        something (``given``, :func:`.report_classes`) run to convergence from where the score's EM
        stopped and from the signals' own groups, the better kept: capped or stuck EM undercounts."""
        em, top = self._scores()[3], report_classes(given)
        if em is None:
            return None
        meanings, fresh = em.meanings_of(rows)
        if len(top) and self.classifier == "gaussian" and self.em == "full":
            at = np.searchsorted(rows, top)  # resumed where this step's EM from its start stopped
            resume = (meanings[at], em.scores[top]) if fresh[at].all() and not self._warm else None
            meanings[at] = self._plugin.converged_meanings(
                self.signals, self._origin, self._classes.log_z.view[top], resume=resume, restart=given[top])
        return meanings

    def _word_rates(self) -> WordRates:
        """The words' counts under the fixed-rate score's EM meanings (what the learnt score adds to)."""
        def compute():
            meaningful, meaningless, em = self._fixed_rate_scores()
            counts = self._kept("counts", lambda: self._counts.counts(self._classes, self._answers))
            return self._counts.word_rates(counts, None if em is None else em.meanings,
                                           meaningful, meaningless)
        return self._kept("rates", compute)

    # -- scores ---------------------------------------------------------------------------------

    @property
    def _n_fixed(self) -> int:
        return 0 if self.fixed is None else len(self.fixed[0])

    def _scores(self) -> tuple[int, np.ndarray, np.ndarray, EMScores | None]:
        """(step count, meaningful and meaningless log scores per task, the plug-in EM's
        result or None), computed once per step count."""
        if self._result is None or self._result[0] != self.n_steps:
            meaningful, meaningless, em = self._compute()
            self._result = (self.n_steps, meaningful[self.class_of], meaningless[self.class_of], em)
        return self._result

    def _joint(self) -> tuple[np.ndarray, np.ndarray]:
        """p(xi_k, the signals mean something) and p(xi_k, they mean nothing), normalised
        together; the prior is ``null_prior`` on meaning nothing, uniform over tasks."""
        _, meaningful, meaningless, _ = self._scores()
        return null_hypothesis.joint(meaningful, meaningless, self.null_prior,
                                     self.null and self.n_learnt > 0)

    def _compute(self) -> tuple[np.ndarray, np.ndarray, EMScores | None]:
        """Per class: the log evidence with meaningful signals (Eq. 2-6) and without."""
        meaningful, meaningless, em = self._fixed_rate_scores()
        if self.learn_reliability:
            rates = self._word_rates()
            meaningful, meaningless = meaningful + rates.correction, meaningless + rates.correction_null
        return meaningful, meaningless, em

    def _fixed_rate_scores(self) -> tuple[np.ndarray, np.ndarray, EMScores | None]:
        """Per class, with the configured alpha and button_error."""
        return self._kept("fixed-rates", self._fixed_rate_compute)

    def _fixed_rate_compute(self) -> tuple[np.ndarray, np.ndarray, EMScores | None]:
        classes = self._classes
        if not self.n_learnt:
            return classes.log_other, classes.log_other, None
        meaningless = classes.log_other + classes.learnt_buttons
        if self._prequential is not None:
            sums, null_sum = self._prequential.scores(self.signals, classes.log_z.view)
            return classes.log_other + sums, meaningless + null_sum, None
        em = self._plugin.scores(self.signals, self._origin, classes.log_z.view,
                                 self._weights.view, classes.log_other, self._stats)
        if self.evidence == "bayes":  # the parameters integrated out, not penalised (.bayes)
            cs, null = bayes.scores(self.signals, classes.log_z.view, em.meanings)
            return classes.log_other + cs, meaningless + null, em
        if self._units is not None and self._units.open:   # the units' belief: several words a meaning
            sums, null_sum = self._units.scores(self.signals, classes.log_z.view)
            return classes.log_other + sums, meaningless + null_sum, em
        penalty = null_hypothesis.null_penalty(
            self.classifier, self.n_meanings, self.signals.shape[1], self.n_learnt, self._tied,
            self._n_fixed) if self.null else 0.0
        return classes.log_other + em.scores - penalty, meaningless + em.null, em
