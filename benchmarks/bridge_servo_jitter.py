#!/usr/bin/env python3
"""Servo-call jitter and state-packet -> ft/wrench latency of fr5_bridge, against baselines.

    .venv/bin/python benchmarks/bridge_servo_jitter.py [--seconds 5] [--periods 8 2 1] [--json P]

Three processes per run: the FR5 emulator (``fr5_emulator``, own clock, ephemeral
ports; this file re-run with ``--emulator-child``), the bridge (the ``fr5_bridge`` console script
with ``config/fr5_bridge.yaml`` and the emulator's ports), and this process, which publishes
``safety/cmd_twist`` at 125 Hz (a slow +-0.5 mm/s oscillation along z) and subscribes to
``ft/wrench``. All on a private DDS domain (random ``ROS_DOMAIN_ID`` 100..200, localhost only).

Measured:

- **servo-call period**: the gaps between successive ServoCart calls *as the emulator receives
  them* (its dispatch time, monotonic clock), so the XML-RPC transport is included. Target 8 ms.
- **wrench latency**: subscriber reception (this process, system clock) minus the wrench's header
  stamp, which the bridge sets to its own receive time of the state packet (system clock, same
  host). So it is bridge socket receive -> parse -> publish -> DDS -> subscriber callback.
- **drops**: state packets the emulator produced during the window vs. wrenches received here.

Baselines, without ROS: (a) a bare loop with the same absolute-deadline ``time.sleep`` strategy;
(b) the same loop calling ServoCart through the bridge's ``RpcClient`` on its own emulator. The
ratios bridge / baseline say what the bridge's threads and rclpy add. No pass/fail verdict: the
exit code is non-zero only when a child fails to start.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
VENV_BIN = ROOT / '.venv' / 'bin'
PARAMS_FILE = ROOT / 'config' / 'fr5_bridge.yaml'
PERIOD_S = 0.008


# ----------------------------------------------------------------------------- helpers
def pct(values: list[float], q: float) -> float:
    if not values:
        return math.nan
    s = sorted(values)
    return s[min(len(s) - 1, max(0, int(math.ceil(q / 100.0 * len(s))) - 1))]


def summary(values: list[float]) -> dict:
    return {'n': len(values), 'p50': pct(values, 50), 'p99': pct(values, 99),
            'max': max(values) if values else math.nan}


def periods_ms(t_ns: list[int]) -> list[float]:
    return [(b - a) * 1e-6 for a, b in zip(t_ns, t_ns[1:], strict=False)]


def deadline_loop(period_s: float, seconds: float, body) -> list[int]:
    """The bridge's servo-loop timing: absolute deadlines, sleep to each, skip missed periods."""
    period_ns = int(round(period_s * 1e9))
    out: list[int] = []
    next_ns = time.monotonic_ns()
    end = next_ns + int(seconds * 1e9)
    while next_ns < end:
        out.append(time.monotonic_ns())
        body()
        next_ns += period_ns
        now = time.monotonic_ns()
        if next_ns <= now:
            next_ns += ((now - next_ns) // period_ns + 1) * period_ns
        time.sleep((next_ns - now) * 1e-9)
    return out


# ----------------------------------------------------------------------------- emulator child
def emulator_child(state_period_ms: int) -> None:
    """Run the emulator; print its ports; on stdin 'mark' / 'dump' report what it saw."""
    from fr5_emulator.arm import KinematicArm
    from fr5_emulator.controller import Fr5Controller
    from fr5_emulator.server import Fr5Emulator

    arm = KinematicArm()
    ctrl = Fr5Controller(arm, state_period_ms=state_period_ms)
    emu = Fr5Emulator(ctrl, arm, host='127.0.0.1', rpc_port=0, state_port=0, cmd_port=0,
                      own_clock=True)
    emu.start()
    print(json.dumps({'rpc_port': emu.rpc_port, 'state_port': emu.state_port}), flush=True)
    mark_ns, mark_frames = 0, 0
    for line in sys.stdin:
        cmd = line.strip()
        if cmd == 'mark':
            mark_ns, mark_frames = time.monotonic_ns(), emu.frames_produced
            print('{}', flush=True)
        elif cmd == 'dump':
            end_ns, frames = time.monotonic_ns(), emu.frames_produced - mark_frames
            carts = [c[2] for c in list(ctrl.calls)
                     if c[0] == 'ServoCart' and mark_ns <= c[2] <= end_ns]
            print(json.dumps({'frames': frames, 'window_s': (end_ns - mark_ns) * 1e-9,
                              'servo_cart_ns': carts,
                              'state_period_ms': ctrl.state_period_ms}), flush=True)
            break
    emu.stop()


class Emulator:
    def __init__(self, state_period_ms: int, env: dict) -> None:
        self.proc = subprocess.Popen(
            [sys.executable, __file__, '--emulator-child', str(state_period_ms)],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env,
            start_new_session=True)
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError('emulator child failed to start')
        self.ports = json.loads(line)

    def ask(self, cmd: str) -> dict:
        self.proc.stdin.write(cmd + '\n')
        self.proc.stdin.flush()
        return json.loads(self.proc.stdout.readline())

    def close(self) -> None:
        try:
            self.proc.stdin.close()
        except OSError:
            pass
        try:
            self.proc.wait(5)
        except subprocess.TimeoutExpired:
            self.proc.kill()


# ----------------------------------------------------------------------------- baselines
def baseline_rpc(seconds: float, env: dict) -> dict:
    from fr5_bridge.client import RpcClient

    emu = Emulator(8, env)
    try:
        rpc = RpcClient('127.0.0.1', emu.ports['rpc_port'], 0.5)
        for method, *args in (('ResetAllError',), ('Mode', 0), ('RobotEnable', 1),
                              ('ServoMoveStart',)):
            rpc.command(method, *args)
        emu.ask('mark')
        sent = deadline_loop(PERIOD_S, seconds, lambda: rpc.command(
            'ServoCart', 2, [0.0] * 6, [1.0] * 6, [0.0] * 4, 0.0, 0.0, PERIOD_S, 0.0, 0.0))
        seen = emu.ask('dump')
        rpc.command('ServoMoveEnd')
        return {'client': periods_ms(sent), 'emulator': periods_ms(seen['servo_cart_ns'])}
    finally:
        emu.close()


# ----------------------------------------------------------------------------- bridge run
def bridge_run(state_period_ms: int, seconds: float, env: dict, log_dir: Path) -> dict:
    import rclpy
    from geometry_msgs.msg import TwistStamped, WrenchStamped
    from rclpy.executors import SingleThreadedExecutor

    from rus_common import qos
    from rus_interfaces.msg import RobotStatus

    emu = Emulator(state_period_ms, env)
    exe = VENV_BIN / 'fr5_bridge'
    cmd = [str(exe) if exe.exists() else 'fr5_bridge', '--ros-args', '--params-file',
           str(PARAMS_FILE), '-p', f"rpc_port:={emu.ports['rpc_port']}",
           '-p', f"state_port:={emu.ports['state_port']}",
           '-p', f'state_period_ms:={state_period_ms}']
    log_path = log_dir / f'fr5_bridge_{state_period_ms}ms.log'
    log = open(log_path, 'wb')
    bridge = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env,
                              stdin=subprocess.DEVNULL, start_new_session=True)
    node = rclpy.create_node(f'bridge_bench_{state_period_ms}')
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    lat_ms: list[float] = []
    counting = [False]
    status: list[RobotStatus] = []

    def on_wrench(msg: WrenchStamped) -> None:
        if counting[0]:
            stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            lat_ms.append((time.time_ns() - stamp) * 1e-6)

    node.create_subscription(WrenchStamped, 'ft/wrench', on_wrench, qos.sensor())
    node.create_subscription(RobotStatus, 'fr5/status', status.append, qos.state_stream())
    pub = node.create_publisher(TwistStamped, 'safety/cmd_twist',
                                qos.command(qos.SAFETY_CMD_PERIOD_S))
    t_start = time.monotonic()

    def publish() -> None:
        msg = TwistStamped()
        msg.header.frame_id = 'probe'
        msg.header.stamp = node.get_clock().now().to_msg()
        msg.twist.linear.z = 0.0005 * math.sin(math.pi * (time.monotonic() - t_start))
        pub.publish(msg)

    node.create_timer(PERIOD_S, publish)

    def spin_for(s: float, until=None) -> bool:
        end = time.monotonic() + s
        while time.monotonic() < end:
            if until is not None and until():
                return True
            ex.spin_once(timeout_sec=0.002)
            if bridge.poll() is not None:
                raise RuntimeError(f'bridge exited {bridge.returncode}; see {log_path}')
        return until() if until is not None else True

    try:
        if not spin_for(20.0, lambda: bool(status) and status[-1].servo_active):
            raise RuntimeError(f'bridge never started servoing; see {log_path}')
        spin_for(1.0)                                     # warm-up
        emu.ask('mark')
        counting[0] = True
        spin_for(seconds)
        counting[0] = False
        seen = emu.ask('dump')
        bad = status[-1].bad_frames if status else -1
    finally:
        node.destroy_node()
        if bridge.poll() is None:
            bridge.send_signal(signal.SIGINT)
            try:
                bridge.wait(10)
            except subprocess.TimeoutExpired:
                bridge.kill()
        log.close()
        emu.close()
    text = log_path.read_text(errors='replace')
    return {'state_period_ms': state_period_ms, 'servo_ms': periods_ms(seen['servo_cart_ns']),
            'stops': text.count('servo stopped'), 'overruns': text.count('overrun'),
            'latency_ms': lat_ms, 'packets': seen['frames'], 'wrenches': len(lat_ms),
            'window_s': seen['window_s'], 'bad_frames': bad}


