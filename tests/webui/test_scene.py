"""server/scene.py: a state becomes a pose, an action a few key poses, a websocket path a session.

(These live with the page tests because the scene is what the page shows.)
"""

from __future__ import annotations

import asyncio
import math
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
import viser

from learner.world import ACTIONS, default_world
from server import scene
from server.scene import SceneServer, frames, hand_position, joint_angles, keyframes, pose_of

W = default_world()


def a_state(predicate):
    return next(s for s in range(W.n_states) if predicate(W.decode(s), s))


def test_the_hand_reaches_every_height_it_is_asked_to():
    for z in (scene.level_z(0), scene.level_z(1), scene.level_z(2), scene.CARRY_Z):
        shoulder, elbow, wrist = joint_angles(z)
        a1, a2 = shoulder, shoulder + elbow
        x = scene.UPPER * math.cos(a1) + scene.FORE * math.cos(a2)
        h = scene.SHOULDER_Z + scene.UPPER * math.sin(a1) + scene.FORE * math.sin(a2) - scene.HAND
        assert (x, h) == pytest.approx((scene.REACH, z), abs=1e-9)
        assert a2 + wrist == pytest.approx(-math.pi / 2)  # the hand hangs straight down


def test_an_animation_starts_on_the_previous_state_and_ends_on_the_new_one():
    for a, name in enumerate(ACTIONS):
        s = a_state(lambda st, i: W.succeeds[i, a])
        poses = frames(keyframes(W.decode(s), a, W.decode(int(W.next_state[s, a]))))
        assert poses[0] == pose_of(W.decode(s)), name
        assert poses[-1] == pose_of(W.decode(int(W.next_state[s, a]))), name
        assert 0.5 * scene.FPS <= len(poses) <= 1.0 * scene.FPS + 1, name


def test_a_grasp_lowers_closes_and_lifts_the_cube_which_then_moves_with_the_hand():
    s = a_state(lambda st, i: W.succeeds[i, ACTIONS.index("grasp")])
    after = W.decode(int(W.next_state[s, 2]))
    poses = frames(keyframes(W.decode(s), 2, after))
    lowest = min(p.hand_z for p in poses)
    assert lowest < scene.CARRY_Z - scene.CUBE
    assert poses[-1].held == after.held and poses[-1].grip == scene.GRIP_CLOSED
    held = [p for p in poses if p.held]
    assert held and all(p.grip == scene.GRIP_CLOSED for p in held)
    # Once held, the cube's drawn position is the hand's; it leaves the table cubes.
    assert after.held not in poses[-1].cubes


def test_a_failed_action_shakes_and_returns_to_the_same_pose():
    s = a_state(lambda st, i: not W.succeeds[i, 0])  # left at position 0
    poses = frames(keyframes(W.decode(s), 0, W.decode(s)))
    yaws = [p.yaw for p in poses]
    assert max(yaws) > yaws[0] and min(yaws) < yaws[0]
    assert max(abs(y - yaws[0]) for y in yaws) <= math.radians(scene.SHAKE_DEG) + 1e-9
    assert poses[-1] == poses[0]


def test_a_rotation_carries_the_held_cube_along_the_arc():
    s = a_state(lambda st, i: st.held is not None and W.succeeds[i, 1])
    poses = frames(keyframes(W.decode(s), 1, W.decode(int(W.next_state[s, 1]))))
    radii = [math.hypot(*hand_position(p)[:2]) for p in poses]
    assert np.allclose(radii, scene.REACH)
    assert all(p.held == W.decode(s).held for p in poses)


def test_position_zero_is_on_the_teachers_left_of_the_camera():
    # The camera looks along +x, so its left is +y.
    ys = [scene.spot(p)[1] for p in range(4)]
    assert ys == sorted(ys, reverse=True)


def test_a_viser_client_is_told_its_session_by_its_websocket_path():
    """Pins the one private viser detail the scene relies on (see ``_session_of``); the browser
    tests check the whole path (a page's iframe shows its own session)."""
    from types import SimpleNamespace

    import websockets

    from tests.webui.conftest import _free_port

    server = SceneServer(port=_free_port())
    port = server.start()
    live = server.server._websock_server._live_connections

    async def session_named_by(path):
        proto = f"viser-v{viser.__version__}"
        async with websockets.connect(f"ws://127.0.0.1:{port}{path}", subprotocols=[proto]):
            deadline = time.time() + 10
            while not live and time.time() < deadline:
                await asyncio.sleep(0.02)
            (client_id,) = live.keys()
            return scene._session_of(server.server, SimpleNamespace(client_id=client_id))

    def run(path):  # in its own thread: playwright may own this thread's event loop
        with ThreadPoolExecutor(1) as pool:
            return pool.submit(asyncio.run, session_named_by(path)).result()

    try:
        assert run("/session/abc123") == "abc123"
        time.sleep(0.2)
        assert run("/") is None
    finally:
        server.stop()
