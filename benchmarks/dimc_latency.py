#!/usr/bin/env python3
"""Live-graph latency of the image-to-motion path, against a bare relay in the same run.

    .venv/bin/python benchmarks/dimc_latency.py [--seconds 60] [--json PATH]

Children (own processes, a private DDS domain on localhost): ``dimc_controller``
(``config/dimc_controller.yaml``), ``safety_supervisor``, ``fr5_bridge`` over TCP to an FR5
emulator with a kinematic arm hosted in this process (its ServoCart calls are timestamped on
arrival), and ``benchmarks/feature_relay.py``. This process publishes ``us/features`` at 10 Hz,
stamped with its system time, with a valid view whose dx alternates sign frame by frame, so DIMC
(in Hold) reverses its in-plane rotation on every frame, and ``force/state`` at 3 N.

Per frame, latencies from the frame's stamp (system clock, one host) to:

- ``dimc``: this process receiving the first ``dimc/cmd_twist`` with the new sign;
- ``safety``: the first ``safety/cmd_twist`` with the new sign after that;
- ``servo``: the emulator receiving the first ServoCart whose increment moved towards the new
  sign (the bridge shapes increments, so this is the first step the command changed);
- ``relay``: this process receiving ``bench/relay_out``, the relay's output for that frame.

Target: servo p99 <= 25 ms. Prints p50/p99 per stage and the ratios to the relay; exit 0 whatever
the verdict (non-zero only when a child fails to start).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import random
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
VENV_BIN = Path(sys.executable).parent


def _exe(name: str) -> str:
    found = shutil.which(name, path=f'{VENV_BIN}{os.pathsep}{os.environ.get("PATH", "")}')
    if found is None:
        raise SystemExit(f'dimc_latency: no executable {name}; run scripts/setup')
    return found


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--seconds', type=float, default=60.0)
    ap.add_argument('--json', type=Path)
    args = ap.parse_args(argv)
    os.environ['ROS_DOMAIN_ID'] = str(random.randint(100, 200))
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'

    import rclpy
    from geometry_msgs.msg import TwistStamped
    from rclpy.executors import SingleThreadedExecutor

    from fr5_emulator.arm import KinematicArm
    from fr5_emulator.controller import Fr5Controller
    from fr5_emulator.server import Fr5Emulator
    from rus_common import qos
    from rus_interfaces.msg import DimcState, ForceState, ImageFeatures

    arm = KinematicArm()
    ctrl = Fr5Controller(arm, state_period_ms=8, clock_ns=time.time_ns)
    emu = Fr5Emulator(ctrl, arm, host='127.0.0.1', rpc_port=0, state_port=0, cmd_port=0)
    emu.start()
    cfg = ROOT / 'config'
    dimc_params = cfg / 'dimc_controller.yaml'
    children = {
        'dimc_controller': [_exe('dimc_controller'), '--ros-args']
        + (['--params-file', str(dimc_params)] if dimc_params.is_file() else []),
        'safety_supervisor': [_exe('safety_supervisor'), '--ros-args', '--params-file',
                              str(cfg / 'safety_supervisor.yaml')],
        'fr5_bridge': [_exe('fr5_bridge'), '--ros-args', '--params-file',
                       str(cfg / 'fr5_bridge.yaml'), '-p', 'host:=127.0.0.1',
                       '-p', f'rpc_port:={emu.rpc_port}', '-p', f'state_port:={emu.state_port}',
                       '-p', 'payload_mass_kg:=0.0'],
        'relay': [sys.executable, str(ROOT / 'benchmarks' / 'feature_relay.py')],
    }
    procs = {n: subprocess.Popen(c, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                 start_new_session=True) for n, c in children.items()}
    rclpy.init()
    node = rclpy.create_node('bench_dimc_latency')
    ev: dict[str, list] = {'dimc': [], 'safety': [], 'relay': []}
    node.create_subscription(
        TwistStamped, 'dimc/cmd_twist',
        lambda m: ev['dimc'].append((time.time_ns(), np.sign(m.twist.angular.y))),
        qos.command(qos.DIMC_CMD_PERIOD_S))
    node.create_subscription(
        TwistStamped, 'safety/cmd_twist',
        lambda m: ev['safety'].append((time.time_ns(), np.sign(m.twist.angular.y))),
        qos.command(qos.SAFETY_CMD_PERIOD_S))
    node.create_subscription(
        TwistStamped, 'bench/relay_out',
        lambda m: ev['relay'].append((time.time_ns(), m.header.stamp.sec * 1_000_000_000
                                      + m.header.stamp.nanosec)),
        qos.command(qos.DIMC_CMD_PERIOD_S))
    modes: list[tuple[int, str]] = []
    node.create_subscription(DimcState, 'dimc/state',
                             lambda m: modes.append((m.mode, m.hold_reason)), qos.state_stream())
    feats = node.create_publisher(ImageFeatures, 'us/features', qos.sensor())
    force = node.create_publisher(ForceState, 'force/state', qos.state_stream())
    frames: list[tuple[int, float]] = []
    measuring = threading.Event()
    # Hold turns with the sign of -dx / g: the expected sign of each frame's command.
    from dimc_controller.params import DimcParams
    from rus_common.schema import from_params_file
    g = (from_params_file(DimcParams, dimc_params, 'dimc_controller') if dimc_params.is_file()
         else DimcParams()).dx_gain
    turn = -1.0 if g > 0 else 1.0

    def publish_frame() -> None:
        now = node.get_clock().now()
        sign = 1.0 if len(frames) % 2 == 0 else -1.0
        msg = ImageFeatures(area=0.1, dx=0.1 * sign, largest_component_fraction=1.0,
                            coupling_quality=1.0, valid=True)
        msg.header.stamp = now.to_msg()
        s = ForceState(force_norm_n=3.0, force_target_n=3.0)
        s.header.stamp = msg.header.stamp
        force.publish(s)
        feats.publish(msg)
        if measuring.is_set():
            frames.append((now.nanoseconds, turn * sign))

    node.create_timer(0.1, publish_frame)
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    spinner = threading.Thread(target=ex.spin, daemon=True)
    spinner.start()
    code = 0
    try:
        # Warm-up: the bridge activates and servos, DIMC reaches Hold.
        end = time.monotonic() + 30.0
        while time.monotonic() < end:
            if any(p.poll() is not None for p in procs.values()):
                break
            servo = [c for c in ctrl.calls if c.name == 'ServoCart']
            if len(servo) > 200 and len(ev['dimc']) > 20:
                break
            time.sleep(0.2)
        dead = [n for n, p in procs.items() if p.poll() is not None]
        if dead or not [c for c in ctrl.calls if c.name == 'ServoCart']:
            for n in dead or procs:
                print(f'{n}: {procs[n].stderr.read().decode()[-2000:] if n in dead else ""}',
                      file=sys.stderr)
            return 1
        time.sleep(2.0)
        frames.clear()
        measuring.set()
        t0 = time.time_ns()
        time.sleep(args.seconds)
        measuring.clear()
        t1 = time.time_ns()
        time.sleep(0.5)
    finally:
        for p in procs.values():
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGINT)
        for p in procs.values():
            try:
                p.wait(timeout=5)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
        emu.stop()

    servo = [(c.t_ns, float(c.params[1][4])) for c in list(ctrl.calls)
             if c.name == 'ServoCart' and t0 - 10**9 <= c.t_ns <= t1 + 10**9]
    lat: dict[str, list[float]] = {'dimc': [], 'safety': [], 'servo': [], 'relay': []}
    relay_by_stamp = {stamp: t for t, stamp in ev['relay']}
    for t_img, sign in frames:
        if t_img in relay_by_stamp:
            lat['relay'].append((relay_by_stamp[t_img] - t_img) * 1e-6)
        t_d = next((t for t, s in ev['dimc'] if t >= t_img and s == sign), None)
        if t_d is None:
            continue
        lat['dimc'].append((t_d - t_img) * 1e-6)
        t_s = next((t for t, s in ev['safety'] if t >= t_d and s == sign), None)
        if t_s is None:
            continue
        lat['safety'].append((t_s - t_img) * 1e-6)
        # The first ServoCart after the frame whose increment moved towards the new sign.
        for (_, a), (tb, b) in zip(servo, servo[1:], strict=False):
            if tb >= t_img and np.sign(b - a) == sign:
                lat['servo'].append((tb - t_img) * 1e-6)
                break
    out: dict[str, dict[str, float]] = {}
    from collections import Counter
    print('dimc/state (mode, hold_reason) during the run:',
          dict(Counter(modes[-int(args.seconds * 10):]).most_common(4)))
    print(f'{len(frames)} frames at 10 Hz over {args.seconds:g} s; ms from the frame stamp')
    print('| stage | n | p50 [ms] | p99 [ms] | p99 / relay p99 |')
    print('|---|---|---|---|---|')
    relay_p99 = float(np.percentile(lat['relay'], 99)) if lat['relay'] else math.nan
    for stage in ('relay', 'dimc', 'safety', 'servo'):
        v = np.asarray(lat[stage])
        if v.size == 0:
            print(f'| {stage} | 0 | - | - | - |')
            continue
        p50, p99 = float(np.percentile(v, 50)), float(np.percentile(v, 99))
        out[stage] = {'n': int(v.size), 'p50_ms': round(p50, 2), 'p99_ms': round(p99, 2)}
        print(f'| {stage} | {v.size} | {p50:.2f} | {p99:.2f} | {p99 / relay_p99:.1f} |')
    if 'servo' in out:
        verdict = 'meets' if out['servo']['p99_ms'] <= 25.0 else 'misses'
        print(f'servo p99 {out["servo"]["p99_ms"]:.1f} ms {verdict} the 25 ms target')
    if args.json:
        args.json.write_text(json.dumps(out, indent=1))
    return code


if __name__ == '__main__':
    sys.exit(main())
