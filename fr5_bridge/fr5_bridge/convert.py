"""Unit and rotation conversions from controller units to ROS (SI, quaternions). Pure."""

from __future__ import annotations

import math
from collections.abc import Sequence

Quaternion = tuple[float, float, float, float]     # (x, y, z, w)


def rpy_deg_to_quaternion(rx_deg: float, ry_deg: float, rz_deg: float) -> Quaternion:
    """The unit quaternion of R = Rz(rz) Ry(ry) Rx(rx) (fixed-axis X, then Y, then Z)."""
    hr, hp, hy = (math.radians(a) * 0.5 for a in (rx_deg, ry_deg, rz_deg))
    cr, sr = math.cos(hr), math.sin(hr)
    cp, sp = math.cos(hp), math.sin(hp)
    cy, sy = math.cos(hy), math.sin(hy)
    return (sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy)


def pose_to_si(pose_mm_deg: Sequence[float]) -> tuple[tuple[float, float, float], Quaternion]:
    """A controller pose (x, y, z [mm], rx, ry, rz [deg]) as (position [m], quaternion)."""
    x, y, z, rx, ry, rz = pose_mm_deg
    return (x * 1e-3, y * 1e-3, z * 1e-3), rpy_deg_to_quaternion(rx, ry, rz)


def deg_to_rad(values: Sequence[float]) -> list[float]:
    return [math.radians(v) for v in values]
