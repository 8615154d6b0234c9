"""The bridge's session with the controller, as a pure core: every safety decision in one place.

No ROS, no sockets, no threads; time is ``t_ns`` (integer nanoseconds, one monotonic clock). The
node feeds it what happened (decoded state frames, link events, XML-RPC outcomes, the operator's
service calls) and does what it answers (:class:`Command`: activate, servo, stop; a
:class:`Decision` per request; whether to publish ``ft/wrench``). The servo rules themselves
(command freshness, increments, when to stop) are :class:`~fr5_bridge.servo.ServoWatchdog`'s;
the rules "is the link good" and "is the controller able to move" are
:func:`~fr5_bridge.servo.link_problem` and :func:`~fr5_bridge.servo.controller_problem`, shared
with the watchdog rather than repeated here.

Session rules:

- **Activation** (:func:`activation_calls`) runs at start when ``auto_enable``, after a link
  loss or a cleared fault, and on ``fr5/enable true``. A failed one is retried with exponential
  back-off (:class:`rus_common.link.Backoff`). A call the firmware refuses with fault -502 is
  retried once in the older firmware's form (:func:`run_calls`).
- **Holds**: an e-stop (latched from every frame, so a short press is never missed),
  ``fr5/stop`` and ``fr5/enable false`` hold the bridge: no servo and no automatic activation
  until ``fr5/enable true``, the operator's consent. Releasing the e-stop is not consent.
- **Tare gating**: no ``ft/wrench`` before the start-up tare (``tare_at_start``) nor for the
  frames sampled before a tare completed; ``fr5/tare`` is refused while servoing (a tare in
  contact would make the pressing force read zero).
- **Gravity compensation** (a payload in :class:`SessionConfig`, :mod:`rus_common.payload`):
  the tare orientation is the tool orientation of the newest frame when a tare (start-up or
  ``fr5/tare``; the bridge is not servoing during one) completes, or, when there is no fresh
  frame then (the start-up tare may run before the state link is up), of the first frame
  sampled after it. Every wrench published from then on has the payload's weight at that
  frame's orientation, relative to the tare's, removed. Without a tare by the bridge
  (``tare_at_start`` false, none yet) the zero's pose is unknown and the wrench is passed as
  it is.
- **Controller restart**: a rebooted controller has lost the F/T zero (and its tool frame, servo
  state). The bridge's evidence (the protocol has no uptime or boot counter):

  * the controller refused a connection (state port or XML-RPC: its software was down), after a
    session in which it streamed state, or
  * the first frame of a new state connection shows the controller forgot what only a restart
    resets: ``servoJCmdNum`` (its servo command counter) lower than in the previous
    connection's last frame, or the active tool no longer the one the activation set.

  Then the bridge holds motion (:data:`HELD_RESTART`), stops publishing ``ft/wrench`` and
  reports the restart (:data:`RESTART_MAIN_CODE` in ``fr5/status``, an error in the log) until
  the operator re-tares in the air (``fr5/tare``) and then consents (``fr5/enable true``;
  refused before the tare). A network loss (the controller still listening, nothing forgotten)
  is not a restart: the session re-activates by itself as before.
- **A zero it did not take** (``tare_at_start``): the start-up tare waits for the first state
  frame, and if the controller's F/T already carries a zero (``ft`` and ``ft_raw`` differ in
  force magnitude by more than :data:`FOREIGN_ZERO_N`: this bridge was restarted after a crash,
  or another client tared), the bridge does not tare: the probe may be in contact, and a tare in
  contact hides the pressing force. It holds as after a restart (:data:`HELD_ZERO`,
  :data:`RESTART_MAIN_CODE` / :data:`ZERO_SUB_CODE` in ``fr5/status``) until ``fr5/tare`` in
  the air and ``fr5/enable true``. A clean shutdown leaves its zero too: whatever ended the
  last session, the probe may be in contact now. Only the first start after the controller's
  own start (no zero in force) tares by itself.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple, Protocol

from fr5_bridge.errors import (
    ControllerRpcError,
    RpcFault,
    RpcLinkError,
    link_in_doubt,
    wants_older_form,
)
from fr5_bridge.protocol import RobotState
from fr5_bridge.servo import (
    ZERO6,
    Health,
    ServoLimits,
    ServoWatchdog,
    Transition,
    Vec6,
    controller_problem,
    link_problem,
)
from rus_common.link import Backoff
from rus_common.payload import GravityCompensator, Payload, tool_rotation

HELD_STOPPED = 'stopped_by_operator'
HELD_DISABLED = 'disabled_by_operator'
HELD_ESTOP = 'estop_enable_required'
HELD_RESTART = 'controller_restarted_retare_required'
HELD_ZERO = 'foreign_zero_retare_required'
STRONG_HOLDS = (HELD_RESTART, HELD_ZERO)   # only fr5/tare then fr5/enable lift these
FOREIGN_ZERO_N = 0.05                      # | |ft| - |ft_raw| | [N] beyond: a zero in force
# fr5/status main/sub code while a detected restart is not yet acknowledged (re-tare + enable).
# Negative like the vendor SDKs' own client-side codes (-1..-4), so never a controller's code;
# RobotStatus has no field for a bridge-side hold reason.
RESTART_MAIN_CODE = -10
RESTART_SUB_CODE = 1
ZERO_SUB_CODE = 2
SERVO_CART_MODE_TOOL_INCREMENT = 2


@dataclass(frozen=True)
class SessionConfig:
    """What the session needs of the bridge's parameters (see ``BridgeParams``)."""

    tool_id: int = 1
    tool_coord: tuple[float, ...] = (0.0, 0.0, 185.0, 0.0, 0.0, 0.0)
    state_period_ms: int = 8
    tare_at_start: bool = True
    auto_enable: bool = True
    activation_backoff_min_s: float = 0.2
    activation_backoff_max_s: float = 2.0
    tare_settle_s: float = 0.1            # between FT_SetZero(0) and FT_SetZero(1)
    payload: Payload = Payload(0.0)       # what the F/T sensor carries; mass 0: no compensation


