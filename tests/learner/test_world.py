import numpy as np
import pytest

from parlance.learner.world import ACTIONS, COLOURS, GRASP, LEFT, RELEASE, RIGHT, State, default_world


@pytest.fixture(scope="module")
def world():
    return default_world()


def test_the_world_has_exactly_624_states(world):
    assert world.n_states == 624
    assert world.next_state.shape == (624, len(ACTIONS))


def test_every_transition_stays_in_the_state_set(world):
    assert world.next_state.min() >= 0 and world.next_state.max() < 624


def test_encode_inverts_decode_and_states_are_distinct(world):
    seen = set()
    for s in range(world.n_states):
        state = world.decode(s)
        assert world.encode(state) == s
        seen.add(state)
    assert len(seen) == 624


def _cube_places(state: State) -> dict:
    places = {c: ("held",) for c in [state.held] if c}
    for p, stack in enumerate(state.stacks):
        for h, c in enumerate(stack):
            places[c] = (p, h)
    return places


def test_failed_actions_stay_and_grasp_release_move_exactly_one_cube(world):
    for s in range(world.n_states):
        before = world.decode(s)
        for a in range(world.n_actions):
            s2 = int(world.next_state[s, a])
            after = world.decode(s2)
            assert world.succeeds[s, a] == (s2 != s)
            moved = [c for c in COLOURS if _cube_places(before)[c] != _cube_places(after)[c]]
            if a in (LEFT, RIGHT):
                assert moved == []
                assert abs(after.arm - before.arm) == (1 if s2 != s else 0)
            elif s2 != s:
                assert len(moved) == 1 and after.arm == before.arm
                assert (after.held is None) == (a == RELEASE)


def test_actions_fail_exactly_at_the_documented_edges(world):
    for s in range(world.n_states):
        st = world.decode(s)
        here = st.stacks[st.arm]
        assert world.succeeds[s, LEFT] == (st.arm > 0)
        assert world.succeeds[s, RIGHT] == (st.arm < 3)
        assert world.succeeds[s, GRASP] == (st.held is None and len(here) > 0)
        assert world.succeeds[s, RELEASE] == (st.held is not None and len(here) < 2)


def test_a_state_renders_on_one_readable_line(world):
    text = world.render(world.encode(State(1, "blue", (("red", "green"), (), (), ()))))
    assert text == "arm@1 holding blue | red,green | - | - | -"


def test_invalid_states_are_refused(world):
    with pytest.raises(ValueError):
        world.decode(624)
    with pytest.raises(ValueError):
        world.encode(State(0, None, (("red", "green", "blue"), (), (), ())))


def test_the_table_is_read_only(world):
    with pytest.raises(ValueError):
        world.next_state[0, 0] = 1
