"""Servo core: ``safety/cmd_twist`` -> ServoCart tool-frame increments, and the bridge watchdog.

Pure (no ROS, no sockets); time is an argument in integer nanoseconds on one monotonic clock.
Call from one thread (the node holds a lock around it).

Increment: ServoCart mode 2 moves the TCP by an increment expressed in the *tool* frame, once per
servo period ``cmd_period_s`` (cmdT). The tool is the probe (``SetToolCoord``), so the probe-frame
twist (vx, vy, vz [m/s], wx, wy, wz [rad/s]) maps axis for axis to::

    inc = (v * 1000 * cmdT [mm], w * 180/pi * cmdT [deg])

then each axis is clamped to ``max_step_mm`` / ``max_step_deg`` and its change from the previous
step to ``max_step_delta_mm`` / ``max_step_delta_deg`` (an acceleration cap).

Watchdog: the bridge servos only while every condition holds. The first failing condition, in the
order of :meth:`ServoWatchdog.blocker`, is the reason; on the transition the node sends
ServoMoveEnd and StopMotion. It resumes (ServoMoveStart) only when nothing blocks: link good,
controller healthy and activated, and a fresh command newer than the stop. The link and
controller conditions are the functions :func:`link_problem` and :func:`controller_problem`,
which the session core (:mod:`fr5_bridge.session`) applies too, to end and re-open a session.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

Vec6 = tuple[float, float, float, float, float, float]
ZERO6: Vec6 = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
MM_PER_M = 1000.0
DEG_PER_RAD = 180.0 / math.pi


@dataclass(frozen=True)
class ServoLimits:
    """Per-step caps [mm, deg per servo period] and the watchdog timeouts [s]."""

    cmd_period_s: float = 0.008
    max_step_mm: float = 0.08
    max_step_deg: float = 0.04
    max_step_delta_mm: float = 0.008
    max_step_delta_deg: float = 0.004
    cmd_timeout_s: float = 0.05
    state_timeout_s: float = 0.05


class Health(NamedTuple):
    """What the node knows at one tick, besides the command stream."""

    link_connected: bool          # state socket connected
    state_age_s: float            # age of the newest valid state frame (inf: none yet)
    rpc_ok: bool                  # the latest XML-RPC call did not time out or break
    activated: bool               # the activation sequence completed since the last loss
    estop: bool = False
    main_code: int = 0
    sub_code: int = 0
    enabled: bool = True          # controller reports the robot enabled
    safety_stop: bool = False     # SI0/SI1 safety stop input active
    held: str = ''                # an operator hold (fr5/stop, fr5/enable false), as a reason


class Transition(enum.Enum):
    NONE = 0
    START = 1     # send ServoMoveStart, then this step's ServoCart
    STOP = 2      # send ServoMoveEnd and StopMotion; no ServoCart


class Step(NamedTuple):
    servo: bool                   # send ServoCart with ``increment`` this period
    increment: Vec6               # [mm, mm, mm, deg, deg, deg] in the tool (probe) frame
    transition: Transition
    reason: str                   # why servo is not active ('' while servoing)


def link_problem(h: Health, limits: ServoLimits) -> str:
    """Why the state link is not good enough to servo on ('' when it is)."""
    if not h.link_connected:
        return 'state_link_lost'
    if h.state_age_s > limits.state_timeout_s:
        return 'state_stale'
    return ''


def controller_problem(h: Health) -> str:
    """Why the controller reports itself unable to move ('' when it does not): the e-stop, a
    safety stop input, a fault code."""
    if h.estop:
        return 'estop'
    if h.safety_stop:
        return 'safety_stop'
    if h.main_code != 0:
        return f'controller_fault {h.main_code}/{h.sub_code}'
    return ''


def twist_to_increment(twist: Sequence[float], cmd_period_s: float) -> Vec6:
    """A probe-frame twist [m/s, rad/s] as one servo period's increment [mm, deg]."""
    k_lin = MM_PER_M * cmd_period_s
    k_ang = DEG_PER_RAD * cmd_period_s
    return (twist[0] * k_lin, twist[1] * k_lin, twist[2] * k_lin,
            twist[3] * k_ang, twist[4] * k_ang, twist[5] * k_ang)


def _clamp(x: float, cap: float) -> float:
    return min(cap, max(-cap, x))


