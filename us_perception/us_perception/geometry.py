"""Polar -> sector scan conversion of a convex probe, with the OpenCV remap tables built once.

Polar frame (``us/image_raw``, layout ``polar``): rows = samples along the beam (row 0 at the array
surface, the last row at ``depth_m``), columns = beams from the probe's -x side (left) to +x.

Sector image: square pixels of ``pixel_m``, x (lateral, +right) along columns and depth along rows.
Column (W - 1) / 2 is the probe axis (x = 0), so dx = (centroid column - (W - 1) / 2) / W is the
lateral offset as a fraction of the image width (docs/architecture.md, us/features).
Row 0 lies at the
height of the outermost beams' first sample (the top corners of the sector); the image is as wide
as the sector at full depth. Pixels outside the sector are 0 and excluded by ``sector_mask``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np


class GeometryError(ValueError):
    """A frame does not fit the configured probe geometry."""


@dataclass(frozen=True)
class SectorGeometry:
    """The probe (lengths in m, angles in degrees) and the sector image it is converted to.

    Defaults: the simulator's C10UR-like probe (its ultrasound/probe.py): 50 mm radius,
    70 deg field of view, 18 cm depth, 128 beams x 512 samples; a 256 x 192 sector image
    (1.03 mm pixels; both sides divisible by 32 for the U-Net: 2x pooling in, four poolings).
    """

    radius_m: float = 0.05
    fov_deg: float = 70.0
    depth_m: float = 0.18
    beams: int = 128
    samples: int = 512
    width_px: int = 256
    height_px: int = 192

    def __post_init__(self) -> None:
        for name in ('radius_m', 'fov_deg', 'depth_m'):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
                    or v <= 0.0:
                raise ValueError(f'SectorGeometry.{name}: must be a finite number > 0, got {v!r}')
        if self.fov_deg >= 180.0:
            raise ValueError(f'SectorGeometry.fov_deg: must be < 180, got {self.fov_deg!r}')
        for name in ('beams', 'samples', 'width_px', 'height_px'):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 2:
                raise ValueError(f'SectorGeometry.{name}: must be an integer >= 2, got {v!r}')
        if self.height_px * self.pixel_m < self._sector_height_m():
            raise ValueError(
                f'SectorGeometry.height_px: {self.height_px} rows of {self.pixel_m * 1e3:.3f} mm '
                f'do not hold the {self._sector_height_m() * 1e3:.1f} mm sector; need >= '
                f'{math.ceil(self._sector_height_m() / self.pixel_m)}')

    @property
    def half_fov_rad(self) -> float:
        return math.radians(self.fov_deg) / 2.0

    @property
    def pixel_m(self) -> float:
        """Side of one square sector pixel, m: the full-depth chord over the image width."""
        return 2.0 * (self.radius_m + self.depth_m) * math.sin(self.half_fov_rad) / self.width_px

    @property
    def top_m(self) -> float:
        """Distance of row 0's centre line from the arc centre, m (the sector's top corners)."""
        return self.radius_m * math.cos(self.half_fov_rad)

    def _sector_height_m(self) -> float:
        return self.radius_m + self.depth_m - self.top_m

    @property
    def centre_col(self) -> float:
        return (self.width_px - 1) / 2.0

    def pixel_polar(self) -> tuple[np.ndarray, np.ndarray]:
        """(beam index, sample index) as float32 (H, W) arrays for every sector pixel centre;
        values outside [0, beams - 1] x [0, samples - 1] are outside the sector."""
        s = self.pixel_m
        x = (np.arange(self.width_px) - self.centre_col) * s
        z = self.top_m + (np.arange(self.height_px) + 0.5) * s
        X, Z = np.meshgrid(x, z)
        rr = np.hypot(X, Z)
        th = np.arctan2(X, Z)
        beam = (th + self.half_fov_rad) / (2.0 * self.half_fov_rad) * (self.beams - 1)
        sample = (rr - self.radius_m) / self.depth_m * (self.samples - 1)
        return beam.astype(np.float32), sample.astype(np.float32)

    def sector_mask(self) -> np.ndarray:
        """(H, W) bool: pixels inside the imaged sector."""
        beam, sample = self.pixel_polar()
        return (beam >= 0.0) & (beam <= self.beams - 1) & (sample >= 0.0) \
            & (sample <= self.samples - 1)

    def edge_band(self, width_px: int = 2) -> np.ndarray:
        """(H, W) bool: sector pixels within ``width_px`` of the sector's boundary (the two outer
        beams, the near arc and the far arc)."""
        inside = self.sector_mask().astype(np.uint8)
        k = np.ones((2 * width_px + 1, 2 * width_px + 1), np.uint8)
        eroded = cv2.erode(inside, k, borderType=cv2.BORDER_CONSTANT, borderValue=0)
        return (inside > 0) & (eroded == 0)


class ScanConverter:
    """Polar frame (samples x beams) -> sector image (H x W), bilinear for images and nearest for
    masks. The remap tables are built once per geometry (fixed-point, cv2.convertMaps)."""

    def __init__(self, geometry: SectorGeometry = SectorGeometry()) -> None:
        self.geometry = geometry
        beam, sample = geometry.pixel_polar()
        self.sector = geometry.sector_mask()
        self.sector_pixels = int(self.sector.sum())
        # Outside the sector: point the map far outside the source so BORDER_CONSTANT gives 0.
        beam = np.where(self.sector, beam, -10.0).astype(np.float32)
        sample = np.where(self.sector, sample, -10.0).astype(np.float32)
        self._map1, self._map2 = cv2.convertMaps(beam, sample, cv2.CV_16SC2)
        self._nearest = (np.rint(beam).astype(np.float32), np.rint(sample).astype(np.float32))
        self._inverse: tuple[np.ndarray, np.ndarray] | None = None

    @property
    def polar_shape(self) -> tuple[int, int]:
        """(rows, cols) of an accepted polar frame: (samples, beams)."""
        return self.geometry.samples, self.geometry.beams

    @property
    def sector_shape(self) -> tuple[int, int]:
        return self.geometry.height_px, self.geometry.width_px

    def _check(self, polar: np.ndarray) -> None:
        if polar.dtype != np.uint8 or polar.ndim != 2 or polar.shape != self.polar_shape:
            raise GeometryError(
                f'polar frame must be uint8 {self.polar_shape[0]}x{self.polar_shape[1]} '
                f'(samples x beams), got {polar.dtype} {"x".join(map(str, polar.shape))}')

    def convert(self, polar: np.ndarray) -> np.ndarray:
        """(H, W) uint8 sector image of a (samples, beams) uint8 polar frame."""
        self._check(polar)
        return cv2.remap(polar, self._map1, self._map2, cv2.INTER_LINEAR,
                         borderMode=cv2.BORDER_CONSTANT, borderValue=0)

    def to_polar(self, sector: np.ndarray) -> np.ndarray:
        """(samples, beams) uint8 polar frame resampled from an (H, W) sector image (for a
        scanner that sends sector images: the coupling gate reads beams)."""
        if sector.dtype != np.uint8 or sector.shape != self.sector_shape:
            raise GeometryError(
                f'sector image must be uint8 {self.sector_shape[0]}x{self.sector_shape[1]}, got '
                f'{sector.dtype} {"x".join(map(str, sector.shape))}')
        if self._inverse is None:
            g = self.geometry
            th = np.linspace(-g.half_fov_rad, g.half_fov_rad, g.beams)[None, :]
            rr = g.radius_m + np.linspace(0.0, g.depth_m, g.samples)[:, None]
            col = rr * np.sin(th) / g.pixel_m + g.centre_col
            row = (rr * np.cos(th) - g.top_m) / g.pixel_m - 0.5
            self._inverse = (col.astype(np.float32), row.astype(np.float32))
        return cv2.remap(sector, self._inverse[0], self._inverse[1], cv2.INTER_LINEAR,
                         borderMode=cv2.BORDER_REPLICATE)

    def convert_mask(self, polar_mask: np.ndarray) -> np.ndarray:
        """(H, W) uint8 0/1 sector mask of a (samples, beams) 0/1 (or 0/255) polar mask,
        nearest-neighbour so that labels stay binary."""
        self._check(polar_mask)
        out = cv2.remap(polar_mask, self._nearest[0], self._nearest[1], cv2.INTER_NEAREST,
                        borderMode=cv2.BORDER_CONSTANT, borderValue=0)
        return (out > 0).astype(np.uint8)
