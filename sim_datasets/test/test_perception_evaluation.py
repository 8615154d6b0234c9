"""The issue's acceptance numbers on the held-out synthetic set, for the committed ONNX model:
Dice >= 0.90 on frames with lumen volumes, depths and contact forces never seen in training;
|dx| error <= 0.01 and area error <= 10 % on valid frames; the coupling gate rejects >= 99 % of
no-contact frames and <= 2 % of well-coupled ones. (us_perception_eval runs the full set.)"""

from __future__ import annotations

import pytest

from sim_datasets.perception import evaluate
from us_perception.segmenters import default_model_path


@pytest.fixture(scope='module')
def report():
    return evaluate.evaluate(default_model_path('onnx'), count=300, no_contact=200, threads=2)


def test_dice_on_held_out_frames(report):
    assert report['dice']['n'] >= 200
    assert report['dice']['mean'] >= 0.90
    for quantity, stats in report['dice_held_out'].items():
        assert stats['n'] >= 20, quantity
        assert stats['mean'] >= 0.90, (quantity, stats)


def test_lateral_offset_and_area_against_ground_truth(report):
    assert report['dx_abs_error']['n'] >= 150
    assert report['dx_abs_error']['p95'] <= 0.01
    assert report['area_rel_error']['mean'] <= 0.10


def test_coupling_gate_rates(report):
    c = report['coupling']
    assert c['no_contact_rejected'] >= 0.99
    # 60 % of the scenes are on the gel block, where a probe near its edge or tilted couples
    # only part of its face: about 40 % of the test frames are well coupled (0.8+).
    assert c['well_coupled_frames'] >= 100 and c['well_coupled_rejected'] <= 0.02
