import numpy as np
import pytest

from parlance.learner import active, separation
from parlance.learner.agent import Learner, LearnerConfig
from parlance.learner.frames import FEEDBACK, GUIDANCE
from parlance.learner.planning import distances_from, goal_at_distance
from parlance.learner.selection import STRATEGIES, separate
from parlance.learner.world import default_world


def _pairwise(weights, expected):
    """The plain double sum over pairs of hypotheses, sum_k sum_l w_k w_l |p_k - p_l|^2."""
    diff = expected[:, None, :] - expected[None, :, :]
    return float(weights @ np.square(diff).sum(axis=2) @ weights)


@pytest.mark.parametrize("frame", [FEEDBACK, GUIDANCE])
def test_the_separation_of_an_answer_is_the_plain_sum_over_pairs_of_hypotheses(frame):
    learner = Learner(LearnerConfig(frame=frame.name))
    rng = np.random.default_rng(3)
    M = len(frame.meanings)
    weights = rng.dirichlet(np.full(624, 0.3))
    reading = rng.dirichlet(np.ones(M), size=(624, M))
    u, null_answer = 0.3, rng.dirichlet(np.ones(M))
    table = active.questions(learner.optimal, frame, 0.1)
    values = table.information(weights, reading, impurity=active.gini)
    with_null = table.information(weights, reading, impurity=active.gini, null=(u, null_answer))
    codes_of = frame.code_table(0.1)
    for state, action in [(5, 1), (300, 2), (17, 3)]:
        after = int(learner.world.next_state[state, action])
        codes = frame.codes(learner.optimal, state, action, after)
        expected = np.stack([codes_of[c] @ r for c, r in zip(codes, reading)])   # (K, M)
        got = (lambda v: v[state, action] if frame is FEEDBACK else v[after])
        assert got(values) == pytest.approx(_pairwise(weights, expected), abs=1e-5)
        both = np.append((1 - u) * weights, u)
        assert got(with_null) == pytest.approx(_pairwise(both, np.vstack([expected, null_answer])), abs=1e-5)


def test_a_pair_that_reads_the_words_swapped_is_separated_by_a_move_they_label_alike():
    """Task 300 reads the words swapped: where the two label a move oppositely they expect the
    same word (nothing to learn), where they label it alike, opposite words."""
    learner = Learner()
    weights = np.zeros(624)
    weights[[100, 300]] = 0.5
    reading = np.broadcast_to(np.eye(2), (624, 2, 2)).copy()
    reading[300] = [[0, 1], [1, 0]]
    values = active.questions(learner.optimal, FEEDBACK, 0.1).information(weights, reading, impurity=active.gini)
    alike = learner.optimal[100] == learner.optimal[300]
    assert np.allclose(values[~alike], 0.0)
    assert values[alike].min() == pytest.approx(2 * 0.5 * 0.5 * 2 * 0.8 ** 2, rel=1e-5)


def test_a_move_that_stays_is_worth_only_its_own_answer_and_a_separating_move_two_moves_away_is_found():
    world = default_world()
    next_state = world.next_state
    values = np.zeros(next_state.shape)
    start = 100
    first = int(np.flatnonzero(world.succeeds[start])[0])
    middle = int(next_state[start, first])
    second = next(a for a in range(4) if world.succeeds[middle, a] and next_state[middle, a] != start)
    far = int(next_state[middle, second])
    asked = int(np.flatnonzero(~world.succeeds[far])[0])   # a move that stays, at the far state
    values[far, asked] = 1.0
    planned = separation.plan_separation(values, next_state, horizon=3, gamma=0.9)
    assert planned[far, asked] == 1.0 and planned[far].max() == 1.0
    assert planned[middle, second] == pytest.approx(0.9)
    assert planned[start, first] == pytest.approx(0.81)
    stays = ~world.succeeds[start]
    assert np.all(planned[start, stays] == 0.0)   # staying does not bring the question closer
    assert np.all(separation.plan_separation(values, next_state, horizon=2, gamma=0.9)[start] == 0.0)


