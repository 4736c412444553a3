"""The task posterior (Algorithm 2): its bookkeeping over all task hypotheses, and the null.

For every hypothesis xi_k the learner labels the past steps with the meanings xi_k implies
(z, :mod:`learner.frames`), fits an instruction model to the signals under those labels
(Algorithm 1, by EM: :mod:`learner.engines`) and scores how well it explains them:

    L_k = prod_i sum_j p(n_i | j, theta_k) p(d_i | j) z_ij^k        (Eq. 2, 5 and 6)

**The null hypothesis.** Every task hypothesis comes in two versions: the learnt signals mean
something (the score above), or they mean nothing (one Gaussian for every learnt signal; known
buttons and a frozen reused model keep their meaning). The prior is ``null_prior`` (1/2) on
"they mean nothing", uniform over tasks within each; q(xi) sums both versions, and the mass of
"they mean nothing" is what the robot reports as "I can't tell yet". Without it, with words
that all sound the same the luckiest labelling of the noise could take q above 0.9
(docs/design.md). A task's instruction model has (M - 1) D more parameters than the one
Gaussian and, fitted by EM, they always explain some noise: the "mean something" score carries
the Schwarz (BIC) penalty 1/2 k log n for them. It is the same for every task, so it changes
nothing between tasks. ``null=False`` gives the paper's q.

Two scores are offered:

* ``"batch"`` (the paper's, the default): theta_k is fitted on all steps, which then score it.
* ``"prequential"``: each signal is scored by the model fitted on the signals *before* it, so
  a hypothesis gains only by predicting what it has not seen yet (it needs no penalty). It
  needs only each model's running sufficient statistics, so a step costs the same however long
  the history. It uses one-step (non-EM) Gaussian models.

EM (Eq. 3, 4) runs each step from theta^0 (``start``: fitted on z as Algorithm 2 says, or on
the steps whose z names one meaning) and stops when no score changes by more than ``tol``, or
after ``max_iter`` iterations. ``warm_start=True`` also tries, for the Gaussian, the weights each
hypothesis ended the previous step with and keeps the better start; then EM runs at every step,
so that the state stays a function of the steps alone and a replay reproduces it.

Speed comes from equivalence classes (II-C): hypotheses whose codes (the label patterns
they imply) agree on every step so far share one model; classes only ever split.
:class:`learner.reference.ReferencePosterior` is the plain loop over hypotheses that this
must agree with.
"""

from __future__ import annotations

import numpy as np

from parlance.learner import linalg
from parlance.learner.em import e_step, fit_em, normalise
from parlance.learner.engines import discriminative, gaussian
from parlance.learner.engines.common import logsumexp_meanings
from parlance.learner.frames import Frame, known_signal_likelihood
from parlance.learner.models import GaussianModel, gaussian_params, gaussian_prior, make_model

SCORES = ("batch", "prequential")
EM_OPTIONS = ("full", "none")

FOCUS_NATS = 30.0   # full EM only for the classes within this of the best (a mass ratio of 1e-13)
FOCUS_FROM = 50     # learnt signals before which every class runs full EM at every step


