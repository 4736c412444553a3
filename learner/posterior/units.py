"""The word-units score (``score="units"``): a meaning is a mixture of word units.

Issue 20, item 4. One Gaussian per meaning does not describe a meaning said with six words: a
wrong labelling regroups the twelve words into two groups one Gaussian each fits better
(docs/design.md, "Six words per meaning"). Here the signals are first grouped into *units*
without any label (:class:`WordUnits`: a Gaussian mixture with one covariance, the number of
units by BIC), the same units for every hypothesis and the null; a hypothesis then only says
which meaning each step had (its z) and models p(unit | meaning) = pi_j, a categorical whose
symmetric Dirichlet prior is integrated out. Each learnt signal is scored prequentially, by the
counts of the signals before it:

    log L_k = sum_i log sum_j z_ij^k sum_u p(n_i | u) pi_ju^k(< i) / p(n_i),

with p(n_i) the units' mixture density, which every hypothesis shares, and pi(< i) the
Dirichlet-multinomial predictive of the soft counts (each earlier signal counted by its joint
posterior over (meaning, unit) when it was scored). The null ("the words mean nothing") is one
categorical for all signals, scored the same way, so a labelling gains only by predicting the
units of the signals it has not seen yet: no penalty, fair between 2 and 4 meanings, and words
that all sound the same are one unit, where every hypothesis scores exactly the null's 0.

The units move as signals arrive (warm-started EM; a split, a merge and now and then a restart
tried, kept if BIC rises). A signal is scored when it comes, under the units as they are then;
when they change (a unit more or less, or every REFRESH signals) the whole sum is scored again
under the new ones. Either way it happens in ``add_step``: the score is a function of the steps.

The gate (``LearnerConfig.units_gate``, with the plug-in EM score): one Gaussian a meaning is the
sharper model while a meaning is one word, the units are the right one when it is several. The
units are kept beside the plug-in EM (updated every few signals while the gate is closed), and
the belief is the units' while the signals fall in more than ``units_gate`` units a meaning
(docs/results/calibration/gate).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import solve_triangular

from parlance.learner.models import gaussian_prior

DIRICHLET = 0.1    # the symmetric Dirichlet's pseudo-count of each unit, per meaning (fixed histories: 0.1 over 0.5, 1)
COV_WEIGHT = 22.0  # pseudo-signals of the units' covariance prior (D + 2 for 20 features)
COV_FLOOR = 0.01   # and a floor: this share of the pooled covariance of all signals (models.gaussian_prior)
EM_ITER, MOVE_ITER, TOL = 6, 5, 1e-6
RESTART_EVERY = 5  # signals between fresh k-means++ starts
MIN_COUNT = 2.0    # signals a unit needs (soft count)
REFRESH = 10       # signals between rescoring every signal under the units as they are
PENALTY = 1.0      # times BIC's 1/2 k log n (0.5 and 0.3 split noise and a single word into 13-27 units)
GATE_EVERY, GATE_SHARE = 5, 40   # gated and closed: the units are brought up to date every
                                 # max(GATE_EVERY, n // GATE_SHARE) signals (an update costs O(n))


class WordUnits:
    """Units shared by every hypothesis: a Gaussian mixture with one (tied) covariance over the
    learnt signals, no labels. Advanced once per signal count (:meth:`update`), warm-started
    from the last count's units, so it is a function of the signals in the order they came."""

    def __init__(self):
        self.n = 0
        self.means = self.log_weights = self.chol = None
        self._data = self._prior = None
        self.changed_at = 0               # the signal count at which the units last changed

    @property
    def n_units(self) -> int:
        return 0 if self.means is None else len(self.means)

    def update(self, X: np.ndarray) -> None:
        """Bring the units to the signals ``X`` (the first ``self.n`` of which they have seen)."""
        if len(X) == self.n and self.means is not None:
            return
        self._data, self.n = X, len(X)
        self._centre = X.mean(axis=0)
        Xc = X - self._centre
        self._gram = Xc.T @ Xc
        if self._prior is None or self.n < 20 or self.n % RESTART_EVERY == 0:  # O(n^2 D): not every signal
            self._prior = local_covariance(X)
        if self.means is None:
            self.means, self.log_weights = X[:1].copy(), np.zeros(1)
        params = self._em(self.means, self.log_weights, EM_ITER)
        best = self._bic(params)
        if self.n % RESTART_EVERY == 0:  # BIC is not unimodal in K: greedy moves alone get stuck
            for k in sorted({len(params[0]) + 2, 2 * len(params[0]) + 1}):
                if k <= self.n // 2:
                    trial = self._em(*self._seeded(k, params[2]), EM_ITER)
                    score = self._bic(trial)
                    if score > best:
                        params, best = trial, score
        for moves in ((self._split, self._split_worst), (self._merge,)):
            for move in moves:  # the first of a group that raises BIC is taken
                trial = move(params)
                if trial is None:
                    continue
                trial = self._em(trial[0], trial[1], MOVE_ITER)
                score = self._bic(trial)
                if score > best:
                    params, best = trial, score
                    break
        if len(params[0]) != self.n_units or self.n % REFRESH == 0:
            self.changed_at = self.n   # the scores are recomputed under the new units
        self.means, self.log_weights, self.chol = params[0], params[1], params[2]

    # -- EM with one covariance -----------------------------------------------------------------

    def _log_densities(self, means, chol) -> np.ndarray:
        """(n, U) log N(x_i; mu_u, Sigma)."""
        X = self._data
        d = X.shape[1]
        inv = solve_triangular(chol, np.eye(d), lower=True)
        W, M = X @ inv.T, means @ inv.T
        maha = np.maximum((W ** 2).sum(axis=1)[:, None] + (M ** 2).sum(axis=1)[None] - 2 * W @ M.T, 0.0)
        logdet = 2.0 * np.log(np.diag(chol)).sum()
        return -0.5 * (maha + logdet + d * np.log(2 * np.pi))

    def _m_step(self, resp):
        X = self._data
        n, d = X.shape
        counts = resp.sum(axis=0)
        keep = counts >= min(MIN_COUNT, counts.max())  # a unit of one signal shrinks the covariance
        resp = resp[:, keep]                           # onto nothing: degenerate
        total = resp.sum(axis=1, keepdims=True)
        resp = np.where(total > 0, resp / np.where(total > 0, total, 1.0), 1.0 / resp.shape[1])
        counts = resp.sum(axis=0)
        means = resp.T @ X / counts[:, None]
        Mc = means - self._centre
        scatter = self._gram - (Mc * counts[:, None]).T @ Mc  # sum_iu r_iu (x_i - mu_u)(x_i - mu_u)^T
        cov = (scatter + COV_WEIGHT * self._prior) / (n + COV_WEIGHT)
        return means, np.log(counts / n), np.linalg.cholesky(cov)

    def _e_step(self, means, log_weights, chol):
        joint = self._log_densities(means, chol) + log_weights
        top = joint.max(axis=1, keepdims=True)
        log_mix = np.log(np.exp(joint - top).sum(axis=1, keepdims=True)) + top
        return np.exp(joint - log_mix), float(log_mix.sum())

    def _em(self, means, log_weights, iterations):
        """EM from these means and weights (the covariance is refitted first, from them)."""
        chol = self._cholesky_from(means)
        last = -np.inf
        for _ in range(iterations):
            resp, ll = self._e_step(means, log_weights, chol)
            means, log_weights, chol = self._m_step(resp)
            if ll - last < TOL * max(1.0, abs(ll)):
                break
            last = ll
        _, ll = self._e_step(means, log_weights, chol)
        return means, log_weights, chol, ll

    def _cholesky_from(self, means):
        """The covariance of the signals about their nearest mean (Euclidean), with the prior."""
        X = self._data
        nearest = ((X[:, None, :] - means[None]) ** 2).sum(axis=2).argmin(axis=1)
        R = X - means[nearest]
        cov = (R.T @ R + COV_WEIGHT * self._prior) / (len(X) + COV_WEIGHT)
        return np.linalg.cholesky(cov)

    def _bic(self, params) -> float:
        means, _, _, ll = params
        k = len(means) * (self._data.shape[1] + 1) - 1
        return ll - PENALTY * 0.5 * k * np.log(max(self.n, 2))

    def _seeded(self, k: int, chol):
        """k-means++ centres in the current covariance's metric, seeded by the signal count."""
        X = self._data
        W = np.linalg.solve(chol, X.T).T
        rng = np.random.default_rng(self.n)
        centres = [int(rng.integers(len(X)))]
        d2 = ((W - W[centres[0]]) ** 2).sum(axis=1)
        for _ in range(k - 1):
            centres.append(int(rng.choice(len(X), p=d2 / d2.sum())) if d2.sum() > 0 else 0)
            d2 = np.minimum(d2, ((W - W[centres[-1]]) ** 2).sum(axis=1))
        for _ in range(5):  # a few Lloyd iterations
            C = W[centres] if isinstance(centres, list) else centres
            own = ((W[:, None] - C[None]) ** 2).sum(axis=2).argmin(axis=1)
            centres = np.array([W[own == u].mean(axis=0) if (own == u).any() else C[u] for u in range(k)])
        counts = np.bincount(own, minlength=k) + 1e-3
        return centres @ chol.T, np.log(counts / counts.sum())

    def _split(self, params):
        """The unit whose signals spread most, halved along its widest direction."""
        means, log_weights, chol, _ = params
        if self.n < 2:
            return None
        X = self._data
        resp, _ = self._e_step(means, log_weights, chol)
        own = resp.argmax(axis=1)
        spread = [((X[own == u] - means[u]) ** 2).sum() for u in range(len(means))]
        u = int(np.argmax(spread))
        R = X[own == u] - means[u]
        if len(R) < 2:
            return None
        axis = np.linalg.svd(R, full_matrices=False)[2][0]
        side = R @ axis > 0
        if side.all() or not side.any():
            return None
        halves = [X[own == u][side].mean(axis=0), X[own == u][~side].mean(axis=0)]
        w = np.exp(log_weights)
        rest = [k for k in range(len(means)) if k != u]
        return (np.vstack([means[rest], *halves]),
                np.log(np.append(w[rest], [w[u] * side.mean(), w[u] * (1 - side.mean())])))

    def _split_worst(self, params):
        """A new unit at the signal the mixture explains worst."""
        means, log_weights, chol, _ = params
        joint = self._log_densities(means, chol) + log_weights
        worst = int(joint.max(axis=1).argmin())
        if self.n < 2:
            return None
        w = np.exp(log_weights) * (1 - 1.0 / self.n)
        return (np.vstack([means, self._data[worst]]),
                np.log(np.append(w, 1.0 / self.n)))

    def _merge(self, params):
        """The two units whose means are closest (in the covariance's metric) as one."""
        means, log_weights, chol, _ = params
        if len(means) < 2:
            return None
        white = np.linalg.solve(chol, means.T).T
        dist = ((white[:, None] - white[None]) ** 2).sum(axis=2)
        dist[np.diag_indices(len(means))] = np.inf
        a, b = np.unravel_index(int(dist.argmin()), dist.shape)
        w = np.exp(log_weights)
        merged = (w[a] * means[a] + w[b] * means[b]) / (w[a] + w[b])
        rest = [u for u in range(len(means)) if u not in (a, b)]
        return (np.vstack([means[rest], merged]),
                np.log(np.append(w[rest], w[a] + w[b])))

    # -- what the score reads -------------------------------------------------------------------

    def likelihoods(self, rows: slice = slice(None)) -> np.ndarray:
        """(rows, U) p(n_i | u) / p(n_i), p(n_i) the units' mixture density (shared by every
        hypothesis and the null, so it cancels), under the units as they are now."""
        X, self._data = self._data, self._data[rows]
        try:
            dens = self._log_densities(self.means, self.chol)
        finally:
            self._data = X
        joint = dens + self.log_weights
        top = joint.max(axis=1, keepdims=True)
        log_mix = np.log(np.exp(joint - top).sum(axis=1, keepdims=True)) + top
        return np.exp(dens - log_mix)


