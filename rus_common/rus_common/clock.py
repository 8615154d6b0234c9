"""The clock a node judges time by: steady, unless the graph runs on ``/clock``.

A node that times out its inputs and ticks on a timer must not follow the host's wall clock:
ROS time without ``use_sim_time`` is the system clock, which NTP or an operator can step. A
step back stops a ROS-time timer for the step's length (its next call lies in the future) and
makes every receipt look fresh until the clock catches up (now - last < 0); a step forward
fires every timeout at once. The steady clock does neither. Under ``use_sim_time`` (a replay's
``/clock``, the lockstep bag played through live nodes) the ROS clock is the time the inputs
live on, and steady time knows nothing of it. Message stamps stay on the ROS clock either way.
"""

from __future__ import annotations

from rclpy.clock import Clock, ClockType
from rclpy.node import Node


def judging_clock(node: Node) -> Clock:
    """The node's ROS clock under ``use_sim_time``, else a steady clock."""
    if node.get_parameter('use_sim_time').value:
        return node.get_clock()
    return Clock(clock_type=ClockType.STEADY_TIME)
