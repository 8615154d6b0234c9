"""force_experiments: the simulated counterparts of paper Sec. IV-B.

Each experiment opens a force-bench session per calibration, drives it as the bench operator
did, records ``ft/wrench`` and writes ``<name>.md``, ``<name>.csv`` and ``<name>.png`` under
``--out`` (default ``results/``). ``--runner`` picks the bench (``experiments.bench``):

- ``lockstep`` (default): the sim_force stack's cores (world + FR5 emulator, the bridge's
  conversions and servo shaping, force_admittance, safety_supervisor) on one simulated clock in
  this process (``experiments.lockstep_bench``): deterministic per seed, about 20x faster than
  real time.
- ``live``: the sim_force stack itself (phantom_sim + FR5 emulator, fr5_bridge over TCP,
  force_admittance, safety_supervisor as separate processes over DDS), in real time
  (``experiments.live``).

The experiments:

- ``table1``: eight targets 0.5-4.0 N in two independently calibrated sessions (each a fresh
  stack with its own F/T bias seed and tare), 30 s holds, first 3 s discarded (Table I).
- ``syringe``: injections and withdrawals with the loop on and off, 70 events per condition:
  peak, probe travel per event, post-peak return rate, Mann-Whitney U tests.
- ``safety``: injections at the 4.0 N set point: how often |F| passes 5 N, how long it stays
  above, when it is back under 4.5 N.

``--short`` runs the CI version (two targets in one session, fewer events, shorter safety
spacing) with the same code; the holds stay 30 s, as the mean error is a 27 s statistic.
"""

from __future__ import annotations

import argparse
import csv
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import yaml

from experiments.analysis import (
    NS,
    EventStats,
    HoldStats,
    event_stats,
    hold_stats,
    pool_holds,
    retreat_episodes,
)
from experiments.bench import Bench

ROOT = Path(__file__).resolve().parents[2]

TARGETS_N = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0)
PAPER_TABLE1 = {0.5: (0.023, -0.017, 88.9, 0.60), 1.0: (0.022, -0.013, 83.9, 1.10),
                1.5: (0.022, -0.012, 94.1, 1.57), 2.0: (0.026, -0.016, 89.9, 2.09),
                2.5: (0.029, -0.031, 72.9, 2.59), 3.0: (0.026, -0.015, 89.7, 3.10),
                3.5: (0.025, -0.008, 93.7, 3.59), 4.0: (0.049, -0.025, 82.9, 4.36)}
PLANS = Path(__file__).resolve().parent / 'scenarios' / 'force_bench_experiments.yaml'


def load_plan(name: str) -> dict:
    """A syringe plan of scenarios/force_bench_experiments.yaml."""
    with open(PLANS, encoding='utf-8') as f:
        return yaml.safe_load(f)[name]


def _plt():
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    return plt


def _write_csv(path: Path, rows: Sequence[dict]) -> None:
    with open(path, 'w', newline='', encoding='utf-8') as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def _log(msg: str) -> None:
    print(f'[force_experiments] {time.strftime("%H:%M:%S")} {msg}', file=sys.stderr, flush=True)


def _session_dir(name: str) -> Path:
    return ROOT / 'log' / f'{name}-{time.strftime("%Y%m%d-%H%M%S")}'


@dataclass(frozen=True)
class Sessions:
    """Opens the experiments' sessions on the ``lockstep`` or the ``live`` bench."""

    runner: str = 'lockstep'
    state_period_ms: int = 8
    wrench_source: str = 'controller'
    """'controller': ft/wrench from the FR5 state push (every ``state_period_ms``); 'sensor': the
    F/T sensor at 1 kHz through ft_driver's cores (the paper's cart; lockstep bench)."""

    def __post_init__(self) -> None:
        if self.runner not in ('lockstep', 'live'):
            raise ValueError(f"runner: 'lockstep' or 'live', got {self.runner!r}")
        if self.wrench_source not in ('controller', 'sensor'):
            raise ValueError(f"wrench source: 'controller' or 'sensor', got "
                             f'{self.wrench_source!r}')
        if self.wrench_source == 'sensor' and self.runner == 'live':
            raise ValueError('wrench source sensor: on the lockstep bench only (the live '
                             'sim_force stack reads the wrench from the controller)')

    def open(self, seed: int, name: str) -> Bench:
        """A fresh session with its own F/T bias seed and tare, to use as a context manager."""
        if self.runner == 'lockstep':
            from experiments.lockstep_bench import LockstepBench
            return LockstepBench(seed, state_period_ms=self.state_period_ms,
                                 wrench_source=self.wrench_source)
        from experiments.live import LiveBench
        return LiveBench(seed, log_dir=_session_dir(name), state_period_ms=self.state_period_ms)

    def stem(self, name: str) -> str:
        """Output file stem: the sensor path's files sit beside the controller path's."""
        return f'{name}_sensor' if self.wrench_source == 'sensor' else name

    def wrench_path(self) -> str:
        return ('the F/T sensor at 1 kHz (ft_driver path)' if self.wrench_source == 'sensor'
                else f'ft/wrench at the {self.state_period_ms} ms state push')

    def command(self, name: str, short: bool) -> str:
        return (f'force_experiments {name}{" --short" if short else ""}'
                f'{" --runner live" if self.runner == "live" else ""}'
                f'{" --wrench-source sensor" if self.wrench_source == "sensor" else ""}')


