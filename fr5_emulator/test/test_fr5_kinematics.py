"""FR5 kinematics (Pinocchio from the DH table): the reference's check values, round trips, IK."""

from __future__ import annotations

import numpy as np
import pytest

from fr5_emulator.kinematics import (
    HOME_DEG,
    JOINT_LIMITS_DEG,
    Fr5Kinematics,
    matrix_to_pose,
    pose_to_matrix,
    within_limits,
)

LIMITS = np.asarray(JOINT_LIMITS_DEG)


@pytest.fixture(scope='module')
def kin() -> Fr5Kinematics:
    return Fr5Kinematics()


def assert_pose(actual, expected, tol_mm=1e-6, tol_deg=1e-6):
    a, e = np.asarray(actual, dtype=float), np.asarray(expected, dtype=float)
    np.testing.assert_allclose(a[:3], e[:3], atol=tol_mm)
    dang = (a[3:] - e[3:] + 180.0) % 360.0 - 180.0
    np.testing.assert_allclose(dang, 0.0, atol=tol_deg)


def test_check_values_of_the_reference(kin):
    assert_pose(matrix_to_pose(kin.fk_flange([0.0] * 6)), [-820, -202, 50, 90, 0, 0])
    assert_pose(matrix_to_pose(kin.fk_flange(HOME_DEG)), [-497, -102, 477, 180, 0, 90])


def test_home_points_the_flange_straight_down(kin):
    np.testing.assert_allclose(kin.fk_flange(HOME_DEG)[:3, 2], [0.0, 0.0, -1.0], atol=1e-12)


def test_limits_and_home_constants():
    assert HOME_DEG == (0, -90, 90, -90, -90, 0)
    assert JOINT_LIMITS_DEG[1] == (-265.0, 85.0) and JOINT_LIMITS_DEG[2] == (-162.0, 162.0)
    assert within_limits(HOME_DEG)
    assert not within_limits([0, 0, 170, 0, 0, 0])


def test_model_is_built_in_code_with_six_revolute_z_joints(kin):
    assert kin.model.nq == 6
    assert all(j.shortname() == 'JointModelRZ' for j in kin.model.joints[1:])


def test_pose_helpers_round_trip_and_convention():
    rng = np.random.default_rng(1)
    for _ in range(50):
        pose = [*rng.uniform(-500, 500, 3), *rng.uniform(-179, 179, 1), *rng.uniform(-89, 89, 1),
                *rng.uniform(-179, 179, 1)]
        assert_pose(matrix_to_pose(pose_to_matrix(pose)), pose, 1e-9, 1e-9)
    # R = Rz(rz)·Ry(ry)·Rx(rx): rotating x by rz=90 about z gives +y; translation in metres.
    t = pose_to_matrix([1000, 0, 0, 0, 0, 90])
    np.testing.assert_allclose(t[:3, 0], [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(t[:3, 3], [1, 0, 0])
    r = pose_to_matrix([0, 0, 0, 30, 20, 10])[:3, :3]

    def rot(axis, deg):
        c, s = np.cos(np.deg2rad(deg)), np.sin(np.deg2rad(deg))
        m = {'x': [[1, 0, 0], [0, c, -s], [0, s, c]], 'y': [[c, 0, s], [0, 1, 0], [-s, 0, c]],
             'z': [[c, -s, 0], [s, c, 0], [0, 0, 1]]}[axis]
        return np.array(m)

    np.testing.assert_allclose(r, rot('z', 10) @ rot('y', 20) @ rot('x', 30), atol=1e-12)


def test_tool_offsets_the_tcp_along_flange_z(kin):
    tool = pose_to_matrix([0, 0, 150, 0, 0, 0])
    assert_pose(matrix_to_pose(kin.fk_tcp(HOME_DEG, tool)), [-497, -102, 327, 180, 0, 90])


def test_jacobian_matches_finite_differences(kin):
    q = np.array([10.0, -80.0, 100.0, -110.0, -80.0, 20.0])
    tool = pose_to_matrix([0, 20, 120, 0, 0, 0])
    jac = kin.jacobian(q, tool)
    h = 1e-6
    for i in range(6):
        dq = np.zeros(6)
        dq[i] = np.rad2deg(h)
        t0, t1 = kin.fk_tcp(q, tool), kin.fk_tcp(q + dq, tool)
        np.testing.assert_allclose((t1[:3, 3] - t0[:3, 3]) / h, jac[:3, i], atol=1e-5)


@pytest.mark.parametrize('seed', range(8))
def test_ik_round_trip_from_a_nearby_seed(kin, seed):
    rng = np.random.default_rng(seed)
    tool = pose_to_matrix([0, 0, 100, 0, 0, 0]) if seed % 2 else None
    q = rng.uniform(LIMITS[:, 0] * 0.7, LIMITS[:, 1] * 0.7)
    q[4] = rng.choice([-1, 1]) * rng.uniform(20, 150)  # away from the wrist singularity
    target = kin.fk_tcp(q, tool)
    sol = kin.ik(target, q + rng.normal(0, 3, 6), tool)
    assert sol is not None
    np.testing.assert_allclose(kin.fk_tcp(sol, tool), target, atol=1e-6)
    np.testing.assert_allclose(sol, q, atol=1e-3)  # the solution nearest the seed
    assert within_limits(sol)


def test_ik_small_cartesian_steps_stay_on_the_branch(kin):
    q = np.asarray(HOME_DEG, dtype=float)
    for k in range(20):
        target = kin.fk_flange(q)
        target[:3, 3] += [0.002, -0.001, 0.003 * (-1) ** k]
        sol = kin.ik(target, q)
        assert sol is not None and np.max(np.abs(sol - q)) < 2.0
        q = sol


@pytest.mark.parametrize('pose', [
    [2000, 0, 300, 180, 0, 90],        # beyond the 922 mm reach
    [0, 0, 1500, 180, 0, 0],           # above the shoulder, out of reach
    [-1000, -102, 152, 180, 0, 90],    # just out of reach sideways
])
def test_ik_unreachable_returns_none(kin, pose):
    assert kin.ik(pose_to_matrix(pose), HOME_DEG) is None


def test_ik_respects_joint_limits(kin):
    # A J6 rotation of 200° from home is only reachable as -160°; ask with a seed near +175.
    q = np.array([0.0, -90.0, 90.0, -90.0, -90.0, -160.0])
    sol = kin.ik(kin.fk_flange(q), [0.0, -90.0, 90.0, -90.0, -90.0, 170.0])
    assert sol is not None and within_limits(sol)
    np.testing.assert_allclose(kin.fk_flange(sol), kin.fk_flange(q), atol=1e-6)
