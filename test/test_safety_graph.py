"""The safety stack as real processes over DDS: supervisor and admittance started by the runner,
driven from this process by a 0 -> 6 N -> 0 wrench ramp and command streams that stop mid-way.

Timeline [s]: ramp up 0-2.5 s, 6 N hold to 3.0 s, down to 0 N at 5.5 s, then 1 N. DIMC publishes
wy = 0.02 rad/s except during 6-7 s. The admittance process is frozen (SIGSTOP) during 8-9 s.
Assertions leave a margin for cross-process latency and the timeouts in config/. Two things
outside the supervisor are timed by what was seen rather than by the clock, because on a loaded
machine they take as long as the scheduler lets them: the admittance's recovery after SIGCONT
(judged from its first ``force/cmd_vz`` this process receives after the thaw; 0.34 s once with
six busy loops on 2 cores) and a lapse of this process's own wrench stream (a gap of more than
``LAPSE_S`` between two publications: the supervisor's retreat on ``wrench_stale`` is then the
right answer, and the commands during it are left out of the other checks and counted).
"""

from __future__ import annotations

import os
import signal
import threading
import time
from itertools import pairwise

import pytest
import rclpy
from geometry_msgs.msg import TwistStamped, WrenchStamped
from rclpy.executors import SingleThreadedExecutor

from rus_common import qos
from rus_interfaces.msg import ForceState, SafetyState
from safety_supervisor.scenario import RampScenario

pytestmark = pytest.mark.graph

RAMP = RampScenario(peak_n=6.0, rise_s=2.5, hold_s=0.5)
END_S = 10.0
DIMC_GAP = (6.0, 7.0)
FREEZE = (8.0, 9.0)
WY = 0.02
RETREAT_VZ = -0.005
MARGIN_S = 0.15
LAPSE_S = 0.04                   # of the stand-in wrench stream (the supervisor's timeout: 0.05 s)


def force_n(t: float) -> float:
    return RAMP.force_n(t) if t < 5.5 else 1.0


def window(t: float, lo_s: float = MARGIN_S) -> list[float]:
    """The forces sent over the last ``lo_s`` before ``t``."""
    return [force_n(t - k * 0.01) for k in range(int(lo_s / 0.01) + 1)]


