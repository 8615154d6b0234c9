"""Frames per second of the synthetic B-mode synthesizer on one core.

Renders N frames (128 beams x 512 samples) of a realistic scan: the probe pressed 2 mm into the
phantom at 2 N, stepping 1 mm and rocking up to 0.2 deg over a lumen of 8 mm radius and 40 mm
length, so every frame is a new pose (no geometry cache hit). Side by side: the speckle and noise
generation alone and the pose-dependent geometry (echo map, attenuation, mask) alone, each with
its time as a fraction of the full render's (t/t_render).
A second row renders the same pose repeatedly (the geometry cache hits, as while the robot holds).
The process pins itself to one CPU.

    .venv/bin/python benchmarks/synth_fps.py [--frames 500]
"""

from __future__ import annotations

import argparse
import math
import os
import time
from collections.abc import Callable

import numpy as np

from sim_phantom.ultrasound import BModeSynthesizer, ConvexProbe, UsScene


def scenes(n: int) -> list[UsScene]:
    out = []
    for i in range(n):
        a = math.radians(0.2 * math.sin(i / 10.0))
        T = np.eye(4)
        T[:3, :3] = np.diag([1.0, -1.0, -1.0]) @ np.array(
            [[math.cos(a), 0.0, math.sin(a)], [0.0, 1.0, 0.0], [-math.sin(a), 0.0, math.cos(a)]])
        T[:3, 3] = (0.001 * (i % 20) - 0.01, 0.0, -0.002)
        out.append(UsScene(T, 0.0, np.array([0.0, 0.0, -0.04]), np.array([0.008, 0.02, 0.008]),
                           2.0, t_ns=i * 100_000_000))
    return out


def rate(fn: Callable[[int], object], n: int) -> float:
    fn(0)                                    # warm up (allocations, first-call paths)
    t0 = time.perf_counter()
    for i in range(n):
        fn(i)
    return n / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--frames', type=int, default=500)
    args = ap.parse_args()
    if hasattr(os, 'sched_setaffinity'):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    probe = ConvexProbe()
    synth = BModeSynthesizer(probe, seed=0)
    sc = scenes(args.frames)

    full = rate(lambda i: synth.render(sc[i], i), args.frames)
    static = rate(lambda i: synth.render(sc[0], i), args.frames)
    speckle = rate(synth.speckle, args.frames)

    def geometry(i: int) -> object:
        synth._geom_key = None               # benchmark only: force the pose path
        return synth._geometry(sc[i])
    geom = rate(geometry, args.frames)

    print(f'{probe.beams} beams x {probe.samples} samples, {args.frames} frames, one core '
          f'(target >= 100 frames/s)')
    print(f'{"case":<44} {"frames/s":>9} {"ms/frame":>9} {"t/t_render":>10}')
    rows = (('render, new pose every frame', full), ('render, same pose (geometry cached)', static),
            ('speckle + noise alone (baseline)', speckle), ('geometry + mask alone', geom))
    for name, r in rows:
        print(f'{name:<44} {r:9.1f} {1e3 / r:9.2f} {full / r:10.2f}')


if __name__ == '__main__':
    main()
