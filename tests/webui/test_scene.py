"""server/scene/pose.py and server/scene/robots.py: a state becomes a pose, an action a few key poses, a
websocket path a session; every cube stays in view; a session's animation thread ends when idle.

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

from parlance.learner.world import ACTIONS, default_world
from parlance.server.scene import robots as scene
from parlance.server.scene import viser_adapter
from parlance.server.scene import pose as pose_maths
from parlance.server.scene.robots import SceneServer
from parlance.server.scene.pose import (
    arm_points,
    cube_visibility,
    frames,
    hand_position,
    joint_angles,
    keyframes,
    pose_of,
)
from tests.webui.conftest import _free_port

W = default_world()


def a_state(predicate):
    return next(s for s in range(W.n_states) if predicate(W.decode(s), s))


def test_the_hand_reaches_every_height_it_is_asked_to():
    for z in (pose_maths.level_z(0), pose_maths.level_z(1), pose_maths.level_z(2), pose_maths.CARRY_Z):
        shoulder, elbow, wrist = joint_angles(z)
        a1, a2 = shoulder, shoulder + elbow
        x = pose_maths.UPPER * math.cos(a1) + pose_maths.FORE * math.cos(a2)
        h = pose_maths.SHOULDER_Z + pose_maths.UPPER * math.sin(a1) + pose_maths.FORE * math.sin(a2) - pose_maths.HAND
        assert (x, h) == pytest.approx((pose_maths.REACH, z), abs=1e-9)
        assert a2 + wrist == pytest.approx(-math.pi / 2)  # the hand hangs straight down


def test_an_animation_starts_on_the_previous_state_and_ends_on_the_new_one():
    for a, name in enumerate(ACTIONS):
        s = a_state(lambda st, i: W.succeeds[i, a])
        poses = frames(keyframes(W.decode(s), a, W.decode(int(W.next_state[s, a]))))
        assert poses[0] == pose_of(W.decode(s)), name
        assert poses[-1] == pose_of(W.decode(int(W.next_state[s, a]))), name
        assert 0.5 * pose_maths.FPS <= len(poses) <= 1.0 * pose_maths.FPS + 1, name


def test_a_grasp_lowers_closes_and_lifts_the_cube_which_then_moves_with_the_hand():
    s = a_state(lambda st, i: W.succeeds[i, ACTIONS.index("grasp")])
    after = W.decode(int(W.next_state[s, 2]))
    poses = frames(keyframes(W.decode(s), 2, after))
    lowest = min(p.hand_z for p in poses)
    assert lowest < pose_maths.CARRY_Z - pose_maths.CUBE
    assert poses[-1].held == after.held and poses[-1].grip == pose_maths.GRIP_CLOSED
    held = [p for p in poses if p.held]
    assert held and all(p.grip == pose_maths.GRIP_CLOSED for p in held)
    # Once held, the cube's drawn position is the hand's; it leaves the table cubes.
    assert after.held not in poses[-1].cubes


def test_a_failed_action_shakes_and_returns_to_the_same_pose():
    s = a_state(lambda st, i: not W.succeeds[i, 0])  # left at position 0
    poses = frames(keyframes(W.decode(s), 0, W.decode(s)))
    yaws = [p.yaw for p in poses]
    assert max(yaws) > yaws[0] and min(yaws) < yaws[0]
    assert max(abs(y - yaws[0]) for y in yaws) <= math.radians(pose_maths.SHAKE_DEG) + 1e-9
    assert poses[-1] == poses[0]


def test_a_rotation_carries_the_held_cube_along_the_arc():
    s = a_state(lambda st, i: st.held is not None and W.succeeds[i, 1])
    poses = frames(keyframes(W.decode(s), 1, W.decode(int(W.next_state[s, 1]))))
    radii = [math.hypot(*hand_position(p)[:2]) for p in poses]
    assert np.allclose(radii, pose_maths.REACH)
    assert all(p.held == W.decode(s).held for p in poses)


def test_position_zero_is_on_the_teachers_left_of_the_camera():
    # The camera faces the robot (it looks along -x), so its left is -y.
    cam, look = np.array(pose_maths.CAMERA_POSITION), np.array(pose_maths.CAMERA_LOOK_AT)
    forward = look - cam
    left = np.cross([0.0, 0.0, 1.0], forward)
    along_left = [float(np.dot(np.r_[pose_maths.spot(p), 0.0] - look, left)) for p in range(4)]
    assert along_left == sorted(along_left, reverse=True)


def test_the_arm_points_follow_the_kinematics_to_the_hand():
    p = pose_of(W.decode(0))
    joints = arm_points(p)
    assert np.linalg.norm(joints["elbow"] - joints["shoulder"]) == pytest.approx(pose_maths.UPPER)
    assert np.linalg.norm(joints["wrist"] - joints["elbow"]) == pytest.approx(pose_maths.FORE)
    assert joints["hand"] == pytest.approx(joints["wrist"] - [0, 0, pose_maths.HAND])


def test_every_cube_is_at_least_half_visible_from_the_default_camera_in_every_state():
    """No cube hides behind the arm or another cube in any of the 624 states (issue 14)."""
    worst = {s: min(cube_visibility(pose_of(W.decode(s))).values()) for s in range(W.n_states)}
    hidden = {W.decode(s).render(): round(v, 2) for s, v in worst.items() if v < 0.5}
    assert hidden == {}


def test_the_visibility_check_sees_a_cube_behind_the_arm_from_behind_the_robot():
    """The check can fail: from the old camera (behind the robot) the arm hides cubes."""
    behind = (-0.28, 0.0, 0.78)
    worst = min(min(cube_visibility(pose_of(W.decode(s)), camera=behind).values())
                for s in range(W.n_states))
    assert worst < 0.5


def test_a_viser_client_is_told_its_session_by_its_websocket_path_and_only_through_the_relay():
    """Pins the one private viser detail the scene relies on (see ``_session_of``); the browser
    tests check the whole path (a page's iframe shows its own session). A client that connects
    to viser's port itself, without the relay's key, is shown no session."""
    from types import SimpleNamespace

    import websockets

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
            return scene._session_of(server.server, SimpleNamespace(client_id=client_id),
                                     server.relay_key)

    def run(path):  # in its own thread: playwright may own this thread's event loop
        with ThreadPoolExecutor(1) as pool:
            return pool.submit(asyncio.run, session_named_by(path)).result()

    try:
        assert run(server.upstream_path("abc123")) == "abc123"
        for path in ("/session/abc123", f"/{server.relay_key[:-1]}/session/abc123", "/"):
            time.sleep(0.2)
            assert run(path) is None
    finally:
        server.stop()


def test_the_viser_adapter_refuses_a_viser_without_the_internals_it_reads(monkeypatch):
    from types import SimpleNamespace

    with pytest.raises(viser_adapter.ViserIncompatible, match="websocket connections"):
        viser_adapter.check(SimpleNamespace())
    monkeypatch.setattr(viser, "__version__", "9.0.0")
    with pytest.raises(viser_adapter.ViserIncompatible, match="not supported"):
        viser_adapter.check(SimpleNamespace())


def test_the_scene_page_is_visers_client_with_its_developer_panel_hidden():
    page = viser_adapter.client_page()
    assert page.startswith("<!doctype html>")
    head = page[: page.index("</head>")]
    assert "floating-panel" in head and "display: none" in head


def test_a_sessions_animation_thread_ends_once_idle_and_a_new_move_starts_another(monkeypatch):
    monkeypatch.setattr(scene, "IDLE_S", 0.2)
    server = SceneServer(port=_free_port())
    server.start()
    try:
        for sid in ("a", "b", "c"):
            server.show(sid, 0, None, 0, None)
        assert server.workers() >= 1
        deadline = time.time() + 5
        while server.workers() and time.time() < deadline:
            time.sleep(0.05)
        assert server.workers() == 0
        server.show("a", 0, 1, int(W.next_state[0, 1]), None)
        assert server.workers() == 1
        deadline = time.time() + 5
        while server._sessions["a"].pose != pose_of(W.decode(int(W.next_state[0, 1]))) and time.time() < deadline:
            time.sleep(0.05)
        assert server._sessions["a"].pose == pose_of(W.decode(int(W.next_state[0, 1])))
    finally:
        server.stop()