# ----------------------------------------------------------------------------- main
def fmt(s: dict) -> str:
    return f"{s['p50']:7.3f} {s['p99']:7.3f} {s['max']:7.3f}   (n={s['n']})"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--seconds', type=float, default=5.0)
    ap.add_argument('--periods', type=int, nargs='+', default=[8, 2, 1],
                    help='state push periods to run the bridge at [ms]')
    ap.add_argument('--json', type=Path)
    ap.add_argument('--emulator-child', type=int, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.emulator_child is not None:
        emulator_child(args.emulator_child)
        return 0

    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(random.randint(100, 200))
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ.update({k: env[k] for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')})
    print(f'ROS_DOMAIN_ID={env["ROS_DOMAIN_ID"]}, {args.seconds:g} s windows, '
          f'{os.cpu_count()} CPUs', flush=True)

    bare = periods_ms(deadline_loop(PERIOD_S, args.seconds, lambda: None))
    rpc = baseline_rpc(args.seconds, env)

    import rclpy
    rclpy.init()
    runs = []
    try:
        with tempfile.TemporaryDirectory(prefix='bridge_bench_') as tmp:
            for p in args.periods:
                try:
                    runs.append(bridge_run(p, args.seconds, env, Path(tmp)))
                except RuntimeError as exc:
                    print(f'state period {p} ms: {exc}', file=sys.stderr)
                    for f in Path(tmp).glob('*.log'):
                        print(f.read_text(errors='replace')[-2000:], file=sys.stderr)
                    return 2
    finally:
        rclpy.try_shutdown()

    print('\nservo-call period [ms]                         p50     p99     max')
    sb, sr = summary(bare), summary(rpc['emulator'])
    print(f'  baseline: bare deadline loop (no ROS)      {fmt(sb)}')
    print(f'  baseline: loop + RpcClient ServoCart        {fmt(sr)}  at the emulator')
    for r in runs:
        s = summary(r['servo_ms'])
        print(f"  fr5_bridge, state push {r['state_period_ms']} ms            {fmt(s)}  "
              f"at the emulator; p99 / RPC-loop p99 = {s['p99'] / sr['p99']:.2f}")
    print('\nstate packet -> ft/wrench latency [ms]         p50     p99     max')
    for r in runs:
        print(f"  state push {r['state_period_ms']} ms                        "
              f"{fmt(summary(r['latency_ms']))}")
    print('\nstate packets vs wrenches received (window)')
    for r in runs:
        ratio = r['wrenches'] / r['packets'] if r['packets'] else math.nan
        print(f"  state push {r['state_period_ms']} ms: {r['packets']} packets "
              f"({r['packets'] / r['window_s']:.0f}/s), {r['wrenches']} wrenches "
              f"({100 * ratio:.1f} %), bad frames {r['bad_frames']}, "
              f"servo stops in the bridge log {r['stops']}")
    if args.json:
        args.json.write_text(json.dumps({
            'bare': sb, 'rpc_loop': sr, 'rpc_loop_client': summary(rpc['client']),
            'runs': [{'state_period_ms': r['state_period_ms'], 'servo': summary(r['servo_ms']),
                      'latency': summary(r['latency_ms']), 'packets': r['packets'],
                      'wrenches': r['wrenches']} for r in runs]}, indent=2))
    return 0


if __name__ == '__main__':
    sys.exit(main())
