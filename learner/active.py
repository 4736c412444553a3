"""Active teaching: how much the teacher's answer to each move would tell the robot.

ε-greedy follows the most likely task, so most answers confirm what the robot already believes.
Here every move (state s, action a) is valued by what its answer would tell about the task
(after Grizou et al., UAI 2014, who plan on an uncertainty map): the mutual information between
the hypothesis and the answer,

    I(s, a) = H(sum_k w_k p_k(s, a)) - sum_k w_k H(p_k(s, a)),

the hypotheses' probability-weighted disagreement about the answer, where p_k(s, a) is the
word hypothesis k expects, read as the most likely hypothesis reads the words:
p_k = z_k(s, a) A_k, z_k the meaning k implies (:mod:`learner.frames`; feedback: correct or
wrong, guidance: the 4 actions) and A_k its meaning agreement with the most likely hypothesis
(:meth:`learner.posterior.TaskPosterior.meaning_agreement`). So

* a hypothesis whose instruction model cannot tell the meanings apart yet expects any word
  whatever it implies, and a move that only separates such hypotheses is worth little;
* two hypotheses that give the same words swapped meanings expect the same words: with unknown
  words no answer separates them, so asking is worth nothing (measured: without this the robot
  asked such questions over and over, docs/design.md);
* known buttons and a frozen reused model are read the same by every hypothesis (identity A).

w is the belief over tasks *given that the signals mean something* (:func:`readable_belief`):
an answer can only be read against a hypothesis whose words mean something, and while "I can't
tell yet" holds most of the mass the full belief is near uniform and hides where the tasks
disagree (measured: planning on it lost to ε-greedy with words, docs/design.md). The map is then
planned on (:func:`plan_information`): a move is worth the most informative answer it leads
to, discounted by the steps it takes to get there; beside it, the belief's mass on the tasks
for which the move is optimal (:func:`move_values`).
"""

from __future__ import annotations

import numpy as np

from parlance.learner.frames import Frame

PLAN_GAMMA = 0.95   # discount per step on the way to an informative move (docs/design.md)
PLAN_SWEEPS = 200   # an upper bound: the values stop changing after the longest shortest path
PROGRESS = 0.3      # weight of the belief that a move is optimal, beside its information (docs/design.md)


def _entropy(p: np.ndarray) -> np.ndarray:
    """Entropy in bits over the last axis."""
    with np.errstate(divide="ignore", invalid="ignore"):
        terms = np.where(p > 0, p * np.log2(p), 0.0)
    return -terms.sum(axis=-1)


def gini(p: np.ndarray) -> np.ndarray:
    """Twice the Gini impurity over the last axis, 2 (1 - sum p^2): with it in place of the
    entropy, :meth:`_Questions.information` is the pairwise separation of
    :mod:`learner.separation`."""
    return 2.0 * (1.0 - np.square(p).sum(axis=-1))


def answer_reading(task_posterior, posterior: np.ndarray) -> np.ndarray:
    """(hypotheses, M, M): row j of hypothesis k is the answer, in the most likely hypothesis's
    reading, that k expects when it means j.

    A known button or a word read by a frozen reused model reads the same under every
    hypothesis (identity); a word being learnt reads as the meaning agreement says. The mix is
    that of the steps so far: the share of steps whose answer was not learnt from.
    """
    tp = task_posterior
    K, M = tp.n_hypotheses, tp.n_meanings
    identity = np.broadcast_to(np.eye(M), (K, M, M))
    if tp.n_steps == 0:
        return identity if tp.known is not None else np.full((K, M, M), 1.0 / M)
    readable = (tp.n_steps - tp.n_learnt) / tp.n_steps
    if readable == 1.0:
        return identity
    agreement = tp.meaning_agreement(int(np.argmax(posterior)))
    return readable * identity + (1.0 - readable) * agreement