# ====================================================================== controller calls
class Call(NamedTuple):
    """One XML-RPC call of a sequence."""

    method: str
    params: tuple = ()
    older: tuple | None = None     # the older firmware's form, tried once on fault -502
    getter: bool = False           # the reply is [err, values...]: values are returned
    optional: bool = False         # a fault or error code is reported, not fatal
    settle_s: float = 0.0          # wait this long after the call


class CommandPort(Protocol):
    """What :func:`run_calls` needs of an XML-RPC client (``fr5_bridge.client.RpcClient``)."""

    def command(self, method: str, *params: Any) -> None: ...

    def get(self, method: str, *params: Any) -> list[Any]: ...


STOP_CALLS = (Call('ServoMoveEnd'), Call('StopMotion'))


def tare_calls(cfg: SessionConfig) -> list[Call]:
    """Zero the F/T sensor where it is: remove the old zero, settle, take the new one."""
    return [Call('FT_SetZero', (0,), settle_s=cfg.tare_settle_s), Call('FT_SetZero', (1,))]


def activation_calls(cfg: SessionConfig, tare: bool) -> list[Call]:
    """The activation sequence (and, with ``tare``, the working-pose tare at its end).

    GetControllerIP is the liveness probe; SetToolCoord's wire form of robot >= 3.8 is (id,
    t_coord, type 0 = tool, install 0 = on the flange, toolID, loadNum), older firmware takes
    the first four; FT_SetRCS(0) puts the F/T data in the tool frame (older: one argument).
    StopMotion and ServoMoveEnd leave no motion or servo mode from before; ServoMoveStart
    follows when the watchdog first lets servoing begin.
    """
    coord = list(cfg.tool_coord)
    calls = [
        Call('GetControllerIP', getter=True),
        Call('GetSoftwareVersion', getter=True, optional=True),
        Call('ResetAllError'),
        Call('Mode', (0,)),
        Call('RobotEnable', (1,)),
        Call('SetToolCoord', (cfg.tool_id, coord, 0, 0, 0, 0),
             older=(cfg.tool_id, coord, 0, 0)),
        Call('FT_SetRCS', (0, [0.0] * 6), older=(0,)),
        Call('SetRobotRealtimeStateSamplePeriod', (cfg.state_period_ms,)),
        Call('StopMotion'),
        Call('ServoMoveEnd'),
    ]
    return calls + (tare_calls(cfg) if tare else [])


