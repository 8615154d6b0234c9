"""Real processes: the emulator console script (unplugging itself every 1.5 s) and the driver
console script reading it over the pty, watched over DDS from this process."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped

from rus_common import qos

pytestmark = pytest.mark.graph


def _command(name: str, module: str) -> list[str]:
    exe = Path(sys.executable).parent / name
    return [str(exe)] if exe.exists() else [sys.executable, '-c',
                                           f'from ft_driver.{module} import main; main()']


def _replugged(states: list[str]) -> bool:
    return 'disconnected' in states and 'reconnected' in states[states.index('disconnected'):]


def test_driver_process_publishes_and_survives_replugs(rclpy_context) -> None:
    import rclpy

    emu = subprocess.Popen([*_command('ft_sensor_emulator', 'sensor_emulator'),
                            '--unplug-every', '2.0', '--down-for', '0.5', '--duration', '25',
                            '--garbage', '0.01', '--fz', '0.0'],
                           stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    driver = None
    try:
        link = emu.stdout.readline().strip()
        assert link.endswith('ttyPX6D0')
        driver = subprocess.Popen([*_command('ft_driver', 'node'), '--ros-args',
                                   '-p', f'device:={link}', '-p', 'retare_on_reconnect:=true',
                                   '-p', 'reconnect_min_s:=0.05', '-p', 'reconnect_max_s:=0.2',
                                   '-p', 'status_rate_hz:=10.0'],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        node = rclpy.create_node('ft_graph_probe')
        states: list[str] = []
        after: dict[str, int] = {}
        frames: set[str] = set()
        rates: list[float] = []

        def on_status(arr: DiagnosticArray) -> None:
            for s in arr.status:
                rates.append(float({kv.key: kv.value for kv in s.values}['rate_hz']))
                if not states or states[-1] != s.message:
                    states.append(s.message)

        def on_wrench(msg: WrenchStamped) -> None:
            frames.add(msg.header.frame_id)
            if states:
                after[states[-1]] = after.get(states[-1], 0) + 1

        node.create_subscription(DiagnosticArray, 'ft/status', on_status, qos.state_stream())
        node.create_subscription(WrenchStamped, 'ft/wrench', on_wrench, qos.sensor())
        end = time.monotonic() + 20.0
        while time.monotonic() < end and driver.poll() is None:
            rclpy.spin_once(node, timeout_sec=0.01)
            if _replugged(states) and after.get('reconnected', 0) >= 100 and rates \
                    and max(rates) > 500.0:
                break
        node.destroy_node()
        assert driver.poll() is None, driver.stderr.read()[-3000:]
        assert _replugged(states), states
        assert after.get('reconnected', 0) >= 100, (states, after)
        assert frames == {'probe'}
        # The driver's publication rate as it reports it (0.5 s windows; the sensor unplugs
        # every 2 s). This probe's Python spin_once, not the driver, limits what it receives.
        assert max(rates) > 500.0, rates
        driver.send_signal(signal.SIGINT)
        assert driver.wait(10) == 0
        log = driver.stderr.read()
        assert 'F/T link lost' in log and 'reconnected' in log and 'tared' in log
    finally:
        for proc in (driver, emu):
            if proc is not None and proc.poll() is None:
                proc.send_signal(signal.SIGINT)
                try:
                    proc.wait(10)
                except subprocess.TimeoutExpired:
                    proc.kill()
