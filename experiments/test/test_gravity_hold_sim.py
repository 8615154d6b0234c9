"""A hold on the bladder phantom while the probe rotates as DIMC's Hold does: the
gravity-compensated wrench is the contact, so the force loop keeps the true contact force in the
band.

The lockstep loop (the bridge's compensation, the admittance and supervisor cores) holds F* = 3 N
on the gel at home while a scripted commander rocks the probe about its x and then its y axis to
+6 deg, -6 deg and back (Hold's cumulative cap) at Hold's 3 deg/s rate. Throughout, the true
contact force (MuJoCo's, noise-free) stays within 1 N of F* and the supervisor never warns, and
the measured |F| follows the true contact within 0.25 N (what is left: the probe's inertia and
the tare's single-sample zero). In the air the same compensation keeps |F| under 0.1 N at
+-20 deg: sim_phantom/test/test_payload_compensation.py.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from dimc_controller.axes import axis_twist
from experiments.lockstep import LockstepRig, RigParams

CONFIG = Path(__file__).resolve().parents[2] / 'config'
RATE_DEG_S = 3.0
TILT_DEG = 6.0
SETTLE_S = 18.0


class Rock:
    """Each axis: to +TILT, to -TILT, back to 0, after ``start_ns``."""

    def __init__(self, start_ns: int) -> None:
        self.plan = []
        t = start_ns
        for axis in ('theta_x', 'theta_y'):
            for sign, span in ((1.0, 1), (-1.0, 2), (1.0, 1)):
                dur = int(span * TILT_DEG / RATE_DEG_S * 1e9)
                self.plan.append((t, t + dur, axis_twist(axis, sign * RATE_DEG_S)))
                t += dur
        self.end_ns = t

    def on_pose(self, pose, t_ns): pass

    def on_force(self, f, t_ns): pass

    def on_features(self, f, t_ns): pass

    def step(self, t_ns):
        for a, b, twist in self.plan:
            if a <= t_ns < b:
                return twist
        return (0.0,) * 6


def test_hold_keeps_the_true_contact_in_the_band_while_rocking(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)                 # MuJoCo writes MUJOCO_LOG.TXT on warnings
    rig = LockstepRig(RigParams.from_config(CONFIG))
    assert rig.gravity is not None              # the shipped bridge config compensates
    rock = Rock(int(SETTLE_S * 1e9))
    rig.run(SETTLE_S + 8 * TILT_DEG / RATE_DEG_S + 1.0, rock)
    t = np.asarray(rig.trace.force_t_ns) * 1e-9
    during = (t >= SETTLE_S) & (t <= rock.end_ns * 1e-9)
    k = 12                                      # 0.1 s means (sensor noise 0.022 N per axis)
    measured = np.convolve(np.asarray(rig.trace.force_n)[during], np.ones(k) / k, 'valid')
    true = np.convolve(np.asarray(rig.trace.true_force_n)[during], np.ones(k) / k, 'valid')
    target = rig.params.admittance.force_target_n
    assert np.abs(true - target).max() < 1.0, (true.min(), true.max())
    assert np.abs(measured - true).max() < 0.25, np.abs(measured - true).max()
    assert max(rig.trace.level) == 0, rig.trace.level_changes
