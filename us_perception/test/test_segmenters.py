"""Segmentation backends: one interface, the committed model in two runtimes, clear model errors."""

from __future__ import annotations

import numpy as np
import pytest

from us_perception.metrics import dice
from us_perception.segmenters import (
    REGISTRY,
    ModelError,
    default_model_path,
    make_segmenter,
)


def _make(converter, name, **kw):
    return make_segmenter(name, shape=converter.sector_shape, sector_mask=converter.sector,
                          threads=1, **kw)


def test_the_registry_has_the_three_backends_and_refuses_others(converter):
    assert sorted(REGISTRY) == ['classical', 'onnx', 'torch']
    with pytest.raises(ValueError, match="unknown segmenter 'tensorrt'"):
        _make(converter, 'tensorrt')


@pytest.mark.parametrize('backend', ['onnx', 'torch', 'classical'])
def test_every_backend_finds_the_lumen(converter, render, centred_spec, backend):
    polar, polar_mask, _ = render(centred_spec)
    gt = converter.convert_mask(polar_mask)
    seg = _make(converter, backend)
    pred = seg.segment(converter.convert(polar)) & converter.sector
    assert pred.dtype == np.uint8 and pred.shape == gt.shape
    assert dice(pred.astype(bool), gt.astype(bool)) > (0.93 if backend != 'classical' else 0.8)


def test_onnx_and_torch_run_the_same_network(converter, render, centred_spec):
    onnx, torch = _make(converter, 'onnx'), _make(converter, 'torch')
    for k in range(3):
        sector = converter.convert(render(centred_spec, k)[0])
        a, b = onnx.segment(sector), torch.segment(sector)
        assert np.count_nonzero(a != b) <= 5     # logits equal to float rounding at the edge


@pytest.mark.parametrize('backend', ['onnx', 'torch'])
def test_a_missing_model_file_is_named(converter, tmp_path, backend):
    path = tmp_path / 'nowhere' / 'model.bin'
    with pytest.raises(ModelError, match=f'^{path}: model file not found'):
        _make(converter, backend, model_path=path)


@pytest.mark.parametrize('backend', ['onnx', 'torch'])
def test_a_corrupt_model_file_is_named(converter, tmp_path, backend):
    good = default_model_path(backend).read_bytes()
    for name, data in (('garbage.bin', np.random.default_rng(0).bytes(4096)),
                       ('truncated.bin', good[:len(good) // 2])):
        path = tmp_path / name
        path.write_bytes(data)
        with pytest.raises(ModelError, match=f'^{path}: not a usable'):
            _make(converter, backend, model_path=path)


@pytest.mark.parametrize('backend', ['onnx', 'torch'])
def test_a_model_for_another_image_size_is_refused(backend):
    from us_perception.geometry import ScanConverter, SectorGeometry
    conv = ScanConverter(SectorGeometry(width_px=320, height_px=240))
    with pytest.raises(ModelError, match='does not match|trained for'):
        _make(conv, backend)
