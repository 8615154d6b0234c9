"""The committed U-Net on the bladder phantom's World, against the synthesizer's exact mask.

The phantom's gel block is 160 x 120 x 60 mm: below its bottom the image shows a bright table line
then nothing, beyond its sides nothing. A model that takes that darkness for lumen passes the
gates with several times the true area (the model trained on infinite tissue gave 0.27 of the
sector against the exact 0.049 at home), so everything downstream (DIMC, the self-probe) steers on
it. Here the probe rests on the gel's top (the home keyframe holds it 5 mm above) with 3 N, at home
and rotated +-5 deg about its y axis and shifted +-20 mm along it (about the TCP); the pipeline is
the one the us_perception node builds from its parameter defaults.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from sim_phantom.ultrasound import BModeSynthesizer, ConvexProbe
from sim_phantom.world import World, WorldConfig
from us_perception.geometry import ScanConverter
from us_perception.params import PerceptionParams
from us_perception.pipeline import PerceptionPipeline
from us_perception.segmenters import make_segmenter

POSES = [(0.0, 0.0), (5.0, 0.0), (-5.0, 0.0), (0.0, 0.02), (0.0, -0.02), (5.0, 0.02),
         (-5.0, -0.02)]                  # (rotation about the probe's y, deg; shift along y, m)


def _rot_y(deg: float) -> np.ndarray:
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


@pytest.fixture(scope='module')
def setup():
    p = PerceptionParams()
    cfg = p.pipeline_config()
    conv = ScanConverter(cfg.geometry)
    seg = make_segmenter(p.segmenter, model_path=p.model_path or None, threads=p.threads,
                         shape=conv.sector_shape, sector_mask=conv.sector)
    pipe = PerceptionPipeline(cfg, seg)
    scene = World(WorldConfig(scene='bladder_phantom')).us_scene()
    assert scene.tissue_box_m is not None
    T = scene.probe_T_world.copy()
    assert 0.0 < T[2, 3] - scene.surface_z_m < 0.01       # home: just above the gel
    T[2, 3] = scene.surface_z_m
    return pipe, dataclasses.replace(scene, probe_T_world=T, contact_force_n=3.0)


@pytest.mark.parametrize(('rot_deg', 'shift_m'), POSES)
def test_unet_matches_the_exact_mask_on_the_phantom(setup, rot_deg, shift_m):
    pipe, home = setup
    T0 = home.probe_T_world
    T = T0.copy()
    T[:3, :3] = T0[:3, :3] @ _rot_y(rot_deg)
    T[:3, 3] = T0[:3, 3] + shift_m * T0[:3, 1]
    scene = dataclasses.replace(home, probe_T_world=T)
    frame = BModeSynthesizer(ConvexProbe(), seed=0).render(scene, frame_index=0)
    res = pipe.process(np.ascontiguousarray(frame.polar.T))
    exact = pipe.extractor.extract(
        pipe.converter.convert_mask(np.ascontiguousarray(frame.mask.T)), 1.0, True)
    assert exact.valid, exact
    f = res.features
    assert f.valid, f
    assert abs(f.area - exact.area) <= 0.2 * exact.area, (f.area, exact.area)
    assert abs(f.dx - exact.dx) <= 0.01, (f.dx, exact.dx)
