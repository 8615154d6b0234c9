"""The simulated robot stack as real processes: phantom_sim (world + FR5 emulator over TCP),
fr5_bridge, force_admittance and safety_supervisor over DDS.

1. The force-bench demo (scripts/force_demo): from 5 mm above the pad, the stack brings the
   probe into contact and holds 3 N (force_console exits 0 once the 1 s mean stays in the
   dead band).
2. The shortened force-bench experiments (Table I, syringe loop on/off, safety run) write their
   tables, CSVs and figures, and their numbers say what the paper's say.
"""

from __future__ import annotations

import csv
import subprocess
import sys
import time
from pathlib import Path

import pytest

from experiments.live import free_port_overrides

pytestmark = pytest.mark.graph
ROOT = Path(__file__).resolve().parents[1]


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


def read_csv(path: Path) -> list[dict]:
    with open(path, encoding='utf-8') as f:
        return list(csv.DictReader(f))


@pytest.mark.timeout(900)
def test_force_experiments_short(tmp_path):
    out = tmp_path / 'results'
    t0 = time.monotonic()
    proc = subprocess.run([sys.executable, '-m', 'experiments.force_bench', 'table1',
                           'syringe', 'safety', '--short', '--out', str(out)],
                          capture_output=True, text=True, timeout=900, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr[-4000:]
    for name in ('table1_force_hold', 'syringe_loop_on_off', 'safety_retreat'):
        for ext in ('md', 'csv', 'png'):
            assert (out / f'{name}.{ext}').stat().st_size > 100, f'{name}.{ext}'
    pooled = [r for r in read_csv(out / 'table1_force_hold.csv') if r['session'] == 'pooled']
    assert [float(r['target_n']) for r in pooled] == [1.0, 3.0]
    for r in pooled:
        assert abs(float(r['mean_error_n'])) <= 0.05, r       # inside the dead band
        assert float(r['sd_n']) < 0.06, r
        assert float(r['in_band_pct']) > 50.0, r
    events = read_csv(out / 'syringe_loop_on_off.csv')

    def mean(cond: str, key: str) -> float:
        vals = [float(e[key]) for e in events if e['condition'] == cond]
        return sum(vals) / len(vals)
    assert mean('on', 'peak_n') > 0.4 and mean('off', 'peak_n') > 0.4   # the surface moved
    assert mean('on', 'travel_mm') > 5 * mean('off', 'travel_mm')        # only the loop moves
    assert mean('on', 'return_rate_n_s') > mean('off', 'return_rate_n_s')
    injections = read_csv(out / 'safety_retreat.csv')
    assert any(r['passed_5n'] == 'True' for r in injections), injections
    for r in injections:
        if r['passed_5n'] == 'True':
            assert r['retreat_fired'] == 'True', r
            assert float(r['to_below_4_5n_s']) < 3.0, r
        assert float(r['peak_n']) < 7.0, r
    print(f'short force experiments: {time.monotonic() - t0:.0f} s')
