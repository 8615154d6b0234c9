"""Parameter schema of the safety supervisor. Every field is read-only at run time.

The ``HARD_*`` constants are limits no configuration can exceed: a YAML may make the supervisor
stricter (a lower retreat force, slower caps, shorter timeouts), never laxer than the paper's
envelope (4.5 N warning, 5 N forced retreat; Fig. 4c).
"""

from __future__ import annotations

from dataclasses import dataclass

from rus_common.safety_limits import HARD_MAX_ANGULAR_SPEED_RAD_S, HARD_MAX_LINEAR_SPEED_M_S
from rus_common.schema import ParameterValueError, param, validate

HARD_WARN_FORCE_N = 4.5
HARD_RETREAT_FORCE_N = 5.0
# The speed ceilings (20 mm/s, 15 deg/s) are shared with the FR5 bridge: rus_common.safety_limits.
HARD_MIN_RETREAT_SPEED_M_S = 0.001          # a retreat slower than 1 mm/s is no retreat
HARD_MAX_WRENCH_TIMEOUT_S = 0.2
HARD_MAX_COMMAND_TIMEOUT_S = 1.0
HARD_MAX_RETREAT_TRAVEL_M = 0.1


@dataclass(frozen=True)
class SupervisorParams:
    rate_hz: float = param(125.0, 'Output rate of safety/cmd_twist (FR5 servo period 8 ms)',
                           unit='Hz', minimum=100.0, maximum=1000.0, read_only=True)
    state_rate_hz: float = param(10.0, 'Heartbeat rate of safety/state (also sent on change)',
                                 unit='Hz', minimum=1.0, maximum=100.0, read_only=True)
    warn_force_n: float = param(4.5, 'At or above |F|: motion into tissue (+z) is blocked',
                                unit='N', minimum=0.1, maximum=HARD_WARN_FORCE_N,
                                read_only=True)
    retreat_force_n: float = param(5.0, 'At or above |F|: forced -z retreat until |F| < warn',
                                   unit='N', minimum=0.2, maximum=HARD_RETREAT_FORCE_N,
                                   read_only=True)
    retreat_speed_m_s: float = param(0.005, 'Speed of the -z retreat', unit='m/s',
                                     minimum=HARD_MIN_RETREAT_SPEED_M_S,
                                     maximum=HARD_MAX_LINEAR_SPEED_M_S, read_only=True)
    max_linear_speed_m_s: float = param(0.01, 'Per-axis cap on output linear velocity',
                                        unit='m/s', minimum=0.0,
                                        maximum=HARD_MAX_LINEAR_SPEED_M_S, read_only=True)
    max_angular_speed_rad_s: float = param(0.0873, 'Per-axis cap on output angular velocity',
                                           unit='rad/s', minimum=0.0,
                                           maximum=HARD_MAX_ANGULAR_SPEED_RAD_S,
                                           read_only=True)
    reject_linear_speed_m_s: float = param(
        0.05, 'An input linear component beyond this is out of range (retreat), not clamped',
        unit='m/s', minimum=0.0, maximum=1.0, read_only=True)
    reject_angular_speed_rad_s: float = param(
        0.5, 'An input angular component beyond this is out of range (retreat), not clamped',
        unit='rad/s', minimum=0.0, maximum=10.0, read_only=True)
    wrench_timeout_s: float = param(0.05, 'ft/wrench older than this is stale (retreat)',
                                    unit='s', minimum=0.001,
                                    maximum=HARD_MAX_WRENCH_TIMEOUT_S, read_only=True)
    dimc_timeout_s: float = param(0.35, 'dimc/cmd_twist older than this is lost (retreat)',
                                  unit='s', minimum=0.01, maximum=HARD_MAX_COMMAND_TIMEOUT_S,
                                  read_only=True)
    admittance_timeout_s: float = param(0.1, 'force/cmd_vz older than this is lost (retreat)',
                                        unit='s', minimum=0.01,
                                        maximum=HARD_MAX_COMMAND_TIMEOUT_S, read_only=True)
    retreat_max_travel_m: float = param(
        0.03, 'A retreat caused by lost or invalid inputs stops (FAULT, zero motion) after '
        'this travel; a force retreat never stops while |F| >= warn', unit='m', minimum=0.001,
        maximum=HARD_MAX_RETREAT_TRAVEL_M, read_only=True)
    probe_frame: str = param('probe', 'Frame of all twists and wrenches (x lateral, '
                             'y elevational, z beam into tissue)', read_only=True)

    def __post_init__(self) -> None:
        validate(self)
        if not self.warn_force_n < self.retreat_force_n:
            raise ParameterValueError('warn_force_n', f'{self.warn_force_n} N must be below '
                                      f'retreat_force_n ({self.retreat_force_n} N)')
        if self.retreat_speed_m_s > self.max_linear_speed_m_s:
            raise ParameterValueError('retreat_speed_m_s', f'{self.retreat_speed_m_s} m/s '
                                      'exceeds max_linear_speed_m_s '
                                      f'({self.max_linear_speed_m_s} m/s)')
        if self.reject_linear_speed_m_s < self.max_linear_speed_m_s:
            raise ParameterValueError('reject_linear_speed_m_s', 'must be >= '
                                      'max_linear_speed_m_s')
        if self.reject_angular_speed_rad_s < self.max_angular_speed_rad_s:
            raise ParameterValueError('reject_angular_speed_rad_s', 'must be >= '
                                      'max_angular_speed_rad_s')
        if self.wrench_timeout_s < 2.0 / self.rate_hz:
            raise ParameterValueError('wrench_timeout_s', 'must cover at least two output '
                                      f'periods ({2.0 / self.rate_hz:.4f} s)')
        if not self.probe_frame:
            raise ParameterValueError('probe_frame', 'must not be empty')
