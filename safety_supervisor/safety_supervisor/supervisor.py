"""Safety supervisor rules, free of ROS. Time is an argument (integer nanoseconds, one clock).

Inputs, all in the probe frame (x lateral, y elevational, z beam into tissue):

- the measured wrench force (``ft/wrench``), whose norm ``|F|`` is the contact force;
- the DIMC twist (``dimc/cmd_twist``): its non-beam axes are used, its ``linear.z`` never;
- the admittance beam-axis velocity (``force/cmd_vz``): the only source of ``linear.z``.

Output: one twist ``(vx, vy, vz, wx, wy, wz)`` [m/s, rad/s] and a level, evaluated at a fixed
rate by :meth:`SafetySupervisor.step` and, when a wrench makes things stricter, immediately by
:meth:`SafetySupervisor.on_wrench`. Rules, first match wins:

1. no wrench ever received: FAULT, zero twist (nothing is known about contact);
2. newest wrench non-finite, or older than ``wrench_timeout_s``: RETREAT, bounded as in 4;
3. ``|F| >= retreat_force_n``: RETREAT at ``-retreat_speed_m_s`` on z, other axes zero, held until
   ``|F| < warn_force_n`` (hysteresis), for as long as the fresh wrench says so;
4. a command stream lost (older than its timeout) or its newest message non-finite or out of
   range: RETREAT, until ``retreat_max_travel_m`` has been travelled, then FAULT with zero twist;
   a stream never received contributes zeros (a node that never started moves nothing);
5. otherwise merge DIMC (x, y, wx, wy, wz) with the admittance z, clamp every axis to its cap,
   and at ``|F| >= warn_force_n`` block +z (WARN).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from enum import IntEnum
from typing import NamedTuple

from safety_supervisor.params import SupervisorParams

Twist = tuple[float, float, float, float, float, float]
ZERO: Twist = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


class Level(IntEnum):
    """Matches rus_interfaces/SafetyState level constants."""

    OK = 0
    WARN = 1
    RETREAT = 2
    FAULT = 3


class Output(NamedTuple):
    twist: Twist          # probe frame, m/s and rad/s
    level: Level
    reason: str           # '' when OK
    force_norm_n: float   # last valid |F| [N]; NaN before the first


class _Stream:
    """Freshness and validity of one command input."""

    __slots__ = ('name', 'timeout_ns', 'value', 't_ns', 'invalid')

    def __init__(self, name: str, timeout_s: float) -> None:
        self.name = name
        self.timeout_ns = int(round(timeout_s * 1e9))
        self.value: tuple[float, ...] | None = None
        self.t_ns: int | None = None
        self.invalid = ''

    def fault(self, t_ns: int) -> str:
        """'' when usable (fresh and valid, or never received), else the reason."""
        if self.t_ns is None:
            return ''
        if self.invalid:
            return f'{self.name}_{self.invalid}'
        if t_ns - self.t_ns > self.timeout_ns:
            return f'{self.name}_stale'
        return ''

    def fresh(self, t_ns: int) -> bool:
        return self.t_ns is not None and not self.fault(t_ns)


class SafetySupervisor:
    """The supervisor's state machine. Not thread-safe: call from one executor thread."""

    def __init__(self, params: SupervisorParams) -> None:
        self.p = params
        self._dimc = _Stream('dimc', params.dimc_timeout_s)
        self._force_cmd = _Stream('force_cmd', params.admittance_timeout_s)
        self._wrench_timeout_ns = int(round(params.wrench_timeout_s * 1e9))
        self._force_norm = math.nan        # last valid |F|
        self._wrench_t_ns: int | None = None
        self._wrench_nonfinite = False
        self._force_retreat = False        # latched at >= retreat, released below warn
        self._loss_travel_m = 0.0
        self._last_t_ns: int | None = None
        self._level = Level.FAULT
        self._reason = 'waiting_for_wrench'
        self.retreat_count = 0
        # Tick accounting (the soak's "ticks missed"): a tick more than two periods after the
        # one before it is late, i.e. at least one whole period went unevaluated.
        self._late_gap_ns = int(round(2e9 / params.rate_hz))
        self.ticks = 0
        self.late_ticks = 0
        self.max_tick_gap_ns = 0
        self._last_tick_ns: int | None = None

    # ----------------------------------------------------------------------------- inputs
    def on_wrench(self, force_xyz: Sequence[float], t_ns: int) -> Output | None:
        """Record a wrench force [N]. Returns an output to publish now when the level becomes
        stricter than the last one, or its reason changes at the same level (a retreat is never
        left for the next tick), else None."""
        if all(math.isfinite(f) for f in force_xyz):
            self._wrench_nonfinite = False
            self._force_norm = math.sqrt(sum(f * f for f in force_xyz))
            if self._force_norm >= self.p.retreat_force_n:
                self._force_retreat = True
            elif self._force_norm < self.p.warn_force_n:
                self._force_retreat = False
        else:
            self._wrench_nonfinite = True
        self._wrench_t_ns = t_ns
        before, reason = self._level, self._reason
        out = self._evaluate(t_ns, advance=False)
        stricter = _strictness(out.level) - _strictness(before)
        if stricter > 0 or (stricter == 0 and out.reason != reason):
            return out
        return None

    def on_dimc(self, twist: Sequence[float], t_ns: int) -> None:
        """Record a DIMC twist (vx, vy, vz, wx, wy, wz). Its vz is ignored by construction."""
        self._record(self._dimc, tuple(twist), t_ns, check=(0, 1, 3, 4, 5))

    def on_force_cmd(self, vz: float, t_ns: int) -> None:
        """Record the admittance beam-axis velocity [m/s], +z into tissue."""
        self._record(self._force_cmd, (vz,), t_ns, check=(0,), linear=(0,))

    def _record(self, stream: _Stream, value: tuple[float, ...], t_ns: int,
                check: Sequence[int], linear: Sequence[int] = (0, 1, 2)) -> None:
        stream.t_ns = t_ns
        stream.invalid = ''
        for i in check:
            v = value[i]
            if not math.isfinite(v):
                stream.invalid = 'nonfinite'
                break
            limit = (self.p.reject_linear_speed_m_s if i in linear
                     else self.p.reject_angular_speed_rad_s)
            if abs(v) > limit:
                stream.invalid = 'out_of_range'
                break
        stream.value = None if stream.invalid else value

    # ----------------------------------------------------------------------------- output
    def output(self, t_ns: int) -> Output:
        """The output at ``t_ns`` without a tick (nothing advances, nothing is counted): the
        node's state before its first tick."""
        return self._evaluate(t_ns, advance=False)

    def step(self, t_ns: int) -> Output:
        """The output for the fixed-rate tick at ``t_ns``."""
        if self._last_tick_ns is not None:
            gap = t_ns - self._last_tick_ns
            self.max_tick_gap_ns = max(self.max_tick_gap_ns, gap)
            if gap > self._late_gap_ns:
                self.late_ticks += 1
        self._last_tick_ns = t_ns
        self.ticks += 1
        return self._evaluate(t_ns, advance=True)

    def freshness(self, t_ns: int) -> tuple[bool, bool, bool]:
        """(wrench, dimc, admittance) fresh at ``t_ns``."""
        wrench = self._wrench_t_ns is not None and not self._wrench_fault(t_ns)
        return wrench, self._dimc.fresh(t_ns), self._force_cmd.fresh(t_ns)

    def _wrench_fault(self, t_ns: int) -> str:
        """'' when the newest wrench is finite and fresh, else the reason. Needs one wrench."""
        if self._wrench_nonfinite:
            return 'wrench_nonfinite'
        if t_ns - self._wrench_t_ns > self._wrench_timeout_ns:
            return 'wrench_stale'
        return ''

    def _evaluate(self, t_ns: int, advance: bool) -> Output:
        dt_s = 0.0
        if advance:
            if self._last_t_ns is not None:
                dt_s = max(0.0, (t_ns - self._last_t_ns) * 1e-9)
            self._last_t_ns = t_ns
        level, reason, twist = self._rules(t_ns, dt_s)
        if level is Level.RETREAT and self._level is not Level.RETREAT:
            self.retreat_count += 1
        self._level, self._reason = level, reason
        return Output(twist, level, reason, self._force_norm)

    def _rules(self, t_ns: int, dt_s: float) -> tuple[Level, str, Twist]:
        p = self.p
        retreat: Twist = (0.0, 0.0, -p.retreat_speed_m_s, 0.0, 0.0, 0.0)
        if self._wrench_t_ns is None:
            self._loss_travel_m = 0.0
            return Level.FAULT, 'waiting_for_wrench', ZERO
        loss = self._wrench_fault(t_ns)
        if not loss and self._force_retreat:
            self._loss_travel_m = 0.0
            return Level.RETREAT, 'force_retreat', retreat
        loss = loss or self._force_cmd.fault(t_ns) or self._dimc.fault(t_ns)
        if loss:
            # A retreat from lost inputs is bounded: past the travel limit the probe is clear
            # of the tissue, and moving further on no information is not safer.
            if self._level is Level.RETREAT:
                self._loss_travel_m += p.retreat_speed_m_s * dt_s
            if self._loss_travel_m >= p.retreat_max_travel_m:
                return Level.FAULT, 'retreat_travel_limit', ZERO
            return Level.RETREAT, loss, retreat
        self._loss_travel_m = 0.0

        dimc = self._dimc.value if self._dimc.value is not None else ZERO
        vz = self._force_cmd.value[0] if self._force_cmd.value is not None else 0.0
        lin, ang = p.max_linear_speed_m_s, p.max_angular_speed_rad_s
        twist: Twist = (_clamp(dimc[0], lin), _clamp(dimc[1], lin), _clamp(vz, lin),
                        _clamp(dimc[3], ang), _clamp(dimc[4], ang), _clamp(dimc[5], ang))
        if self._force_norm >= p.warn_force_n:
            if twist[2] > 0.0:
                twist = (twist[0], twist[1], 0.0, twist[3], twist[4], twist[5])
            return Level.WARN, 'force_warn', twist
        return Level.OK, '', twist


def _clamp(v: float, cap: float) -> float:
    return cap if v > cap else -cap if v < -cap else v


def _strictness(level: Level) -> int:
    # FAULT (zero motion) sits between WARN and RETREAT: a retreat always outranks it.
    return {Level.OK: 0, Level.WARN: 1, Level.FAULT: 2, Level.RETREAT: 3}[level]
