"""The force-bench experiments (Table I, syringe loop on/off, safety run) on the lockstep bench.

``force_experiments table1 syringe safety --short`` (the command users run, on its default
lockstep runner) writes its tables, CSVs and figures, and its numbers say what the paper's say.
The lockstep bench is the sim_force stack's cores on one simulated clock;
test/test_sim_force_graph.py compares it with the live stack on the force demo's session.
"""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from experiments.analysis import HoldStats, hold_stats
from experiments.bench import BenchError
from experiments.force_bench import Sessions, sampling_rate_comparison
from experiments.lockstep_bench import LockstepBench

ROOT = Path(__file__).resolve().parents[2]


def read_csv(path: Path) -> list[dict]:
    with open(path, encoding='utf-8') as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope='module')
def short_results(tmp_path_factory) -> Path:
    """The three experiments as three concurrent commands (independent sessions, separate
    files; the machine has two cores)."""
    out = tmp_path_factory.mktemp('force_bench') / 'results'
    procs = [subprocess.Popen([sys.executable, '-m', 'experiments.force_bench', name, '--short',
                               '--out', str(out)], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True, cwd=ROOT)
             for name in ('table1', 'syringe', 'safety')]
    for proc in procs:
        _, err = proc.communicate(timeout=600)
        assert proc.returncode == 0, err[-4000:]
        assert 'on the lockstep bench' in err
    return out


def test_every_table_csv_and_figure_is_written(short_results):
    for name in ('table1_force_hold', 'syringe_loop_on_off', 'safety_retreat'):
        for ext in ('md', 'csv', 'png'):
            assert (short_results / f'{name}.{ext}').stat().st_size > 100, f'{name}.{ext}'
    md = (short_results / 'table1_force_hold.md').read_text()
    assert 'lockstep bench' in md and '`force_experiments table1 --short`' in md


def test_table1_holds_are_inside_the_dead_band_with_the_papers_spread(short_results):
    pooled = [r for r in read_csv(short_results / 'table1_force_hold.csv')
              if r['session'] == 'pooled']
    assert [float(r['target_n']) for r in pooled] == [1.0, 3.0]
    for r in pooled:
        assert abs(float(r['mean_error_n'])) <= 0.05, r       # inside the dead band
        assert float(r['sd_n']) < 0.06, r
        assert float(r['in_band_pct']) > 50.0, r
        assert int(r['n']) == 27 * 125, r                     # 27 s at the 8 ms state push


def test_the_loop_moves_the_probe_after_an_injection_and_brings_the_force_back(short_results):
    events = read_csv(short_results / 'syringe_loop_on_off.csv')

    def mean(cond: str, key: str) -> float:
        vals = [float(e[key]) for e in events if e['condition'] == cond]
        assert len(vals) == 4, (cond, len(vals))
        return sum(vals) / len(vals)
    assert mean('on', 'peak_n') > 0.4 and mean('off', 'peak_n') > 0.4   # the surface moved
    assert mean('on', 'travel_mm') > 5 * mean('off', 'travel_mm')        # only the loop moves
    assert mean('on', 'return_rate_n_s') > mean('off', 'return_rate_n_s')


def test_an_injection_past_5n_fires_the_retreat_and_the_force_is_back_within_3s(short_results):
    injections = read_csv(short_results / 'safety_retreat.csv')
    assert any(r['passed_5n'] == 'True' for r in injections), injections
    for r in injections:
        if r['passed_5n'] == 'True':
            assert r['retreat_fired'] == 'True', r
            assert float(r['to_below_4_5n_s']) < 3.0, r
        assert float(r['peak_n']) < 7.0, r


def test_the_same_seed_gives_the_same_samples_and_another_seed_another_bias():
    def hold(seed: int) -> np.ndarray:
        with LockstepBench(seed) as bench:
            bench.wait_ready()
            bench.set_admittance(force_target_n=1.0)
            bench.sleep(3.0)
            return bench.arrays()['force_n']
    a, b, c = hold(7), hold(7), hold(8)
    assert np.array_equal(a, b)
    assert a.shape == c.shape and not np.array_equal(a, c)


def test_a_set_point_outside_the_schema_is_refused_by_name():
    bench = LockstepBench(1)
    with pytest.raises(BenchError, match='force_target_n'):
        bench.set_admittance(force_target_n=9.0)
    assert bench.rig.params.admittance.force_target_n == 3.0      # the config's, unchanged


def test_an_unknown_runner_is_refused():
    with pytest.raises(ValueError, match='runner'):
        Sessions('realtime')


def test_the_sensor_path_samples_at_1khz_and_holds_as_the_controller_path_does():
    """Table I as the paper sampled it: the wrench from the F/T sensor at 1 kHz through
    ft_driver's axis map and host tare, against the 8 ms state push, same seed."""
    stats = {}
    for source in ('controller', 'sensor'):
        with LockstepBench(102, wrench_source=source) as bench:
            bench.wait_ready()
            bench.set_admittance(force_target_n=1.0)
            bench.wait_settled(1.0, timeout_s=150.0)
            start = bench.now_ns()
            bench.sleep(10.0)
            a = bench.arrays(start)
            stats[source] = hold_stats(a['force_t'], a['force_n'], 1.0, start, bench.now_ns())
            assert len(a['tcp_t']) == pytest.approx(10.0 * 125, abs=2)   # the pose: 8 ms
    ctrl, sens = stats['controller'], stats['sensor']
    assert ctrl.n == 7 * 125 and sens.n == 7 * 1000, (ctrl, sens)
    assert abs(sens.mean_error_n) <= 0.05 and abs(ctrl.mean_error_n) <= 0.05, (ctrl, sens)
    assert abs(sens.mean_error_n - ctrl.mean_error_n) < 0.015, (ctrl, sens)
    assert 0.8 < sens.sd_n / ctrl.sd_n < 1.25, (ctrl, sens)
    with pytest.raises(ValueError, match='lockstep bench only'):
        Sessions('live', wrench_source='sensor')


def test_the_sensor_table_names_both_rates_per_target(tmp_path):
    ctrl = tmp_path / 'table1_force_hold.csv'
    ctrl.write_text('session,target_n,n,sd_n,mean_error_n,in_band_pct,peak_n\n'
                    'pooled,1.0,3375,0.024,-0.037,70.0,1.07\n')
    sensor = [HoldStats(1.0, 27000, 0.023, -0.036, 72.0, 1.09)]
    text = '\n'.join(sampling_rate_comparison(ctrl, sensor))
    assert '| 1.0 | 0.024 / 0.023 | 70.0 / 72.0 | -0.037 / -0.036 | 1.07 / 1.09 |' in text
    assert 'run `force_experiments table1`' in '\n'.join(
        sampling_rate_comparison(tmp_path / 'missing.csv', sensor))
