"""DIMC core on a kinematic plant: Find covers its ranges, Hold centres, the invariants hold."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dimc_controller.axes import Pose, coord_index, coords, rotation_matrix
from dimc_controller.controller import Dimc, Frame, Mode
from dimc_controller.params import DimcParams

# The plant: the probe pose integrates the commanded twist; the image features are a smooth
# function of where the probe is relative to a target whose view is best at ``target``
# (coordinates theta_x, theta_y, theta_z [deg], x, y [mm] relative to the start): the area falls
# off as a Gaussian in the out-of-plane coordinates (theta_x, y), dx is linear in the in-plane
# ones.
NS = 1_000_000_000


@dataclass
class Plant:
    target: np.ndarray = field(default_factory=lambda: np.zeros(5))
    peak_area: float = 0.2
    width_deg: float = 6.0
    width_mm: float = 12.0
    dx_gain: float = 0.01913          # per deg of theta_y
    x_gain: float = -0.004            # per mm of x
    noise: float = 0.0
    seed: int = 0
    area_scale: float = 1.0           # a hook for tests that shrink the view mid-run
    coupled: bool = True

    def __post_init__(self) -> None:
        self.start = Pose(np.array([0.1, -0.2, 0.3]), rotation_matrix([math.pi, 0.0, 0.0]))
        self.pose = self.start
        self.rng = np.random.default_rng(self.seed)

    def coords(self) -> np.ndarray:
        return coords(self.pose, self.start)

    def apply(self, twist, dt_s: float) -> None:
        v = np.asarray(twist[:3], float)
        w = np.asarray(twist[3:], float)
        R = self.pose.R
        self.pose = Pose(self.pose.p + R @ v * dt_s, R @ rotation_matrix(w * dt_s))

    def frame(self, t_ns: int) -> Frame:
        if not self.coupled:
            return Frame(t_ns, 0.0, 0.0, 0.0, False, 'no_coupling')
        c = self.coords() - self.target
        area = self.area_scale * self.peak_area * math.exp(
            -0.5 * ((c[0] / self.width_deg) ** 2 + (c[4] / self.width_mm) ** 2))
        dx = self.dx_gain * c[1] + self.x_gain * c[3]
        if self.noise:
            area = max(0.0, area + self.rng.normal(0.0, self.noise * 0.1))
            dx += self.rng.normal(0.0, self.noise * 0.01)
        if area < 0.002:
            return Frame(t_ns, area, 0.0, 0.0, False, 'no_target')
        if abs(dx) > 0.45:
            return Frame(t_ns, area, dx, 1.0, False, 'edge_contact')
        return Frame(t_ns, area, dx, 1.0, True, '')


def run(dimc: Dimc, plant: Plant, seconds: float, *, t0_ns: int = 0, force_n: float = 3.0,
        latency_s: float = 0.03, pose_dt_s: float = 0.008, hook=None) -> list:
    """Close the loop for ``seconds``: poses every 8 ms, frames at ~10 Hz (delivered
    ``latency_s`` late), control ticks at ~10 Hz between frames. Returns [(t_ns, Output)]."""
    outs = []
    twist = (0.0,) * 6
    dt_ns = int(pose_dt_s * NS)
    pending: list[Frame] = []
    t = t0_ns
    for k in range(int(seconds / pose_dt_s)):
        plant.apply(twist, pose_dt_s)
        dimc.on_pose(plant.pose, t)
        dimc.on_force(force_n, t)
        if k % 12 == 0:
            pending.append(plant.frame(t))
        while pending and t - pending[0].t_ns >= latency_s * NS:
            dimc.on_frame(pending.pop(0))
        if k % 12 == 6:
            out = dimc.step(t)
            twist = out.twist
            outs.append((t, out))
            if hook is not None:
                hook(t, out, plant)
        t += dt_ns
    return outs


P = DimcParams()


def modes(outs):
    return [o.status.mode for _, o in outs]


def test_find_acquires_an_out_of_plane_target_and_hold_centres_it():
    # Out of view at the start (area 0.013, below found_area), 14 deg out of plane and 3 deg
    # off centre in plane.
    plant = Plant(target=np.array([14.0, 3.0, 0.0, 0.0, 0.0]))
    assert plant.frame(0).area < P.found_area
    d = Dimc(P)
    outs = run(d, plant, 120.0)
    last = outs[-1][1].status
    assert last.mode is Mode.HOLD
    f = plant.frame(0)
    assert f.area >= 0.04 and plant.coords()[0] > 2.0       # found along the tilt
    assert abs(f.dx) <= P.dead_band + 0.005                  # centred into the dead band


def test_a_find_pass_covers_its_range_on_every_axis():
    plant = Plant(target=np.array([0.0, 0.0, 0.0, 0.0, 200.0]))   # never seen
    d = Dimc(P)
    seen: dict[str, list[float]] = {a: [] for a in P.axes}

    def hook(t, out, plant):
        s = out.status
        if s.mode is Mode.FIND and s.find_pass == 1:
            seen[s.axis].append(plant.coords()[coord_index(s.axis)])

    run(d, plant, 80.0, hook=hook)
    for axis in P.axes:
        r = P.sweep_range(axis, 1)
        assert min(seen[axis]) <= -r + 0.5 and max(seen[axis]) >= r - 0.5, axis
    assert d.find_pass >= 2                                    # nothing seen: widened
    assert 'widen' in ' '.join(reason for _, _, reason in d.transitions)


def test_widening_grows_by_the_factor_and_stops_at_the_cap():
    for axis in P.axes:
        r = [P.sweep_range(axis, k) for k in range(1, 8)]
        cap = P.range_cap(axis)
        assert r[1] == pytest.approx(min(r[0] * 1.6, cap))
        assert max(r) <= cap and r[-1] == pytest.approx(cap)


def test_rotation_past_the_budget_drives_home_first():
    plant = Plant(target=np.array([0.0, 0.0, 0.0, 0.0, 500.0]))
    d = Dimc(P)
    outs = run(d, plant, 400.0)
    assert Mode.HOME in modes(outs)
    for _, o in outs:
        # Home triggers once the rotation exceeds the budget: it never runs far past it.
        assert o.status.total_rotation_deg <= P.home_rotation_deg + 1.5
    home = [i for i, (_, o) in enumerate(outs) if o.status.mode is Mode.HOME]
    after = outs[home[-1] + 1][1].status
    assert after.mode is Mode.FIND and after.total_rotation_deg < 1.0


def test_theta_z_is_never_swept_or_drifted():
    plant = Plant(target=np.array([0.0, 0.0, 0.0, 0.0, 500.0]))
    d = Dimc(P)
    run(d, plant, 100.0)
    assert abs(plant.coords()[2]) < 0.5
    assert 'theta_z' not in P.axes


def test_hold_never_exceeds_the_rate_limit_or_the_cumulative_cap():
    # dx can only be zeroed by 12 deg: the cap (6 deg) must stop Hold at 6.
    plant = Plant(target=np.array([0.0, 12.0, 0.0, 0.0, 0.0]), x_gain=0.0)
    d = Dimc(P)
    outs = run(d, plant, 60.0)
    holds = [o for _, o in outs if o.status.mode is Mode.HOLD]
    assert holds
    for o in holds:
        assert abs(math.degrees(o.twist[4])) <= P.rate_limit_deg_s + 1e-9
        assert abs(o.status.cumulative_correction) <= P.max_correction_deg + 0.3
    assert any(o.status.hold_reason == 'correction_cap' for o in holds)


def test_half_best_returns_to_the_best_pose_and_re_enters_find():
    plant = Plant(target=np.array([0.0, 0.0, 0.0, 0.0, 0.0]))
    d = Dimc(P)
    outs = run(d, plant, 10.0)
    assert outs[-1][1].status.mode is Mode.HOLD
    plant.area_scale = 0.3                     # the view shrinks below half its best
    outs += run(d, plant, 30.0, t0_ns=outs[-1][0] + NS // 10)
    after = modes(outs)
    i = after.index(Mode.HOLD)
    assert Mode.RETURN in after[i:]
    j = after.index(Mode.RETURN, i)
    assert Mode.FIND in after[j:]
    assert any('best' in r for _, m, r in d.transitions if m is Mode.RETURN)


def test_stale_features_and_uncoupled_frames_give_zero():
    d = Dimc(P)
    plant = Plant()
    outs = run(d, plant, 5.0)
    t = outs[-1][0]
    # no frame for longer than the timeout: zero, the mode kept, the reason said
    mode = d.mode
    for k in range(1, 12):
        d.on_pose(plant.pose, t + k * NS // 10)
        out = d.step(t + k * NS // 10)
    assert out.twist == (0.0,) * 6 and out.status.hold_reason == 'features_stale'
    assert d.mode is mode
    d.on_frame(Frame(t + 12 * NS // 10, 0.0, 0.0, 0.0, False, 'no_coupling'))
    d.on_pose(plant.pose, t + 12 * NS // 10)
    out = d.step(t + 12 * NS // 10)
    assert out.twist == (0.0,) * 6 and out.status.hold_reason == 'no_coupling'


def test_idle_until_contact():
    d = Dimc(P)
    plant = Plant()
    outs = run(d, plant, 3.0, force_n=0.2)
    assert all(o.twist == (0.0,) * 6 and o.status.mode is Mode.IDLE for _, o in outs)


frames = st.builds(
    lambda area, dx, lcf, valid, reason: (area, dx, lcf, valid, reason),
    st.floats(0.0, 0.5), st.floats(-0.6, 0.6), st.floats(0.0, 1.0), st.booleans(),
    st.sampled_from(['', 'no_target', 'no_coupling', 'edge_contact', 'fragmented']))


@settings(max_examples=40, deadline=None)
@given(st.lists(frames, min_size=5, max_size=120), st.integers(0, 3))
def test_invariants_on_arbitrary_feature_streams(stream, seed):
    """Whatever the features: linear.z is never commanded, every axis stays within the safety
    envelope's rates, and Hold never exceeds the cap."""
    plant = Plant(seed=seed)
    d = Dimc(P)
    t = 0
    twist = (0.0,) * 6
    for k in range(len(stream) * 12):
        plant.apply(twist, 0.008)
        d.on_pose(plant.pose, t)
        d.on_force(3.0, t)
        if k % 12 == 0:
            area, dx, lcf, valid, reason = stream[k // 12]
            d.on_frame(Frame(t, area, dx, lcf, valid and reason == '', reason))
        if k % 12 == 6:
            out = d.step(t)
            twist = out.twist
            assert twist[2] == 0.0
            w = max(abs(math.degrees(v)) for v in twist[3:])
            v = max(abs(x) * 1000.0 for x in twist[:2])
            assert w <= max(P.find_rate_deg_s, P.home_rate_deg_s) * math.sqrt(3) + 1e-6
            assert v <= max(P.find_rate_mm_s, P.home_rate_mm_s) * math.sqrt(2) + 1e-6
            if out.status.mode is Mode.HOLD:
                assert math.degrees(math.hypot(*twist[3:])) <= P.rate_limit_deg_s + 1e-6
                assert abs(out.status.cumulative_correction) <= \
                    P.max_correction_deg + P.rate_limit_deg_s / P.rate_hz + 0.1
        t += 8_000_000


def test_a_tilted_probe_sweeping_y_commands_no_beam_axis_motion():
    # The theta_x sweep ends tilted (the target is seen best at 5 deg), then y sweeps: the
    # reference-frame y rotated into the tilted probe frame has a z part, which must be dropped.
    plant = Plant(target=np.array([5.0, 0.0, 0.0, 0.0, 35.0]), peak_area=2.0)
    d = Dimc(P)
    outs = run(d, plant, 60.0)
    swept_y_tilted = [o for _, o in outs if o.status.axis == 'y'
                      and abs(o.status.coords[0]) > 2.0 and o.twist[1] != 0.0]
    assert swept_y_tilted
    assert all(o.twist[2] == 0.0 for _, o in outs)


def test_hold_does_not_move_inside_the_dead_band():
    # dx = 0.01913 * -1 deg = -0.019, inside the 0.0356 dead band: Hold stays put.
    plant = Plant(target=np.array([0.0, 1.0, 0.0, 0.0, 0.0]), x_gain=0.0)
    d = Dimc(P)
    outs = run(d, plant, 10.0)
    holds = [o for _, o in outs if o.status.mode is Mode.HOLD]
    assert holds and all(o.twist == (0.0,) * 6 for o in holds)
    assert holds[-1].status.hold_reason == 'in_dead_band'
