"""The 3D scene: a robot arm on a table with four marked positions and three cubes (viser).

A world state becomes a :class:`Pose` (where the arm points, how high the hand is, how open the
gripper is, where each cube sits); an action is played as a few key poses (:func:`keyframes`) and
animated by interpolating between consecutive ones (:func:`interpolate`). Nothing here knows
about learning: the server says which state to show, which action led to it, and which goal to
draw as translucent "ghost" cubes.

Each page shows its own session's robot. The page embeds viser in an iframe whose websocket
address names the session (``http://HOST:PORT/?websocket=ws://HOST:PORT/session/<id>``, see
:func:`scene_path`); viser serves its client at any websocket path, and on connect we read that
path and build the scene for that client only (``client.scene``). Every client watching a
session is animated together; a client that connects later starts from the pose on screen.

World layout (z up, metres): the base stands at the origin; positions 0..3 lie on an arc of
radius ``REACH`` in front of it (+x), position 0 on the teacher's left (+y), so "left" really
moves the arm to the left as seen from the default camera, which sits behind the robot.
"""

from __future__ import annotations

import math
import queue
import threading
import time
from dataclasses import dataclass, field, replace
from urllib.parse import unquote

import numpy as np
import viser

from learner.world import ACTIONS, COLOURS, State, default_world

# Geometry.
CUBE = 0.07
REACH = 0.42
ANGLES = np.radians([48.0, 16.0, -16.0, -48.0])  # position i -> yaw of the arm
SHOULDER_Z = 0.20
UPPER, FORE = 0.30, 0.30
HAND = 0.11  # wrist joint to the centre of a held cube
CARRY_Z = 2 * CUBE + CUBE / 2 + 0.035  # a held cube clears a full stack
GRIP_OPEN, GRIP_CLOSED = 0.0, 1.0
# The camera looks over the robot's shoulder at the table (framed on the four positions).
CAMERA_POSITION = (-0.28, 0.0, 0.78)
CAMERA_LOOK_AT = (0.34, 0.0, 0.04)

RGB = {"red": (215, 48, 39), "green": (26, 152, 80), "blue": (49, 110, 205)}
TABLE_RGB = (196, 164, 120)
METAL = (120, 126, 138)
DARK = (60, 64, 72)

# Timing of the animations (seconds).
FPS = 30
ROTATE_S = 0.7
LOWER_S, CLOSE_S = 0.3, 0.15
SHAKE_S, SHAKE_DEG = 0.5, 5.0

WEBSOCKET_PREFIX = "/session/"


def scene_path(session_id: str) -> str:
    """The websocket path that makes a viser client show ``session_id``."""
    return WEBSOCKET_PREFIX + session_id


def spot(position: int) -> np.ndarray:
    """(x, y) of table position 0..3."""
    a = ANGLES[position]
    return np.array([REACH * math.cos(a), REACH * math.sin(a)])


def level_z(level: int) -> float:
    """Height of the centre of a cube at stack level 0 (on the table) or 1 (on a cube)."""
    return CUBE / 2 + level * CUBE


# ---------------------------------------------------------------------------------------------
# Poses: a world state as numbers, and interpolation between two of them.


@dataclass(frozen=True)
class Pose:
    """Everything the scene draws. ``cubes`` holds the cubes on the table (colour -> xyz); the
    ``held`` cube is drawn in the gripper. ``grip`` is 0 open .. 1 closed."""

    yaw: float
    hand_z: float
    grip: float
    held: str | None
    cubes: dict[str, tuple[float, float, float]] = field(default_factory=dict)


def cube_positions(state: State) -> dict[str, tuple[float, float, float]]:
    out = {}
    for p, stack in enumerate(state.stacks):
        x, y = spot(p)
        for level, colour in enumerate(stack):
            out[colour] = (float(x), float(y), level_z(level))
    return out


