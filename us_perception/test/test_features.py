"""Mask features and the plausibility gate on drawn masks with known answers."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from us_perception.features import FeatureExtractor, GateParams
from us_perception.geometry import ScanConverter


@pytest.fixture(scope='module')
def fx() -> FeatureExtractor:
    c = ScanConverter()
    return FeatureExtractor(c.sector, c.geometry.edge_band(2), GateParams())


def _disk(col: float, row: int = 90, radius: int = 15, shape=(192, 256)) -> np.ndarray:
    m = np.zeros(shape, np.uint8)
    cv2.circle(m, (int(col), row), radius, 1, -1)
    return m


@pytest.mark.parametrize('col', [80, 127.5, 160])
def test_dx_is_the_centroid_offset_over_the_width_positive_right(fx, col):
    f = fx.extract(_disk(round(col)), 1.0, True)
    assert f.dx == pytest.approx((round(col) - 127.5) / 256, abs=1e-3)
    assert f.valid and f.gate_reason == '' and f.largest_component_fraction == 1.0
    assert f.area == pytest.approx(_disk(round(col)).sum() / fx.sector_pixels)


def test_largest_component_fraction_and_fragmentation(fx):
    m = _disk(100, radius=15) | _disk(170, radius=10)
    f = fx.extract(m, 1.0, True)
    big, small = _disk(100, radius=15).sum(), _disk(170, radius=10).sum()
    assert f.largest_component_fraction == pytest.approx(big / (big + small))
    assert f.components == 2 and not f.valid and f.gate_reason == 'fragmented'


def test_each_gate_names_its_reason(fx):
    assert fx.extract(_disk(128), 0.2, False).gate_reason == 'no_coupling'
    assert fx.extract(np.zeros((192, 256), np.uint8), 1.0, True).gate_reason == 'no_target'
    assert fx.extract(_disk(128, radius=3), 1.0, True).gate_reason == 'no_target'
    assert fx.extract(_disk(128, row=100, radius=95), 1.0, True).gate_reason == 'area_large'
    # A lumen cut by the left edge of the sector.
    assert fx.extract(_disk(20, row=150, radius=20), 1.0, True).gate_reason == 'edge_contact'


def test_an_empty_mask_has_zero_features(fx):
    f = fx.extract(np.zeros((192, 256), np.uint8), 0.9, True)
    assert (f.area, f.dx, f.largest_component_fraction, f.components) == (0.0, 0.0, 0.0, 0)


@pytest.mark.parametrize('change', [{'min_area': 0.5, 'max_area': 0.1}, {'max_edge_fraction': 2.0},
                                    {'edge_band_px': 0}])
def test_bad_gate_parameters_are_refused(change):
    with pytest.raises(ValueError, match='GateParams'):
        GateParams(**change)
