"""Shared fixtures: rendered simulator frames (module-cached; rendering is ~7 ms a frame)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from sim_phantom.ultrasound import training_scenes as scenes
from us_perception.geometry import ScanConverter, SectorGeometry


@pytest.fixture(scope='session')
def converter() -> ScanConverter:
    return ScanConverter(SectorGeometry())


@pytest.fixture(scope='session')
def render():
    """render(spec, frame_index=0) -> (polar samples x beams, polar mask, ground-truth coupling)."""
    from sim_phantom.ultrasound import BModeSynthesizer, ConvexProbe
    synth = BModeSynthesizer(ConvexProbe(), seed=42)

    def _render(spec: scenes.SceneSpec, frame_index: int = 0):
        f = synth.render(scenes.scene_of(spec), frame_index)
        return np.ascontiguousarray(f.polar.T), np.ascontiguousarray(f.mask.T), f.coupling
    return _render


@pytest.fixture(scope='session')
def centred_spec() -> scenes.SceneSpec:
    """A 60 mL lumen 40 mm deep, straight under the probe, pressed with 3 N (infinite tissue)."""
    return replace(scenes.draw_spec('val', 0), volume_ml=60.0, depth_m=0.04, force_n=3.0,
                   contact=True, lateral_m=0.0, elevation_m=0.0, inplane_deg=0.0,
                   tilt_deg=0.0, yaw_deg=0.0, aspect=scenes.LUMEN_ASPECT, block_m=None)
