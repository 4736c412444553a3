"""EM for the Gaussian instruction model over all equivalence classes at once (Algorithm 1,
Eq. 3 and 4, vectorised), and the null hypothesis's score.

Signals arrive relative to an origin (the posterior's first signal), which keeps sums of x x^T
well conditioned; log densities do not depend on it. Two engines give, for a stack of classes:
``refit(W) -> params``, the M-step (Eq. 4) from EM weights W (c, M, n); ``evaluate(*params) ->
(ll, extra)`` such that ll + log z is, up to a term that is the same for every meaning of a
signal, the log of p(n_i | j, theta) z_ij, and the penalised evidence (Eq. 2, 5) is
sum_i logsumexp_j(ll + log z) + extra; and ``from_cov(mu, cov) -> params`` for means and
covariances computed elsewhere (the one-step parameters).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from parlance.learner import linalg
from parlance.learner.engines import gaussian_em, tied_loops
from parlance.learner.engines.tied_loops import solve_and_logdet
from parlance.learner.engines.common import (evidence_and_weights, in_place_evidence,
                                             in_place_evidence_and_weights, logsumexp_meanings,
                                             unambiguous)
from parlance.learner.models.gaussian import gaussian_log_prior, gaussian_params

STARTS = ("z", "unambiguous")
DEFER_FROM = 48   # classes from which EM's scores wait (:mod:`.gaussian_em`)


@dataclass(frozen=True)
class GaussianData:
    """What every class's model is fitted on: the learnt signals ``X`` (n, D) and the reused
    session's labelled ones ``fixed`` ((n_f, D), (n_f, M)) or None, both relative to the origin,
    and the shared prior (centre, covariance, strengths); ``scatter`` is ``X.T @ X`` if the
    caller has it (computed here otherwise: the same numbers)."""

    X: np.ndarray
    fixed: tuple[np.ndarray, np.ndarray] | None
    centre: np.ndarray
    prior_cov: np.ndarray
    kappa: float
    nu: float
    n_meanings: int
    scatter: np.ndarray | None = None


def full_engine(data: GaussianData):
    """One covariance per meaning: log densities and weighted statistics both become one
    product with the quadratic features Phi(x) (P = 1 + D + D(D+1)/2 columns)."""
    phi = linalg.quadratic_features(data.X)  # (n, P)
    d, M = data.X.shape[1], data.n_meanings
    fixed_stats = 0.0
    if data.fixed is not None:
        Xf, Wf = data.fixed
        fixed_stats = Wf.T @ linalg.quadratic_features(Xf)  # (M, P)

    def evaluate(mu, cov, with_prior=True):
        precision, logdet = linalg.precision_logdet(cov)
        theta = linalg.log_density_coefficients(mu, precision, logdet)
        ll = (theta.reshape(-1, theta.shape[-1]) @ phi.T).reshape(len(mu), M, -1)
        if not with_prior:
            return ll, np.zeros(len(mu))
        return ll, gaussian_log_prior(mu, precision, logdet, data.centre, data.prior_cov,
                                      data.kappa, data.nu, False)

    def refit(W):
        st = (W.reshape(-1, W.shape[2]) @ phi).reshape(len(W), M, -1) + fixed_stats
        N, S, SS = linalg.unpack_statistics(st, d)
        return gaussian_params(N, S, SS, data.centre, data.prior_cov, data.kappa, data.nu, False)

    return evaluate, refit, lambda mu, cov: (mu, cov)


def mean_terms(mu: np.ndarray, precision: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Λ mu_j (c, M, D) and mu_j^T Λ mu_j / 2 (c, M, 1): what the tied engine's evaluation needs
    of the parameters alone (kept by a caller that evaluates fixed parameters at every step)."""
    if _loops(mu) and precision.dtype == np.float64 and precision.flags.c_contiguous:
        b = tied_loops.means(mu, precision)
    else:
        b = mu @ precision
    return b, 0.5 * (b * mu).sum(axis=2)[:, :, None]


