"""The 3D scene (viser): each session's robot, drawn from the poses of :mod:`server.scene.pose`.

Each page shows its own session's robot. The page embeds viser's client (served by
``server/scene/relay.py`` on the page's own origin) whose websocket address names the session
(``/scene/session/<id>``, proxied to viser's ``/<relay key>/session/<id>``, see
:meth:`SceneServer.upstream_path`); on connect we read that path and build the scene for that
client only (``client.scene``). viser listens on loopback only, and a client that connects to
it directly (without the relay's key, a secret of this process) is shown nothing. Every
client watching a session is animated together; a client that connects later starts from the
pose on screen. One worker thread per session plays its queue of moves and ends when the queue
has been idle for ``IDLE_S`` seconds (the next move starts a new one).
"""

from __future__ import annotations

import json
import math
import pathlib
import queue
import secrets
import threading
import time

import viser

from parlance.learner.world import COLOURS, State, default_world
from parlance.server.scene import viser_adapter
from parlance.server.scene.pose import (
    CAMERA_LOOK_AT,
    CAMERA_POSITION,
    CARRY_Z,
    CUBE,
    FORE,
    FPS,
    HAND,
    SHOULDER_Z,
    UPPER,
    Pose,
    cube_positions,
    frames,
    hand_position,
    joint_angles,
    keyframes,
    pose_of,
    spot,
)

WEBSOCKET_PREFIX = "/session/"
IDLE_S = 5.0


def _rgb(hex_colour: str) -> tuple[int, int, int]:
    return tuple(int(hex_colour[i:i + 2], 16) for i in (1, 3, 5))  # type: ignore[return-value]


def _colours() -> dict:
    """The page's colours (``webui/colours.json``, the one place they are defined) as RGB."""
    from parlance import webui

    path = pathlib.Path(next(iter(webui.__path__))) / "colours.json"
    data = json.loads(path.read_text(encoding="utf-8"))
    scene = {k: _rgb(v) for k, v in data["scene"].items() if isinstance(v, str)}
    scene["cubes"] = {c: _rgb(v) for c, v in data["cubes"].items()}
    scene["ghost_opacity"] = data["scene"]["ghost_opacity"]
    return scene


COLOURS_RGB = _colours()


def scene_path(session_id: str) -> str:
    """The path of viser's websocket that makes a client show ``session_id``."""
    return WEBSOCKET_PREFIX + session_id


def _rot_z(angle: float) -> tuple[float, float, float, float]:
    return (math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2))


def _pitch(angle: float) -> tuple[float, float, float, float]:
    """Turns a link's +x axis up by ``angle`` (a rotation about -y)."""
    return (math.cos(-angle / 2), 0.0, math.sin(-angle / 2), 0.0)