# --- (a) Table I ---------------------------------------------------------------------------------
def run_table1(out: Path, short: bool, sessions: Sessions) -> list[HoldStats]:
    targets = (1.0, 3.0) if short else TARGETS_N
    session_ids = (1,) if short else (1, 2)
    hold_s = 30.0                    # the paper's protocol, short or not
    per_session: dict[int, list[HoldStats]] = {}
    traces = {}
    for session in session_ids:
        with sessions.open(100 + session, f'table1-s{session}') as bench:
            bench.wait_ready()
            per_session[session] = []
            for target in targets:
                bench.set_admittance(force_target_n=target, enabled=True)
                settle = bench.wait_settled(target, timeout_s=150.0)
                start = bench.now_ns()
                bench.sleep(hold_s)
                end = bench.now_ns()
                a = bench.arrays(start)
                h = hold_stats(a['force_t'], a['force_n'], target, start, end)
                per_session[session].append(h)
                traces[(session, target)] = ((a['force_t'] - start) / NS, a['force_n'])
                _log(f'session {session} target {target:.1f} N: settled in {settle:.0f} s, '
                     f'SD {h.sd_n:.3f} N, mean error {h.mean_error_n:+.3f} N, '
                     f'in band {h.in_band_pct:.1f} %, {h.n} samples')
    pooled = [pool_holds([per_session[s][i] for s in session_ids]) for i in range(len(targets))]
    rows = []
    for s in session_ids:
        rows += [{'session': s, **asdict(h)} for h in per_session[s]]
    rows += [{'session': 'pooled', **asdict(h)} for h in pooled]
    _write_csv(out / f'{sessions.stem("table1_force_hold")}.csv', rows)
    agree = (max(abs(per_session[1][i].mean_error_n - per_session[2][i].mean_error_n)
                 for i in range(len(targets))) if len(session_ids) == 2 else float('nan'))
    rate_hz = pooled[0].n / (len(session_ids) * (hold_s - 3.0))
    lines = ['# Table I (simulated): force hold on the mannequin bench', '',
             f'Pooled over {len(session_ids)} independently calibrated session(s), {hold_s:g} s '
             f'per hold, first 3 s discarded, |F| sampled at {rate_hz:.0f} Hz '
             f'({sessions.wrench_path()}, {sessions.runner} bench). Paper values (1 kHz sensor) '
             'in brackets.', '',
             '| Target [N] | SD [N] | Mean error [N] | In band [%] | Peak [N] |',
             '|---:|---:|---:|---:|---:|']
    for h in pooled:
        p = PAPER_TABLE1.get(h.target_n)
        ref = [f' ({v})' for v in (f'{p[0]:.3f}', f'{p[1]:+.3f}', f'{p[2]:.1f}', f'{p[3]:.2f}')
               ] if p else [''] * 4
        lines.append(f'| {h.target_n:.1f} | {h.sd_n:.3f}{ref[0]} | {h.mean_error_n:+.3f}{ref[1]} | '
                     f'{h.in_band_pct:.1f}{ref[2]} | {h.peak_n:.2f}{ref[3]} |')
    lines += ['', f'Mean SD over the holds: {np.mean([h.sd_n for h in pooled]):.3f} N '
              f'(paper 0.028 N). Every mean error inside the +/-0.05 N dead band: '
              f'{all(abs(h.mean_error_n) <= 0.05 for h in pooled)}. Sessions agree to within '
              f'{agree:.3f} N (paper 0.047 N).', '',
              f'Command: `{sessions.command("table1", short)}`']
    if sessions.wrench_source == 'sensor':
        lines += sampling_rate_comparison(out / 'table1_force_hold.csv', pooled)
    (out / f'{sessions.stem("table1_force_hold")}.md').write_text('\n'.join(lines) + '\n')
    plt = _plt()
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    for (s, target), (t, f) in traces.items():
        ax[0].plot(t, f, lw=0.5, label=f's{s} {target:g} N' if target == targets[0] else None)
        ax[0].axhline(target, color='k', lw=0.5, ls=':')
    ax[0].set(xlabel='time in hold [s]', ylabel='|F| [N]', title='Force holds')
    ax[0].axvline(3.0, color='grey', ls='--', lw=0.8)
    ax[1].errorbar([h.target_n for h in pooled], [h.mean_error_n for h in pooled],
                   yerr=[h.sd_n for h in pooled], fmt='o', capsize=3, label='simulated')
    if not short:
        ax[1].plot(list(PAPER_TABLE1), [v[1] for v in PAPER_TABLE1.values()], 'x', label='paper')
    ax[1].axhspan(-0.05, 0.05, color='g', alpha=0.1, label='dead band')
    ax[1].set(xlabel='target [N]', ylabel='mean error +/- SD [N]', title='Hold error')
    ax[1].legend()
    fig.tight_layout()
    fig.savefig(out / f'{sessions.stem("table1_force_hold")}.png', dpi=120)
    return pooled


