"""Per-stage cost of perception per frame, ONNX Runtime against eager torch (same network and
weights) and the classical baseline, side by side; then the per-frame cost of synthesizer +
perception in one process, which sets how fast the lockstep experiments can run.

Stages: scan conversion (cv2.remap), coupling gate, segmentation (inference + threshold),
features (connected components, moments, gates). Frames: held-out synthetic frames (all coupled,
so every frame is segmented). Each backend runs the same frames; medians and p99 per stage.

    .venv/bin/python benchmarks/perception_stages.py [--frames 300] [--threads 1 2]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from sim_phantom.ultrasound import training_scenes as scenes
from us_perception.geometry import ScanConverter
from us_perception.pipeline import PerceptionPipeline, PipelineConfig
from us_perception.segmenters import make_segmenter

STAGES = ('convert_s', 'coupling_s', 'segment_s', 'features_s')


def frames(n: int) -> list[np.ndarray]:
    out = []
    i = 0
    while len(out) < n:
        batch = [s for s in scenes.render('test', i, 50) if s.coupled]
        out += [s.polar for s in batch]
        i += 50
    return out[:n]


def run(backend: str, threads: int, polar: list[np.ndarray]) -> dict[str, np.ndarray]:
    conv = ScanConverter()
    seg = make_segmenter(backend, threads=threads, shape=conv.sector_shape,
                         sector_mask=conv.sector)
    pipe = PerceptionPipeline(PipelineConfig(), seg)
    for p in polar[:10]:
        pipe.process(p)                      # warm up (allocations, first inference)
    t = {s: [] for s in STAGES}
    t['total_s'] = []
    for p in polar:
        r = pipe.process(p).times
        for s in STAGES:
            t[s].append(getattr(r, s))
        t['total_s'].append(r.total_s)
    return {k: 1e3 * np.asarray(v) for k, v in t.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--frames', type=int, default=300)
    ap.add_argument('--threads', type=int, nargs='+', default=[1, 2])
    args = ap.parse_args()
    polar = frames(args.frames)
    print(f'{len(polar)} coupled held-out frames (512 x 128 polar -> 192 x 256 sector); '
          f'ms per frame, median (p99)')
    cols = ('convert', 'coupling', 'segment', 'features', 'total')
    for threads in args.threads:
        res = {b: run(b, threads, polar) for b in ('onnx', 'torch', 'classical')}
        print(f'\n{threads} thread(s):')
        print(f'{"backend":<10}' + ''.join(f'{c:>17}' for c in cols))
        for b, t in res.items():
            cells = ''.join(f'{np.median(t[k]):8.2f} ({np.percentile(t[k], 99):6.2f})'
                            for k in (*STAGES, 'total_s'))
            print(f'{b:<10}{cells}')
        ratio = np.median(res['torch']['segment_s']) / np.median(res['onnx']['segment_s'])
        tot = np.median(res['torch']['total_s']) / np.median(res['onnx']['total_s'])
        print(f'torch / onnx: segmentation {ratio:.2f}x, whole frame {tot:.2f}x')

    # Synthesizer + perception in one process on one core: the lockstep experiments' frame cost.
    if hasattr(os, 'sched_setaffinity'):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    from sim_phantom.ultrasound import BModeSynthesizer, ConvexProbe
    synth = BModeSynthesizer(ConvexProbe(), seed=3)
    conv = ScanConverter()
    pipe = PerceptionPipeline(PipelineConfig(), make_segmenter(
        'onnx', threads=1, shape=conv.sector_shape, sector_mask=conv.sector))
    specs = [scenes.draw_spec('test', i) for i in range(args.frames)]
    scs = [scenes.scene_of(s) for s in specs]
    t_synth, t_perc = [], []
    for i, sc in enumerate(scs):
        t0 = time.perf_counter()
        f = synth.render(sc, i)
        polar = np.ascontiguousarray(f.polar.T)
        t1 = time.perf_counter()
        pipe.process(polar)
        t2 = time.perf_counter()
        t_synth.append(t1 - t0)
        t_perc.append(t2 - t1)
    per = 1e3 * (np.median(t_synth) + np.median(t_perc))
    episode = 120.0 * 10 * per / 1e3
    print(f'\none core, new pose every frame: synthesizer {1e3 * np.median(t_synth):.2f} ms + '
          f'perception (onnx, 1 thread) {1e3 * np.median(t_perc):.2f} ms = {per:.2f} ms per '
          f'frame ({1e3 / per:.0f} frames/s)')
    print(f'a 120 s episode at 10 Hz (1200 frames): {episode:.1f} s of frames; 14 episodes: '
          f'{14 * episode / 60:.1f} min (one core; two episodes run in parallel on 2 cores)')


if __name__ == '__main__':
    main()
