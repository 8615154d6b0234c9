"""force_console: a readable live trace of the force stack, and the main job's success check.

Prints one line every ``print_period_s``: admittance set point and measured |F|, commanded v_z,
the supervisor's level and reason, the robot link, and (in simulation) the true contact force and
indentation from ``sim/truth``. With ``exit_when_held`` it exits 0 once the 1 s mean of |F| has
stayed within the admittance dead band of F* for ``hold_s`` seconds, and 1 after ``timeout_s``.
"""

from __future__ import annotations

import collections
import math
from dataclasses import dataclass

from rclpy.node import Node

from rus_common import qos
from rus_common.node_main import main_for
from rus_common.params import declare
from rus_common.schema import param, validate
from rus_interfaces.msg import ForceState, RobotStatus, SafetyState, SimTruth

LEVELS = {SafetyState.OK: 'OK', SafetyState.WARN: 'WARN', SafetyState.RETREAT: 'RETREAT',
          SafetyState.FAULT: 'FAULT'}


@dataclass(frozen=True)
class ConsoleParams:
    print_period_s: float = param(0.5, 'Trace line period', unit='s', minimum=0.05,
                                  maximum=10.0, read_only=True)
    exit_when_held: bool = param(True, 'Exit 0 once F* is held for hold_s, 1 at timeout_s',
                                 read_only=True)
    hold_s: float = param(10.0, 'How long the 1 s mean |F| must stay in the dead band',
                          unit='s', minimum=1.0, maximum=600.0, read_only=True)
    timeout_s: float = param(180.0, 'Give up (exit 1) after this long', unit='s',
                             minimum=1.0, maximum=3600.0, read_only=True)
    dead_band_n: float = param(0.05, 'Band around F* that counts as held', unit='N',
                               minimum=0.001, maximum=1.0, read_only=True)

    def __post_init__(self) -> None:
        validate(self)


class ForceConsole(Node):

    def __init__(self, **kwargs) -> None:
        super().__init__('force_console', **kwargs)
        self.params = declare(self, ConsoleParams)
        self.force: ForceState | None = None
        self.safety: SafetyState | None = None
        self.robot: RobotStatus | None = None
        self.truth: SimTruth | None = None
        self._window: collections.deque[tuple[float, float, float]] = collections.deque()
        self._held_since: float | None = None
        self._t0 = self._now()
        self.exit_code: int | None = None
        self.create_subscription(ForceState, 'force/state', self._on_force, qos.state_stream())
        self.create_subscription(SafetyState, 'safety/state', self._on_safety,
                                 qos.latched_state())
        self.create_subscription(RobotStatus, 'fr5/status', self._on_robot, qos.state_stream())
        self.create_subscription(SimTruth, 'sim/truth', self._on_truth, qos.state_stream())
        self.create_timer(self.params.print_period_s, self._print)

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_force(self, msg: ForceState) -> None:
        self.force = msg
        t = self._now()
        self._window.append((t, msg.force_norm_n, msg.force_target_n))
        while self._window and self._window[0][0] < t - 1.0:
            self._window.popleft()

    def _on_safety(self, msg: SafetyState) -> None:
        self.safety = msg

    def _on_robot(self, msg: RobotStatus) -> None:
        self.robot = msg

    def _on_truth(self, msg: SimTruth) -> None:
        self.truth = msg

    def held_error_n(self) -> float:
        """Mean of |F| - F* over the last second (NaN without data)."""
        if len(self._window) < 10:
            return math.nan
        return sum(f - target for _, f, target in self._window) / len(self._window)

    def _print(self) -> None:
        t = self._now() - self._t0
        parts = [f't={t:6.1f}s']
        if self.force is not None:
            f = self.force
            parts.append(f'F*={f.force_target_n:4.2f} |F|={f.force_norm_n:5.2f}N '
                         f'err={f.error_n:+5.2f} vz={f.cmd_vz_m_s * 1e3:+5.2f}mm/s'
                         f'{"" if f.enabled else " (loop off)"}')
        else:
            parts.append('no force/state')
        if self.safety is not None:
            s = self.safety
            parts.append(f'safety={LEVELS.get(s.level, s.level)}'
                         f'{"(" + s.reason + ")" if s.reason else ""}')
        if self.robot is not None:
            r = self.robot
            parts.append(f'robot={"up" if r.connected else "DOWN"}'
                         f'{" servo" if r.servo_active else " idle"}'
                         f'{" ESTOP" if r.estop else ""}'
                         f'{f" fault {r.main_code}/{r.sub_code}" if r.main_code else ""}'
                         f' link={r.link_age_s * 1e3:.0f}ms')
        if self.truth is not None:
            parts.append(f'truth: contact={self.truth.contact_force_n:5.2f}N '
                         f'indent={self.truth.indentation_m * 1e3:5.2f}mm')
        self.get_logger().info('  '.join(parts))
        self._check_done(t)

    def _check_done(self, t: float) -> None:
        p = self.params
        if not p.exit_when_held or self.exit_code is not None:
            return
        err = self.held_error_n()
        now = self._now()
        if math.isfinite(err) and abs(err) <= p.dead_band_n:
            self._held_since = self._held_since or now
            if now - self._held_since >= p.hold_s:
                self.get_logger().info(f'held F* for {p.hold_s:g} s (1 s mean error '
                                       f'{err:+.3f} N): done')
                self.exit_code = 0
        else:
            self._held_since = None
        if self.exit_code is None and t > p.timeout_s:
            self.get_logger().error(f'F* not held for {p.hold_s:g} s within {p.timeout_s:g} s')
            self.exit_code = 1
        if self.exit_code is not None:
            raise SystemExit(self.exit_code)


main = main_for('force_console', ForceConsole)