def _loops(mu: np.ndarray) -> bool:
    """Whether :mod:`.tied_loops` does the small products for these means (c, M, D)."""
    return (mu.dtype == np.float64 and mu.flags.c_contiguous and len(mu) >= 48
            and tied_loops.products_are_numpys(mu.shape[1], mu.shape[2]))


def tied_engine(data: GaussianData):
    """One covariance Σ per class, shared by its meanings (precision Λ = Σ^-1). Then nothing
    needs the quadratic features: log N(x | mu_j, Σ) = x^T Λ mu_j - mu_j^T Λ mu_j / 2 plus a
    part that is the same for every meaning, whose sum over the signals is
    -tr(Λ T)/2 - n log|2 pi Σ|/2 with T = sum_i x_i x_i^T; and as EM weights sum to 1 over
    meanings, the meanings' scatters add up to T less their means' part. An EM iteration
    costs O(c M n D), not O(c M n D^2).

    ``refit(W, included)`` with ``included`` (c, n) fits each class on a subset of the signals
    (theta^0 on the unambiguous steps): the scatter is then each class's own."""
    X, centre, kappa, nu = data.X, data.centre, data.kappa, data.nu
    n, d = X.shape
    M = data.n_meanings
    T = X.T @ X if data.scatter is None else data.scatter
    N_fixed, S_fixed, T_fixed = 0.0, 0.0, 0.0
    if data.fixed is not None:
        Xf, Wf = data.fixed
        N_fixed, S_fixed, T_fixed = Wf.sum(axis=0), Wf.T @ Xf, Xf.T @ Xf
    # What every class's pooled scatter starts from, the prior's and the fixed signals' (D, D):
    # a class's covariance is (B - sum_j w_j mu_j mu_j^T) / s with w_j = N_j + kappa, s = nu + sum N.
    B_prior = nu * data.prior_cov + T_fixed + M * kappa * np.outer(centre, centre)
    kappa_centre, d_log_2pi = kappa * centre, d * np.log(2 * np.pi)
    shared_b: list = []   # B^-1 and log|B|, computed at the first refit (an evaluation needs neither)

    psi = data.prior_cov
    psi_sizes: list = []   # Psi's least eigenvalue and norm, for the first deferred evaluation

    def evaluate(mu, precision, logdet, with_prior=True, means=None, first=0, deferred=False):
        """(ll, extra) as the module says, for mu (c, M, D), precision (c, D, D), logdet (c,).
        ``means``: :func:`mean_terms` of them if the caller keeps it; ``first``: ll of the
        signals from that one on only (the shared part is of them all); ``deferred``: (ll,
        extra as (estimate, magnitude, exact(rows))) for :func:`.gaussian_em.deferred`."""
        b, half = mean_terms(mu, precision) if means is None else means
        ll = (b.reshape(-1, d) @ X[first:].T).reshape(len(mu), M, n - first)
        ll -= half
        trace = precision.reshape(len(mu), -1) @ T.ravel()        # tr(Λ T), T symmetric
        shared = -0.5 * (trace + n * (logdet + d_log_2pi))
        if not with_prior:
            return ll, shared
        exact = lambda rows: shared[rows] + gaussian_log_prior(
            mu[rows], precision[rows][:, None], logdet[rows][:, None], centre, psi, kappa, nu, True)
        if deferred and not psi_sizes:
            psi_sizes.extend((np.linalg.eigvalsh(psi)[0], np.sqrt((psi * psi).sum())))
        if not deferred or not psi_sizes[0] > 0:
            return ll, exact(slice(None))
        return ll, (*_prior_estimate(mu, precision, logdet, b, shared), exact)

    def _prior_estimate(mu, precision, logdet, b, shared):
        """shared + the prior by cheaper products, (mu - m0)^T Λ as b - m0^T Λ and tr(Λ Psi)
        as one product, and a magnitude: it and the exact prior are within (2D + 4) eps of
        kappa / 2 tr(Λ) sum_j (|mu_j| + |m0|)^2 and (D^2 + 9) eps of nu / 2 tr(Λ) |Psi| of
        the true value, where tr(Λ) <= tr(Λ Psi) / (Psi's least eigenvalue)."""
        r = mu - centre
        means = (b - (centre @ precision)[:, None, :]) * r       # (mu_j - m0)^T Λ, times mu_j - m0
        means = -0.5 * kappa * means.sum(axis=(1, 2))
        tr_psi = precision.reshape(len(mu), -1) @ psi.ravel()
        covariances = -0.5 * nu * (logdet + tr_psi)
        size = (np.abs(mu).max() + np.abs(centre).max()) ** 2 * d * M
        psi_least, psi_norm = psi_sizes
        tr_precision = np.abs(tr_psi) * (1.0 / psi_least)
        magnitude = tr_precision * ((2 * d + 4) * 0.5 * kappa * size + 409 * 0.5 * nu * psi_norm)
        magnitude += np.abs(shared) + np.abs(means) + np.abs(covariances)
        return shared + (means + covariances), magnitude

    def refit(W, included=None):
        """Precision and log-determinant by Woodbury and the determinant lemma: the
        covariance is B, shared, less a rank-M part, so only M x M matrices are inverted."""
        N = W.sum(axis=2)                                        # (c, M)
        S = (W.reshape(-1, n) @ X).reshape(len(W), M, d)
        if data.fixed is not None:
            N += N_fixed
            S += S_fixed
        w = N + kappa
        S += kappa_centre
        mu = np.divide(S, w[:, :, None], out=S)
        if included is None:
            if not shared_b:
                shared_b.extend(linalg.precision_logdet(B_prior + T))
            inv, logdet_b = shared_b
        else:  # each class's own scatter: T less that of the signals it leaves out (few)
            from scipy import sparse

            left_out = sparse.csr_matrix(~included)
            outer = (X[:, :, None] * X[:, None, :]).reshape(n, d * d)
            scatter = T - (left_out @ outer).reshape(len(W), d, d)
            inv, logdet_b = linalg.precision_logdet(B_prior + scatter)
        if inv.ndim == 2:   # B shared: one product for every class (the same numbers)
            V = (mu.reshape(-1, d) @ inv).reshape(mu.shape)      # (c, M, D): B^-1 mu_j
        else:
            V = mu @ inv
        s = nu + N.sum(axis=1)                                   # (c,)
        if inv.ndim == 2 and _loops(mu):   # the rest in one loop (tied_loops: the same numbers)
            done = tied_loops.woodbury(V, mu, w, inv, s)
            if done is not None:
                return mu, done[0], logdet_b + np.log(w).sum(axis=1) + done[1] - d * np.log(s)
        K = np.negative(V @ mu.transpose(0, 2, 1))               # diag(1/w) - mu B^-1 mu^T
        K.reshape(len(K), M * M)[:, :: M + 1] += 1.0 / w         # its diagonal
        solved, logdet_k = solve_and_logdet(K, V)
        precision = np.matmul(V.transpose(0, 2, 1), solved)
        precision += inv                                         # inv + (...): the same sums
        precision *= s[:, None, None]
        logdet = logdet_b + np.log(w).sum(axis=1) + logdet_k - d * np.log(s)
        return mu, precision, logdet

    def from_cov(mu, cov):  # the one-step covariances come as one (broadcast) copy per meaning
        return (mu, *linalg.precision_logdet(cov[:, 0]))

    return evaluate, refit, from_cov


