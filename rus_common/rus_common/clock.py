"""The clock a node judges time by: steady, unless the graph runs on ``/clock``.

A node that times out its inputs and ticks on a timer must not follow the host's wall clock:
ROS time without ``use_sim_time`` is the system clock, which NTP or an operator can step. A
step back stops a ROS-time timer for the step's length (its next call lies in the future) and
makes every receipt look fresh until the clock catches up (now - last < 0); a step forward
fires every timeout at once. The steady clock does neither. Under ``use_sim_time`` (a replay's
``/clock``, the lockstep bag played through live nodes) the ROS clock is the time the inputs
live on, and steady time knows nothing of it. Message stamps stay on the ROS clock either way.

A node that also compares its inputs' stamps with its own time (DIMC: the image's age, the pose
at the image's time) puts each stamp on its judging clock as it arrives (``InputClock``): the
arrival there, less the age the stamp had on this process's ROS clock at that moment, never
negative. With the clocks agreeing this is the stamp plus a constant, so stamps keep their
spacing and ages; a stamp ahead of this process's clock (its clock stepped back, or another
host's runs ahead) counts as just made; a stamp behind it by a step forward looks that much
older. Whatever either clock does, an input stops looking fresh once nothing new arrives.
"""

from __future__ import annotations

from typing import Protocol

from rclpy.clock import Clock, ClockType
from rclpy.node import Node


def judging_clock(node: Node) -> Clock:
    """The node's ROS clock under ``use_sim_time``, else a steady clock."""
    if node.get_parameter('use_sim_time').value:
        return node.get_clock()
    return Clock(clock_type=ClockType.STEADY_TIME)


class _Clock(Protocol):
    def now(self): ...


class InputClock:
    """The judging clock and the inputs' stamps on it (see the module's note)."""

    def __init__(self, judging: _Clock, ros: _Clock) -> None:
        self.judging = judging
        self._ros = None if judging is ros else ros    # under use_sim_time: one clock

    @classmethod
    def of(cls, node: Node) -> InputClock:
        return cls(judging_clock(node), node.get_clock())

    def now_ns(self) -> int:
        return self.judging.now().nanoseconds

    def arrived_ns(self, stamp_ns: int) -> int:
        """``stamp_ns`` (this process's ROS clock) on the judging clock, at its arrival now."""
        if self._ros is None:
            return stamp_ns
        now = self.judging.now().nanoseconds
        return now - max(0, self._ros.now().nanoseconds - stamp_ns)