def test_a_flat_unconfident_belief_is_a_stall_and_a_moving_or_confident_one_is_not():
    window = separation.STALL_WINDOW
    flat = [0.2] * 5 + [0.64] * window
    assert separation.stalled(flat)
    assert not separation.stalled(flat[:-1] + [0.66])                    # it moved
    assert not separation.stalled([0.95] * window)                       # confident: shown, not asked
    assert not separation.stalled([0.64] * (window - 1))                 # too few answers yet
    null = [1 / 624] * (separation.NULL_PATIENCE - 1)
    assert not separation.stalled(null, unknown=0.99)                    # words still being learnt
    assert separation.stalled(null + [1 / 624], unknown=0.99)            # ... for too long


def _stalled_learner():
    """The pinned stall of tests/learner/test_selection.py: the goal at the start, the goal's
    q flat at 0.64 against five rivals from answer 78 on (ε-greedy without the guard)."""
    from tests.learner.test_selection import _goal_at_the_start_steps

    return _goal_at_the_start_steps(LearnerConfig(stall_guard=False), 11, 100)


def test_when_stalled_every_guarded_strategy_makes_the_most_separating_move_and_random_stays_random():
    learner, goal, state = _stalled_learner()
    q = learner.posterior()
    assert state == goal and q.max() < 0.9
    assert separation.stalled(learner.trace_, learner.unknown_probability())
    own = separation.separation(q, learner.posterior_)[state]
    planned = separation.plan_separation(separation.separation(q, learner.posterior_),
                                         learner.world.next_state)[state]
    stays = ~learner.world.succeeds[state]
    assert own[stays].max() < 0.05 * own.max()   # the no-ops at the goal are labelled oppositely
    for name in ("egreedy", "greedy", "uncertainty", "separate"):
        guarded = Learner(LearnerConfig(action_selection=name))
        guarded.posterior_, guarded.trace_ = learner.posterior_, learner.trace_
        for n in range(5):
            action = guarded.choose_action(state, np.random.default_rng(n))
            assert planned[action] >= planned.max() * (1 - 1e-5), name
    unguarded = Learner(LearnerConfig(action_selection="egreedy", stall_guard=False))
    unguarded.posterior_, unguarded.trace_ = learner.posterior_, learner.trace_
    chosen = {unguarded.choose_action(state, np.random.default_rng(n)) for n in range(20)}
    assert chosen <= set(np.flatnonzero(stays)) | {a for a in range(4) if not learner.optimal[goal, state, a]}
    randomly = Learner(LearnerConfig(action_selection="random"))
    randomly.posterior_, randomly.trace_ = learner.posterior_, learner.trace_
    assert len({randomly.choose_action(state, np.random.default_rng(n)) for n in range(30)}) == 4


def test_the_robot_is_torn_between_the_goals_it_cannot_separate_and_only_when_stalled():
    learner, goal, _ = _stalled_learner()
    torn = separation.torn_between(learner)
    q = learner.posterior()
    assert torn is not None and torn[0] == goal and 2 <= len(torn) <= 3
    assert np.all(np.diff(q[torn]) <= 0) and separation.torn_count(learner) >= len(torn)
    fresh = Learner()
    assert separation.torn_between(fresh) is None


def test_goals_at_a_distance_are_that_many_moves_from_the_start():
    world = default_world()
    rng = np.random.default_rng(0)
    start = 83
    distance = distances_from(world, start)
    assert distance[start] == 0 and distance.min() == 0 and (distance >= 0).all()
    one = set(world.next_state[start][world.succeeds[start]].tolist())
    assert set(np.flatnonzero(distance == 1).tolist()) == one
    for d in range(5):
        goal = goal_at_distance(world, start, d, rng)
        assert distance[goal] == d
        # the planner agrees: its shortest path has d moves
        from parlance.learner.planning import plan
        assert len(plan(world, start, goal)) == d
    with pytest.raises(ValueError, match="no state is 99 moves"):
        goal_at_distance(world, start, 99, rng)


def test_separate_is_a_strategy():
    assert STRATEGIES["separate"] is separate


def test_a_session_rebuilt_by_replay_chooses_exactly_as_the_live_learner_and_is_torn_alike():
    from tests.learner.test_selection import _goal_at_the_start

    steps = []
    _goal_at_the_start(None, 11, 95, LearnerConfig(stall_guard=False),
                       lambda learner, step: steps.append(step))
    live = Learner()
    for step in steps:
        live.observe(*step)
    rebuilt = Learner()
    rebuilt.replay(steps)
    assert len(rebuilt.trace_) == len(live.trace_)
    assert rebuilt.trace_[-separation.STALL_WINDOW:] == live.trace_[-separation.STALL_WINDOW:]
    assert np.isnan(rebuilt.trace_[0])
    state = steps[-1][2]
    for n in range(10):
        assert rebuilt.choose_action(state, np.random.default_rng(n)) == live.choose_action(state, np.random.default_rng(n))
    assert np.array_equal(separation.torn_between(rebuilt), separation.torn_between(live))