def start_weights(log_z: np.ndarray) -> np.ndarray:
    """z normalised per signal (c, M, n), what theta^0 is fitted on; any weights where a class
    finds a step impossible. Each signal's column depends on its own log z alone, so a caller
    may keep the columns of earlier signals (:class:`learner.posterior.batch.Starts`)."""
    with np.errstate(invalid="ignore"):
        from_z = np.exp(log_z - logsumexp_meanings(log_z)[:, None, :])
    return np.nan_to_num(from_z, nan=1.0 / log_z.shape[1])


def start_included(log_z: np.ndarray) -> np.ndarray:
    """(c, n) the steps whose z names one meaning, those theta^0 is fitted on with
    ``start="unambiguous"`` (column by column, as :func:`start_weights`)."""
    return unambiguous(np.exp(log_z), axis=1)


def em_scores(data: GaussianData, log_z: np.ndarray, weights: np.ndarray, *, tied: bool,
              start: str = "z", warm: bool = False, tol: float = 1e-3, max_iter: int = 5,
              starts: tuple | None = None) -> tuple[np.ndarray, np.ndarray, list[int], tuple]:
    """Penalised log evidence per class after EM (Algorithm 1), p(meaning | signal) under each
    class's final model (c, M, n), the active classes per iteration, and each class's final
    parameters (the engine's tuple, for :func:`window_scores`). ``log_z`` (c, M, n);
    ``weights`` (c, M, n) holds the previous step's EM weights (used when ``warm``) and
    receives those this step's model was fitted on.

    ``start="z"`` fits theta^0 on z (Algorithm 2); ``"unambiguous"`` fits it on the steps whose
    z names one meaning only, so that the first E-step labels the split steps from what the
    other steps taught (a class with no such step starts from the prior). With ``warm`` the
    previous weights are tried too, and the better start kept. ``starts`` is
    (:func:`start_weights`, :func:`start_included` or None) of ``log_z`` if the caller keeps
    them (read, never written). The iterations are :mod:`.gaussian_em`'s.
    """
    if start not in STARTS:
        raise ValueError(f"unknown EM start '{start}': use {' or '.join(STARTS)}")
    evaluate, refit, _ = (tied_engine if tied else full_engine)(data)
    # the tied engine's scores may wait (not to compare starts; for a few classes it costs more)
    deferrable = tied and not warm and len(log_z) >= DEFER_FROM
    M, d = data.n_meanings, data.X.shape[1]

    def fit_and_score(W, lz, final=True, included=None):  # M-step on W; the next weights; the score
        params = refit(W) if included is None else refit(W, included)
        if final or not deferrable:
            ll, log_prior = evaluate(*params)
            evidence, weights_next, _ = in_place_evidence_and_weights(np.add(ll, lz, out=ll))
            return weights_next, gaussian_em.Score(evidence + log_prior), params
        ll, log_prior = evaluate(*params, deferred=True)
        evidence, weights_next, parts = in_place_evidence_and_weights(np.add(ll, lz, out=ll),
                                                                      exact=False)
        if parts is None:   # a signal impossible somewhere: the exact score
            return weights_next, gaussian_em.Score(evidence + log_prior[2](slice(None))), params
        return weights_next, gaussian_em.deferred(*parts, log_prior, M), params

    from_z, included = (None, None) if starts is None else starts
    if from_z is None:
        from_z = start_weights(log_z)
    elif warm:
        from_z = from_z.copy()
    final = max_iter == 0
    if start == "unambiguous":
        if included is None:
            included = start_included(log_z)                     # (c, n)
        initial = from_z * included[:, None, :]
        if tied:
            nxt, score, params = fit_and_score(initial, log_z, final, included)
        else:  # the quadratic features take the subset through the weights alone
            nxt, score, params = fit_and_score(initial, log_z, final)
    else:
        nxt, score, params = fit_and_score(from_z, log_z, final)
    if warm:   # exact scores (not deferrable)
        nxt_w, score_w, params_w = fit_and_score(weights, log_z)
        better = score_w.estimate > score.estimate
        nxt[better], score.estimate[better] = nxt_w[better], score_w.estimate[better]
        for p, p_w in zip(params, params_w):
            p[better] = p_w[better]
        from_z[better] = weights[better]
    weights[:] = from_z
    score = score.settled()
    active = np.flatnonzero(np.isfinite(score.estimate))
    if len(active) == len(score.estimate):   # every class iterates until one converges: no indexing
        return gaussian_em.every(fit_and_score, log_z, weights, nxt, score, params, tol, max_iter)
    meanings = nxt.copy()                      # p(meaning | signal) under the model as it stands
    return gaussian_em.some(fit_and_score, log_z, weights, meanings, nxt[active],
                            score.estimate.copy(), score.take(active), params, active, tol,
                            max_iter, [])


