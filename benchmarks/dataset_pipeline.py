"""Benchmark: a demonstration corpus through the whole dataset_tools pipeline, at 1x and 4x.

    .venv/bin/python benchmarks/dataset_pipeline.py [CORPUS] [--workers 2] [--backend onnx]
                                                    [--scales 1 4] [--generate N]

4x lists the same sessions four times (under new ids), so no extra disk is needed and the
per-session work is identical: wall time should scale ~4x and peak memory stay flat. Each scale
runs in a fresh interpreter; peak RSS is ``resource.getrusage`` of that process (the parent:
pool, reduction, statistics, figures) and of its children (the largest worker). ``--generate N``
first writes a synthetic corpus of N full-length sessions (dataset_tools.synthetic; 268 gives
the paper's ~45,900 frames) when CORPUS does not exist. Target: <= 60 s at 1x on 2 cores.
Prints numbers; asserts nothing.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_CORPUS = ROOT / 'build' / 'demo_corpus'


def run_one(corpus: str, repeat: int, workers: int, backend: str) -> None:
    from dataset_tools.pipeline import AnalysisConfig, analyze, session_refs

    refs = session_refs(corpus, repeat)
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        res = analyze(corpus, out, AnalysisConfig(backend=backend, workers=workers,
                                                  progress=False), sessions=refs)
        wall = time.perf_counter() - t0
    me = resource.getrusage(resource.RUSAGE_SELF)
    ch = resource.getrusage(resource.RUSAGE_CHILDREN)
    b = res.behaviour
    print(json.dumps({
        'repeat': repeat, 'wall_s': wall, 'cpu_s': me.ru_utime + me.ru_stime + ch.ru_utime
        + ch.ru_stime, 'parent_rss_mb': me.ru_maxrss / 1024, 'worker_rss_mb': ch.ru_maxrss / 1024,
        'counts': res.counts, 'latency_ms': res.latency_ms,
        'axis': b.axis if b else None, 'sign': b.sign if b else None,
        'dead_band': b.dead_band.dead_band if b else None,
        'rho': [a.rho for a in b.axes] if b else None}))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('corpus', nargs='?', default=str(DEFAULT_CORPUS))
    ap.add_argument('--workers', type=int, default=2)
    ap.add_argument('--backend', default='onnx')
    ap.add_argument('--scales', type=int, nargs='+', default=[1, 4])
    ap.add_argument('--generate', type=int, default=0, metavar='N',
                    help='write a synthetic corpus of N sessions first if CORPUS is missing')
    ap.add_argument('--run-one', type=int, default=0, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.run_one:
        run_one(args.corpus, args.run_one, args.workers, args.backend)
        return 0
    corpus = Path(args.corpus)
    if not (corpus / 'sessions').is_dir():
        if not args.generate:
            print(f'{corpus}: no corpus (make one with demo_generator, or pass --generate 268)')
            return 2
        from dataset_tools.synthetic import SynthParams, write_corpus
        t0 = time.perf_counter()
        write_corpus(corpus, SynthParams(session_s=17.2, seed=5), sessions=args.generate)
        print(f'generated {args.generate} synthetic sessions in {time.perf_counter() - t0:.0f} s')
    rows = []
    for k in args.scales:
        out = subprocess.run([sys.executable, __file__, str(corpus), '--run-one', str(k),
                              '--workers', str(args.workers), '--backend', args.backend],
                             capture_output=True, text=True, check=True)
        r = json.loads(out.stdout.strip().splitlines()[-1])
        rows.append(r)
        c = r['counts']
        print(f'{k}x: {c["sessions"]} sessions, {c["frames"]} frames, {c["moves"]} moves, '
              f'{c["chunks"]} chunks: wall {r["wall_s"]:.1f} s (cpu {r["cpu_s"]:.1f} s), '
              f'peak RSS parent {r["parent_rss_mb"]:.0f} MB, worker {r["worker_rss_mb"]:.0f} MB;'
              f' latency {r["latency_ms"]:.1f} ms, axis {r["axis"]} sign {r["sign"]}, '
              f'dead band {r["dead_band"] if r["dead_band"] is None else round(r["dead_band"], 3)}')
    if len(rows) > 1:
        a, b = rows[0], rows[-1]
        print(f'{b["repeat"]}x / {a["repeat"]}x: wall {b["wall_s"] / a["wall_s"]:.2f}, '
              f'parent RSS {b["parent_rss_mb"] / a["parent_rss_mb"]:.2f}, '
              f'worker RSS {b["worker_rss_mb"] / a["worker_rss_mb"]:.2f}')
    print(f'backend {args.backend}, {args.workers} workers; target <= 60 s at 1x')
    return 0


if __name__ == '__main__':
    sys.exit(main())
