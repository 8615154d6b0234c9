"""Blind recovery on corpora from the real demonstration generator (sim_datasets.demos), for three
ground truths: the paper's (theta_y, sign +1, dead band 0.03, 200 ms), a flipped operator
(theta_y, -1, 0.05, 120 ms) and a yaw operator (theta_z, -1, 0.02, 250 ms).

The analysis reads only the bags and mount.yaml; the truth (truth/*.json, the scenario) is read
here, for scoring. rho is compared with the generator's per-chunk, gate-valid truth rho
(``sim_datasets.demos.stats.spearman(per='chunk', require_valid=True)``), the definition of the
paper's n = 3,920-chunk rho. 30 sessions per scenario: latency and rho have margins of several
times their spread there; the dead band does not (its SD at 30 sessions is ~0.009 even on the
generator's true labels), so it is held to +-0.025 here; the +-0.01 claim, the paper's counts
and the truth-label dead band at the full corpus size are benchmarks/blind_recovery.py's.
"""

import json
import os
from pathlib import Path

import pytest

from dataset_tools.pipeline import AnalysisConfig, analyze
from sim_datasets.demos import generate_corpus, load_scenario
from sim_datasets.demos import stats as truth_stats

AXES = ('theta_x', 'theta_y', 'theta_z')
SCENARIOS = ('demo_paper', 'demo_flipped', 'demo_yaw')
SESSIONS = 30
SEED = int(os.environ.get('BLIND_RECOVERY_SEED', '11'))
CONFIG = AnalysisConfig(backend='onnx', workers=2, progress=False)


@pytest.fixture(scope='module', params=SCENARIOS)
def recovered(request, tmp_path_factory):
    cfg = load_scenario(request.param, sessions=SESSIONS, seed=SEED)
    corpus = tmp_path_factory.mktemp(request.param) / 'corpus'
    generate_corpus(cfg, corpus, workers=2)
    truths = [json.loads(f.read_text()) for f in sorted((corpus / 'truth').glob('*.json'))]
    res = analyze(corpus, None, CONFIG)
    report = os.environ.get('BLIND_RECOVERY_REPORT')
    if report:                              # one JSON line per scenario (README's table)
        ax = cfg.operator.corrective_axis
        b = res.behaviour
        row = {'scenario': request.param, 'seed': SEED, 'sessions': SESSIONS,
               'latency_ms': res.latency_ms, 'latency_truth_ms': cfg.timing.latency_ms,
               'axis': b.axis, 'sign': b.sign, 'axis_truth': ax, 'sign_truth': cfg.operator.sign,
               'rho': b.axes[AXES.index(ax)].rho,
               'rho_truth': truth_stats.spearman(truths, per='chunk', require_valid=True)[ax],
               'dead_band': b.dead_band.dead_band, 'dead_band_truth': cfg.operator.dead_band,
               'counts': res.counts, 'counts_truth': truth_stats.counts(truths)}
        with open(report, 'a') as f:
            f.write(json.dumps(row) + '\n')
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


DEAD_BAND_TOL_30 = 0.025
"""The dead band at 30 sessions (~180-250 gate-valid moves): the posterior-mean estimator's SD
there is ~0.009 even on the generator's true sign-match labels (README: bias and SD against the
number of sessions), so +-0.01 is a coin flip at this size; +-0.025 is ~2.5 SD. The +-0.01 claim
is checked at the paper's size by ``benchmarks/blind_recovery.py`` (three ground truths, 268
sessions each, with the truth-label dead band and the paper's counts)."""


@pytest.mark.timeout(900)
def test_dead_band_within_statistical_band(recovered):
    cfg, _, res = recovered
    db = res.behaviour.dead_band
    assert db.dead_band == pytest.approx(cfg.operator.dead_band, abs=DEAD_BAND_TOL_30)
    assert db.ci_low <= db.dead_band <= db.ci_high


def test_scenarios_exist():
    for s in SCENARIOS:
        assert Path(load_scenario(s).name) == Path(s)