def window_scores(data: GaussianData, params: tuple, log_z: np.ndarray, tied: bool,
                  means: tuple | None = None, kept: np.ndarray | None = None):
    """What the signals ``data.X`` add to each class's evidence under fixed parameters (no
    refit, no prior: the prior was counted where the parameters were fitted), a function
    giving their p(meaning | signal) (c, M, w) when asked, and each signal's log evidence
    (c, w) to keep (None with one signal or untied covariances). With the parameters fitted on
    the earlier signals, the evidence up to now is a lower bound of what EM would reach (EM
    could only raise it).

    A caller that scores the same parameters as signals arrive keeps ``means``
    (:func:`mean_terms`) and ``kept``, the per-signal log evidence of the first signals from
    an earlier call: only the later ones are evaluated, by the same operations, so the sum is
    the same bit for bit. (BLAS gives a column of a product the same whatever the number of
    columns, but a one-column product goes another way: at least two are evaluated, and the
    one signal of a window of one is not kept; tests/learner/test_engine_speed.py.)"""
    evaluate, _, _ = (tied_engine if tied else full_engine)(data)
    w = len(data.X)
    if not tied:
        ll, shared = evaluate(*params, with_prior=False)
        log_evidence, meanings, _ = in_place_evidence(np.add(ll, log_z, out=ll))
        return log_evidence.sum(axis=1) + shared, meanings, None
    first = 0 if kept is None or w < 2 else min(kept.shape[1], w - 2)
    ll, shared = evaluate(*params, with_prior=False, means=means, first=first)
    log_evidence, meanings, _ = in_place_evidence(np.add(ll, log_z[:, :, first:], out=ll))
    if first:  # the weights of every signal, when asked, by the whole window's evaluation
        log_evidence = np.concatenate([kept[:, :first], log_evidence], axis=1)

        def meanings():
            return window_scores(data, params, log_z, tied, means)[1]()

    return log_evidence.sum(axis=1) + shared, meanings, log_evidence if w >= 2 else None


