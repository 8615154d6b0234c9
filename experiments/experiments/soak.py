"""Soak: the simulated monitoring graph for a long time, its memory and its supervisor's ticks.

    .venv/bin/python -m experiments.soak --duration-s 1800 --out soak/      # the documented run
    .venv/bin/python -m experiments.soak --duration-s 180 --warmup-s 60      # CI's 3 minutes

Starts ``scripts/run_nodes --stack sim_monitoring`` (phantom_sim with the FR5 emulator over TCP,
fr5_bridge, us_perception with the U-Net, dimc_controller, force_admittance, safety_supervisor;
each its own process, DDS between them) from the blind pose ``--pose``, and runs one rclpy node
here that watches it as the monitor console does (``experiments.monitoring.Monitor``: the
task-view verdict, the supervisor's |F| and events) and keeps the tissue changing: once the view
is held (or after the warm-up, whichever is first) the phantom's lumen is filled and withdrawn
through ``sim/syringe_cmd`` again and again (``--fill-ml`` over ``--fill-s``, ``--plateau-s``
full, the same back, ``--plateau-s`` empty).

Measured, printed at the end and written to ``OUT/summary.json`` (with ``OUT/memory.csv``, one row
per sample and node, and the nodes' logs):

- **memory**: each node's resident set (``VmRSS``) every ``--sample-s``; growth is the median of
  the last three samples against the median of the three at the end of the warm-up (start-up,
  the model's load and the first Find allocate; a leak grows after that);
- **supervisor ticks**: the supervisor counts its own fixed-rate evaluations and those more
  than two tick periods (16 ms at 125 Hz) after the one before (``safety/status``: ``ticks``,
  ``late_ticks``, ``max_tick_gap_s``): the stated bound is one whole period unevaluated;
- the run as the monitor console scores it: time to the first task-relevant view, the fraction
  held after it, |F| peak, the supervisor's retreats by reason; the syringe cycles done;
- **where the time goes**: each node's CPU (user + system, ``/proc/PID/stat``) after the warm-up,
  in % of one core.

``--load N`` runs N busy processes beside the stack (overload: two saturate these 2 cores), so
the same numbers say what overload does: how often the supervisor retreated and why, its late
ticks, and whether the view was still held.

Exit 0 when every node is still running at the end, every node's memory grew less than
``--max-growth`` (5 %), the supervisor ticked at least 90 % of its nominal count, and |F| stayed
below 5.5 N; else 1, saying which failed. The view is reported, not judged (the blind test and
the monitoring test judge it).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from statistics import median

import rclpy
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.time import Time

from experiments.live import ROOT, RUNNER, _die_with_parent, free_port_overrides
from experiments.monitoring import Monitor
from rus_common import qos
from rus_interfaces.msg import DimcState, ImageFeatures, SafetyState, SyringeCommand

STACK = 'sim_monitoring'
SIM = 'phantom_sim_monitoring'
CONFIG = ROOT / 'config'
PEAK_LIMIT_N = 5.5
MIN_TICK_FRACTION = 0.9
_STARTED = re.compile(r'\[run_nodes\] started (\S+) \(pid (\d+)\)')


class _Watcher(Node):
    """The soak's eyes and hands: the monitor's streams, the supervisor's last state, the
    syringe."""

    def __init__(self, context: Context) -> None:
        super().__init__('soak_watcher', context=context)
        self.lock = threading.Lock()
        self.monitor = Monitor()
        self.safety: SafetyState | None = None
        self.ticks: dict[str, float] | None = None             # the newest safety/status values
        self.first_ticks: tuple[float, int] | None = None      # (monotonic s, ticks) of the first
        self.held = False
        self.features = 0
        self.syringe_pub = self.create_publisher(SyringeCommand, 'sim/syringe_cmd',
                                                 qos.state_stream())
        self.create_subscription(DimcState, 'dimc/state', self._on_dimc, qos.state_stream())
        self.create_subscription(ImageFeatures, 'us/features', self._on_features, qos.sensor())
        self.create_subscription(SafetyState, 'safety/state', self._on_safety,
                                 qos.latched_state())
        self.create_subscription(DiagnosticArray, 'safety/status', self._on_status,
                                 qos.state_stream())

    def now_ns(self) -> int:
        return self.get_clock().now().nanoseconds

    def _on_dimc(self, msg: DimcState) -> None:
        with self.lock:
            self.monitor.on_dimc(Time.from_msg(msg.header.stamp).nanoseconds, msg.mode)

    def _on_features(self, msg: ImageFeatures) -> None:
        with self.lock:
            self.features += 1
            self.held = self.monitor.on_features(
                Time.from_msg(msg.header.stamp).nanoseconds, msg.area, msg.dx,
                msg.largest_component_fraction, msg.valid)

    def _on_safety(self, msg: SafetyState) -> None:
        now = self.now_ns()
        with self.lock:
            self.safety = msg
            self.monitor.on_safety(now, msg.level, msg.reason)
            self.monitor.on_force(now, msg.force_norm_n)

    def _on_status(self, msg: DiagnosticArray) -> None:
        for st in msg.status:
            values = {kv.key: float(kv.value) for kv in st.values}
            with self.lock:
                self.ticks = values
                if self.first_ticks is None:
                    self.first_ticks = (time.monotonic(), int(values['ticks']))

    def syringe(self, volume_ml: float, duration_s: float) -> None:
        msg = SyringeCommand(volume_ml=float(volume_ml), duration_s=float(duration_s))
        msg.header.stamp = self.get_clock().now().to_msg()
        self.syringe_pub.publish(msg)


def rss_kib(pid: int) -> int | None:
    """The process's resident set [KiB] (``/proc/PID/status`` VmRSS); None once it is gone."""
    try:
        with open(f'/proc/{pid}/status', encoding='ascii') as f:
            for line in f:
                if line.startswith('VmRSS:'):
                    return int(line.split()[1])
    except (FileNotFoundError, ProcessLookupError):
        return None
    return None