def test_at_a_stalled_goal_separate_asks_a_separating_move_where_uncertainty_stays_put():
    """Without the guard: uncertainty credits a no-op with the separating question it could ask
    next (and with progress), so it stays; separate credits a move that stays with its own
    answer only."""
    learner, goal, state = _stalled_learner()
    q, tp = learner.posterior(), learner.posterior_
    stays = ~learner.world.succeeds[state]
    own = separation.separation(q, tp)[state]
    from parlance.learner.selection import uncertainty

    for n in range(10):
        rng = np.random.default_rng(n)
        chosen = separate(q, learner.optimal, state, rng, 0.0, belief=tp)
        assert not stays[chosen] and own[chosen] >= 0.5 * own.max()
        assert stays[uncertainty(q, learner.optimal, state, np.random.default_rng(n), 0.0, belief=tp)]


def test_when_nothing_near_separates_the_guard_heads_for_the_nearest_answer_that_does():
    """Three goals that differ only where the arm ends can be told apart only where the cubes
    already stand as they want, maybe 20 moves away: past the planning horizon every move was
    worth 0 and the guard walked at random (3 of 822 guarded runs stalled so, issue 21)."""
    world = default_world()
    next_state = world.next_state
    start = 100
    far = max(range(world.n_states), key=lambda s: distances_from(world, start)[s])
    d = int(distances_from(world, start)[far])
    assert d > separation.HORIZON
    values = np.zeros(next_state.shape)
    values[far, int(np.flatnonzero(~world.succeeds[far])[0])] = 1.0   # one separating answer, far away
    assert separation.plan_separation(values, next_state)[start].max() == 0.0
    state, rng = start, np.random.default_rng(0)
    for moved in range(d):   # each chosen move is one move nearer, so it gets there in d moves
        planned = separation.plan_to_separation(values, next_state, state)
        assert planned.max() == pytest.approx(separation.GAMMA ** (d - moved))
        best = np.flatnonzero(planned >= planned.max() * (1 - 1e-5))
        state = int(next_state[state, rng.choice(best)])
        assert distances_from(world, state)[far] == d - moved - 1
    assert state == far
    near = separation.plan_separation(values, next_state)[far]
    assert np.array_equal(separation.plan_to_separation(values, next_state, far), near)  # near: as before
    assert not separation.plan_to_separation(np.zeros(next_state.shape), next_state, start).any()


def test_the_guard_weighs_only_the_goals_it_is_torn_between():
    """Three goals tied at 1/3 that only a far state tells apart, 1 % of the mass spread over
    every other task (random-goal run 275 of the stall measure): on the whole belief the moves
    near the start separate that 1 % and outvalue the far move; on the torn goals nothing near
    separates, so the guard heads for the far answer (issue 21: a 44-answer stall, now 22)."""
    learner, world = Learner(), default_world()
    weights = np.random.default_rng(0).dirichlet(np.ones(624)) * 0.01
    weights[[32, 33, 34]] += 0.99 / 3
    torn = separation.torn_weights(weights)
    assert set(np.flatnonzero(torn)) == {32, 33, 34} and torn.sum() == pytest.approx(1.0)
    reading = np.broadcast_to(np.eye(2), (624, 2, 2)).copy()
    table = active.questions(learner.optimal, FEEDBACK, 0.1)
    whole = table.information(weights, reading, impurity=active.gini)
    between = table.information(torn, reading, impurity=active.gini)
    start = 328
    assert separation.plan_separation(whole, world.next_state)[start].max() > 100 * separation.SEPARATES
    assert separation.plan_separation(between, world.next_state)[start].max() < separation.SEPARATES
    assert between.max() > 0.5                                   # a far state separates the three
    assert separation.plan_to_separation(between, world.next_state, start).max() > separation.SEPARATES
    single = np.full(624, 0.5 / 623)
    single[7] = 0.5
    assert np.array_equal(separation.torn_weights(single), single)   # nothing torn: the belief as it is
