"""The blind pose-paired test (paper Sec. IV-C, Table III) and hydro-distension (Sec. IV-D, Fig. 8),
through the lockstep runner, each episode an independent job.

    python -m experiments.blind_test table3 [--seed 0] [--poses 7] [--duration-s 120]
    python -m experiments.blind_test sweep  [--seeds 0-19] [--poses 7] [--cache FILE] [--fresh]
    python -m experiments.blind_test hydro  [--duration-s 120]
        common: [--out results/blind_test] [--bags build/blind_test] [--workers 2]
                [--cluster ADDRESS] [--conditions dimc static] [--no-figures]

An episode: the arm starts at a blind pose 5 mm above the gel (sim_phantom.blind_poses), the force
loop brings the probe into contact, and from the moment |F| first reaches 1 N (DIMC's own
contact condition: it leaves Idle then) the episode runs ``--duration-s`` seconds under one of
two conditions with the same force and safety stack: **dimc** (DIMC commands the image axes) or
**static** (nothing commands them: the static hold the paper compares against). The lockstep rig
(experiments.lockstep) writes the episode as the live graph's bag, with the start of control in
the bag's metadata (``control_start_ns``); the score is dataset_tools.episode's, read back from
that bag, under the frozen task-relevant-view rule (dimc_controller.view).

``table3``: ``--poses`` start poses drawn from ``--seed`` (sim_phantom.blind_poses.draw), written
to ``poses.yaml`` before any episode runs; both conditions from each; Table III with Wilson 95 %
CIs, McNemar's exact p, median and range of the time to first view and of the time held; a
figure per DIMC episode. ``sweep``: the same over many seeds (success rates with CIs, the
distribution of the time to first view); each finished episode is appended to ``--cache`` as it
ends, and a later call runs only the episodes missing there (experiments.sweep_cache), so a sweep
can stop and go on. ``hydro``: pose1 (the shipped hydro-distension pose) in
each condition with scenarios/hydrodistension.yaml's fill and withdrawal (the schedule's times
count from the world's start); force peak, retreats, and whether the area stayed above the task
threshold; the Fig. 8 counterpart.

Episodes go through rus_common.executor: a local process pool by default, Dask when
``--cluster`` names a scheduler (``tcp://host:8786``, or ``local`` / ``dask-local:N``).
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[2]
CONFIG = ROOT / 'config'
NS = 1_000_000_000
CONDITIONS = ('dimc', 'static')
CONTACT_N = 1.0              # the start of control: DIMC's contact_force_n
APPROACH_LIMIT_S = 30.0      # no contact within this: the episode fails to start
PAPER = {'dimc': (7, 7), 'static': (1, 7), 'p': 0.031, 'first_view': (13.0, 7.8, 50.7),
         'held': (73.0, 112.0), 'hydro_peak_n': 5.07}


@dataclass(frozen=True)
class EpisodeSpec:
    """One episode, all it needs to run anywhere (picklable, plain values)."""

    seed: int
    pose: dict                        # sim_phantom.blind_poses.to_dict
    condition: str                    # 'dimc' or 'static'
    duration_s: float = 120.0
    bag_dir: str | None = None        # where the bag goes (a new directory); None: a temp dir
    syringe: dict | None = None       # a SyringeSchedule document (hydro-distension)
    keep_bag: bool = True
    images: bool = False
    frames: bool = True               # keep the start, first-view and end sector images

    @property
    def name(self) -> str:
        return f'{self.pose["name"]}_{self.condition}'


@dataclass
class EpisodeResult:
    spec: EpisodeSpec
    score: dict
    approach_s: float                 # world start -> contact
    wall_s: float
    stages_s: dict
    bag: str | None
    timeline: dict = field(default_factory=dict)   # t_s, area, dx, force_n, volume_ml
    images: dict = field(default_factory=dict)      # 'start', 'first_view', 'end' -> uint8


def run_episode(spec: EpisodeSpec) -> EpisodeResult:
    """Run one episode in this process, write its bag, score the bag."""
    import tempfile

    from dataset_tools.episode import load_bag, score_episode
    from dimc_controller.controller import Dimc
    from dimc_controller.params import DimcParams
    from dimc_controller.view import ViewTracker, shows_view
    from experiments.episode_bag import EpisodeBag
    from experiments.lockstep import DimcCommander, LockstepRig, RigConfig, RigParams
    from rus_common.schema import from_params_file
    from sim_phantom.blind_poses import from_dict
    from sim_phantom.syringe import SyringeSchedule
    from sim_phantom.world import WorldConfig

    if spec.condition not in CONDITIONS:
        raise ValueError(f'condition must be one of {CONDITIONS}, got {spec.condition!r}')
    t_wall = time.perf_counter()
    params = RigParams.from_config(CONFIG)
    commander = None
    if spec.condition == 'dimc':
        dimc = from_params_file(DimcParams, CONFIG / 'dimc_controller.yaml', 'dimc_controller')
        commander = DimcCommander(Dimc(dimc))
    syringe = SyringeSchedule.from_dict(spec.syringe) if spec.syringe else None
    world = WorldConfig(scene='bladder_phantom', seed=spec.seed, start_pose=from_dict(spec.pose),
                        syringe=syringe)
    tmp = None
    bag_dir = spec.bag_dir
    if bag_dir is None:
        tmp = tempfile.TemporaryDirectory(prefix='episode_')
        bag_dir = str(Path(tmp.name) / spec.name)
    Path(bag_dir).parent.mkdir(parents=True, exist_ok=True)
    metadata = {'experiment': 'blind_test', 'seed': spec.seed, 'condition': spec.condition,
                'pose': json.dumps(spec.pose, sort_keys=True), 'duration_s': spec.duration_s}
    tracker = ViewTracker()
    images: dict[str, np.ndarray] = {}
    timeline: dict[str, list] = {'t_s': [], 'area': [], 'dx': [], 'volume_ml': []}
    control_start: list[int] = []

    def on_frame(rig, f) -> None:
        if not control_start:
            return
        t = rig.t_ns
        timeline['t_s'].append((t - control_start[0]) / NS)
        timeline['area'].append(float(f.area))
        timeline['dx'].append(float(f.dx))
        timeline['volume_ml'].append(float(rig.world.syringe.volume_ml(rig.world.t_ns)))
        if not spec.frames:
            return
        before = tracker.first_view_ns
        tracker.update(t, f.valid and shows_view(f.area, f.dx, f.largest_component_fraction))
        if 'start' not in images:
            images['start'] = rig.last_sector.copy()
        if before is None and tracker.first_view_ns is not None:
            images['first_view'] = rig.last_sector.copy()
        images['end'] = rig.last_sector

    with EpisodeBag(bag_dir, params, metadata=metadata, images=spec.images) as bag:
        rig = LockstepRig(params, RigConfig(world=world), bag=bag)
        t0 = rig.t_ns
        # The approach: the force loop alone until contact (DIMC waits in Idle meanwhile).
        while not (rig.trace.force_n and rig.trace.force_n[-1] >= CONTACT_N):
            if rig.t_ns - t0 > APPROACH_LIMIT_S * NS:
                raise RuntimeError(f'{spec.name}: no contact within {APPROACH_LIMIT_S:g} s')
            rig.run(0.2, commander, on_frame)
        control_start.append(rig.t_ns)
        tracker.start_ns = rig.t_ns
        bag.writer.add_metadata({'control_start_ns': rig.t_ns})
        rig.run(spec.duration_s, commander, on_frame)
        approach_s = (control_start[0] - t0) / NS
        end_ns = rig.t_ns
    episode = load_bag(bag_dir)
    score = score_episode(episode, duration_s=spec.duration_s).as_dict()
    tr = rig.trace
    ft = np.asarray(tr.force_t_ns)
    sel = ft >= control_start[0]
    timeline['force_t_s'] = ((ft[sel] - control_start[0]) / NS)[::5].tolist()   # 25 Hz
    timeline['force_n'] = np.asarray(tr.force_n)[sel][::5].tolist()
    stages = dict(rig.stage_s) if hasattr(rig, 'stage_s') else {}
    if tmp is not None:
        tmp.cleanup()
    elif not spec.keep_bag:
        import shutil
        shutil.rmtree(bag_dir, ignore_errors=True)
    del end_ns
    return EpisodeResult(spec, score, approach_s, time.perf_counter() - t_wall, stages,
                         bag_dir if tmp is None and spec.keep_bag else None, timeline, images)


# --- the experiments ----------------------------------------------------------------------------

def draw_poses(seed: int, n: int) -> list[dict]:
    """``n`` blind poses from ``seed`` as plain dicts (sim_phantom.blind_poses.draw)."""
    from sim_phantom import blind_poses as bp
    from sim_phantom.ultrasound import BModeSynthesizer
    from sim_phantom.world import World, WorldConfig
    w = World(WorldConfig(scene='bladder_phantom'))
    poses = bp.draw(seed, n, w.us_scene(), w.tool_T_flange(), BModeSynthesizer(seed=0))
    return [bp.to_dict(p) for p in poses]


def write_poses(path: Path, seed: int, poses: list[dict]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    doc = {'seed': seed, 'drawn_by': 'sim_phantom.blind_poses.draw', 'poses': poses}
    path.write_text(yaml.safe_dump(doc, sort_keys=False), encoding='utf-8')


def run_specs(specs: list[EpisodeSpec], workers: int, cluster: str | None,
              log=print, on_result=None) -> list[EpisodeResult]:
    """Run ``specs`` on the executor; ``on_result(r)`` is called for each as it finishes (in
    order), before the next is awaited."""
    from rus_common.executor import make_executor
    out = []
    if not specs:
        return out
    with make_executor(cluster, workers) as ex:
        log(f'{len(specs)} episodes on {ex.describe()}')
        for r in ex.map(run_episode, specs, label=lambda s: s.name):
            s = r.score
            log(f'  {r.spec.name:>14}: {"view" if s["success"] else "----"} first '
                f'{_fmt(s["time_to_first_view_s"])} held {s["held_s"]:5.1f} s, peak '
                f'{_fmt(s["force_peak_n"], "N")}, wall {r.wall_s:5.1f} s')
            if on_result is not None:
                on_result(r)
            out.append(r)
    return out


def _fmt(v, unit: str = 's') -> str:
    return '   -  ' if v is None else f'{v:5.1f} {unit}'


def pair_table(results: list[EpisodeResult]) -> dict:
    """Table III from the paired episodes (every pose in both conditions)."""
    from experiments.blind_stats import mcnemar_exact, summarize
    by = {(r.spec.pose['name'], r.spec.condition): r.score for r in results}
    poses = sorted({p for p, _ in by}, key=lambda n: [r.spec.pose['name'] for r in results]
                   .index(n))
    conds = [c for c in CONDITIONS if any((p, c) in by for p in poses)]
    summary = {c: asdict(summarize(c, [by[(p, c)] for p in poses if (p, c) in by]))
               for c in conds}
    out = {'poses': poses, 'conditions': summary, 'episodes': {
        f'{p}_{c}': by[(p, c)] for p in poses for c in conds if (p, c) in by}}
    if set(conds) == set(CONDITIONS):
        b, c, p = mcnemar_exact([by[(q, 'dimc')]['success'] for q in poses],
                                [by[(q, 'static')]['success'] for q in poses])
        out['mcnemar'] = {'dimc_only': b, 'static_only': c, 'p': p}
    return out


def table_markdown(table: dict, title: str, command: str) -> str:
    lines = [f'# {title}', '', f'Regenerate: `{command}`', '',
             '| condition | success | rate [Wilson 95 % CI] | time to first view, median (range) '
             '| time held, median (range) |', '|---|---|---|---|---|']
    for c, s in table['conditions'].items():
        fv, held = s['first_view'], s['held']
        lines.append(f'| {c} | {s["successes"]}/{s["n"]} | {100 * s["rate"]:.1f} % '
                     f'[{100 * s["ci_low"]:.1f}-{100 * s["ci_high"]:.1f}] | '
                     f'{_spread(fv)} | {_spread(held)} |')
    if 'mcnemar' in table:
        m = table['mcnemar']
        lines += ['', f'McNemar exact (pose-paired): {m["dimc_only"]} poses DIMC only, '
                  f'{m["static_only"]} static only, p = {m["p"]:.3g}.']
    pd, ps = PAPER['dimc'], PAPER['static']
    lines += ['', f'Paper (7 poses): DIMC {pd[0]}/{pd[1]} [64.6-100 %], static {ps[0]}/{ps[1]} '
              f'[2.6-51.3 %], McNemar exact p = {PAPER["p"]}; DIMC first view median '
              f'{PAPER["first_view"][0]} s ({PAPER["first_view"][1]}-{PAPER["first_view"][2]}), '
              f'then held {PAPER["held"][0]:g}-{PAPER["held"][1]:g} s.', '',
              '| episode | success | first view [s] | held [s] | force peak [N] | '
              '> 4.5 N [s] | forced retreats | supervisor events |',
              '|---|---|---|---|---|---|---|---|']
    for name, s in table['episodes'].items():
        ev = ', '.join(f'{k} {v}' for k, v in sorted(s['supervisor_reasons'].items())) or '-'
        lines.append(f'| {name} | {"yes" if s["success"] else "no"} | '
                     f'{_num(s["time_to_first_view_s"])} | {s["held_s"]:.1f} | '
                     f'{_num(s["force_peak_n"], 2)} | {_num(s.get("time_above_4_5_n_s"), 2)} | '
                     f'{s["forced_retreats"]} | {ev} |')
    return '\n'.join(lines) + '\n'


def _spread(s: dict) -> str:
    return '-' if not s['n'] else f'{s["median"]:.1f} s ({s["low"]:.1f}-{s["high"]:.1f})'


def _num(v, digits: int = 1) -> str:
    return '-' if v is None else f'{v:.{digits}f}'


def episode_figure(r: EpisodeResult, path: Path) -> None:
    """Start frame, first view, end frame, and the area / dx / force timeline."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    from dimc_controller.view import MAX_ABS_DX, MIN_AREA
    fig = plt.figure(figsize=(12, 8.5))
    gs = fig.add_gridspec(4, 3, height_ratios=[1.6, 0.7, 0.7, 0.7])
    s = r.score
    for k, (key, label) in enumerate((('start', 'start of control'),
                                      ('first_view', f'first view '
                                       f'{_fmt(s["time_to_first_view_s"])}'),
                                      ('end', f'end ({s["duration_s"]:.0f} s)'))):
        ax = fig.add_subplot(gs[0, k])
        img = r.images.get(key)
        if img is not None:
            ax.imshow(img, cmap='gray', vmin=0, vmax=255)
        else:
            ax.text(0.5, 0.5, 'never reached', ha='center', va='center')
        ax.set_title(label)
        ax.axis('off')
    t = np.asarray(r.timeline['t_s'])
    a_area = fig.add_subplot(gs[1, :])
    a_dx = fig.add_subplot(gs[2, :], sharex=a_area)
    a_f = fig.add_subplot(gs[3, :], sharex=a_area)
    a_area.plot(t, r.timeline['area'], lw=1)
    a_area.axhline(MIN_AREA, color='g', ls=':', lw=1)
    a_area.set(ylabel='area')
    a_dx.plot(t, r.timeline['dx'], lw=1, color='tab:orange')
    a_dx.axhspan(-MAX_ABS_DX, MAX_ABS_DX, color='g', alpha=0.06)
    a_dx.set(ylabel='dx', ylim=(-0.5, 0.5))
    a_f.plot(r.timeline['force_t_s'], r.timeline['force_n'], color='k', lw=0.8)
    a_f.axhline(4.5, color='orange', ls='--', lw=0.8)
    a_f.axhline(5.0, color='r', ls='--', lw=0.8)
    a_f.set(ylabel='|F| [N]', ylim=(0, 6), xlabel='time from start of control [s]')
    if s['time_to_first_view_s'] is not None:
        for ax in (a_area, a_dx, a_f):
            ax.axvline(s['time_to_first_view_s'], color='g', lw=1)
    fig.suptitle(f'{r.spec.name} (seed {r.spec.seed}): '
                 f'{"task-relevant view" if s["success"] else "no task-relevant view"}')
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _seeds(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(','):
        a, _, b = part.partition('-')
        out += list(range(int(a), int(b) + 1)) if b else [int(a)]
    return out


def _specs(seed: int, poses: list[dict], conditions, args, bags: Path) -> list[EpisodeSpec]:
    return [EpisodeSpec(seed, p, c, args.duration_s, str(bags / f'{p["name"]}_{c}'),
                        keep_bag=not args.no_bags, frames=not args.no_figures)
            for p in poses for c in conditions]


def cmd_table3(args) -> int:
    out, bags = Path(args.out), Path(args.bags) / f'seed{args.seed}'
    if bags.exists() and any(bags.iterdir()):
        print(f'{bags} exists: bags are never overwritten (remove it or pass --bags)',
              file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    poses = draw_poses(args.seed, args.poses)
    write_poses(out / f'poses_seed{args.seed}.yaml', args.seed, poses)
    print(f'{len(poses)} poses from seed {args.seed} -> {out / f"poses_seed{args.seed}.yaml"}')
    results = run_specs(_specs(args.seed, poses, args.conditions, args, bags), args.workers,
                        args.cluster)
    wall = time.perf_counter() - t0
    table = pair_table(results)
    table['seed'] = args.seed
    table['wall_s'] = round(wall, 1)
    table['episode_wall_s'] = [round(r.wall_s, 1) for r in results]
    stem = out / f'table3_seed{args.seed}'
    command = (f'python -m experiments.blind_test table3 --seed {args.seed} --poses '
               f'{args.poses} --duration-s {args.duration_s:g}')
    stem.with_suffix('.md').write_text(table_markdown(
        table, f'Table III (simulated): blind pose-paired test, seed {args.seed}', command)
        + f'\nWall time {wall:.0f} s for {len(results)} episodes '
          f'({sum(r.spec.duration_s for r in results) / wall:.1f}x real time).\n',
        encoding='utf-8')
    stem.with_suffix('.json').write_text(json.dumps(table, indent=1), encoding='utf-8')
    _write_csv(stem.with_suffix('.csv'), results)
    if not args.no_figures:
        for r in results:
            if r.spec.condition == 'dimc':
                episode_figure(r, out / 'episodes' / f'seed{args.seed}_{r.spec.name}.png')
    print(stem.with_suffix('.md').read_text())
    return 0


def _write_csv(path: Path, results: list[EpisodeResult]) -> None:
    keys = ['success', 'time_to_first_view_s', 'held_s', 'held_fraction_after_first_view',
            'force_mean_n', 'force_peak_n', 'time_above_4_5_n_s', 'time_above_5_n_s',
            'forced_retreats']
    with open(path, 'w', newline='', encoding='utf-8') as f:
        w = csv.writer(f)
        w.writerow(['seed', 'pose', 'condition', *keys, 'approach_s', 'wall_s'])
        for r in results:
            w.writerow([r.spec.seed, r.spec.pose['name'], r.spec.condition,
                        *[r.score.get(k) for k in keys], round(r.approach_s, 2),
                        round(r.wall_s, 1)])


def _sweep_key(spec: EpisodeSpec) -> str:
    from experiments.sweep_cache import episode_key
    return episode_key(spec.seed, spec.pose['name'], spec.condition, spec.duration_s)


def _sweep_record(r: EpisodeResult) -> dict:
    return {'seed': r.spec.seed, 'pose': r.spec.pose, 'condition': r.spec.condition,
            'duration_s': r.spec.duration_s, 'score': r.score, 'approach_s': r.approach_s,
            'wall_s': r.wall_s}


def cmd_sweep(args) -> int:
    """The blind test over many seeds. Finished episodes go to ``--cache`` as they end, so a
    stopped sweep goes on where it stopped (experiments.sweep_cache)."""
    from experiments.blind_stats import summarize
    from experiments.sweep_cache import Loaded, SweepCache, fingerprint
    out = Path(args.out)
    seeds = _seeds(args.seeds)
    t0 = time.perf_counter()
    cache = SweepCache(Path(args.cache or out / 'sweep_episodes.jsonl'), fingerprint())
    loaded = Loaded() if args.fresh else cache.load()
    print(f'{cache.path}: {len(loaded.records)} finished episodes under fingerprint '
          f'{cache.fingerprint}' + (f', {loaded.other_fingerprint} made under another (ignored)'
                                    if loaded.other_fingerprint else '')
          + (f', {loaded.torn} torn lines skipped' if loaded.torn else '')
          + (' (--fresh: not used)' if args.fresh else ''))
    specs, by_key = [], {}
    for seed in seeds:
        poses = draw_poses(seed, args.poses)
        write_poses(out / 'sweep_poses' / f'poses_seed{seed}.yaml', seed, poses)
        for p in poses:
            for c in args.conditions:
                spec = EpisodeSpec(seed, p, c, args.duration_s, None, keep_bag=False,
                                   frames=False)
                key = _sweep_key(spec)
                rec = loaded.records.get(key)
                if rec is not None and (json.dumps(rec['pose'], sort_keys=True)
                                        == json.dumps(p, sort_keys=True)):
                    by_key[key] = EpisodeResult(spec, rec['score'], rec['approach_s'],
                                                rec['wall_s'], {}, None)
                specs.append(spec)
    todo = [s for s in specs if _sweep_key(s) not in by_key]
    cached = len(specs) - len(todo)
    print(f'{len(specs)} episodes: {cached} from {cache.path}, {len(todo)} to run')
    for r in run_specs(todo, args.workers, args.cluster,
                       on_result=lambda r: cache.add(_sweep_key(r.spec), _sweep_record(r))):
        by_key[_sweep_key(r.spec)] = r
    results = [by_key[_sweep_key(s)] for s in specs]
    wall = time.perf_counter() - t0
    per_seed = {}
    for seed in seeds:
        rs = [r for r in results if r.spec.seed == seed]
        per_seed[seed] = pair_table(rs)
    pooled = {c: asdict(summarize(c, [r.score for r in results if r.spec.condition == c]))
              for c in args.conditions}
    first = sorted(r.score['time_to_first_view_s'] for r in results
                   if r.spec.condition == 'dimc' and r.score['success'])
    episode_wall = sum(r.wall_s for r in results)
    doc = {'seeds': seeds, 'poses_per_seed': args.poses, 'pooled': pooled,
           'first_view_s': first, 'wall_s': round(wall, 1),
           'episode_wall_s': round(episode_wall, 1), 'from_cache': cached,
           'fingerprint': cache.fingerprint,
           'per_seed': {s: {c: (t['conditions'][c]['successes'], t['conditions'][c]['n'])
                            for c in t['conditions']} | {'p': t.get('mcnemar', {}).get('p')}
                        for s, t in per_seed.items()}}
    (out / 'sweep.json').write_text(json.dumps(doc, indent=1), encoding='utf-8')
    _write_csv(out / 'sweep.csv', results)
    lines = [f'# Blind test at scale: {len(seeds)} seeds x {args.poses} poses', '',
             f'Regenerate: `python -m experiments.blind_test sweep --seeds {args.seeds} '
             f'--poses {args.poses} --duration-s {args.duration_s:g}`', '',
             '| condition | success | rate [Wilson 95 % CI] | time to first view, median '
             '(range) |', '|---|---|---|---|']
    for c, s in pooled.items():
        lines.append(f'| {c} | {s["successes"]}/{s["n"]} | {100 * s["rate"]:.1f} % '
                     f'[{100 * s["ci_low"]:.1f}-{100 * s["ci_high"]:.1f}] | '
                     f'{_spread(s["first_view"])} |')
    if first:
        q = np.percentile(first, [10, 25, 50, 75, 90])
        lines += ['', 'DIMC time to first view, percentiles 10/25/50/75/90: '
                  + ' / '.join(f'{v:.1f}' for v in q) + ' s.']
    lines += ['', '| seed | DIMC | static | McNemar p |', '|---|---|---|---|']
    for s, row in doc['per_seed'].items():
        lines.append(f'| {s} | {row.get("dimc", ("-", "-"))[0]}/{row.get("dimc", ("-", "-"))[1]}'
                     f' | {row.get("static", ("-", "-"))[0]}/{row.get("static", ("-", "-"))[1]}'
                     f' | {_num(row["p"], 3)} |')
    lines += ['', f'{len(results)} episodes, {episode_wall:.0f} s of episode wall time in all '
              f'({len(results) - cached} run by the last call, {cached} by earlier calls under '
              f'the same fingerprint {cache.fingerprint}: experiments.sweep_cache).']
    (out / 'sweep.md').write_text('\n'.join(lines) + '\n', encoding='utf-8')
    if first:
        import matplotlib
        matplotlib.use('Agg')
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(6, 3.5))
        ax.hist(first, bins=20)
        ax.set(xlabel='DIMC time to first view [s]', ylabel='episodes',
               title=f'{len(first)} successful DIMC episodes, {len(seeds)} seeds')
        fig.tight_layout()
        fig.savefig(out / 'sweep_first_view.png', dpi=100)
        plt.close(fig)
    print((out / 'sweep.md').read_text())
    return 0


def hydro_specs(args, bags: Path) -> list[EpisodeSpec]:
    from sim_phantom import blind_poses as bp
    schedule = yaml.safe_load((ROOT / 'sim_phantom' / 'sim_phantom' / 'scenarios'
                               / 'hydrodistension.yaml').read_text())['syringe']
    pose = bp.to_dict(bp.get('pose1'))
    return [EpisodeSpec(args.seed, pose, c, args.duration_s, str(bags / f'pose1_{c}'),
                        syringe=schedule, keep_bag=not args.no_bags)
            for c in args.conditions]


def cmd_hydro(args) -> int:
    from dimc_controller.view import MIN_AREA
    out, bags = Path(args.out), Path(args.bags) / 'hydro'
    if bags.exists() and any(bags.iterdir()):
        print(f'{bags} exists: bags are never overwritten', file=sys.stderr)
        return 2
    results = run_specs(hydro_specs(args, bags), args.workers, args.cluster)
    rows = []
    for r in results:
        s = r.score
        t = np.asarray(r.timeline['t_s'])
        area = np.asarray(r.timeline['area'])
        vol = np.asarray(r.timeline['volume_ml'])
        changing = np.nonzero(np.abs(vol - vol[0]) > 1.0)[0]
        seg = slice(changing[0], None) if changing.size else slice(len(t), None)
        rows.append({'condition': r.spec.condition, 'success': s['success'],
                     'time_to_first_view_s': s['time_to_first_view_s'],
                     'force_peak_n': s['force_peak_n'],
                     'time_above_4_5_n_s': s.get('time_above_4_5_n_s'),
                     'forced_retreats': s['forced_retreats'],
                     'retreats': {k: v for k, v in s['supervisor_reasons'].items()
                                  if k.startswith('RETREAT')},
                     'area_min_during_syringe': float(area[seg].min()) if area[seg].size
                     else None,
                     'area_above_threshold_during_syringe':
                     bool(area[seg].size and area[seg].min() >= MIN_AREA),
                     'share_above_threshold_during_syringe':
                     float(np.mean(area[seg] >= MIN_AREA)) if area[seg].size else None})
    doc = {'rows': rows, 'paper_peak_n': PAPER['hydro_peak_n']}
    out.mkdir(parents=True, exist_ok=True)
    (out / 'hydrodistension.json').write_text(json.dumps(doc, indent=1), encoding='utf-8')
    lines = ['# Hydro-distension (simulated Fig. 8): pose1, fill +80 mL and withdraw', '',
             f'Regenerate: `python -m experiments.blind_test hydro --duration-s '
             f'{args.duration_s:g}`', '',
             '| condition | view | first view [s] | force peak [N] | > 4.5 N [s] | retreats | '
             'area min during syringe | share >= 0.04 during syringe |',
             '|---|---|---|---|---|---|---|---|']
    for row in rows:
        lines.append(f'| {row["condition"]} | {"yes" if row["success"] else "no"} | '
                     f'{_num(row["time_to_first_view_s"])} | {_num(row["force_peak_n"], 2)} | '
                     f'{_num(row["time_above_4_5_n_s"], 2)} | '
                     f'{", ".join(f"{k} {v}" for k, v in row["retreats"].items()) or "-"} | '
                     f'{_num(row["area_min_during_syringe"], 3)} | '
                     f'{_num(row["share_above_threshold_during_syringe"], 2)} |')
    lines += ['', f'Paper: DIMC kept the view through the fill and withdrawal; force peak '
              f'{PAPER["hydro_peak_n"]} N, bounded by the supervisor.']
    (out / 'hydrodistension.md').write_text('\n'.join(lines) + '\n', encoding='utf-8')
    hydro_figure(results, out / 'fig8_hydrodistension.png')
    print((out / 'hydrodistension.md').read_text())
    return 0


def hydro_figure(results: list[EpisodeResult], path: Path) -> None:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    from dimc_controller.view import MIN_AREA
    fig, axes = plt.subplots(3, 1, figsize=(9, 7.5), sharex=True)
    for r in results:
        tl = r.timeline
        axes[0].plot(tl['t_s'], tl['volume_ml'], label=r.spec.condition)
        axes[1].plot(tl['t_s'], tl['area'], label=r.spec.condition)
        axes[2].plot(tl['force_t_s'], tl['force_n'], label=r.spec.condition, lw=0.8)
    axes[0].set(ylabel='syringe line [mL]')
    axes[1].axhline(MIN_AREA, color='g', ls=':', label='task threshold')
    axes[1].set(ylabel='lumen area (sector fraction)')
    axes[2].axhline(4.5, color='orange', ls='--', lw=0.8, label='4.5 N block')
    axes[2].axhline(5.0, color='r', ls='--', lw=0.8, label='5 N retreat')
    axes[2].set(ylabel='|F| [N]', xlabel='time from start of control [s]', ylim=(0, 6))
    for ax in axes:
        ax.legend(fontsize=8, loc='upper left')
    fig.suptitle('Hydro-distension from pose1 (simulated counterpart of Fig. 8)')
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='python -m experiments.blind_test', description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest='cmd', required=True)
    for name in ('table3', 'sweep', 'hydro'):
        sp = sub.add_parser(name)
        sp.add_argument('--out', default=str(ROOT / 'results' / 'blind_test'))
        sp.add_argument('--bags', default=str(ROOT / 'build' / 'blind_test'))
        sp.add_argument('--workers', type=int, default=2)
        sp.add_argument('--cluster', default=None,
                        help='Dask scheduler address (tcp://host:8786, local, dask-local:N)')
        sp.add_argument('--duration-s', type=float, default=120.0)
        sp.add_argument('--conditions', nargs='+', default=list(CONDITIONS),
                        choices=CONDITIONS)
        sp.add_argument('--no-figures', action='store_true')
        sp.add_argument('--no-bags', action='store_true', help='score, then delete the bags')
        if name == 'table3':
            sp.add_argument('--seed', type=int, default=0)
            sp.add_argument('--poses', type=int, default=7)
        elif name == 'sweep':
            sp.add_argument('--seeds', default='0-19')
            sp.add_argument('--poses', type=int, default=7)
            sp.add_argument('--cache', default=None,
                            help='finished episodes, appended as they end; a later sweep runs '
                                 'only the missing ones (default: OUT/sweep_episodes.jsonl)')
            sp.add_argument('--fresh', action='store_true',
                            help='run every episode again (new records still go to --cache)')
        else:
            sp.add_argument('--seed', type=int, default=0)
    args = ap.parse_args(argv)
    if args.duration_s <= 0 or args.workers < 1:
        ap.error('--duration-s must be > 0 and --workers >= 1')
    return {'table3': cmd_table3, 'sweep': cmd_sweep, 'hydro': cmd_hydro}[args.cmd](args)


if __name__ == '__main__':
    sys.exit(main())