def servo_cart_params(increment: Sequence[float], cmd_period_s: float) -> tuple:
    """ServoCart's wire parameters for one tool-frame increment [mm, deg] (robot >= 3.9.3)."""
    return (SERVO_CART_MODE_TOOL_INCREMENT, list(increment), [1.0] * 6, [0.0] * 4, 0.0, 0.0,
            cmd_period_s, 0.0, 0.0)


def run_calls(calls: Sequence[Call], port: CommandPort, *, sleep: Callable[[float], None],
              note: Callable[[str], None]) -> dict[str, list[Any]]:
    """Run ``calls`` in order; the first failure of a required call raises its
    :class:`~fr5_bridge.errors.ControllerRpcError`. Returns the getters' values by method.

    The firmware fallback is here and only here: a call with an ``older`` form that is refused
    with fault -502 (wrong argument count) is sent again in that form, and ``note`` says so.
    An optional call's fault or error code goes to ``note``; a timeout or broken link is never
    optional (the sequence cannot go on without the controller).
    """
    out: dict[str, list[Any]] = {}
    for c in calls:
        fn = port.get if c.getter else port.command
        try:
            try:
                result = fn(c.method, *c.params)
            except RpcFault as exc:
                if c.older is None or not wants_older_form(exc):
                    raise
                note(f'{c.method}: {len(c.params)}-argument form refused, using '
                     f'{len(c.older)} arguments')
                result = fn(c.method, *c.older)
        except ControllerRpcError as exc:
            if not c.optional or link_in_doubt(exc):
                raise
            note(f'{exc} (not required, going on)')
            continue
        if c.getter:
            out[c.method] = result
        if c.settle_s > 0.0:
            sleep(c.settle_s)
    return out


# ====================================================================== the session
class Do(enum.Enum):
    NOTHING = 'nothing'
    ACTIVATE = 'activate'      # run activation_calls(cfg, tare); report activation_done/failed
    STOP = 'stop'              # STOP_CALLS (servo just stopped)
    SERVO = 'servo'            # (ServoMoveStart if start, then) ServoCart(increment)
    TARE = 'tare'              # the start-up tare after an activation without it (tare_calls);
                               # report tare_done / startup_tare_failed


class Command(NamedTuple):
    """What the servo thread does this period."""

    do: Do
    increment: Vec6 = ZERO6        # [mm, mm, mm, deg, deg, deg], tool frame (SERVO)
    start: bool = False            # ServoMoveStart first (SERVO)
    tare: bool = False             # the activation ends with the start-up tare (ACTIVATE)
    reason: str = ''               # why not servoing (STOP, NOTHING)


class Decision(NamedTuple):
    """The answer to an operator request, and what the node does for it."""

    ok: bool
    message: str = ''
    stop_first: bool = False       # send STOP_CALLS (servo was active)
    activate: bool = False         # then run the activation
    tare: bool = False             # with the start-up tare


class StateVerdict(NamedTuple):
    publish_wrench: bool           # the frame's F/T is tared: publish ft/wrench
    alarm: str = ''                # a restart detected on this frame: log as an error
    wrench: Vec6 = ZERO6           # what to publish (publish_wrench): the F/T, compensated


class Fingerprint(NamedTuple):
    """What of a frame only a controller restart resets."""

    tool_id: int
    servo_cmd_count: int | None


def restart_evidence(before: Fingerprint | None, after: Fingerprint, tool_id: int) -> str:
    """Why the controller behind ``after`` (first frame of a new connection) has restarted
    since ``before`` (last frame of the previous one), or '' if nothing says so."""
    if before is None:
        return ''
    b, a = before.servo_cmd_count, after.servo_cmd_count
    if b is not None and a is not None and a < b:
        return f'its servo command counter went back from {b} to {a}'
    if before.tool_id == tool_id and after.tool_id != tool_id:
        return f'its active tool went from {tool_id} to {after.tool_id}'
    return ''


