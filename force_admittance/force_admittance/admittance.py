"""Beam-axis admittance law, free of ROS (the shape of ros2_controllers' admittance_rule).

v_z = (F* - |F|) / B_z on the probe's beam axis (+z into tissue), zero inside the dead band
|F* - |F|| <= dead_band_n, clamped to +-max_speed_m_s. Outside the band the full error is used
(not the error less the band): the step at the band edge is dead_band_n / B_z, about 11 um/s
with the defaults, and the law stays the paper's. |F| is the norm of the measured force vector.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

from force_admittance.params import AdmittanceParams


class AdmittanceOutput(NamedTuple):
    vz_m_s: float          # commanded beam-axis velocity, +z into tissue
    force_norm_n: float    # |F|
    error_n: float         # F* - |F|
    in_band: bool


def admittance_vz(force_norm_n: float, params: AdmittanceParams) -> AdmittanceOutput:
    """The beam-axis velocity for a measured contact force norm [N]. Needs a finite input."""
    if not math.isfinite(force_norm_n):
        raise ValueError(f'force norm must be finite, got {force_norm_n!r}')
    error = params.force_target_n - force_norm_n
    in_band = abs(error) <= params.dead_band_n
    if in_band or not params.enabled:
        vz = 0.0
    else:
        cap = params.max_speed_m_s
        vz = min(cap, max(-cap, error / params.damping_n_s_per_m))
    return AdmittanceOutput(vz, force_norm_n, error, in_band)


def force_norm(force_xyz: Sequence[float]) -> float:
    """Euclidean norm of a force vector [N]."""
    return math.sqrt(sum(f * f for f in force_xyz))
