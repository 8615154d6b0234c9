"""The payload core: identification from synthetic static poses (exact without noise, within
tolerance with it), refusal of degenerate pose sets and bad fits, and compensation that is the
identity at the tare pose and removes the weight at any orientation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fr5_bridge.convert import rpy_deg_to_quaternion
from rus_common.payload import (
    STANDARD_GRAVITY_M_S2,
    GravityCompensator,
    Payload,
    PayloadError,
    StaticSample,
    identify_payload,
    rotation_from_quaternion,
    rotation_from_rpy_deg,
    tilt_spread_deg,
    tool_rotation,
)

G = STANDARD_GRAVITY_M_S2
DOWN = (-497.0, -102.0, 292.0, 180.0, 0.0, 90.0)   # the sim's working pose: probe pointing down
PROBE = Payload(0.30, (0.0, 0.0, -0.0875))          # the sim probe: COM 87.5 mm above the face
BIAS = (0.31, -0.12, 0.45, 0.004, -0.006, 0.002)


def rot_axis(axis: int, deg: float) -> np.ndarray:
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    m = np.eye(3)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
    return m


def tilted(base: tuple, axis: int, deg: float):
    """``base``'s orientation turned by ``deg`` about its own tool axis ``axis``."""
    return tuple(map(tuple, np.asarray(tool_rotation(base)) @ rot_axis(axis, deg)))


def reading(payload: Payload, rotation, bias=BIAS, contact=(0.0,) * 6) -> tuple:
    """What the sensor reads in the air, computed independently of the core: the sensor holds
    the probe, so it reads minus the weight's wrench about the TCP, plus its bias."""
    r = np.asarray(rotation)
    weight_tool = r.T @ np.array([0.0, 0.0, -payload.mass_kg * G])
    torque = np.cross(np.asarray(payload.com_m), weight_tool)
    return tuple(np.concatenate([-weight_tool, -torque]) + np.asarray(bias) + contact)


def pose_set(base=DOWN, deg: float = 25.0) -> list:
    rots = [tool_rotation(base)]
    for axis in (0, 1):
        rots += [tilted(base, axis, +deg), tilted(base, axis, -deg)]
    r = np.asarray(tool_rotation(base)) @ rot_axis(0, deg) @ rot_axis(1, deg) @ rot_axis(2, deg)
    return [*rots, tuple(map(tuple, r))]


def samples(payload=PROBE, rots=None, noise=None, rng=None) -> list[StaticSample]:
    out = []
    for r in rots if rots is not None else pose_set():
        w = np.asarray(reading(payload, r))
        if noise is not None:
            w = w + rng.normal(0.0, 1.0, 6) * np.repeat(noise, 3)
        out.append(StaticSample(r, tuple(w)))
    return out


# ---------------------------------------------------------------------- frames and signs
def test_rotation_is_the_bridges_rz_ry_rx_convention() -> None:
    rx, ry, rz = 30.0, -50.0, 120.0
    r = np.asarray(rotation_from_rpy_deg(rx, ry, rz))
    assert np.allclose(r, rot_axis(2, rz) @ rot_axis(1, ry) @ rot_axis(0, rx))
    x, y, z, w = rpy_deg_to_quaternion(rx, ry, rz)      # the quaternion fr5/tcp_pose carries
    q = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    assert np.allclose(r, q)


def test_the_weight_reads_minus_m_g_on_z_with_the_probe_pointing_down() -> None:
    f = PROBE.gravity_wrench(tool_rotation(DOWN))
    assert f[:3] == pytest.approx((0.0, 0.0, -0.30 * G), abs=1e-12)
    assert f[3:] == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)     # COM on the beam axis
    # Tilted by +20 deg about the tool's y axis: the weight's lateral share and its moment
    # about the TCP (COM above the face) are those of the independent model.
    r = tilted(DOWN, 1, 20.0)
    f = PROBE.gravity_wrench(r)
    assert f == pytest.approx(reading(PROBE, r, bias=(0.0,) * 6), abs=1e-12)
    # up in tool axes is Ry(-20) (0, 0, -1) = (+sin 20, 0, -cos 20)
    assert f[0] == pytest.approx(0.30 * G * math.sin(math.radians(20.0)))
    assert f[4] == pytest.approx(-0.0875 * f[0]) == pytest.approx(-0.0881, abs=1e-4)  # c_z f_x