def limit_increment(target: Sequence[float], previous: Sequence[float],
                    limits: ServoLimits) -> Vec6:
    """``target`` clamped per axis to the step cap, then to the step-to-step change cap."""
    out = []
    for i, (t, p) in enumerate(zip(target, previous, strict=True)):
        cap, dcap = ((limits.max_step_mm, limits.max_step_delta_mm) if i < 3
                     else (limits.max_step_deg, limits.max_step_delta_deg))
        x = _clamp(t, cap)
        out.append(p + _clamp(x - p, dcap))
    return tuple(out)  # type: ignore[return-value]


class ServoWatchdog:
    """Command freshness, servo on/off with a reason per transition, and increment shaping."""

    def __init__(self, limits: ServoLimits) -> None:
        self.limits = limits
        self.active = False
        self.reason = 'waiting_for_activation'
        self.transitions: list[tuple[int, bool, str]] = []   # (t_ns, active, reason), bounded
        self.rejected_commands = 0
        self._twist: Vec6 = ZERO6
        self._cmd_t_ns: int | None = None
        self._stop_t_ns: int | None = None
        self._last_inc: Vec6 = ZERO6

    # ------------------------------------------------------------------ inputs
    def on_command(self, twist: Sequence[float], t_ns: int) -> bool:
        """Record a ``safety/cmd_twist`` received at ``t_ns``. A non-finite or malformed twist
        is rejected (counted) and does not refresh the stream. Returns whether it was accepted."""
        if len(twist) != 6 or not all(isinstance(x, (int, float)) and math.isfinite(x)
                                      for x in twist):
            self.rejected_commands += 1
            return False
        self._twist = tuple(float(x) for x in twist)  # type: ignore[assignment]
        self._cmd_t_ns = t_ns
        return True

    def command_age_s(self, t_ns: int) -> float:
        return math.inf if self._cmd_t_ns is None else (t_ns - self._cmd_t_ns) * 1e-9

    # ------------------------------------------------------------------ rules
    def blocker(self, t_ns: int, h: Health) -> str:
        """The first reason not to servo now, or '' if nothing blocks."""
        lim = self.limits
        if h.held:
            return h.held
        problem = link_problem(h, lim)
        if problem:
            return problem
        if not h.rpc_ok:
            return 'rpc_error'
        problem = controller_problem(h)
        if problem:
            return problem
        if not h.enabled:
            return 'robot_disabled'
        if not h.activated:
            return 'waiting_for_activation'
        if self._cmd_t_ns is None:
            return 'waiting_for_command'
        if self.command_age_s(t_ns) > lim.cmd_timeout_s:
            return 'cmd_timeout'
        if not self.active and self._stop_t_ns is not None and self._cmd_t_ns <= self._stop_t_ns:
            # After a stop, only a command received after it restarts the servo.
            return 'waiting_for_fresh_command'
        return ''

    def step(self, t_ns: int, h: Health) -> Step:
        """One servo period: whether to send ServoCart, the increment, and any transition."""
        reason = self.blocker(t_ns, h)
        if reason:
            if self.active:
                self._set(t_ns, False, reason)
                self._stop_t_ns = t_ns
                self._last_inc = ZERO6
                return Step(False, ZERO6, Transition.STOP, reason)
            self.reason = reason
            return Step(False, ZERO6, Transition.NONE, reason)
        transition = Transition.NONE
        if not self.active:
            self._set(t_ns, True, '')
            self._last_inc = ZERO6
            transition = Transition.START
        inc = limit_increment(twist_to_increment(self._twist, self.limits.cmd_period_s),
                              self._last_inc, self.limits)
        self._last_inc = inc
        return Step(True, inc, transition, '')

    def force_stop(self, t_ns: int, reason: str) -> bool:
        """Mark servo stopped now (a failed ServoCart, an operator stop). True if it was active."""
        was = self.active
        if was:
            self._set(t_ns, False, reason)
            self._stop_t_ns = t_ns
        self.reason = reason
        self._last_inc = ZERO6
        return was

    def _set(self, t_ns: int, active: bool, reason: str) -> None:
        self.active = active
        self.reason = reason
        self.transitions.append((t_ns, active, reason))
        if len(self.transitions) > 1000:
            del self.transitions[:500]