def local_covariance(X: np.ndarray) -> np.ndarray:
    """The covariance prior's scale: half the covariance of the differences between each signal
    and its nearest neighbour (in the pooled covariance's metric), plus the pooled prior's floor.
    Without labels this is the spread *within* a word once each word has been said twice (the
    pooled covariance, which holds the spread between words, would hide every word until n >> D),
    and for words that all sound the same it stays near the pooled spread, so noise is not split."""
    mean, pooled = gaussian_prior(X)
    floor = COV_FLOOR * pooled
    if len(X) < 3:
        return pooled
    W = np.linalg.solve(np.linalg.cholesky(pooled), (X - mean).T).T
    sq = (W ** 2).sum(axis=1)
    d2 = sq[:, None] + sq[None] - 2 * W @ W.T   # (n, n), not (n, n, D): 8 MB at n = 1000
    d2[np.diag_indices(len(X))] = np.inf
    diff = X - X[d2.argmin(axis=1)]
    return 0.5 * diff.T @ diff / len(X) + floor


def sequential_scores(L: np.ndarray, log_z: np.ndarray, a: float | None = None, state=None):
    """Per class, sum_i log sum_j z_ij sum_u L_iu pi_ju(< i), ``L`` (n, U), ``log_z`` (C, M, n):
    the Dirichlet-multinomial predictive of each class's soft counts before signal i. ``state``:
    the (counts, totals, sums) of the signals before these, to go on from; returned as the second
    value when given (the first is the sums)."""
    a = DIRICHLET if a is None else a
    C, M, n = log_z.shape
    U = L.shape[1]
    z = np.exp(log_z)
    counts, totals, out = (np.zeros((C, M, U)), np.zeros((C, M, 1)), np.zeros(C))
    if state is not None:
        counts, totals, out = (s.copy() for s in state)
    for i in range(n):
        pred = (counts + a) / (totals + U * a)
        joint = z[:, :, i, None] * pred * L[i]          # (C, M, U): p(meaning, unit, n_i) / p(n_i)
        total = joint.sum(axis=(1, 2))
        with np.errstate(divide="ignore", invalid="ignore"):
            out += np.log(total)
            post = np.where(total[:, None, None] > 0, joint / total[:, None, None], 0.0)
        counts += post
        totals += post.sum(axis=2, keepdims=True)
    return out if state is None else (out, (counts, totals, out))


