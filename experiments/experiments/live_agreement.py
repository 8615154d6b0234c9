"""The live graph agrees with the lockstep runner: the blind test's DIMC episodes, once more
through the live graph (every node its own process, the bridge over TCP to the FR5 emulator).

    python -m experiments.live_agreement [--seed 0] [--results results/blind_test]
                                         [--poses s0p1 s0p2 ...] [--tolerance-s 15]

Reads the poses file and the lockstep Table III that ``python -m experiments.blind_test table3
--seed S`` wrote (``poses_seed<S>.yaml``, ``table3_seed<S>.json``); for each pose runs the stack
``sim_monitoring_demo`` (scripts/run_nodes) with the arm at that pose, no syringe, and
monitor_console scoring the run from first contact for the same duration (``start_at:=contact``:
the lockstep episode's start of control; the same scorer, dataset_tools.episode). Per pose the
outcome (task-relevant view or not) must be the same, and the times to first view within
``--tolerance-s``. Writes ``live_agreement_seed<S>.{md,json}``; exits 1 if any pose disagrees.
One pose takes its duration plus about 20 s of start-up, in real time.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

from experiments.live import RUNNER, free_port_overrides
from sim_phantom import blind_poses as bp

ROOT = Path(__file__).resolve().parents[2]
TOLERANCE_S = 15.0


def run_live(pose: bp.BlindPose, duration_s: float, log_dir: Path) -> dict:
    """One live episode at ``pose``; monitor_console's summary (dataset_tools.episode's fields)."""
    summary = log_dir / 'summary.json'
    args = [sys.executable, str(RUNNER), '--stack', 'sim_monitoring_demo', '--until',
            'monitor_console', '--log-dir', str(log_dir),
            '-p', f'phantom_sim_monitoring:start_pose:={bp.spec(pose)}',
            '-p', 'monitor_console:fill_ml:=0.0', '-p', 'monitor_console:start_at:=contact',
            '-p', f'monitor_console:duration_s:={duration_s}',
            '-p', 'monitor_console:min_held_fraction:=0.0',
            '-p', f'monitor_console:summary_path:={summary}',
            *free_port_overrides('phantom_sim_monitoring')]
    t0 = time.monotonic()
    proc = subprocess.run(args, capture_output=True, text=True, timeout=duration_s + 240)
    if not summary.exists():
        raise RuntimeError(f'{pose.name}: no summary (exit {proc.returncode}); logs in '
                           f'{log_dir}\n{proc.stderr[-2000:]}')
    out = json.loads(summary.read_text())
    out['wall_s'] = round(time.monotonic() - t0, 1)
    return out


def compare(lockstep: dict, live: dict, tolerance_s: float) -> tuple[bool, str]:
    a, b = lockstep['success'], live['success']
    if a != b:
        return False, f'outcome differs (lockstep {a}, live {b})'
    if not a:
        return True, 'neither found the view'
    d = live['time_to_first_view_s'] - lockstep['time_to_first_view_s']
    if abs(d) > tolerance_s:
        return False, f'first view {d:+.1f} s apart (tolerance {tolerance_s:g} s)'
    return True, f'first view {d:+.1f} s apart'


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='python -m experiments.live_agreement',
                                 description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--seed', type=int, default=0)
    ap.add_argument('--results', default=str(ROOT / 'results' / 'blind_test'))
    ap.add_argument('--poses', nargs='*', help='only these poses (names in the poses file)')
    ap.add_argument('--tolerance-s', type=float, default=TOLERANCE_S)
    ap.add_argument('--logs', default=None, help="keep the runs' logs here")
    args = ap.parse_args(argv)
    res = Path(args.results)
    try:
        doc = yaml.safe_load((res / f'poses_seed{args.seed}.yaml').read_text())
        table = json.loads((res / f'table3_seed{args.seed}.json').read_text())
    except OSError as exc:
        print(f'{exc}: run python -m experiments.blind_test table3 --seed {args.seed} first',
              file=sys.stderr)
        return 2
    poses = [bp.from_dict(p) for p in doc['poses']]
    if args.poses:
        unknown = set(args.poses) - {p.name for p in poses}
        if unknown:
            print(f'unknown poses {sorted(unknown)}', file=sys.stderr)
            return 2
        poses = [p for p in poses if p.name in args.poses]
    logs = Path(args.logs) if args.logs else Path(tempfile.mkdtemp(prefix='live_agreement_'))
    rows, ok_all = [], True
    for pose in poses:
        lock = table['episodes'][f'{pose.name}_dimc']
        duration = float(lock['duration_s'])
        live = run_live(pose, duration, logs / pose.name)
        ok, why = compare(lock, live, args.tolerance_s)
        ok_all &= ok
        rows.append({'pose': pose.name, 'agree': ok, 'why': why,
                     'lockstep': {k: lock[k] for k in ('success', 'time_to_first_view_s',
                                                       'held_s', 'force_peak_n')},
                     'live': {k: live.get(k) for k in ('success', 'time_to_first_view_s',
                                                       'held_s', 'force_peak_n',
                                                       'supervisor_reasons', 'wall_s')}})
        print(f'{pose.name}: {"agree" if ok else "DISAGREE"} ({why})', flush=True)
    stem = res / f'live_agreement_seed{args.seed}'
    stem.with_suffix('.json').write_text(json.dumps({'tolerance_s': args.tolerance_s,
                                                     'rows': rows}, indent=1), encoding='utf-8')
    lines = [f'# Live graph vs lockstep: the seed-{args.seed} blind poses under DIMC', '',
             f'Regenerate: `python -m experiments.live_agreement --seed {args.seed}` (after '
             f'`python -m experiments.blind_test table3 --seed {args.seed}`)', '',
             f'Same outcome per pose, and times to first view within {args.tolerance_s:g} s.',
             '', '| pose | agree | lockstep first view [s] | live first view [s] | '
             'lockstep held [s] | live held [s] | live peak [N] | live supervisor events |',
             '|---|---|---|---|---|---|---|---|']
    for r in rows:
        a, b = r['lockstep'], r['live']
        ev = ', '.join(f'{k} {v}' for k, v in sorted((b['supervisor_reasons'] or {}).items()))
        lines.append(f'| {r["pose"]} | {"yes" if r["agree"] else "NO: " + r["why"]} | '
                     f'{_num(a["time_to_first_view_s"])} | {_num(b["time_to_first_view_s"])} | '
                     f'{a["held_s"]:.1f} | {_num(b["held_s"])} | {_num(b["force_peak_n"], 2)} | '
                     f'{ev or "-"} |')
    stem.with_suffix('.md').write_text('\n'.join(lines) + '\n', encoding='utf-8')
    print(stem.with_suffix('.md').read_text())
    return 0 if ok_all else 1


def _num(v, digits: int = 1) -> str:
    return '-' if v is None else f'{v:.{digits}f}'


if __name__ == '__main__':
    sys.exit(main())
