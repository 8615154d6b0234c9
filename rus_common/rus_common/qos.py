"""QoS profiles of the graph, named by data class. Every node takes its profiles from here.

- sensor streams (``ft/wrench``, ``us/image_raw``, ``sonologger/imu``): best effort, shallow; a late
  sample is worth less than the next one.
- commands (``dimc/cmd_twist``, ``force/cmd_vz``, ``safety/cmd_twist``): reliable, depth 1, with a
  deadline. The publisher offers the deadline it keeps and the subscriber requests its own; DDS
  only matches them when offered <= requested, so both sides must come from :func:`command`.
- latched state (``safety/state``): reliable, transient local, depth 1; a late joiner gets the last.
- state streams (``force/state``, ``dimc/state``, ``fr5/status``): reliable, volatile, depth 10.
"""

from __future__ import annotations

from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

SENSOR_DEPTH = 5


def sensor() -> QoSProfile:
    """Best-effort, keep-last-5, volatile: high-rate sensor samples."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=SENSOR_DEPTH,
        reliability=ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.VOLATILE,
    )


def command(deadline_s: float) -> QoSProfile:
    """Reliable, keep-last-1, volatile, with a deadline of ``deadline_s`` seconds.

    A publisher offers ``deadline_s`` as the longest gap it promises between samples; a subscriber
    requests the longest gap it tolerates. Use a publisher deadline <= the subscriber's.
    """
    if not deadline_s > 0.0:
        raise ValueError(f'deadline_s must be > 0, got {deadline_s}')
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=1,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
        deadline=Duration(nanoseconds=int(round(deadline_s * 1e9))),
    )


def latched_state() -> QoSProfile:
    """Reliable, keep-last-1, transient local: the last state reaches late subscribers."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=1,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )


def state_stream() -> QoSProfile:
    """Reliable, keep-last-10, volatile: low-rate state for consoles and recorders."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=10,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
    )


# Deadlines offered by the command publishers. Subscribers request their own (larger) timeouts.
DIMC_CMD_PERIOD_S = 0.2       # DIMC runs at 10 Hz; it promises a command at least every 0.2 s
FORCE_CMD_PERIOD_S = 0.05     # admittance publishes on every wrench (>= 125 Hz)
SAFETY_CMD_PERIOD_S = 0.02    # supervisor publishes at 125 Hz
