"""The blind starting poses: eight named, frozen offsets; each reachable within the FR5's limits,
with the probe face over the gel block, the lumen out of view at contact (exact mask, with a
margin), yet found within DIMC's widest search; World.start_pose puts the arm there."""

from __future__ import annotations

import dataclasses
from dataclasses import replace

import numpy as np
import pytest

from fr5_emulator.kinematics import Fr5Kinematics, within_limits
from sim_phantom import blind_poses as bp
from sim_phantom.ultrasound import BModeSynthesizer
from sim_phantom.world import FtNoise, World, WorldConfig, WorldError

QUIET = FtNoise(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
NAMES = [p.name for p in bp.POSES]


@pytest.fixture(autouse=True)
def _in_tmp(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)          # MuJoCo writes MUJOCO_LOG.TXT into the cwd on warnings


@pytest.fixture(scope='module')
def phantom():
    """The bladder phantom at rest (60 mL), its scene (surface, lumen, block) and the TCP tool."""
    w = World(WorldConfig(scene='bladder_phantom', ft_noise=QUIET))
    return w.us_scene(), w.tool_T_flange()


@pytest.fixture(scope='module')
def synth() -> BModeSynthesizer:
    return BModeSynthesizer(seed=0)


def contact_T(pose: bp.BlindPose, scene) -> np.ndarray:
    start = bp.start_T_world(pose, scene.lumen_centre_m, scene.surface_z_m)
    return bp.seat_on_surface(start, scene.surface_z_m)


def test_eight_named_frozen_poses_of_several_kinds():
    assert len(bp.POSES) == 8 and len(set(NAMES)) == 8 and bp.names() == tuple(NAMES)
    assert all(bp.get(n) is p for n, p in zip(NAMES, bp.POSES, strict=True))
    with pytest.raises(ValueError, match='pose1'):
        bp.get('pose9')
    with pytest.raises(dataclasses.FrozenInstanceError):
        bp.POSES[0].x_mm = 1.0
    assert all(p.rz_deg == 0.0 and 0.0 < p.height_mm <= 10.0 for p in bp.POSES)
    kinds = {'lateral': sum(abs(p.x_mm) >= 10.0 for p in bp.POSES),
             'elevation +': sum(p.y_mm > 0.0 for p in bp.POSES),
             'elevation -': sum(p.y_mm < 0.0 for p in bp.POSES),
             'out of plane': sum(p.rx_deg != 0.0 for p in bp.POSES),
             'in plane': sum(p.ry_deg != 0.0 for p in bp.POSES)}
    assert min(kinds.values()) >= 2, kinds
    with pytest.raises(ValueError, match='height_mm'):
        bp.BlindPose('x', 0.0, 0.0, 0.0, 0.0, height_mm=-1.0)


def test_offsets_are_in_the_reference_probe_frame():
    p = bp.BlindPose('t', x_mm=10.0, y_mm=-20.0, rx_deg=90.0 - 1e-9, ry_deg=0.0)
    T = bp.start_T_world(p, np.array([1.0, 2.0, 0.0]), 0.5)
    # probe x = world +y, probe y = world +x: the TCP moves 10 mm along world y, -20 mm along x
    np.testing.assert_allclose(T[:3, 3], [0.98, 2.01, 0.505], atol=1e-12)
    # rx turns the beam (probe z) about probe x: it ends along -probe y = world -x
    np.testing.assert_allclose(T[:3, 2], [-1.0, 0.0, 0.0], atol=1e-9)
    seated = bp.seat_on_surface(bp.start_T_world(replace(p, rx_deg=30.0), np.zeros(3), 0.5), 0.5)
    assert seated[2, 3] == pytest.approx(0.5)


@pytest.mark.parametrize('name', NAMES)
def test_every_pose_is_reachable_over_the_block_and_blind_at_contact(name, phantom, synth):
    scene, tool = phantom
    pose = bp.get(name)
    start = bp.start_T_world(pose, scene.lumen_centre_m, scene.surface_z_m)
    kin = Fr5Kinematics(tool)
    q = kin.ik(start, (0.0, -90.0, 90.0, -90.0, -90.0, 0.0))
    assert q is not None and within_limits(q)
    np.testing.assert_allclose(kin.fk_tcp(q), start, atol=1e-6)
    contact = contact_T(pose, scene)
    box = scene.tissue_box_m
    assert bp.face_over_block(start, box) and bp.face_over_block(contact, box)
    mask, coupling, coupled = synth.truth(bp.contact_scene(scene, contact))
    assert coupled and coupling > 0.9                  # imaging tissue, just not the lumen
    assert mask.sum() == 0
    larger = replace(scene, lumen_radii_m=scene.lumen_radii_m * 1.08)
    assert synth.truth(bp.contact_scene(larger, contact))[0].sum() == 0   # with a margin


@pytest.mark.parametrize('name', NAMES)
def test_every_pose_is_found_within_the_search_range(name, phantom, synth):
    scene, _ = phantom
    contact = contact_T(bp.get(name), scene)
    best = bp.best_view(contact, scene, synth)
    assert best.area >= bp.FINDABLE_AREA, best
    limit = bp.SEARCH_Y_MM if best.axis == 'y' else bp.SEARCH_ROT_DEG
    assert abs(best.amount) <= limit
    T = bp.search_T_world(contact, best.axis, best.amount, scene.surface_z_m)
    assert bp.face_over_block(T, scene.tissue_box_m, margin_m=0.0)


def test_area_fraction_is_a_share_of_the_sector(synth):
    full = np.ones((synth.probe.beams, synth.probe.samples), np.uint8)
    assert bp.area_fraction(full) == pytest.approx(1.0)
    half = full.copy()
    half[: synth.probe.beams // 2] = 0
    assert bp.area_fraction(half) == pytest.approx(0.5)


def test_world_starts_at_the_pose_clear_of_the_gel_and_presses_into_a_blind_view(synth):
    pose = bp.get('pose7')                     # rotated in plane: the capsule's end touches first
    w = World(WorldConfig(scene='bladder_phantom', ft_noise=QUIET, start_pose=pose))
    scene = w.us_scene()
    start = bp.start_T_world(pose, scene.lumen_centre_m, scene.surface_z_m)
    np.testing.assert_allclose(scene.probe_T_world, start, atol=1e-6)
    np.testing.assert_allclose(np.radians(w.joint_positions_deg()), w.data.ctrl[:6], atol=1e-12)
    w.step(0.1)
    assert w.truth()['contact_force_n'] == 0.0                 # held, above the gel
    np.testing.assert_allclose(w.us_scene().probe_T_world, start, atol=3e-4)   # servo sag
    # press along the beam to about 3 N (what the force loop does)
    kin = Fr5Kinematics(w.tool_T_flange())
    q, s = w.joint_positions_deg(), 0.0
    while w.truth()['contact_force_n'] < 3.0 and s < 0.02:
        s += 0.0002 if w.truth()['contact_force_n'] < 2.0 else 0.00002
        target = start.copy()
        target[:3, 3] += s * start[:3, 2]
        q = kin.ik(target, q)
        w.set_joint_targets_deg(q)
        w.step(0.01)
    w.step(0.3)
    scene = w.us_scene()
    assert scene.contact_force_n > 2.0 and w.warnings() == {}
    mask, _, coupled = synth.truth(scene)
    assert coupled and mask.sum() == 0


def test_the_start_height_holds_for_a_schedule_starting_off_the_reference_volume():
    from sim_phantom.syringe import SyringeSchedule
    w = World(WorldConfig(scene='bladder_phantom', ft_noise=QUIET, start_pose=bp.get('pose2'),
                          syringe=SyringeSchedule(100.0, ())))
    w.step(3.0)                                  # the gel rises 1.6 mm to its new rest
    t = w.truth()
    assert t['tcp_z_m'] - t['surface_z_m'] == pytest.approx(0.005, abs=3e-4)
    assert t['contact_force_n'] == 0.0


def test_start_pose_needs_the_bladder_phantom_and_a_reachable_pose():
    with pytest.raises(WorldError, match='pose1'):
        World(WorldConfig(scene='force_bench', start_pose=bp.get('pose1')))
    with pytest.raises(WorldError, match='reachable'):
        World(WorldConfig(scene='bladder_phantom',
                          start_pose=bp.BlindPose('far', 2000.0, 0.0, 0.0, 0.0)))
    home = World(WorldConfig(scene='bladder_phantom', ft_noise=QUIET))
    np.testing.assert_allclose(home.joint_positions_deg(), [0.0, -90.0, 90.0, -90.0, -90.0, 0.0],
                               atol=1e-5)


def test_vet_accepts_the_shipped_poses_and_names_what_is_wrong(phantom, synth):
    scene, tool = phantom
    assert [bp.vet(p, scene, tool, synth) for p in bp.POSES] == [''] * len(bp.POSES)
    above = bp.BlindPose('above', 0.0, 0.0, 0.0, 0.0)
    assert bp.vet(above, scene, tool, synth) == 'the lumen is in view at contact'
    off_block = bp.BlindPose('off', 0.0, 80.0, 0.0, 0.0)
    assert 'gel block' in bp.vet(off_block, scene, tool, synth)


def test_drawn_poses_are_deterministic_in_the_seed_and_all_pass(phantom, synth):
    scene, tool = phantom
    a = bp.draw(3, 4, scene, tool, synth)
    assert a == bp.draw(3, 4, scene, tool, synth)
    assert a != bp.draw(4, 4, scene, tool, synth)
    assert [p.name for p in a] == ['s3p1', 's3p2', 's3p3', 's3p4']
    for p in a:
        assert bp.vet(p, scene, tool, synth) == ''
        assert bp.from_dict(bp.to_dict(p)) == p
    with pytest.raises(ValueError, match='seed'):
        bp.draw(-1, 1, scene, tool, synth)
    with pytest.raises(ValueError, match='x_mm'):
        bp.from_dict({'name': 'p', 'y_mm': 1, 'rx_deg': 0, 'ry_deg': 0})


def test_a_pose_parses_from_its_name_or_its_values():
    assert bp.parse('pose3') is bp.get('pose3')
    p = bp.BlindPose('s1p2', -3.2, 34.2, 0.9, -3.9)
    assert bp.parse(bp.spec(p)) == p
    for bad in ('pose9', 's:1,2,3', 's:1,2,x,4', ':1,2,3,4'):
        with pytest.raises(ValueError):
            bp.parse(bad)