# ---------------------------------------------------------------------- identification
def test_recovers_mass_and_centre_of_mass_exactly_without_noise() -> None:
    truth = Payload(0.4123, (0.0031, -0.0022, -0.0911))
    fit = identify_payload(samples(truth))
    assert fit.payload.mass_kg == pytest.approx(truth.mass_kg, rel=1e-10)
    assert fit.payload.com_m == pytest.approx(truth.com_m, abs=1e-10)
    assert fit.force_bias_n == pytest.approx(BIAS[:3], abs=1e-10)
    assert fit.torque_bias_nm == pytest.approx(BIAS[3:], abs=1e-10)
    assert fit.force_rms_n < 1e-10 and fit.torque_rms_nm < 1e-10
    assert fit.samples == 6 and min(fit.tilt_spread_deg) > 10.0


def test_three_poses_tilted_about_two_axes_are_enough() -> None:
    rots = [tool_rotation(DOWN), tilted(DOWN, 0, 20.0), tilted(DOWN, 1, 20.0)]
    fit = identify_payload(samples(PROBE, rots))
    assert fit.payload.mass_kg == pytest.approx(0.30, rel=1e-9)
    assert fit.payload.com_m == pytest.approx(PROBE.com_m, abs=1e-9)


def test_within_tolerance_with_sensor_noise() -> None:
    rng = np.random.default_rng(7)
    # 0.5 s means of the sim's 1 kHz noise (0.022 N, 0.0006 N m) are ~20 x quieter; use 5 x.
    masses, coms = [], []
    for _ in range(20):
        fit = identify_payload(samples(PROBE, noise=(0.005, 0.00015), rng=rng))
        masses.append(fit.payload.mass_kg)
        coms.append(fit.payload.com_m)
        assert 0.002 < fit.force_rms_n < 0.01
    assert np.max(np.abs(np.array(masses) - 0.30)) < 0.003                      # 1 %
    assert np.max(np.abs(np.array(coms) - np.array(PROBE.com_m))) < 0.003       # 3 mm


@pytest.mark.parametrize(('rots', 'match'), [
    ([tool_rotation(DOWN)] * 2, 'at least 3'),
    ([tool_rotation(DOWN)] * 5, 'cannot be told from the sensor bias'),
    ([tilted(DOWN, 2, d) for d in (-30, 0, 30, 60)], 'cannot be told'),      # about the beam
    ([tilted(DOWN, 0, d) for d in (-25, 0, 25)], 'one axis only'),
    ([tilted(DOWN, a, d) for a in (0, 1) for d in (-1.0, 1.0)], 'tilt by at least 5'),
])
def test_degenerate_pose_sets_are_refused(rots, match) -> None:
    with pytest.raises(PayloadError, match=match):
        identify_payload(samples(PROBE, rots))


def test_a_contact_or_the_opposite_sign_is_refused() -> None:
    s = samples()
    s[3] = StaticSample(s[3].rotation, tuple(np.asarray(s[3].wrench) + (0, 0, 1.5, 0, 0, 0)))
    with pytest.raises(PayloadError, match='force residual'):
        identify_payload(s)
    flipped = [StaticSample(x.rotation, tuple(-np.asarray(x.wrench))) for x in samples()]
    with pytest.raises(PayloadError, match='negative: the readings follow the opposite sign'):
        identify_payload(flipped)
    with pytest.raises(PayloadError, match='below 0.01 kg'):
        identify_payload(samples(Payload(0.0)))
    with pytest.raises(PayloadError, match='finite'):
        identify_payload([StaticSample(x.rotation, (math.nan,) * 6) for x in samples()])


