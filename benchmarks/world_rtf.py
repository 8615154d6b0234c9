"""Real-time factor of the simulated hardware on one core.

Measures world time per wall time for (1) a bare ``mj_step`` loop on the force bench (the
baseline), (2) ``World.step`` (physics + phantom mechanics + a 1 kHz F/T sample with noise) and
(3) the emulator's control step as phantom_sim runs it (controller tick: servo interpolation,
kinematics, then the world step). The process pins itself to one CPU.

    .venv/bin/python benchmarks/world_rtf.py [--seconds 20] [--scene force_bench]
"""

from __future__ import annotations

import argparse
import os
import time

import mujoco

from fr5_emulator.controller import Fr5Controller
from fr5_emulator.server import Fr5Emulator
from sim_phantom.world import DT_S, World, WorldConfig, load_model


def rtf(step, sim_s: float) -> float:
    n = int(sim_s / DT_S)
    t0 = time.perf_counter()
    for _ in range(n):
        step()
    return sim_s / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--seconds', type=float, default=20.0, help='simulated seconds per case')
    ap.add_argument('--scene', default='force_bench')
    args = ap.parse_args()
    if hasattr(os, 'sched_setaffinity'):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})

    m = load_model(args.scene)
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key('home').id)
    bare = rtf(lambda: mujoco.mj_step(m, d), args.seconds)

    w = World(WorldConfig(scene=args.scene))
    world = rtf(lambda: w.step(DT_S), args.seconds)

    w2 = World(WorldConfig(scene=args.scene))
    ctrl = Fr5Controller(w2)
    emu = Fr5Emulator(ctrl, w2, own_clock=False)   # not started: no sockets, only the tick
    t = [0]

    def tick() -> None:
        t[0] += int(DT_S * 1e9)
        emu.tick(t[0], DT_S)
    full = rtf(tick, args.seconds)

    print(f'scene {args.scene}, {args.seconds:g} s simulated per case, 1 kHz, one core')
    print(f'{"case":<40} {"RTF":>8} {"us/step":>9} {"vs bare":>8}')
    for name, r in (('bare mj_step (baseline)', bare), ('World.step (physics + F/T)', world),
                    ('emulator tick + World.step (phantom_sim)', full)):
        print(f'{name:<40} {r:8.1f} {1e6 * DT_S / r:9.1f} {r / bare:8.2f}')
    print(f'headroom of phantom_sim over real time: {full:.1f}x '
          f'({"OK" if full > 1.0 else "TOO SLOW"})')


if __name__ == '__main__':
    main()