def pose_of(state: State) -> Pose:
    """The resting pose of a state: hand up over the arm's position."""
    return Pose(
        yaw=float(ANGLES[state.arm]),
        hand_z=CARRY_Z,
        grip=GRIP_CLOSED if state.held else GRIP_OPEN,
        held=state.held,
        cubes=cube_positions(state),
    )


def keyframes(before: State, action: int | None, after: State) -> list[tuple[Pose, float]]:
    """Key poses of an action and the seconds to reach each one from the previous.

    The first entry is the pose of ``before`` (duration 0). A failed action (``before == after``)
    is a small shake of the arm; ``action=None`` jumps straight to ``after``.
    """
    start, end = pose_of(before), pose_of(after)
    if action is None:
        return [(end, 0.0)]
    name = ACTIONS[action]
    if before == after:
        d = math.radians(SHAKE_DEG)
        wobble = [d, -d, d / 2, 0.0]
        return [(start, 0.0)] + [
            (replace(start, yaw=start.yaw + w), SHAKE_S / len(wobble)) for w in wobble
        ]
    if name in ("left", "right"):
        return [(start, 0.0), (end, ROTATE_S)]
    stack = before.stacks[before.arm]
    if name == "grasp":
        # Lower onto the top cube, close on it, lift it (from then on it rides in the hand).
        down = replace(start, hand_z=level_z(len(stack) - 1))
        shut = replace(down, grip=GRIP_CLOSED)
        lifted = replace(shut, held=after.held, cubes=end.cubes)
        return [(start, 0.0), (down, LOWER_S), (shut, CLOSE_S), (lifted, 0.0), (end, LOWER_S)]
    # release: lower the cube onto the stack, open, rise.
    down = replace(start, hand_z=level_z(len(stack)))
    let_go = replace(down, held=None, cubes=end.cubes)
    opened = replace(let_go, grip=GRIP_OPEN)
    return [(start, 0.0), (down, LOWER_S), (let_go, 0.0), (opened, CLOSE_S), (end, LOWER_S)]


def _ease(t: float) -> float:
    return t * t * (3.0 - 2.0 * t)


def interpolate(a: Pose, b: Pose, t: float) -> Pose:
    """The pose a fraction ``t`` of the way from ``a`` to ``b`` (eased). Cubes and the held cube
    are those of ``a`` until ``t`` reaches 1: key poses only change them where they coincide."""
    if t >= 1.0:
        return b
    s = _ease(max(0.0, t))
    return replace(
        a,
        yaw=a.yaw + (b.yaw - a.yaw) * s,
        hand_z=a.hand_z + (b.hand_z - a.hand_z) * s,
        grip=a.grip + (b.grip - a.grip) * s,
    )


def frames(keys: list[tuple[Pose, float]], fps: int = FPS) -> list[Pose]:
    """The poses to draw, one per frame, ending exactly on the last key pose."""
    out = [keys[0][0]]
    for (a, _), (b, seconds) in zip(keys, keys[1:]):
        n = max(1, round(seconds * fps)) if seconds > 0 else 1
        out.extend(interpolate(a, b, (i + 1) / n) for i in range(n))
    return out


# ---------------------------------------------------------------------------------------------
# Arm kinematics: the hand hangs straight down at (REACH, hand_z) in the arm's vertical plane.


def _rot_z(angle: float) -> tuple[float, float, float, float]:
    return (math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2))


def _pitch(angle: float) -> tuple[float, float, float, float]:
    """Turns a link's +x axis up by ``angle`` (a rotation about -y)."""
    return (math.cos(-angle / 2), 0.0, math.sin(-angle / 2), 0.0)


def joint_angles(hand_z: float) -> tuple[float, float, float]:
    """(shoulder, elbow, wrist) pitch angles, each relative to its parent link, elbow up."""
    wx, wz = REACH, hand_z + HAND - SHOULDER_Z
    d = min(math.hypot(wx, wz), UPPER + FORE - 1e-6)
    shoulder = math.atan2(wz, wx) + math.acos((UPPER**2 + d**2 - FORE**2) / (2 * UPPER * d))
    ex, ez = UPPER * math.cos(shoulder), UPPER * math.sin(shoulder)
    fore = math.atan2(wz - ez, wx - ex)
    return shoulder, fore - shoulder, -math.pi / 2 - fore


