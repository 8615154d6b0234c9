"""The probe's motion axes and "where am I" from the measured TCP pose. Pure numpy.

DIMC and the self-probe move the probe about and along its own axes (docs/architecture.md §2:
x lateral, y elevational, z beam into the tissue). The five axes they may use, in the self-probe's
order, are ``theta_x, theta_y, theta_z, x, y``; ``z`` belongs to the force loop and is never one.

Positions are *coordinates relative to a reference pose* (the pose where an acquisition started),
expressed in the reference's probe frame: rotations as the rotation vector of ``R_ref^T R`` in
degrees, translations as ``R_ref^T (p - p_ref)`` in millimetres. They come from the measured
``fr5/tcp_pose``, never from integrated commands, so a blocked or slowed motion (the supervisor's
caps, a WARN) is seen as it is.
"""

from __future__ import annotations

import math
from collections import deque
from typing import NamedTuple

import numpy as np

AXES = ('theta_x', 'theta_y', 'theta_z', 'x', 'y')
"""Every axis DIMC or the self-probe may move, in the self-probe's order."""
ROTATION_AXES = ('theta_x', 'theta_y', 'theta_z')
SEARCH_AXES = ('theta_x', 'theta_y', 'x', 'y')
"""Axes Find may sweep: theta_z is never one (it spins the image about the beam)."""
CENTRING_AXES = ('theta_x', 'theta_y')
"""Axes Hold may centre on: a rotation. A gain per degree and one per mm are not comparable, the
demonstrations (an IMU) can only name a rotation, and Hold's rate limit and cap are angular."""

# Index of each axis in a Coords vector and in a probe-frame twist (vx, vy, vz, wx, wy, wz).
_COORD = {a: i for i, a in enumerate(AXES)}
_TWIST = {'x': 0, 'y': 1, 'theta_x': 3, 'theta_y': 4, 'theta_z': 5}


class AxisError(ValueError):
    """An unknown axis name."""


def check_axis(name: str, allowed: tuple[str, ...] = AXES) -> str:
    if name not in allowed:
        raise AxisError(f'unknown axis {name!r} (allowed: {", ".join(allowed)})')
    return name


def unit(axis: str) -> str:
    """'deg' for a rotation axis, 'mm' for a translation."""
    return 'deg' if check_axis(axis) in ROTATION_AXES else 'mm'


def coord_index(axis: str) -> int:
    return _COORD[check_axis(axis)]


class Pose(NamedTuple):
    """A measured TCP pose in the robot base frame: position [m], rotation matrix (probe axes as
    columns)."""

    p: np.ndarray
    R: np.ndarray


def quaternion_to_matrix(x: float, y: float, z: float, w: float) -> np.ndarray:
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if not math.isfinite(n) or n < 1e-9:
        raise ValueError('quaternion: must be finite and non-zero')
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def matrix_to_quaternion(R: np.ndarray) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation matrix (Shepperd's method)."""
    tr = float(np.trace(R))
    if tr > 0.0:
        s = math.sqrt(tr + 1.0) * 2.0
        return ((R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s,
                0.25 * s)
    i = int(np.argmax(np.diag(R)))
    j, k = (i + 1) % 3, (i + 2) % 3
    s = math.sqrt(1.0 + R[i, i] - R[j, j] - R[k, k]) * 2.0
    q = [0.0, 0.0, 0.0, 0.0]
    q[i] = 0.25 * s
    q[j] = (R[j, i] + R[i, j]) / s
    q[k] = (R[k, i] + R[i, k]) / s
    q[3] = (R[k, j] - R[j, k]) / s
    return q[0], q[1], q[2], q[3]


def rotation_vector(R: np.ndarray) -> np.ndarray:
    """The rotation vector (axis * angle, rad) of a rotation matrix."""
    c = max(-1.0, min(1.0, (float(np.trace(R)) - 1.0) * 0.5))
    angle = math.acos(c)
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if angle < 1e-9:
        return 0.5 * v
    if math.pi - angle < 1e-6:
        # Near 180 deg: the axis from the symmetric part.
        axis = np.sqrt(np.maximum(np.diag(R) + 1.0, 0.0) * 0.5)
        axis = np.copysign(axis, v) if np.any(v) else axis
        return axis / np.linalg.norm(axis) * angle
    return v * (angle / (2.0 * math.sin(angle)))


def rotation_matrix(rotvec: np.ndarray) -> np.ndarray:
    """Rodrigues: the rotation matrix of a rotation vector [rad]."""
    rv = np.asarray(rotvec, dtype=float)
    angle = float(np.linalg.norm(rv))
    if angle < 1e-12:
        return np.eye(3)
    k = rv / angle
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K)


def coords(pose: Pose, ref: Pose) -> np.ndarray:
    """Coordinates of ``pose`` relative to ``ref``: (theta_x, theta_y, theta_z [deg], x, y
    [mm]) in the reference's probe frame (see the module docstring)."""
    rot = np.degrees(rotation_vector(ref.R.T @ pose.R))
    trans = ref.R.T @ (pose.p - ref.p) * 1000.0
    return np.array([rot[0], rot[1], rot[2], trans[0], trans[1]])


def total_rotation_deg(c: np.ndarray) -> float:
    """Angle of the rotation away from the reference [deg]."""
    return float(np.linalg.norm(c[:3]))


def twist_towards(pose: Pose, ref: Pose, rates: np.ndarray) -> tuple[float, ...]:
    """A probe-frame twist (vx, vy, 0, wx, wy, wz) [m/s, rad/s] realising coordinate rates
    (d theta_x, d theta_y, d theta_z [deg/s], dx, dy [mm/s]) given in the reference frame.

    The reference-frame vectors are rotated into the current probe frame; the beam-axis (z)
    component of the linear part is dropped, because the beam axis belongs to the force loop."""
    to_probe = pose.R.T @ ref.R
    w = to_probe @ np.radians(np.asarray(rates[:3], dtype=float))
    v = to_probe @ (np.array([rates[3], rates[4], 0.0]) * 1e-3)
    return (float(v[0]), float(v[1]), 0.0, float(w[0]), float(w[1]), float(w[2]))


def axis_twist(axis: str, rate: float) -> tuple[float, ...]:
    """A probe-frame twist moving only ``axis`` at ``rate`` [deg/s or mm/s]."""
    t = [0.0] * 6
    i = _TWIST[check_axis(axis)]
    t[i] = math.radians(rate) if axis in ROTATION_AXES else rate * 1e-3
    return tuple(t)


class PoseHistory:
    """Measured poses of the last ``span_s`` seconds, to find where the probe was when a frame
    was taken (frames arrive a perception latency after their stamp)."""

    def __init__(self, span_s: float = 2.0) -> None:
        self._span_ns = int(span_s * 1e9)
        self._poses: deque[tuple[int, Pose]] = deque()

    def add(self, pose: Pose, t_ns: int) -> None:
        self._poses.append((t_ns, pose))
        while t_ns - self._poses[0][0] > self._span_ns:
            self._poses.popleft()

    def latest(self) -> tuple[int, Pose] | None:
        return self._poses[-1] if self._poses else None

    def at(self, t_ns: int) -> Pose | None:
        """The newest pose measured at or before ``t_ns``, else the oldest (None if empty)."""
        if not self._poses:
            return None
        best = self._poses[0][1]
        for t, pose in self._poses:
            if t > t_ns:
                break
            best = pose
        return best
