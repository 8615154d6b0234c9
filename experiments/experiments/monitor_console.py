"""monitor_console: the main job's live line, its hydro-distension, and its verdict.

Prints one line every ``print_period_s``: DIMC's mode (and axis, pass), the mask area and dx,
whether the task-relevant view is held, |F|, the supervisor's level, and in simulation the
syringe volume.

The experimenter's part (paper Sec. IV-D): once the view has been held for ``settle_s``, it fills
the phantom's lumen through ``sim/syringe_cmd`` (``fill_ml`` over ``fill_s``), holds it
``plateau_s``, withdraws the same volume over ``fill_s``, and ends the run ``after_s`` later. So
the contact and the lumen change while DIMC holds, whenever Find took. ``fill_ml: 0`` (a real
phantom, or no syringe) ends the run ``duration_s`` after the first features instead. Without a
view by ``find_timeout_s`` the run ends too.

At the end it prints the summary (time to the first task-relevant view, fraction of time held,
force mean/SD/peak in contact, supervisor events; the force is the supervisor's |F| from
``safety/state``, at its 10 Hz heartbeat and at every change of level, so a retreat's force is
in it: a 125 Hz subscription costs a loaded 2-core machine more than it tells), writes it as
JSON to ``summary_path`` if set, and exits 0 only if the view was found and then held for
``min_held_fraction`` of the remaining time (experiments/monitoring.py).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

from rclpy.node import Node
from rclpy.time import Time

from experiments.monitoring import LEVEL_NAMES, START_AT, Monitor, verdict
from rus_common import qos
from rus_common.node_main import main_for
from rus_common.params import declare
from rus_common.schema import param, validate
from rus_interfaces.msg import (
    DimcState,
    ImageFeatures,
    SafetyState,
    SimTruth,
    SyringeCommand,
)

MODES = {DimcState.IDLE: 'IDLE', DimcState.FIND: 'FIND', DimcState.HOLD: 'HOLD',
         DimcState.HOME: 'HOME', DimcState.RETURN: 'RETURN'}


@dataclass(frozen=True)
class MonitorParams:
    print_period_s: float = param(1.0, 'Trace line period', unit='s', minimum=0.05,
                                  maximum=10.0, read_only=True)
    duration_s: float = param(120.0, 'Length of a run without a syringe (fill_ml 0), from the '
                              'first features', unit='s', minimum=5.0, maximum=3600.0,
                              read_only=True)
    find_timeout_s: float = param(150.0, 'The run ends if no view is held by then', unit='s',
                                  minimum=5.0, maximum=3600.0, read_only=True)
    fill_ml: float = param(80.0, 'Syringe fill once the view is held, then withdrawn (0: none)',
                           unit='mL', minimum=0.0, maximum=200.0, read_only=True)
    fill_s: float = param(15.0, 'Duration of the fill and of the withdrawal', unit='s',
                          minimum=0.5, maximum=120.0, read_only=True)
    settle_s: float = param(5.0, 'The view is held this long before the fill', unit='s',
                            minimum=0.0, maximum=120.0, read_only=True)
    plateau_s: float = param(5.0, 'Time at the full volume before the withdrawal', unit='s',
                             minimum=0.0, maximum=120.0, read_only=True)
    after_s: float = param(10.0, 'Time after the withdrawal before the run ends', unit='s',
                           minimum=0.0, maximum=120.0, read_only=True)
    startup_timeout_s: float = param(120.0, 'Give up if no features arrive by then', unit='s',
                                     minimum=5.0, maximum=600.0, read_only=True)
    min_held_fraction: float = param(0.8, 'Pass: held this fraction of the time after the '
                                     'first task-relevant view', minimum=0.0, maximum=1.0,
                                     read_only=True)
    summary_path: str = param('', 'Write the summary here as JSON ("" = do not)', read_only=True)
    start_at: str = param('features', "The run's start: 'features' (the first frame) or "
                          "'contact' (the first |F| >= 1 N, the blind test's episodes)",
                          choices=START_AT, read_only=True)

    def __post_init__(self) -> None:
        validate(self)


class MonitorConsole(Node):

    def __init__(self, **kwargs) -> None:
        super().__init__('monitor_console', **kwargs)
        self.params = declare(self, MonitorParams)
        self.monitor = Monitor(start_at=self.params.start_at)
        self.dimc: DimcState | None = None
        self.features: ImageFeatures | None = None
        self.safety: SafetyState | None = None
        self.truth: SimTruth | None = None
        self.held = False
        self._t0 = self._now()
        self._held_since_ns: int | None = None
        self._phase = 'find'                 # find, settle, fill, withdraw, after
        self._phase_ns = 0
        self._syringe = self.create_publisher(SyringeCommand, 'sim/syringe_cmd',
                                              qos.state_stream())
        self.create_subscription(DimcState, 'dimc/state', self._on_dimc, qos.state_stream())
        self.create_subscription(ImageFeatures, 'us/features', self._on_features, qos.sensor())
        self.create_subscription(SafetyState, 'safety/state', self._on_safety,
                                 qos.latched_state())
        self.create_subscription(SimTruth, 'sim/truth', self._on_truth, qos.state_stream())
        self.create_timer(self.params.print_period_s, self._print)

    def _now(self) -> int:
        return self.get_clock().now().nanoseconds

    def _on_dimc(self, msg: DimcState) -> None:
        self.dimc = msg
        self.monitor.on_dimc(Time.from_msg(msg.header.stamp).nanoseconds, msg.mode)

    def _on_features(self, msg: ImageFeatures) -> None:
        self.features = msg
        self.held = self.monitor.on_features(Time.from_msg(msg.header.stamp).nanoseconds,
                                             msg.area, msg.dx, msg.largest_component_fraction,
                                             msg.valid)

    def _on_safety(self, msg: SafetyState) -> None:
        self.safety = msg
        now = self._now()
        self.monitor.on_safety(now, msg.level, msg.reason)
        self.monitor.on_force(now, msg.force_norm_n)

    def _on_truth(self, msg: SimTruth) -> None:
        self.truth = msg

    def _print(self) -> None:
        m, now = self.monitor, self._now()
        t = (now - (m.start_ns if m.start_ns is not None else self._t0)) * 1e-9
        parts = [f't={t:6.1f}s']
        if self.dimc is not None:
            d = self.dimc
            mode = MODES.get(d.mode, str(d.mode))
            extra = f' {d.axis} pass {d.find_pass}' if d.mode == DimcState.FIND else ''
            parts.append(f'{mode:6s}{extra}')
        else:
            parts.append('no dimc/state')
        if self.features is not None:
            f = self.features
            parts.append(f'area={f.area:.3f} dx={f.dx:+.3f}'
                         f'{"" if f.valid else " (" + f.gate_reason + ")"}')
        parts.append('VIEW HELD' if self.held else 'no view')
        if self.safety is not None and math.isfinite(self.safety.force_norm_n):
            parts.append(f'|F|={self.safety.force_norm_n:4.2f}N')
        if self.safety is not None:
            s = self.safety
            parts.append(f'safety={LEVEL_NAMES.get(s.level, s.level)}'
                         f'{"(" + s.reason + ")" if s.reason else ""}')
        if self.truth is not None:
            parts.append(f'syringe={self.truth.syringe_volume_ml:5.1f}mL')
        self.get_logger().info('  '.join(parts))
        if m.start_ns is None:
            if (now - self._t0) * 1e-9 > self.params.startup_timeout_s:
                self.get_logger().error('no us/features: the stack did not come up'
                                        if not m.feature_ns else 'no contact was made')
                raise SystemExit(1)
            return
        self._experiment(now, t)

    def _experiment(self, now: int, t: float) -> None:
        """The run's schedule: find, hold ``settle_s``, fill, plateau, withdraw, ``after_s``."""
        p = self.params
        if p.fill_ml <= 0.0:
            if t >= p.duration_s:
                self._finish(now)
            return
        since = (now - self._phase_ns) * 1e-9
        if self._phase == 'find':
            if self.held:
                self._phase, self._phase_ns = 'settle', now
            elif t >= p.find_timeout_s:
                self._finish(now)
        elif self._phase == 'settle' and since >= p.settle_s:
            self._send(p.fill_ml)
            self._phase, self._phase_ns = 'fill', now
        elif self._phase == 'fill' and since >= p.fill_s + p.plateau_s:
            self._send(-p.fill_ml)
            self._phase, self._phase_ns = 'withdraw', now
        elif self._phase == 'withdraw' and since >= p.fill_s + p.after_s:
            self._finish(now)

    def _send(self, volume_ml: float) -> None:
        msg = SyringeCommand(volume_ml=volume_ml, duration_s=self.params.fill_s)
        msg.header.stamp = self.get_clock().now().to_msg()
        self._syringe.publish(msg)
        self.get_logger().info(f'syringe: {volume_ml:+.0f} mL over {self.params.fill_s:g} s')

    def _finish(self, now: int) -> None:
        summary = self.monitor.summary(now)
        ok, why = verdict(summary, self.params.min_held_fraction)
        summary['passed'] = ok
        summary['verdict'] = why
        for k, v in summary.items():
            self.get_logger().info(f'summary: {k} = {v}')
        if self.params.summary_path:
            path = Path(self.params.summary_path)
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps(summary, indent=1), encoding='utf-8')
        (self.get_logger().info if ok else self.get_logger().error)(
            f'{"PASS" if ok else "FAIL"}: {why}')
        raise SystemExit(0 if ok else 1)


main = main_for('monitor_console', MonitorConsole)
