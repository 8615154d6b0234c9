"""rus_dataset: the demonstration pipeline on the command line (a thin layer over the library).

    rus_dataset analyze CORPUS_DIR [--out results/] [--workers 2] [--backend onnx|classical]
                        [--latency-ms MS] [--dimc PATH] [--cluster ADDRESS] [--work-dir DIR]
    rus_dataset latency CORPUS_DIR [--workers 2] [--cluster ADDRESS]  # stage 1: pooled latency
    rus_dataset segment BAG_DIR --mount CORPUS/mount.yaml # stills, moves and chunk labels
    rus_dataset stats CHUNKS_CSV                          # Fig. 2g statistics from chunks.csv
    rus_dataset score EPISODE [--start-s S | --start-ns NS] [--duration-s D] [--json]
                                                          # one control episode (episode.py)

Exit codes: 0 done (for score: the episode was scored, whether it succeeded or not); 1 the run
produced no result, said in one line: no latency estimate (latency), too few target-present
chunks for statistics (analyze, stats), no IMU samples to segment (segment); 2 bad arguments or
an unusable input or output, said in one line naming it: no sessions/, bad mount.yaml, no bag
or not one, a malformed CSV, no features, an --out that is a file, a --dimc that is a
directory, a missing --work-dir (analyze checks every path it will write before any work, so
nothing is written or overwritten then).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
from collections import Counter
from pathlib import Path
from typing import TYPE_CHECKING

import yaml

if TYPE_CHECKING:
    from dataset_tools.episode import EpisodeScore


EXIT_NO_RESULT = 1
EXIT_BAD_INPUT = 2


def _no_result(command: str, reason: str) -> int:
    print(f'rus_dataset {command}: {reason}', file=sys.stderr)
    return EXIT_NO_RESULT


def _config(args: argparse.Namespace):
    from dataset_tools.pipeline import AnalysisConfig
    return AnalysisConfig(backend=args.backend, model_path=args.model, workers=args.workers,
                          latency_ms=getattr(args, 'latency_ms', None),
                          progress=not args.no_progress, cluster=args.cluster,
                          work_dir=str(args.work_dir.resolve()) if args.work_dir else None)


def _analyze(args: argparse.Namespace) -> int:
    from dataset_tools.pipeline import analyze
    res = analyze(args.corpus, args.out, _config(args), dimc_path=args.dimc)
    c = res.counts
    print(f'latency {res.latency_ms:.1f} ms; {c["sessions"]} sessions '
          f'({c["sessions_skipped"]} skipped, {c["sessions_truncated"]} truncated), '
          f'{c["frames"]} frames, {c["moves"]} moves, {c["chunks"]} chunks')
    if res.behaviour is None:
        return _no_result('analyze', f'too few target-present chunks for statistics '
                                     f'({c["target_chunks"]}); the tables are in {args.out}')
    b = res.behaviour
    print('rho ' + ', '.join(f'{a.axis} {a.rho:+.3f}' for a in b.axes)
          + f'; axis {b.axis}, sign {b.sign:+d}, dead band {b.dead_band.dead_band:.3f}')
    print(f'wrote {args.out}')
    return 0


def _latency(args: argparse.Namespace) -> int:
    from dataset_tools import paths
    from dataset_tools.corpus import load_mount
    from dataset_tools.latency import PooledCurve
    from dataset_tools.pipeline import _map, _stage1_task, session_refs
    from rus_common.executor import make_executor
    config = _config(args)
    r_ps = load_mount(args.corpus)
    refs = session_refs(args.corpus)
    paths.work_dir(config.work_dir)
    pooled = PooledCurve(config.latency.lags_ms)
    no_curve: Counter[str] = Counter()
    with make_executor(config.cluster, config.workers) as ex, \
            tempfile.TemporaryDirectory(prefix='rus_dataset_', dir=config.work_dir) as tmp:
        tasks = [(ref, r_ps, config, Path(tmp)) for ref in refs]
        for s1 in _map(_stage1_task, tasks, ex, 'latency', config.progress):
            if s1.curve is not None and s1.report.used:
                pooled.add(s1.curve)
                print(f'{s1.report.session}: peak {s1.curve.peak_ms:.1f} ms '
                      f'({s1.curve.n} frame pairs)')
            elif not s1.report.used:
                print(f'{s1.report.session}: skipped ({s1.report.reason})')
                no_curve[s1.report.reason.split(':')[0]] += 1
            else:
                no_curve['too few frame pairs'] += 1
    if not pooled.sessions:
        why = ', '.join(f'{n} {k}' for k, n in no_curve.items()) or 'the corpus lists none'
        return _no_result('latency', f'no latency estimate: none of the {len(refs)} '
                                     f'session(s) gave a latency curve ({why})')
    print(f'pooled latency {pooled.curve.peak_ms:.1f} ms over {pooled.sessions} sessions')
    return 0


def _segment(args: argparse.Namespace) -> int:
    from dataset_tools.corpus import load_mount, read_session
    from dataset_tools.segmentation import segment
    mount = Path(args.mount)
    r_ps = load_mount(mount.parent if mount.name == 'mount.yaml' else mount)
    data = read_session(args.bag)
    info = data.info
    seg = segment(data.imu, r_ps)
    if not math.isfinite(seg.gyro_thr):          # segment() had too few samples to run
        damage = f', {info.corrupt_chunks} damaged chunk(s) skipped' if info.corrupt_chunks \
            else (', the bag is cut or damaged' if info.truncated or info.error else '')
        return _no_result('segment', f'{args.bag}: no IMU samples to segment '
                                     f'({data.imu.t_ns.size} read from {info.messages} '
                                     f'messages{damage})')
    if info.truncated or info.error:
        print(f'read {info.messages} messages; {info.error}', file=sys.stderr)
    print(f'{len(seg.stills)} stills, {len(seg.moves)} moves, {len(seg.chunks)} chunks '
          f'(gyro threshold {seg.gyro_thr:.4f} rad/s, accel {seg.accel_thr:.3f} m/s^2)')
    t0 = int(data.imu.t_ns[0]) if data.imu.t_ns.size else 0
    for m in seg.moves:
        th = ' '.join(f'{v:+7.2f}' for v in m.theta_deg)
        print(f'move {m.index:3d} {(m.onset_ns - t0) * 1e-9:8.3f} s  {m.duration_s:5.2f} s  '
              f'theta [{th}] deg  {m.reason or "accepted"}')
    return 0


def _stats(args: argparse.Namespace) -> int:
    from dataset_tools.stats import MIN_TARGET_CHUNKS, behaviour, load_chunk_table
    theta, dx = load_chunk_table(args.chunks)
    if dx.size < MIN_TARGET_CHUNKS:
        return _no_result('stats', f'too few target-present chunks for statistics in '
                                   f'{args.chunks} ({dx.size}; needs {MIN_TARGET_CHUNKS})')
    b = behaviour(theta, dx)
    doc = {'n': b.n, 'rho': {a.axis: round(a.rho, 4) for a in b.axes}, 'axis': b.axis,
           'sign': b.sign, 'dead_band': round(b.dead_band.dead_band, 4),
           'bins': [{'lo': x.lo, 'hi': x.hi if math.isfinite(x.hi) else 'inf', 'n': x.n,
                     'fraction': round(x.fraction, 4) if x.n else None} for x in b.bins]}
    print(yaml.safe_dump(doc, sort_keys=False), end='')
    return 0


def _score_lines(path: Path, sc: EpisodeScore) -> list[str]:
    out = [f'{path} ({sc.source}): start of control {sc.start_offset_s:.3f} s after the first '
           f'message (from {sc.start_from}), {sc.duration_s:.1f} s, {sc.frames} frames']
    if sc.bag_truncated or sc.bag_error:
        out.append(f'bag {"truncated" if sc.bag_truncated else "read"}: {sc.bag_messages} '
                   f'messages read; {sc.bag_error}')
    if sc.success:
        out.append(f'view: task-relevant at {sc.time_to_first_view_s:.2f} s, held '
                   f'{sc.held_s:.1f} s ({sc.held_fraction_after_first_view:.0%} of the time '
                   'after the first view)')
    else:
        out.append('view: never task-relevant')
    if sc.force_mean_n is not None:
        out.append(f'force ({sc.force_source}) in contact from {sc.contact_at_s:.2f} s: mean '
                   f'{sc.force_mean_n:.2f} N, SD {sc.force_sd_n:.2f} N, peak '
                   f'{sc.force_peak_n:.2f} N at {sc.force_peak_at_s:.2f} s')
    if sc.time_above_4_5_n_s is not None:
        out.append(f'force >= 4.5 N {sc.time_above_4_5_n_s:.2f} s, >= 5 N '
                   f'{sc.time_above_5_n_s:.2f} s; {sc.force_gaps} gaps '
                   f'({sc.force_unknown_s:.2f} s unknown)')
    else:
        out.append('force: no samples')
    if sc.source != 'csv':             # the CSV format carries no supervisor state
        ev = ', '.join(f'{k} {v}' for k, v in sc.supervisor_events.items()) or 'none'
        why = ', '.join(f'{k} {v}' for k, v in sc.supervisor_reasons.items())
        out.append(f'supervisor events: {ev}{f" ({why})" if why else ""}; forced retreats '
                   f'{sc.forced_retreats}')
    if sc.dimc_mode_end is not None:
        out.append(f'dimc: {sc.dimc_mode_end} at the end, {sc.find_to_hold} Find -> Hold')
    return out


def _score(args: argparse.Namespace) -> int:
    from dataset_tools.episode import score_file
    sc = score_file(args.episode, start_s=args.start_s, start_ns=args.start_ns,
                    duration_s=args.duration_s)
    if args.json:
        print(json.dumps(sc.as_dict(), indent=2))
    else:
        print('\n'.join(_score_lines(args.episode, sc)))
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog='rus_dataset', description=__doc__.split('\n')[0])
    sub = p.add_subparsers(dest='command', required=True)

    def common(sp: argparse.ArgumentParser) -> None:
        sp.add_argument('corpus', type=Path, help='corpus directory (sessions/, mount.yaml)')
        sp.add_argument('--workers', type=int, default=2, help='worker processes (default 2)')
        sp.add_argument('--backend', default='onnx', help='segmenter: onnx, classical, torch')
        sp.add_argument('--model', default=None, help='segmenter model file (default: shipped)')
        sp.add_argument('--no-progress', action='store_true', help='no progress bars')
        sp.add_argument('--cluster', default=None, metavar='ADDRESS',
                        help="run the sessions on a Dask cluster: its scheduler's address "
                        "(tcp://HOST:8786), or 'local' / 'dask-local:N' for one on this machine "
                        '(default: a local process pool of --workers)')
        sp.add_argument('--work-dir', type=Path, default=None,
                        help='parent of the temporary per-session files (default: the temp '
                        'directory); with a cluster of several machines, one they all see')

    a = sub.add_parser('analyze', help='the whole pipeline')
    common(a)
    a.add_argument('--out', type=Path, default=Path('results'), help='output directory')
    a.add_argument('--dimc', type=Path, default=None,
                   help='DIMC parameter file (default <out>/dimc_demonstration.yaml)')
    a.add_argument('--latency-ms', type=float, default=None,
                   help='use this latency instead of estimating it')
    a.set_defaults(fn=_analyze)
    la = sub.add_parser('latency', help='pooled and per-session latency only')
    common(la)
    la.set_defaults(fn=_latency)
    s = sub.add_parser('segment', help='stills, moves and chunks of one session bag')
    s.add_argument('bag', type=Path)
    s.add_argument('--mount', required=True, help='mount.yaml (or its corpus directory)')
    s.set_defaults(fn=_segment)
    st = sub.add_parser('stats', help='Fig. 2g statistics from a chunks.csv')
    st.add_argument('chunks', type=Path)
    st.set_defaults(fn=_stats)
    sc = sub.add_parser('score', help='score one control episode (bag or features CSV)')
    sc.add_argument('episode', type=Path, help='bag directory, .mcap file or features .csv')
    start = sc.add_mutually_exclusive_group()
    start.add_argument('--start-s', type=float, default=None,
                       help="start of control, seconds after the episode's first message")
    start.add_argument('--start-ns', type=int, default=None,
                       help='start of control, absolute ns on the episode clock')
    sc.add_argument('--duration-s', type=float, default=None,
                    help='score at most this long after the start of control')
    sc.add_argument('--json', action='store_true', help='print the score as JSON')
    sc.set_defaults(fn=_score)
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if getattr(args, 'workers', 1) < 1:
        print(f'rus_dataset {args.command}: --workers must be >= 1', file=sys.stderr)
        return EXIT_BAD_INPUT
    from dataset_tools.errors import DatasetError
    from rus_bag import BagError
    from rus_common.executor import ExecutorError
    try:
        return args.fn(args)
    except (DatasetError, BagError, ExecutorError) as exc:
        # Bad input or output, typed where it was found; one line here, no traceback.
        print(f'rus_dataset {args.command}: {exc}', file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == '__main__':
    sys.exit(main())
