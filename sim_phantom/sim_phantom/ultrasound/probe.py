"""Geometry of a C10UR-like convex (curvilinear) probe.

Probe frame (docs/architecture.md §2): x lateral, y elevational, z along the beam into the tissue.
The origin is the TCP, the centre of the convex face where it touches the skin. The array's arc
centre is at (0, 0, -radius_m); the beam at angle theta leaves the face at
(radius sin(theta), 0, radius cos(theta) - radius) and runs radially outwards.

Why these defaults: the paper's lateral dead band of 0.03 of the image width is about 8 mm, so the
image is about 265 mm wide at full depth. A 50 mm array radius, a 70 degree field of view and an
18 cm depth give 2 (0.05 + 0.18) sin(35 deg) = 0.264 m. 128 beams x 512 samples gives 0.35 mm axial
sampling (about the pulse length at 3.5 MHz) and 0.55 degree beam spacing (1.3 mm at 9 cm depth).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ConvexProbe:
    """A convex array; lengths in metres, angles in degrees. Instances are immutable and hashable,
    so callers may cache geometry per probe."""

    radius_m: float = 0.05
    """Curvature radius of the array face, m."""
    fov_deg: float = 70.0
    """Sector opening angle between the outermost beams, degrees (0 < fov < 180)."""
    depth_m: float = 0.18
    """Imaging depth along each beam, measured from the array surface, m."""
    beams: int = 128
    """Number of scan lines (image columns of the polar frame)."""
    samples: int = 512
    """Samples per scan line (image rows of the polar frame)."""

    def __post_init__(self) -> None:
        for name in ('radius_m', 'fov_deg', 'depth_m'):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f'ConvexProbe.{name}: must be a finite number, got {v!r}')
            if v <= 0.0:
                raise ValueError(f'ConvexProbe.{name}: must be > 0, got {v!r}')
        if self.fov_deg >= 180.0:
            raise ValueError(f'ConvexProbe.fov_deg: must be < 180, got {self.fov_deg!r}')
        for name in ('beams', 'samples'):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 2:
                raise ValueError(f'ConvexProbe.{name}: must be an integer >= 2, got {v!r}')

    def beam_angles_rad(self) -> np.ndarray:
        """(beams,) beam angles, rad, from -fov/2 (beam 0, the -x side, left) to +fov/2 (+x)."""
        half = math.radians(self.fov_deg) / 2.0
        return np.linspace(-half, half, self.beams)

    def sample_depths_m(self) -> np.ndarray:
        """(samples,) depths along a beam, m, from 0 (the array surface) to depth_m."""
        return np.linspace(0.0, self.depth_m, self.samples)

    def points_probe(self) -> np.ndarray:
        """(beams, samples, 3) sample positions in the probe frame, m."""
        th = self.beam_angles_rad()[:, None]
        rr = self.radius_m + self.sample_depths_m()[None, :]
        pts = np.empty((self.beams, self.samples, 3))
        pts[..., 0] = rr * np.sin(th)
        pts[..., 1] = 0.0
        pts[..., 2] = rr * np.cos(th) - self.radius_m
        return pts

    def sample_areas_m2(self) -> np.ndarray:
        """(beams, samples) area of the image plane that each sample stands for, m^2
        ((radius + d) dtheta dd), so that mask.sum() weighted by it is a cross-section area."""
        dth = math.radians(self.fov_deg) / (self.beams - 1)
        dd = self.depth_m / (self.samples - 1)
        rr = self.radius_m + self.sample_depths_m()
        return np.broadcast_to(rr * dth * dd, (self.beams, self.samples)).copy()

    def sector_width_m(self) -> float:
        """Chord between the outermost samples at full depth, m."""
        return 2.0 * (self.radius_m + self.depth_m) * math.sin(math.radians(self.fov_deg) / 2.0)
