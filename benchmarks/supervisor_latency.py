#!/usr/bin/env python3
"""Cross-process reaction latency of the safety supervisor, against a bare rclpy relay.

    .venv/bin/python benchmarks/supervisor_latency.py [--crossings 600] [--json PATH]

Starts ``safety_supervisor`` (``config/safety_supervisor.yaml``) and ``benchmarks/relay.py`` as
child processes on a private DDS domain (random ``ROS_DOMAIN_ID`` in 100..200, discovery limited
to localhost), then streams ``ft/wrench`` at 500 Hz: about 4.0 N, now and then one step to 5.5 N
(the retreat crossing, held for a few samples), back to 4.0 N so the retreat clears (< 4.5 N).

Each crossing sample is also sent to the relay on ``bench/relay_in``; the two publishes alternate
in order from one crossing to the next. Latency is the time from just before publishing the
crossing sample to the reception, in this process, of the first ``safety/cmd_twist`` with
``linear.z < 0`` after it (supervisor), or of the first ``bench/relay_out`` after it (relay).
Both ends are read on this process's monotonic clock. The ``stamp`` rows split the path: the
responder's header stamp (its system clock, same host) minus the crossing's system time is the
forward path plus processing; the rest is the return path.

Target: supervisor p99 <= 2 ms and <= 2x the relay's p99. The exit code is 0 whatever the
verdict; it is non-zero only when a child process fails to start (or dies during the run).
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import rclpy
from geometry_msgs.msg import TwistStamped, WrenchStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from rus_common import qos
from rus_interfaces.msg import SafetyState

ROOT = Path(__file__).resolve().parent.parent
VENV_BIN = ROOT / '.venv' / 'bin'
SUPERVISOR_EXE = VENV_BIN / 'safety_supervisor'
PARAMS_FILE = ROOT / 'config' / 'safety_supervisor.yaml'
RELAY_SCRIPT = Path(__file__).resolve().parent / 'relay.py'

LOW_FORCE_N = 4.0       # below warn (4.5 N): the retreat clears
HIGH_FORCE_N = 5.5      # at or above retreat (5.0 N)
TARGET_P99_MS = 2.0
TARGET_RATIO = 2.0
EXIT_START_FAILED = 2
EXIT_CHILD_DIED = 3
RETREAT_LEVEL = SafetyState.RETREAT


# ----------------------------------------------------------------------------- children
class Child:
    """A node process with its output in a log file."""

    def __init__(self, name: str, cmd: list[str], env: dict[str, str], log_dir: Path) -> None:
        self.name = name
        self.cmd = cmd
        self.log_path = log_dir / f'{name}.log'
        self._log = open(self.log_path, 'wb')
        # Own session: a terminal's Ctrl-C reaches this process only, which stops the children.
        self.proc = subprocess.Popen(cmd, stdout=self._log, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL, env=env, start_new_session=True)

    def alive(self) -> bool:
        return self.proc.poll() is None

    def tail(self, lines: int = 20) -> str:
        try:
            text = self.log_path.read_text(errors='replace').splitlines()
        except OSError:
            return ''
        return '\n'.join(f'    {line}' for line in text[-lines:])


def stop_children(children: list[Child], grace_s: float = 5.0) -> None:
    """SIGINT, wait up to ``grace_s``, then SIGKILL; each child by its own pid."""
    for c in children:
        if c.alive():
            try:
                c.proc.send_signal(signal.SIGINT)
            except ProcessLookupError:
                pass
    deadline = time.monotonic() + grace_s
    for c in children:
        try:
            c.proc.wait(timeout=max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            c.proc.kill()
            c.proc.wait()
        c._log.close()


class StartError(RuntimeError):
    pass


# ----------------------------------------------------------------------------- measurement
@dataclass
class Stream:
    """Latency bookkeeping of one responder. Written by the publisher and executor threads;
    every shared field is a single reference assigned under the GIL."""

    name: str
    pending: tuple[int, int, int] | None = None    # (crossing, t_mono_ns, t_wall_ns)
    latencies_ns: dict[int, int] = field(default_factory=dict)
    stamp_ns: dict[int, int] = field(default_factory=dict)
    missed: list[int] = field(default_factory=list)
    skipped: list[int] = field(default_factory=list)
    received: int = 0
    clear: bool = True          # last message received did not retreat

    def arm(self, k: int, t_mono_ns: int, t_wall_ns: int) -> None:
        prev = self.pending
        if prev is not None:
            self.missed.append(prev[0])
        self.pending = (k, t_mono_ns, t_wall_ns)

    def skip(self, k: int) -> None:
        prev = self.pending
        if prev is not None:
            self.missed.append(prev[0])
        self.pending = None
        self.skipped.append(k)

    def respond(self, t_recv_ns: int, stamp_ns: int) -> None:
        p = self.pending
        if p is None:
            return
        self.pending = None
        self.latencies_ns[p[0]] = t_recv_ns - p[1]
        self.stamp_ns[p[0]] = stamp_ns - p[2]


class Bench(Node):

    def __init__(self) -> None:
        # No parameter services or rosout: fewer entities for this process's executor to scan
        # per wake-up, so less of the receive path is the benchmark's own overhead.
        super().__init__('supervisor_latency_bench', start_parameter_services=False,
                         enable_rosout=False)
        self.sup = Stream('supervisor')
        self.relay = Stream('relay')
        self.state_reasons: dict[str, int] = {}
        self.other_retreats: list[tuple[float, int, str]] = []   # (t_s, crossings sent, reason)
        self.t0_ns = time.perf_counter_ns()
        self.crossings_sent = 0
        self.streaming = False      # retreats are only counted while the wrench stream runs
        self._last_state: tuple[int, str] | None = None
        self.wrench_pub = self.create_publisher(WrenchStamped, 'ft/wrench', qos.sensor())
        self.relay_pub = self.create_publisher(WrenchStamped, 'bench/relay_in', qos.sensor())
        cmd_qos = qos.command(qos.SAFETY_CMD_PERIOD_S)
        self.cmd_sub = self.create_subscription(
            TwistStamped, 'safety/cmd_twist', self._on_cmd, cmd_qos)
        self.relay_sub = self.create_subscription(
            TwistStamped, 'bench/relay_out', self._on_relay, cmd_qos)
        self.create_subscription(SafetyState, 'safety/state', self._on_state,
                                 qos.latched_state())

    def _on_cmd(self, msg: TwistStamped) -> None:
        t = time.perf_counter_ns()
        s = self.sup
        s.received += 1
        if msg.twist.linear.z < 0.0:
            s.clear = False
            st = msg.header.stamp
            s.respond(t, st.sec * 1_000_000_000 + st.nanosec)
        else:
            s.clear = True

    def _on_relay(self, msg: TwistStamped) -> None:
        t = time.perf_counter_ns()
        self.relay.received += 1
        st = msg.header.stamp
        self.relay.respond(t, st.sec * 1_000_000_000 + st.nanosec)

    def _on_state(self, msg: SafetyState) -> None:
        key = (msg.level, msg.reason)
        if key != self._last_state and msg.level == RETREAT_LEVEL and self.streaming:
            self.state_reasons[msg.reason] = self.state_reasons.get(msg.reason, 0) + 1
            if msg.reason != 'force_retreat':
                t_s = (time.perf_counter_ns() - self.t0_ns) * 1e-9
                self.other_retreats.append((round(t_s, 3), self.crossings_sent, msg.reason))
        self._last_state = key

    def discovered(self) -> dict[str, bool]:
        return {
            'ft/wrench subscriber (supervisor)': self.wrench_pub.get_subscription_count() > 0,
            'safety/cmd_twist publisher (supervisor)': self.cmd_sub.get_publisher_count() > 0,
            'bench/relay_in subscriber (relay)': self.relay_pub.get_subscription_count() > 0,
            'bench/relay_out publisher (relay)': self.relay_sub.get_publisher_count() > 0,
        }


@dataclass
class PublisherStats:
    samples: int = 0
    t_first_ns: int = 0
    t_last_ns: int = 0
    intervals_ns: list[int] = field(default_factory=list)
    late: int = 0               # samples more than one period behind schedule (rescheduled)
    crossings: int = 0
    # Set when the stream thread has returned; waited on instead of Thread.join alone, which a
    # KeyboardInterrupt can cut short.
    done: threading.Event = field(default_factory=threading.Event)

    def count(self) -> None:
        t = time.perf_counter_ns()
        if self.samples == 0:
            self.t_first_ns = t
        else:
            self.intervals_ns.append(t - self.t_last_ns)
        self.samples += 1
        self.t_last_ns = t


def wrench(force_z: float) -> WrenchStamped:
    msg = WrenchStamped()
    msg.header.frame_id = 'probe'
    msg.wrench.force.z = force_z
    return msg


def set_stamp(msg: WrenchStamped, t_wall_ns: int) -> None:
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t_wall_ns, 1_000_000_000)


def publish_pattern(bench: Bench, args: argparse.Namespace, stop: threading.Event,
                    stats: PublisherStats) -> None:
    try:
        _publish_pattern(bench, args, stop, stats)
    finally:
        bench.streaming = False
        stats.done.set()


def _publish_pattern(bench: Bench, args: argparse.Namespace, stop: threading.Event,
                     stats: PublisherStats) -> None:
    """The wrench stream with its crossings; runs in its own thread.

    Pacing is an absolute schedule on ``perf_counter`` with ``time.sleep``, which releases the
    GIL, so the receiving executor thread is never held off by a spinning publisher. A sample
    more than one period late is rescheduled from now rather than sent in a burst.
    """
    rng = random.Random(args.seed)
    period_ns = int(round(1e9 / args.rate))
    low, high = wrench(LOW_FORCE_N), wrench(HIGH_FORCE_N)
    total = args.warmup + args.crossings
    tail = max(args.low_max, int(0.1 * args.rate))   # after the last crossing: let it clear
    k = 0                                              # crossings sent
    hold_left = 0                                      # high samples left after a crossing
    low_left = int(round(args.lead_in_s * args.rate))  # low samples before the next crossing
    next_ns = time.perf_counter_ns()
    bench.streaming = True
    while not stop.is_set():
        if hold_left > 0:
            msg, hold_left = high, hold_left - 1
        elif low_left > 0:
            msg, low_left = low, low_left - 1
        elif k < total:
            msg = None
        else:
            break
        next_ns += period_ns
        now = time.perf_counter_ns()
        if next_ns > now:
            time.sleep((next_ns - now) * 1e-9)
        elif now - next_ns > period_ns:
            stats.late += 1
            next_ns = now
        if msg is None:
            crossing(bench, high, k)
            k += 1
            stats.crossings = bench.crossings_sent = k
            hold_left = args.hold - 1
            low_left = rng.randint(args.low_min, args.low_max) if k < total else tail
        else:
            set_stamp(msg, time.time_ns())
            bench.wrench_pub.publish(msg)
        stats.count()


def crossing(bench: Bench, high: WrenchStamped, k: int) -> None:
    """Publish crossing ``k`` to the supervisor and the relay, in alternating order; each
    responder is armed with the time taken just before its own publish."""
    for target in ((bench.sup, bench.relay) if k % 2 == 0 else (bench.relay, bench.sup)):
        t_wall = time.time_ns()
        set_stamp(high, t_wall)
        if target is bench.sup:
            if bench.sup.clear:
                bench.sup.arm(k, time.perf_counter_ns(), t_wall)
            else:
                # Still retreating from before: the next z < 0 would not be this crossing's.
                bench.sup.skip(k)
            bench.wrench_pub.publish(high)
        else:
            bench.relay.arm(k, time.perf_counter_ns(), t_wall)
            bench.relay_pub.publish(high)


# ----------------------------------------------------------------------------- statistics
def percentile(sorted_values: list[float], q: float) -> float:
    """Linear interpolation between closest ranks (numpy's default)."""
    if not sorted_values:
        return float('nan')
    pos = (len(sorted_values) - 1) * q / 100.0
    lo = int(pos)
    hi = min(lo + 1, len(sorted_values) - 1)
    return sorted_values[lo] + (sorted_values[hi] - sorted_values[lo]) * (pos - lo)


def summary(values_ns: list[int]) -> dict[str, float]:
    v = sorted(x * 1e-6 for x in values_ns)
    return {
        'n': len(v),
        'mean_ms': sum(v) / len(v) if v else float('nan'),
        'p50_ms': percentile(v, 50),
        'p90_ms': percentile(v, 90),
        'p99_ms': percentile(v, 99),
        'max_ms': v[-1] if v else float('nan'),
        'min_ms': v[0] if v else float('nan'),
    }


def measured(s: Stream, warmup: int) -> tuple[list[int], list[int]]:
    keys = sorted(k for k in s.latencies_ns if k >= warmup)
    return [s.latencies_ns[k] for k in keys], [s.stamp_ns[k] for k in keys]


def report(bench: Bench, stats: PublisherStats, args: argparse.Namespace,
           domain_id: int, wall_s: float) -> dict:
    lat_sup, stamp_sup = measured(bench.sup, args.warmup)
    lat_relay, stamp_relay = measured(bench.relay, args.warmup)
    sup, relay = summary(lat_sup), summary(lat_relay)
    sup_stamp, relay_stamp = summary(stamp_sup), summary(stamp_relay)
    span_s = (stats.t_last_ns - stats.t_first_ns) * 1e-9
    rate = (stats.samples - 1) / span_s if span_s > 0 else float('nan')
    iv = summary(stats.intervals_ns)
    gap_limit_ns = int(2e9 / args.rate)
    gaps = sum(1 for x in stats.intervals_ns if x > gap_limit_ns)

    def ratio(a: float, b: float) -> float:
        return a / b if b > 0 else float('nan')

    def by_order(s: Stream, first_when_even: bool) -> dict[str, dict[str, float]]:
        keys = [k for k in s.latencies_ns if k >= args.warmup]
        first = [s.latencies_ns[k] for k in keys if (k % 2 == 0) == first_when_even]
        second = [s.latencies_ns[k] for k in keys if (k % 2 == 0) != first_when_even]
        return {'published_first': summary(first), 'published_second': summary(second)}

    sup_order, relay_order = by_order(bench.sup, True), by_order(bench.relay, False)
    r50 = ratio(sup['p50_ms'], relay['p50_ms'])
    r99 = ratio(sup['p99_ms'], relay['p99_ms'])
    pass_abs = sup['n'] > 0 and sup['p99_ms'] <= TARGET_P99_MS
    pass_rel = sup['n'] > 0 and relay['n'] > 0 and r99 <= TARGET_RATIO

    def missed(s: Stream) -> int:
        return sum(1 for k in s.missed if k >= args.warmup) + (
            1 if s.pending is not None and s.pending[0] >= args.warmup else 0)

    def skipped(s: Stream) -> int:
        return sum(1 for k in s.skipped if k >= args.warmup)

    def row(label: str, m: dict[str, float]) -> str:
        return (f'  {label:<22} {m["n"]:>5} {m["p50_ms"]:>8.3f} {m["p90_ms"]:>8.3f} '
                f'{m["p99_ms"]:>8.3f} {m["max_ms"]:>8.3f}')

    verdict = {True: 'PASS', False: 'FAIL'}
    print()
    load = os.getloadavg()
    policy = f'SCHED_FIFO {args.rt_priority}' if args.rt_priority else 'default scheduler'
    print(f'supervisor reaction latency: {args.crossings} crossings after {args.warmup} '
          f'warm-up, ROS_DOMAIN_ID={domain_id}, {wall_s:.1f} s, {os.cpu_count()} CPUs, '
          f'load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}, {policy} for all three '
          'processes')
    print(f'  {"latency [ms]":<22} {"n":>5} {"p50":>8} {"p90":>8} {"p99":>8} {"max":>8}')
    print(row('supervisor', sup))
    print(row('relay (bare rclpy)', relay))
    print(row('  supervisor stamp', sup_stamp))
    print(row('  relay stamp', relay_stamp))
    print('  (stamp: responder header stamp - crossing publish time; forward path + '
          'processing)')
    print(f'  missed: supervisor {missed(bench.sup)}, relay {missed(bench.relay)}; '
          f'skipped (supervisor not clear at crossing): {skipped(bench.sup)}')
    print('  p50 when published first / second: supervisor '
          f'{sup_order["published_first"]["p50_ms"]:.3f} / '
          f'{sup_order["published_second"]["p50_ms"]:.3f} ms, relay '
          f'{relay_order["published_first"]["p50_ms"]:.3f} / '
          f'{relay_order["published_second"]["p50_ms"]:.3f} ms')
    print(f'  ratio supervisor/relay: p50 {r50:.2f}x, p99 {r99:.2f}x')
    print(f'  wrench stream: {rate:.1f} Hz achieved (target {args.rate:g}), {stats.samples} '
          f'samples; interval p50 {iv["p50_ms"]:.3f} / p99 {iv["p99_ms"]:.3f} / max '
          f'{iv["max_ms"]:.3f} ms; {gaps} intervals > {gap_limit_ns * 1e-6:g} ms, '
          f'{stats.late} rescheduled')
    reasons = ', '.join(f'{k} x{v}' for k, v in sorted(bench.state_reasons.items())) or 'none'
    print(f'  supervisor retreats seen on safety/state: {reasons}')
    for t_s, k, reason in bench.other_retreats[:10]:
        print(f'    {reason} at t = {t_s:.3f} s, after {k} crossings')
    print(f'  target p99 <= {TARGET_P99_MS:g} ms: {verdict[pass_abs]} '
          f'(supervisor p99 {sup["p99_ms"]:.3f} ms)')
    print(f'  target p99 <= {TARGET_RATIO:g}x relay: {verdict[pass_rel]} ({r99:.2f}x)')
    print(f'  overall: {verdict[pass_abs and pass_rel]}')

    return {
        'config': {
            'crossings': args.crossings, 'warmup': args.warmup, 'rate_hz': args.rate,
            'hold_samples': args.hold, 'low_samples': [args.low_min, args.low_max],
            'low_force_n': LOW_FORCE_N, 'high_force_n': HIGH_FORCE_N, 'seed': args.seed,
            'ros_domain_id': domain_id, 'params_file': str(PARAMS_FILE),
            'rmw': rclpy.utilities.get_rmw_implementation_identifier(),
            'sched_fifo_priority': args.rt_priority,
        },
        'wall_s': wall_s,
        'cpus': os.cpu_count(),
        'loadavg': list(load),
        'wrench_stream': {
            'achieved_rate_hz': rate, 'samples': stats.samples, 'interval': iv,
            'intervals_over_2_periods': gaps, 'rescheduled': stats.late,
        },
        'supervisor': {**sup, 'missed': missed(bench.sup), 'skipped': skipped(bench.sup),
                       'messages_received': bench.sup.received,
                       'stamp': sup_stamp, 'by_order': sup_order,
                       'latencies_ms': [x * 1e-6 for x in lat_sup]},
        'relay': {**relay, 'missed': missed(bench.relay), 'stamp': relay_stamp,
                  'by_order': relay_order, 'messages_received': bench.relay.received,
                  'latencies_ms': [x * 1e-6 for x in lat_relay]},
        'ratio_p50': r50,
        'ratio_p99': r99,
        'supervisor_retreat_reasons': bench.state_reasons,
        'supervisor_other_retreats': [
            {'t_s': t, 'after_crossings': k, 'reason': r} for t, k, r in bench.other_retreats],
        'targets': {
            'p99_le_2ms': pass_abs, 'p99_le_2x_relay': pass_rel,
            'pass': pass_abs and pass_rel,
        },
    }


# ----------------------------------------------------------------------------- main
def parse_args(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--crossings', type=int, default=600, help='measured crossings (>= 1)')
    ap.add_argument('--warmup', type=int, default=20, help='crossings discarded first')
    ap.add_argument('--rate', type=float, default=500.0, help='wrench rate [Hz]')
    ap.add_argument('--hold', type=int, default=3, help='samples at 5.5 N per crossing')
    ap.add_argument('--low-min', type=int, default=25, help='min samples at 4.0 N between')
    ap.add_argument('--low-max', type=int, default=35, help='max samples at 4.0 N between')
    ap.add_argument('--lead-in-s', type=float, default=1.0,
                    help='seconds of 4.0 N before the first crossing')
    ap.add_argument('--seed', type=int, default=None, help='pattern seed (default random)')
    ap.add_argument('--domain-id', type=int, default=None,
                    help='ROS_DOMAIN_ID (default random in 100..200)')
    ap.add_argument('--startup-timeout', type=float, default=30.0,
                    help='seconds to wait for both processes to be discovered')
    ap.add_argument('--json', type=Path, default=None, help='write results as JSON here')
    ap.add_argument('--rt-priority', type=int, default=0, metavar='N',
                    help='run this process and both children under SCHED_FIFO priority N '
                         '(1-99; as a safety node on the robot PC would run); 0: leave the '
                         'default scheduler')
    args = ap.parse_args(argv)
    if not 0 <= args.rt_priority <= 99:
        ap.error('need 0 <= --rt-priority <= 99')
    if args.crossings < 1 or args.warmup < 0 or args.hold < 1 or args.rate <= 0:
        ap.error('need --crossings >= 1, --warmup >= 0, --hold >= 1, --rate > 0')
    if not 1 <= args.low_min <= args.low_max:
        ap.error('need 1 <= --low-min <= --low-max')
    return args


def wait_discovery(bench: Bench, children: list[Child], timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while True:
        for c in children:
            if not c.alive():
                raise StartError(f'{c.name} exited with code {c.proc.returncode} during start-up'
                                 f' ({" ".join(c.cmd)}); its output:\n{c.tail()}')
        found = bench.discovered()
        if all(found.values()):
            return
        if time.monotonic() > deadline:
            missing = ', '.join(k for k, v in found.items() if not v)
            tails = '\n'.join(f'  {c.name}:\n{c.tail()}' for c in children)
            raise StartError(f'not discovered within {timeout_s:g} s: {missing}\n{tails}')
        time.sleep(0.05)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    domain_id = args.domain_id if args.domain_id is not None else random.randint(100, 200)
    # Before rclpy.init and before the children start: both read these at init.
    os.environ['ROS_DOMAIN_ID'] = str(domain_id)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ.pop('ROS_LOCALHOST_ONLY', None)   # deprecated; would conflict with the range

    def on_sigterm(_sig, _frame) -> None:
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, on_sigterm)
    signal.signal(signal.SIGINT, signal.default_int_handler)   # also when started with it ignored
    if args.rt_priority:
        # Before any thread or child exists: DDS threads and both children inherit the policy,
        # so the supervisor and the relay are measured under the same scheduler.
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(args.rt_priority))
        except PermissionError:
            print('error: --rt-priority needs CAP_SYS_NICE (root or an rtprio limit)',
                  file=sys.stderr)
            return EXIT_START_FAILED
    # A benchmark holds the GIL only briefly per message; keep forced switches short anyway.
    sys.setswitchinterval(0.001)

    children: list[Child] = []
    bench: Bench | None = None
    executor: SingleThreadedExecutor | None = None
    spin_thread: threading.Thread | None = None
    stats: PublisherStats | None = None
    stop = threading.Event()        # ends the executor thread
    pub_stop = threading.Event()    # ends the wrench stream
    code = 0
    with tempfile.TemporaryDirectory(prefix='supervisor_latency_') as tmp:
        log_dir = Path(tmp)
        env = dict(os.environ, PYTHONUNBUFFERED='1', RCUTILS_COLORIZED_OUTPUT='0',
                   ROS_LOG_DIR=str(log_dir / 'ros'))
        try:
            for path in (SUPERVISOR_EXE, PARAMS_FILE, RELAY_SCRIPT):
                if not path.exists():
                    raise StartError(f'missing {path} (run scripts/setup first)')
            children.append(Child(
                'safety_supervisor',
                [str(SUPERVISOR_EXE), '--ros-args', '--params-file', str(PARAMS_FILE)],
                env, log_dir))
            children.append(Child('relay', [sys.executable, str(RELAY_SCRIPT)], env, log_dir))

            # Signals stay Python's: Ctrl-C raises KeyboardInterrupt here, and cleanup runs.
            rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
            bench = Bench()
            executor = SingleThreadedExecutor()
            executor.add_node(bench)

            def spin() -> None:
                while not stop.is_set():
                    executor.spin_once(timeout_sec=0.1)

            spin_thread = threading.Thread(target=spin, name='bench-executor', daemon=True)
            spin_thread.start()

            t0 = time.monotonic()
            wait_discovery(bench, children, args.startup_timeout)
            print(f'discovered supervisor and relay in {time.monotonic() - t0:.1f} s '
                  f'(ROS_DOMAIN_ID={domain_id}); streaming ft/wrench at {args.rate:g} Hz, '
                  f'{args.warmup} + {args.crossings} crossings', flush=True)

            stats = PublisherStats()
            t_run = time.monotonic()
            threading.Thread(target=publish_pattern, args=(bench, args, pub_stop, stats),
                             name='bench-wrench', daemon=True).start()
            died: Child | None = None
            while not stats.done.wait(timeout=0.2):
                died = next((c for c in children if not c.alive()), None)
                if died is not None:
                    pub_stop.set()
                    stats.done.wait()
                    break
            time.sleep(0.1)             # the last responses
            wall_s = time.monotonic() - t_run
            if died is not None:
                print(f'error: {died.name} exited with code {died.proc.returncode} during the '
                      f'run after {stats.crossings} crossings; its output:\n{died.tail()}',
                      file=sys.stderr)
                code = EXIT_CHILD_DIED
            result = report(bench, stats, args, domain_id, wall_s)
            if args.json is not None:
                args.json.parent.mkdir(parents=True, exist_ok=True)
                args.json.write_text(json.dumps(result, indent=2) + '\n', encoding='utf-8')
                print(f'  json: {args.json}')
        except StartError as exc:
            print(f'error: processes failed to start: {exc}', file=sys.stderr)
            code = EXIT_START_FAILED
        except OSError as exc:
            print(f'error: could not start a child process: {exc}', file=sys.stderr)
            code = EXIT_START_FAILED
        except KeyboardInterrupt:
            print('interrupted', file=sys.stderr)
            code = 130
        finally:
            pub_stop.set()
            if stats is not None:
                stats.done.wait(timeout=2.0)
            stop.set()
            if spin_thread is not None:
                spin_thread.join(timeout=2.0)
            if executor is not None:
                executor.shutdown(timeout_sec=1.0)
            if bench is not None:
                bench.destroy_node()
            rclpy.try_shutdown()
            stop_children(children)
    return code


if __name__ == '__main__':
    sys.exit(main())
