"""``dimc_self_probe``: the 60 s robot self-probe on the live graph (dimc_controller/self_probe.py).

Run it instead of ``dimc_controller`` (it publishes ``dimc/cmd_twist`` in DIMC's place, through
the safety supervisor like every command), with the probe in contact and the target in view:

    scripts/run_nodes --stack sim_self_probe --until dimc_self_probe --echo dimc_self_probe

It waits until the mask area reaches 0.010, runs its 20 slots, fits the gains, writes
``output`` (default ``config/self_probe.yaml``) and exits 0; with no usable result it exits 1
and writes nothing.
"""

from __future__ import annotations

import datetime
from dataclasses import dataclass
from pathlib import Path

from geometry_msgs.msg import PoseStamped, TwistStamped
from rclpy.node import Node
from rclpy.time import Time

from dimc_controller.node import pose_of
from dimc_controller.self_probe import SelfProbe, SelfProbeConfig, SelfProbeError, render_result
from rus_common import qos
from rus_common.node_main import main_for
from rus_common.params import declare
from rus_common.schema import param, validate
from rus_interfaces.msg import ImageFeatures


@dataclass(frozen=True)
class SelfProbeParams:
    output: str = param('config/self_probe.yaml', 'Where the result is written', read_only=True)
    start_area: float = param(0.010, 'The run starts once the mask area reaches this',
                              minimum=0.0, maximum=1.0, read_only=True)
    rate_deg_s: float = param(3.0, 'Rotation rate of a slot', unit='deg/s', minimum=0.1,
                              maximum=5.0, read_only=True)
    rate_mm_s: float = param(5.0, 'Translation rate of a slot', unit='mm/s', minimum=0.1,
                             maximum=10.0, read_only=True)
    start_timeout_s: float = param(60.0, 'Give up if the target is not in view by then',
                                   unit='s', minimum=1.0, maximum=600.0, read_only=True)
    probe_frame: str = param('probe', 'Frame of dimc/cmd_twist', read_only=True)

    def __post_init__(self) -> None:
        validate(self)


class SelfProbeNode(Node):

    def __init__(self, **kwargs) -> None:
        super().__init__('dimc_self_probe', **kwargs)
        self.params = p = declare(self, SelfProbeParams)
        self.config = SelfProbeConfig(start_area=p.start_area, rate_deg_s=p.rate_deg_s,
                                      rate_mm_s=p.rate_mm_s, start_timeout_s=p.start_timeout_s)
        self.core = SelfProbe(self.config)
        self._cmd_pub = self.create_publisher(TwistStamped, 'dimc/cmd_twist',
                                              qos.command(qos.DIMC_CMD_PERIOD_S))
        self.create_subscription(ImageFeatures, 'us/features', self._on_features, qos.sensor())
        self.create_subscription(PoseStamped, 'fr5/tcp_pose', self._on_pose, qos.sensor())
        self.create_timer(0.1, self._tick)
        self.get_logger().info(f'self-probe: {len(self.config.slots())} slots, '
                               f'{self.config.duration_s:g} s, once the area reaches '
                               f'{p.start_area:g}')

    def _on_features(self, msg: ImageFeatures) -> None:
        self.core.on_frame(Time.from_msg(msg.header.stamp).nanoseconds, msg.area, msg.dx,
                           msg.valid)

    def _on_pose(self, msg: PoseStamped) -> None:
        try:
            pose = pose_of(msg)
        except ValueError:
            return                    # a bad pose: the next one (8 ms later) serves
        self.core.on_pose(pose, Time.from_msg(msg.header.stamp).nanoseconds)

    def _tick(self) -> None:
        now = self.get_clock().now()
        started = self.core.start_ns is not None
        try:
            twist = self.core.step(now.nanoseconds)
        except SelfProbeError as exc:
            self.get_logger().error(str(exc))
            raise SystemExit(1) from exc
        if not started and self.core.start_ns is not None:
            self.get_logger().info('target in view: self-probe started')
        cmd = TwistStamped()
        cmd.header.stamp = now.to_msg()
        cmd.header.frame_id = self.params.probe_frame
        cmd.twist.linear.x, cmd.twist.linear.y = twist[0], twist[1]
        cmd.twist.angular.x, cmd.twist.angular.y, cmd.twist.angular.z = twist[3:]
        self._cmd_pub.publish(cmd)
        if self.core.done:
            self._finish()

    def _finish(self) -> None:
        try:
            result = self.core.result()
        except SelfProbeError as exc:
            self.get_logger().error(f'no usable result: {exc}')
            raise SystemExit(1) from exc
        meta = {'date': datetime.datetime.now(datetime.UTC).isoformat(timespec='seconds'),
                'frames': len(self.core.samples), 'graph': 'live'}
        out = Path(self.params.output)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(render_result(result, self.config, meta), encoding='utf-8')
        for axis, f in result.fits.items():
            self.get_logger().info(f'{axis}: dx gain {f.dx_gain:+.5f}/{f.unit} (R2 {f.dx_r2:.2f}, '
                                   f'sign {f.dx_sign_agreement:.2f}), area gain '
                                   f'{f.area_gain:+.5f}/{f.unit}, {f.slots_used} slots')
        self.get_logger().info(f'centring {result.centring_axis} ({result.dx_gain:+.5f}), '
                               f'search {",".join(result.search_axes)}; wrote {out}')
        raise SystemExit(0)


main = main_for('dimc_self_probe', SelfProbeNode)
