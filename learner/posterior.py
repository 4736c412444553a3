"""The task posterior (Algorithm 2), vectorised over all task hypotheses.

For every hypothesis xi_k the learner labels the past steps with the meanings xi_k implies
(z, :mod:`learner.frames`), fits an instruction model to the signals under those labels
(Algorithm 1, by EM) and scores how well it explains them:

    L_k = prod_i sum_j p(n_i | j, theta_k) p(d_i | j) z_ij^k        (Eq. 2, 5 and 6)

q is L normalised over hypotheses. Two scores are offered:

* ``"batch"`` (the paper's, the default): theta_k is fitted on all steps, which then score it.
* ``"prequential"``: each signal is scored by the model fitted on the signals *before* it, so
  a hypothesis gains only by predicting what it has not seen yet. It cannot reward
  overfitting and, as it needs only each model's running sufficient statistics, a step costs
  the same however long the history. It uses one-step (non-EM) Gaussian models.

EM starts each step from z (theta^0 fitted on the meanings the hypothesis implies, as in
Algorithm 2) and stops when no score changes by more than ``tol`` = 0.001 nats, or after
``max_iter`` = 5 iterations. ``warm_start=True`` also tries, for the Gaussian, the weights
each hypothesis ended the previous step with and keeps the better start: it converges faster
for the taught task but also keeps wrong hypotheses in optima found early, and over 10 runs
of each of three heavy cases (docs/design.md) it did worse than z alone. With it, EM runs at
every step, so that the state stays a function of the steps alone and a replay reproduces it.

Speed comes from equivalence classes (II-C): hypotheses whose codes (the label patterns
they imply) agree on every step so far share one model; classes only ever split. The
Gaussians of all classes are fitted and evaluated at once, so one EM iteration is two matrix
products: with a tied covariance (the default) over the signals themselves, otherwise over
their quadratic features (:mod:`learner.linalg`). Arrays are laid out (classes, meanings,
signals).

:class:`learner.reference.ReferencePosterior` is the plain loop over hypotheses that this
must agree with.
"""

from __future__ import annotations

import numpy as np

from learner import linalg
from learner.em import e_step, fit_em, normalise
from learner.frames import Frame, known_signal_likelihood
from learner.models import GaussianModel, gaussian_log_prior, gaussian_params, gaussian_prior, make_model

SCORES = ("batch", "prequential")
EM_OPTIONS = ("full", "none")