def test_tilt_spread_of_the_default_kind_of_pose_set() -> None:
    first, second = tilt_spread_deg(pose_set(deg=25.0))
    assert 10.0 < second <= first < 25.0
    assert tilt_spread_deg([tool_rotation(DOWN)]) == (0.0, 0.0)


def test_payload_values() -> None:
    p = Payload.from_params(0.3, (1.0, -2.0, -87.5))
    assert p.com_m == pytest.approx((0.001, -0.002, -0.0875)) and p.active
    assert p.cog_mm == pytest.approx((1.0, -2.0, -87.5))
    assert not Payload(0.0).active
    for bad in (dict(mass_kg=-0.1), dict(mass_kg=math.nan), dict(mass_kg=0.1, com_m=(0, 0))):
        with pytest.raises(PayloadError):
            Payload(**bad)


# ---------------------------------------------------------------------- compensation
def test_compensation_is_the_identity_at_the_tare_pose_and_needs_one() -> None:
    comp = GravityCompensator(PROBE)
    with pytest.raises(PayloadError, match='no tare'):
        comp.compensate((0.0,) * 6, tool_rotation(DOWN))
    assert not comp.ready
    comp.set_tare(tool_rotation(DOWN))
    w = (0.1, -0.2, 3.0, 0.01, 0.0, -0.02)
    assert comp.compensate(w, tool_rotation(DOWN)) == pytest.approx(w, abs=1e-15)
    comp.clear_tare()
    assert not comp.ready


def test_tilting_by_20_deg_reads_about_1_n_without_and_nothing_with_compensation() -> None:
    r_tare = tool_rotation(DOWN)
    comp = GravityCompensator(PROBE)
    comp.set_tare(r_tare)
    for axis in (0, 1):
        r = tilted(DOWN, axis, 20.0)
        tared = np.asarray(reading(PROBE, r)) - np.asarray(reading(PROBE, r_tare))
        assert np.linalg.norm(tared[:3]) == pytest.approx(2 * 0.3 * G * math.sin(math.radians(10)))
        assert np.linalg.norm(comp.compensate(tuple(tared), r)[:3]) < 1e-12


unit = st.floats(-1.0, 1.0, allow_nan=False)
rpy = st.tuples(st.floats(-180, 180), st.floats(-89, 89), st.floats(-180, 180))


@settings(max_examples=200, deadline=None)
@given(tare=rpy, now=rpy, mass=st.floats(0.01, 5.0), com=st.tuples(unit, unit, unit),
       contact=st.tuples(*[st.floats(-20.0, 20.0)] * 6))
def test_compensated_tared_reading_is_the_contact_wrench_at_any_orientation(
        tare, now, mass, com, contact) -> None:
    payload = Payload(mass, tuple(0.2 * c for c in com))
    r_tare, r_now = rotation_from_rpy_deg(*tare), rotation_from_rpy_deg(*now)
    tared = (np.asarray(reading(payload, r_now, contact=contact))
             - np.asarray(reading(payload, r_tare)))
    comp = GravityCompensator(payload)
    comp.set_tare(r_tare)
    assert comp.compensate(tuple(tared), r_now) == pytest.approx(contact, abs=1e-9)
    assert comp.compensate(tuple(tared), r_now) == pytest.approx(
        tuple(tared - np.asarray(comp.correction(r_now))), abs=1e-12)


@given(st.floats(-180, 180), st.floats(-89, 89), st.floats(-180, 180))
@settings(max_examples=200, deadline=None)
def test_a_pose_quaternion_gives_the_controllers_rotation(rx, ry, rz):
    """ft_driver takes the tool orientation from fr5/tcp_pose (a quaternion); it must be the
    rotation the bridge takes from the controller's rx, ry, rz."""
    q = rpy_deg_to_quaternion(rx, ry, rz)
    assert np.allclose(rotation_from_quaternion(*q), rotation_from_rpy_deg(rx, ry, rz),
                       atol=1e-9)


def test_a_zero_quaternion_is_refused():
    with pytest.raises(PayloadError, match='quaternion'):
        rotation_from_quaternion(0.0, 0.0, 0.0, 0.0)
