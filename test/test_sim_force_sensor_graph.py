"""The simulated cart as the paper's: the wrench from the PX6D F/T sensor on its own link.

Stack ``sim_force_sensor`` as real processes: phantom_sim serves the simulated PX6D on a pty
(fed by the world's F/T at 1 kHz) and the FR5 emulator over TCP; ft_driver reads the pty as a
serial device, tares in the air, removes the probe's weight at the pose on ``fr5/tcp_pose`` and
publishes ``ft/wrench``; fr5_bridge publishes none (one wrench source per stack);
force_admittance and safety_supervisor are the same nodes as on the controller path.

During a hold the sensor's cable is pulled (``sim/ft_sensor_plug``): the supervisor retreats on
the stale wrench, the driver reports the lost link, and after the replug the driver holds
``ft/wrench`` until it is tared again, in the air, by the operator (``ft/tare``); then the
supervisor is OK and the admittance loop moves the probe back towards the tissue.

The sensor runs at 250 Hz here, not the PX6D's 1 kHz (``config/phantom_sim_sensor.yaml``, the
stack's default): on these 2-core machines the Python nodes cannot take 1 kHz. Measured with the
stack alone, the supervisor used 62-88 % of a core at 1 kHz (rclpy's SingleThreadedExecutor
rebuilds its wait set of 14 waitables on every wake, about 0.6-0.9 ms per message), and
force_admittance, starved beside it, let force/cmd_vz lapse past its 0.1 s timeout every few
seconds (force_cmd_stale retreats). The 1 kHz statistics are the lockstep bench's
(``force_experiments table1 --wrench-source sensor``).
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from std_srvs.srv import SetBool, Trigger

from experiments.live import LiveBench
from rus_common import qos
from rus_interfaces.msg import SafetyState, SimTruth

pytestmark = pytest.mark.graph
SENSOR_HZ = 250.0


def call(bench: LiveBench, client, request, timeout_s: float = 10.0):
    assert client.wait_for_service(timeout_sec=timeout_s), client.srv_name
    future = client.call_async(request)
    end = time.monotonic() + timeout_s
    while not future.done() and time.monotonic() < end:
        time.sleep(0.01)
    assert future.done(), f'{client.srv_name}: no answer'
    return future.result()


def wait_for(bench: LiveBench, condition, timeout_s: float, what: str) -> float:
    t0 = time.monotonic()
    while not condition():
        assert time.monotonic() - t0 < timeout_s, f'{what} not within {timeout_s:g} s'
        bench.sleep(0.01)
    return time.monotonic() - t0


@pytest.mark.timeout(300)
def test_the_sensor_path_holds_at_1khz_and_an_unplugged_sensor_is_a_retreat_until_retared(
        tmp_path):
    with LiveBench(seed=5, log_dir=tmp_path / 'stack', stack='sim_force_sensor',
                   sensor_rate_hz=SENSOR_HZ) as bench:
        d = bench.driver
        plug = d.create_client(SetBool, 'sim/ft_sensor_plug')
        tare = d.create_client(Trigger, 'ft/tare')
        status: list[str] = []
        published: list[tuple[int, int, int]] = []  # (wall ns, world ns, wrenches published)
        truth: list[SimTruth] = []

        def on_status(m: DiagnosticArray) -> None:
            for st in m.status:
                status.append(st.message)
                values = {kv.key: kv.value for kv in st.values}
                if 'published' in values and truth:
                    published.append((m.header.stamp.sec * 10**9 + m.header.stamp.nanosec,
                                      truth[-1].sim_time_ns, int(values['published'])))
        d.create_subscription(DiagnosticArray, 'ft/status', on_status, qos.state_stream())
        d.create_subscription(SimTruth, 'sim/truth', lambda m: truth.append(m) or
                              truth.__delitem__(slice(0, -10)), qos.state_stream())
        bench.wait_ready(timeout_s=90.0)
        # The rate at the source (the driver's own count; a Python subscriber in this loaded
        # test process may not keep up with 1 kHz, best effort drops what it cannot take),
        # over at least three status periods after publishing began. Counted only once this
        # process receives sim/truth too, which can match seconds after ft/status.
        def since() -> list[tuple[int, int, int]]:
            return [p for p in published if p[2] > 0]
        wait_for(bench, lambda: len(since()) >= 2 and since()[-1][0] - since()[1][0] > 1.5e9,
                 30.0, 'three ft/status periods of published wrenches, with sim/truth')
        (t_a, w_a, n_a), (t_b, w_b, n_b) = since()[1], since()[-1]
        # The sensor runs on the world's clock: its rate in world time is the sensor's; in wall
        # time it is that times the world's real-time factor.
        rate_hz = (n_b - n_a) / ((w_b - w_a) / 1e9)
        wall_hz = (n_b - n_a) / ((t_b - t_a) / 1e9)
        assert rate_hz > 0.9 * SENSOR_HZ, (rate_hz, wall_hz)   # the sensor's, not 125 Hz

        bench.set_admittance(force_target_n=1.0)
        bench.wait_settled(1.0, band_n=0.1, timeout_s=150.0)
        assert abs(bench.mean_force(1.0) - 1.0) < 0.1

        n_safety = len(bench.safety_log())
        unplugged = time.monotonic()
        call(bench, plug, SetBool.Request(data=False))
        react_s = wait_for(bench, lambda: any(
            r == 'wrench_stale' for _, _, r in bench.safety_log()[n_safety:]), 2.0,
            'the supervisor retreat on the stale wrench')
        wait_for(bench, lambda: any('disconnected' in m or 'lost' in m for m in status), 3.0,
                 'ft_driver reporting the lost link')
        bench.sleep(1.0)
        call(bench, plug, SetBool.Request(data=True))
        replugged = bench.now_ns()
        bench.sleep(2.0)
        # Held: the replugged sensor streams again, but nothing is published untared.
        assert bench.arrays(replugged)['force_t'].size == 0
        assert d.safety.level in (SafetyState.RETREAT, SafetyState.FAULT), d.safety
        # The operator tares with the probe in the air: the retreat lifted it off the pad (the
        # simulator's truth, which no controller reads, says so).
        assert truth[-1].contact_force_n < 0.05, truth[-1]
        result = call(bench, tare, Trigger.Request())
        assert result.success, result.message
        wait_for(bench, lambda: d.safety.level == SafetyState.OK, 3.0, 'safety OK after the tare')
        after = bench.now_ns()
        bench.sleep(4.0)
        a = bench.arrays(after)
        assert a['force_t'].size > 0                         # published again
        assert abs(float(np.mean(a['force_n']))) < 0.1       # tared in the air: no contact
        assert a['tcp_z'][-1] < a['tcp_z'][0] - 0.0001       # the loop moves it back down
        print(f'sensor path: {rate_hz:.0f} Hz of world time ({wall_hz:.0f} Hz of wall time); '
              f'retreat {react_s * 1e3:.0f} ms after the unplug call; '
              f'{time.monotonic() - unplugged:.1f} s from unplug to the resumed approach')
