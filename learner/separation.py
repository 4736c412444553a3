"""Moves that separate what is left (issue 21), and telling when the answers stopped moving the belief.

Each task fits its own word model, so a task that reads the words swapped explains every answer
to a move the two label oppositely exactly as well: a no-op at the best guess is "correct" for
it and "wrong" for a rival that wants the arm elsewhere, and "hello means wrong" fits as well as
"hello means correct". Only a move the two label *alike* (both optimal, or both not) separates
them: there their word models expect opposite words. So a move is worth the answers that can
separate pairs of tasks, each read with its own reading of the words:

    separation(s, a) = sum_k sum_l w_k w_l |p_k(s, a) - p_l(s, a)|^2

p_k the word task k expects, in the most likely task's reading of the words (z_k A_k,
:func:`learner.active.answer_reading`: two tasks that give the same words swapped meanings
expect the same word for opposite labels), w the belief given that the signals mean something
(:func:`learner.active.readable_belief`). The double sum is 2 (sum_k w_k |p_k|^2 - |p|^2) with p
the mixture, the mutual information of :mod:`learner.active` with the entropy replaced by twice
the Gini impurity: one pass over the 624 tasks, on the same float32 tables. Two equally likely
tasks whose answers are certain and opposite are worth 1, as they are in bits.

The separating move may be one or two moves away from the best guess, so the map is planned
over a few moves (:func:`plan_separation`); a move that stays where it is gets nothing for what
it leads to (asking later what it could ask now is never better), which is what let a no-op at
the best guess outvalue the separating move beside it (docs/design.md, "Active teaching").

:func:`stalled` reads the learner's own record of its belief (the top task's mass after every
step, :attr:`learner.agent.Learner.trace_`): a function of the steps alone, so a replay
reproduces every action. :func:`torn_between` names the goals the robot cannot tell apart then.
"""

from __future__ import annotations

import numpy as np

from parlance.learner import active

HORIZON = 3          # moves planned ahead: the separating move may be two moves from here
GAMMA = 0.95         # discount per move on the way to a separating answer
SEPARATES = 1e-4     # a planned separation below this is float32's rounding: nothing separates
STALL_WINDOW = 10    # answers over which an unmoved belief is a stall (the stalls last 40)
STALL_MOVE = 0.01    # the top task's mass moving less than this over the window: unmoved
CONFIDENT = 0.9      # a task above this is shown, not questioned (learner.selection.CONFIDENT)
UNKNOWN = 0.5        # while "I can't tell yet" holds this much, a flat belief is only the null's
NULL_FLOOR = 1e-3   # below this mass "they mean nothing" is left out of the separation
NULL_PATIENCE = 40  # answers after which a flat belief under the null is a stall too
TORN = 0.1           # torn between the goals holding at least this share of the top goal's mass
TORN_SHOWN = 3       # the torn goals named (the page says "and n more" for the rest)


def separation(posterior: np.ndarray, task_posterior, weights: np.ndarray | None = None) -> np.ndarray:
    """(states, actions) the pairwise separation of every move's answer (module docstring), on
    the belief given that the signals mean something, with "they mean nothing" as one more
    hypothesis (:func:`null_answer`), over the pairs of hypotheses: the mean distance between
    the answers two different hypotheses drawn from the belief expect. ``weights``: the
    readable belief, if the caller has it already."""
    tp = task_posterior
    weights = active.readable_belief(posterior, tp) if weights is None else weights
    table = active.questions(tp.optimal, tp.frame, tp.alpha)
    null = null_answer(tp, weights)
    values = table.information(weights, active.answer_reading(tp, weights), impurity=active.gini,
                               null=null)
    u = 0.0 if null is None else null[0]
    pairs = 1.0 - (1.0 - u) ** 2 * np.square(weights).sum() - u ** 2   # sum of w_a w_b, a != b
    if values.ndim == 1:  # guidance: the word is about the state after the move
        values = values[_next_state()]
    return values / pairs if pairs > 1e-12 else values


def null_answer(task_posterior, weights: np.ndarray) -> tuple[float, np.ndarray] | None:
    """(mass, (M,) answer) of "the learnt signals mean nothing" as a hypothesis about the next
    answer: one model for every word, so it expects the words in the shares heard so far, read
    as the most likely task reads them (its labels of the learnt signals), whatever the move. Its
    mass counts the share of answers that were words being learnt (a button means what it says
    under every hypothesis). None while it holds less than NULL_FLOOR: nothing to ask it."""
    tp = task_posterior
    if not tp.null or not tp.n_learnt:
        return None
    u = tp.null_probability() * tp.n_learnt / tp.n_steps
    if u < NULL_FLOOR:
        return None
    z = tp.hypothesis_z(int(np.argmax(weights)), learnt=True)
    shares = (z / z.sum(axis=1, keepdims=True)).mean(axis=0)
    return u, shares


def plan_separation(values: np.ndarray, next_state: np.ndarray, horizon: int = HORIZON,
                    gamma: float = GAMMA) -> np.ndarray:
    """(states, actions) the best separation a move leads to within ``horizon`` moves,
    max(values(s, a), gamma V(s')) with V(s) = max_a planned(s, a), where a move that stays
    in s (s' = s) is worth only its own answer."""
    moves = next_state != np.arange(len(next_state))[:, None]
    planned = values
    for _ in range(horizon - 1):
        ahead = gamma * planned.max(axis=1)[next_state]
        planned = np.where(moves, np.maximum(values, ahead), values)
    return planned


