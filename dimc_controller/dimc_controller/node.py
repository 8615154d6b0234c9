"""ROS 2 node of DIMC: declares parameters, converts messages, calls the core at a fixed rate.

Subscribes ``us/features`` (ImageFeatures, stamped with the source frame's time),
``fr5/tcp_pose`` (PoseStamped, base frame) and ``force/state``; publishes ``dimc/cmd_twist``
(TwistStamped, probe frame, ``linear.z`` always 0) and ``dimc/state`` at ``rate_hz`` (10 Hz),
whatever the image rate, as the supervisor's deadline contract expects (``qos.command(0.2)``):
a tick follows a new frame at once unless the last one was less than 0.8 periods ago, and while
frames are late or absent a timer ticks every 1.1 periods.
Poses and frames are matched by their header stamps, so their hosts' clocks must agree (one
host clock, as in the simulator and on a single-PC rig). The node ticks and judges its inputs'
ages on the steady clock (``rus_common.clock.InputClock``: ROS time under ``use_sim_time``),
each stamp put on it as the input arrives: a step of this process's wall clock neither stops
the ticks nor makes an old input look fresh (a step forward makes inputs look old: DIMC holds
still until the clocks agree again).
"""

from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import PoseStamped, TwistStamped
from rclpy.node import Node
from rclpy.time import Time

from dimc_controller.axes import Pose, matrix_to_quaternion, quaternion_to_matrix
from dimc_controller.controller import Dimc, Frame, Output
from dimc_controller.params import DimcParams
from rus_common import qos
from rus_common.clock import InputClock
from rus_common.messages import twist_stamped
from rus_common.node_main import main_for
from rus_common.params import declare
from rus_interfaces.msg import DimcState, ForceState, ImageFeatures

FALLBACK_PERIODS = 1.1


def _ns(stamp) -> int:
    return Time.from_msg(stamp).nanoseconds


class DimcNode(Node):

    def __init__(self, **kwargs) -> None:
        super().__init__('dimc_controller', **kwargs)
        self.params = p = declare(self, DimcParams)
        self.core = Dimc(p)
        self.dropped = 0
        self._last_mode = None
        self._cmd_pub = self.create_publisher(TwistStamped, 'dimc/cmd_twist',
                                              qos.command(qos.DIMC_CMD_PERIOD_S))
        self._state_pub = self.create_publisher(DimcState, 'dimc/state', qos.state_stream())
        self.create_subscription(ImageFeatures, 'us/features', self._on_features, qos.sensor())
        self.create_subscription(PoseStamped, 'fr5/tcp_pose', self._on_pose, qos.sensor())
        self.create_subscription(ForceState, 'force/state', self._on_force, qos.state_stream())
        # A tick follows each new frame (the command is as fresh as the image), but not within
        # 0.8 periods of the last. A timer restarted by every tick fires 1.1 periods after the
        # last one, so it ticks only while frames are late or absent (at 0.9 x rate_hz; its
        # 110 ms stay inside the 0.2 s deadline the publisher offers) and never takes the tick
        # of a frame that arrives a little late.
        self._period_ns = int(1e9 / p.rate_hz)
        self._input_clock = InputClock.of(self)
        self._last_tick_ns = 0
        self._timer = self.create_timer(FALLBACK_PERIODS / p.rate_hz, self._tick,
                                        clock=self._input_clock.judging)
        self.get_logger().info(
            f'DIMC: centring {p.centring_axis} (dx gain {p.dx_gain:+.5g}, dead band '
            f'{p.dead_band:g}), Find sweeps {p.search_axes}; {p.rate_hz:g} Hz. Sources: '
            f'{p.demonstration_source or "defaults"}; {p.self_probe_source or "defaults"}')

    def _drop(self, what: str) -> None:
        self.dropped += 1
        self.get_logger().warn(f'{what}: dropped; {self.dropped} dropped',
                               throttle_duration_sec=1.0)

    def _on_features(self, msg: ImageFeatures) -> None:
        vals = (msg.area, msg.dx, msg.largest_component_fraction)
        if msg.valid and not all(math.isfinite(v) for v in vals):
            self._drop('us/features: valid but non-finite')
            return
        t_ns = self._input_clock.arrived_ns(_ns(msg.header.stamp))
        self.core.on_frame(Frame(t_ns, msg.area, msg.dx, msg.largest_component_fraction,
                                 msg.valid, msg.gate_reason))
        if self._input_clock.now_ns() - self._last_tick_ns >= 0.8 * self._period_ns:
            self._tick()

    def _on_pose(self, msg: PoseStamped) -> None:
        try:
            pose = pose_of(msg)
        except ValueError as exc:
            self._drop(f'fr5/tcp_pose: {exc}')
            return
        self.core.on_pose(pose, self._input_clock.arrived_ns(_ns(msg.header.stamp)))

    def _on_force(self, msg: ForceState) -> None:
        self.core.on_force(msg.force_norm_n, self._input_clock.arrived_ns(_ns(msg.header.stamp)))

    def _tick(self) -> None:
        self._last_tick_ns = now_ns = self._input_clock.now_ns()
        self._timer.reset()
        out = self.core.step(now_ns)
        stamp = self.get_clock().now().to_msg()
        self._cmd_pub.publish(cmd_message(out, stamp, self.params.probe_frame))
        self._state_pub.publish(state_message(out, stamp, self.params.probe_frame))
        s = out.status
        if s.mode != self._last_mode:
            self._last_mode = s.mode
            self.get_logger().info(f'{s.mode.name}: {s.reason}')


def pose_of(msg: PoseStamped) -> Pose:
    """The core's Pose of an ``fr5/tcp_pose`` message; ValueError when it is not finite."""
    q, pos = msg.pose.orientation, msg.pose.position
    R = quaternion_to_matrix(q.x, q.y, q.z, q.w)
    p = np.array([pos.x, pos.y, pos.z])
    if not np.all(np.isfinite(p)):
        raise ValueError('non-finite position')
    return Pose(p, R)


def cmd_message(out: Output, stamp, frame_id: str) -> TwistStamped:
    """``dimc/cmd_twist``: the core's twist, linear z always 0 (the force loop's axis)."""
    v = out.twist
    return twist_stamped((v[0], v[1], 0.0, v[3], v[4], v[5]), stamp, frame_id)


def state_message(out: Output, stamp, frame_id: str) -> DimcState:
    s = out.status
    msg = DimcState(mode=int(s.mode), find_pass=s.find_pass, axis=s.axis,
                    search_range=float(s.search_range),
                    area=float(s.area) if math.isfinite(s.area) else 0.0,
                    dx=float(s.dx) if math.isfinite(s.dx) else 0.0,
                    best_area=float(s.best_area), best_coords=[float(v) for v in s.best_coords],
                    coords=[float(v) for v in s.coords],
                    total_rotation_deg=float(s.total_rotation_deg),
                    cumulative_correction=float(s.cumulative_correction),
                    task_view=bool(s.task_view), commanding=any(v != 0.0 for v in out.twist),
                    reason=s.reason, hold_reason=s.hold_reason)
    if s.best_pose is not None:
        msg.best_position_m = [float(v) for v in s.best_pose.p]
        msg.best_orientation = list(matrix_to_quaternion(s.best_pose.R))
    else:
        msg.best_orientation = [0.0, 0.0, 0.0, 1.0]
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    return msg


main = main_for('dimc_controller', DimcNode)