class _ClientScene:
    """The scene of one browser tab: built once, then moved by :meth:`draw`."""

    def __init__(self, client: viser.ClientHandle, pose: Pose, ghost: State | None) -> None:
        s, rgb = client.scene, COLOURS_RGB
        self.client = client
        s.add_box("/table", color=rgb["table"], dimensions=(0.78, 0.95, 0.04), position=(0.27, 0, -0.02))
        for p in range(4):
            x, y = spot(p)
            s.add_cylinder(
                f"/marks/spot{p}", radius=CUBE * 0.85, height=0.004, color=rgb["spot"],
                position=(x, y, 0.002), cast_shadow=False,
            )
            s.add_label(
                f"/marks/label{p}", str(p + 1), position=(x * 1.3, y * 1.3, 0.01),
                anchor="center-center", font_size_mode="scene", font_scene_height=0.05,
            )
        s.add_cylinder("/robot/base", radius=0.09, height=0.06, color=rgb["dark"], position=(0, 0, 0.03))
        self.turret = s.add_frame("/robot/turret", show_axes=False)
        s.add_cylinder(
            "/robot/turret/column", radius=0.05, height=SHOULDER_Z, color=rgb["metal"],
            position=(0, 0, SHOULDER_Z / 2),
        )
        self.shoulder = s.add_frame("/robot/turret/shoulder", show_axes=False, position=(0, 0, SHOULDER_Z))
        s.add_icosphere("/robot/turret/shoulder/joint", radius=0.045, color=rgb["dark"])
        s.add_box("/robot/turret/shoulder/upper", color=rgb["arm"], dimensions=(UPPER, 0.05, 0.05),
                  position=(UPPER / 2, 0, 0))
        self.elbow = s.add_frame("/robot/turret/shoulder/elbow", show_axes=False, position=(UPPER, 0, 0))
        s.add_icosphere("/robot/turret/shoulder/elbow/joint", radius=0.035, color=rgb["dark"])
        s.add_box("/robot/turret/shoulder/elbow/fore", color=rgb["arm"], dimensions=(FORE, 0.04, 0.04),
                  position=(FORE / 2, 0, 0))
        wrist = "/robot/turret/shoulder/elbow/wrist"
        self.wrist = s.add_frame(wrist, show_axes=False, position=(FORE, 0, 0))
        # In the wrist frame +x points down towards the cube.
        s.add_icosphere(f"{wrist}/joint", radius=0.028, color=rgb["dark"])
        s.add_box(f"{wrist}/palm", color=rgb["dark"], dimensions=(0.025, CUBE + 0.06, 0.035),
                  position=(HAND - CUBE / 2 - 0.02, 0, 0))
        s.add_box(f"{wrist}/stem", color=rgb["metal"], dimensions=(HAND - CUBE / 2 - 0.02, 0.02, 0.02),
                  position=((HAND - CUBE / 2 - 0.02) / 2, 0, 0))
        self.fingers = [
            s.add_box(f"{wrist}/finger{i}", color=rgb["metal"], dimensions=(CUBE * 0.9, 0.012, 0.03))
            for i in range(2)
        ]
        self.cubes = {
            c: s.add_box(f"/cubes/{c}", color=rgb["cubes"][c], dimensions=(CUBE,) * 3) for c in COLOURS
        }
        self.ghosts = {
            c: s.add_box(f"/ghost/{c}", color=rgb["cubes"][c], dimensions=(CUBE * 1.06,) * 3,
                         opacity=rgb["ghost_opacity"],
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

    def __init__(self, port: int = 8080) -> None:
        self.port = port
        self.host = viser_adapter.LOOPBACK
        self.relay_key = secrets.token_urlsafe(24)
        self.server: viser.ViserServer | None = None
        self._sessions: dict[str, _Session] = {}
        self._lock = threading.RLock()
        self._stopping = threading.Event()
        self.started: dict[str, float] = {}
        """When (``time.time()``) each session's latest animation began: for latency checks."""

    # Lifecycle.

    def start(self) -> int:
        """Start viser; returns the port it really listens on (it moves on when busy). Raises
        :class:`server.viser_adapter.ViserIncompatible` when viser lacks what the scene reads."""
        self._stopping.clear()
        self.server = viser_adapter.start(self.port)
        try:
            viser_adapter.check(self.server)
        except viser_adapter.ViserIncompatible:
            viser_adapter.stop(self.server)
            self.server = None
            raise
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
            viser_adapter.stop(self.server)
            self.server = None

    def upstream_path(self, session_id: str) -> str:
        """viser's websocket path that shows ``session_id``: the relay's key, then the session."""
        return f"/{self.relay_key}{scene_path(session_id)}"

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

    def reset_view(self, session_id: str) -> int:
        """Put the camera of every viewer of the session back where it starts; returns how many."""
        with self._lock:
            session = self._sessions.get(session_id)
            views = [] if session is None else list(session.clients.values())
        for view in views:
            view.client.camera.position = CAMERA_POSITION
            view.client.camera.look_at = CAMERA_LOOK_AT
            view.client.camera.up_direction = (0.0, 0.0, 1.0)
        return len(views)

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

    def workers(self) -> int:
        """Animation threads alive now (one per session with moves still to play)."""
        with self._lock:
            return sum(s.thread is not None and s.thread.is_alive() for s in self._sessions.values())

    # Internals.

    def _session(self, session_id: str, state: int = 0) -> _Session:
        with self._lock:
            if session_id not in self._sessions:
                self._sessions[session_id] = _Session(state)
            return self._sessions[session_id]

    def _ensure_worker(self, session_id: str, session: _Session) -> None:
        """Called under the lock, after a put: a worker that saw an empty queue under the lock
        has already cleared ``session.thread``, so no move is left without a player."""
        if session.thread is None:
            session.thread = threading.Thread(
                target=self._play, args=(session_id, session), daemon=True, name="parlance-scene"
            )
            session.thread.start()

    def _next(self, session: _Session):
        """The next queued move, or None when the session is done or has been idle ``IDLE_S``."""
        while not self._stopping.is_set():
            try:
                return session.queue.get(timeout=IDLE_S)
            except queue.Empty:
                with self._lock:
                    if session.queue.empty():
                        session.thread = None
                        return None
        return None

    def _play(self, session_id: str, session: _Session) -> None:
        world = default_world()
        while (item := self._next(session)) is not None:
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
        with self._lock:
            if session.thread is threading.current_thread():
                session.thread = None

    def _connect(self, client: viser.ClientHandle) -> None:
        session_id = _session_of(self.server, client, self.relay_key)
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


def _session_of(server: viser.ViserServer | None, client: viser.ClientHandle,
                relay_key: str) -> str | None:
    """The session named by the client's websocket path (``/<relay key>/session/<id>``), or
    None (a client that did not come through the relay)."""
    path = None if server is None else viser_adapter.websocket_path(server, client.client_id)
    prefix = f"/{relay_key}{WEBSOCKET_PREFIX}"
    if path is None or not secrets.compare_digest(path[:len(prefix)], prefix):
        return None
    return path[len(prefix):] or None
