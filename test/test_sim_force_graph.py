"""The simulated robot stack as real processes: phantom_sim (world + FR5 emulator over TCP),
fr5_bridge, force_admittance and safety_supervisor over DDS.

1. The force-bench demo (scripts/force_demo): from 5 mm above the pad, the stack brings the
   probe into contact and holds 3 N (force_console exits 0 once the 1 s mean stays in the
   dead band).
2. The force-bench experiments' bench: one Table I hold and one syringe injection on the live
   stack (experiments.live.LiveBench) agree with the same session on the lockstep bench that
   ``force_experiments`` uses by default.
"""

from __future__ import annotations

import subprocess

import numpy as np
import pytest

from experiments.analysis import HoldStats, event_stats, hold_stats
from experiments.live import LiveBench, free_port_overrides
from experiments.lockstep_bench import LockstepBench

pytestmark = pytest.mark.graph
HOLD_S = 12.0


@pytest.mark.timeout(300)
def test_force_demo_brings_probe_into_contact_and_holds_3n(start_stack):
    stack = start_stack('--stack', 'sim_force_demo', '--until', 'force_console',
                        '-p', 'force_console:hold_s:=5.0', '-p', 'force_console:timeout_s:=150.0',
                        *free_port_overrides())
    try:
        code = stack.proc.wait(timeout=200)
    except subprocess.TimeoutExpired:
        pytest.fail('the demo did not finish:\n' + stack.log('force_console')[-3000:])
    log = stack.log('force_console')
    assert code == 0, log[-3000:] + stack.log('fr5_bridge')[-2000:]
    assert 'held F* for 5 s' in log
    assert 'safety=OK' in log and 'robot=up servo' in log
    # the truth column shows real contact at the end: about 3 N, 8 mm into a 0.374 N/mm pad
    last = [ln for ln in log.splitlines() if 'truth:' in ln][-1]
    contact = float(last.split('contact=')[1].split('N')[0])
    assert contact == pytest.approx(3.0, abs=0.25)


def one_hold_and_injection(bench) -> tuple[HoldStats, float, float]:
    """What force_experiments does on any bench: settle at 1 N, hold, then one injection."""
    bench.wait_ready()
    bench.set_admittance(force_target_n=1.0, enabled=True)
    bench.wait_settled(1.0, timeout_s=150.0)
    start = bench.now_ns()
    bench.sleep(HOLD_S)
    end = bench.now_ns()
    a = bench.arrays(start)
    hold = hold_stats(a['force_t'], a['force_n'], 1.0, start, end)
    t = bench.syringe(40.0, 1.0)
    bench.sleep(6.0)
    e = event_stats(*(bench.arrays(start)[k] for k in ('force_t', 'force_n', 'tcp_t', 'tcp_z')),
                    t, 40.0, window_s=5.5)
    return hold, e.peak_n, e.travel_mm


@pytest.mark.timeout(400)
def test_the_lockstep_bench_agrees_with_the_live_stack_on_a_hold_and_an_injection(tmp_path):
    """force_experiments runs on the lockstep bench by default (experiments/test/
    test_force_bench.py); here the same session on the live sim_force stack (LiveBench: the
    processes over DDS and TCP, in real time) gives the same statistics within what transport
    timing and noise can move."""
    with LiveBench(seed=101, log_dir=tmp_path / 'live') as bench:
        live, live_peak, live_travel = one_hold_and_injection(bench)
        stamps = bench.arrays()['force_t']
        retreats = [r for _, level, r in bench.safety_log() if level == 2]
    with LockstepBench(seed=101) as bench:
        lock, lock_peak, lock_travel = one_hold_and_injection(bench)
    gap_ms = float(np.diff(stamps).max()) / 1e6
    summary = (f'live: {live}, peak {live_peak:.3f} N, travel {live_travel:.3f} mm, '
               f'retreats {retreats}, largest ft/wrench stamp gap {gap_ms:.0f} ms; '
               f'lockstep: {lock}, peak {lock_peak:.3f} N, travel {lock_travel:.3f} mm')
    print(summary)
    assert live.n > 0.8 * lock.n, summary                      # ft/wrench at about 125 Hz
    assert abs(live.mean_error_n - lock.mean_error_n) < 0.03, summary
    assert 0.7 < live.sd_n / lock.sd_n < 1.5, summary
    assert abs(live_peak - lock_peak) < 0.25 * lock_peak, summary
    assert lock_travel > 0.05 and abs(live_travel - lock_travel) < 0.5 * lock_travel, summary
