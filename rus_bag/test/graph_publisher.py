"""Stand-in publisher process for the graph test (not a test module).

Publishes, once ``expected_subscriptions`` subscriptions have matched (the recorder's):
``sonologger/imu`` (sensor QoS, 50 Hz), ``dimc/cmd_twist`` (command QoS with its 0.2 s deadline,
10 Hz) and ``safety/state`` (latched) at the irregular times of ``STATE_TIMES_S``, for
``DURATION_S``. Prints how many of each it sent as ``sent imu=N twist=N state=N``.
"""

from __future__ import annotations

import sys
import time

import rclpy
from geometry_msgs.msg import TwistStamped
from rclpy.duration import Duration
from sensor_msgs.msg import Imu

from rus_common import qos
from rus_interfaces.msg import SafetyState

DURATION_S = 2.0
STATE_TIMES_S = (0.0, 0.1, 0.35, 0.4, 0.9, 1.0, 1.6, 1.65, 1.95)


def main() -> None:
    expected = int(sys.argv[1]) if len(sys.argv) > 1 else 3
    rclpy.init()
    node = rclpy.create_node('graph_publisher')
    imu = node.create_publisher(Imu, 'sonologger/imu', qos.sensor())
    twist = node.create_publisher(TwistStamped, 'dimc/cmd_twist',
                                  qos.command(qos.DIMC_CMD_PERIOD_S))
    state = node.create_publisher(SafetyState, 'safety/state', qos.latched_state())
    pubs = (imu, twist, state)
    end = time.monotonic() + 60.0
    while sum(p.get_subscription_count() for p in pubs) < expected:
        if time.monotonic() > end:
            sys.exit('graph_publisher: no subscriber')
        time.sleep(0.02)
    time.sleep(0.3)                      # the recorder's subscriptions settle
    counts = {'imu': 0, 'twist': 0, 'state': 0}
    states = list(STATE_TIMES_S)
    t0 = time.monotonic()
    next_imu = next_twist = 0.0
    while (t := time.monotonic() - t0) < DURATION_S:
        if t >= next_imu:
            m = Imu()
            m.header.frame_id = 'probe'
            m.linear_acceleration.z = float(counts['imu'])
            imu.publish(m)
            counts['imu'] += 1
            next_imu += 0.02
        if t >= next_twist:
            m = TwistStamped()
            m.header.frame_id = 'probe'
            m.twist.angular.y = 0.01 * counts['twist']
            twist.publish(m)
            counts['twist'] += 1
            next_twist += 0.1
        if states and t >= states[0]:
            state.publish(SafetyState(level=SafetyState.OK, reason=f's{counts["state"]}',
                                      retreat_count=counts['state']))
            counts['state'] += 1
            states.pop(0)
        time.sleep(max(0.0, min(next_imu, next_twist, states[0] if states else 9.0)
                       - (time.monotonic() - t0)))
    for p in (twist, state):
        p.wait_for_all_acked(Duration(seconds=2.0))
    print(f'sent imu={counts["imu"]} twist={counts["twist"]} state={counts["state"]}',
          flush=True)
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == '__main__':
    main()