def cpu_s(pid: int) -> float | None:
    """The process's CPU time so far, user + system [s] (``/proc/PID/stat``); None once gone."""
    try:
        fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    except (FileNotFoundError, ProcessLookupError):
        return None
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def _busy(stop) -> None:
    """One core's worth of other work (``--load``)."""
    x = 0
    while not stop.is_set():
        for _ in range(100_000):
            x = (x * 1103515245 + 12345) & 0xFFFFFFFF


def node_pids(stderr_path: Path) -> dict[str, int]:
    """The node processes run_nodes reported starting, by node name."""
    text = stderr_path.read_text(errors='replace') if stderr_path.exists() else ''
    return {name: int(pid) for name, pid in _STARTED.findall(text)}


def growth(samples: list[tuple[float, int]], warmup_s: float) -> dict:
    """Memory growth of one node from ``(t_s, rss_kib)`` samples: the median of the last three
    against the median of the three at or before the end of the warm-up."""
    base = [r for t, r in samples if t <= warmup_s][-3:] or [r for _, r in samples][:3]
    end = [r for _, r in samples][-3:]
    b, e = median(base), median(end)
    return {'rss_warm_mib': round(b / 1024, 1), 'rss_end_mib': round(e / 1024, 1),
            'rss_peak_mib': round(max(r for _, r in samples) / 1024, 1),
            'growth': round((e - b) / b, 4)}


