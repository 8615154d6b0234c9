"""The simulated robot stack as real processes: phantom_sim (world + FR5 emulator over TCP),
fr5_bridge, force_admittance and safety_supervisor over DDS.

The force-bench demo (scripts/force_demo): from 5 mm above the pad, the stack brings the probe
into contact and holds 3 N (force_console exits 0 once the 1 s mean stays in the dead band);
the same session on the lockstep bench that ``force_experiments`` uses by default holds the same
true contact force, its settle time within a factor 2 of the live one.
"""

from __future__ import annotations

import subprocess

import pytest

from experiments.live import free_port_overrides
from experiments.lockstep_bench import LockstepBench

pytestmark = pytest.mark.graph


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
    trace = [ln for ln in log.splitlines() if 'truth:' in ln]
    contact = float(trace[-1].split('contact=')[1].split('N')[0])
    assert contact == pytest.approx(3.0, abs=0.25)
    live_s = float(trace[-1].split('t=')[1].split('s')[0])

    # The same session on the lockstep bench (force_experiments' default): the same true contact
    # force once held. The live graph settles later: its start-up (the console's clock starts
    # before the bridge activates) and, on a loaded machine, servo periods the bridge misses
    # (each one an increment never sent: 111 s live against 69 s lockstep in one run here), so
    # its time is bounded loosely, against a factor-2 error in the loop.
    with LockstepBench(seed=0) as bench:
        bench.wait_ready()
        lock_s = bench.now_ns() / 1e9 + bench.wait_settled(3.0, band_n=0.05, stable_s=5.0,
                                                           timeout_s=150.0)
        lock_contact = bench.rig.trace.true_force_n[-1]
    print(f'held 3 N: live {live_s:.1f} s (console clock), lockstep {lock_s:.1f} s; contact '
          f'{contact:.2f} / {lock_contact:.2f} N')
    assert lock_s - 10.0 < live_s < 2.0 * lock_s + 10.0, (live_s, lock_s)
    assert contact == pytest.approx(lock_contact, abs=0.15)
