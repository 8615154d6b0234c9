#!/usr/bin/env python3
"""Safety reaction on the two wrench paths, same run: the F/T sensor at 1 kHz through ft_driver,
and the FR5 controller's 8 ms state push through fr5_bridge.

    .venv/bin/python benchmarks/ft_path_latency.py [--crossings 60] [--json PATH]

Each path is its own set of processes on a private DDS domain (random ``ROS_DOMAIN_ID`` in
100..200, localhost only), run one after the other in one invocation:

- **sensor**: the PX6D emulator in this process (``ft_driver.sensor_emulator``: a pty, DATA
  frames at 1 kHz by its own clock), ``ft_driver`` (``config/ft_driver.yaml``, its device the
  emulator's link) and ``safety_supervisor`` (``config/safety_supervisor.yaml``);
- **controller**: the FR5 emulator in a child process (this file with ``--emulator-child``: a
  kinematic arm whose raw F/T reading this process sets over stdin), ``fr5_bridge``
  (``config/fr5_bridge.yaml``, the child's ports) and ``safety_supervisor``.

This process publishes ``force/cmd_vz`` at 125 Hz (v_z = 0: the admittance stream the
supervisor requires) and receives ``safety/cmd_twist``. A crossing sets the reading at the source
from 4.0 N to 5.5 N along the probe's z (the next frame on the wire carries it: within 1 ms on
the sensor's link, within 8 ms on the state push) and measures, on this process's monotonic
clock, the time to the first ``safety/cmd_twist`` with ``linear.z < 0`` (the retreat); then it
sets 4.0 N and waits until the retreat has cleared, plus a random 20-80 ms so the crossings
fall at random phases of the sample periods.

Printed: p50 / p99 / max per path and the ratio of the p99s. There is no pass/fail target: the
sensor path's p99 should be below the controller path's by about the difference of their sample
periods. The exit code is non-zero only when a process fails to start or a path never gets
ready.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
VENV_BIN = ROOT / '.venv' / 'bin'
CONFIG = ROOT / 'config'
HIGH_N, HOLD_N = 5.5, 4.0


# ----------------------------------------------------------------------------- emulator child
def emulator_child() -> None:
    """The FR5 emulator with a settable raw F/T reading; prints its ports, then one ``{}`` per
    ``fz VALUE`` line on stdin."""
    import numpy as np

    from fr5_emulator.arm import KinematicArm
    from fr5_emulator.controller import Fr5Controller
    from fr5_emulator.server import Fr5Emulator

    reading = np.zeros(6)
    arm = KinematicArm(ft_model=lambda _flange: reading.copy())
    ctrl = Fr5Controller(arm, state_period_ms=8)
    emu = Fr5Emulator(ctrl, arm, host='127.0.0.1', rpc_port=0, state_port=0, cmd_port=0,
                      own_clock=True)
    emu.start()
    print(json.dumps({'rpc_port': emu.rpc_port, 'state_port': emu.state_port}), flush=True)
    for line in sys.stdin:
        parts = line.split()
        if len(parts) == 2 and parts[0] == 'fz':
            reading[2] = float(parts[1])
            print('{}', flush=True)
    emu.stop()


class EmulatorChild:
    def __init__(self, env: dict) -> None:
        self.proc = subprocess.Popen([sys.executable, __file__, '--emulator-child'],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                                     env=env, start_new_session=True)
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError('emulator child failed to start')
        self.ports = json.loads(line)

    def set_fz(self, fz: float) -> None:
        self.proc.stdin.write(f'fz {fz}\n')
        self.proc.stdin.flush()
        self.proc.stdout.readline()

    def close(self) -> None:
        try:
            self.proc.stdin.close()
            self.proc.wait(5)
        except (OSError, subprocess.TimeoutExpired):
            self.proc.kill()


# ----------------------------------------------------------------------------- one path
def node_process(exe: str, params: str, overrides: list[str], env: dict,
                 log: Path) -> subprocess.Popen:
    path = VENV_BIN / exe
    cmd = [str(path) if path.exists() else exe, '--ros-args', '--params-file',
           str(CONFIG / params), *[a for o in overrides for a in ('-p', o)]]
    return subprocess.Popen(cmd, stdout=open(log, 'wb'), stderr=subprocess.STDOUT, env=env,
                            stdin=subprocess.DEVNULL, start_new_session=True)


def stop(procs: list[subprocess.Popen]) -> None:
    for p in procs:
        p.terminate()
    for p in procs:
        p.wait(10)


def run_path(name: str, set_fz: Callable[[float], None], procs: list[subprocess.Popen],
             crossings: int, timeout_s: float = 60.0) -> list[float]:
    """Crossing latencies [ms] of one path, whose source and nodes are running."""
    import rclpy
    from geometry_msgs.msg import TwistStamped
    from rclpy.executors import SingleThreadedExecutor

    from rus_common import qos
    from rus_interfaces.msg import SafetyState

    node = rclpy.create_node(f'ft_path_bench_{name}')
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    lock = threading.Lock()
    cmds: list[tuple[int, float]] = []           # (receive monotonic ns, linear.z)
    level = [None]

    def on_cmd(msg: TwistStamped) -> None:
        with lock:
            cmds.append((time.monotonic_ns(), msg.twist.linear.z))

    node.create_subscription(TwistStamped, 'safety/cmd_twist', on_cmd,
                             qos.command(qos.SAFETY_CMD_PERIOD_S))
    node.create_subscription(SafetyState, 'safety/state',
                             lambda m: level.__setitem__(0, m.level), qos.latched_state())
    pub = node.create_publisher(TwistStamped, 'force/cmd_vz',
                                qos.command(qos.FORCE_CMD_PERIOD_S))

    def force_cmd() -> None:
        msg = TwistStamped()
        msg.header.frame_id = 'probe'
        msg.header.stamp = node.get_clock().now().to_msg()
        pub.publish(msg)

    node.create_timer(0.008, force_cmd)
    spin = threading.Thread(target=ex.spin, daemon=True)
    spin.start()
    out: list[float] = []
    try:
        set_fz(HOLD_N)
        end = time.monotonic() + timeout_s
        while level[0] != SafetyState.OK:
            if time.monotonic() > end or any(p.poll() is not None for p in procs):
                raise RuntimeError(f'{name} path: supervisor not OK (level {level[0]})')
            time.sleep(0.05)
        time.sleep(0.5)
        for _ in range(crossings):
            with lock:
                n0 = len(cmds)
            t0 = time.monotonic_ns()
            set_fz(HIGH_N)
            t1 = None
            deadline = time.monotonic() + 2.0
            while t1 is None and time.monotonic() < deadline:
                with lock:
                    t1 = next((t for t, vz in cmds[n0:] if vz < 0.0 and t > t0), None)
                time.sleep(0.0002)
            set_fz(HOLD_N)
            if t1 is None:
                raise RuntimeError(f'{name} path: no retreat within 2 s')
            out.append((t1 - t0) * 1e-6)
            cleared = time.monotonic() + 2.0        # the retreat ends below 4.5 N
            while time.monotonic() < cleared:
                with lock:
                    if cmds and cmds[-1][0] > t1 and cmds[-1][1] >= 0.0:
                        break
                time.sleep(0.002)
            time.sleep(random.uniform(0.02, 0.08))
    finally:
        ex.shutdown(timeout_sec=1.0)
        node.destroy_node()
    return out


def sensor_path(crossings: int, env: dict, tmp: Path) -> list[float]:
    from ft_driver.sensor_emulator import EmulatorConfig, SensorEmulator

    emu = SensorEmulator(EmulatorConfig(link_path=str(tmp / 'ttyPX6D0'), seed=1)).start()
    procs = [node_process('ft_driver', 'ft_driver.yaml', [f'device:={emu.link_path}'], env,
                          tmp / 'ft_driver.log'),
             node_process('safety_supervisor', 'safety_supervisor.yaml', [], env,
                          tmp / 'supervisor_sensor.log')]

    def set_fz(fz: float) -> None:
        emu.load = (0.0, 0.0, fz, 0.0, 0.0, 0.0)
    try:
        set_fz(0.0)                                 # ft_driver tares in the air at start
        time.sleep(3.0)
        return run_path('sensor', set_fz, procs, crossings)
    finally:
        stop(procs)
        emu.stop()


def controller_path(crossings: int, env: dict, tmp: Path) -> list[float]:
    child = EmulatorChild(env)
    ports = [f"rpc_port:={child.ports['rpc_port']}", f"state_port:={child.ports['state_port']}"]
    procs = [node_process('fr5_bridge', 'fr5_bridge.yaml', ports, env, tmp / 'bridge.log'),
             node_process('safety_supervisor', 'safety_supervisor.yaml', [], env,
                          tmp / 'supervisor_controller.log')]
    try:
        time.sleep(3.0)                             # the bridge tares at 0 N at activation
        return run_path('controller', child.set_fz, procs, crossings)
    finally:
        stop(procs)
        child.close()


def summary(ms: list[float]) -> dict:
    s = sorted(ms)
    return {'n': len(s), 'p50': statistics.median(s), 'p99': s[min(len(s) - 1,
                                                                   int(0.99 * len(s)))],
            'max': s[-1]}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--crossings', type=int, default=60)
    ap.add_argument('--json', type=Path)
    ap.add_argument('--emulator-child', action='store_true', help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.emulator_child:
        emulator_child()
        return 0
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(random.randint(100, 200))
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ.update({k: env[k] for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')})
    print(f'ROS_DOMAIN_ID={env["ROS_DOMAIN_ID"]}, {args.crossings} crossings per path, '
          f'{os.cpu_count()} CPUs', flush=True)
    import rclpy
    rclpy.init()
    results = {}
    try:
        with tempfile.TemporaryDirectory(prefix='ft_path_bench_') as tmp_dir:
            tmp = Path(tmp_dir)
            for name, run in (('sensor', sensor_path), ('controller', controller_path)):
                try:
                    results[name] = summary(run(args.crossings, env, tmp))
                except RuntimeError as exc:
                    print(f'{exc}', file=sys.stderr)
                    for f in tmp.glob('*.log'):
                        print(f'--- {f.name}\n' + f.read_text(errors='replace')[-1500:],
                              file=sys.stderr)
                    return 2
    finally:
        rclpy.try_shutdown()
    print('\nsource 4.0 -> 5.5 N to the first retreat command [ms]      p50     p99     max')
    for name, label in (('sensor', 'F/T sensor, 1 kHz, ft_driver'),
                        ('controller', 'FR5 state push, 8 ms, fr5_bridge')):
        s = results[name]
        print(f'{label:<55} {s["p50"]:7.2f} {s["p99"]:7.2f} {s["max"]:7.2f}   (n={s["n"]})')
    ratio = results['sensor']['p99'] / results['controller']['p99']
    print(f'\np99 ratio sensor / controller: {ratio:.2f}')
    if args.json:
        args.json.write_text(json.dumps({**results, 'p99_ratio': ratio}, indent=2))
    return 0


if __name__ == '__main__':
    sys.exit(main())
