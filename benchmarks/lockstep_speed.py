"""The lockstep runner's speed, images and segmentation included, and the blind test's wall time.

    .venv/bin/python benchmarks/lockstep_speed.py [--episode-s 120] [--blind] [--workers 2]

1. One DIMC episode from pose2 (``--episode-s`` of control after the approach), in this process:
   simulated time / wall time (the multiple of real time), and where the wall time goes, per
   stage of the loop (LockstepRig.stage_s): physics (1 kHz MuJoCo world + the emulator's servo
   interpolation), servo (the bridge's ServoCart shaping into the emulator: its IK), state (the
   bridge's conversions, gravity compensation, admittance, supervisor: every 8 ms), synth
   (B-mode frames, 10 Hz), perception (scan conversion, gate, U-Net in ONNX Runtime, features),
   commander (DIMC), bag (building and writing the live graph's messages into MCAP).
   Baseline, run side by side: the world alone (World.step at 1 kHz from the same pose, no
   stack, no frames) for as long, as a multiple of real time; the ratio says what the stack and
   the images cost on top of the physics.
2. With ``--blind``: the 14-episode blind test (seed 0, 7 poses x DIMC and static, 120 s each)
   on ``--workers`` processes, against the target of 90 s on this 2-core machine (about 19x real
   time), the baseline being real time (14 x 120 s = 1680 s).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

TARGET_S = 90.0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--episode-s', type=float, default=120.0)
    ap.add_argument('--blind', action='store_true')
    ap.add_argument('--workers', type=int, default=2)
    args = ap.parse_args()
    from experiments import blind_test as bt
    from sim_phantom import blind_poses as bp
    with tempfile.TemporaryDirectory() as tmp:
        os.chdir(tmp)                     # MuJoCo writes MUJOCO_LOG.TXT into the cwd
        spec = bt.EpisodeSpec(0, bp.to_dict(bp.get('pose2')), 'dimc', args.episode_s,
                              str(Path(tmp) / 'episode'), frames=False)
        r = bt.run_episode(spec)
        sim_s = r.approach_s + args.episode_s
        print(f'one DIMC episode (pose2): {sim_s:.1f} s simulated in {r.wall_s:.1f} s wall = '
              f'{sim_s / r.wall_s:.2f}x real time (view at '
              f'{r.score["time_to_first_view_s"]} s)')
        from sim_phantom.world import DT_S, World, WorldConfig
        world = World(WorldConfig(scene='bladder_phantom', start_pose=bp.get('pose2')))
        steps = int(round(sim_s / DT_S))
        t0 = time.perf_counter()
        for _ in range(steps):
            world.step(DT_S)
        bare = time.perf_counter() - t0
        print(f'  baseline, the world alone: {sim_s:.1f} s in {bare:.1f} s = '
              f'{sim_s / bare:.2f}x real time; the episode runs at {bare / r.wall_s:.2f} of it')
        total = sum(r.stages_s.values())
        print(f'  stages ({total:.1f} s of {r.wall_s:.1f} s; the rest: setup, scoring the bag)')
        for k, v in sorted(r.stages_s.items(), key=lambda kv: -kv[1]):
            print(f'  {k:>11}: {v:6.2f} s  {100 * v / r.wall_s:5.1f} %  '
                  f'{1e3 * v / sim_s:6.1f} ms per simulated s')
        if args.blind:
            t0 = time.perf_counter()
            poses = bt.draw_poses(0, 7)
            specs = [bt.EpisodeSpec(0, p, c, 120.0, str(Path(tmp) / 'blind' / f'{p["name"]}_{c}'),
                                    frames=False) for p in poses for c in bt.CONDITIONS]
            results = bt.run_specs(specs, args.workers, None)
            wall = time.perf_counter() - t0
            sim = sum(x.approach_s + x.spec.duration_s for x in results)
            print(f'blind test, 14 episodes on {args.workers} workers: {wall:.0f} s wall for '
                  f'{sim:.0f} s simulated = {sim / wall:.1f}x real time; target {TARGET_S:g} s '
                  f'(ratio {wall / TARGET_S:.2f}); real time {14 * 120} s (ratio '
                  f'{wall / (14 * 120):.2f})')
    return 0


if __name__ == '__main__':
    sys.exit(main())