def sampling_rate_comparison(controller_csv: Path, sensor: Sequence[HoldStats]) -> list[str]:
    """Markdown lines: the sensor path's pooled holds beside the controller path's of the same
    sessions (same seeds), when that table is in the same folder."""
    if not controller_csv.exists():
        return ['', f'(No {controller_csv.name} beside this file: run `force_experiments '
                'table1` into the same folder for the 125 Hz comparison.)']
    with open(controller_csv, encoding='utf-8') as f:
        ctrl = {float(r['target_n']): r for r in csv.DictReader(f) if r['session'] == 'pooled'}
    lines = ['', '## Sampling rate: the controller path against the sensor path', '',
             'Same sessions (seeds), same holds; only the wrench path differs.', '',
             '| Target [N] | SD [N] 125 Hz / 1 kHz | In band [%] 125 Hz / 1 kHz | '
             'Mean error [N] 125 Hz / 1 kHz | Peak [N] 125 Hz / 1 kHz |',
             '|---:|---:|---:|---:|---:|']
    for h in sensor:
        c = ctrl.get(h.target_n)
        if c is None:
            continue
        lines.append(f'| {h.target_n:.1f} | {float(c["sd_n"]):.3f} / {h.sd_n:.3f} | '
                     f'{float(c["in_band_pct"]):.1f} / {h.in_band_pct:.1f} | '
                     f'{float(c["mean_error_n"]):+.3f} / {h.mean_error_n:+.3f} | '
                     f'{float(c["peak_n"]):.2f} / {h.peak_n:.2f} |')
    return lines


