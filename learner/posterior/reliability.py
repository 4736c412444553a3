"""The teacher's reliability: how often their answers contradict the task.

The frames assume a teacher who means something else than the task implies with a fixed
probability alpha (Eq. 2, 5), and Eq. 6 a button that shows another meaning with a fixed
``button_error``. Here each rate r has a Beta prior of mean the configured rate and
``strength`` pseudo-answers (a, b); per hypothesis xi_k its posterior is

    Beta(a + D_k, b + A_k),   p(answers | xi_k) = B(a + D_k, b + A_k) / B(a, b)

with D_k and A_k the answers that contradict and agree with xi_k. Two rates:

* **buttons** (``button_error``): a button pressed alone shows its meaning, so D_k counts
  exactly the presses that contradict xi_k and the integral is exact. (A button pressed with
  a word keeps Eq. 6.)
* **words** (alpha): a word's meaning is not seen, so D_k is the expected count, each word's
  probability of contradicting xi_k under that hypothesis's instruction model. Integrated out
  (``learn_reliability``), the score is the variational bound with q(meanings) q(alpha):
  each word's probability is reweighted by exp E_q[log alpha] (and its complement), and
  q(alpha) = Beta(a + D, b + A) (:func:`variational_words`), starting from the fixed-alpha
  weights, so the bound only rises; far below the best a class keeps that start.

By default the score keeps the fixed rates (learning them there was measured slower and no
better: docs/results/reliability) and the same counts only say what the robot believes of the
teacher: the share of answers that agree with the task (the Beta posterior mean), and per step
the probability that the answer was a mistake. Everything here is computed from the steps
when asked (:meth:`AnswerCounts.counts`), so a session that never asks pays nothing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import betaln, digamma, expit, rel_entr

from parlance.learner.engines import gaussian, gaussian_few
from parlance.learner.frames import Frame

FOCUS_NATS = 30.0   # classes within this of the best run the variational iterations
MAX_ITER = 50
TOL = 1e-6          # on the expected count of contradicting words
REPORT_MASS = 1e-3  # classes holding this much of the belief are read with converged EM,
REPORT_CLASSES = 16 # at most this many (the most likely): a spread belief would make it all
REPORT_ITERATE = 1e-6  # what the robot reports iterates alpha's q for the classes holding this
REPORT_TAIL = 1e-6  # and leaves out the least likely classes that hold this much together


@dataclass(frozen=True)
class Reliability:
    """The robot's belief in this teacher, mixed over its belief in the task.

    ``agreement``: the share of the answers that agree with the task (words and buttons);
    ``word_error`` and ``button_error``: the believed rates at which a word's meaning and a
    button pressed alone contradict the task; ``words`` and ``buttons``: the answers counted."""

    agreement: float
    word_error: float
    button_error: float
    words: int
    buttons: int


@dataclass
class Counts:
    """Per class (C,), what the steps say of the task: the learnt words' contradicting meanings
    (C, M, n) and their p(contradicts) under z alone (C, n), the words a frozen model reads
    (C, r), the words counted, and the buttons pressed alone (contradicting, counted, z's share
    of the press and its Eq. 6 evidence)."""

    disagree: np.ndarray
    null_p: np.ndarray
    read_p: np.ndarray
    word_n: np.ndarray
    button_d: np.ndarray
    button_n: np.ndarray
    button_offset: np.ndarray
    button_log: np.ndarray
    read_steps: list[int]
    button_steps: list[tuple[int, int]]


@dataclass
class WordRates:
    """Per class, with meaningful signals and without: the expected words that contradict the
    task (after the variational iterations), the words counted, and what learning alpha and
    button_error adds to the log evidence."""

    d: np.ndarray
    d_null: np.ndarray
    n: np.ndarray
    correction: np.ndarray
    correction_null: np.ndarray


def report_classes(mass: np.ndarray) -> np.ndarray:
    """The classes whose words the robot reports from converged EM, by their mass (C,)."""
    top = np.argsort(-mass, kind="stable")[:REPORT_CLASSES]
    return np.sort(top[mass[top] >= REPORT_MASS])


def report_rows(*masses: np.ndarray) -> np.ndarray:
    """The classes a report reads (sorted): all but the least likely, which hold less than
    REPORT_TAIL of each of ``masses`` (C,) together. Every reported number mixes values in
    [0, 1] (a rate, a probability) over the classes, so the left out move it by REPORT_TAIL at
    most; a confident belief leaves a class or two (of hundreds) to count and iterate."""
    least = REPORT_TAIL / len(masses[0])   # the left out hold less than this each
    keep = masses[0] >= least
    for mass in masses[1:]:
        keep |= mass >= least
    return np.flatnonzero(keep)


def report_masses(mass: np.ndarray, mass_null: np.ndarray) -> tuple[np.ndarray, tuple, tuple]:
    """(the classes a report reads, their masses (meaningful, meaningless) in the belief, those
    the rates are mixed over: given that the signals mean something, unless sure either way)."""
    believed = ((mass / mass.sum(), np.zeros_like(mass_null))
                if mass.sum() > 0 and mass_null.sum() > 0 else (mass, mass_null))
    rows = report_rows(mass + mass_null, believed[0] + believed[1])
    return rows, (mass[rows], mass_null[rows]), (believed[0][rows], believed[1][rows])


@dataclass
class Report:
    """What a report reads, for its classes ``rows`` alone (:func:`report_rows`): the counts, the
    words' meanings (None: z alone), the masses (meaningful, meaningless) of the belief and
    those the rates are mixed over (:meth:`.TaskPosterior.reliability`)."""

    rows: np.ndarray
    counts: Counts
    meanings: np.ndarray | None
    joint: tuple[np.ndarray, np.ndarray]
    believed: tuple[np.ndarray, np.ndarray]


def believed_words(p: np.ndarray, n: np.ndarray, prior: tuple[float, float], alpha: float,
                   active: np.ndarray) -> np.ndarray:
    """:func:`variational_words`' D alone, for a report: its iterations compiled (numba, as
    :mod:`.engines.gaussian_few`), the same numbers to rounding."""
    p = np.clip(p, 0.0, 1.0)
    d = p.sum(axis=1)
    if active.any():
        pa = p[active]
        with np.errstate(divide="ignore"):
            logit = np.log(pa) - np.log1p(-pa)
        d[active] = gaussian_few.compiled(_words, _digamma)(
            np.ascontiguousarray(logit), d[active], n[active].astype(float), float(prior[0]),
            float(prior[1]), float(np.log(alpha) - np.log1p(-alpha)), TOL, MAX_ITER)
    return d


def warm_up() -> None:
    """Load (or compile) the report's loops now, not at the first report (numba's import and
    cache load take ~1 s, a compilation ~10 s): the server calls this at start-up."""
    gaussian_few.warm_up()
    gaussian.warm_up()   # and the score's (the engine's E-step and small products)
    believed_words(np.full((1, 2), 0.5), np.array([2.0]), (1.0, 9.0), 0.1, np.ones(1, bool))


def _words(logit, d, n, a, b, log_odds, tol, max_iter):
    """:func:`variational_words`' loop: every class until none moves by tol."""
    d = d.copy()
    new = np.empty_like(d)
    for _ in range(max_iter):
        for k in range(len(d)):
            shift = _digamma(a + d[k]) - _digamma(b + n[k] - d[k]) - log_odds
            total = 0.0
            for x in logit[k]:
                total += 1.0 / (1.0 + np.exp(-(x + shift)))
            new[k] = total
        done = np.abs(new - d).max() < tol
        d[:] = new
        if done:
            break
    return d


