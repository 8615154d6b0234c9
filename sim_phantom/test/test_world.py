"""The MuJoCo world: scenes compile and step, kinematics match the DH check values, the bench has
the paper's equilibrium stiffness, the syringe lifts the surface, the F/T sensor behaves."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from sim_phantom.syringe import Syringe, SyringeError, SyringeSchedule
from sim_phantom.world import BENCH, SCENES, FtNoise, World, WorldConfig, WorldError

QUIET = FtNoise(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


def lower_tcp(world: World, dz_m: float) -> None:
    """Move the joint targets so that the TCP goes straight down by dz_m (one Jacobian step)."""
    m, d = world.model, world.data
    jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    mujoco.mj_jacSite(m, d, jp, jr, m.site('tcp').id)
    dofs = world._arm_dadr
    J = np.vstack([jp[:, dofs], jr[:, dofs]])
    dq = np.linalg.lstsq(J, np.array([0.0, 0.0, -dz_m, 0.0, 0.0, 0.0]), rcond=None)[0]
    world.set_joint_targets_deg(np.degrees(d.ctrl[:6] + dq))


def rpy_deg(R: np.ndarray) -> np.ndarray:
    """FR5 convention R = Rz(rz) Ry(ry) Rx(rx)."""
    return np.degrees([np.arctan2(R[2, 1], R[2, 2]), np.arcsin(-R[2, 0]),
                       np.arctan2(R[1, 0], R[0, 0])])


@pytest.mark.parametrize('scene', sorted(SCENES))
def test_scene_compiles_and_steps(scene):
    w = World(WorldConfig(scene=scene))
    w.step(0.2)
    assert w.t_ns == 200_000_000
    assert np.all(np.isfinite(w.data.qpos)) and np.all(np.isfinite(w.ft_raw()))
    # home keyframe: probe 5 mm above the surface, no contact
    assert w.truth()['contact_force_n'] == 0.0
    assert w.truth()['tcp_z_m'] - w.truth()['surface_z_m'] == pytest.approx(0.005, abs=3e-4)
    assert w.warnings() == {}


@pytest.mark.parametrize('scene', sorted(SCENES))
def test_pressing_into_each_scene_raises_no_mujoco_warning(scene, tmp_path, monkeypatch):
    """MuJoCo reports instability (a reset on bad accelerations), full contact or constraint
    buffers and bad inertia only through its warning counters: none may fire while the probe
    is pressed 4 mm into the scene and held, nor does a bad control go unnoticed."""
    w = World(WorldConfig(scene=scene, ft_noise=QUIET))
    w.step(0.2)
    lower_tcp(w, 0.009)
    w.step(3.0)
    assert w.truth()['contact_force_n'] > 0.5
    assert w.warnings() == {}
    monkeypatch.chdir(tmp_path)                     # MuJoCo logs warnings to ./MUJOCO_LOG.TXT
    w.data.ctrl[0] = np.nan                         # the counter is real: a NaN control fires it
    w.step(0.01)
    assert 'mjWARN_BADCTRL' in w.warnings()


def test_unknown_scene_is_named():
    with pytest.raises(WorldError, match='unknown scene'):
        World(WorldConfig(scene='nope'))


@pytest.mark.parametrize(('q_deg', 'pos_mm', 'rpy'), [
    ((0, 0, 0, 0, 0, 0), (-820, -202, 50), (90, 0, 0)),
    ((0, -90, 90, -90, -90, 0), (-497, -102, 477), (180, 0, 90)),
])
def test_flange_matches_dh_check_values(q_deg, pos_mm, rpy):
    w = World(WorldConfig(ft_noise=QUIET))
    w.data.qpos[w._arm_qadr] = np.radians(q_deg)
    mujoco.mj_forward(w.model, w.data)
    site = w.model.site('flange').id
    np.testing.assert_allclose(w.data.site_xpos[site] * 1000, pos_mm, atol=1e-6)
    got = rpy_deg(w.data.site_xmat[site].reshape(3, 3))
    np.testing.assert_allclose((got - rpy + 180) % 360 - 180, 0, atol=1e-6)


def test_bench_equilibrium_stiffness_is_0374_n_per_mm():
    w = World(WorldConfig(ft_noise=QUIET))
    w.step(0.3)
    lower_tcp(w, 0.0055)                  # 0.5 mm into the pad
    points = []
    for _ in range(6):
        w.step(15.0)                      # > 5 Maxwell relaxation times
        t = w.truth()
        points.append((t['indentation_m'] * 1000, t['contact_fz_world_n']))
        lower_tcp(w, 0.0015)
    x, y = np.array(points).T
    slope, _ = np.polyfit(x, y, 1)
    r2 = np.corrcoef(x, y)[0, 1] ** 2
    assert slope == pytest.approx(0.374, rel=0.02)
    assert r2 > 0.997
    assert y.max() > 2.5                  # the fit spans the held range


def test_ft_sensor_reads_probe_weight_and_contact():
    w = World(WorldConfig(ft_noise=QUIET))
    w.step(0.3)
    probe_mass = sum(w.model.body_mass[b] for b in range(w.model.nbody)
                     if w.model.body_rootid[b] and w.model.body(b).name == 'probe')
    free = w.ft_raw()
    # pointing down, the flange holds the probe up: -m g along the sensor's z (world down)
    assert free[2] == pytest.approx(-probe_mass * 9.81, rel=1e-3)
    lower_tcp(w, 0.010)
    w.step(20.0)
    pressed = w.ft_raw() - free
    assert pressed[2] > 1.0               # tared reading is +z when pressing into the tissue
    assert pressed[2] == pytest.approx(w.truth()['contact_fz_world_n'], rel=0.02)


def test_ft_noise_bias_and_determinism():
    cfg = WorldConfig(seed=7)
    a, b = World(cfg), World(cfg)
    samples = []
    for _ in range(2000):
        a.step(0.001)
        b.step(0.001)
        samples.append(a.ft_raw())
    np.testing.assert_array_equal(a.ft_raw(), b.ft_raw())        # same seed, same samples
    s = np.array(samples)
    assert s[:, 0].std() == pytest.approx(FtNoise().force_sd_n, rel=0.1)
    other = World(WorldConfig(seed=8))
    assert not np.allclose(other.ft_raw()[:3], a.ft_raw()[:3], atol=0.05)   # new session bias


def test_syringe_lifts_the_bench_surface():
    sched = SyringeSchedule.from_dict({'initial_ml': 0.0, 'events': [
        {'t_s': 0.5, 'volume_ml': 40.0, 'duration_s': 1.0}]})
    w = World(WorldConfig(ft_noise=QUIET, syringe=sched))
    z0 = w.truth()['surface_z_m']
    w.step(3.0)
    t = w.truth()
    assert t['syringe_volume_ml'] == pytest.approx(40.0)
    assert t['surface_z_m'] - z0 == pytest.approx(40.0 * BENCH.lift_m_per_ml, rel=0.02)


def test_syringe_schedule_and_errors(tmp_path):
    p = tmp_path / 's.yaml'
    p.write_text('syringe:\n  initial_ml: 10\n  events:\n'
                 '    - {t_s: 1.0, volume_ml: 20, duration_s: 2.0}\n'
                 '    - {t_s: 5.0, volume_ml: -50, duration_s: 1.0}\n')
    s = Syringe(SyringeSchedule.from_yaml(p))
    ns = 1_000_000_000
    assert s.volume_ml(0) == 10.0
    assert s.volume_ml(2 * ns) == pytest.approx(20.0)
    assert s.volume_ml(4 * ns) == pytest.approx(30.0)
    assert s.volume_ml(7 * ns) == 0.0                      # clipped at empty
    s.command(8 * ns, 15.0, 0.5)
    assert s.busy(8 * ns + 1) and s.volume_ml(9 * ns) == pytest.approx(0.0 + 15.0)
    with pytest.raises(SyringeError, match='duration_s'):
        SyringeSchedule.from_dict({'events': [{'t_s': 0, 'volume_ml': 1, 'duration_s': 0}]})
    with pytest.raises(SyringeError, match='malformed'):
        SyringeSchedule.from_dict({'events': [{'t_s': 0}]})


def test_lumen_volume_sets_radii_and_lifts_the_gel():
    sched = SyringeSchedule.from_dict({'initial_ml': 60.0, 'events': [
        {'t_s': 0.2, 'volume_ml': 60.0, 'duration_s': 1.0}]})
    w = World(WorldConfig(scene='bladder_phantom', ft_noise=QUIET, syringe=sched))
    w.step(0.1)
    _, r0 = w.lumen()
    z0 = w.truth()['surface_z_m']
    assert 4.0 / 3.0 * np.pi * np.prod(r0) * 1e6 == pytest.approx(60.0, rel=1e-6)
    w.step(2.0)
    _, r1 = w.lumen()
    assert 4.0 / 3.0 * np.pi * np.prod(r1) * 1e6 == pytest.approx(120.0, rel=1e-6)
    assert w.truth()['surface_z_m'] - z0 == pytest.approx(60.0 * 4.0e-5, rel=0.05)
    assert World(WorldConfig(ft_noise=QUIET)).lumen() is None


def test_the_tissue_block_is_the_gel_box_and_follows_its_slide():
    sched = SyringeSchedule.from_dict({'initial_ml': 60.0, 'events': [
        {'t_s': 0.2, 'volume_ml': 60.0, 'duration_s': 1.0}]})
    w = World(WorldConfig(scene='bladder_phantom', ft_noise=QUIET, syringe=sched))
    # before any step the lumen already has the schedule's volume
    assert 4.0 / 3.0 * np.pi * np.prod(w.lumen()[1]) * 1e6 == pytest.approx(60.0, rel=1e-6)
    box = w.tissue_box()
    np.testing.assert_allclose(box[1] - box[0], [0.16, 0.12, 0.06], atol=1e-12)
    np.testing.assert_allclose(box.mean(axis=0)[:2], w.lumen()[0][:2], atol=1e-12)
    sc = w.us_scene()
    assert sc.tissue_box_m[1, 2] == pytest.approx(sc.surface_z_m, abs=1e-9)
    w.step(3.0)
    sc = w.us_scene()
    assert sc.tissue_box_m[1, 2] == pytest.approx(sc.surface_z_m, abs=1e-9)
    assert sc.tissue_box_m[0, 2] - box[0, 2] == pytest.approx(60.0 * 4.0e-5, rel=0.05)
    assert World(WorldConfig(ft_noise=QUIET)).us_scene().tissue_box_m is None   # the bench


def test_shipped_schedules_load():
    from sim_phantom.node import SCENARIO_DIR, resolve_schedule
    paths = sorted(SCENARIO_DIR.glob('*.yaml'))
    assert paths
    for path in paths:
        s = resolve_schedule(path.name)
        assert s is not None and s.events, path.name


@pytest.mark.parametrize(('name', 'episode_s', 'full_s'), [
    ('hydrodistension.yaml', 120.0, (60.0, 80.0)),
    ('hydrodistension_short.yaml', 60.0, (30.0, 38.0))])
def test_hydrodistension_schedules_fill_to_140_ml_and_back_within_the_episode(name, episode_s,
                                                                              full_s):
    from sim_phantom.node import resolve_schedule
    from sim_phantom.world import PHANTOM, lumen_radii_m
    sched = resolve_schedule(name)
    s = Syringe(sched)
    ns = 1_000_000_000
    assert s.volume_ml(0) == 60.0 == PHANTOM.reference_ml
    for t in full_s:
        assert s.volume_ml(int(t * ns)) == pytest.approx(140.0)
    assert s.volume_ml(int(episode_s * ns)) == pytest.approx(60.0)
    assert max(e.t_s + e.duration_s for e in sched.events) <= episode_s - 10.0
    # the full lumen stays inside the 60 mm block, under the surface
    r = lumen_radii_m(140.0, PHANTOM.lumen_aspect)
    assert 0.032 + r[2] < 0.06 and 0.032 - r[2] > 0.003


def test_world_scene_renders_the_lumen_once_in_contact():
    from sim_phantom.ultrasound import BModeSynthesizer
    w = World(WorldConfig(scene='bladder_phantom', ft_noise=QUIET))
    synth = BModeSynthesizer(seed=3)
    w.step(0.2)
    free = synth.render(w.us_scene(), 0)
    assert not free.coupled and free.mask.sum() == 0       # 5 mm above the gel: no image
    lower_tcp(w, 0.009)                                     # 4 mm into the gel
    w.step(3.0)
    scene = w.us_scene()
    assert scene.contact_force_n > 1.0
    frame = synth.render(scene, 1)
    assert frame.coupled and frame.mask.sum() > 1000
    beams = np.nonzero(frame.mask.any(axis=1))[0]
    centre = (beams.min() + beams.max()) / 2
    assert abs(centre - (frame.mask.shape[0] - 1) / 2) < 3   # lumen straight below the probe
    # the 60 mm block: a bright table line at its bottom, nothing below it
    depth = synth.probe.sample_depths_m()
    axis = frame.polar[54:74].astype(float)
    assert axis[:, (depth > 0.045) & (depth < 0.058)].mean() > 80.0
    assert axis[:, (depth > 0.066)].mean() < 3.0
