"""Blind recovery at the paper's corpus size, for three ground truths (issue 5's +-0.01 claim).

    .venv/bin/python benchmarks/blind_recovery.py [--generate] [--sessions 268] [--workers 2]
                                                  [--scenarios demo_paper demo_flipped demo_yaw]
                                                  [--seed S]

For each scenario, a corpus of ``--sessions`` sessions (the paper's 268 by default; demo_paper
is ``build/demo_corpus``, the others ``build/demo_corpus_<scenario>``, with ``_seed<S>``
appended for a ``--seed`` other than the scenario's own; ``--generate`` writes a missing one
with demo_generator's code, 3-7 min each on 2 cores) goes through the whole blind analysis
(``dataset_tools.pipeline.analyze``: bags and mount.yaml only). The truth (corpus.yaml,
truth/*.json) is read afterwards, for scoring:

- latency within +-10 ms of the generator's image latency;
- the corrective axis and its sign;
- the dead band within +-0.01 of the operator's;
- rho (per chunk, gate-valid) within +-0.05 of the generator's truth rho;
- the dead band the same estimator gives on the generator's own labels (true dx and true
  rotation signs) within +-0.01 too, which separates estimator bias from perception and IMU
  error;
- for demo_paper at 268 sessions: the four counts (sessions, frames, moves, chunks), by the
  generator's truth and by the blind analysis, within +-10 % of the paper's. Writes
``results/blind_recovery.{md,json}``; exits 1 if any criterion fails.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ('demo_paper', 'demo_flipped', 'demo_yaw')
TOL = {'latency_ms': 10.0, 'dead_band': 0.01, 'rho': 0.05, 'counts_rel': 0.10}
PAPER_COUNTS = {'sessions': 268, 'frames': 45_902, 'moves': 1_818, 'chunks': 4_389}


def corpus_dir(scenario: str, seed: int | None) -> Path:
    name = 'demo_corpus' if scenario == 'demo_paper' else f'demo_corpus_{scenario}'
    return ROOT / 'build' / (name if seed is None else f'{name}_seed{seed}')


def _changed(old: dict, new: dict, where: str = '') -> list[str]:
    """Dotted keys whose values differ between two scenario documents."""
    out = []
    for k, v in new.items():
        if isinstance(v, dict) and isinstance(old.get(k), dict):
            out += _changed(old[k], v, f'{where}{k}.')
        elif old.get(k) != v:
            out.append(f'{where}{k}')
    return out


def ensure_corpus(scenario: str, sessions: int, workers: int, generate: bool,
                  seed: int | None) -> Path:
    from sim_datasets.demos import DemoConfig, generate_corpus, load_scenario

    cfg = load_scenario(scenario, sessions=sessions, seed=seed)
    out = corpus_dir(scenario, None if seed is None or seed == load_scenario(scenario).seed
                     else seed)
    if (out / 'corpus.yaml').is_file():
        doc = yaml.safe_load((out / 'corpus.yaml').read_text())
        got = (doc['counts']['sessions'], doc['scenario']['seed'])
        if got != (sessions, cfg.seed):
            raise SystemExit(f'{out}: has {got[0]} sessions of seed {got[1]}, not {sessions} of '
                             f'seed {cfg.seed}; remove it or change --sessions/--seed')
        diff = _changed(DemoConfig.from_dict(doc['scenario']).to_dict(), cfg.to_dict())
        if diff:
            raise SystemExit(f'{out}: generated from another {scenario} (differs in '
                             f'{", ".join(diff)}); remove it and pass --generate')
        return out
    if not generate:
        raise SystemExit(f'{out}: no corpus; pass --generate (or run demo_generator '
                         f'--scenario {scenario} --sessions {sessions} --out {out})')
    t0 = time.monotonic()
    generate_corpus(cfg, out, workers=workers)
    print(f'{scenario}: generated {sessions} sessions in {time.monotonic() - t0:.0f} s',
          flush=True)
    return out


def score(scenario: str, corpus: Path, workers: int) -> dict:
    from dataset_tools.pipeline import AnalysisConfig, analyze
    from dataset_tools.stats import dead_band_posterior
    from sim_datasets.demos import stats as truth_stats
    from sim_datasets.demos.params import AXES

    t0 = time.monotonic()
    res = analyze(corpus, None, AnalysisConfig(backend='onnx', workers=workers, progress=False))
    wall = time.monotonic() - t0
    doc = yaml.safe_load((corpus / 'corpus.yaml').read_text())
    op, timing = doc['scenario']['operator'], doc['scenario']['timing']
    truths = [json.loads(f.read_text()) for f in sorted((corpus / 'truth').glob('*.json'))]
    ax = op['corrective_axis']
    b = res.behaviour
    truth_label_db = dead_band_posterior(*truth_stats.move_labels(truths))
    row = {
        'scenario': scenario, 'seed': doc['scenario']['seed'], 'analysis_s': round(wall, 1),
        'counts': res.counts, 'counts_truth': doc['counts'],
        'latency_ms': res.latency_ms, 'latency_truth_ms': timing['latency_ms'],
        'axis': b.axis, 'sign': b.sign, 'axis_truth': ax, 'sign_truth': op['sign'],
        'rho': b.axes[AXES.index(ax)].rho,
        'rho_truth': doc['truth_summary']['spearman_chunk_valid'][ax],
        'dead_band': b.dead_band.dead_band, 'dead_band_ci': [b.dead_band.ci_low,
                                                            b.dead_band.ci_high],
        'dead_band_truth': op['dead_band'], 'dead_band_truth_labels': truth_label_db.dead_band,
    }
    row['pass'] = {
        'latency': abs(row['latency_ms'] - row['latency_truth_ms']) <= TOL['latency_ms'],
        'axis_sign': (row['axis'], row['sign']) == (ax, op['sign']),
        'dead_band': abs(row['dead_band'] - row['dead_band_truth']) <= TOL['dead_band'],
        'rho': abs(row['rho'] - row['rho_truth']) <= TOL['rho'],
        'dead_band_truth_labels': abs(row['dead_band_truth_labels'] - row['dead_band_truth'])
        <= TOL['dead_band'],
    }
    if scenario == 'demo_paper' and doc['counts']['sessions'] == PAPER_COUNTS['sessions']:
        row['pass']['paper_counts'] = all(
            abs(counts[k] - paper) <= TOL['counts_rel'] * paper
            for counts in (res.counts, doc['counts']) for k, paper in PAPER_COUNTS.items())
    return row


def markdown(rows: list[dict], sessions: int) -> str:
    lines = [f'# Blind recovery at {sessions} sessions per scenario', '',
             'Command: `.venv/bin/python benchmarks/blind_recovery.py --generate [--seed S]` '
             '(analysis: onnx backend, 2 workers). Truth in brackets; tolerances: latency '
             '+-10 ms, dead band +-0.01 (also on the true labels), rho +-0.05; demo_paper at '
             "268 sessions: the paper's four counts within +-10 % (truth and analysis).", '',
             '| scenario | seed | latency ms | axis, sign | dead band (90 % CI) | dead band on '
             'true labels | rho | moves | pass |', '|---|---|---|---|---|---|---|---|---|']
    for r in rows:
        ok = 'yes' if all(r['pass'].values()) else \
            'NO: ' + ', '.join(k for k, v in r['pass'].items() if not v)
        lines.append(
            f'| {r["scenario"]} | {r["seed"]} | {r["latency_ms"]:.1f} '
            f'[{r["latency_truth_ms"]:.0f}] | '
            f'{r["axis"]} {r["sign"]:+d} [{r["axis_truth"]} {r["sign_truth"]:+d}] | '
            f'{r["dead_band"]:.3f} ({r["dead_band_ci"][0]:.3f}-{r["dead_band_ci"][1]:.3f}) '
            f'[{r["dead_band_truth"]:.3f}] | {r["dead_band_truth_labels"]:.3f} | '
            f'{r["rho"]:.3f} [{r["rho_truth"]:.3f}] | {r["counts"]["moves"]} '
            f'[{r["counts_truth"]["moves"]}] | {ok} |')
    return '\n'.join(lines) + '\n'


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--scenarios', nargs='+', default=list(SCENARIOS))
    ap.add_argument('--sessions', type=int, default=268)
    ap.add_argument('--workers', type=int, default=2)
    ap.add_argument('--generate', action='store_true', help='write missing corpora first')
    ap.add_argument('--seed', type=int, default=None, help="default: each scenario's own")
    ap.add_argument('--results', default=str(ROOT / 'results' / 'blind_recovery'),
                    help='output stem (.md and .json)')
    a = ap.parse_args()
    rows = []
    for s in a.scenarios:
        corpus = ensure_corpus(s, a.sessions, a.workers, a.generate, a.seed)
        r = score(s, corpus, a.workers)
        rows.append(r)
        print(json.dumps(r), flush=True)
    md = markdown(rows, a.sessions)
    print(md)
    stem = Path(a.results)
    stem.parent.mkdir(parents=True, exist_ok=True)
    stem.with_suffix('.md').write_text(md)
    stem.with_suffix('.json').write_text(json.dumps(rows, indent=1) + '\n')
    return 0 if all(all(r['pass'].values()) for r in rows) else 1


if __name__ == '__main__':
    sys.exit(main())
