"""Mask features (what DIMC reads) and the plausibility gate.

Conventions (docs/architecture.md, the us/features row): on the sector
image, area = mask pixels / sector pixels;
dx = (centroid column - image centre column) / image width, positive rightward (the probe's +x);
largest-component fraction = pixels of the largest 8-connected component / mask pixels.

Gates, in order; the first that fails names the frame's ``gate_reason`` ('' when valid):
    'no_coupling'   raw-image coupling quality below its minimum (coupling.py)
    'no_target'     mask area below ``min_area`` (nothing, or a speck, segmented)
    'area_large'    mask area above ``max_area`` (a whole dark frame is not a lumen)
    'fragmented'    largest-component fraction below ``min_largest_fraction``
    'edge_contact'  more than ``max_edge_fraction`` of the mask lies on the sector's border band:
                    the lumen is cut by the image edge, so area and centroid are biased
Features are computed for every frame, valid or not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

REASONS = ('no_coupling', 'no_target', 'area_large', 'fragmented', 'edge_contact')


@dataclass(frozen=True)
class GateParams:
    min_area: float = 0.002
    """Smallest plausible lumen area, fraction of the sector (0.002 = about 60 mm^2)."""
    max_area: float = 0.35
    """Largest plausible lumen area, fraction of the sector."""
    min_largest_fraction: float = 0.8
    """The largest component must hold at least this fraction of the mask."""
    max_edge_fraction: float = 0.05
    """At most this fraction of the mask may lie on the sector's border band."""
    edge_band_px: int = 2
    """Width of the border band, px."""

    def __post_init__(self) -> None:
        for name in ('min_area', 'max_area', 'min_largest_fraction', 'max_edge_fraction'):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
                    or not 0.0 <= v <= 1.0:
                raise ValueError(f'GateParams.{name}: must be a number in [0, 1], got {v!r}')
        if self.min_area >= self.max_area:
            raise ValueError('GateParams.min_area, max_area: need min_area < max_area')
        if isinstance(self.edge_band_px, bool) or not isinstance(self.edge_band_px, int) \
                or self.edge_band_px < 1:
            raise ValueError(f'GateParams.edge_band_px: must be an integer >= 1, got '
                             f'{self.edge_band_px!r}')


@dataclass(frozen=True)
class Features:
    area: float
    dx: float
    largest_component_fraction: float
    coupling_quality: float
    valid: bool
    gate_reason: str
    components: int
    edge_fraction: float

    @classmethod
    def unavailable(cls, reason: str) -> Features:
        """No measurement (e.g. no frame at all): NaN quantities, not valid, ``reason``."""
        nan = math.nan
        return cls(area=nan, dx=nan, largest_component_fraction=nan, coupling_quality=nan,
                   valid=False, gate_reason=reason, components=0, edge_fraction=nan)


def mask_geometry(mask: np.ndarray) -> tuple[int, float, float, int]:
    """(pixels, centroid column, largest-component fraction, components) of a 0/1 uint8 mask;
    the centroid column is nan for an empty mask."""
    n, labels, stats, cents = cv2.connectedComponentsWithStats(mask, connectivity=8)
    areas = stats[1:, cv2.CC_STAT_AREA]
    total = int(areas.sum())
    if total == 0:
        return 0, math.nan, 0.0, 0
    cx = float((areas * cents[1:, 0]).sum() / total)
    return total, cx, float(areas.max() / total), int(n - 1)


class FeatureExtractor:
    """Features and gates of sector masks of one geometry."""

    def __init__(self, sector: np.ndarray, edge_band: np.ndarray, params: GateParams) -> None:
        self.params = params
        self.sector_pixels = int(sector.sum())
        self.width = sector.shape[1]
        self.centre_col = (self.width - 1) / 2.0
        self._edge = edge_band.astype(np.uint8)

    def extract(self, mask: np.ndarray, coupling_quality: float, coupled: bool) -> Features:
        """Features of a (H, W) uint8 0/1 sector mask; ``coupled``: the coupling gate's verdict."""
        p = self.params
        pixels, cx, lcf, comps = mask_geometry(mask)
        area = pixels / self.sector_pixels
        dx = 0.0 if pixels == 0 else (cx - self.centre_col) / self.width
        edge = 0.0 if pixels == 0 else float(cv2.countNonZero(mask & self._edge)) / pixels
        if not coupled:
            reason = 'no_coupling'
        elif area < p.min_area:
            reason = 'no_target'
        elif area > p.max_area:
            reason = 'area_large'
        elif lcf < p.min_largest_fraction:
            reason = 'fragmented'
        elif edge > p.max_edge_fraction:
            reason = 'edge_contact'
        else:
            reason = ''
        return Features(area=area, dx=dx, largest_component_fraction=lcf,
                        coupling_quality=float(coupling_quality), valid=reason == '',
                        gate_reason=reason, components=comps, edge_fraction=edge)
