"""The scene's pure pose maths: a world state becomes numbers to draw, an action a few key poses.

A :class:`Pose` says where the arm points, how high the hand is, how open the gripper is and
where each cube sits; :func:`keyframes` plays an action as key poses and :func:`interpolate`
moves between two of them. :func:`arm_points` and :func:`cube_visibility` say what the default
camera sees, so a test can check that no cube is ever hidden (issue 14). No viser, no threads.

World layout (z up, metres): the base stands at the origin; positions 0..3 lie on an arc of
radius ``REACH`` in front of it (+x). The camera faces the robot from across the table (it looks
along -x, as a teacher sitting opposite the robot would), so the arm is always behind the cubes
it works on; position 0 is on the camera's left (-y), so "left" moves the arm to the left as the
teacher sees it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from parlance.learner.world import ACTIONS, State

# Geometry.
CUBE = 0.07
REACH = 0.42
ANGLES = np.radians([-48.0, -16.0, 16.0, 48.0])  # position i -> yaw of the arm
SHOULDER_Z = 0.20
UPPER, FORE = 0.30, 0.30
HAND = 0.11  # wrist joint to the centre of a held cube
CARRY_Z = 2 * CUBE + CUBE / 2 + 0.035  # a held cube clears a full stack
GRIP_OPEN, GRIP_CLOSED = 0.0, 1.0
# Link radii for the visibility check (the drawn boxes are 0.05 and 0.04 wide, joints 0.045).
UPPER_RADIUS, FORE_RADIUS, WRIST_RADIUS = 0.035, 0.03, 0.045
# The camera looks at the table from across it, a little above (framed on the four positions).
CAMERA_POSITION = (0.88, 0.0, 0.6)
CAMERA_LOOK_AT = (0.2, 0.0, 0.05)

# Timing of the animations (seconds).
FPS = 30
ROTATE_S = 0.7
LOWER_S, CLOSE_S = 0.3, 0.15
SHAKE_S, SHAKE_DEG = 0.5, 5.0


def spot(position: int) -> np.ndarray:
    """(x, y) of table position 0..3."""
    a = ANGLES[position]
    return np.array([REACH * math.cos(a), REACH * math.sin(a)])


def level_z(level: int) -> float:
    """Height of the centre of a cube at stack level 0 (on the table) or 1 (on a cube)."""
    return CUBE / 2 + level * CUBE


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


def arm_points(pose: Pose) -> dict[str, np.ndarray]:
    """World xyz of the shoulder, elbow and wrist joints and of the hand (a held cube's centre)."""
    shoulder, elbow, _ = joint_angles(pose.hand_z)
    direction = np.array([math.cos(pose.yaw), math.sin(pose.yaw), 0.0])
    up = np.array([0.0, 0.0, 1.0])
    s = SHOULDER_Z * up
    e = s + UPPER * (math.cos(shoulder) * direction + math.sin(shoulder) * up)
    a2 = shoulder + elbow
    w = e + FORE * (math.cos(a2) * direction + math.sin(a2) * up)
    return {"shoulder": s, "elbow": e, "wrist": w, "hand": np.array(hand_position(pose))}


# ---------------------------------------------------------------------------------------------
# What the default camera sees.


def _segment_distances(origin: np.ndarray, targets: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Shortest distance between each segment origin-targets[i] and the segment a-b, shape (n,)."""
    d1 = targets - origin  # (n, 3)
    d2 = b - a
    r = origin - a
    aa = np.einsum("ij,ij->i", d1, d1)
    e, f = d2 @ d2, d2 @ r
    c, bb = d1 @ r, d1 @ d2
    denom = aa * e - bb * bb
    s = np.where(denom > 1e-12, np.clip((bb * f - c * e) / np.where(denom > 1e-12, denom, 1.0), 0, 1), 0.0)
    t = (bb * s + f) / e
    s = np.where(t < 0, np.clip(-c / aa, 0, 1), np.where(t > 1, np.clip((bb - c) / aa, 0, 1), s))
    t = np.clip(t, 0, 1)
    gap = (origin + s[:, None] * d1) - (a + t[:, None] * d2)
    return np.linalg.norm(gap, axis=1)


def _rays_hit_box(origin: np.ndarray, targets: np.ndarray, centre, half: float) -> np.ndarray:
    """Whether each segment origin-targets[i] passes through the axis-aligned cube (slab test)."""
    d = targets - origin
    lo, hi = np.asarray(centre) - half, np.asarray(centre) + half
    with np.errstate(divide="ignore", invalid="ignore"):
        ta, tb = (lo - origin) / d, (hi - origin) / d
    near = np.where(np.isnan(ta), -np.inf, np.minimum(ta, tb)).max(axis=1)
    far = np.where(np.isnan(tb), np.inf, np.maximum(ta, tb)).min(axis=1)
    return np.maximum(near, 0.0) <= np.minimum(far, 1.0 - 1e-6)


def _face_points(centre, camera: np.ndarray, half: float) -> list[np.ndarray]:
    """Points just outside the faces of a cube that face the camera (3 x 3 on each face)."""
    centre = np.asarray(centre, dtype=float)
    out = []
    grid = (-0.6, 0.0, 0.6)
    for axis in range(3):
        sign = 1.0 if camera[axis] > centre[axis] else -1.0
        if abs(camera[axis] - centre[axis]) < half:
            continue
        others = [k for k in range(3) if k != axis]
        for u in grid:
            for v in grid:
                p = centre.copy()
                p[axis] += sign * half * 1.001
                p[others[0]] += u * half
                p[others[1]] += v * half
                out.append(p)
    return out


def cube_visibility(pose: Pose, camera=CAMERA_POSITION) -> dict[str, float]:
    """For each cube, the fraction of points on its camera-facing faces that the camera sees
    past the arm's links (as capsules) and the other cubes."""
    cam = np.asarray(camera, dtype=float)
    joints = arm_points(pose)
    links = [
        (joints["shoulder"], joints["elbow"], UPPER_RADIUS),
        (joints["elbow"], joints["wrist"], FORE_RADIUS),
        (joints["wrist"], joints["wrist"] + 0.6 * (joints["hand"] - joints["wrist"]), WRIST_RADIUS),
    ]
    centres = dict(pose.cubes)
    if pose.held:
        centres[pose.held] = tuple(joints["hand"])
    half = CUBE / 2
    out = {}
    for colour, centre in centres.items():
        points = np.array(_face_points(centre, cam, half))
        hidden = np.zeros(len(points), dtype=bool)
        for a, b, radius in links:
            hidden |= _segment_distances(cam, points, a, b) < radius
        for other_colour, other in centres.items():
            if other_colour != colour:
                hidden |= _rays_hit_box(cam, points, other, half)
        out[colour] = float(1.0 - hidden.mean())
    return out