class UnitsScore:
    """Per class the units' log score and the null's, kept as the signals come: a signal is
    scored at once under the units as they are then, and when the units change (a unit more or
    less, or every REFRESH signals) the whole sum is scored again under the new ones, so the
    score is a function of the steps at O(C M U) a signal and O(n C M U) a refresh.
    :class:`learner.frame_posterior.FramePosterior` gives every frame one :class:`WordUnits`."""

    def __init__(self, null: bool, gate: float | None = None):
        self.null, self.gate = null, gate   # gate: scores only while there are more units (units_gate)
        self.units = WordUnits()
        self._log_z = np.zeros((1, 1, 0))   # (C, M, n): every learnt signal's log z, per class
        self._state = self._null = None      # (counts, totals, sums) per class; the null's

    @property
    def open(self) -> bool:
        """Whether the units score: ungated, or the signals fall in more units than ``gate``
        (LearnerConfig.units_gate: several words a meaning, which one Gaussian a meaning misreads)."""
        return self.gate is None or self.units.n_units > self.gate

    def take(self, parent: np.ndarray) -> None:
        self._log_z = self._log_z[parent]
        if self._state is not None:
            self._state = tuple(s[parent] for s in self._state)

    def add(self, x, z, stats, earlier) -> None:
        """Score the new learnt signal ``x`` (its z per class (C, M)); PrequentialScore's interface.
        Gated and closed, nothing is scored and the units are updated on a schedule; once open,
        the whole sum is scored under the units as they are."""
        n = 1 if earlier is None else len(earlier) + 1
        if self.open or self.units.means is None or n % max(GATE_EVERY, n // GATE_SHARE) == 0:
            self.units.update(x[None] if earlier is None else np.vstack([earlier, x[None]]))
        with np.errstate(divide="ignore"):
            column = np.log(z)[:, :, None]
        if self._log_z.shape[1] != column.shape[1]:
            self._log_z = np.zeros((len(z), column.shape[1], 0))
        self._log_z = np.concatenate([self._log_z, column], axis=2)
        if not self.open:
            self._state = self._null = None
            return
        if self._state is None or self.units.changed_at == n:
            rows, self._state, self._null = slice(None), None, None
        else:
            rows = slice(n - 1, n)
        L = self.units.likelihoods(rows)
        log_z = self._log_z[:, :, rows]
        self._state = sequential_scores(L, log_z, state=self._state or _empty(log_z, L))[1]
        self._null = sequential_scores(L, np.zeros((1, 1, len(L))), state=self._null or _empty(
            np.zeros((1, 1, 0)), L))[1]

    def scores(self, signals: np.ndarray, log_z: np.ndarray) -> tuple[np.ndarray, float]:
        """(per class log L_k, the null's), both relative to the units' mixture density."""
        if self.units.n != len(signals) or self._log_z.shape[2] != len(signals):
            raise RuntimeError("the units score must see every learnt signal as it comes (add)")
        return self._state[2], (float(self._null[2][0]) if self.null else 0.0)


def _empty(log_z: np.ndarray, L: np.ndarray):
    C, M, _ = log_z.shape
    return np.zeros((C, M, L.shape[1])), np.zeros((C, M, 1)), np.zeros(C)