# --- (b) syringe, loop on vs off -----------------------------------------------------------------
def run_syringe(out: Path, short: bool, sessions: Sessions) -> dict[str, list[EventStats]]:
    from scipy.stats import mannwhitneyu
    plan = load_plan('syringe_loop_on_off')
    set_point, volume = plan['set_point_n'], plan['volume_ml']
    duration, spacing = plan['duration_s'], plan['spacing_s']
    n_events = plan['events_short'] if short else plan['events']
    results: dict[str, list[EventStats]] = {}
    curves: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {'on': [], 'off': []}
    with sessions.open(201, 'syringe') as bench:
        bench.wait_ready()
        for cond in ('on', 'off'):
            bench.set_admittance(force_target_n=set_point, enabled=True)
            bench.wait_settled(set_point, timeout_s=150.0)
            bench.set_admittance(enabled=cond == 'on')
            bench.sleep(1.0)
            starts = []
            for k in range(n_events):
                vol = volume if k % 2 == 0 else -volume
                starts.append((bench.syringe(vol, duration), vol))
                bench.sleep(spacing)
            a = bench.arrays(starts[0][0] - NS)
            results[cond] = [event_stats(a['force_t'], a['force_n'], a['tcp_t'], a['tcp_z'],
                                         t, vol, window_s=spacing - 0.5)
                             for t, vol in starts]
            for t, vol in starts:
                sel = (a['force_t'] >= t - NS // 2) & (a['force_t'] < t + 5 * NS)
                base = a['force_n'][(a['force_t'] >= t - NS // 2) & (a['force_t'] < t)].mean()
                curves[cond].append(((a['force_t'][sel] - t) / NS,
                                     np.sign(vol) * (a['force_n'][sel] - base)))
            ev = results[cond]
            _log(f'loop {cond}: {len(ev)} events, peak {np.mean([e.peak_n for e in ev]):.2f} N, '
                 f'travel {np.mean([e.travel_mm for e in ev]):.3f} mm, return '
                 f'{np.mean([e.return_rate_n_s for e in ev]):.2f} N/s')
    bench_rows = [{'condition': c, **asdict(e)} for c, evs in results.items() for e in evs]
    _write_csv(out / f'{sessions.stem("syringe_loop_on_off")}.csv', bench_rows)

    def col(c: str, name: str) -> np.ndarray:
        return np.array([getattr(e, name) for e in results[c]])

    lines = ['# Syringe injections and withdrawals, loop on vs off (simulated)', '',
             f'Set point {set_point} N; events alternate +/-{volume:g} mL '
             f'over {duration:g} s every {spacing:g} s; {n_events} events per '
             'condition. Means over events; two-sided Mann-Whitney U between conditions.', '',
             '| Metric | Loop on | Loop off | Paper (on / off) | U | p |',
             '|---|---:|---:|---|---:|---:|']
    paper = {'peak_n': '0.83 / 0.74 N', 'travel_mm': '0.13 / 0.005 mm',
             'return_rate_n_s': '0.23 / 0.13 N/s'}
    for name, label, fmt in (('peak_n', 'Peak [N]', '{:.3f}'),
                             ('travel_mm', 'Probe travel per event [mm]', '{:.3f}'),
                             ('return_rate_n_s', 'Post-peak return rate [N/s]', '{:.3f}')):
        on, off = col('on', name), col('off', name)
        test = mannwhitneyu(on, off, alternative='two-sided')
        lines.append(f'| {label} | {fmt.format(on.mean())} | {fmt.format(off.mean())} | '
                     f'{paper[name]} | {test.statistic:.0f} | {test.pvalue:.2g} |')
    lines += ['', f'Command: `{sessions.command("syringe", short)}`']
    (out / f'{sessions.stem("syringe_loop_on_off")}.md').write_text('\n'.join(lines) + '\n')
    plt = _plt()
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    for cond, color in (('on', 'tab:blue'), ('off', 'tab:orange')):
        for t, e in curves[cond]:
            ax[0].plot(t, e, color=color, lw=0.4, alpha=0.5)
        ax[0].plot([], [], color=color, label=f'loop {cond}')
    ax[0].set(xlabel='time from event start [s]', ylabel='excursion from baseline [N]',
              title='Event responses')
    ax[0].legend()
    ax[1].boxplot([col('on', 'return_rate_n_s'), col('off', 'return_rate_n_s')])
    ax[1].set_xticks([1, 2], ['loop on', 'loop off'])
    ax[1].set(ylabel='post-peak return rate [N/s]', title='Return rate per event')
    fig.tight_layout()
    fig.savefig(out / f'{sessions.stem("syringe_loop_on_off")}.png', dpi=120)
    return results


# --- (c) safety run ------------------------------------------------------------------------------
def run_safety(out: Path, short: bool, sessions: Sessions) -> list:
    plan = load_plan('safety_run')
    volumes = plan['volumes_ml_short'] if short else plan['volumes_ml']
    spacing = plan['spacing_s_short'] if short else plan['spacing_s']
    set_point, rate = plan['set_point_n'], plan['rate_ml_s']
    with sessions.open(301, 'safety') as bench:
        bench.wait_ready()
        bench.set_admittance(force_target_n=set_point, enabled=True)
        bench.wait_settled(set_point, timeout_s=150.0)
        t0 = bench.now_ns()
        starts = []
        for vol in volumes:
            starts.append(bench.syringe(vol, vol / rate))
            bench.sleep(spacing)
        a = bench.arrays(t0 - NS)
        safety = bench.safety_log()
    rows = []
    for k, (start, vol) in enumerate(zip(starts, volumes, strict=True)):
        end = start + int(spacing * NS)
        sel = (a['force_t'] >= start) & (a['force_t'] < end)
        eps = retreat_episodes(a['force_t'][sel], a['force_n'][sel])
        retreats = [s for s in safety if start <= s[0] < end and s[2] == 'force_retreat']
        rows.append({'injection': k + 1, 'volume_ml': vol,
                     'peak_n': float(a['force_n'][sel].max()),
                     'passed_5n': bool(eps), 'retreat_fired': bool(retreats),
                     'above_5n_s': sum(e.above_retreat_s for e in eps) if eps else 0.0,
                     'to_below_4_5n_s': eps[0].to_below_warn_s if eps else 0.0})
        _log(f'injection {k + 1} ({vol:g} mL): peak {rows[-1]["peak_n"]:.2f} N, '
             f'retreat {"fired" if retreats else "not needed"}')
    _write_csv(out / f'{sessions.stem("safety_retreat")}.csv', rows)
    crossed = [r for r in rows if r['passed_5n']]
    lines = ['# Safety run at the 4.0 N set point (simulated)', '',
             f'Injections of {", ".join(f"{v:g}" for v in volumes)} mL at '
             f'{rate:g} mL/s, {spacing:g} s apart, loop on.', '',
             '| Injection | Volume [mL] | Peak [N] | Past 5 N | Retreat fired | Above 5 N [s] '
             '| Back under 4.5 N [s] |', '|---:|---:|---:|---|---|---:|---:|']
    for r in rows:
        lines.append(f'| {r["injection"]} | {r["volume_ml"]:g} | {r["peak_n"]:.2f} | '
                     f'{"yes" if r["passed_5n"] else "no"} | '
                     f'{"yes" if r["retreat_fired"] else "no"} | {r["above_5n_s"]:.2f} | '
                     f'{r["to_below_4_5n_s"]:.2f} |')
    if crossed:
        lines += ['', f'{len(crossed)} of {len(rows)} injections drove |F| past 5 N (paper: 4 of '
                  f'5); above 5 N for {min(r["above_5n_s"] for r in crossed):.2f}-'
                  f'{max(r["above_5n_s"] for r in crossed):.2f} s (paper 0.12-1.19 s), back '
                  f'under 4.5 N within {min(r["to_below_4_5n_s"] for r in crossed):.2f}-'
                  f'{max(r["to_below_4_5n_s"] for r in crossed):.2f} s (paper 1.0-1.4 s).']
    lines += ['', f'Command: `{sessions.command("safety", short)}`']
    (out / f'{sessions.stem("safety_retreat")}.md').write_text('\n'.join(lines) + '\n')
    plt = _plt()
    fig, ax = plt.subplots(figsize=(10, 4))
    ax.plot((a['force_t'] - t0) / NS, a['force_n'], lw=0.6, label='|F| (ft/wrench)')
    for y, c, lab in ((4.5, 'orange', 'warning 4.5 N'), (5.0, 'red', 'retreat 5 N'),
                      (set_point, 'k', 'set point')):
        ax.axhline(y, color=c, ls='--', lw=0.8, label=lab)
    for s in starts:
        ax.axvline((s - t0) / NS, color='grey', lw=0.5)
    ax.set(xlabel='time [s]', ylabel='|F| [N]', title='Safety retreat run')
    ax.legend(loc='lower right')
    fig.tight_layout()
    fig.savefig(out / f'{sessions.stem("safety_retreat")}.png', dpi=120)
    return rows


EXPERIMENTS = {'table1': run_table1, 'syringe': run_syringe, 'safety': run_safety}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('experiments', nargs='+', choices=[*EXPERIMENTS, 'all'])
    ap.add_argument('--short', action='store_true', help='the shortened CI version')
    ap.add_argument('--out', type=Path, default=ROOT / 'results')
    ap.add_argument('--runner', choices=('lockstep', 'live'), default='lockstep',
                    help='lockstep: the cores on one simulated clock (default); live: the '
                         'sim_force stack as processes over DDS and TCP, in real time')
    ap.add_argument('--state-period-ms', type=int, default=8,
                    help='20004 state push period the bridge asks for (ft/wrench rate)')
    ap.add_argument('--wrench-source', choices=('controller', 'sensor'), default='controller',
                    help='controller: ft/wrench from the FR5 state push (default); sensor: the '
                         'F/T sensor at 1 kHz through ft_driver (lockstep runner); its files '
                         'are <name>_sensor.*')
    args = ap.parse_args(argv)
    try:
        sessions = Sessions(args.runner, args.state_period_ms, args.wrench_source)
    except ValueError as exc:
        ap.error(str(exc))
    args.out.mkdir(parents=True, exist_ok=True)
    names = list(EXPERIMENTS) if 'all' in args.experiments else args.experiments
    for name in names:
        _log(f'{name}{" (short)" if args.short else ""} on the {args.runner} bench -> '
             f'{args.out}')
        EXPERIMENTS[name](args.out, args.short, sessions)
    return 0


if __name__ == '__main__':
    sys.exit(main())