def hand_position(pose: Pose) -> tuple[float, float, float]:
    return (REACH * math.cos(pose.yaw), REACH * math.sin(pose.yaw), pose.hand_z)


# ---------------------------------------------------------------------------------------------
# Drawing one client's scene.


class _ClientScene:
    """The scene of one browser tab: built once, then moved by :meth:`draw`."""

    def __init__(self, client: viser.ClientHandle, pose: Pose, ghost: State | None) -> None:
        s = client.scene
        self.client = client
        s.add_box("/table", color=TABLE_RGB, dimensions=(0.78, 0.95, 0.04), position=(0.27, 0, -0.02))
        for p in range(4):
            x, y = spot(p)
            s.add_cylinder(
                f"/marks/spot{p}", radius=CUBE * 0.85, height=0.004, color=(245, 238, 225),
                position=(x, y, 0.002), cast_shadow=False,
            )
            s.add_label(
                f"/marks/label{p}", str(p + 1), position=(x * 1.3, y * 1.3, 0.01),
                anchor="center-center", font_size_mode="scene", font_scene_height=0.05,
            )
        s.add_cylinder("/robot/base", radius=0.09, height=0.06, color=DARK, position=(0, 0, 0.03))
        self.turret = s.add_frame("/robot/turret", show_axes=False)
        s.add_cylinder(
            "/robot/turret/column", radius=0.05, height=SHOULDER_Z, color=METAL,
            position=(0, 0, SHOULDER_Z / 2),
        )
        self.shoulder = s.add_frame("/robot/turret/shoulder", show_axes=False, position=(0, 0, SHOULDER_Z))
        s.add_icosphere("/robot/turret/shoulder/joint", radius=0.045, color=DARK)
        s.add_box("/robot/turret/shoulder/upper", color=(235, 140, 40), dimensions=(UPPER, 0.05, 0.05),
                  position=(UPPER / 2, 0, 0))
        self.elbow = s.add_frame("/robot/turret/shoulder/elbow", show_axes=False, position=(UPPER, 0, 0))
        s.add_icosphere("/robot/turret/shoulder/elbow/joint", radius=0.035, color=DARK)
        s.add_box("/robot/turret/shoulder/elbow/fore", color=(235, 140, 40), dimensions=(FORE, 0.04, 0.04),
                  position=(FORE / 2, 0, 0))
        wrist = "/robot/turret/shoulder/elbow/wrist"
        self.wrist = s.add_frame(wrist, show_axes=False, position=(FORE, 0, 0))
        # In the wrist frame +x points down towards the cube.
        s.add_icosphere(f"{wrist}/joint", radius=0.028, color=DARK)
        s.add_box(f"{wrist}/palm", color=DARK, dimensions=(0.025, CUBE + 0.06, 0.035),
                  position=(HAND - CUBE / 2 - 0.02, 0, 0))
        s.add_box(f"{wrist}/stem", color=METAL, dimensions=(HAND - CUBE / 2 - 0.02, 0.02, 0.02),
                  position=((HAND - CUBE / 2 - 0.02) / 2, 0, 0))
        self.fingers = [
            s.add_box(f"{wrist}/finger{i}", color=METAL, dimensions=(CUBE * 0.9, 0.012, 0.03))
            for i in range(2)
        ]
        self.cubes = {
            c: s.add_box(f"/cubes/{c}", color=RGB[c], dimensions=(CUBE,) * 3) for c in COLOURS
        }
        self.ghosts = {
            c: s.add_box(f"/ghost/{c}", color=RGB[c], dimensions=(CUBE * 1.06,) * 3, opacity=0.3,
                         cast_shadow=False, receive_shadow=False, visible=False)
            for c in COLOURS
        }
        self.draw(pose)
        self.draw_ghost(ghost)

    def draw(self, pose: Pose) -> None:
        shoulder, elbow, wrist = joint_angles(pose.hand_z)
        self.turret.wxyz = _rot_z(pose.yaw)
        self.shoulder.wxyz = _pitch(shoulder)
        self.elbow.wxyz = _pitch(elbow)
        self.wrist.wxyz = _pitch(wrist)
        gap = (CUBE + 0.05) - 0.05 * pose.grip
        for sign, finger in zip((1, -1), self.fingers):
            finger.position = (HAND - 0.003, sign * (gap / 2 + 0.006), 0.0)
        hand = hand_position(pose)
        for colour, box in self.cubes.items():
            if colour == pose.held:
                box.position = hand
                box.wxyz = _rot_z(pose.yaw)
            else:
                box.position = pose.cubes[colour]
                box.wxyz = (1.0, 0.0, 0.0, 0.0)

    def draw_ghost(self, goal: State | None) -> None:
        where = {} if goal is None else cube_positions(goal)
        if goal is not None and goal.held:
            x, y = spot(goal.arm)
            where[goal.held] = (float(x), float(y), CARRY_Z)
        for colour, box in self.ghosts.items():
            if colour in where:
                box.position = where[colour]
            box.visible = colour in where


