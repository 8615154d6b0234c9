#!/usr/bin/env python3
"""rus_bag write and read throughput on one core: a Sonologger-like session (200 Hz IMU,
10 Hz 512x128 mono8 frames and masks, 10 Hz features) of simulated seconds.

    .venv/bin/python benchmarks/bag_io.py [--seconds 60] [--compression zstd|lz4|none]

Reports MB/s of CDR payload and messages/s for BagWriter.write (serialize + write), and for
BagReader.messages (raw bytes) and BagMessage.message() (deserialized). The frames are speckle
noise (fresh random bytes each), so zstd gains nothing on them: its worst case; the masks
(zeros) compress to almost nothing.
"""

from __future__ import annotations

import argparse
import os
import random
import tempfile
import time
from pathlib import Path

from sensor_msgs.msg import Image, Imu

from rus_bag.reader import BagReader
from rus_bag.writer import BagWriter
from rus_interfaces.msg import ImageFeatures


def session(seconds: float):
    rng = random.Random(1)
    mask = bytes(512 * 128)
    for k in range(int(seconds * 200)):
        t = k * 5_000_000
        imu = Imu()
        imu.linear_acceleration.z = 9.81
        yield 'sonologger/imu', imu, t
        if k % 20 == 0:
            frame = rng.randbytes(512 * 128)
            yield 'us/image_raw', Image(height=512, width=128, encoding='mono8', step=128,
                                        data=frame), t
            yield 'us/mask', Image(height=512, width=128, encoding='mono8', step=128,
                                   data=mask), t
            yield 'us/features', ImageFeatures(area=0.1, valid=True), t


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seconds', type=float, default=60.0)
    parser.add_argument('--compression', default='zstd')
    args = parser.parse_args()
    items = list(session(args.seconds))
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / 'bench'
        t0 = time.perf_counter()
        with BagWriter(bag, compression=args.compression) as w:
            for topic, msg, t in items:
                w.write(topic, msg, t)
        write_s = time.perf_counter() - t0
        size = sum(p.stat().st_size for p in bag.iterdir())
        reader = BagReader(bag)
        t0 = time.perf_counter()
        payload = sum(len(m.data) for m in reader.messages())
        read_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        n = sum(1 for m in BagReader(bag).messages(['sonologger/imu']) if m.message())
        decode_s = time.perf_counter() - t0
    mb = payload / 1e6
    print(f'{len(items)} messages, {mb:.1f} MB CDR, {args.seconds:g} s of session, '
          f'{args.compression}: file {size / 1e6:.1f} MB')
    print(f'write  {mb / write_s:7.1f} MB/s  {len(items) / write_s:9.0f} msg/s  '
          f'({args.seconds / write_s:.0f}x real time)')
    print(f'read   {mb / read_s:7.1f} MB/s  {len(items) / read_s:9.0f} msg/s (raw)')
    print(f'decode {n / decode_s:9.0f} IMU msg/s (deserialized, topic filter)')
    print(f'cpu: {os.cpu_count()} cores')


if __name__ == '__main__':
    main()