def _digamma(x):
    """psi(x), x > 0: the recurrence up to 10, then the asymptotic series (scipy's to 1.5e-11
    relative at worst on 0.01-2000, near its root)."""
    out = 0.0
    while x < 10.0:
        out -= 1.0 / x
        x += 1.0
    inv2 = 1.0 / (x * x)
    return out + np.log(x) - 0.5 / x - inv2 * (1.0 / 12 - inv2 * (1.0 / 120 - inv2 * (
        1.0 / 252 - inv2 * (1.0 / 240 - inv2 * (1.0 / 132)))))


def variational_words(p: np.ndarray, n: np.ndarray, prior: tuple[float, float], alpha: float,
                      active: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(D, what the bound adds to the fixed-alpha log evidence) per class, from ``p`` (C, N):
    each word's probability of contradicting the task under the fixed alpha, and ``n`` (C,)
    the words counted. Iterates the classes in ``active``; the others keep p."""
    a, b = prior
    log_alpha, log_keep = np.log(alpha), np.log1p(-alpha)
    p = np.clip(p, 0.0, 1.0)   # sums of EM weights may pass 1 by a rounding error
    d = p.sum(axis=1)          # the classes that keep p (each row's sum is its own)
    kl = np.zeros(len(p))      # and their KL: rel_entr(p, p) is 0 for every word
    if active.any():
        pa = p[active]
        with np.errstate(divide="ignore"):
            logit = np.log(pa) - np.log1p(-pa)                     # +-inf where p is 0 or 1
        d_a, na = pa.sum(axis=1), n[active]
        for _ in range(MAX_ITER):
            shift = (digamma(a + d_a) - log_alpha) - (digamma(b + na - d_a) - log_keep)
            qa = expit(logit + shift[:, None])
            new = qa.sum(axis=1)
            done = np.abs(new - d_a).max() < TOL
            d_a = new
            if done:
                break
        d[active] = d_a
        kl[active] = (rel_entr(qa, pa) + rel_entr(1 - qa, 1 - pa)).sum(axis=1)
    gain = -kl - d * log_alpha - (n - d) * log_keep + betaln(a + d, b + n - d) - betaln(a, b)
    return d, gain


class AnswerCounts:
    """The frame's tables and the two Beta priors; the counts are read from the steps."""

    def __init__(self, frame: Frame, alpha: float, button_error: float, strength: float):
        if strength <= 0:
            raise ValueError(f"the reliability prior's strength must be positive, got {strength}")
        exact = frame.code_table(0.0)                                  # (codes, M)
        counted = ~np.all(exact == exact[:, :1], axis=1)               # codes where alpha matters
        self.disagree_table = ((exact == 0) & counted[:, None]).astype(float)
        self.counted_table = counted.astype(float)
        self.counted_code = counted.astype(bool)   # counted by np.count_nonzero (exact, faster)
        n_good = (exact > 0).sum(axis=1, keepdims=True)
        M = exact.shape[1]
        with np.errstate(divide="ignore"):   # log of z's share within the agreeing or the other meanings
            self.offset_table = np.where(~counted[:, None], -np.log(M),
                                         np.where(exact > 0, -np.log(n_good), -np.log(M - n_good)))
        self.alpha, self.button_error = alpha, button_error
        self.word_prior = (alpha * strength, (1 - alpha) * strength)
        self.button_prior = (button_error * strength, (1 - button_error) * strength)
        self._kept_p = None   # (counts, meanings, what _p gave for them)
        n_codes = len(exact)
        self._rows = (0, np.empty((0, n_codes)), np.empty((0, n_codes)))   # :meth:`_by_code`'s
        self._seen = (0, [], [])                                          # :meth:`_steps`'

    def counts(self, classes, answers: list[tuple[bool, int | None]],
               rows: np.ndarray | None = None) -> Counts:
        """From ``classes`` (:class:`.classes.Classes`) and per step (a word?, the button); of
        the classes ``rows`` alone if given."""
        every = rows is None or (len(rows) == classes.codes.shape[1]   # rows: sorted, distinct
                                 and (not len(rows) or rows[-1] == len(rows) - 1))
        codes = classes.codes if every else classes.codes[:, rows]           # (steps, C)
        C = codes.shape[1]
        learnt = list(classes.learnt_steps)
        read, pressed = self._steps(classes, answers)
        by_code, log_total = self._by_code(classes.tables)
        # each class's code at the learnt and the read steps, a row per class (C, steps)
        learnt_codes = np.ascontiguousarray(codes[learnt].T)
        read_codes = np.ascontiguousarray(codes[read].T)
        flat, n_codes = by_code.ravel(), by_code.shape[1]            # by_code[t, code], gathered
        p_learnt = np.take(flat, learnt_codes + n_codes * np.array(learnt, dtype=np.int64))
        p_read = np.take(flat, read_codes + n_codes * np.array(read, dtype=np.int64))
        # the words counted: sums of 0s and 1s, exact whatever their order
        word_n = (np.count_nonzero(np.take(self.counted_code, learnt_codes), axis=1)
                  + np.count_nonzero(np.take(self.counted_code, read_codes), axis=1)).astype(float)
        steps, buttons = [t for t, _ in pressed], [b for _, b in pressed]
        button_codes = codes[steps]                                      # (presses, C)
        button_log = (log_total[np.array(steps)[:, None], button_codes].sum(axis=0) if steps
                      else np.zeros(C))
        press = np.array(buttons, dtype=np.int64)[:, None]
        disagree = np.ascontiguousarray(                                 # (C, M, n)
            np.take(self.disagree_table, learnt_codes, axis=0).transpose(0, 2, 1))
        return Counts(disagree, p_learnt, p_read, word_n,
                      self.disagree_table[button_codes, press].sum(axis=0) if steps else np.zeros(C),
                      self.counted_table[button_codes].sum(axis=0) if steps else np.zeros(C),
                      self.offset_table[button_codes, press].sum(axis=0) if steps else np.zeros(C),
                      button_log, read, pressed)

    def _steps(self, classes, answers: list) -> tuple[list[int], list[tuple[int, int]]]:
        """(the steps of words no model learns from, (step, button) of the buttons pressed
        alone): the answers only grow, so each is read once."""
        done, read, pressed = self._seen
        if len(answers) > done:
            learnt = set(classes.learnt_steps[done - len(answers):])   # the new steps' are last
            for t in range(done, len(answers)):
                word, button = answers[t]
                if word and t not in learnt:
                    read.append(t)
                elif not word and button is not None:
                    pressed.append((t, button))
            self._seen = (len(answers), read, pressed)
        return list(read), list(pressed)

    def _by_code(self, tables: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        """Per step and code (a class's step depends on it through its code alone), (steps,
        codes): p(contradicts) under z and the known likelihoods, and log of their sum (a
        press's Eq. 6 evidence). Each step's row is its table's alone, so the rows are kept
        and only the new steps' computed."""
        done, by_code, log_total = self._rows
        T = len(tables)
        if T > len(by_code):
            grown = max(T, 2 * len(by_code), 16)
            by_code = np.concatenate([by_code[:done], np.empty((grown - done, by_code.shape[1]))])
            log_total = np.concatenate([log_total[:done], np.empty((grown - done, by_code.shape[1]))])
        if T > done:
            new = np.stack(tables[done:])
            total = new.sum(axis=2)
            # z's share of each meaning, 0 where a code is impossible (0 / 0, as nan_to_num's)
            share = np.divide(new, total[:, :, None], out=np.zeros_like(new), where=total[:, :, None] > 0)
            by_code[done:T] = (share * self.disagree_table).sum(axis=2)
            with np.errstate(divide="ignore"):
                log_total[done:T] = np.log(total)
        self._rows = (T, by_code, log_total)
        return by_code[:T], log_total[:T]

    def _p(self, counts: Counts, meanings: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """(C, words) p(contradicts) of every word, learnt ones first, with meaningful signals
        and without. The last one is kept: a report asks it twice of the same counts and
        meanings (the rates, then the answers' mistakes), neither of which is changed later."""
        kept = self._kept_p
        if kept is not None and kept[0] is counts and kept[1] is meanings:
            return kept[2]
        null = (counts.null_p if not counts.read_p.shape[1]   # (read by no frozen model)
                else np.hstack([counts.null_p, counts.read_p]))
        if meanings is None or not counts.disagree.shape[2]:   # no weights kept: z alone
            out = null, null
        else:
            learnt = np.einsum("cmn,cmn->cn", meanings, counts.disagree)
            out = (learnt if not counts.read_p.shape[1] else np.hstack([learnt, counts.read_p])), null
        self._kept_p = (counts, meanings, out)
        return out

    def word_rates(self, counts: Counts, meanings: np.ndarray | None, total: np.ndarray,
                   total_null: np.ndarray) -> WordRates:
        """The words' counts and the corrections, iterating the classes whose totals (the
        fixed-rate log scores) are near the best of either version."""
        p, p_null = self._p(counts, meanings)
        a_b, b_b = self.button_prior
        buttons = (betaln(a_b + counts.button_d, b_b + counts.button_n - counts.button_d)
                   - betaln(a_b, b_b) + counts.button_offset - counts.button_log)
        best = max(total[np.isfinite(total)].max(initial=-np.inf),
                   total_null[np.isfinite(total_null)].max(initial=-np.inf))
        out = []
        for probs, tot in ((p, total), (p_null, total_null)):
            active = tot + buttons >= best - FOCUS_NATS
            d, gain = variational_words(probs, counts.word_n, self.word_prior, self.alpha, active)
            out.append((d, gain + buttons))
        (d, gain), (d_null, gain_null) = out
        return WordRates(d, d_null, counts.word_n, gain, gain_null)

    def reliability(self, report: Report, n_steps: int) -> Reliability:
        """The rates' posterior means mixed over the report's classes' believed masses
        (meaningful, meaningless), alpha's q iterated for those holding REPORT_ITERATE (a
        version the belief gives no mass to is not)."""
        counts, (mass, mass_null) = report.counts, report.believed
        d, d_null = (believed_words(probs, counts.word_n, self.word_prior, self.alpha, m >= REPORT_ITERATE)
                     for probs, m in zip(self._p(counts, report.meanings), report.believed))
        (a, b), (a_b, b_b), n = self.word_prior, self.button_prior, counts.word_n
        mix = lambda f: float(mass @ f(d) + mass_null @ f(d_null))
        word = mix(lambda d: (a + d) / (a + b + n))
        button = mix(lambda d: (a_b + counts.button_d) / (a_b + b_b + counts.button_n))
        # all answers: one Beta over words and buttons, its prior the words' (the frame's alpha)
        answers = mix(lambda d: (a + d + counts.button_d) / (a + b + n + counts.button_n))
        n_buttons = len(counts.button_steps)
        return Reliability(1.0 - answers, word, button, n_steps - n_buttons, n_buttons)

    def mistake_probabilities(self, classes, report: Report) -> np.ndarray:
        """(steps,) each answer's probability of contradicting the task, mixed over the report's
        classes: a button pressed alone is seen (0 or 1 per class), a word is as sure as its
        meaning."""
        counts, (mass, mass_null) = report.counts, report.joint
        out = np.zeros(classes.n_steps)
        order = list(classes.learnt_steps) + counts.read_steps
        if order:
            p, p_null = self._p(counts, report.meanings)
            out[order] = mass @ p + mass_null @ p_null
        if counts.button_steps:
            steps, buttons = (np.array(x) for x in zip(*counts.button_steps))
            codes = classes.codes[np.ix_(steps, report.rows)]                # (presses, rows)
            out[steps] = self.disagree_table[codes, buttons[:, None]] @ (mass + mass_null)
        return out