class BridgeSession:
    """The session state machine. One instance per node; the node serialises all calls."""

    def __init__(self, cfg: SessionConfig, limits: ServoLimits) -> None:
        self.cfg = cfg
        self.limits = limits
        self.watchdog = ServoWatchdog(limits)
        self.activated = False
        self.rpc_ok = True
        self.held = ''
        self.link_up = False
        self.last_state: RobotState | None = None
        self.last_state_ns: int | None = None
        self.tare_valid = not cfg.tare_at_start      # tare_at_start False: publish as it is
        self.tare_lost_reason = 'the start-up tare has not run' if cfg.tare_at_start else ''
        self.restart_pending = False                 # detected, not yet re-tared + enabled
        self.zero_pending = False                    # a foreign zero found, likewise
        self.restarts = 0
        self.last_activation_error = ''
        self._startup_tare_pending = cfg.tare_at_start
        self._wrench_from_ns = 0
        self._first_activation = True
        self._armed = False          # an activation succeeded: a restart matters from now on
        self._streamed = False       # ... and the controller has streamed state since
        self._new_connection = False
        self._fingerprint: Fingerprint | None = None
        self._backoff = Backoff(cfg.activation_backoff_min_s, cfg.activation_backoff_max_s)
        self._period_ns = cfg.state_period_ms * 1_000_000
        self.gravity = GravityCompensator(cfg.payload) if cfg.payload.active else None
        self._capture_tare_pose = False

    # ------------------------------------------------------------------ what the node reads
    def robot_enabled(self) -> bool:
        st = self.last_state
        if st is not None and st.enable_state is not None:
            return st.enable_state != 0
        return self.activated

    def state_age_s(self, t_ns: int) -> float:
        if self.last_state_ns is None:
            return float('inf')
        return max(0.0, (t_ns - self.last_state_ns) * 1e-9)

    def connected(self, t_ns: int) -> bool:
        return (self.link_up and self.rpc_ok
                and self.state_age_s(t_ns) <= self.limits.state_timeout_s)

    def status_codes(self) -> tuple[int, int]:
        """fr5/status main/sub code: the controller's, or the restart's while it is pending."""
        st = self.last_state
        if st is not None and st.main_code != 0:
            return st.main_code, st.sub_code
        if self.restart_pending:
            return RESTART_MAIN_CODE, RESTART_SUB_CODE
        if self.zero_pending:
            return RESTART_MAIN_CODE, ZERO_SUB_CODE
        return (st.main_code, st.sub_code) if st is not None else (0, 0)

    def health(self, t_ns: int) -> Health:
        st = self.last_state
        return Health(
            link_connected=self.link_up, state_age_s=self.state_age_s(t_ns),
            rpc_ok=self.rpc_ok, activated=self.activated,
            estop=st.estop if st else False, main_code=st.main_code if st else 0,
            sub_code=st.sub_code if st else 0, enabled=self.robot_enabled(),
            safety_stop=st.safety_stop if st else False, held=self.held)

    # ------------------------------------------------------------------ inputs: controller
    def on_state(self, state: RobotState, t_ns: int) -> StateVerdict:
        """A valid state frame received at ``t_ns``."""
        alarm = ''
        fp = Fingerprint(state.tool_id, state.servo_cmd_count)
        if self._new_connection:
            self._new_connection = False
            why = restart_evidence(self._fingerprint, fp, self.cfg.tool_id)
            if why and self._armed:
                alarm = self._restarted(f'the new state connection shows {why}')
        self._fingerprint = fp
        if self.last_state is None and self._startup_tare_pending:
            alarm = alarm or self._check_foreign_zero(state)
        self.last_state, self.last_state_ns = state, t_ns
        self._streamed = self._streamed or self._armed
        if state.estop and self.held not in (HELD_DISABLED, *STRONG_HOLDS):
            self.held = HELD_ESTOP
        publish = self.tare_valid and t_ns >= self._wrench_from_ns
        return StateVerdict(publish, alarm, self._wrench(state) if publish else state.ft)

    def _wrench(self, state: RobotState) -> Vec6:
        """The frame's F/T without the payload's weight (as it is when there is no payload or
        no tare orientation)."""
        g = self.gravity
        if g is None:
            return state.ft
        rotation = tool_rotation(state.tcp_pose)
        if self._capture_tare_pose:
            self._capture_tare_pose = False
            g.set_tare(rotation)
        return g.compensate(state.ft, rotation) if g.ready else state.ft

    def _check_foreign_zero(self, state: RobotState) -> str:
        """Before the start-up tare: a zero already in force is a hold, not a tare."""
        raw, data = math.hypot(*state.ft_raw[:3]), math.hypot(*state.ft[:3])
        if abs(raw - data) <= FOREIGN_ZERO_N:
            return ''
        self._startup_tare_pending = False
        self.tare_valid = False
        self.tare_lost_reason = 'a zero this bridge did not take was in force at start-up'
        self.held = HELD_ZERO
        self.zero_pending = True
        return (f'the controller F/T already carries a zero this bridge did not take (|F| '
                f'{data:.2f} N against {raw:.2f} N raw: the bridge restarted after a crash, or '
                'another client tared); not taring, the probe may be in contact. Motion held '
                'and no ft/wrench until the probe is lifted free of contact, fr5/tare, then '
                'fr5/enable true')

    def on_link(self, t_ns: int, up: bool, refused: bool = False) -> str:
        """The state link: a connection began (``up``), ended, or a connect failed. Returns an
        alarm ('' if none)."""
        if up:
            self.link_up = True
            self._new_connection = True
            return ''
        self.link_up = False
        if refused:
            return self._refused('the state port')
        return ''

    def rpc_succeeded(self) -> None:
        self.rpc_ok = True

    def rpc_failed(self, t_ns: int, exc: ControllerRpcError) -> str:
        """Any failed XML-RPC call. Returns an alarm ('' if none)."""
        self.rpc_ok = not link_in_doubt(exc)     # an answer (fault, code) proves the channel
        if isinstance(exc, RpcLinkError) and exc.refused:
            return self._refused(f'XML-RPC ({exc.method})')
        return ''

    def _refused(self, what: str) -> str:
        if not (self._armed and self._streamed):
            return ''       # before a session: a controller not up yet, not a restart
        return self._restarted(f'{what} refused the connection: the controller software was '
                               'down')

    def _restarted(self, why: str) -> str:
        self.activated = False
        self.tare_valid = False
        self._startup_tare_pending = False   # its premise (in the air at start) is gone
        self.tare_lost_reason = 'the controller restarted'
        self.held = HELD_RESTART
        if self.restart_pending:
            return ''
        self.restart_pending = True
        self.restarts += 1
        return (f'controller restart detected ({why}): the F/T zero is lost. Motion held and '
                'no ft/wrench until the probe is lifted free of contact, fr5/tare, then '
                'fr5/enable true')

    # ------------------------------------------------------------------ inputs: commands
    def on_command(self, twist: Sequence[float], t_ns: int) -> bool:
        return self.watchdog.on_command(twist, t_ns)

    # ------------------------------------------------------------------ the servo period
    def tick(self, t_ns: int) -> Command:
        """One servo period: end the session on a loss or fault, activate, or servo."""
        h = self.health(t_ns)
        unfit = bool(link_problem(h, self.limits) or controller_problem(h))
        if self.activated and (unfit or not h.rpc_ok):
            # A loss or a fault ends the session: after it clears, activation runs again.
            self.activated = False
            h = h._replace(activated=False)
        elif (not self.activated and self.cfg.auto_enable and not self.held
              and self._backoff.ready(t_ns) and (self._first_activation or not unfit)):
            # The start-up tare needs a first frame (is a zero already in force?): without
            # one yet, the activation goes without it and TARE follows.
            return Command(Do.ACTIVATE,
                           tare=self._startup_tare_pending and self.last_state is not None)
        elif self.activated and self._startup_tare_pending:
            # No servo before the start-up tare (the servo never started: this comes first).
            if self.last_state is None:
                return Command(Do.NOTHING, reason='waiting_for_the_first_frame')
            return Command(Do.TARE)
        step = self.watchdog.step(t_ns, h)
        if step.transition is Transition.STOP:
            return Command(Do.STOP, reason=step.reason)
        if step.servo:
            return Command(Do.SERVO, step.increment, step.transition is Transition.START)
        return Command(Do.NOTHING, reason=step.reason)

    def activation_done(self, t_ns: int, tared: bool) -> None:
        """The activation's calls succeeded. A restart or a foreign zero detected while they
        ran (by the state thread) outranks them: the session stays inactive and their tare
        does not count (it may have been taken in contact)."""
        self.rpc_ok = True
        self._first_activation = False
        self._armed = True
        self.last_activation_error = ''
        self._backoff.reset()
        if self.held in STRONG_HOLDS:
            return
        self.activated = True
        if tared:
            self.tare_done(t_ns)

    def startup_tare_done(self, t_ns: int) -> None:
        """The start-up tare (TARE) succeeded; as in :meth:`activation_done`, not if a restart
        or a foreign zero was detected meanwhile."""
        if self.held not in STRONG_HOLDS:
            self.tare_done(t_ns)

    def activation_failed(self, t_ns: int, exc: ControllerRpcError) -> tuple[str, bool, str]:
        """Returns (the error text, whether it is new: log it, an alarm or '')."""
        alarm = self.rpc_failed(t_ns, exc)
        text = f'activation failed at {exc}; retrying in {self._backoff.delay_ns * 1e-9:.1f} s'
        new = f'{exc}' != self.last_activation_error
        self.last_activation_error = f'{exc}'
        self._backoff.failed(t_ns)
        return text, new, alarm

    def startup_tare_failed(self, t_ns: int, exc: ControllerRpcError) -> tuple[str, bool, str]:
        """The start-up tare (TARE) failed: the session ends and the activation, with the tare,
        runs again after the back-off. Returns as :meth:`activation_failed`."""
        self.activated = False
        return self.activation_failed(t_ns, exc)

    def servo_failed(self, t_ns: int, exc: ControllerRpcError) -> str:
        """ServoMoveStart or ServoCart failed: servo off, session over, retry with back-off."""
        alarm = self.rpc_failed(t_ns, exc)
        self.watchdog.force_stop(t_ns, f'rpc: {exc}')
        self.activated = False
        self._backoff.failed(t_ns)
        return alarm

    # ------------------------------------------------------------------ operator requests
    def _hold(self, reason: str) -> None:
        if self.held not in STRONG_HOLDS:  # these ask more of the operator
            self.held = reason

    def request_enable(self, t_ns: int) -> Decision:
        """``fr5/enable true``: the operator's consent to move. Refused while the F/T zero is
        lost (a restart, a failed tare): that needs ``fr5/tare`` first, in the air."""
        if not self.tare_valid and not self._startup_tare_pending:
            return Decision(False, f'F/T zero lost ({self.tare_lost_reason}): lift the probe '
                                   'free of contact, call fr5/tare, then fr5/enable true')
        self.held = ''
        self.restart_pending = self.zero_pending = False
        self._first_activation = False
        self._backoff.reset()
        was = self.watchdog.force_stop(t_ns, 'reactivating')
        return Decision(True, stop_first=was, activate=True,
                        tare=self._startup_tare_pending and self.last_state is not None)

    def request_disable(self, t_ns: int) -> bool:
        """``fr5/enable false``: hold; True if servo was active (the node stops it)."""
        self._hold(HELD_DISABLED)
        self.activated = False
        return self.watchdog.force_stop(t_ns, self.held)

    def request_stop(self, t_ns: int) -> bool:
        """``fr5/stop``: hold; True if servo was active."""
        self._hold(HELD_STOPPED)
        return self.watchdog.force_stop(t_ns, self.held)

    def request_tare(self, t_ns: int) -> Decision:
        """``fr5/tare``: refused while servoing. While it runs, no ft/wrench is published (the
        zero is removed before the new one is taken)."""
        if self.watchdog.active:
            return Decision(False, 'refused while servoing: stop (fr5/stop) and lift the probe '
                                   'first')
        self.tare_valid = False
        return Decision(True)

    def tare_done(self, t_ns: int) -> None:
        """A tare completed at ``t_ns``; frames already on the wire were sampled before it."""
        self.tare_valid = True
        self.tare_lost_reason = ''
        self._startup_tare_pending = False
        self._wrench_from_ns = t_ns + 2 * self._period_ns
        g, st = self.gravity, self.last_state
        if g is None:
            return
        if st is not None and self.state_age_s(t_ns) * 1e9 <= 2 * self._period_ns:
            g.set_tare(tool_rotation(st.tcp_pose))     # the pose the zero was taken in
            self._capture_tare_pose = False
        else:
            g.clear_tare()
            self._capture_tare_pose = True             # the first frame sampled after it

    def tare_failed(self, t_ns: int, exc: ControllerRpcError) -> str:
        """A tare failed part-way: the zero is unknown until a tare succeeds."""
        self.tare_valid = False
        self.tare_lost_reason = f'the tare failed: {exc}'
        return self.rpc_failed(t_ns, exc)