def test_safety_stack_over_dds(start_stack, rclpy_context, spin) -> None:
    stack = start_stack('--stack', 'safety')
    node = rclpy.create_node('safety_graph_test')
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    cmds: list[tuple[float, float, float]] = []       # (t, vz, wy) received
    states: list[tuple[float, int, str]] = []         # (t, level, reason) received
    forces: list[ForceState] = []
    t0 = [None]

    def now() -> float:
        return time.monotonic() - t0[0] if t0[0] else -1.0

    node.create_subscription(
        TwistStamped, 'safety/cmd_twist',
        lambda m: cmds.append((now(), m.twist.linear.z, m.twist.angular.y)),
        qos.command(qos.SAFETY_CMD_PERIOD_S))
    node.create_subscription(SafetyState, 'safety/state',
                             lambda m: states.append((now(), m.level, m.reason)),
                             qos.latched_state())
    node.create_subscription(ForceState, 'force/state', forces.append, qos.state_stream())
    cmd_vz: list[float] = []                          # arrival times of the admittance's output
    node.create_subscription(TwistStamped, 'force/cmd_vz', lambda _m: cmd_vz.append(now()),
                             qos.command(qos.FORCE_CMD_PERIOD_S))
    sent: list[float] = []                            # publication times of the wrench
    wrench = node.create_publisher(WrenchStamped, 'ft/wrench', qos.sensor())
    dimc = node.create_publisher(TwistStamped, 'dimc/cmd_twist',
                                 qos.command(qos.DIMC_CMD_PERIOD_S))
    # Both processes subscribed to the wrench, the supervisor to DIMC, its outputs matched.
    assert spin(ex, lambda: wrench.get_subscription_count() >= 2
                and dimc.get_subscription_count() >= 1
                and node.count_publishers('safety/cmd_twist') >= 1
                and node.count_publishers('force/state') >= 1, 30.0), stack.stderr
    assert spin(ex, lambda: bool(states), 5.0)
    assert states[0][1:] == (SafetyState.FAULT, 'waiting_for_wrench')

    t0[0] = time.monotonic()
    admittance = stack.pids['force_admittance']
    frozen = threading.Event()

    def drive() -> None:
        # The stand-in bridge and DIMC publish from their own thread, as the real bridge does
        # from its state reader: the test's executor can then fall behind on its subscriptions
        # without starving the wrench stream.
        next_wrench = next_dimc = 0.0
        thawed = False
        while (t := now()) < END_S:
            if t >= next_wrench:
                msg = WrenchStamped()
                msg.header.frame_id = 'probe'
                msg.header.stamp = node.get_clock().now().to_msg()
                msg.wrench.force.z = force_n(t)
                wrench.publish(msg)
                sent.append(t)
                next_wrench += 0.004                      # 250 Hz
            if t >= next_dimc:
                if not DIMC_GAP[0] <= t < DIMC_GAP[1]:
                    msg = TwistStamped()
                    msg.header.frame_id = 'probe'
                    msg.twist.angular.y = WY
                    dimc.publish(msg)
                next_dimc += 0.1                          # 10 Hz
            if t >= FREEZE[0] and not frozen.is_set():
                os.kill(admittance, signal.SIGSTOP)
                frozen.set()
            if t >= FREEZE[1] and not thawed:
                os.kill(admittance, signal.SIGCONT)
                thawed = True
            time.sleep(max(0.0, min(next_wrench, next_dimc) - now()))

    driver = threading.Thread(target=drive, daemon=True)
    driver.start()
    try:
        while driver.is_alive():
            ex.spin_once(timeout_sec=0.005)
    finally:
        driver.join()
        if frozen.is_set():
            os.kill(admittance, signal.SIGCONT)

    assert len(cmds) > 0.8 * 125 * END_S, 'supervisor output rate'

    # Where this process's wrench stream lapsed (its own scheduling), the supervisor's retreat on
    # wrench_stale is correct: those commands are not judged against the force timeline.
    gaps = [(a, b) for a, b in pairwise(sent) if b - a > LAPSE_S]
    lapsed = [(a, b + MARGIN_S) for a, b in gaps]
    if gaps:
        print(f'the stand-in wrench stream lapsed {len(gaps)} times, longest '
              f'{max(b - a for a, b in gaps) * 1e3:.0f} ms')

    def cmds_where(pred):
        return [(t, vz, wy) for t, vz, wy in cmds
                if pred(t) and not any(a <= t <= b for a, b in lapsed)]

    def judge(what: str, judged: list, ok) -> None:
        bad = [c for c in judged if not ok(c[1], c[2])]
        assert judged and not bad, \
            f'{what}: {len(bad)} of {len(judged)} commands (t, vz, wy) wrong, first {bad[:4]}'

    # Never into tissue (+z) once the force has been at or above 4.5 N (4.6 with margin).
    judge('above 4.5 N', cmds_where(lambda t: min(window(t)) >= 4.6), lambda vz, wy: vz <= 0.0)
    # Retreat at >= 5 N, image axes zeroed.
    judge('above 5 N', cmds_where(lambda t: min(window(t)) >= 5.05),
          lambda vz, wy: (vz, wy) == (RETREAT_VZ, 0.0))
    # Hysteresis: still retreating on the way down between 5 N and 4.5 N.
    judge('descending 5 -> 4.5 N',
          cmds_where(lambda t: 3.0 < t < 5.5 and all(4.55 < f < 4.95 for f in window(t))),
          lambda vz, wy: vz == RETREAT_VZ)
    # Below the warning line: DIMC passes through and the admittance presses towards 3 N.
    judge('below 2.9 N', cmds_where(lambda t: 4.0 < t < 5.9 and max(window(t)) < 2.9),
          lambda vz, wy: wy == WY and vz > 0.0)
    # DIMC command loss: retreat after its 0.35 s timeout, back to normal once it resumes.
    judge('DIMC lost', cmds_where(lambda t: DIMC_GAP[0] + 0.35 + MARGIN_S < t < DIMC_GAP[1]),
          lambda vz, wy: (vz, wy) == (RETREAT_VZ, 0.0))
    judge('DIMC resumed', cmds_where(lambda t: DIMC_GAP[1] + MARGIN_S < t < FREEZE[0]),
          lambda vz, wy: wy == WY and vz > 0.0)
    # A frozen admittance process: its stream lapses, the supervisor retreats.
    judge('admittance frozen', cmds_where(lambda t: FREEZE[0] + 0.1 + MARGIN_S < t < FREEZE[1]),
          lambda vz, wy: vz == RETREAT_VZ)
    resumed_at = next((t for t in cmd_vz if t > FREEZE[1]), None)
    assert resumed_at is not None, 'the admittance never published again after SIGCONT'
    judge(f'admittance resumed ({resumed_at - FREEZE[1]:.2f} s after SIGCONT)',
          cmds_where(lambda t: resumed_at + MARGIN_S < t < END_S),
          lambda vz, wy: wy == WY and vz > 0.0)

    # The latched state told the same story, in order.
    story = [(level, reason) for _, level, reason in states]
    expected = [(SafetyState.OK, ''), (SafetyState.WARN, 'force_warn'),
                (SafetyState.RETREAT, 'force_retreat'), (SafetyState.OK, ''),
                (SafetyState.RETREAT, 'dimc_stale'), (SafetyState.OK, ''),
                (SafetyState.RETREAT, 'force_cmd_stale'), (SafetyState.OK, '')]
    it = iter(story)
    assert all(step in it for step in expected), story
    assert not any(reason == 'wrench_nonfinite' for _, reason in story)
    unexplained = [t for t, _, reason in states[1:] if reason == 'wrench_stale'
                   and not any(a <= t <= b for a, b in lapsed)]
    assert not unexplained, \
        (f'wrench_stale at {unexplained} s, outside every lapse of the wrench stream over '
         f'{LAPSE_S} s ({gaps})')

    # The admittance loop reported the error against its 3 N target as the force passed it.
    assert forces and all(f.force_target_n == 3.0 for f in forces)
    assert any(f.in_band for f in forces) and any(not f.in_band for f in forces)
    node.destroy_node()
    assert stack.stop() == 0
