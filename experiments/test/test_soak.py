"""The soak (experiments.soak): its bookkeeping on hand-made samples, and CI's 3-minute run of
the live monitoring graph (the documented run is 30 minutes: ``--duration-s 1800``)."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

import pytest

from experiments import soak


def test_growth_is_the_end_against_the_end_of_the_warm_up() -> None:
    # Start-up allocates (100 -> 200), then flat: no growth after the warm-up at 30 s.
    flat = [(0.0, 100), (10.0, 150), (20.0, 200), (30.0, 200), (40.0, 201), (50.0, 200),
            (60.0, 200)]
    assert soak.growth(flat, 30.0)['growth'] == 0.0
    # A leak after the warm-up: 200 -> 230 (the median of the last three).
    leak = [*flat[:4], (40.0, 210), (50.0, 220), (60.0, 230), (70.0, 240)]
    g = soak.growth(leak, 30.0)
    assert g['growth'] == pytest.approx(0.15) and g['rss_peak_mib'] == round(240 / 1024, 1)


def test_the_syringe_cycles_fill_and_withdraw_in_turn() -> None:
    sent = []
    c = soak.SyringeCycle(lambda v, d: sent.append((v, d)), 80.0, 20.0, 10.0)
    for t in (5.0, 6.0, 34.9, 35.0, 64.0, 95.0, 96.0):
        c.step(t)
    # From 5 s: +80 at once, -80 at 35, +80 at 65, -80 at 95; never two at the same phase.
    assert sent == [(80.0, 20.0), (-80.0, 20.0), (80.0, 20.0), (-80.0, 20.0)]
    assert c.cycles == 2.0


def test_a_summary_fails_on_growth_a_dead_node_missed_ticks_or_a_peak() -> None:
    args = argparse.Namespace(warmup_s=30.0, max_growth=0.05, pose='pose2')
    ok_memory = {n: [(0.0, 100), (30.0, 100), (60.0, 101)] for n in soak.STACK_NODES}
    cycle = soak.SyringeCycle(lambda v, d: None, 80.0, 20.0, 10.0)

    def report(memory=ok_memory, died=None, ticks=1000, nominal=1000.0, peak=4.0):
        state = {'ticks': ticks, 'late_ticks': 3, 'max_tick_gap_s': 0.03, 'retreat_count': 0}
        return soak.summarize(args, 60.0, memory, died or {}, state, nominal,
                              {'force_peak_n': peak}, 600, cycle)
    assert report()['passed'] and report()['supervisor']['late_ticks'] == 3
    leaky = dict(ok_memory, fr5_bridge=[(0.0, 100), (30.0, 100), (60.0, 110), (70.0, 110),
                                        (80.0, 111)])
    assert 'memory grew' in report(memory=leaky)['failures'][0]
    assert 'nodes gone' in report(died={'us_perception': 40.0})['failures'][0]
    assert 'ticked' in report(ticks=800)['failures'][0]
    assert 'peak' in report(peak=5.6)['failures'][0]


@pytest.mark.graph
@pytest.mark.timeout(420)
def test_three_minutes_of_monitoring_keep_memory_flat_and_the_supervisor_ticking(tmp_path):
    out = tmp_path / 'soak'
    run = subprocess.run([sys.executable, '-m', 'experiments.soak', '--duration-s', '180',
                          '--warmup-s', '60', '--out', str(out)],
                         capture_output=True, text=True, timeout=400)
    assert run.returncode == 0, run.stdout[-4000:] + run.stderr[-3000:]
    r = json.loads((out / 'summary.json').read_text())
    assert set(r['memory']) == set(soak.STACK_NODES), r['memory']
    assert all(g['growth'] < 0.05 for g in r['memory'].values()), r['memory']
    s = r['supervisor']
    assert s['ticks'] >= 0.9 * s['nominal'] and s['late_ticks'] is not None
    assert r['syringe_cycles'] >= 1.5 and r['features'] > 0, r
    print('\n' + '\n'.join(run.stdout.strip().splitlines()[-10:]))
