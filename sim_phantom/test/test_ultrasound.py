"""The B-mode synthesizer core: probe geometry, determinism, an exact lumen mask, coupling and
quality, the lumen's echo pattern, and the image's response to in-plane rotation, out-of-plane
tilt and lumen volume."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim_phantom.ultrasound import BModeSynthesizer, ConvexProbe, SynthParams, UsFrame, UsScene

PROBE = ConvexProbe()
DEPTH_M = 0.04          # lumen centre below the surface
TCP_Z_M = -0.002        # the probe pressed 2 mm in
RANGE_M = DEPTH_M + TCP_Z_M   # lumen centre from the TCP
RADIUS_M = 0.008


def pose(tcp_m=(0.0, 0.0, TCP_Z_M), ry_rad: float = 0.0, rx_rad: float = 0.0) -> np.ndarray:
    """Probe looking straight down (probe z = -world z, x = world x), then rotated about its own
    y (in plane) and x (out of plane) axes through the TCP."""
    cy, sy, cx, sx = math.cos(ry_rad), math.sin(ry_rad), math.cos(rx_rad), math.sin(rx_rad)
    Ry = np.array([[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]])
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]])
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0]) @ Ry @ Rx
    T[:3, 3] = tcp_m
    return T


def scene(force_n: float = 2.0, radius_m: float = RADIUS_M, **kw) -> UsScene:
    return UsScene(probe_T_world=pose(**kw), surface_z_m=0.0,
                   lumen_centre_m=np.array([0.0, 0.0, -DEPTH_M]),
                   lumen_radii_m=np.full(3, radius_m), contact_force_n=force_n, t_ns=123)


def world_points(probe: ConvexProbe, T: np.ndarray) -> np.ndarray:
    return probe.points_probe() @ T[:3, :3].T + T[:3, 3]


@pytest.fixture(scope='module')
def synth() -> BModeSynthesizer:
    return BModeSynthesizer(PROBE, seed=7)


def mean_polar(synth: BModeSynthesizer, sc: UsScene, n: int = 4) -> np.ndarray:
    return np.mean([synth.render(sc, i).polar for i in range(n)], axis=0)


# -- probe geometry ------------------------------------------------------------------------------

def test_face_points_lie_on_the_arc_and_beam_0_is_left() -> None:
    pts = PROBE.points_probe()
    assert pts.shape == (128, 512, 3)
    face = pts[:, 0, :]
    np.testing.assert_allclose(np.linalg.norm(face - [0.0, 0.0, -0.05], axis=1), 0.05, atol=1e-12)
    assert np.all(pts[..., 1] == 0.0)
    assert pts[0, -1, 0] < 0.0 < pts[-1, -1, 0]
    ang = PROBE.beam_angles_rad()
    assert ang[0] == pytest.approx(-math.radians(35.0)) and np.all(np.diff(ang) > 0.0)
    d = PROBE.sample_depths_m()
    assert d[0] == 0.0 and d[-1] == pytest.approx(0.18)
    # depth is measured along the beam from the face
    along = np.linalg.norm(pts - face[:, None, :], axis=2)
    np.testing.assert_allclose(along, np.broadcast_to(d, along.shape), atol=1e-12)


def test_centre_beam_starts_at_the_tcp_and_sector_is_264_mm_wide() -> None:
    odd = ConvexProbe(beams=129)
    pts = odd.points_probe()
    np.testing.assert_allclose(pts[64, 0], [0.0, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(pts[64, :, 0], 0.0, atol=1e-15)
    width = np.linalg.norm(PROBE.points_probe()[-1, -1] - PROBE.points_probe()[0, -1])
    assert width == pytest.approx(0.264, abs=0.001)
    assert PROBE.sector_width_m() == pytest.approx(width)


@pytest.mark.parametrize(('field', 'value'), [
    ('radius_m', 0.0), ('fov_deg', 180.0), ('depth_m', float('nan')), ('beams', 1),
    ('samples', 100.0)])
def test_probe_rejects_bad_parameters_by_name(field: str, value: float) -> None:
    with pytest.raises(ValueError, match=field):
        ConvexProbe(**{field: value})


@pytest.mark.parametrize(('field', 'value'), [
    ('tgc_fraction', 1.5), ('frequency_mhz', 0.0), ('noise_db', float('inf')),
    ('reverb_count', -1), ('gel_gap_m', -0.001)])
def test_params_reject_bad_values_by_name(field: str, value: float) -> None:
    with pytest.raises(ValueError, match=field):
        SynthParams(**{field: value})


def test_scene_rejects_bad_geometry() -> None:
    with pytest.raises(ValueError, match='probe_T_world'):
        UsScene(np.eye(3), 0.0, None, None, 1.0)
    with pytest.raises(ValueError, match='lumen'):
        UsScene(np.eye(4), 0.0, np.zeros(3), None, 1.0)
    with pytest.raises(ValueError, match='contact_force_n'):
        UsScene(np.eye(4), 0.0, None, None, -1.0)


# -- determinism ---------------------------------------------------------------------------------

def test_same_seed_and_index_give_the_same_bytes(synth: BModeSynthesizer) -> None:
    sc = scene()
    a = synth.render(sc, 5)
    b = BModeSynthesizer(PROBE, seed=7).render(sc, 5)
    assert a.polar.dtype == np.uint8 and a.polar.shape == (128, 512)
    assert a.polar.tobytes() == b.polar.tobytes() and a.mask.tobytes() == b.mask.tobytes()
    c = synth.render(sc, 6)
    d = BModeSynthesizer(PROBE, seed=8).render(sc, 5)
    assert np.mean(c.polar != a.polar) > 0.5 and np.mean(d.polar != a.polar) > 0.5
    np.testing.assert_array_equal(c.mask, a.mask)            # speckle changes, truth does not
    assert abs(float(c.polar.mean()) - float(a.polar.mean())) < 2.0   # statistically alike
    assert a.t_ns == 123 and not a.polar.flags.writeable and not a.mask.flags.writeable


def test_speckle_is_correlated_more_laterally_than_axially(synth: BModeSynthesizer) -> None:
    s = synth.speckle(0).astype(np.float64)
    s = (s - s.mean()) / s.std()

    def corr(axis: int, lag: int) -> float:
        a, b = (s[:-lag], s[lag:]) if axis == 0 else (s[:, :-lag], s[:, lag:])
        return float(np.mean(a * b))
    assert 0.2 < corr(1, 1) < 0.9 and corr(1, 8) < 0.05    # axial: short
    assert corr(0, 1) > 0.2 and corr(0, 6) < 0.05


# -- ground truth --------------------------------------------------------------------------------

def test_mask_is_exactly_the_analytic_sphere(synth: BModeSynthesizer) -> None:
    sc = scene()
    f = synth.render(sc, 0)
    p = world_points(PROBE, sc.probe_T_world)
    inside = (np.linalg.norm(p - sc.lumen_centre_m, axis=2) < RADIUS_M) & (p[..., 2] < 0.0)
    assert inside.sum() > 300
    np.testing.assert_array_equal(f.mask, inside.astype(np.uint8))
    area = float((f.mask * PROBE.sample_areas_m2()).sum())
    assert area == pytest.approx(math.pi * RADIUS_M ** 2, rel=0.05)


def test_no_contact_gives_a_dark_reverberating_frame_and_no_mask(synth: BModeSynthesizer) -> None:
    for force in (0.0, 2.0):    # lifted 5 mm: no coupling whatever the force reads
        f = synth.render(scene(force_n=force, tcp_m=(0.0, 0.0, 0.005)), 0)
        assert not f.coupled and f.coupling == 0.0 and f.mask.sum() == 0
        top, rest = f.polar[:, :64].astype(float), f.polar[:, 128:].astype(float)
        assert rest.mean() < 3.0 and f.polar.mean() < 15.0
        rows = top.mean(axis=0)
        assert rows.max() > 40.0 and rows.max() - np.median(rows) > 20.0   # banded, not flat
    touching_lightly = synth.render(scene(force_n=0.05), 0)
    assert not touching_lightly.coupled and touching_lightly.polar[:, 128:].mean() < 3.0


def test_quality_rises_with_force_and_saturates(synth: BModeSynthesizer) -> None:
    forces = [0.2, 0.5, 1.0, 2.0, 3.0, 5.0]
    beside = slice(0, 20)          # beams far left of the lumen, at its depth
    rows = slice(int((DEPTH_M - 0.004) / 0.18 * 511), int((DEPTH_M + 0.004) / 0.18 * 511))
    contrast, coupling = [], []
    for F in forces:
        f = synth.render(scene(force_n=F), 1)
        P = f.polar.astype(float)
        contrast.append(P[beside, rows].mean() - P[f.mask.astype(bool)].mean())
        coupling.append(f.coupling)
    assert np.all(np.diff(coupling) > 0.0) and coupling[-1] <= 1.0
    assert np.all(np.diff(contrast[:4]) > 0.0)
    assert contrast[-1] - contrast[-2] < 0.15 * (contrast[2] - contrast[0])   # saturated by 3 N
    assert SynthParams().quality(2.0) > 0.9 and SynthParams().quality(0.05) == 0.0


def test_lumen_is_anechoic_wall_bright_and_posterior_enhanced(synth: BModeSynthesizer) -> None:
    sc = scene()
    P = mean_polar(synth, sc)
    p = world_points(PROBE, sc.probe_T_world)
    rho = np.linalg.norm(p - sc.lumen_centre_m, axis=2) / RADIUS_M
    d = PROBE.sample_depths_m()
    ring = (np.abs(np.linalg.norm(p - sc.lumen_centre_m, axis=2) - RADIUS_M - 0.008) < 0.003)
    lumen, wall = P[rho < 0.9], P[(rho > 1.02) & (rho < 1.1)]
    tissue = P[ring & (p[..., 2] > -DEPTH_M)]          # tissue around, above the lumen's centre
    assert lumen.mean() < 10.0 < tissue.mean() - 50.0
    assert wall.mean() > tissue.mean() + 20.0
    # Posterior enhancement: the beams through the lumen's centre, 1-3 cm below it, against the
    # same depths on beams that miss it.
    ang = PROBE.beam_angles_rad()
    through = np.abs(ang) < 0.5 * math.atan(RADIUS_M / (DEPTH_M + 0.05))
    miss = np.abs(ang) > 3.0 * math.atan(RADIUS_M / (DEPTH_M + 0.05))
    below = (d > DEPTH_M + RADIUS_M + 0.01) & (d < DEPTH_M + RADIUS_M + 0.03)
    gain = P[np.ix_(through, below)].mean() - P[np.ix_(miss, below)].mean()
    assert gain > 10.0                                  # about 6.7 dB = 28 gray levels


# -- response to pose and volume -----------------------------------------------------------------

def centroid_angle_rad(mask: np.ndarray) -> float:
    return float(np.average(np.broadcast_to(PROBE.beam_angles_rad()[:, None], mask.shape),
                            weights=mask))


@pytest.mark.parametrize('ry_deg', [-5.0, 5.0])
def test_in_plane_rotation_shifts_the_lumen_laterally(synth: BModeSynthesizer,
                                                     ry_deg: float) -> None:
    base = synth.render(scene(), 0)
    rot = synth.render(scene(ry_rad=math.radians(ry_deg)), 0)
    assert abs(centroid_angle_rad(base.mask)) < math.radians(0.1)
    # +ry turns the beam axis towards +x, so a lumen under the TCP moves to -x (lower beams).
    a = math.radians(ry_deg)
    expected = math.atan2(-RANGE_M * math.sin(a), RANGE_M * math.cos(a) + PROBE.radius_m)
    got = centroid_angle_rad(rot.mask)
    assert math.copysign(1.0, got) == -math.copysign(1.0, ry_deg)
    assert got == pytest.approx(expected, abs=math.radians(0.3))
    assert int(rot.mask.sum()) == pytest.approx(int(base.mask.sum()), rel=0.1)   # shifted only


def test_out_of_plane_tilt_shrinks_the_cross_section(synth: BModeSynthesizer) -> None:
    areas = PROBE.sample_areas_m2()
    got = []
    for tilt_deg in (0.0, 5.0, 8.0):
        f = synth.render(scene(rx_rad=math.radians(tilt_deg)), 0)
        got.append(float((f.mask * areas).sum()))
        offset = RANGE_M * math.sin(math.radians(tilt_deg))   # centre-to-plane distance
        assert got[-1] == pytest.approx(math.pi * (RADIUS_M ** 2 - offset ** 2), rel=0.08)
    assert got[0] > got[1] > got[2]


def test_larger_lumen_volume_gives_a_larger_section(synth: BModeSynthesizer) -> None:
    small = int(synth.render(scene(radius_m=0.006), 0).mask.sum())
    large = int(synth.render(scene(radius_m=0.009), 0).mask.sum())
    assert large / small == pytest.approx((9.0 / 6.0) ** 2, rel=0.1)


def test_frame_type() -> None:
    f = BModeSynthesizer(ConvexProbe(beams=32, samples=64)).render(
        UsScene(pose(), 0.0, None, None, 1.0), 0)
    assert isinstance(f, UsFrame) and f.polar.shape == (32, 64) and f.mask.sum() == 0
    assert f.coupled and 0.0 < f.coupling < 1.0
    with pytest.raises(ValueError, match='frame_index'):
        BModeSynthesizer().render(UsScene(pose(), 0.0, None, None, 1.0), -1)


# -- the tissue block ----------------------------------------------------------------------------

def boxed(box, **kw) -> UsScene:
    """The default scene (TCP 2 mm into the surface, lumen 4 cm deep) with a tissue block."""
    sc = scene(**kw)
    return UsScene(sc.probe_T_world, sc.surface_z_m, sc.lumen_centre_m, sc.lumen_radii_m,
                   sc.contact_force_n, sc.t_ns, tissue_box_m=np.asarray(box, float))


def test_scene_rejects_a_bad_tissue_box() -> None:
    with pytest.raises(ValueError, match='tissue_box_m'):
        boxed([[0.0, 0.0, -0.05]])                                         # not 2 x 3
    with pytest.raises(ValueError, match='tissue_box_m'):
        boxed([[-0.1, 0.1, -0.05], [0.1, -0.1, 0.0]])                      # y min > y max
    with pytest.raises(ValueError, match='tissue_box_m'):
        boxed([[-0.1, -0.1, -0.05], [0.1, 0.1, -0.01]])                    # top below the surface
    with pytest.raises(ValueError, match='tissue_box_m'):
        boxed([[-0.1, -0.1, float('nan')], [0.1, 0.1, 0.0]])


def test_a_box_larger_than_the_image_changes_nothing(synth: BModeSynthesizer) -> None:
    a = synth.render(scene(), 3)
    b = synth.render(boxed([[-1.0, -1.0, -1.0], [1.0, 1.0, 0.0]]), 3)
    assert a.polar.tobytes() == b.polar.tobytes() and a.mask.tobytes() == b.mask.tobytes()
    assert a.coupling == b.coupling


def test_probe_over_the_block_edge_couples_only_the_beams_on_the_block(
        synth: BModeSynthesizer) -> None:
    edge_m = 0.01                          # the block ends 10 mm to the probe's +x side
    f = synth.render(boxed([[-0.2, -0.2, -0.1], [edge_m, 0.2, 0.0]]), 0)
    face_x = world_points(PROBE, pose())[:, 0, 0]
    on = face_x <= edge_m
    assert 0.55 < on.mean() < 0.75
    full = synth.render(scene(), 0)
    assert f.coupled and f.coupling == pytest.approx(full.coupling * on.mean())
    P = mean_polar(synth, boxed([[-0.2, -0.2, -0.1], [edge_m, 0.2, 0.0]]))
    near = slice(int(0.006 / 0.18 * 511), int(0.012 / 0.18 * 511))     # 6-12 mm: tissue
    assert P[on][:, near].mean() > 100.0
    deep = slice(int(0.03 / 0.18 * 511), int(0.06 / 0.18 * 511))        # past the reverb bands
    assert P[~on][:, deep].mean() < 3.0 < 60.0 < P[~on][:, near].max()  # off the block: reverb
    assert not f.mask[~on].any()
    # A coupled beam that leaves through the block's side images nothing from there on.
    p = world_points(PROBE, pose())
    b = int(np.argmin(np.abs(face_x - 0.005)))            # face 5 mm in, crosses the side deeper
    rho = np.linalg.norm(p[b] - [0.0, 0.0, -DEPTH_M], axis=1) / RADIUS_M
    before = (p[b, :, 0] < edge_m - 0.003) & (p[b, :, 2] < -0.005) & (rho > 1.3)
    past = p[b, :, 0] > edge_m + 0.003
    assert past.sum() > 100 and before.sum() > 30
    assert P[b, past].mean() < 3.0 < 80.0 < P[b, before].mean()


def test_below_the_block_bottom_a_bright_table_line_then_no_echo(synth: BModeSynthesizer) -> None:
    bottom_m = 0.07                        # block bottom 70 mm below the surface
    box = [[-0.2, -0.2, -bottom_m], [0.2, 0.2, 0.0]]
    sc = boxed(box)
    P = mean_polar(synth, sc)
    inf = mean_polar(synth, scene())
    d = PROBE.sample_depths_m() - TCP_Z_M        # depth below the surface on the centre beams
    centre = slice(54, 74)                       # beams within about 5 deg of the axis
    tissue = (d > 0.05) & (d < 0.065)            # beside/below the lumen, above the bottom
    line = (d > bottom_m) & (d < bottom_m + 0.0015)
    below = d > bottom_m + 0.005
    assert P[centre][:, tissue].mean() > 80.0
    assert P[centre][:, line].mean() > P[centre][:, tissue].mean() + 20.0
    assert P[centre][:, below].mean() < 3.0                       # only electronic noise
    assert inf[centre][:, below].mean() > 60.0                    # infinite tissue: speckle
    f = synth.render(sc, 0)
    np.testing.assert_array_equal(f.mask, synth.render(scene(), 0).mask)   # lumen in the block


def test_the_mask_and_attenuation_stop_at_the_block(synth: BModeSynthesizer) -> None:
    # A block whose bottom cuts the lumen (centre 40 mm deep, radius 8 mm) at 42 mm: the mask
    # keeps only the part inside the block.
    sc = boxed([[-0.2, -0.2, -0.042], [0.2, 0.2, 0.0]])
    f = synth.render(sc, 0)
    p = world_points(PROBE, sc.probe_T_world)
    inside = ((np.linalg.norm(p - sc.lumen_centre_m, axis=2) < RADIUS_M) & (p[..., 2] < 0.0)
              & (p[..., 2] > -0.042))
    np.testing.assert_array_equal(f.mask, inside.astype(np.uint8))
    assert 0.5 < f.mask.sum() / synth.render(scene(), 0).mask.sum() < 0.7


@pytest.mark.parametrize(('ry_deg', 'rx_deg'), [(3.0, 0.0), (10.0, 0.0), (0.0, 20.0),
                                                (0.0, 30.0), (-15.0, 0.0)])
def test_a_tilted_probe_resting_on_its_face_is_coupled(synth: BModeSynthesizer, ry_deg: float,
                                                       rx_deg: float) -> None:
    """The physical face (the model's 12 mm-radius capsule with a 22 mm flat) touches, not the
    TCP: rotated about its TCP, the probe rests with the TCP above the surface by the capsule's
    drop below it, and must still image."""
    b, a = math.radians(abs(ry_deg)), math.radians(abs(rx_deg))
    drop_m = 0.011 * math.sin(b) + 0.012 * (1.0 - math.cos(b)) + 0.012 * (1.0 - math.cos(a))
    f = synth.render(scene(force_n=3.0, tcp_m=(0.0, 0.0, drop_m), ry_rad=math.radians(ry_deg),
                           rx_rad=math.radians(rx_deg)), 0)
    assert f.coupled and f.coupling > 0.5
    lifted = synth.render(scene(force_n=3.0, tcp_m=(0.0, 0.0, drop_m + 0.004),
                                ry_rad=math.radians(ry_deg), rx_rad=math.radians(rx_deg)), 0)
    assert not lifted.coupled
