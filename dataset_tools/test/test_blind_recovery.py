"""Blind recovery on corpora from the real demonstration generator (sim_phantom.demos), for three
ground truths: the paper's (theta_y, sign -1, dead band 0.03, 200 ms), a flipped operator
(theta_y, +1, 0.05, 120 ms) and a yaw operator (theta_z, -1, 0.02, 250 ms).

The analysis reads only the bags and mount.yaml; the truth (truth/*.json, the scenario) is read
here, for scoring. rho is compared with the generator's per-chunk, gate-valid truth rho
(``sim_phantom.demos.stats.spearman(per='chunk', require_valid=True)``), the definition of the
paper's n = 3,920-chunk rho. 30 sessions per scenario: latency and rho have margins of several
times their spread there (README: measured for seed 11; 13 passed, 3 strict xfail, 226 s).
"""

import json
import os
from pathlib import Path

import pytest

from dataset_tools.pipeline import AnalysisConfig, analyze
from sim_phantom.demos import generate_corpus, load_scenario
from sim_phantom.demos import stats as truth_stats

AXES = ('theta_x', 'theta_y', 'theta_z')
SCENARIOS = ('demo_paper', 'demo_flipped', 'demo_yaw')
SESSIONS = 30
SEED = int(os.environ.get('BLIND_RECOVERY_SEED', '11'))
CONFIG = AnalysisConfig(backend='onnx', workers=2, progress=False, bootstrap=0)


@pytest.fixture(scope='module', params=SCENARIOS)
def recovered(request, tmp_path_factory):
    cfg = load_scenario(request.param, sessions=SESSIONS, seed=SEED)
    corpus = tmp_path_factory.mktemp(request.param) / 'corpus'
    generate_corpus(cfg, corpus, workers=2)
    truths = [json.loads(f.read_text()) for f in sorted((corpus / 'truth').glob('*.json'))]
    res = analyze(corpus, None, CONFIG)
    return cfg, truths, res


@pytest.mark.timeout(900)
def test_latency_within_10_ms(recovered):
    cfg, truths, res = recovered
    assert {t['latency_ns'] for t in truths} == {round(cfg.timing.latency_ms * 1e6)}
    assert res.latency_ms == pytest.approx(cfg.timing.latency_ms, abs=10.0)


@pytest.mark.timeout(900)
def test_axis_and_sign(recovered):
    cfg, _, res = recovered
    b = res.behaviour
    assert b.axis == cfg.operator.corrective_axis
    assert b.sign == cfg.operator.sign
    # The other two axes carry (almost) nothing.
    others = [abs(a.rho) for a in b.axes if a.axis != b.axis]
    assert max(others) < 0.5 * abs(b.axes[b.axis_index].rho)


@pytest.mark.timeout(900)
def test_rho_within_0_05_of_truth(recovered):
    cfg, truths, res = recovered
    ax = cfg.operator.corrective_axis
    truth = truth_stats.spearman(truths, per='chunk', require_valid=True)
    got = res.behaviour.axes[AXES.index(ax)].rho
    assert got == pytest.approx(truth[ax], abs=0.05)


@pytest.mark.timeout(900)
def test_counts_near_truth(recovered):
    _, truths, res = recovered
    c = truth_stats.counts(truths)
    assert res.counts['sessions'] == c['sessions']
    assert res.counts['frames'] == c['frames']
    assert res.counts['moves'] == pytest.approx(c['moves'], rel=0.10)


@pytest.mark.xfail(strict=True, reason='the dead band is over-estimated by ~0.02-0.03 at 30 '
                   'sessions (hinge-exponential MLE on ~200 moves; README: open)')
@pytest.mark.timeout(900)
def test_dead_band_within_0_01(recovered):
    cfg, _, res = recovered
    assert res.behaviour.dead_band.dead_band == pytest.approx(cfg.operator.dead_band, abs=0.01)


def test_scenarios_exist():
    for s in SCENARIOS:
        assert Path(load_scenario(s).name) == Path(s)