def one_step_scores(data: GaussianData, log_z: np.ndarray, mu: np.ndarray, cov: np.ndarray,
                    tied: bool) -> tuple[np.ndarray, np.ndarray]:
    """The paper's one step: the penalised evidence of parameters fitted once from z, and
    p(meaning | signal) under them."""
    evaluate, _, from_cov = (tied_engine if tied else full_engine)(data)
    ll, log_prior = evaluate(*from_cov(mu, cov))
    log_evidence, meanings = evidence_and_weights(ll + log_z)
    return log_evidence.sum(axis=1) + log_prior, meanings


def warm_up() -> None:
    """Load (or compile) the engine's compiled loops (the two-meaning E-step, :mod:`.tied_loops`)
    now, not at the first answer (:func:`.reliability.warm_up`): a stack large enough for them."""
    d = 20   # the features' (speech.features.N_BASE): tied_loops checks its products once per D
    X = np.vstack([np.eye(d), -np.eye(d)])
    log_z = np.log(np.full((DEFER_FROM, 2, 2 * d), 0.5))
    em_scores(GaussianData(X, None, np.zeros(d), np.eye(d), 0.01, 1.0, 2), log_z,
              np.empty(log_z.shape), tied=True, max_iter=2)


def null_score(data: GaussianData) -> float:
    """The null hypothesis (the signals carry no meaning): one Gaussian for every signal, fitted
    and scored as a one-meaning instruction model with the same prior (penalised evidence)."""
    X = data.X
    n, d = X.shape
    N, S, SS = float(n), X.sum(axis=0), X.T @ X if data.scatter is None else data.scatter
    if data.fixed is not None:
        Xf = data.fixed[0]
        N, S, SS = N + len(Xf), S + Xf.sum(axis=0), SS + Xf.T @ Xf
    mu, cov = gaussian_params(np.array([N]), S[None, :], SS[None, :, :], data.centre,
                              data.prior_cov, data.kappa, data.nu, True)
    precision, logdet = linalg.precision_logdet(cov[0])
    r = X - mu[0]
    ll = -0.5 * (np.einsum("id,de,ie->i", r, precision, r) + logdet + d * np.log(2 * np.pi))
    prior = gaussian_log_prior(mu, precision[None], np.array([logdet]), data.centre,
                               data.prior_cov, data.kappa, data.nu, True)
    return float(ll.sum() + prior)
