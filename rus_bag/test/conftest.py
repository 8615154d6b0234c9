"""Shared samples for the rus_bag tests: one message of every type the stack records."""

from __future__ import annotations

import math

import pytest
from geometry_msgs.msg import PoseStamped, TwistStamped, WrenchStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Image, Imu, JointState
from std_msgs.msg import String

from rus_interfaces.msg import (
    DimcState,
    ForceState,
    ImageFeatures,
    RobotStatus,
    SafetyState,
    SimTruth,
    SyringeCommand,
)


def sample_messages() -> list[tuple[str, object]]:
    """(topic, message) pairs with non-default field values."""
    imu = Imu()
    imu.header.frame_id = 'probe'
    imu.header.stamp.sec, imu.header.stamp.nanosec = 12, 345
    imu.orientation.w = 0.5
    imu.linear_acceleration.z = 9.81
    imu.angular_velocity_covariance[4] = 0.25
    image = Image(height=4, width=3, encoding='mono8', step=3, data=bytes(range(12)))
    image.header.frame_id = 'probe'
    mask = Image(height=2, width=2, encoding='mono8', step=2, data=bytes([0, 255, 255, 0]))
    wrench = WrenchStamped()
    wrench.header.frame_id = 'probe'
    wrench.wrench.force.z = 3.25
    twist = TwistStamped()
    twist.twist.angular.y = 0.02
    pose = PoseStamped()
    pose.pose.position.x = 0.4
    # No empty float64 sequence here: rclpy then appends 8 stray bytes that rosbags' strict CDR
    # size check refuses (its own bytes, not the bag's; mcap_ros2 and rclpy read them).
    joints = JointState(name=['j1', 'j2'], position=[0.1, -0.2], velocity=[0.0, 0.5],
                        effort=[1.5, -1.0])
    safety = SafetyState(level=SafetyState.WARN, reason='force_warn', force_norm_n=4.6,
                         warn_force_n=4.5, retreat_force_n=5.0, wrench_fresh=True,
                         retreat_count=3)
    nan_safety = SafetyState(level=SafetyState.FAULT, reason='waiting_for_wrench',
                             force_norm_n=math.nan)
    features = ImageFeatures()
    features.valid = True
    clock = Clock()
    clock.clock.sec = 7
    return [
        ('sonologger/imu', imu), ('us/image_raw', image), ('us/mask', mask),
        ('/ft/wrench', wrench), ('safety/cmd_twist', twist), ('fr5/tcp_pose', pose),
        ('fr5/joint_states', joints), ('safety/state', safety), ('safety/state', nan_safety),
        ('us/features', features), ('force/state', ForceState(force_target_n=3.0)),
        ('dimc/state', DimcState()), ('fr5/status', RobotStatus()), ('sim/truth', SimTruth()),
        ('sim/syringe_cmd', SyringeCommand()), ('chatter', String(data='hello bag')),
        ('/clock', clock),
    ]


@pytest.fixture
def samples() -> list[tuple[str, object]]:
    return sample_messages()
