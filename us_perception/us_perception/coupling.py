"""Raw-image coupling gate: how much of the face transmits into tissue, from the polar frame alone.

A coupled beam carries speckle from the tissue all along the window; an uncoupled one shows the
face's reverberation in the first centimetre and the noise floor after it. Per beam we take a high
percentile of the log-compressed gray level in a depth window that starts past the reverberation
ring-down (the lumen is anechoic, so a mean would call a beam through the bladder uncoupled; the
tissue around it still sets the percentile), smoothed over ``smooth_beams`` neighbouring beams
(a percentile of one beam's ~200 correlated samples is noisy: +-6 gray). A gray difference to the
calibrated level of a fully coupled beam is a log-intensity ratio: with ``dynamic_range_db``
mapped onto 0..255,

    Delta_gray = (255 / DR) 10 log10(I / I_ref),  and the wetted face passes amplitude q twice,
    so I / I_ref = q^2 and q_b = 10 ** (Delta_gray DR / (255 * 20)), clipped to [0, 1].

Quality Q = mean over beams of q_b, in [0, 1]: 0 for a probe in air, the fraction of coupled beams
for a rocked probe, and rising with force (and saturating) for a probe pressed into the gel.
The gate passes a frame with Q >= ``min_quality``.

Known bias: posterior enhancement behind the lumen brightens those beams, so over a large lumen
Q saturates at a lower force than the true coupling does (test_coupling.py shows both).

``reference_gray`` is a calibration: the statistic of a well-coupled frame of this probe and
preset, from well-coupled frames of plain tissue (``calibrate_reference``). The default is the
simulator's at 4 N (test_coupling.py re-measures it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import uniform_filter1d


@dataclass(frozen=True)
class CouplingParams:
    window_start_m: float = 0.012
    """Start of the depth window, m (past the face's reverberation ring-down)."""
    window_end_m: float = 0.09
    """End of the depth window, m."""
    percentile: float = 90.0
    """Per-beam percentile of the gray levels in the window."""
    smooth_beams: int = 9
    """Running mean of the per-beam statistic over this many beams (1 = none)."""
    reference_gray: float = 153.0
    """That percentile for a fully coupled beam (calibrated; see ``calibrate_reference``)."""
    dynamic_range_db: float = 60.0
    """Log-compression range of the scanner preset: 0..255 spans this many dB."""
    min_quality: float = 0.5
    """Gate: frames with Q below this are rejected as 'no_coupling'."""

    def __post_init__(self) -> None:
        if isinstance(self.smooth_beams, bool) or not isinstance(self.smooth_beams, int) \
                or self.smooth_beams < 1:
            raise ValueError(f'CouplingParams.smooth_beams: must be an integer >= 1, got '
                             f'{self.smooth_beams!r}')
        for name in ('window_start_m', 'window_end_m', 'percentile', 'reference_gray',
                     'dynamic_range_db', 'min_quality'):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f'CouplingParams.{name}: must be a finite number, got {v!r}')
        if not 0.0 <= self.window_start_m < self.window_end_m:
            raise ValueError('CouplingParams.window_start_m, window_end_m: need 0 <= start < end')
        if not 0.0 < self.percentile < 100.0:
            raise ValueError(f'CouplingParams.percentile: must be in (0, 100), got '
                             f'{self.percentile!r}')
        if not 0.0 < self.reference_gray <= 255.0:
            raise ValueError(f'CouplingParams.reference_gray: must be in (0, 255], got '
                             f'{self.reference_gray!r}')
        if self.dynamic_range_db <= 0.0:
            raise ValueError('CouplingParams.dynamic_range_db: must be > 0')
        if not 0.0 <= self.min_quality <= 1.0:
            raise ValueError(f'CouplingParams.min_quality: must be in [0, 1], got '
                             f'{self.min_quality!r}')


class CouplingGate:
    """Q of a polar frame (samples x beams, uint8) for a probe of ``depth_m`` imaging depth."""

    def __init__(self, params: CouplingParams, depth_m: float, samples: int) -> None:
        self.params = params
        dz = depth_m / (samples - 1)
        self._rows = slice(int(round(params.window_start_m / dz)),
                           min(samples, int(round(params.window_end_m / dz)) + 1))
        if self._rows.stop - self._rows.start < 8:
            raise ValueError('CouplingParams: the depth window holds fewer than 8 samples')
        # q_b = 10 ** ((g - ref) * DR / (255 * 20)) = exp((g - ref) * k)
        self._k = params.dynamic_range_db / (255.0 * 20.0) * math.log(10.0)

    def beam_statistic(self, polar: np.ndarray) -> np.ndarray:
        """(beams,) the per-beam gray percentile in the window, smoothed across beams."""
        win = polar[self._rows]
        g = np.percentile(win, self.params.percentile, axis=0, method='linear')
        if self.params.smooth_beams > 1:
            g = uniform_filter1d(g, self.params.smooth_beams, mode='nearest')
        return g

    def quality(self, polar: np.ndarray) -> float:
        """Q in [0, 1]."""
        g = self.beam_statistic(polar)
        qb = np.exp(np.minimum(g - self.params.reference_gray, 0.0) * self._k)
        return float(np.mean(qb))

    def passes(self, quality: float) -> bool:
        return quality >= self.params.min_quality


def calibrate_reference(polar_frames: list[np.ndarray], params: CouplingParams, depth_m: float,
                        samples: int) -> float:
    """reference_gray from well-coupled frames of plain tissue (no lumen or other anechoic or
    enhancing structure in the window): the median over frames of the beam-wise median."""
    gate = CouplingGate(params, depth_m, samples)
    return float(np.median([np.median(gate.beam_statistic(p)) for p in polar_frames]))