class _Questions:
    """What every hypothesis implies at every move, tabulated once per (optimal, frame, alpha),
    laid out (hypotheses, moves) in float32 so that every sum over hypotheses is one product.

    Feedback: whether each move is optimal. Guidance (the word is about the state after the
    move): each hypothesis's code there, and z written as ``slope * optimal + base`` per code."""

    def __init__(self, optimal: np.ndarray, frame: Frame, alpha: float):
        self.optimal, self.frame = optimal, frame
        self.table = frame.code_table(alpha)                          # (codes, M)
        K, S, A = optimal.shape
        self.flat = optimal.reshape(K, S * A).astype(np.float32)
        if frame.name == "feedback":
            return
        self.codes = optimal.astype(np.int64) @ (1 << np.arange(A))   # (K, S)
        self.flat_codes = self.codes + np.arange(K)[:, None] * frame.n_codes
        base = self.table.min(axis=1)                                 # z of a non-optimal action
        slope = self.table.max(axis=1) - base                         # ... less that of an optimal one
        slope_bits = [slope[self.codes] * optimal[:, :, j] for j in range(A)]
        self.slope_bits = np.concatenate(slope_bits).astype(np.float32)   # (A K, S)
        self.base = base[self.codes].astype(np.float32)                    # (K, S)

    def information(self, weights: np.ndarray, reading: np.ndarray, impurity=_entropy,
                    null: tuple[float, np.ndarray] | None = None) -> np.ndarray:
        """I(s, a) in bits for beliefs ``weights`` (K,) and ``reading`` (K, M, M): (states,
        actions) for feedback, (states,) of the state after the move for guidance.
        ``impurity`` (:func:`gini`): the same with another impurity than the entropy.
        ``null`` (mass u, (M,) answer): one more hypothesis that expects the same answer at
        every move, the tasks sharing 1 - u."""
        if null is not None:
            weights = (1.0 - null[0]) * weights
        expected = np.einsum("cj,kjm->kcm", self.table, reading)       # (K, codes, M)
        spread = impurity(expected)                                    # (K, codes)
        S, A = self.optimal.shape[1:]
        if self.frame.name == "feedback":   # code 1: the action is optimal
            gain = np.column_stack([weights[:, None] * (expected[:, 1] - expected[:, 0]),
                                    weights * (spread[:, 1] - spread[:, 0])])        # (K, M + 1)
            moves = (gain.T.astype(np.float32) @ self.flat).T                         # (S A, M + 1)
            mixture = weights @ expected[:, 0] + moves[:, :-1]
            mean = weights @ spread[:, 0] + moves[:, -1]
            if null is not None:
                mixture, mean = mixture + null[0] * null[1], mean + null[0] * impurity(null[1])
            return np.maximum(impurity(mixture) - mean, 0.0).reshape(S, A)
        weighted = weights[:, None, None] * reading                     # (K, M, M)
        mixture = (weighted.sum(axis=1).T.astype(np.float32) @ self.base
                   + weighted.transpose(2, 1, 0).reshape(weighted.shape[2], -1).astype(np.float32)
                   @ self.slope_bits).T                                # (S, M)
        mean = weights @ spread.reshape(-1)[self.flat_codes]           # (S,)
        mixture = mixture.astype(float)
        if null is not None:
            mixture, mean = mixture + null[0] * null[1], mean + null[0] * impurity(null[1])
        return np.maximum(impurity(mixture) - mean, 0.0)

    def progress(self, weights: np.ndarray) -> np.ndarray:
        """(states, actions) the mass of ``weights`` on the tasks for which each move is optimal."""
        return (weights.astype(np.float32) @ self.flat).reshape(self.optimal.shape[1:])


_QUESTIONS: dict[tuple, _Questions] = {}


def questions(optimal: np.ndarray, frame: Frame, alpha: float) -> _Questions:
    """The tables for one planner's ``optimal`` (one read-only array per process), kept."""
    key = (id(optimal), frame.name, alpha)
    hit = _QUESTIONS.get(key)
    if hit is None or hit.optimal is not optimal:
        hit = _QUESTIONS[key] = _Questions(optimal, frame, alpha)
    return hit


def plan_information(information: np.ndarray, next_state: np.ndarray, gamma: float = PLAN_GAMMA,
                     sweeps: int = PLAN_SWEEPS) -> np.ndarray:
    """(states, actions) value of each move: the most informative answer it leads to,
    max(I(s, a), gamma * V(s')) with V(s) = max_a value(s, a), by value iteration over all
    states at once.

    The best answer along the way, not the sum: asking the same question again (a failing
    move stays where it is) tells little more, which a sum of rewards would count every time.
    """
    value = information.copy()
    for _ in range(sweeps):
        new = np.maximum(information, gamma * value.max(axis=1)[next_state])
        if np.array_equal(new, value):
            break
        value = new
    return value


def readable_belief(posterior: np.ndarray, task_posterior) -> np.ndarray:
    """(tasks,) the belief given that the learnt signals mean something, normalised: the tasks'
    scores with meaningful signals (:meth:`TaskPosterior.log_likelihood`). Without learnt
    signals (buttons, a frozen reused model) or without the null, the belief itself."""
    tp = task_posterior
    if not tp.null or not tp.n_learnt:
        return posterior / posterior.sum()
    scores = tp.log_likelihood()
    q = np.exp(scores - scores.max())
    return q / q.sum()


def move_values(posterior: np.ndarray, task_posterior, next_state: np.ndarray) -> np.ndarray:
    """(states, actions) the value of every move under the current belief: its planned
    information plus PROGRESS times the mass of the tasks it is optimal for (the Bayes vote),
    both on the belief given that the signals mean something."""
    tp = task_posterior
    if posterior.sum() <= 0:
        return np.zeros(next_state.shape)
    weights = readable_belief(posterior, tp)
    table = questions(tp.optimal, tp.frame, tp.alpha)
    information = table.information(weights, answer_reading(tp, weights))
    if information.ndim == 1:
        information = information[next_state]
    return plan_information(information, next_state, PLAN_GAMMA) + PROGRESS * table.progress(weights)


def unreadable_share(task_posterior) -> float:
    """The share of the answers so far that were words being learnt (1 before the first):
    where every answer is readable (buttons, a frozen reused model) the plan is exact and needs
    no random moves."""
    tp = task_posterior
    return tp.n_learnt / tp.n_steps if tp.n_steps else 1.0
