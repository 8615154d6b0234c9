"""The self-probe core: its 20-slot schedule, the fits on a linear plant, the axis selection."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dimc_controller.axes import AXES, ROTATION_AXES, Pose, coords, rotation_matrix
from dimc_controller.self_probe import (
    AxisFit,
    SelfProbe,
    SelfProbeConfig,
    SelfProbeError,
    render_result,
    select,
)

NS = 1_000_000_000
TRUE_DX = {'theta_x': 0.0004, 'theta_y': -0.0037, 'theta_z': 0.003, 'x': -0.0039, 'y': 0.0}
TRUE_AREA = {'theta_x': -0.0003, 'theta_y': 0.0001, 'theta_z': 0.0, 'x': 0.0, 'y': -0.0009}


def run_plant(noise=0.0, seed=0):
    rng = np.random.default_rng(seed)
    start = Pose(np.zeros(3), rotation_matrix([math.pi, 0, 0]))
    pose = start
    sp = SelfProbe()
    t, twist = 0, (0.0,) * 6
    for k in range(int(70 / 0.008)):
        v, w = np.asarray(twist[:3]), np.asarray(twist[3:])
        pose = Pose(pose.p + pose.R @ v * 0.008, pose.R @ rotation_matrix(w * 0.008))
        sp.on_pose(pose, t)
        if k % 12 == 0:
            c = coords(pose, start)
            dx = sum(TRUE_DX[a] * c[i] for i, a in enumerate(AXES)) + rng.normal(0, noise)
            area = 0.05 + sum(TRUE_AREA[a] * c[i] for i, a in enumerate(AXES))
            sp.on_frame(t, area, dx, True)
        if k % 12 == 6:
            twist = sp.step(t)
        t += 8_000_000
    return sp


def test_schedule_is_twenty_slots_in_sixty_seconds_and_returns_each_axis():
    c = SelfProbeConfig()
    slots = c.slots()
    assert len(slots) == 20 and c.duration_s == pytest.approx(60.0)
    assert [a for a, _ in slots[::4]] == ['theta_x', 'theta_y', 'theta_z', 'x', 'y']
    for i in range(0, 20, 4):
        assert [s for _, s in slots[i:i + 4]] == [1, 1, -1, -1]


def test_fits_recover_a_linear_plant_and_select_the_rotation_with_the_largest_gain():
    sp = run_plant()
    assert sp.done
    r = sp.result()
    for axis, fit in r.fits.items():
        assert fit.slots_used == 4
        step = 4.5 if axis in ROTATION_AXES else 7.5
        assert [abs(d) for d in fit.displacement] == pytest.approx([step] * 4, rel=0.06)
        assert fit.dx_gain == pytest.approx(TRUE_DX[axis], abs=5e-5)
    # theta_z has a large gain but is never chosen; x is a translation: theta_y centres.
    assert r.centring_axis == 'theta_y' and r.dx_gain == pytest.approx(-0.0037, rel=0.01)
    assert r.search_axes[-1] == 'theta_y' and 'theta_z' not in r.search_axes
    assert r.search_axes[0] == 'y'                       # largest |area gain| first
    assert 'centring_axis: theta_y' in render_result(r, sp.config, {'graph': 'test'})


def test_noisy_sign_disagreement_disqualifies_an_axis():
    nan = math.nan

    def fit(axis, g, agree):
        return AxisFit(axis, 'deg', 4, (4.5,) * 4, (), (), g, 0.9, agree, 0.0, nan, nan)
    fits = {'theta_x': fit('theta_x', 0.004, 0.5), 'theta_y': fit('theta_y', -0.003, 1.0)}
    assert select(fits).centring_axis == 'theta_y'
    fits['theta_y'] = fit('theta_y', -0.001, 1.0)           # below the 0.002 threshold
    with pytest.raises(SelfProbeError, match='no axis'):
        select(fits)


def test_no_target_in_view_times_out():
    sp = SelfProbe(SelfProbeConfig(start_timeout_s=2.0))
    sp.on_pose(Pose(np.zeros(3), np.eye(3)), 0)
    sp.on_frame(0, 0.0, 0.0, False)
    sp.step(0)
    with pytest.raises(SelfProbeError, match='never reached'):
        sp.step(3 * NS)
