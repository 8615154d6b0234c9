"""The one way the graph builds its stamped geometry messages from plain values.

The nodes publish these and the lockstep runner (experiments.lockstep) writes the same messages
into its bags, so a bag of either has the same topics, types and field conventions. Stamps are
``builtin_interfaces/Time``; :func:`stamp` makes one from int ns.
"""

from __future__ import annotations

from collections.abc import Sequence

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped, TwistStamped, WrenchStamped

NS = 1_000_000_000


def stamp(t_ns: int) -> Time:
    """int ns (>= 0) as a ``builtin_interfaces/Time``."""
    sec, nanosec = divmod(int(t_ns), NS)
    return Time(sec=sec, nanosec=nanosec)


def twist_stamped(twist: Sequence[float], stamp_msg: Time, frame_id: str) -> TwistStamped:
    """(vx, vy, vz, wx, wy, wz) [m/s, rad/s] as a TwistStamped."""
    msg = TwistStamped()
    msg.header.stamp = stamp_msg
    msg.header.frame_id = frame_id
    v, w = msg.twist.linear, msg.twist.angular
    v.x, v.y, v.z, w.x, w.y, w.z = (float(c) for c in twist)
    return msg


def wrench_stamped(wrench: Sequence[float], stamp_msg: Time, frame_id: str) -> WrenchStamped:
    """(fx, fy, fz, tx, ty, tz) [N, N m] as a WrenchStamped."""
    msg = WrenchStamped()
    msg.header.stamp = stamp_msg
    msg.header.frame_id = frame_id
    f, t = msg.wrench.force, msg.wrench.torque
    f.x, f.y, f.z, t.x, t.y, t.z = (float(c) for c in wrench)
    return msg


def pose_stamped(position: Sequence[float], quaternion_xyzw: Sequence[float], stamp_msg: Time,
                 frame_id: str) -> PoseStamped:
    """A position [m] and an (x, y, z, w) quaternion as a PoseStamped."""
    msg = PoseStamped()
    msg.header.stamp = stamp_msg
    msg.header.frame_id = frame_id
    p, o = msg.pose.position, msg.pose.orientation
    p.x, p.y, p.z = (float(c) for c in position)
    o.x, o.y, o.z, o.w = (float(c) for c in quaternion_xyzw)
    return msg
