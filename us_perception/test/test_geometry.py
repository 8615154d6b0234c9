"""Scan conversion: geometry conventions (dx sign and scale), tables, masks, bad frames."""

from __future__ import annotations

import math

import numpy as np
import pytest

from us_perception.geometry import GeometryError, ScanConverter, SectorGeometry


def test_default_sector_matches_the_probe_and_the_dead_band_scale():
    g = SectorGeometry()
    # Full-depth chord 2 (r + d) sin(35 deg) = 0.2638 m over 256 columns.
    assert g.pixel_m == pytest.approx(2 * 0.23 * math.sin(math.radians(35)) / 256)
    # The paper's 0.03 dead band of the image width is about 8 mm.
    assert 0.03 * g.width_px * g.pixel_m == pytest.approx(0.0079, abs=0.0002)
    # The sector area in pixels: (fov / 360) pi ((r + d)^2 - r^2) / pixel^2, within 1 %.
    analytic = 70 / 360 * math.pi * (0.23 ** 2 - 0.05 ** 2) / g.pixel_m ** 2
    assert ScanConverter(g).sector_pixels == pytest.approx(analytic, rel=0.01)


def test_a_beam_on_the_plus_x_side_lands_right_of_the_centre_column():
    conv = ScanConverter()
    S, B = conv.polar_shape
    polar = np.zeros((S, B), np.uint8)
    polar[:, 3 * B // 4] = 255               # beam at +fov/4 (+17.5 deg)
    sector = conv.convert(polar)
    cols = np.nonzero(sector.max(axis=0))[0]
    assert cols.min() > conv.geometry.centre_col
    # Its position at depth rr: x = rr sin(17.5 deg), in pixels from the centre column.
    g = conv.geometry
    row = g.height_px - 20
    rr = math.hypot(0.0, g.top_m + (row + 0.5) * g.pixel_m)
    hit = np.nonzero(sector[row])[0]
    beam_deg = (3 * B // 4) / (B - 1) * 70 - 35
    expected = g.centre_col + rr * math.tan(math.radians(beam_deg)) / g.pixel_m
    assert abs(hit.mean() - expected) < 1.5


def test_uniform_frames_fill_the_sector_only_and_round_trip():
    conv = ScanConverter()
    S, B = conv.polar_shape
    sector = conv.convert(np.full((S, B), 200, np.uint8))
    inner = conv.geometry.edge_band(2) ^ conv.sector   # sector minus its border band
    assert np.all(sector[inner] == 200)
    assert np.all(sector[~conv.sector] == 0)
    # A smooth polar image survives sector -> polar within interpolation error.
    ramp = np.tile(np.linspace(20, 220, S)[:, None], (1, B)).astype(np.uint8)
    back = conv.to_polar(conv.convert(ramp))
    assert np.abs(back[10:-10, 4:-4].astype(int) - ramp[10:-10, 4:-4]).max() <= 3


def test_masks_convert_to_binary_and_keep_their_area(converter, render, centred_spec):
    _, polar_mask, _ = render(centred_spec)
    m = converter.convert_mask(polar_mask)
    assert set(np.unique(m)) <= {0, 1}
    # The 60 mL lumen (radii 26.3 x 20.2 x 18.2 mm) cut through its centre: pi a c.
    from sim_phantom.world import LUMEN_ASPECT, lumen_radii_m
    r = lumen_radii_m(60.0, LUMEN_ASPECT)
    area_px = math.pi * r[0] * r[2] / converter.geometry.pixel_m ** 2
    assert m.sum() == pytest.approx(area_px, rel=0.04)


@pytest.mark.parametrize('frame', [np.zeros((512, 127), np.uint8), np.zeros((128, 512), np.uint8),
                                   np.zeros((512, 128), np.uint16),
                                   np.zeros((512, 128, 3), np.uint8)])
def test_frames_of_another_shape_or_type_are_refused(frame):
    with pytest.raises(GeometryError, match='polar frame must be uint8 512x128'):
        ScanConverter().convert(frame)


def test_a_sector_too_short_for_the_depth_is_refused():
    with pytest.raises(ValueError, match='SectorGeometry.height_px'):
        SectorGeometry(height_px=160)