def plan_to_separation(values: np.ndarray, next_state: np.ndarray, state: int,
                       gamma: float = GAMMA) -> np.ndarray:
    """(actions,) :func:`plan_separation` at ``state`` over HORIZON moves, or, when nothing
    within them separates, over as many moves as the nearest separating answer needs: the tasks
    left may differ only where the cubes already stand as the goals want them, which can be 20
    moves away (with HORIZON alone every move was worth 0 there and the guard walked at random;
    issue 21: 3 of 822 guarded runs stalled so, e.g. three goals that differ only in where the
    arm ends, tied at 1/3 for 125 answers). Nothing separates anywhere: all zeros."""
    moves = next_state != np.arange(len(next_state))[:, None]
    planned = values
    for done in range(len(next_state)):  # ``done`` moves planned ahead so far, past the first
        if done >= HORIZON - 1 and planned[state].max() > SEPARATES:
            break
        ahead = gamma * planned.max(axis=1)[next_state]
        longer = np.where(moves, np.maximum(values, ahead), values)
        if done >= HORIZON - 1 and np.array_equal(longer, planned):
            break  # every state's nearest separating answer is counted: none is reachable from here
        planned = longer
    return planned[state]


def most_separating(posterior: np.ndarray, task_posterior, state: int, rng: np.random.Generator,
                    tie: float = 1e-5) -> int:
    """The move from ``state`` that leads soonest to the answer that best separates the goals
    the robot is torn between (:func:`torn_weights`; ties, within float32's rounding, broken by
    ``rng``): the stall guard's move, whatever it costs the guess."""
    weights = torn_weights(active.readable_belief(posterior, task_posterior))
    planned = plan_to_separation(separation(posterior, task_posterior, weights), _next_state(), state)
    return int(rng.choice(np.flatnonzero(planned >= planned.max() * (1 - tie))))


def torn_weights(weights: np.ndarray) -> np.ndarray:
    """``weights`` kept on the tasks holding at least TORN of the top one's mass (the goals the
    page names as torn), renormalised. In a stall the robot must tell those apart: with the
    whole belief, moves that separated only the 1 % held elsewhere outvalued the far move that
    separates the tied goals (issue 21: three goals tied at 1/3 for 44 answers, 10 of them on
    such moves). Fewer than two such tasks (a stall under "I can't tell yet"): ``weights``."""
    keep = weights >= TORN * weights.max()
    if keep.sum() < 2:
        return weights
    kept = np.where(keep, weights, 0.0)
    return kept / kept.sum()


def stalled(trace, unknown: float = 0.0, window: int = STALL_WINDOW, move: float = STALL_MOVE) -> bool:
    """The belief has not moved over the last ``window`` answers while no task is above
    CONFIDENT: ``trace`` the top task's mass after every step, ``unknown`` the mass of "I can't
    tell yet" now. While that holds UNKNOWN or more the belief is flat anyway (the words are
    being learnt) until NULL_PATIENCE answers: after those, a robot that still cannot tell is
    hearing the same word over and over (a goal at the start: "correct" at every no-op)."""
    if len(trace) < window or (unknown >= UNKNOWN and len(trace) < NULL_PATIENCE):
        return False
    last = np.asarray(trace[-window:], dtype=float)
    return bool(last.max() <= CONFIDENT and last.max() - last.min() < move)


def torn_between(learner, most: int = TORN_SHOWN) -> np.ndarray | None:
    """The goals (most likely first, at most ``most``) the robot cannot tell apart, once its
    answers stop moving the belief (:func:`stalled`); None while they move or once it is
    confident. The goals are those holding at least TORN of the top goal's mass; more of them
    than ``most`` are tied with the last one shown (the page may say "and n others", counted
    by :func:`torn_count`)."""
    goals = _torn(learner)
    return None if goals is None else goals[:most]


def torn_count(learner) -> int:
    """How many goals the robot is torn between (0 when it is not torn, :func:`torn_between`)."""
    goals = _torn(learner)
    return 0 if goals is None else len(goals)


def torn(learner, most: int = TORN_SHOWN) -> tuple[list[int], int]:
    """(:func:`torn_between` as a list, empty when not torn; :func:`torn_count`) in one pass,
    for a caller that needs both after every answer (the server's view of a session)."""
    goals = _torn(learner)
    return ([], 0) if goals is None else ([int(g) for g in goals[:most]], len(goals))


def _torn(learner) -> np.ndarray | None:
    unknown = learner.unknown_probability()
    if unknown >= UNKNOWN or not stalled(learner.trace_, unknown):
        return None  # while the words mean nothing yet, the page says "I can't tell yet"
    q = learner.posterior()
    order = np.argsort(-q, kind="stable")
    keep = order[q[order] >= TORN * q[order[0]]]
    return keep if len(keep) >= 2 else None


def _next_state() -> np.ndarray:
    from parlance.learner.world import default_world

    return default_world().next_state