# ---------------------------------------------------------------------------------------------
# One session: what it shows, who watches, and the animation queue.


class _Session:
    def __init__(self, state: int) -> None:
        self.state = state  # the state the scene ends on once the queue is played
        self.pose = pose_of(default_world().decode(state))  # on screen now
        self.ghost: int | None = None
        self.clients: dict[int, _ClientScene] = {}
        self.queue: queue.Queue = queue.Queue()
        self.thread: threading.Thread | None = None


class SceneServer:
    """The viser server showing every session's robot; each browser tab watches one session."""

    def __init__(self, port: int = 8080, host: str = "127.0.0.1") -> None:
        self.port = port
        self.host = host
        self.server: viser.ViserServer | None = None
        self._sessions: dict[str, _Session] = {}
        self._lock = threading.RLock()
        self._stopping = threading.Event()
        self.started: dict[str, float] = {}
        """When (``time.time()``) each session's latest animation began: for latency checks."""

    # Lifecycle.

    def start(self) -> int:
        """Start viser; returns the port it really listens on (it moves on when busy)."""
        self._stopping.clear()
        self.server = viser.ViserServer(host=self.host, port=self.port, verbose=False)
        self.server.gui.configure_theme(show_logo=False, show_share_button=False)
        self.server.gui.main_panel.minimize()
        self.server.scene.set_up_direction("+z")
        cam = self.server.initial_camera
        cam.position, cam.look_at, cam.up = CAMERA_POSITION, CAMERA_LOOK_AT, (0.0, 0.0, 1.0)
        self.server.on_client_connect(self._connect)
        self.server.on_client_disconnect(self._disconnect)
        self.port = self.server.get_port()
        return self.port

    def stop(self) -> None:
        self._stopping.set()
        with self._lock:
            sessions = list(self._sessions.values())
        for s in sessions:
            s.queue.put(None)
        if self.server is not None:
            self.server.stop()
            self.server = None

    # What the server calls.

    def show(
        self,
        session_id: str,
        previous_state: int,
        action: int | None,
        state: int,
        ghost_goal: int | None,
    ) -> None:
        """Animate ``action`` from ``previous_state`` to ``state`` for that session's viewers, in
        the background; a failed action (same state) shakes. ``ghost_goal`` (or None) is drawn
        as translucent cubes once the animation ends."""
        session = self._session(session_id, previous_state)
        with self._lock:
            session.state = state
            session.ghost = ghost_goal
        session.queue.put((previous_state, action, state, ghost_goal))
        self._ensure_worker(session_id, session)

    def sync(self, session_id: str, state: int, ghost_goal: int | None) -> None:
        """Show ``state`` without animation unless the scene is already heading there."""
        with self._lock:
            known = self._sessions.get(session_id)
            if known is not None and known.state == state:
                if known.ghost != ghost_goal:
                    self.show(session_id, state, None, state, ghost_goal)
                return
        self.show(session_id, state, None, state, ghost_goal)

    def forget(self, session_id: str) -> None:
        """Drop a deleted session (its viewers keep their last picture)."""
        with self._lock:
            session = self._sessions.pop(session_id, None)
        if session is not None:
            session.queue.put(None)

    def viewers(self, session_id: str) -> int:
        with self._lock:
            s = self._sessions.get(session_id)
            return 0 if s is None else len(s.clients)

    # Internals.

    def _session(self, session_id: str, state: int = 0) -> _Session:
        with self._lock:
            if session_id not in self._sessions:
                self._sessions[session_id] = _Session(state)
            return self._sessions[session_id]

    def _ensure_worker(self, session_id: str, session: _Session) -> None:
        with self._lock:
            if session.thread is None or not session.thread.is_alive():
                session.thread = threading.Thread(
                    target=self._play, args=(session_id, session), daemon=True, name="parlance-scene"
                )
                session.thread.start()

    def _play(self, session_id: str, session: _Session) -> None:
        world = default_world()
        while not self._stopping.is_set():
            try:
                item = session.queue.get(timeout=5.0)
            except queue.Empty:
                continue
            if item is None:
                return
            before, action, after, ghost = item
            poses = frames(keyframes(world.decode(before), action, world.decode(after)))
            ghost_state = None if ghost is None else world.decode(ghost)
            t0 = time.perf_counter()
            if action is not None:
                self.started[session_id] = time.time()
            for i, pose in enumerate(poses):
                with self._lock:
                    session.pose = pose
                    views = list(session.clients.values())
                for view in views:
                    try:
                        with view.client.atomic():
                            view.draw(pose)
                        view.client.flush()
                    except Exception:  # a tab closing mid-frame
                        pass
                delay = t0 + (i + 1) / FPS - time.perf_counter()
                if delay > 0 and len(poses) > 1:
                    time.sleep(delay)
            with self._lock:
                views = list(session.clients.values())
            for view in views:
                try:
                    view.draw_ghost(ghost_state)
                except Exception:
                    pass

    def _connect(self, client: viser.ClientHandle) -> None:
        session_id = _session_of(self.server, client)
        if session_id is None:
            return  # a bare viser tab: nothing to show
        session = self._session(session_id)
        world = default_world()
        with self._lock:
            pose, ghost = session.pose, session.ghost
        client.camera.position, client.camera.look_at = CAMERA_POSITION, CAMERA_LOOK_AT
        view = _ClientScene(client, pose, None if ghost is None else world.decode(ghost))
        with self._lock:
            session.clients[client.client_id] = view
            if session.pose != pose:  # an animation frame slipped in meanwhile
                view.draw(session.pose)

    def _disconnect(self, client: viser.ClientHandle) -> None:
        with self._lock:
            for session in self._sessions.values():
                session.clients.pop(client.client_id, None)


def _session_of(server: viser.ViserServer | None, client: viser.ClientHandle) -> str | None:
    """The session named by the client's websocket path (``/session/<id>``), or None.

    viser 1.x has no public accessor for the websocket request, so this reads the connection
    that its websocket server keeps per client; tests/webui pins this behaviour.
    """
    try:
        conn = server._websock_server._live_connections[client.client_id]  # type: ignore[union-attr]
        path = conn.request.path
    except (AttributeError, KeyError):
        return None
    path = unquote(path.partition("?")[0]).rstrip("/")
    if not path.startswith(WEBSOCKET_PREFIX):
        return None
    return path[len(WEBSOCKET_PREFIX):] or None

