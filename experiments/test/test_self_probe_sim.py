"""The robot self-probe in the lockstep loop recovers the simulator's true image gains.

The self-probe sees only what the live graph sees (U-Net features, the measured pose) and moves
the probe through the supervisor and the bridge's servo shaping. The true gain is measured
independently: finite differences of the synthesizer's exact mask, scan-converted and measured
with the perception feature extractor, at the pose where the self-probe started and at that pose
rotated or translated about and along the probe's own axes by the displacement of the self-probe's
two + slots (9 deg, 15 mm): the secant its slots measure, from geometry alone.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from dimc_controller.axes import AXES, ROTATION_AXES, axis_twist, rotation_matrix
from dimc_controller.self_probe import MIN_DX_GAIN, SelfProbe
from experiments.lockstep import LockstepRig, RigParams, SelfProbeCommander
from us_perception.features import FeatureExtractor
from us_perception.geometry import ScanConverter

CONFIG = Path(__file__).resolve().parents[2] / 'config'


class Prelude:
    """Moves the probe before the self-probe starts (a second, different starting pose)."""

    def __init__(self, moves: list[tuple[str, float]], start_ns: int) -> None:
        self.plan, t = [], start_ns
        for axis, amount in moves:
            rate = 3.0 if axis in ROTATION_AXES else 4.0
            dur = int(abs(amount) / rate * 1e9)
            self.plan.append((t, t + dur, axis_twist(axis, math.copysign(rate, amount))))
            t += dur

    def on_pose(self, pose, t_ns): pass

    def on_force(self, f, t_ns): pass

    def on_features(self, f, t_ns): pass

    def step(self, t_ns):
        for a, b, twist in self.plan:
            if a <= t_ns < b:
                return twist
        return (0.0,) * 6


def true_gains(rig: LockstepRig, steps: dict[str, float]) -> dict[str, float]:
    """d dx / d axis [per deg or mm] of the exact mask from the rig's current pose, over the
    displacement the self-probe's two + slots cover (0 -> 2 steps): the secant the robot's
    slots measure, but from geometry alone (no motion, no segmentation)."""
    conv = ScanConverter(rig.params.perception.pipeline_config().geometry)
    gate = rig.params.perception.pipeline_config().gate
    extractor = FeatureExtractor(conv.sector, conv.geometry.edge_band(gate.edge_band_px), gate)
    base = rig.world.us_scene()
    T0 = base.probe_T_world

    def dx_at(axis: str, amount: float) -> float:
        T = T0.copy()
        i = AXES.index(axis)
        if axis in ROTATION_AXES:
            w = np.zeros(3)
            w[i] = math.radians(amount)
            T[:3, :3] = T0[:3, :3] @ rotation_matrix(w)      # about the TCP, probe axes
        else:
            T[:3, 3] = T0[:3, 3] + T0[:3, i - 3] * amount * 1e-3
        scene = dataclasses.replace(base, probe_T_world=T)
        mask = rig.synth.render(scene, 0).mask
        sector = conv.convert_mask(np.ascontiguousarray(mask.T))
        return extractor.extract(sector, 1.0, True).dx

    return {a: (dx_at(a, 2.0 * steps[a]) - dx_at(a, 0.0)) / (2.0 * steps[a]) for a in AXES}


@pytest.mark.parametrize('prelude', [[], [('theta_x', 3.0), ('x', 6.0)]],
                         ids=['home', 'tilted_and_shifted'])
def test_self_probe_recovers_the_true_gain_and_signs(prelude, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)                 # MuJoCo writes MUJOCO_LOG.TXT on warnings
    rig = LockstepRig(RigParams.from_config(CONFIG))
    rig.run(4.0, Prelude(prelude, rig.t_ns))    # moves in the air, before contact
    rig.run(16.0, Prelude([], 0))               # the force loop makes and settles contact
    probe = SelfProbe()
    c = probe.config
    truth = true_gains(rig, {a: c.move_s * (c.rate_deg_s if a in ROTATION_AXES else c.rate_mm_s)
                             for a in AXES})
    rig.run(probe.config.duration_s + probe.config.rest_s + 1.0, SelfProbeCommander(probe))
    assert probe.done
    result = probe.result()
    centre = result.centring_axis
    print(f'self-probe {prelude}: {centre} {result.dx_gain:+.5f} vs true {truth[centre]:+.5f}; '
          + ', '.join(f'{a} {f.dx_gain:+.5f}/{truth[a]:+.5f}' for a, f in result.fits.items()))
    assert centre == 'theta_y'
    assert result.dx_gain == pytest.approx(truth[centre], rel=0.10), (result.dx_gain, truth)
    for axis, g in truth.items():
        if abs(g) >= MIN_DX_GAIN:
            fit = result.fits[axis]
            assert math.copysign(1.0, fit.dx_gain) == math.copysign(1.0, g), (axis, fit, g)
    assert 'theta_z' not in result.search_axes
    # The loop ran on the force envelope throughout: the supervisor never retreated.
    assert max(rig.trace.level) <= 1, rig.trace.level_changes
