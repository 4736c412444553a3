"""The task posterior (Algorithm 2), vectorised over all task hypotheses.

For every hypothesis xi_k the learner labels the past steps with the meanings xi_k implies
(z, :mod:`learner.frames`), fits an instruction model to the signals under those labels
(Algorithm 1, by EM) and scores how well it explains them:

    L_k = prod_i sum_j p(n_i | j, theta_k) p(d_i | j) z_ij^k        (Eq. 2, 5, 6)

q is L normalised over hypotheses. Two scores are offered:

* ``"batch"`` (the paper's, the default): theta_k is fitted on all steps, which then score it.
* ``"prequential"``: each step is scored by the model fitted on the steps *before* it, so a
  hypothesis gains only by predicting signals it has not seen. It cannot reward overfitting,
  and, because it needs only each model's running sufficient statistics, a step costs the
  same however long the history. It uses one-step (non-EM) Gaussian models.

Speed comes from equivalence classes (II-C): hypotheses whose codes (the label patterns they
imply) agree on every step so far share one model. Classes only ever split. Gaussians of
all classes are fitted and evaluated at once through the quadratic features of
:mod:`learner.linalg`, so one EM iteration is two matrix products.

:mod:`learner.reference` is the plain loop over hypotheses that this must agree with.
"""

from __future__ import annotations

import numpy as np
from scipy.special import logsumexp

from learner import linalg
from learner.em import fit_em, normalise
from learner.frames import Frame, known_signal_likelihood
from learner.models import GaussianModel, gaussian_params, gaussian_prior, make_model

SCORES = ("batch", "prequential")


def _logsumexp_last(a: np.ndarray) -> np.ndarray:
    """logsumexp over the last (short) axis; -inf where every term is -inf."""
    m = a.max(axis=-1)
    safe = np.where(np.isfinite(m), m, 0.0)
    with np.errstate(divide="ignore"):
        return np.log(np.exp(a - safe[..., None]).sum(axis=-1)) + safe
EM_OPTIONS = ("full", "none")


