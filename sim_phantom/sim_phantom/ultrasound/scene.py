"""What the world tells the synthesizer about one frame (world frame, metres)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def axis_rotation(axis: int, deg: float) -> np.ndarray:
    """The rotation by ``deg`` degrees about axis 0 (x), 1 (y) or 2 (z), as a 3x3 matrix."""
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    R = np.eye(3)
    R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
    return R


@dataclass(frozen=True)
class UsScene:
    """One frame's geometry and contact, all in the world frame.

    probe_T_world: 4x4 pose of the probe frame in the world, m (columns 0..2 = the probe's x, y, z
    axes in world coordinates, column 3 = the TCP position).
    surface_z_m: the phantom's top is the horizontal plane z = surface_z_m; tissue lies below it.
    lumen_centre_m, lumen_radii_m: an axis-aligned (world) ellipsoid, m, or both None (no lumen).
    contact_force_n: noise-free probe contact force, N (>= 0).
    t_ns: the frame's time stamp, integer ns (passed through to the frame, never read as a clock).
    tissue_box_m: the phantom block, a world-axis-aligned box given by its corners
        ((x_min, y_min, z_min), (x_max, y_max, z_max)), m, or None: tissue fills the whole
        half-space below the surface plane. With a box, tissue is the part of the box below the
        surface plane (its top face is the surface; z_max only has to reach it): outside the box
        a sample is not tissue, and a beam whose face point is off the box's top does not couple.
    """

    probe_T_world: np.ndarray
    surface_z_m: float
    lumen_centre_m: np.ndarray | None
    lumen_radii_m: np.ndarray | None
    contact_force_n: float
    t_ns: int = 0
    tissue_box_m: np.ndarray | None = None

    def __post_init__(self) -> None:
        T = np.asarray(self.probe_T_world, dtype=float)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise ValueError('UsScene.probe_T_world: must be a finite 4x4 matrix')
        R = T[:3, :3]
        if not np.allclose(R.T @ R, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0.0:
            raise ValueError('UsScene.probe_T_world: rotation part is not a proper rotation')
        object.__setattr__(self, 'probe_T_world', T)
        if not math.isfinite(self.surface_z_m):
            raise ValueError(f'UsScene.surface_z_m: must be finite, got {self.surface_z_m!r}')
        if (self.lumen_centre_m is None) != (self.lumen_radii_m is None):
            raise ValueError('UsScene.lumen_centre_m, lumen_radii_m: give both or neither')
        if self.lumen_centre_m is not None:
            c = np.asarray(self.lumen_centre_m, dtype=float)
            r = np.asarray(self.lumen_radii_m, dtype=float)
            if c.shape != (3,) or not np.all(np.isfinite(c)):
                raise ValueError('UsScene.lumen_centre_m: must be 3 finite numbers')
            if r.shape != (3,) or not np.all(np.isfinite(r)) or np.any(r <= 0.0):
                raise ValueError('UsScene.lumen_radii_m: must be 3 finite numbers > 0')
            object.__setattr__(self, 'lumen_centre_m', c)
            object.__setattr__(self, 'lumen_radii_m', r)
        if not math.isfinite(self.contact_force_n) or self.contact_force_n < 0.0:
            raise ValueError(
                f'UsScene.contact_force_n: must be finite and >= 0, got {self.contact_force_n!r}')
        if isinstance(self.t_ns, bool) or not isinstance(self.t_ns, (int, np.integer)):
            raise ValueError(f'UsScene.t_ns: must be an integer (ns), got {self.t_ns!r}')
        if self.tissue_box_m is not None:
            box = np.asarray(self.tissue_box_m, dtype=float)
            if box.shape != (2, 3) or not np.all(np.isfinite(box)):
                raise ValueError('UsScene.tissue_box_m: must be None or 2 x 3 finite corners '
                                 '((x, y, z) min, (x, y, z) max), m')
            if np.any(box[0] >= box[1]):
                raise ValueError(f'UsScene.tissue_box_m: min corner must lie below the max '
                                 f'corner on every axis, got {box.tolist()!r}')
            if not box[0, 2] < self.surface_z_m <= box[1, 2] + 1e-6:
                raise ValueError(f'UsScene.tissue_box_m: the surface z = {self.surface_z_m!r} '
                                 f'must lie above the bottom and at most at the top of the box '
                                 f'(z {box[0, 2]!r} .. {box[1, 2]!r})')
            object.__setattr__(self, 'tissue_box_m', box)
