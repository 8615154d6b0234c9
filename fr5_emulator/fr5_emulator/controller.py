"""The pure core of the emulated FR5 controller: the XML-RPC methods of reference §3, no sockets.

``Fr5Controller`` keeps the controller's state (enable, mode, latched errors, e-stop, servo mode,
tool frame, F/T zero and reference frame, state period) and executes motion by handing a joint
target to an ``ArmBackend`` in ``tick(t_ns)``. ``dispatch(name, params)`` is the XML-RPC entry
point: it raises ``UnknownMethod`` (fault -506) or ``BadParams`` (fault -502) and otherwise
returns what the controller would (a bare int for setters and motions, ``[err, ...]`` for
getters). All public methods take ``lock``; the server also holds it around each call.

Behaviour the reference documents: 14 for motion while disabled/faulted/e-stopped and for
position getters while faulted; 112 for an unreachable IK target; soft-limit violation latches
(main 1, sub 22) until ResetAllError; FT_GetForceTorqueRCS needs its flag argument; period
1-1000 ms else 4; ServoJ with 7 or 8, ServoCart with 8 or 9, SetToolCoord with 4 or 6 params.

Assumptions where the reference is silent (all deliberate, see the tests):
- Start-up state: enabled, automatic mode, no fault, tool 0, F/T active, RCS 0 (tool), 8 ms.
- Mode (auto/manual) is stored and reported, but does not gate motion.
- ServoJ/ServoCart without ServoMoveStart return 14 at once (the real one may block).
- A servo command is executed over its cmdT by linear interpolation of the joint target, starting
  at the next tick, from wherever the interpolated target is then. Increments (ServoCart 1 and 2,
  GetInverseKin 1 and 2) are relative to the end of the last commanded target, not the measured
  pose, so a stream of increments integrates exactly. Mode 1 rotations are about base axes at the
  TCP (R_new = R_delta·R); mode 2 composes in the active tool frame (T_new = T·delta). pos_gain
  scales each increment component; it is ignored in mode 0. When commands stop, the last target
  is held indefinitely (no controller-side watchdog besides SetRobotStopOnComDisc).
- A joint target outside the soft limits (ServoJ, MoveJ) latches (1, 22), stops, returns 29.
  ServoCart and GetInverseKin never produce one: their IK respects the limits (else 112).
- Servo step limits (ServoJ and ServoCart in every mode; the real controller's are not public,
  these are chosen, the constants below). A step is judged on the commanded joint targets: the
  joint velocity it implies is v = (q - q_prev) / cmdT, q_prev being the end of the last accepted
  servo target, and the acceleration (v - v_prev) / cmdT, v_prev being the previous step's velocity
  while the stream runs, zero from rest: after ServoMoveStart, any stop, a refused step, or a pause
  of more than SERVO_STREAM_GAP_S (0.1 s) after the last segment ended. Refused, in this order: 29
  if a joint would exceed MAX_JOINT_SPEED_DEG_S (the URDF velocities, 3.15 rad/s J1-J3, 3.2 rad/s
  J4-J6) or MAX_JOINT_ACC_DEG_S2 (3000 deg/s^2); 4 (parameter value out of range) if the TCP of the
  active tool would move faster than MAX_TCP_SPEED_MM_S (1000 mm/s, the usual cobot TCP limit; the
  FR5 data sheet is not in the reference). 29 ("joint value exceeded") because both are executed as
  joint servo commands; 4 because the joints could do it but the Cartesian value is out of range. A
  refused step is not executed and not latched (no fault is documented for it): the previous target
  is held and the stream may go on, from rest. Why 3000 deg/s^2: our bridge's shaping (step-to-step
  caps 0.008 mm, 0.004 deg per 8 ms) accelerates the joints at about 100 deg/s^2 even at its hard
  caps (20 mm/s, 15 deg/s on its 185 mm probe), 30 times below the limit; and from rest one 8 ms
  step may reach 24 deg/s, more than the bridge's default caps (10 mm/s, 5 deg/s) need of any joint
  near home (6.5 deg/s for one axis, 9 with all six at once; at most 15 within 20 deg of home), so
  a bridge that resumes unramped after a stall passes, while a jump from rest to more than 24 deg/s
  in one 8 ms step (about 13 % of the speed limit) is refused. (At the hard caps one axis needs
  19 deg/s at home, up to 25 within 20 deg of it: an unramped resume there would be refused.)
  The gap (0.1 s) keeps commands that arrive late (jitter, a busy client) one stream: the bridge
  itself stops servoing after 50 ms without a command. Commands that arrive faster than
  their cmdT (a burst) each pass these checks, but their segments would pile up: a segment that
  starts behind the last target is stretched so that no joint exceeds its speed limit and the TCP
  moves at most MAX_TCP_SPEED_MM_S along the segment's chord (the arm lags; nothing is refused).
- StopMotion and ServoMoveEnd stop at once (target := measured joints); StopMotion also ends servo
  mode. A latched fault or e-stop does the same. A blocking MoveJ that is stopped returns 14.
- E-stop: pressing disables the robot and latches; ResetAllError returns 14 while pressed; after
  release, ResetAllError then RobotEnable(1) are needed (RobotEnable(1) returns 14 until then).
- MoveJ: quintic joint profile, duration from the largest joint move at vel·ovl % of 180 deg/s;
  desc_pos is ignored (the joints rule); offset_flag 1/2 applies the offset in base/tool frame.
- ft_sensor_data = (raw - zero) in the active tool frame with torques about the TCP (RCS 0), or
  in base-frame axes with torques about the TCP (RCS 1). FT_Activate(0) makes raw and data read
  zero. FT_GetForceTorqueOrigin returns the raw reading (FWS saw error 3 on v3.8.5.1).
- GetInverseKin config 0-7 is accepted and ignored: the solution nearest the seed is returned.
- SetToolCoord stores the frame under its id (0-15) and activates it; install must be 0.
- SetRobotStopOnComDisc is honoured for ports 0 (8080) and 3 (20004): when the last client on
  the port is gone for confirmTime, motion stops (as StopMotion).
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Callable, Sequence
from typing import Any, NamedTuple

import numpy as np

from .arm import ArmBackend
from .kinematics import (
    JOINT_LIMITS_DEG,
    Fr5Kinematics,
    matrix_to_pose,
    pose_to_matrix,
    rigid_inverse,
)
from .state_packet import StateSnapshot

# Return codes (CPP robot_error.h).
OK = 0
ERR_PARAM_COUNT = 3
ERR_PARAM_VALUE = 4
ERR_EXECUTION = 14
ERR_SERVOJ_LIMIT = 29
ERR_UNREACHABLE = 112
# Latched error for a soft-limit violation (FWS).
SOFT_LIMIT_MAIN, SOFT_LIMIT_SUB = 1, 22

# MoveJ at vel = ovl = 100 %: every joint at this speed at the peak of the profile.
MOVEJ_FULL_SPEED_DEG_S = 180.0

# Servo step limits (ServoJ, ServoCart): the module docstring says how they are applied, and
# why these values (the real controller's are not public).
MAX_JOINT_SPEED_DEG_S: tuple[float, ...] = tuple(
    float(np.rad2deg(w)) for w in (3.15, 3.15, 3.15, 3.2, 3.2, 3.2))  # URDF, reference §4.2
MAX_JOINT_ACC_DEG_S2 = 3000.0
MAX_TCP_SPEED_MM_S = 1000.0
SERVO_STREAM_GAP_S = 0.1
SOFTWARE_VERSION = ('FR5-V1-002(V6.0)', 'V3.9.4', 'V3.9.4-fr5_emulator')
SDK_VERSION = 'SDK:V2.2.4 Robot:V3.9.4 (fr5_emulator)'
_LIMITS = np.asarray(JOINT_LIMITS_DEG)
_MAX_QD = np.asarray(MAX_JOINT_SPEED_DEG_S)
_ZERO6 = [0.0] * 6


class RpcError(Exception):
    """An XML-RPC fault the controller raises (the server turns it into ``Fault(code, msg)``)."""

    code = 0


class UnknownMethod(RpcError):
    code = -506


class BadParams(RpcError):
    code = -502


class RpcCall(NamedTuple):
    name: str
    params: tuple
    t_ns: int


def rpc(*arities: int) -> Callable:
    """Mark a method as an XML-RPC method accepting the given parameter counts."""

    def mark(fn: Callable) -> Callable:
        fn._rpc_arities = frozenset(arities)  # type: ignore[attr-defined]
        return fn

    return mark


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def _int(v: Any) -> int:
    if isinstance(v, bool):
        return int(v)
    if isinstance(v, int):
        return v
    if isinstance(v, float) and v.is_integer():
        return int(v)
    raise ValueError(f'expected an int, got {v!r}')


def _float(v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise ValueError(f'expected a number, got {v!r}')
    out = float(v)
    if not np.isfinite(out):
        raise ValueError('non-finite value')
    return out


def _vec(v: Any, n: int) -> np.ndarray:
    if not isinstance(v, list | tuple) or len(v) != n:
        raise ValueError(f'expected an array of {n} numbers, got {v!r}')
    return np.array([_float(x) for x in v])


class _Segment:
    """A joint-space move from ``q_from`` to ``q_to`` over ``dur_ns``, starting at a tick."""

    def __init__(self, q_from: np.ndarray, q_to: np.ndarray, dur_ns: int, smooth: bool) -> None:
        self.q_from, self.q_to = q_from.copy(), q_to.copy()
        self.dur_ns = max(int(dur_ns), 1)
        self.smooth = smooth
        self.t0_ns: int | None = None

    def at(self, t_ns: int) -> tuple[np.ndarray, bool]:
        if self.t0_ns is None:
            self.t0_ns = t_ns
        s = min(max((t_ns - self.t0_ns) / self.dur_ns, 0.0), 1.0)
        if self.smooth:
            s = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
        return self.q_from + (self.q_to - self.q_from) * s, s >= 1.0


class Fr5Controller:
    """The emulated controller. ``arm`` is driven; ``kinematics`` defaults to ``Fr5Kinematics``.

    ``state_period_ms`` is the 20004 push period; ``clock_ns`` only stamps ``calls``.
    """

    # In position: no segment left and every joint within IN_POSITION_TOL_DEG of the target, or
    # (a physical arm with a steady-state error) every joint slower than SETTLED_SPEED_DEG_S.
    IN_POSITION_TOL_DEG = 0.001
    SETTLED_SPEED_DEG_S = 0.01
    MOVEJ_EXTRA_WAIT_S = 5.0

    def __init__(self, arm: ArmBackend, kinematics: Fr5Kinematics | None = None, *,
                 state_period_ms: int = 8,
                 clock_ns: Callable[[], int] = time.monotonic_ns) -> None:
        self.arm = arm
        self.kin = kinematics if kinematics is not None else Fr5Kinematics()
        self.lock = threading.RLock()
        self._cond = threading.Condition(self.lock)
        self._clock_ns = clock_ns
        if not 1 <= int(state_period_ms) <= 1000:
            raise ValueError('state_period_ms must be 1-1000')
        self.state_period_ms = int(state_period_ms)
        self._boot_state_period_ms = self.state_period_ms
        self.power_cycles = 0
        self.power_cycle_ns: int | None = None
        self.controller_ip = '192.168.58.2'
        self.calls: deque[RpcCall] = deque(maxlen=10000)

        self.enabled = True
        self.mode = 0
        self.main_code = 0
        self.sub_code = 0
        self.estop = False
        self._estop_latched = False
        self.servo_active = False
        self.motion_done = 1

        q = np.asarray(arm.joint_positions_deg(), dtype=float)
        self._target = q.copy()  # what the arm is told
        self._cmd_end = q.copy()  # end of the last commanded move (base of increments)
        self._seg: _Segment | None = None
        self._motion_epoch = 0  # bumped on every stop, so blocking waits can tell
        self.servo_cmd_count = 0
        self.last_servo_target = q.copy()
        self._servo_vel = np.zeros(6)  # joint velocity of the last accepted step [deg/s]
        self.servo_refusals = 0
        self.last_servo_refusal = ''  # why the latest refused servo step was refused

        self.tool_id = 0
        self.tools: dict[int, np.ndarray] = {0: np.zeros(6)}
        self._tool_T_flange = np.eye(4)
        self.ft_active = 1
        self.ft_rcs = 0
        self.ft_zero = np.zeros(6)
        self.ft_config = [0, 0, 0, 0]
        self.stop_on_com_disc: dict[int, tuple[int, int]] = {p: (0, 0) for p in range(4)}
        self._clients: dict[int, int] = {0: 0, 3: 0}
        self._com_lost_since: dict[int, int | None] = {0: None, 3: None}

        self._last_tick_ns: int | None = None
        self._seg_ended_ns: int | None = None
        self._prev_qd = np.zeros(6)
        self._qdd = np.zeros(6)

    # ------------------------------------------------------------------ dispatch
    def dispatch(self, name: str, params: Sequence[Any]) -> Any:
        """Run one XML-RPC call. Raises ``UnknownMethod`` / ``BadParams``."""
        with self.lock:
            self.record_call(name, params)
            fn = _RPC_METHODS.get(name)
            if fn is None:
                raise UnknownMethod(f"method '{name}' not supported")
            if len(params) not in fn._rpc_arities:
                raise BadParams(f'{name}: wrong number of parameters ({len(params)}; '
                                f'expects {sorted(fn._rpc_arities)})')
            try:
                return fn(self, *params)
            except (TypeError, ValueError) as exc:
                raise BadParams(f'{name}: {exc}') from exc

    def record_call(self, name: str, params: Sequence[Any]) -> None:
        """Append to the bounded record ``calls`` (name, params, t_ns from ``clock_ns``)."""
        with self.lock:
            self.calls.append(RpcCall(name, tuple(params), self._clock_ns()))

    @staticmethod
    def rpc_methods() -> list[str]:
        return sorted(_RPC_METHODS)

    # ------------------------------------------------------------------ helpers
    @property
    def joint_target_deg(self) -> np.ndarray:
        """The joint target handed to the arm at the last tick (deg)."""
        with self.lock:
            return self._target.copy()

    @property
    def faulted(self) -> bool:
        return self.main_code != 0 or self.sub_code != 0

    def _refuse_motion(self) -> bool:
        return (not self.enabled) or self.faulted or self.estop or self._estop_latched

    def _measured(self) -> np.ndarray:
        return np.asarray(self.arm.joint_positions_deg(), dtype=float)

    def _stop_now(self) -> None:
        q = self._measured()
        self._seg = None
        self._target = q.copy()
        self._cmd_end = q.copy()
        self._servo_vel = np.zeros(6)
        self._motion_epoch += 1
        self._cond.notify_all()

    def _latch(self, main: int, sub: int) -> None:
        self.main_code, self.sub_code = int(main), int(sub)
        self.servo_active = False
        self._stop_now()

    def _start_segment(self, q_to: np.ndarray, dur_s: float, smooth: bool) -> None:
        q_from = self._target.copy()
        self._seg = _Segment(q_from, q_to, int(dur_s * 1e9), smooth)
        self._cmd_end = q_to.copy()
        self.motion_done = 0

    @staticmethod
    def _in_limits(q: np.ndarray) -> bool:
        return bool(np.all(q >= _LIMITS[:, 0]) and np.all(q <= _LIMITS[:, 1]))

    def _apply_increment(self, ref_T: np.ndarray, delta: np.ndarray, frame: int) -> np.ndarray:
        """Pose ``ref_T`` moved by ``delta`` (mm/deg) in the base (1) or tool (2) frame."""
        d_T = pose_to_matrix(delta)
        if frame == 2:
            return ref_T @ d_T
        out = np.eye(4)
        out[:3, :3] = d_T[:3, :3] @ ref_T[:3, :3]
        out[:3, 3] = ref_T[:3, 3] + d_T[:3, 3]
        return out

    def _ft_data(self, raw: np.ndarray, tcp_T_base: np.ndarray | None = None) -> np.ndarray:
        """(raw - zero) from the sensor frame to the RCS frame, torques about the TCP."""
        w = raw - self.ft_zero
        sensor_T_tcp = rigid_inverse(self._tool_T_flange) @ self.arm.ft_sensor_T_flange()
        rot, p = sensor_T_tcp[:3, :3], sensor_T_tcp[:3, 3]
        f = rot @ w[:3]
        m = rot @ w[3:] + _cross(p, f)
        if self.ft_rcs == 1:
            if tcp_T_base is None:
                tcp_T_base = self.kin.fk_tcp(self._measured(), self._tool_T_flange)
            f, m = tcp_T_base[:3, :3] @ f, tcp_T_base[:3, :3] @ m
        return np.concatenate([f, m])

    def _tcp_pose(self, q: np.ndarray) -> list[float]:
        return matrix_to_pose(self.kin.fk_tcp(q, self._tool_T_flange))

    # ------------------------------------------------------------------ time
    def tick(self, t_ns: int) -> None:
        """Advance the servo/move interpolation to ``t_ns`` and hand the target to the arm."""
        with self.lock:
            dt_s = 0.0 if self._last_tick_ns is None else (t_ns - self._last_tick_ns) * 1e-9
            self._last_tick_ns = t_ns
            if self._seg is not None:
                q, finished = self._seg.at(t_ns)
                self._target = q
                if finished:
                    self._seg = None
            self.arm.set_joint_targets_deg(self._target.copy())
            qd = np.asarray(self.arm.joint_velocities_deg_s(), dtype=float)
            if dt_s > 0.0:
                self._qdd = (qd - self._prev_qd) / dt_s
            self._prev_qd = qd
            err = np.abs(self._measured() - self._target).max()
            settled = err < self.IN_POSITION_TOL_DEG or (
                np.abs(qd).max() < self.SETTLED_SPEED_DEG_S and self._seg_ended_ns is not None
                and t_ns - self._seg_ended_ns > 20_000_000)
            if self._seg is not None:
                self._seg_ended_ns = None
            elif self._seg_ended_ns is None:
                self._seg_ended_ns = t_ns
            self.motion_done = int(self._seg is None and settled)
            self._check_com_loss(t_ns)
            self._cond.notify_all()

    def _check_com_loss(self, t_ns: int) -> None:
        for port, since in self._com_lost_since.items():
            if since is None:
                continue
            enable, confirm_ms = self.stop_on_com_disc[port]
            if not enable:
                self._com_lost_since[port] = None
            elif t_ns - since >= confirm_ms * 1_000_000:
                self._com_lost_since[port] = None
                self.servo_active = False
                self._stop_now()

    def client_connected(self, port_id: int) -> None:
        """A client connected to ``port_id`` (0 = 8080, 3 = 20004, as SetRobotStopOnComDisc)."""
        with self.lock:
            if port_id in self._clients:
                self._clients[port_id] += 1
                self._com_lost_since[port_id] = None

    def client_disconnected(self, port_id: int) -> None:
        with self.lock:
            if port_id in self._clients:
                self._clients[port_id] = max(0, self._clients[port_id] - 1)
                if self._clients[port_id] == 0 and self.stop_on_com_disc[port_id][0]:
                    self._com_lost_since[port_id] = (self._last_tick_ns
                                                     if self._last_tick_ns is not None else 0)

    # ------------------------------------------------------------------ test hooks
    def set_estop(self, pressed: bool) -> None:
        """Press (True) or release (False) the emergency stop."""
        with self.lock:
            if pressed:
                self.estop = True
                self._estop_latched = True
                self.enabled = False
                self.servo_active = False
                self._stop_now()
            else:
                self.estop = False

    def power_cycle(self) -> None:
        """A controller reboot (test hook): back to the start-up state of the assumptions above.

        Lost: enable/mode/latched errors, servo mode and its command counter, every tool frame
        (tool 0 active), the F/T zero (raw and data read the same again), the RCS, the state
        period (the constructor's) and SetRobotStopOnComDisc. Kept: the arm where it stands
        (motion stops), the physical e-stop button (still pressed if it was), the call record.
        The server's :meth:`~fr5_emulator.server.Fr5Emulator.restart` drops the connections.
        """
        with self.lock:
            self._stop_now()
            self.enabled = not self.estop
            self._estop_latched = self.estop
            self.mode = 0
            self.main_code = self.sub_code = 0
            self.servo_active = False
            self.motion_done = 1
            q = self._measured()
            self.servo_cmd_count = 0
            self.last_servo_target = q.copy()
            self.tool_id = 0
            self.tools = {0: np.zeros(6)}
            self._tool_T_flange = np.eye(4)
            self.ft_active = 1
            self.ft_rcs = 0
            self.ft_zero = np.zeros(6)
            self.ft_config = [0, 0, 0, 0]
            self.state_period_ms = self._boot_state_period_ms
            self.stop_on_com_disc = {p: (0, 0) for p in range(4)}
            self._com_lost_since = {0: None, 3: None}
            self._seg_ended_ns = None
            self.power_cycles += 1
            self.power_cycle_ns = self._clock_ns()     # calls after this reached the new boot

    def inject_fault(self, main: int, sub: int) -> None:
        """Latch an error (main, sub) until ResetAllError; motion stops."""
        with self.lock:
            self._latch(main, sub)

    def cancel_blocking_waits(self) -> None:
        """Wake every blocked MoveJ (used when the server stops)."""
        with self.lock:
            self._motion_epoch += 1
            self._cond.notify_all()

    def snapshot(self) -> StateSnapshot:
        """Everything the 20004 packet needs, at the arm's current state."""
        with self.lock:
            q = self._measured()
            qd = np.asarray(self.arm.joint_velocities_deg_s(), dtype=float)
            flange = self.kin.fk_flange(q)
            tcp = flange @ self._tool_T_flange
            jac = self.kin.jacobian(q, self._tool_T_flange)
            twist = jac @ np.deg2rad(qd)
            tcp_speed = np.concatenate([twist[:3] * 1e3, np.rad2deg(twist[3:])])
            raw = np.asarray(self.arm.ft_raw(), dtype=float) if self.ft_active else np.zeros(6)
            data = self._ft_data(raw, tcp) if self.ft_active else np.zeros(6)
            moving = self._seg is not None or not self.motion_done
            return StateSnapshot(
                joints_deg=q, tcp_pose=np.array(matrix_to_pose(tcp)),
                flange_pose=np.array(matrix_to_pose(flange)), joint_vel_deg_s=qd,
                joint_acc_deg_s2=self._qdd.copy(), tcp_speed=tcp_speed,
                target_tcp_speed=tcp_speed,
                joint_torque_nm=np.asarray(self.arm.joint_torques_nm(), dtype=float),
                ft_raw=raw, ft_data=data, ft_active=self.ft_active, estop=int(self.estop),
                motion_done=int(self.motion_done), main_code=self.main_code,
                sub_code=self.sub_code, robot_mode=self.mode, program_state=1,
                robot_state=2 if moving else 1, enabled=int(self.enabled),
                tool_id=self.tool_id, tool_coord=self.tools.get(self.tool_id, np.zeros(6)),
                last_servo_target=self.last_servo_target.copy(),
                servo_cmd_count=self.servo_cmd_count,
                t_ns=self._last_tick_ns or 0)

    # ------------------------------------------------------------------ RPC: state
    @rpc(1)
    def RobotEnable(self, state: Any) -> int:
        s = _int(state)
        if s not in (0, 1):
            return ERR_PARAM_VALUE
        if s == 1:
            if self.estop or self._estop_latched:
                return ERR_EXECUTION
            if not self.enabled:
                self._stop_now()
            self.enabled = True
        else:
            self.enabled = False
            self.servo_active = False
            self._stop_now()
        return OK

    @rpc(1)
    def Mode(self, state: Any) -> int:
        s = _int(state)
        if s not in (0, 1):
            return ERR_PARAM_VALUE
        self.mode = s
        return OK

    @rpc(0)
    def ResetAllError(self) -> int:
        if self.estop:
            return ERR_EXECUTION
        self.main_code = self.sub_code = 0
        self._estop_latched = False
        return OK

    @rpc(0)
    def StopMotion(self) -> int:
        self.servo_active = False
        self._stop_now()
        return OK

    # ------------------------------------------------------------------ RPC: servo
    @rpc(0)
    def ServoMoveStart(self) -> int:
        if self._refuse_motion():
            return ERR_EXECUTION
        self._seg = None
        self._cmd_end = self._target.copy()
        self._servo_vel = np.zeros(6)
        self.servo_active = True
        return OK

    @rpc(0)
    def ServoMoveEnd(self) -> int:
        if self.servo_active:
            self.servo_active = False
            self._stop_now()
        return OK

    def _servo_gate(self, cmd_t: float) -> int:
        if self._refuse_motion() or not self.servo_active:
            return ERR_EXECUTION
        if not 0.001 <= cmd_t <= 0.016 + 1e-12:
            return ERR_PARAM_VALUE
        return OK

    def _stream_velocity(self) -> np.ndarray:
        """The joint velocity [deg/s] the next servo step starts from: the last accepted
        step's while the stream runs, zero once its segment has been over for longer than
        ``SERVO_STREAM_GAP_S`` (``_stop_now``, ServoMoveStart and a refusal zero it too)."""
        if (self._seg is None and self._seg_ended_ns is not None
                and self._last_tick_ns is not None
                and self._last_tick_ns - self._seg_ended_ns > SERVO_STREAM_GAP_S * 1e9):
            return np.zeros(6)
        return self._servo_vel

    def _servo_step_refusal(self, q: np.ndarray, cmd_t: float,
                            target_T: np.ndarray | None = None) -> tuple[int, str]:
        """(code, reason) if the step from the last servo target to ``q`` [deg] in ``cmd_t``
        [s] breaks a servo step limit, else (OK, ''). ``target_T``: the TCP pose at ``q`` if
        known. Joint speed and acceleration first (29), then the TCP speed (4)."""
        v = (q - self._cmd_end) / cmd_t
        over = np.abs(v) / _MAX_QD
        j = int(np.argmax(over))
        if over[j] > 1.0 + 1e-9:
            return ERR_SERVOJ_LIMIT, (f'J{j + 1} speed {abs(v[j]):.1f} deg/s over '
                                      f'{_MAX_QD[j]:.1f} deg/s')
        acc = np.abs(v - self._stream_velocity()) / cmd_t
        j = int(np.argmax(acc))
        if acc[j] > MAX_JOINT_ACC_DEG_S2 * (1.0 + 1e-9):
            return ERR_SERVOJ_LIMIT, (f'J{j + 1} acceleration {acc[j]:.0f} deg/s^2 over '
                                      f'{MAX_JOINT_ACC_DEG_S2:.0f} deg/s^2')
        if target_T is None:
            target_T = self.kin.fk_tcp(q, self._tool_T_flange)
        from_T = self.kin.fk_tcp(self._cmd_end, self._tool_T_flange)
        speed = float(np.linalg.norm(target_T[:3, 3] - from_T[:3, 3])) * 1e3 / cmd_t
        if speed > MAX_TCP_SPEED_MM_S * (1.0 + 1e-9):
            return ERR_PARAM_VALUE, (f'TCP speed {speed:.0f} mm/s over '
                                     f'{MAX_TCP_SPEED_MM_S:.0f} mm/s')
        return OK, ''

    def _servo_duration_s(self, q: np.ndarray, cmd_t: float,
                          target_T: np.ndarray | None) -> float:
        """``cmd_t``, or longer where the segment starts behind the last target (commands
        arriving faster than their cmdT, a burst): no joint faster than its speed limit, the
        TCP no faster than ``MAX_TCP_SPEED_MM_S`` along the segment's chord."""
        if self._seg is None:        # at the last target: the step limits already hold
            return cmd_t
        dur = max(cmd_t, float(np.max(np.abs(q - self._target) / _MAX_QD)))
        if target_T is None:
            target_T = self.kin.fk_tcp(q, self._tool_T_flange)
        from_T = self.kin.fk_tcp(self._target, self._tool_T_flange)
        dist_mm = float(np.linalg.norm(target_T[:3, 3] - from_T[:3, 3])) * 1e3
        return max(dur, dist_mm / MAX_TCP_SPEED_MM_S)

    def _servo_to(self, q: np.ndarray, cmd_t: float,
                  target_T: np.ndarray | None = None) -> int:
        """Execute one servo step, or refuse it (the previous target is held, from rest)."""
        code, reason = self._servo_step_refusal(q, cmd_t, target_T)
        if code:
            self._servo_vel = np.zeros(6)
            self.servo_refusals += 1
            self.last_servo_refusal = reason
            return code
        self._servo_vel = (q - self._cmd_end) / cmd_t
        self._start_segment(q, self._servo_duration_s(q, cmd_t, target_T), smooth=False)
        self.servo_cmd_count += 1
        self.last_servo_target = q.copy()
        return OK

    @rpc(7, 8)
    def ServoJ(self, joint: Any, ex: Any, acc: Any, vel: Any, cmd_t: Any, filter_t: Any,
               gain: Any, cmd_id: Any = 0) -> int:
        q = _vec(joint, 6)
        _vec(ex, 4)
        for v in (acc, vel, filter_t, gain):
            _float(v)
        _int(cmd_id)
        cmd_t = _float(cmd_t)
        err = self._servo_gate(cmd_t)
        if err:
            return err
        if not self._in_limits(q):
            self._latch(SOFT_LIMIT_MAIN, SOFT_LIMIT_SUB)
            return ERR_SERVOJ_LIMIT
        return self._servo_to(q, cmd_t)

    @rpc(8, 9)
    def ServoCart(self, mode: Any, pose: Any, pos_gain: Any, *rest: Any) -> int:
        if len(rest) == 6:
            _vec(rest[0], 4)
            rest = rest[1:]
        acc, vel, cmd_t, filter_t, gain = rest
        mode = _int(mode)
        p = _vec(pose, 6)
        g = _vec(pos_gain, 6)
        for v in (acc, vel, filter_t, gain):
            _float(v)
        cmd_t = _float(cmd_t)
        err = self._servo_gate(cmd_t)
        if err:
            return err
        if mode not in (0, 1, 2):
            return ERR_PARAM_VALUE
        if mode == 0:
            target = pose_to_matrix(p)
        else:
            ref = self.kin.fk_tcp(self._cmd_end, self._tool_T_flange)
            target = self._apply_increment(ref, p * g, mode)
        q = self.kin.ik(target, self._cmd_end, self._tool_T_flange)
        if q is None:
            return ERR_UNREACHABLE
        return self._servo_to(q, cmd_t, target)

    # ------------------------------------------------------------------ RPC: MoveJ
    @rpc(11)
    def MoveJ(self, joint: Any, desc: Any, tool: Any, user: Any, vel: Any, acc: Any, ovl: Any,
              ex: Any, blend_t: Any, offset_flag: Any, offset: Any) -> int:
        q = _vec(joint, 6)
        _vec(desc, 6)
        _vec(ex, 4)
        _int(tool)
        _int(user)
        _float(acc)
        vel, ovl, blend_t = _float(vel), _float(ovl), _float(blend_t)
        offset_flag, off = _int(offset_flag), _vec(offset, 6)
        if self._refuse_motion() or self.servo_active:
            return ERR_EXECUTION
        if not (0.0 < vel <= 100.0 and 0.0 < ovl <= 100.0) or offset_flag not in (0, 1, 2) or \
                not (blend_t == -1.0 or 0.0 <= blend_t <= 500.0):
            return ERR_PARAM_VALUE
        if offset_flag:
            target = self._apply_increment(self.kin.fk_tcp(q, self._tool_T_flange), off,
                                           offset_flag)
            q2 = self.kin.ik(target, q, self._tool_T_flange)
            if q2 is None:
                return ERR_UNREACHABLE
            q = q2
        if not self._in_limits(q):
            self._latch(SOFT_LIMIT_MAIN, SOFT_LIMIT_SUB)
            return ERR_SERVOJ_LIMIT
        speed = MOVEJ_FULL_SPEED_DEG_S * vel / 100.0 * ovl / 100.0
        dist = float(np.max(np.abs(q - self._target)))
        dur_s = max(1.875 * dist / speed, 0.01)  # quintic peak speed = 1.875 × mean
        self._start_segment(q, dur_s, smooth=True)
        if blend_t != -1.0:
            return OK
        epoch = self._motion_epoch
        deadline = time.monotonic() + dur_s + self.MOVEJ_EXTRA_WAIT_S
        while True:
            if self._motion_epoch != epoch:
                return ERR_EXECUTION
            if self._seg is None and self.motion_done:
                return OK
            remaining = deadline - time.monotonic()
            if remaining <= 0.0:
                return OK if self._seg is None else ERR_EXECUTION
            self._cond.wait(min(remaining, 0.05))

    # ------------------------------------------------------------------ RPC: getters
    def _pose_getter(self, flag: Any, value: Callable[[], Sequence[float]]) -> list:
        _int(flag)
        if self.faulted:
            return [ERR_EXECUTION, *_ZERO6]
        return [OK, *(float(v) for v in value())]

    @rpc(1)
    def GetActualJointPosDegree(self, flag: Any) -> list:
        return self._pose_getter(flag, self._measured)

    @rpc(1)
    def GetActualTCPPose(self, flag: Any) -> list:
        return self._pose_getter(flag, lambda: self._tcp_pose(self._measured()))

    @rpc(1)
    def GetActualToolFlangePose(self, flag: Any) -> list:
        return self._pose_getter(
            flag, lambda: matrix_to_pose(self.kin.fk_flange(self._measured())))

    @rpc(1)
    def GetActualTCPNum(self, flag: Any) -> list:
        _int(flag)
        return [OK, self.tool_id]

    @rpc(1)
    def GetTCPOffset(self, flag: Any) -> list:
        _int(flag)
        return [OK, *(float(v) for v in self.tools.get(self.tool_id, np.zeros(6)))]

    @rpc(1)
    def GetForwardKin(self, joint: Any) -> list:
        return [OK, *self._tcp_pose(_vec(joint, 6))]

    def _ik(self, kind: int, pose: np.ndarray, seed: np.ndarray) -> list:
        if kind not in (0, 1, 2):
            return [ERR_PARAM_VALUE, *_ZERO6]
        if kind == 0:
            target = pose_to_matrix(pose)
        else:
            ref = self.kin.fk_tcp(self._measured(), self._tool_T_flange)
            target = self._apply_increment(ref, pose, kind)
        q = self.kin.ik(target, seed, self._tool_T_flange)
        if q is None:
            return [ERR_UNREACHABLE, *_ZERO6]
        return [OK, *(float(v) for v in q)]

    @rpc(3)
    def GetInverseKin(self, kind: Any, pose: Any, config: Any) -> list:
        kind, p, config = _int(kind), _vec(pose, 6), _int(config)
        if not -1 <= config <= 7:
            return [ERR_PARAM_VALUE, *_ZERO6]
        return self._ik(kind, p, self._measured())

    @rpc(3)
    def GetInverseKinRef(self, kind: Any, pose: Any, joint_ref: Any) -> list:
        return self._ik(_int(kind), _vec(pose, 6), _vec(joint_ref, 6))

    @rpc(0)
    def GetRobotErrorCode(self) -> list:
        return [OK, self.main_code, self.sub_code]

    @rpc(0)
    def GetRobotMotionDone(self) -> list:
        return [OK, int(self.motion_done)]

    @rpc(0)
    def GetSDKVersion(self) -> list:
        return [OK, SDK_VERSION]

    @rpc(0)
    def GetControllerIP(self) -> list:
        return [OK, self.controller_ip]

    @rpc(0)
    def GetSoftwareVersion(self) -> list:
        return [OK, *SOFTWARE_VERSION]

    @rpc(1)
    def GetJointSoftLimitDeg(self, flag: Any) -> list:
        _int(flag)
        return [OK, *(float(v) for v in _LIMITS.reshape(-1))]

    # ------------------------------------------------------------------ RPC: F/T
    @rpc(1)
    def FT_GetForceTorqueRCS(self, flag: Any) -> list:
        _int(flag)
        return [OK, *(float(v) for v in self.snapshot().ft_data)]

    @rpc(1)
    def FT_GetForceTorqueOrigin(self, flag: Any) -> list:
        _int(flag)
        return [OK, *(float(v) for v in self.snapshot().ft_raw)]

    @rpc(1)
    def FT_SetZero(self, state: Any) -> int:
        s = _int(state)
        if s == 1:
            self.ft_zero = np.asarray(self.arm.ft_raw(), dtype=float).copy()
        elif s == 0:
            self.ft_zero = np.zeros(6)
        else:
            return ERR_PARAM_VALUE
        return OK

    @rpc(1, 2)
    def FT_SetRCS(self, ref: Any, coord: Any = None) -> int:
        r = _int(ref)
        if coord is not None:
            _vec(coord, 6)
        if r not in (0, 1):
            return ERR_PARAM_VALUE
        self.ft_rcs = r
        return OK

    @rpc(1)
    def FT_Activate(self, state: Any) -> int:
        s = _int(state)
        if s not in (0, 1):
            return ERR_PARAM_VALUE
        self.ft_active = s
        return OK

    @rpc(4)
    def FT_SetConfig(self, company: Any, device: Any, softver: Any, bus: Any) -> int:
        self.ft_config = [_int(company), _int(device), _int(softver), _int(bus)]
        return OK

    @rpc(0)
    def FT_GetConfig(self) -> list:
        return [OK, *self.ft_config]

    # ------------------------------------------------------------------ RPC: tool, period
    @rpc(4, 6)
    def SetToolCoord(self, tool_id: Any, t_coord: Any, kind: Any, install: Any,
                     tool_no: Any = 0, load_num: Any = 0) -> int:
        i, c, kind, install = _int(tool_id), _vec(t_coord, 6), _int(kind), _int(install)
        _int(tool_no)
        _int(load_num)
        if not 0 <= i <= 15 or kind not in (0, 1) or install != 0:
            return ERR_PARAM_VALUE
        self.tools[i] = c
        self.tool_id = i
        self._tool_T_flange = pose_to_matrix(c)
        return OK

    @rpc(1)
    def SetRobotRealtimeStateSamplePeriod(self, period_ms: Any) -> int:
        p = _int(period_ms)
        if not 1 <= p <= 1000:
            return ERR_PARAM_VALUE
        self.state_period_ms = p
        return OK

    @rpc(0)
    def GetRobotRealtimeStateSamplePeriod(self) -> list:
        return [OK, self.state_period_ms]

    @rpc(1)
    def SetRobotStopOnComDisc(self, args: Any) -> int:
        if not isinstance(args, list | tuple) or len(args) != 3:
            raise ValueError('expects one array [portID, enable, confirmTime_ms]')
        port, en, ms = (_int(v) for v in args)
        if port not in range(4) or en not in (0, 1) or not 0 <= ms <= 5000:
            return ERR_PARAM_VALUE
        self.stop_on_com_disc[port] = (en, ms)
        return OK

    @rpc(1)
    def GetRobotStopOnComDisc(self, args: Any) -> list:
        if not isinstance(args, list | tuple) or len(args) != 1:
            raise ValueError('expects one array [portID]')
        port = _int(args[0])
        if port not in range(4):
            return [ERR_PARAM_VALUE, 0, 0]
        return [OK, *self.stop_on_com_disc[port]]


_RPC_METHODS: dict[str, Callable] = {
    name: fn for name, fn in vars(Fr5Controller).items() if hasattr(fn, '_rpc_arities')
}