class TaskPosterior:
    """Algorithm 2 over ``optimal.shape[0]`` hypotheses (one per goal state).

    ``known`` is a frozen instruction model whose p(n | z) acts as a known signal source (reuse
    without adaptation, III-B.5): words are then interpreted, not learnt. ``fixed`` is
    labelled data ``(X, W)`` that every hypothesis's model is also fitted on (reuse with
    adaptation): the old session's signals with the meanings its best hypothesis gave them.
    """

    def __init__(self, optimal: np.ndarray, frame: Frame, classifier: str = "gaussian",
                 em: str = "full", score: str = "batch", alpha: float = 0.1,
                 button_error: float = 0.1, model_params: dict | None = None, known=None,
                 fixed: tuple[np.ndarray, np.ndarray] | None = None, tol: float = 1e-4,
                 max_iter: int = 20):
        if em not in EM_OPTIONS:
            raise ValueError(f"unknown EM option '{em}': use 'full' or 'none'")
        if score not in SCORES:
            raise ValueError(f"unknown score '{score}': use 'batch' or 'prequential'")
        if not 0.0 <= alpha < 0.5:
            raise ValueError(f"alpha must be in [0, 0.5), got {alpha}")
        if score == "prequential" and (classifier != "gaussian" or em != "none"):
            raise ValueError("the prequential score is defined for the Gaussian model with em='none'")
        if known is not None and fixed is not None:
            raise ValueError("a reused model is either frozen (known) or adapted (fixed), not both")
        self.optimal = optimal
        self.frame = frame
        self.classifier = classifier
        self.em = em
        self.score = score
        self.alpha = alpha
        self.button_error = button_error
        self.model_params = dict(model_params or {})
        self.known = known
        self.fixed = fixed
        self.tol = tol
        self.max_iter = max_iter
        self.n_hypotheses = optimal.shape[0]
        self.n_meanings = len(frame.meanings)
        self._code_table = frame.code_table(alpha)
        self._gaussian = classifier == "gaussian"
        self._tied = bool(self.model_params.get("tied", False))
        self._kappa = float(self.model_params.get("kappa", GaussianModel().kappa))
        self._nu = float(self.model_params.get("nu", GaussianModel().nu))

        # Equivalence classes: class of each hypothesis, and per step each class's code.
        self.class_of = np.zeros(self.n_hypotheses, dtype=np.int64)
        self._class_codes = np.zeros((0, 1), dtype=np.int64)  # (steps, classes)
        self._tables: list[np.ndarray] = []       # per step, z for every code times p(d | z)
        self._word_steps: list[int] = []          # steps whose signal the model learns from
        self._signals: list[np.ndarray] = []
        self.observed: list[tuple[int, np.ndarray]] = []  # (step, signal) of every signal, learnt or not
        self._log_other = np.zeros(1)             # per class: log-evidence of steps without a learnt signal
        self._prequential = np.zeros(1)
        self._dim: int | None = None
        self._stats = None                        # one-step sufficient statistics (N, S, SS) per class
        self._log_likelihood: np.ndarray | None = np.zeros(self.n_hypotheses)
        self._class_log_likelihood = np.zeros(1)

    # -- public ---------------------------------------------------------------------------------

    @property
    def n_steps(self) -> int:
        return len(self._tables)

    @property
    def n_classes(self) -> int:
        return self._class_codes.shape[1]

    def add_step(self, state: int, action: int, next_state: int, signal: np.ndarray | None = None,
                 button: int | None = None) -> None:
        """One answered step: ``signal`` a feature vector or None, ``button`` a meaning index or None."""
        table = self._code_table.copy()
        if button is not None:
            table = table * known_signal_likelihood(self.frame, int(button), self.button_error)
        learn = False
        if signal is not None:
            signal = np.asarray(signal, dtype=float).ravel()
            if self._dim is None:
                self._dim = signal.size
            if signal.size != self._dim or not np.all(np.isfinite(signal)):
                raise ValueError(f"a signal must be {self._dim} finite numbers")
            self.observed.append((self.n_steps, signal))
            if self.known is not None:
                ll = self.known.log_likelihood(signal[None, :])[0]
                table = table * np.exp(ll - ll.max())
            else:
                learn = True

        self._split_classes(self.frame.codes(self.optimal, state, action, next_state))
        self._tables.append(table)
        z = table[self._class_codes[-1]]  # (classes, M)
        if learn:
            if self.score == "prequential":
                self._prequential += self._predictive_log_evidence(signal, z)
            self._word_steps.append(self.n_steps - 1)
            self._signals.append(signal)
            if self._gaussian:
                self._add_statistics(signal, normalise(z))
        else:
            self._log_other += np.log(z.sum(axis=1))
        self._log_likelihood = None

    def log_likelihood(self) -> np.ndarray:
        """log L_k for every hypothesis (up to a constant shared by all)."""
        if self._log_likelihood is None:
            self._class_log_likelihood = self._compute()
            self._log_likelihood = self._class_log_likelihood[self.class_of]
        return self._log_likelihood

    def posterior(self) -> np.ndarray:
        ll = self.log_likelihood()
        return np.exp(ll - logsumexp(ll))

    def hypothesis_fit(self, hypothesis: int):
        """(model, W, log-evidence) of one hypothesis, fitted by the plain Algorithm 1.

        ``W`` (steps, meanings) is the meaning each step gets under that hypothesis: the EM weights
        for learnt signals, z times the known likelihoods for the other steps.
        """
        c = self.class_of[hypothesis]
        Z = np.stack([t[codes] for t, codes in zip(self._tables, self._class_codes[:, c])])
        W = normalise(Z.copy())
        model = None
        if self._word_steps:
            X, Zw = np.stack(self._signals), Z[self._word_steps]
            model, Ww, _ = fit_em(self._new_model(), *self._with_fixed(X, Zw), em=self.em,
                                  tol=self.tol, max_iter=self.max_iter, n_fixed=self._n_fixed)
            W[self._word_steps] = Ww
        return model, W

    # -- equivalence classes --------------------------------------------------------------------

    def _split_classes(self, codes: np.ndarray) -> None:
        key = self.class_of * self.frame.n_codes + codes
        uniq, inverse = np.unique(key, return_inverse=True)
        parent, code = uniq // self.frame.n_codes, uniq % self.frame.n_codes
        self.class_of = inverse.ravel()
        if len(parent) != self.n_classes or not np.array_equal(parent, np.arange(len(parent))):
            self._class_codes = self._class_codes[:, parent]
            self._log_other = self._log_other[parent]
            self._prequential = self._prequential[parent]
            if self._stats is not None:
                self._stats = tuple(s[parent] for s in self._stats)
        self._class_codes = np.vstack([self._class_codes, code[None, :]])

    # -- Gaussian engine ------------------------------------------------------------------------

    @property
    def _n_fixed(self) -> int:
        return 0 if self.fixed is None else len(self.fixed[0])

    def _with_fixed(self, X, W):
        if self.fixed is None:
            return X, W
        return np.vstack([self.fixed[0], X]), np.vstack([self.fixed[1], W])

    def _new_model(self):
        return make_model(self.classifier, **self.model_params)

    def _ensure_statistics(self, d: int) -> None:
        if self._stats is not None:
            return
        m = self.n_meanings
        N, S, SS = np.zeros((1, m)), np.zeros((1, m, d)), np.zeros((1, m, d, d))
        if self.fixed is not None:
            Xf, Wf = self.fixed
            N, S, SS = N + Wf.sum(0), S + Wf.T @ Xf, SS + np.einsum("ij,id,ie->jde", Wf, Xf, Xf)
        self._stats = tuple(np.repeat(a, self.n_classes, 0) for a in (N, S, SS))

    def _add_statistics(self, x: np.ndarray, w: np.ndarray) -> None:
        self._ensure_statistics(x.size)
        N, S, SS = self._stats
        self._stats = (N + w, S + w[:, :, None] * x, SS + w[:, :, None, None] * np.outer(x, x))

    def _all_signals(self) -> np.ndarray:
        X = np.stack(self._signals)
        return X if self.fixed is None else np.vstack([self.fixed[0], X])

    def _centred_params(self, N, S, SS, centre, prior_var):
        """Means (relative to ``centre``) and covariances from raw statistics."""
        Sc = S - N[..., None] * centre
        SSc = (SS - np.einsum("...d,e->...de", S, centre) - np.einsum("d,...e->...de", centre, S)
               + N[..., None, None] * np.outer(centre, centre))
        return gaussian_params(N, Sc, SSc, np.zeros_like(centre), prior_var, self._kappa, self._nu, self._tied)

    def _predictive_log_evidence(self, x: np.ndarray, z: np.ndarray) -> np.ndarray:
        """log sum_j p(x | j, theta_before) z_j for every class (the prequential term)."""
        if not self._signals and self.fixed is None:
            return 0.0  # no model yet: p(x | j) is the same for every j and every hypothesis
        self._ensure_statistics(x.size)
        prior_mean, prior_var = gaussian_prior(self._all_signals())
        mu, cov = self._centred_params(*self._stats, prior_mean, prior_var)
        precision, logdet = linalg.precision_logdet(cov)
        theta = linalg.log_density_coefficients(mu, precision, logdet)
        ll = theta @ linalg.quadratic_features((x - prior_mean)[None, :])[0]
        with np.errstate(divide="ignore"):
            return logsumexp(ll + np.log(z), axis=1)

    def _compute(self) -> np.ndarray:
        if not self._word_steps:
            return self._log_other + self._prequential
        if self.score == "prequential":
            return self._log_other + self._prequential
        if not self._gaussian:
            return self._log_other + self._discriminative_scores()
        return self._log_other + self._gaussian_scores()

    def _word_log_z(self) -> np.ndarray:
        """log z for every class and learnt signal, shape (classes, signals, M)."""
        tables = np.stack([self._tables[i] for i in self._word_steps])  # (n, codes, M)
        codes = self._class_codes[self._word_steps]                       # (n, classes)
        z = tables[np.arange(len(codes))[:, None], codes]                  # (n, classes, M)
        with np.errstate(divide="ignore"):
            return np.log(z.transpose(1, 0, 2))

    def _gaussian_scores(self) -> np.ndarray:
        X = self._all_signals()
        prior_mean, prior_var = gaussian_prior(X)
        Xc = X[self._n_fixed:] - prior_mean
        phi = linalg.quadratic_features(Xc)                 # (n, P)
        d = Xc.shape[1]
        log_z = self._word_log_z()                          # (C, n, M)
        C, M = log_z.shape[0], self.n_meanings
        fixed_stats = 0.0
        if self.fixed is not None:
            Xf, Wf = self.fixed
            fixed_stats = Wf.T @ linalg.quadratic_features(Xf - prior_mean)  # (M, P)

        def evaluate(mu, cov):
            precision, logdet = linalg.precision_logdet(cov)
            theta = linalg.log_density_coefficients(mu, precision, logdet)  # (c, M, P)
            ll = (theta.reshape(-1, theta.shape[-1]) @ phi.T).reshape(len(mu), M, -1)
            return ll.transpose(0, 2, 1)                                       # (c, n, M)

        def refit(W):  # M-step for a stack of classes, W (c, n, M)
            st = (W.transpose(0, 2, 1).reshape(-1, W.shape[1]) @ phi).reshape(len(W), M, -1)
            N, S, SS = linalg.unpack_statistics(st + fixed_stats, d)
            return gaussian_params(N, S, SS, np.zeros(d), prior_var, self._kappa, self._nu, self._tied)

        ll = evaluate(*self._centred_params(*self._stats, prior_mean, prior_var))
        score = _logsumexp_last(ll + log_z).sum(axis=1)
        self.em_iterations_ = []
        if self.em == "full":
            active = np.arange(C)
            for _ in range(self.max_iter):
                a = ll[active] + log_z[active]
                ll_a = evaluate(*refit(np.exp(a - _logsumexp_last(a)[..., None])))
                new = _logsumexp_last(ll_a + log_z[active]).sum(axis=1)
                self.em_iterations_.append(len(active))
                converged = np.abs(new - score[active]) < self.tol
                score[active] = new
                ll[active] = ll_a
                active = active[~converged]
                if not len(active):
                    break
        return score

    # -- SVM and logistic regression ------------------------------------------------------------

    def _discriminative_scores(self) -> np.ndarray:
        """One fit per class: Algorithm 1 with the scikit-learn model, hypothesis by hypothesis."""
        X = np.stack(self._signals)
        log_z = self._word_log_z()
        scores = np.empty(len(log_z))
        for c in range(len(log_z)):
            _, _, scores[c] = fit_em(self._new_model(), *self._with_fixed(X, np.exp(log_z[c])),
                                     em=self.em, tol=self.tol, max_iter=self.max_iter,
                                     n_fixed=self._n_fixed)
        return scores
