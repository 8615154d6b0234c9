#!/usr/bin/env python3
"""Image -> features latency of the perception node in the live graph, at a 30 Hz input, against
a bare image relay, with the count of dropped frames.

    .venv/bin/python benchmarks/perception_latency.py [--seconds 30] [--rate-hz 30] [--threads 1]

This process publishes pre-rendered held-out synthetic frames (512 x 128 mono8 polar, all
coupled, a new scene every frame) on ``us/image_raw`` at the given rate and listens to
``us/features``. The responder runs as its own process on a private DDS domain: first
``us_perception`` (config/us_perception.yaml, onnx backend), then ``benchmarks/image_relay.py``
(same topics and QoS, no work). Latency = receive time of the features minus the frame's stamp,
both this process's system clock. A frame is dropped when no features with its stamp arrive.

Target: perception p99 <= 25 ms at 30 Hz on 2 cores, no drops. Exit code 0 whatever the verdict;
non-zero only when a child fails to start or dies.
"""

from __future__ import annotations

import argparse
import os
import random
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
os.environ['ROS_DOMAIN_ID'] = str(random.randint(100, 200))
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'

import rclpy  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from sensor_msgs.msg import Image  # noqa: E402

from rus_common import qos  # noqa: E402
from rus_common.images import mono8_image  # noqa: E402
from rus_interfaces.msg import ImageFeatures  # noqa: E402
from sim_phantom.ultrasound import training_scenes as scenes  # noqa: E402


def frames(n: int) -> list[np.ndarray]:
    out, i = [], 0
    while len(out) < n:
        out += [s.polar for s in scenes.render('test', i, 50) if s.coupled]
        i += 50
    return out[:n]


def measure(cmd: list[str], polar: list[np.ndarray], seconds: float, rate_hz: float,
            label: str) -> dict:
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            stdin=subprocess.DEVNULL)
    node = rclpy.create_node(f'bench_perception_{label}')
    got: dict[int, int] = {}
    lock = threading.Lock()

    def on_features(msg: ImageFeatures) -> None:
        t = time.time_ns()
        with lock:
            got[msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec] = t

    node.create_subscription(ImageFeatures, 'us/features', on_features, qos.state_stream())
    pub = node.create_publisher(Image, 'us/image_raw', qos.sensor())
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    spin = threading.Thread(target=ex.spin, daemon=True)
    spin.start()
    try:
        msgs = [mono8_image(p, Image().header.stamp, '') for p in polar]
        # Ready: the responder answers a probe frame.
        end = time.monotonic() + 60.0
        while time.monotonic() < end:
            if proc.poll() is not None:
                raise SystemExit(f'{label}: exited {proc.returncode}:\n'
                                 + proc.stdout.read().decode()[-2000:])
            m = msgs[0]
            t = time.time_ns()
            m.header.stamp.sec, m.header.stamp.nanosec = divmod(t, 1_000_000_000)
            pub.publish(m)
            time.sleep(0.2)
            with lock:
                if t in got:
                    break
        else:
            raise SystemExit(f'{label}: no features after 60 s')
        time.sleep(1.0)
        with lock:
            got.clear()
        sent = []
        period = 1.0 / rate_hz
        next_t = time.monotonic()
        k = 0
        stop = time.monotonic() + seconds
        while time.monotonic() < stop:
            next_t += period
            m = msgs[k % len(msgs)]
            t = time.time_ns()
            m.header.stamp.sec, m.header.stamp.nanosec = divmod(t, 1_000_000_000)
            pub.publish(m)
            sent.append(t)
            k += 1
            time.sleep(max(0.0, next_t - time.monotonic()))
        time.sleep(1.0)
        if proc.poll() is not None:
            raise SystemExit(f'{label}: died during the run ({proc.returncode})')
        with lock:
            lat = np.array([got[t] - t for t in sent if t in got]) / 1e6
        return {'sent': len(sent), 'received': int(lat.size), 'dropped': len(sent) - lat.size,
                'p50': float(np.median(lat)), 'p99': float(np.percentile(lat, 99)),
                'max': float(lat.max())}
    finally:
        ex.shutdown(timeout_sec=1.0)
        node.destroy_node()
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--seconds', type=float, default=30.0)
    ap.add_argument('--rate-hz', type=float, default=30.0)
    ap.add_argument('--threads', type=int, default=1, help='segmentation threads')
    ap.add_argument('--frames', type=int, default=200, help='distinct frames to cycle through')
    args = ap.parse_args()
    polar = frames(args.frames)
    rclpy.init()
    try:
        bin_dir = Path(sys.executable).parent
        perception = [str(bin_dir / 'us_perception'), '--ros-args', '--params-file',
                      str(ROOT / 'config' / 'us_perception.yaml'), '-p',
                      f'threads:={args.threads}']
        relay = [sys.executable, str(ROOT / 'benchmarks' / 'image_relay.py')]
        res = {'us_perception': measure(perception, polar, args.seconds, args.rate_hz, 'node'),
               'image relay (baseline)': measure(relay, polar, args.seconds, args.rate_hz,
                                                 'relay')}
    finally:
        rclpy.try_shutdown()
    print(f'{args.rate_hz:g} Hz input for {args.seconds:g} s, {args.frames} distinct 512 x 128 '
          f'frames; segmentation threads {args.threads}; ms from frame stamp to features')
    print(f'{"responder":<24}{"sent":>6}{"dropped":>8}{"p50":>8}{"p99":>8}{"max":>8}')
    for name, r in res.items():
        print(f'{name:<24}{r["sent"]:>6}{r["dropped"]:>8}{r["p50"]:8.2f}{r["p99"]:8.2f}'
              f'{r["max"]:8.2f}')
    p = res['us_perception']
    ok = p['p99'] <= 25.0 and p['dropped'] == 0
    print(f'verdict: p99 {p["p99"]:.2f} ms (target <= 25), {p["dropped"]} dropped (target 0): '
          f'{"PASS" if ok else "FAIL"}; perception adds '
          f'{p["p50"] - res["image relay (baseline)"]["p50"]:.2f} ms at the median')


if __name__ == '__main__':
    main()
