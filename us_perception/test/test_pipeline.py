"""The whole per-frame pipeline on simulator frames."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from us_perception.geometry import GeometryError
from us_perception.pipeline import PerceptionPipeline, PipelineConfig
from us_perception.segmenters import make_segmenter


def _pipeline(converter, layout='polar', backend='onnx'):
    seg = make_segmenter(backend, shape=converter.sector_shape, sector_mask=converter.sector,
                         threads=1)
    return PerceptionPipeline(PipelineConfig(layout=layout), seg)


def test_features_follow_the_lumen_laterally(converter, render, centred_spec):
    pipe = _pipeline(converter)
    dxs = []
    for k, x in enumerate((-0.03, 0.0, 0.03)):
        polar, polar_mask, _ = render(replace(centred_spec, lateral_m=x), k)
        res = pipe.process(polar)
        gt = pipe.extractor.extract(converter.convert_mask(polar_mask), 1.0, True)
        assert res.features.valid, res.features.gate_reason
        assert res.features.dx == pytest.approx(gt.dx, abs=0.005)
        assert res.features.area == pytest.approx(gt.area, rel=0.06)
        dxs.append(res.features.dx)
    # 30 mm right of the axis is +0.03 m / 0.264 m of image width, about +0.11.
    assert dxs[0] < -0.08 and abs(dxs[1]) < 0.01 and dxs[2] > 0.08


def test_an_uncoupled_frame_is_not_segmented(converter, render, centred_spec):
    pipe = _pipeline(converter)
    res = pipe.process(render(replace(centred_spec, contact=False, force_n=0.0))[0])
    f = res.features
    assert (f.valid, f.gate_reason, f.area) == (False, 'no_coupling', 0.0)
    assert not res.mask.any() and res.times.segment_s < 1e-3


def test_sector_input_gives_the_features_of_polar_input(converter, render, centred_spec):
    polar = render(replace(centred_spec, lateral_m=0.02))[0]
    a = _pipeline(converter).process(polar).features
    b = _pipeline(converter, layout='sector').process(converter.convert(polar)).features
    assert b.valid and b.dx == pytest.approx(a.dx, abs=1e-3)
    assert b.area == pytest.approx(a.area, rel=0.01)
    # Resampling the sector back to beams smooths the speckle, which lowers the percentile: a
    # scanner that sends sector images needs coupling_reference_gray calibrated on them (README).
    assert b.coupling_quality == pytest.approx(a.coupling_quality, abs=0.1)


@pytest.mark.parametrize('frame', [np.zeros((192, 256), np.uint8), np.zeros((512, 128), np.int8)])
def test_a_frame_of_the_wrong_layout_raises(converter, frame):
    with pytest.raises(GeometryError, match='512x128'):
        _pipeline(converter, backend='classical').process(frame)
