"""Throughput of the Sonologger IMU stream core on one core, against a bare-decode baseline.

Rows, each in samples per second and as a multiple of the board's 200 Hz:

- **baseline**: ``struct.unpack_from`` of every frame at known offsets (no sync search, no CRC);
- **parser, clean**: :class:`FrameParser` on the clean stream fed in 64-byte reads;
- **parser, faults**: the same with 5 % of frames each corrupted, truncated, preceded by garbage,
  shuffled, duplicated or dropped (the emulator's fault injector);
- **pipeline**: parser + host-clock mapping + imufusion (everything the reader thread does per
  sample except building and publishing the ROS message).

No pass/fail verdict. The process pins itself to one CPU.

    .venv/bin/python benchmarks/imu_parser.py [--samples 20000]
"""

from __future__ import annotations

import argparse
import os
import struct
import time

import numpy as np

from sonologger_driver.board_emulator import BoardModel, EmulatorConfig, Faults, MotionModel
from sonologger_driver.imu import ImuPipeline
from sonologger_driver.protocol import FRAME_LEN, FrameParser


def _rate(fn, n: int) -> float:
    t = time.perf_counter()
    fn()
    return n / (time.perf_counter() - t)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--samples', type=int, default=20000)
    ap.add_argument('--chunk', type=int, default=64, help='bytes per read')
    a = ap.parse_args()
    if hasattr(os, 'sched_setaffinity'):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    rng = np.random.default_rng(0)
    board = BoardModel(EmulatorConfig(motion=MotionModel(profile='rock')), rng)
    clean = b''.join(board.frame(k) for k in range(a.samples))
    faults = Faults(corrupt=0.05, truncate=0.05, garbage=0.05, shuffle=0.05, duplicate=0.05,
                    drop=0.05)
    faulty = b''.join(faults.apply(board.frame(k), rng) for k in range(a.samples))
    chunks = [clean[i:i + a.chunk] for i in range(0, len(clean), a.chunk)]
    fchunks = [faulty[i:i + a.chunk] for i in range(0, len(faulty), a.chunk)]
    unpack = struct.Struct('<BHI3h3hH').unpack_from

    def baseline() -> None:
        for off in range(0, len(clean), FRAME_LEN):
            unpack(clean, off + 2)

    def parse(parts):
        def run() -> None:
            p = FrameParser()
            for c in parts:
                p.feed(c)
            run.stats = p.stats
        return run

    def pipeline() -> None:
        pipe = ImuPipeline()
        t = 10 ** 12
        for i, c in enumerate(chunks):
            pipe.feed(c, t + i * 1_400_000)

    base = _rate(baseline, a.samples)
    rows = [('baseline (struct only)', base)]
    rows.append(('parser, clean', _rate(parse(chunks), a.samples)))
    faulted = parse(fchunks)
    rows.append(('parser, 5 % faults x6', _rate(faulted, a.samples)))
    rows.append(('pipeline (parse+clock+fusion)', _rate(pipeline, a.samples)))
    print(f'{a.samples} samples, {a.chunk}-byte reads, one core')
    print(f'{"":32s}{"samples/s":>12s}{"x 200 Hz":>10s}{"t/t_base":>10s}')
    for name, r in rows:
        print(f'{name:32s}{r:12.0f}{r / 200.0:10.0f}{base / r:10.1f}')
    s = faulted.stats
    print(f'faulted stream: {s.samples} samples out, crc_errors {s.crc_errors}, resyncs '
          f'{s.resyncs}, discarded {s.discarded_bytes} B, gaps {s.seq_gaps} '
          f'({s.lost_frames} lost), duplicates {s.duplicates}, out of order {s.out_of_order}')


if __name__ == '__main__':
    main()