def logsumexp_meanings(a: np.ndarray) -> np.ndarray:
    """logsumexp over axis 1 (meanings) of a (classes, meanings, signals) array."""
    m = a.max(axis=1)
    safe = np.where(np.isfinite(m), m, 0.0)
    with np.errstate(divide="ignore"):
        return np.log(np.exp(a - safe[:, None, :]).sum(axis=1)) + safe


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
    """Algorithm 2 over ``optimal.shape[0]`` hypotheses (one per goal state).

    ``known`` is a frozen instruction model whose p(n | z) acts as a known signal source (reuse
    without adaptation, III-B.5): words are then interpreted, not learnt. ``fixed`` is
    labelled data ``(X, W)`` that every hypothesis's model is also fitted on (reuse with
    adaptation): the old session's signals with the meanings its best hypothesis gave them.
    """

    def __init__(self, optimal: np.ndarray, frame: Frame, classifier: str = "gaussian",
                 em: str = "full", score: str = "batch", alpha: float = 0.1,
                 button_error: float = 0.1, model_params: dict | None = None, known=None,
                 fixed: tuple[np.ndarray, np.ndarray] | None = None, tol: float = 1e-3,
                 max_iter: int = 5, warm_start: bool = False):
        if em not in EM_OPTIONS:
            raise ValueError(f"unknown EM option '{em}': use 'full' or 'none'")
        if score not in SCORES:
            raise ValueError(f"unknown score '{score}': use 'batch' or 'prequential'")
        if not 0.0 <= alpha < 0.5:
            raise ValueError(f"alpha must be in [0, 0.5), got {alpha}")
        if not 0.0 <= button_error < 0.5:
            raise ValueError(f"button_error must be in [0, 0.5), got {button_error}")
        if score == "prequential" and (classifier != "gaussian" or em != "none"):
            raise ValueError("the prequential score is defined for the Gaussian model with em='none'")
        if known is not None and fixed is not None:
            raise ValueError("a reused model is either frozen (known) or adapted (fixed), not both")
        make_model(classifier)  # fail early on an unknown name
        self.optimal, self.frame, self.classifier = optimal, frame, classifier
        self.em, self.score, self.alpha, self.button_error = em, score, alpha, button_error
        self.model_params = dict(model_params or {})
        self.known, self.fixed, self.tol, self.max_iter = known, fixed, tol, max_iter
        self.warm_start = warm_start
        self._warm = warm_start and classifier == "gaussian" and em == "full"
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
        self.observed: list[tuple[int, np.ndarray]] = []  # (step, signal) of every signal
        self._learnt_steps: list[int] = []        # steps whose signal the model learns from
        self._X = np.zeros((16, 0))
        self._log_z = _Columns(self.n_meanings)   # (classes, M, learnt signals)
        self._weights = _Columns(self.n_meanings) # EM weights of the last update, same layout
        self._log_other = np.zeros(1)             # per class: evidence of steps without a learnt signal
        self._prequential = np.zeros(1)
        self._stats = None                        # per class one-step (N, S, SS), from the origin
        self._origin = None
        self._cached: np.ndarray | None = np.zeros(self.n_hypotheses)
        self.em_iterations_: list[int] = []       # active classes per EM iteration, last update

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
        """One answered step: ``signal`` a feature vector or None, ``button`` a meaning index or None."""
        table = self._code_table.copy()
        if button is not None:
            table = table * known_signal_likelihood(self.frame, int(button), self.button_error)
        if signal is not None:
            signal = np.asarray(signal, dtype=float).ravel()
            if self.observed and signal.size != self.observed[0][1].size:
                raise ValueError(f"a signal must have {self.observed[0][1].size} values, got {signal.size}")
            if not np.all(np.isfinite(signal)):
                raise ValueError("a signal must be finite")
            if self.known is not None:
                ll = self.known.log_likelihood(signal[None, :])[0]
                table = table * np.exp(ll - ll.max())
        learn = signal is not None and self.known is None

        self._split_classes(self.frame.codes(self.optimal, state, action, next_state))
        z = table[self._class_codes[-1]]  # (classes, M)
        if signal is not None:
            self.observed.append((self.n_steps, signal))
        self._tables.append(table)
        if learn:
            if self.score == "prequential":
                self._prequential = self._prequential + self._predictive_log_evidence(signal, z)
            self._learnt_steps.append(self.n_steps - 1)
            if self._X.shape[1] == 0:
                self._X = np.zeros((16, signal.size))
            if self.n_learnt == len(self._X):
                self._X = np.vstack([self._X, np.zeros_like(self._X)])
            self._X[self.n_learnt] = signal
            with np.errstate(divide="ignore"):
                self._log_z.append(np.log(z))
            self._weights.append(normalise(z))
            if self.classifier == "gaussian" and self.em == "none":  # full EM refits from its weights
                self._add_statistics(signal, normalise(z))
        else:
            self._log_other = self._log_other + np.log(z.sum(axis=1))
        self._cached = None
        if self._warm and learn:
            # Warm-started EM makes the weights depend on the steps at which it ran: running it
            # at every step makes them a function of the steps alone, so a replay reproduces them.
            self.log_likelihood()

    def log_likelihood(self) -> np.ndarray:
        """log L_k for every hypothesis (up to a constant shared by all)."""
        if self._cached is None:
            self._cached = self._compute()[self.class_of]
        return self._cached

    def posterior(self) -> np.ndarray:
        ll = self.log_likelihood()
        q = np.exp(ll - ll.max())
        return q / q.sum()

    def hypothesis_fit(self, hypothesis: int):
        """(model, W) of one hypothesis by the plain Algorithm 1 (with ``warm_start``, from the
        weights the engine ended the previous step with).

        ``W`` (steps, meanings) is the meaning each step gets under that hypothesis: the EM
        weights for learnt signals, z times the known likelihoods for the other steps.
        """
        self.log_likelihood()
        c = self.class_of[hypothesis]
        Z = np.stack([t[code] for t, code in zip(self._tables, self._class_codes[:, c])])
        W = normalise(Z)
        model = None
        if self.n_learnt:
            Zl = Z[self._learnt_steps]
            model, _, _ = fit_em(self._new_model(), *self._with_fixed(self.signals, Zl),
                                 em=self.em, tol=self.tol, max_iter=self.max_iter,
                                 n_fixed=self._n_fixed,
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
            self._log_z.take(parent)
            self._weights.take(parent)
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

    def _predictive_log_evidence(self, x: np.ndarray, z: np.ndarray) -> np.ndarray:
        """log sum_j p(x | j, theta_before) z_j for every class (the prequential term)."""
        if not self.n_learnt and self.fixed is None:
            return np.zeros(len(z))  # no model yet: p(x | j) is the same for every j and hypothesis
        self._ensure_statistics(x)
        prior_mean, prior_cov = gaussian_prior(self._all_signals() if self.n_learnt else self.fixed[0])
        mu, cov = self._one_step_params(prior_mean, prior_cov)
        ll = linalg.log_density_at(x - self._origin, mu, cov)  # (C, M)
        with np.errstate(divide="ignore"):
            a = ll + np.log(z)
        return logsumexp_meanings(a[:, :, None])[:, 0]

    def _compute(self) -> np.ndarray:
        if not self.n_learnt or self.score == "prequential":
            return self._log_other + self._prequential
        if self.classifier != "gaussian":
            return self._log_other + self._discriminative_scores()
        return self._log_other + self._gaussian_scores()

    def _gaussian_scores(self) -> np.ndarray:
        prior_mean, prior_cov = gaussian_prior(self._all_signals())
        if self._origin is None:
            self._origin = self._all_signals()[0].copy()
        centre = prior_mean - self._origin
        log_z = self._log_z.view                                     # (C, M, n)
        evaluate, refit, from_cov = (self._tied_engine if self._tied else self._full_engine)(centre, prior_cov)
        self.em_iterations_ = []
        if self.em == "none":
            ll, log_prior = evaluate(*from_cov(*self._one_step_params(prior_mean, prior_cov)))
            return logsumexp_meanings(ll + log_z).sum(axis=1) + log_prior

        def fit_and_score(W, lz):  # M-step on W; the next E-step's terms; the penalised evidence
            ll, log_prior = evaluate(*refit(W))
            a = ll + lz
            lse = logsumexp_meanings(a)
            return a, lse, lse.sum(axis=1) + log_prior

        weights = self._weights.view
        from_z = np.exp(log_z - logsumexp_meanings(log_z)[:, None, :])
        a, lse, score = fit_and_score(from_z, log_z)
        if self.warm_start:  # also try the previous step's weights; keep the better start
            a_w, lse_w, score_w = fit_and_score(weights, log_z)
            warm = score_w > score
            from_z[warm], a[warm], lse[warm], score[warm] = weights[warm], a_w[warm], lse_w[warm], score_w[warm]
        weights[:] = from_z
        active = np.arange(len(log_z))
        for _ in range(self.max_iter):
            self.em_iterations_.append(len(active))
            weights[active] = np.exp(a - lse[:, None, :])          # E-step
            a, lse, new = fit_and_score(weights[active], log_z[active])  # M-step
            keep = np.abs(new - score[active]) >= self.tol
            score[active] = new
            active, a, lse = active[keep], a[keep], lse[keep]
            if not len(active):
                break
        return score

    # Both engines give, for a stack of classes: ``refit(W) -> params``, the M-step from EM weights
    # W (c, M, n); ``evaluate(*params) -> (ll, extra)`` such that ll + log z is, up to a term that
    # is the same for every meaning of a signal, the log of p(n_i | j, theta) z_ij, and the
    # penalised evidence is sum_i logsumexp_j(ll + log z) + extra; and ``from_cov(mu, cov) ->
    # params`` for means and covariances computed elsewhere (the one-step parameters).

    def _full_engine(self, centre, prior_cov):
        """One covariance per meaning: log densities and weighted statistics both become one
        product with the quadratic features Phi(x) (P = 1 + D + D(D+1)/2 columns)."""
        phi = linalg.quadratic_features(self.signals - self._origin)  # (n, P)
        d, M = self.signals.shape[1], self.n_meanings
        fixed_stats = 0.0
        if self.fixed is not None:
            Xf, Wf = self.fixed
            fixed_stats = Wf.T @ linalg.quadratic_features(Xf - self._origin)  # (M, P)

        def evaluate(mu, cov):
            precision, logdet = linalg.precision_logdet(cov)
            theta = linalg.log_density_coefficients(mu, precision, logdet)
            ll = (theta.reshape(-1, theta.shape[-1]) @ phi.T).reshape(len(mu), M, -1)
            return ll, gaussian_log_prior(mu, precision, logdet, centre, prior_cov,
                                          self._kappa, self._nu, False)

        def refit(W):
            st = (W.reshape(-1, W.shape[2]) @ phi).reshape(len(W), M, -1) + fixed_stats
            N, S, SS = linalg.unpack_statistics(st, d)
            return gaussian_params(N, S, SS, centre, prior_cov, self._kappa, self._nu, False)

        return evaluate, refit, lambda mu, cov: (mu, cov)

    def _tied_engine(self, centre, prior_cov):
        """One covariance Σ per class, shared by its meanings (precision Λ = Σ^-1). Then nothing
        needs the quadratic features: log N(x | mu_j, Σ) = x^T Λ mu_j - mu_j^T Λ mu_j / 2 plus a
        part that is the same for every meaning, whose sum over the signals is
        -tr(Λ T)/2 - n log|2 pi Σ|/2 with T = sum_i x_i x_i^T; and as EM weights sum to 1 over
        meanings, the meanings' scatters add up to T less their means' part. An EM iteration
        costs O(c M n D), not O(c M n D^2)."""
        X = self.signals - self._origin                              # (n, D)
        n, d = X.shape
        M = self.n_meanings
        T = X.T @ X
        N_fixed, S_fixed, T_fit = 0.0, 0.0, T
        if self.fixed is not None:
            Xf, Wf = self.fixed[0] - self._origin, self.fixed[1]
            N_fixed, S_fixed, T_fit = Wf.sum(axis=0), Wf.T @ Xf, T + Xf.T @ Xf
        # What every class's pooled scatter starts from, the prior's and all signals' (D, D): a
        # class's covariance is (B - sum_j w_j mu_j mu_j^T) / s with w_j = N_j + kappa, s = nu + sum N.
        B = self._nu * prior_cov + T_fit + M * self._kappa * np.outer(centre, centre)
        B_inv, logdet_B = linalg.precision_logdet(B)
        diagonal = np.arange(M)

        def evaluate(mu, precision, logdet):                         # (c, M, D), (c, D, D), (c,)
            b = mu @ precision                                       # (c, M, D): Λ mu_j
            ll = (b.reshape(-1, d) @ X.T).reshape(len(mu), M, n)
            ll -= 0.5 * (b * mu).sum(axis=2)[:, :, None]
            trace = precision.reshape(len(mu), -1) @ T.ravel()        # tr(Λ T), T symmetric
            shared = -0.5 * (trace + n * (logdet + d * np.log(2 * np.pi)))
            return ll, shared + gaussian_log_prior(mu, precision[:, None], logdet[:, None], centre,
                                                   prior_cov, self._kappa, self._nu, True)

        def refit(W):
            """Precision and log-determinant by Woodbury and the determinant lemma: the
            covariance is B, shared, less a rank-M part, so only M x M matrices are inverted."""
            N = W.sum(axis=2) + N_fixed                              # (c, M)
            S = (W.reshape(-1, n) @ X).reshape(len(W), M, d) + S_fixed
            w = N + self._kappa
            mu = (S + self._kappa * centre) / w[:, :, None]
            V = mu @ B_inv                                           # (c, M, D): B^-1 mu_j
            K = -(V @ mu.transpose(0, 2, 1))                         # diag(1/w) - mu B^-1 mu^T
            K[:, diagonal, diagonal] += 1.0 / w
            s = self._nu + N.sum(axis=1)                             # (c,)
            precision = B_inv + V.transpose(0, 2, 1) @ np.linalg.solve(K, V)
            precision *= s[:, None, None]
            logdet = logdet_B + np.log(w).sum(axis=1) + np.linalg.slogdet(K)[1] - d * np.log(s)
            return mu, precision, logdet

        def from_cov(mu, cov):  # the one-step covariances come as one (broadcast) copy per meaning
            return (mu, *linalg.precision_logdet(cov[:, 0]))

        return evaluate, refit, from_cov

    # -- SVM and logistic regression ------------------------------------------------------------

    def _discriminative_scores(self) -> np.ndarray:
        """Algorithm 1 with the scikit-learn model for every class at once, as :func:`fit_em` does
        class by class, sharing the fits.

        A discriminative model sees only the thresholded labels y = argmax W (the paper's hard
        threshold, II-A), so its fit, and hence p(n | z, theta), is a function of y alone:
        classes whose labels coincide, at any EM iteration, share one scikit-learn fit. Each
        distinct label vector of a step is fitted once, all on one precomputed kernel matrix
        (:meth:`learner.models._Discriminative.features`); the E-steps are vectorised over classes.
        """
        from scipy.special import logsumexp

        M = self.n_meanings
        X, X_all = self.signals, self._all_signals()
        fixed_y = self.fixed[1].argmax(axis=1) if self.fixed is not None else np.zeros(0, np.int64)
        z = np.exp(self._log_z.view).transpose(0, 2, 1)               # (C, n, M), as fit_em gets it
        with np.errstate(divide="ignore"):
            log_z = np.log(z)
        fits: dict[bytes, np.ndarray] = {}
        shared = self._new_model()            # what the estimators see (the SVM's kernel), once
        train, test = shared.features(X_all, X_all), shared.features(X, X_all)

        def log_likelihoods(w: np.ndarray) -> np.ndarray:             # (c, n, M) -> (c, n, M)
            labels, inverse = np.unique(w.argmax(axis=2), axis=0, return_inverse=True)
            new = [u for u, y in enumerate(labels) if y.tobytes() not in fits]
            if new:
                full = np.hstack([np.broadcast_to(fixed_y, (len(new), len(fixed_y))), labels[new]])
                ll = shared.log_likelihood_many(X_all, full, X, M, train, test)
                for u, values in zip(new, ll):
                    fits[labels[u].tobytes()] = values
            return np.stack([fits[y.tobytes()] for y in labels])[inverse.ravel()]

        def evidence(ll: np.ndarray, lz: np.ndarray) -> np.ndarray:  # Eq. 2 per class
            return logsumexp(ll + lz, axis=2).sum(axis=1)

        w = normalise(z)  # EM from z each step (the Gaussian alone also tries the previous weights)
        ll = log_likelihoods(w)
        score = evidence(ll, log_z)
        if self.em == "full":
            active = np.arange(len(z))
            for _ in range(self.max_iter):
                a = ll[active] + log_z[active]
                w[active] = np.exp(a - logsumexp(a, axis=2, keepdims=True))   # E-step
                ll[active] = log_likelihoods(w[active])                         # M-step
                new = evidence(ll[active], log_z[active])
                converged = np.abs(new - score[active]) < self.tol
                score[active] = new
                active = active[~converged]
                if not len(active):
                    break
        self._weights.data[:, :, : self.n_learnt] = w.transpose(0, 2, 1)
        self.discriminative_fits_ = len(fits)  # distinct scikit-learn fits this update
        return score