class SyringeCycle:
    """Fill, plateau, withdraw, plateau, again; ``step(t_s)`` sends what is due."""

    def __init__(self, send, fill_ml: float, fill_s: float, plateau_s: float) -> None:
        self.send, self.fill_ml, self.fill_s = send, fill_ml, fill_s
        self.phase_s = fill_s + plateau_s
        self.start_s: float | None = None
        self.sent = 0

    def step(self, t_s: float) -> None:
        if self.start_s is None:
            self.start_s = t_s
        due = int((t_s - self.start_s) // self.phase_s) + 1
        while self.sent < due:
            self.send(self.fill_ml if self.sent % 2 == 0 else -self.fill_ml, self.fill_s)
            self.sent += 1

    @property
    def cycles(self) -> float:
        return self.sent / 2


def run(args: argparse.Namespace) -> int:
    out = Path(args.out)
    logs = out / 'logs'
    logs.mkdir(parents=True, exist_ok=True)
    runner_err = out / 'run_nodes.err'
    cmd = [sys.executable, str(RUNNER), '--stack', STACK, '--log-dir', str(logs),
           '-p', f'{SIM}:start_pose:={args.pose}', *free_port_overrides(SIM)]
    proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                            stderr=open(runner_err, 'w'), env=dict(os.environ),
                            preexec_fn=_die_with_parent)
    context = Context()
    rclpy.init(context=context)
    watcher = _Watcher(context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(watcher)
    spin = threading.Thread(target=executor.spin, daemon=True)
    spin.start()
    memory: dict[str, list[tuple[float, int]]] = {}
    died: dict[str, float] = {}
    pids: dict[str, int] = {}
    cycle = SyringeCycle(watcher.syringe, args.fill_ml, args.fill_s, args.plateau_s)
    cpu: dict[str, list[tuple[float, float]]] = {}
    stop_load = multiprocessing.Event()
    load = [multiprocessing.Process(target=_busy, args=(stop_load,), daemon=True)
            for _ in range(args.load)]
    for p in load:
        p.start()
    t0 = time.monotonic()
    next_sample = 0.0
    next_print = args.print_s
    try:
        while (t := time.monotonic() - t0) < args.duration_s:
            if proc.poll() is not None:
                died.setdefault('run_nodes', t)
                break
            if len(pids) < len(STACK_NODES):
                pids = node_pids(runner_err)
            if t >= next_sample:
                next_sample += args.sample_s
                for name, pid in pids.items():
                    r, c = rss_kib(pid), cpu_s(pid)
                    if r is None or c is None:
                        died.setdefault(name, t)
                    else:
                        memory.setdefault(name, []).append((t, r))
                        cpu.setdefault(name, []).append((t, c))
            with watcher.lock:
                held = watcher.held
            if cycle.start_s is not None or held or t >= args.warmup_s:
                cycle.step(t)
            if t >= next_print:
                next_print += args.print_s
                print(_line(t, watcher, cycle), flush=True)
            time.sleep(0.1)
        with watcher.lock:
            state, first = watcher.ticks, watcher.first_ticks
            summary = watcher.monitor.summary(watcher.now_ns())
            features = watcher.features
        end = time.monotonic()
        wall_s = end - t0
        # The ticks the supervisor owes from its first state to the end, at its rate.
        nominal = None if first is None else first[1] + (end - first[0]) * SUPERVISOR_RATE_HZ
    finally:
        stop_load.set()
        for p in load:
            p.join(timeout=5)
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        executor.shutdown(timeout_sec=1.0)
        spin.join(timeout=5.0)       # (a spin thread alive at exit aborts the process: rc -6)
        watcher.destroy_node()
        rclpy.try_shutdown(context=context)

    with open(out / 'memory.csv', 'w', encoding='utf-8') as f:
        f.write('node,t_s,rss_kib\n')
        for name, samples in sorted(memory.items()):
            for t, r in samples:
                f.write(f'{name},{t:.1f},{r}\n')
    report = summarize(args, wall_s, memory, died, state, nominal, summary, features, cycle)
    report['cpu_percent'] = cpu_percent(cpu, args.warmup_s)
    report['load_processes'] = args.load
    (out / 'summary.json').write_text(json.dumps(report, indent=1), encoding='utf-8')
    print(format_report(report))
    return 0 if report['passed'] else 1


def _yaml(name: str) -> dict:
    return yaml.safe_load((CONFIG / name).read_text(encoding='utf-8'))


STACK_NODES = tuple(_yaml('stacks.yaml')['stacks'][STACK])
SUPERVISOR_RATE_HZ = float(
    _yaml('safety_supervisor.yaml')['safety_supervisor']['ros__parameters']['rate_hz'])


def cpu_percent(cpu: dict[str, list[tuple[float, float]]], warmup_s: float) -> dict:
    """Each node's share of one core after the warm-up [%]: where the graph's time goes."""
    out = {}
    for name, samples in sorted(cpu.items()):
        after = [(t, c) for t, c in samples if t >= warmup_s] or samples
        (t_a, c_a), (t_b, c_b) = after[0], after[-1]
        if t_b > t_a:
            out[name] = round(100.0 * (c_b - c_a) / (t_b - t_a), 1)
    return out


def summarize(args, wall_s: float, memory: dict, died: dict, state: dict | None,
              nominal: float | None, summary: dict, features: int, cycle: SyringeCycle) -> dict:
    nodes = {name: growth(samples, args.warmup_s) for name, samples in sorted(memory.items())
             if len(samples) >= 2}
    nominal = round(nominal) if nominal is not None else None
    ticks = {'ticks': None, 'late_ticks': None, 'max_tick_gap_ms': None, 'retreats': None,
             'nominal': nominal}
    if state is not None:                    # the newest safety/status
        ticks.update(ticks=int(state['ticks']), late_ticks=int(state['late_ticks']),
                     max_tick_gap_ms=round(state['max_tick_gap_s'] * 1e3, 1),
                     retreats=int(state['retreat_count']))
    failures = []
    missing = [n for n in STACK_NODES if n not in nodes]
    if died or missing:
        failures.append(f'nodes gone: {sorted(set(died) | set(missing))}')
    grown = {n: g['growth'] for n, g in nodes.items() if g['growth'] >= args.max_growth}
    if grown:
        failures.append(f'memory grew >= {100 * args.max_growth:g} %: {grown}')
    if nominal is None or ticks['ticks'] < MIN_TICK_FRACTION * nominal:
        failures.append(f"supervisor ticked {ticks['ticks']} of {nominal} nominal")
    peak = summary.get('force_peak_n')
    if peak is not None and peak >= PEAK_LIMIT_N:
        failures.append(f'|F| peak {peak:.2f} N >= {PEAK_LIMIT_N} N')
    return {
        'duration_s': round(wall_s, 1), 'warmup_s': args.warmup_s, 'pose': args.pose,
        'memory': nodes, 'max_growth_allowed': args.max_growth,
        'supervisor': ticks, 'late_tick_bound_ms': round(2e3 / SUPERVISOR_RATE_HZ, 1),
        'features': features, 'features_hz': round(features / wall_s, 1),
        'syringe_cycles': cycle.cycles,
        'time_to_first_view_s': summary.get('time_to_first_view_s'),
        'held_fraction_after_first_view': summary.get('held_fraction_after_first_view'),
        'force_peak_n': peak, 'supervisor_reasons': summary.get('supervisor_reasons'),
        'passed': not failures, 'failures': failures}


def format_report(r: dict) -> str:
    lines = [f"soak: {r['duration_s']:.0f} s of {STACK} from {r['pose']} "
             f"(warm-up {r['warmup_s']:g} s), {r['syringe_cycles']:g} syringe cycles"]
    for name, g in r['memory'].items():
        lines.append(f"  {name:24s} RSS {g['rss_warm_mib']:7.1f} -> {g['rss_end_mib']:7.1f} MiB "
                     f"({100 * g['growth']:+.2f} %, peak {g['rss_peak_mib']:.1f})")
    if r.get('cpu_percent'):
        lines.append('  CPU after the warm-up (% of one core): ' + ', '.join(
            f'{n} {v:g}' for n, v in r['cpu_percent'].items())
            + (f"; beside {r['load_processes']} busy processes" if r.get('load_processes')
               else ''))
    s = r['supervisor']
    lines.append(f"  supervisor: {s['ticks']} ticks of {s['nominal']} nominal, {s['late_ticks']} "
                 f"late (> {r['late_tick_bound_ms']:g} ms after the one before), longest gap "
                 f"{s['max_tick_gap_ms']} ms, {s['retreats']} retreats "
                 f"{r['supervisor_reasons']}")
    lines.append(f"  features {r['features']} ({r['features_hz']:g} Hz); first view "
                 f"{r['time_to_first_view_s']} s, held {r['held_fraction_after_first_view']} "
                 f"after it; |F| peak {r['force_peak_n']} N")
    lines.append('  PASSED' if r['passed'] else '  FAILED: ' + '; '.join(r['failures']))
    return '\n'.join(lines)


def _line(t: float, w: _Watcher, cycle: SyringeCycle) -> str:
    with w.lock:
        s, k = w.safety, w.ticks
        held = w.held
    level = '-' if s is None else f'level {s.level}{" " + s.reason if s.reason else ""}'
    ticks = '' if k is None else f", ticks {k['ticks']:.0f} ({k['late_ticks']:.0f} late)"
    return (f'[soak] t={t:6.0f} s  {"VIEW HELD" if held else "no view"}  {level}{ticks}  '
            f'syringe cycles {cycle.cycles:g}')


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--duration-s', type=float, default=1800.0)
    ap.add_argument('--warmup-s', type=float, default=60.0,
                    help='memory baseline at the end of this (start-up, model load, Find)')
    ap.add_argument('--sample-s', type=float, default=5.0, help='memory sample period')
    ap.add_argument('--print-s', type=float, default=30.0, help='progress line period')
    ap.add_argument('--pose', default='pose2', help='blind start pose (sim_phantom.blind_poses)')
    ap.add_argument('--fill-ml', type=float, default=80.0)
    ap.add_argument('--fill-s', type=float, default=20.0)
    ap.add_argument('--plateau-s', type=float, default=10.0)
    ap.add_argument('--max-growth', type=float, default=0.05,
                    help='largest memory growth per node after the warm-up (fraction)')
    ap.add_argument('--load', type=int, default=0, metavar='N',
                    help='run N busy processes beside the stack (overload: two saturate 2 cores)')
    ap.add_argument('--out', default='soak', help='summary.json, memory.csv and the logs')
    args = ap.parse_args(argv)
    if not (args.duration_s > args.warmup_s > 0 and args.sample_s > 0 and args.fill_s > 0):
        ap.error('need duration_s > warmup_s > 0, sample_s > 0, fill_s > 0')
    return run(args)


if __name__ == '__main__':
    raise SystemExit(main())
