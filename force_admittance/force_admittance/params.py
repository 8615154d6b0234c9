"""Parameter schema of the admittance node.

Default damping: the paper's regulator has a 12 s time constant on the force bench, whose contact
stiffness was measured at 0.374 N/mm (Fig. 5d). With v_z = (F* - |F|)/B_z and |F| = k z, the
force error decays as exp(-t k / B_z), so tau = B_z / k and B_z = 12 s * 374 N/m = 4488 N s/m.
"""

from __future__ import annotations

from dataclasses import dataclass

from rus_common.schema import ParameterValueError, param, validate

PAPER_TIME_CONSTANT_S = 12.0
BENCH_STIFFNESS_N_PER_M = 374.0
DEFAULT_DAMPING_N_S_PER_M = PAPER_TIME_CONSTANT_S * BENCH_STIFFNESS_N_PER_M

# Force targets the stack may be asked to hold (Table I), inside the supervisor's 4.5 N warning.
MIN_FORCE_TARGET_N = 0.5
MAX_FORCE_TARGET_N = 4.0
HARD_MAX_SPEED_M_S = 0.01


@dataclass(frozen=True)
class AdmittanceParams:
    force_target_n: float = param(3.0, 'Contact force set point F* (settable at run time)',
                                  unit='N', minimum=MIN_FORCE_TARGET_N,
                                  maximum=MAX_FORCE_TARGET_N)
    enabled: bool = param(True, 'Loop on; when false the node commands v_z = 0 (loop-off arm)')
    damping_n_s_per_m: float = param(DEFAULT_DAMPING_N_S_PER_M,
                                     'Admittance damping B_z (12 s on 0.374 N/mm)',
                                     unit='N s/m', minimum=100.0, maximum=1.0e6, read_only=True)
    dead_band_n: float = param(0.05, 'No motion while |F* - |F|| <= dead band', unit='N',
                               minimum=0.0, maximum=0.5, read_only=True)
    max_speed_m_s: float = param(0.002, 'Clamp on |v_z|', unit='m/s', minimum=0.0,
                                 maximum=HARD_MAX_SPEED_M_S, read_only=True)
    probe_frame: str = param('probe', 'Frame of ft/wrench and force/cmd_vz', read_only=True)
    cmd_min_period_s: float = param(0.007, 'force/cmd_vz and force/state follow a wrench only '
                                    'this long (by the wrench stamps) after the last ones: the '
                                    'servo executes one command per 8 ms, so the 1 kHz sensor '
                                    'path sends about one per servo period and the 125 Hz '
                                    'controller path one per wrench; 0: every wrench', unit='s',
                                    minimum=0.0, maximum=0.05, read_only=True)

    def __post_init__(self) -> None:
        validate(self)
        if not self.probe_frame:
            raise ParameterValueError('probe_frame', 'must not be empty')
