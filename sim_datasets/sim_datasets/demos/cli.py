"""demo_generator: write a simulated freehand demonstration corpus.

    demo_generator --scenario demo_paper --out build/demo_corpus [--sessions N] [--seed S]
                   [--workers 2]
"""

from __future__ import annotations

import argparse
import sys
import time

from sim_datasets.demos.corpus import generate_corpus
from sim_datasets.demos.params import DemoConfigError, load_scenario


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='demo_generator', description=__doc__.split('\n')[0])
    ap.add_argument('--scenario', default='demo_paper',
                    help='scenario name in sim_datasets/scenarios (demo_*.yaml) or a YAML path')
    ap.add_argument('--out', required=True, help='corpus directory to create')
    ap.add_argument('--sessions', type=int, default=None, help='default: as the scenario (268)')
    ap.add_argument('--seed', type=int, default=None, help='default: as the scenario')
    ap.add_argument('--workers', type=int, default=2)
    ap.add_argument('--no-progress', action='store_true')
    a = ap.parse_args(argv)
    try:
        cfg = load_scenario(a.scenario, sessions=a.sessions, seed=a.seed)
    except DemoConfigError as exc:
        print(f'demo_generator: {exc}', file=sys.stderr)
        return 2
    progress = None
    if not a.no_progress:
        from tqdm import tqdm

        def progress(it, total):
            return tqdm(it, total=total, unit='session', desc=cfg.name)
    t0 = time.monotonic()
    try:
        s = generate_corpus(cfg, a.out, workers=max(1, a.workers), progress=progress)
    except FileExistsError as exc:
        print(f'demo_generator: {exc}', file=sys.stderr)
        return 2
    c = s['counts']
    print(f'{cfg.name} (seed {cfg.seed}) -> {a.out}: {c["sessions"]} sessions, {c["frames"]} '
          f'frames, {c["moves"]} moves, {c["chunks"]} chunks in {time.monotonic() - t0:.0f} s')
    return 0


if __name__ == '__main__':
    sys.exit(main())