def refresh_point(n: int) -> int:
    """The latest step count <= n at which every class runs full EM (focused EM, below): every
    step up to FOCUS_FROM, then at gaps of an eighth of the history (at least 25), so that the
    cost of the refreshes, spread over the steps between them, does not grow with the history."""
    if n < FOCUS_FROM:
        return n
    r = FOCUS_FROM
    while True:
        nxt = r + max(25, r // 8)
        if nxt > n:
            return r
        r = nxt


def extra_parameters(classifier: str, n_meanings: int, dim: int, tied: bool = True) -> int:
    """How many more parameters a task's instruction model has than the null's one model."""
    if classifier != "gaussian":
        return (n_meanings - 1) * (dim + 1)           # a weight vector and bias per extra meaning
    per_meaning = dim if tied else dim + dim * (dim + 1) // 2
    return (n_meanings - 1) * per_meaning


def null_penalty(classifier: str, n_meanings: int, dim: int, n_signals: int, tied: bool = True,
                 n_fixed: int = 0) -> float:
    """The Schwarz (BIC) penalty 1/2 k log n of a task's k extra parameters, in nats.

    Only for the Gaussian, whose score is a density of the signals like the null's. SVM and
    logistic regression score p(z | n) / p(z), a ratio against "no meaning" (0) already, which
    gains at most log(1 / p(z)) per signal: a penalty counted in parameters would swamp it
    (measured: Fig. 4's SVM fell from q(200) = 0.97 to 0.18).

    With a reused session's ``n_fixed`` labelled signals the parameters are mostly known before
    the new signals arrive, and what the new ones pay is the Occam factor of what they add:
    1/2 k log((n_fixed + n) / n_fixed)."""
    if n_signals < 1 or classifier != "gaussian":
        return 0.0
    k = extra_parameters(classifier, n_meanings, dim, tied)
    if n_fixed:
        return 0.5 * k * np.log((n_fixed + n_signals) / n_fixed)
    return 0.5 * k * np.log(n_signals)


def _near_best(total: np.ndarray, nats: float) -> np.ndarray:
    return total >= total[np.isfinite(total)].max() - nats


class _Columns:
    """A (rows, meanings, columns) array that grows by columns and is reindexed by rows."""

    def __init__(self, m: int):
        self.data = np.zeros((1, m, 16))
        self.n = 0

    def append(self, column: np.ndarray) -> None:
        if self.n == self.data.shape[2]:
            grown = np.zeros(self.data.shape[:2] + (2 * self.n,))
            grown[:, :, : self.n] = self.data
            self.data = grown
        self.data[:, :, self.n] = column
        self.n += 1

    def take(self, rows: np.ndarray) -> None:
        self.data = self.data[rows]

    @property
    def view(self) -> np.ndarray:
        return self.data[:, :, : self.n]


class TaskPosterior:
    """Algorithm 2 over ``optimal.shape[0]`` hypotheses (one per goal state), and the null.

    ``known`` is a frozen instruction model whose p(n | z) acts as a known signal source (reuse
    without adaptation, III-B.5): words are then interpreted, not learnt. ``fixed`` is
    labelled data ``(X, W)`` that every hypothesis's model is also fitted on (reuse with
    adaptation): the old session's signals with the meanings its best hypothesis gave them.
    """

    def __init__(self, optimal: np.ndarray, frame: Frame, classifier: str = "gaussian",
                 em: str = "full", score: str = "batch", alpha: float = 0.1,
                 button_error: float = 0.1, model_params: dict | None = None, known=None,
                 fixed: tuple[np.ndarray, np.ndarray] | None = None, tol: float = 1e-3,
                 max_iter: int = 5, warm_start: bool = False, start: str = "z", null: bool = True,
                 null_prior: float = 0.5, focus: float | None = FOCUS_NATS):
        if em not in EM_OPTIONS:
            raise ValueError(f"unknown EM option '{em}': use 'full' or 'none'")
        if score not in SCORES:
            raise ValueError(f"unknown score '{score}': use 'batch' or 'prequential'")
        if start not in gaussian.STARTS:
            raise ValueError(f"unknown EM start '{start}': use {' or '.join(gaussian.STARTS)}")
        if not 0.0 <= alpha < 0.5:
            raise ValueError(f"alpha must be in [0, 0.5), got {alpha}")
        if not 0.0 <= button_error < 0.5:
            raise ValueError(f"button_error must be in [0, 0.5), got {button_error}")
        if score == "prequential" and (classifier != "gaussian" or em != "none"):
            raise ValueError("the prequential score is defined for the Gaussian model with em='none'")
        if known is not None and fixed is not None:
            raise ValueError("a reused model is either frozen (known) or adapted (fixed), not both")
        if max_iter < 0:
            raise ValueError(f"max_iter must be at least 0, got {max_iter}")
        if not 0.0 < null_prior < 1.0:
            raise ValueError(f"null_prior must be in (0, 1), got {null_prior}")
        make_model(classifier)  # fail early on an unknown name
        self.optimal, self.frame, self.classifier = optimal, frame, classifier
        self.em, self.score, self.alpha, self.button_error = em, score, alpha, button_error
        self.model_params = dict(model_params or {})
        self.known, self.fixed, self.tol, self.max_iter = known, fixed, tol, max_iter
        self.warm_start, self.start, self.null = warm_start, start, null
        self.null_prior = float(null_prior)
        self._warm = warm_start and classifier == "gaussian" and em == "full"
        self.focus = None if focus is None or self._warm else float(focus)
        self.n_hypotheses = optimal.shape[0]
        self.n_meanings = len(frame.meanings)
        self._code_table = frame.code_table(alpha)
        defaults = GaussianModel()
        self._tied = bool(self.model_params.get("tied", defaults.tied))
        self._kappa = float(self.model_params.get("kappa", defaults.kappa))
        self._nu = float(self.model_params.get("nu", defaults.nu))

        self.class_of = np.zeros(self.n_hypotheses, dtype=np.int64)
        self._class_codes = np.zeros((0, 1), dtype=np.int64)  # (steps, classes)
        self._tables: list[np.ndarray] = []      # per step: z of every code, times p(d | z)
        self._known_rows: list[np.ndarray] = []  # per step: p(d | z) (buttons, a frozen model)
        self.observed: list[tuple[int, np.ndarray]] = []  # (step, signal) of every signal
        self._learnt_steps: list[int] = []        # steps whose signal the model learns from
        self._X = np.zeros((16, 0))
        self._log_z = _Columns(self.n_meanings)   # (classes, M, learnt signals)
        self._weights = _Columns(self.n_meanings) # EM weights of the last update, same layout
        self._log_other = np.zeros(1)             # per class: evidence of steps without a learnt signal
        self._possible = np.ones(1, bool)         # per class: no step has ruled it out (alpha = 0)
        self._learnt_buttons = np.zeros(1)        # per class: buttons' evidence on steps with a learnt signal
        self._prequential = np.zeros(1)
        self._null_prequential = 0.0              # the null's prequential evidence of the words
        self._stats = None                        # per class one-step (N, S, SS), from the origin
        self._origin = None
        self._cached: tuple[np.ndarray, np.ndarray] | None = None
        self.em_iterations_: list[int] = []       # active classes per EM iteration, last update
        self._meanings = None                     # p(meaning | signal) per class, last update (C, M, n)
        self._refreshed = None                    # focused EM: the last full EM (n, params, scores, meanings)

    # -- public ---------------------------------------------------------------------------------

    @property
    def n_steps(self) -> int:
        return len(self._tables)

    @property
    def n_classes(self) -> int:
        return self._class_codes.shape[1]

    @property
    def n_learnt(self) -> int:
        return self._log_z.n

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
        if not (self._possible[self.class_of] & (table[codes].sum(axis=1) > 0)).any():
            raise ValueError("this answer contradicts every task the robot can imagine (with "
                                 "alpha = 0 and button_error = 0 no answer may be wrong); it is refused")
        learn = signal is not None and self.known is None

        self._split_classes(codes)
        z = table[self._class_codes[-1]]  # (classes, M)
        self._possible &= z.sum(axis=1) > 0
        if signal is not None:
            self.observed.append((self.n_steps, signal))
        self._tables.append(table)
        self._known_rows.append(known_row)
        if learn:
            if self.score == "prequential":
                terms, null_term = self._predictive_log_evidence(signal, z)
                self._prequential = self._prequential + terms
                self._null_prequential += null_term
            self._learnt_steps.append(self.n_steps - 1)
            if self._X.shape[1] == 0:
                self._X = np.zeros((16, signal.size))
            if self.n_learnt == len(self._X):
                self._X = np.vstack([self._X, np.zeros_like(self._X)])
            self._X[self.n_learnt] = signal
            with np.errstate(divide="ignore"):
                self._log_z.append(np.log(z))
            with np.errstate(invalid="ignore"):
                self._weights.append(np.nan_to_num(normalise(z), nan=1.0 / self.n_meanings))
            if self.classifier == "gaussian" and self.em == "none":  # full EM refits from its weights
                self._add_statistics(signal, normalise(z))
            with np.errstate(divide="ignore"):  # 0 without a button
                self._learnt_buttons = self._learnt_buttons + np.log(z.sum(axis=1))
        else:
            with np.errstate(divide="ignore"):
                self._log_other = self._log_other + np.log(z.sum(axis=1))
        self._cached = None
        if self._warm and learn:
            # Warm-started EM makes the weights depend on the steps at which it ran: running it
            # at every step makes them a function of the steps alone, so a replay reproduces them.
            self.log_likelihood()

    def log_likelihood(self) -> np.ndarray:
        """log L(xi_k, the signals mean something) for every task (up to a constant shared by
        all scores), with the BIC penalty when the null is on."""
        return self._scores()[0]

    def null_log_likelihood(self) -> np.ndarray:
        """log L(xi_k, the learnt signals mean nothing) for every task, on the same scale: the
        known signals' evidence under xi_k times one model for every learnt signal."""
        return self._scores()[1]

    def posterior(self) -> np.ndarray:
        """q(xi_k) for every task, whether or not the signals mean something (sums to 1)."""
        meaningful, meaningless = self._joint()
        return meaningful + meaningless

    def null_probability(self) -> float:
        """The mass of "the signals carry no meaning" ("I can't tell yet"); 0 before the first
        learnt signal (nothing to tell yet) and when the null is off."""
        return float(self._joint()[1].sum())

    def meaning_probabilities(self) -> np.ndarray:
        """p(meaning | step) as the robot believes it, (steps, meanings): the mixture over
        hypotheses sum_xi q(xi) p(meaning | step, xi); where the signals mean nothing, a
        step's meaning is only what the task and the known signals say of it."""
        if not self.n_steps:
            return np.zeros((0, self.n_meanings))
        meaningful, meaningless = self._joint()
        by_class = lambda q: np.bincount(self.class_of, weights=q, minlength=self.n_classes)
        mass, mass_null = by_class(meaningful), by_class(meaningless)
        out = np.empty((self.n_steps, self.n_meanings))
        for t in range(self.n_steps):   # what the task and the known signals say of each step
            rows = self._tables[t][self._class_codes[t]]                          # (C, M)
            with np.errstate(invalid="ignore"):
                out[t] = np.nan_to_num(normalise(rows)).T @ (mass + mass_null)
        if self.n_learnt and self.score == "batch":  # where the words mean something: the models'
            z = np.exp(self._log_z.view)                                            # (C, M, n)
            with np.errstate(invalid="ignore"):
                known = np.nan_to_num(z / z.sum(axis=1, keepdims=True))
            out[self._learnt_steps] += np.einsum("c,cmn->nm", mass, self._meanings - known)
        return out

    def hypothesis_z(self, hypothesis: int, learnt: bool = False) -> np.ndarray:
        """z of one hypothesis times the known likelihoods (Eq. 6), (steps, meanings); with
        ``learnt``, only the steps whose signal is learnt, the rows of :attr:`signals`."""
        c = self.class_of[hypothesis]
        Z = np.stack([t[code] for t, code in zip(self._tables, self._class_codes[:, c])])
        return Z[self._learnt_steps] if learnt else Z

    def hypothesis_fit(self, hypothesis: int):
        """(model, W) of one hypothesis by the plain Algorithm 1 (with ``warm_start``, from the
        weights the engine ended the previous step with).

        ``W`` (steps, meanings) is the meaning each step gets under that hypothesis: the EM
        weights for learnt signals, z times the known likelihoods for the other steps.
        """
        self.log_likelihood()
        c = self.class_of[hypothesis]
        Z = self.hypothesis_z(hypothesis)
        with np.errstate(invalid="ignore"):
            W = np.nan_to_num(normalise(Z), nan=1.0 / self.n_meanings)
        model = None
        if self.n_learnt:
            Zl = Z[self._learnt_steps]
            model, _, _ = fit_em(self._new_model(), *self._with_fixed(self.signals, Zl),
                                 em=self.em, tol=self.tol, max_iter=self.max_iter,
                                 n_fixed=self._n_fixed, start=self.start,
                                 init=self._weights.view[c].T if self._warm else None)
            with np.errstate(divide="ignore"):
                W[self._learnt_steps] = e_step(model.log_likelihood(self.signals), np.log(Zl))
        return model, W

    @property
    def signals(self) -> np.ndarray:
        """The learnt signals, (n, D)."""
        return self._X[: self.n_learnt]

    def meaning_agreement(self, reference: int) -> np.ndarray:
        """(hypotheses, M, M), for active teaching (:mod:`learner.active`): row j of hypothesis
        k is how hypothesis ``reference`` reads the learnt signals that k takes to mean j (the
        share of them it gives each meaning), by the EM weights of the last update.

        It says which word, in the reference's reading, each hypothesis expects for each meaning
        (two hypotheses that swap the meanings of the same two words expect the same words), and
        how well its model tells the meanings apart (identity rows: fully; even rows: not at
        all). Even rows where no signal has been learnt from. A query: it changes nothing.
        """
        K, M = self.n_hypotheses, self.n_meanings
        if not self.n_learnt:
            return np.full((K, M, M), 1.0 / M)
        self.log_likelihood()
        weights = self._weights.view                                   # (C, M, n)
        counts = weights @ weights[self.class_of[reference]].T        # (C, M, M)
        total = counts.sum(axis=2, keepdims=True)
        with np.errstate(invalid="ignore", divide="ignore"):
            agreement = np.where(total > 1e-12, counts / total, 1.0 / M)
        return agreement[self.class_of]

    # -- scores ---------------------------------------------------------------------------------

    def _scores(self) -> tuple[np.ndarray, np.ndarray]:
        if self._cached is None:
            meaningful, meaningless = self._compute()
            self._cached = (meaningful[self.class_of], meaningless[self.class_of])
        return self._cached

    def _joint(self) -> tuple[np.ndarray, np.ndarray]:
        """p(xi_k, the signals mean something) and p(xi_k, they mean nothing), normalised
        together; the prior is ``null_prior`` on meaning nothing, uniform over tasks."""
        meaningful, meaningless = self._scores()
        if not self.null or not self.n_learnt:
            top = meaningful.max()
            if not np.isfinite(top):  # cannot happen: add_step refuses such a step
                raise ValueError("no task is possible")
            q = np.exp(meaningful - top)
            return q / q.sum(), np.zeros_like(q)
        a = meaningful + np.log1p(-self.null_prior)
        b = meaningless + np.log(self.null_prior)
        top = max(a.max(), b.max())
        qa, qb = np.exp(a - top), np.exp(b - top)
        total = qa.sum() + qb.sum()
        return qa / total, qb / total

    def _compute(self) -> tuple[np.ndarray, np.ndarray]:
        """Per class: the log evidence with meaningful signals (EM, Eq. 2-6) and without."""
        if not self.n_learnt:
            return self._log_other, self._log_other
        meaningless = self._log_other + self._learnt_buttons
        if self.score == "prequential":
            return self._log_other + self._prequential, meaningless + self._null_prequential
        if self.classifier != "gaussian":
            scores, self._meanings, self.discriminative_fits_ = discriminative.em_scores(
                self._new_model(), self.signals, self.fixed, self._log_z.view, self._weights.view,
                em=self.em, tol=self.tol, max_iter=self.max_iter)
            null = 0.0  # p(n | z) / p(n) = 1 when the signals carry no meaning
        else:
            scores, null = self._gaussian_scores()
        penalty = null_penalty(self.classifier, self.n_meanings, self.signals.shape[1],
                               self.n_learnt, self._tied, self._n_fixed) if self.null else 0.0
        return self._log_other + scores - penalty, meaningless + null

    def _gaussian_scores(self) -> tuple[np.ndarray, float]:
        """EM scores per class, and the null's one Gaussian for all learnt signals."""
        data = self._gaussian_data(self.n_learnt)
        null = gaussian.null_score(data) if self.null else 0.0
        self.em_iterations_ = []
        if self.em == "none":
            mu, cov = self._one_step_params(*gaussian_prior(self._all_signals()))
            scores, self._meanings = gaussian.one_step_scores(data, self._log_z.view, mu, cov, self._tied)
            return scores, null
        if self.focus is not None and refresh_point(self.n_learnt) < self.n_learnt:
            return self._focused_em_scores(data), null
        scores, self._meanings, self.em_iterations_, params = self._em(data, self._log_z.view, self._weights.view)
        if self.focus is not None and self.n_learnt >= FOCUS_FROM:
            self._refreshed = (self.n_learnt, params, scores.copy(), self._meanings.copy())
        return scores, null

    def _gaussian_data(self, n: int) -> gaussian.GaussianData:
        """The first ``n`` learnt signals (and the reused ones) with the prior they give."""
        X = self.signals[:n]
        every = X if self.fixed is None else np.vstack([self.fixed[0], X])
        prior_mean, prior_cov = gaussian_prior(every)
        if self._origin is None:
            self._origin = every[0].copy()
        fixed = None if self.fixed is None else (self.fixed[0] - self._origin, self.fixed[1])
        return gaussian.GaussianData(X - self._origin, fixed, prior_mean - self._origin,
                                     prior_cov, self._kappa, self._nu, self.n_meanings)

    def _em(self, data, log_z, weights):
        return gaussian.em_scores(data, log_z, weights, tied=self._tied, start=self.start,
                                  warm=self._warm, tol=self.tol, max_iter=self.max_iter)

    def _focused_em_scores(self, data: gaussian.GaussianData) -> np.ndarray:
        """Full EM for the classes that matter, a lower bound for the others.

        Every class keeps the parameters of the last refresh (every class's full EM at
        :func:`refresh_point`) and adds the later signals' evidence under them; that is a lower
        bound of its EM score. The classes whose bound is within ``focus`` nats of the best
        then run full EM on every signal, as without focus; the others, whose mass is below
        e^-focus of the best's, keep the bound. A long session's step then costs EM for a few
        classes, not for all. The scores are a function of the steps alone (the refresh is
        recomputed if the steps were added without scoring), so a replay gives the same belief.

        The bound can be loose: EM from theta^0 on all the signals may find a better optimum than
        the refresh's parameters (with 6 words per meaning q moved by 5e-3). So the classes that
        were within twice ``focus`` of the best at the refresh run full EM too, whatever their
        bound says now (a class 33 nats below at the refresh came within 8 of the best 21
        signals later while its bound fell to 159 below).
        """
        r = refresh_point(self.n_learnt)
        log_z, weights = self._log_z.view, self._weights.view
        if self._refreshed is None or self._refreshed[0] != r:
            scores_r, meanings_r, _, params_r = self._em(self._gaussian_data(r), log_z[:, :, :r],
                                                         weights[:, :, :r].copy())
            self._refreshed = (r, params_r, scores_r, meanings_r)
        _, params_r, scores_r, meanings_r = self._refreshed
        window = gaussian.GaussianData(data.X[r:], None, data.centre, data.prior_cov, data.kappa,
                                       data.nu, data.n_meanings)
        added, meanings_w = gaussian.window_scores(window, params_r, log_z[:, :, r:], self._tied)
        scores = scores_r + added
        meanings = np.concatenate([meanings_r, meanings_w], axis=2)
        focus = np.flatnonzero(_near_best(self._log_other + scores, self.focus)
                               | _near_best(self._log_other + scores_r, 2 * self.focus))
        w_focus = weights[focus]
        scores[focus], meanings[focus], self.em_iterations_, _ = self._em(data, log_z[focus], w_focus)
        weights[:] = meanings
        weights[focus] = w_focus
        self._meanings = meanings
        return scores

    # -- equivalence classes --------------------------------------------------------------------

    def _split_classes(self, codes: np.ndarray) -> None:
        key = self.class_of * self.frame.n_codes + codes
        uniq, inverse = np.unique(key, return_inverse=True)
        parent, code = uniq // self.frame.n_codes, uniq % self.frame.n_codes
        self.class_of = inverse.ravel()
        if len(parent) != self.n_classes or not np.array_equal(parent, np.arange(len(parent))):
            self._class_codes = self._class_codes[:, parent]
            self._log_other = self._log_other[parent]
            self._learnt_buttons = self._learnt_buttons[parent]
            self._possible = self._possible[parent]
            self._prequential = self._prequential[parent]
            self._log_z.take(parent)
            self._weights.take(parent)
            if self._stats is not None:
                self._stats = tuple(s[parent] for s in self._stats)
            if self._refreshed is not None:
                n, params, scores, meanings = self._refreshed
                self._refreshed = (n, tuple(p[parent] for p in params), scores[parent], meanings[parent])
        self._class_codes = np.vstack([self._class_codes, code[None, :]])

    # -- one-step and prequential statistics ----------------------------------------------------

    @property
    def _n_fixed(self) -> int:
        return 0 if self.fixed is None else len(self.fixed[0])

    def _with_fixed(self, X, W):
        if self.fixed is None:
            return X, W
        return np.vstack([self.fixed[0], X]), np.vstack([self.fixed[1], W])

    def _new_model(self):
        return make_model(self.classifier, **self.model_params)

    def _all_signals(self) -> np.ndarray:
        return self.signals if self.fixed is None else np.vstack([self.fixed[0], self.signals])

    # All Gaussian statistics are kept relative to an origin (the first signal seen), which keeps
    # the sums of x x^T well conditioned; log densities do not depend on the origin.

    def _ensure_statistics(self, x: np.ndarray) -> None:
        if self._stats is not None:
            return
        self._origin = (self.fixed[0][0] if self.fixed is not None else x).copy()
        m, d = self.n_meanings, x.size
        N, S, SS = np.zeros((1, m)), np.zeros((1, m, d)), np.zeros((1, m, d, d))
        if self.fixed is not None:
            Xf, Wf = self.fixed[0] - self._origin, self.fixed[1]
            N, S, SS = N + Wf.sum(0), S + Wf.T @ Xf, SS + np.einsum("ij,id,ie->jde", Wf, Xf, Xf)
        self._stats = tuple(np.repeat(a, self.n_classes, 0) for a in (N, S, SS))

    def _add_statistics(self, x: np.ndarray, w: np.ndarray) -> None:
        self._ensure_statistics(x)
        N, S, SS = self._stats
        r = x - self._origin
        N += w
        S += w[:, :, None] * r
        SS += w[:, :, None, None] * np.outer(r, r)

    def _one_step_params(self, prior_mean, prior_cov):
        """One-step means and covariances (relative to the origin) from the running statistics."""
        return gaussian_params(*self._stats, prior_mean - self._origin, prior_cov,
                               self._kappa, self._nu, self._tied)

    def _predictive_log_evidence(self, x: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, float]:
        """log sum_j p(x | j, theta_before) z_j for every class, and the null's log p(x | theta_before)
        (the prequential terms)."""
        if not self.n_learnt and self.fixed is None:
            return np.zeros(len(z)), 0.0  # no model yet: p(x | j) is the same for every j and hypothesis
        self._ensure_statistics(x)
        prior_mean, prior_cov = gaussian_prior(self._all_signals() if self.n_learnt else self.fixed[0])
        mu, cov = self._one_step_params(prior_mean, prior_cov)
        ll = linalg.log_density_at(x - self._origin, mu, cov)  # (C, M)
        with np.errstate(divide="ignore"):
            a = ll + np.log(z)
        null = 0.0
        if self.null:  # one Gaussian for all: the statistics summed over meanings (any class's)
            N, S, SS = (s[:1].sum(axis=1, keepdims=True) for s in self._stats)
            mu0, cov0 = gaussian_params(N, S, SS, prior_mean - self._origin, prior_cov,
                                        self._kappa, self._nu, True)
            null = float(linalg.log_density_at(x - self._origin, mu0, cov0)[0, 0])
        return logsumexp_meanings(a[:, :, None])[:, 0], null
