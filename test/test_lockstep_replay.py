"""Replay equivalence: a lockstep episode's inputs, played from its bag through the live
dimc_controller and safety_supervisor nodes (own processes, DDS, the bag's clock on /clock),
give the lockstep run's commands.

The lockstep rig wrote the bag (experiments.blind_test: pose2, DIMC, Find -> Hold). bag_player
plays what the two nodes subscribe to (us/features, fr5/tcp_pose, force/state, ft/wrench,
force/cmd_vz) and /clock; this process records what they publish. The node ticks when a frame's
features arrive (30 ms after the frame), the rig 50 ms after the frame, so each live command is
matched to the rig's command for the same frame: the newest rig tick within 60 ms after it.
Stated tolerance: the same DIMC mode sequence, the Find -> Hold switch within 0.3 s, and 90 %
of the matched commands within 0.2 deg/s and 0.5 mm/s (a proportional approach to a sweep
target moves on during the 20 ms between the two ticks); the supervisor passes the same image
axes on (its level OK throughout, as in the rig).
"""

from __future__ import annotations

import bisect
import math

import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import TwistStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.time import Time

from experiments import blind_test as bt
from rus_bag import BagReader
from rus_common import qos
from rus_interfaces.msg import DimcState, SafetyState
from sim_phantom import blind_poses as bp

pytestmark = pytest.mark.graph
PLAYED = '/us/features,/fr5/tcp_pose,/force/state,/ft/wrench,/force/cmd_vz'
DURATION_S = 25.0
MATCH_NS = 60_000_000
RATE_TOL = (math.radians(0.2), 0.0005)


def twist_of(m: TwistStamped) -> np.ndarray:
    v, w = m.twist.linear, m.twist.angular
    return np.array([v.x, v.y, w.x, w.y, w.z])


def modes(seq: list[tuple[int, int]]) -> list[int]:
    out: list[int] = []
    for _, m in seq:
        if not out or out[-1] != m:
            out.append(m)
    return out


@pytest.mark.timeout(420)
def test_lockstep_inputs_replayed_through_the_live_nodes_give_its_commands(
        start_stack, rclpy_context, spin, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    spec = bt.EpisodeSpec(0, bp.to_dict(bp.get('pose2')), 'dimc', DURATION_S,
                          str(tmp_path / 'episode'), frames=False)
    result = bt.run_episode(spec)
    assert result.score['success'], result.score       # Find -> Hold happened in the episode
    rig_cmd, rig_mode = [], []
    with BagReader(result.bag) as r:
        for m in r.messages(['/dimc/cmd_twist', '/dimc/state']):
            msg = m.message()
            t = Time.from_msg(msg.header.stamp).nanoseconds
            if m.topic == '/dimc/cmd_twist':
                rig_cmd.append((t, twist_of(msg)))
            else:
                rig_mode.append((t, msg.mode))

    node = rclpy.create_node('replay_probe')
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    live_cmd, live_mode, live_safety, live_levels = [], [], [], []
    node.create_subscription(
        TwistStamped, 'dimc/cmd_twist',
        lambda m: live_cmd.append((Time.from_msg(m.header.stamp).nanoseconds, twist_of(m))),
        qos.command(qos.DIMC_CMD_PERIOD_S))
    node.create_subscription(
        DimcState, 'dimc/state',
        lambda m: live_mode.append((Time.from_msg(m.header.stamp).nanoseconds, m.mode)),
        qos.state_stream())
    node.create_subscription(
        TwistStamped, 'safety/cmd_twist',
        lambda m: live_safety.append((Time.from_msg(m.header.stamp).nanoseconds, twist_of(m))),
        qos.command(qos.SAFETY_CMD_PERIOD_S))
    node.create_subscription(SafetyState, 'safety/state',
                             lambda m: live_levels.append((m.level, m.reason)),
                             qos.latched_state())
    stack = start_stack(
        'dimc_controller', 'safety_supervisor', 'bag_player', '--until', 'bag_player',
        '-p', 'dimc_controller:use_sim_time:=true', '-p', 'safety_supervisor:use_sim_time:=true',
        '-p', f'bag_player:bag:={result.bag}', '-p', 'bag_player:clock:=true',
        '-p', f'bag_player:topics:={PLAYED}', '-p', 'bag_player:wait_for_subscribers:=5',
        '-p', 'bag_player:delay_s:=2.0')
    total_s = result.approach_s + DURATION_S
    assert spin(ex, lambda: stack.proc.poll() is not None, total_s + 90.0), \
        ''.join(stack.stderr)[-3000:]
    spin(ex, lambda: False, 0.5)
    assert stack.proc.returncode == 0, ''.join(stack.stderr)[-3000:]

    # DIMC: the same modes in the same order, Find -> Hold at the same time.
    assert modes(live_mode) == modes(rig_mode), (modes(live_mode), modes(rig_mode))

    def first_hold(seq):
        return next(t for t, m in seq if m == DimcState.HOLD)
    assert abs(first_hold(live_mode) - first_hold(rig_mode)) <= 300_000_000
    # Each live command against the rig's command for the same frame.
    rig_t = [t for t, _ in rig_cmd]
    errors = []
    for t, tw in live_cmd:
        k = bisect.bisect_left(rig_t, t)
        if k < len(rig_t) and rig_t[k] - t <= MATCH_NS:
            errors.append(np.abs(tw - rig_cmd[k][1]))
    assert len(errors) >= 0.8 * len(rig_cmd), (len(errors), len(rig_cmd), len(live_cmd))
    e = np.array(errors)
    ok = (e[:, 2:] <= RATE_TOL[0]).all(axis=1) & (e[:, :2] <= RATE_TOL[1]).all(axis=1)
    hold_dt = (first_hold(live_mode) - first_hold(rig_mode)) * 1e-9
    print(f'replay: {len(errors)} of {len(live_cmd)} live commands matched to {len(rig_cmd)} '
          f'rig ticks; {100 * ok.mean():.1f} % within tolerance; 95th pct |error| '
          f'{np.degrees(np.percentile(e[:, 2:], 95)):.3f} deg/s, '
          f'{1e3 * np.percentile(e[:, :2], 95):.3f} mm/s; Hold {hold_dt:+.2f} s')
    assert ok.mean() >= 0.9, (ok.mean(), np.percentile(e, 95, axis=0))
    # The supervisor: OK throughout once the inputs flow, and it passes DIMC's rotation on.
    assert {lv for lv, _ in live_levels[-20:]} == {SafetyState.OK}, live_levels[-20:]
    moving = [tw for _, tw in live_safety if np.abs(tw[2:]).max() > 1e-4]
    assert moving, 'the supervisor never passed an image-axis command on'
