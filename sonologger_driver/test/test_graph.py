"""Real processes: the board emulator console script (unplugging itself every 1.5 s) and the
driver console script reading it over the pty, watched over DDS from this process."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from sensor_msgs.msg import Imu

from rus_common import qos

pytestmark = pytest.mark.graph


def _command(name: str, module: str) -> list[str]:
    exe = Path(sys.executable).parent / name
    return [str(exe)] if exe.exists() else [sys.executable, '-c',
                                           f'from sonologger_driver.{module} import main; main()']


def _replugged(states: list[str]) -> bool:
    """'disconnected' reported, then 'reconnected' after it."""
    return 'disconnected' in states and 'reconnected' in states[states.index('disconnected'):]


def test_driver_process_reports_and_survives_replugs(rclpy_context) -> None:
    import rclpy

    emu = subprocess.Popen([*_command('sonologger_board_emulator', 'board_emulator'),
                            '--unplug-every', '1.5', '--down-for', '0.5', '--duration', '20',
                            '--garbage', '0.02'],
                           stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    driver = None
    try:
        link = emu.stdout.readline().strip()
        assert link.endswith('ttySONO0')
        driver = subprocess.Popen([*_command('sonologger_driver', 'node'), '--ros-args',
                                   '-p', f'device:={link}', '-p', 'reconnect_min_s:=0.05',
                                   '-p', 'reconnect_max_s:=0.2', '-p', 'status_rate_hz:=10.0'],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        node = rclpy.create_node('sonologger_graph_probe')
        states: list[str] = []
        imu_after: dict[str, int] = {}

        def on_status(arr: DiagnosticArray) -> None:
            for s in arr.status:
                if s.name.endswith('imu') and (not states or states[-1] != s.message):
                    states.append(s.message)

        def on_imu(_msg: Imu) -> None:
            if states:
                imu_after[states[-1]] = imu_after.get(states[-1], 0) + 1

        node.create_subscription(DiagnosticArray, 'sonologger/status', on_status,
                                 qos.state_stream())
        node.create_subscription(Imu, 'sonologger/imu', on_imu, qos.sensor())
        end = time.monotonic() + 15.0
        while time.monotonic() < end and driver.poll() is None:
            rclpy.spin_once(node, timeout_sec=0.05)
            if _replugged(states) and imu_after.get('reconnected', 0) >= 20:
                break
        node.destroy_node()
        assert driver.poll() is None, driver.stderr.read()[-3000:]
        # (The first 'connected' may pass before discovery matches this subscriber.)
        assert _replugged(states), states
        assert imu_after.get('reconnected', 0) >= 20, (states, imu_after)
        driver.send_signal(signal.SIGINT)
        assert driver.wait(10) == 0
        log = driver.stderr.read()
        assert 'IMU link lost' in log and 'reconnected' in log
    finally:
        for proc in (driver, emu):
            if proc is not None and proc.poll() is None:
                proc.send_signal(signal.SIGINT)
                try:
                    proc.wait(10)
                except subprocess.TimeoutExpired:
                    proc.kill()
