"""The arm behind the emulated controller: a small backend protocol and an ideal kinematic arm.

``ArmBackend`` is what ``Fr5Controller`` drives: a joint position servo plus the raw reading of a
six-axis F/T sensor mounted on the flange. ``KinematicArm`` implements it without physics; the
MuJoCo world (``sim_phantom/world.py``) implements it with physics.

Assumptions of ``KinematicArm`` (no physics): each joint follows its target as a first-order lag
with time constant ``tau_s`` (exact discretisation, so any ``dt_s`` is stable); joint torques are
zero; velocities are the finite difference over the last step. The F/T reading is the wrench the
environment applies to the tool, expressed at the sensor origin in the sensor frame (N, N m).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Protocol, runtime_checkable

import numpy as np

from .kinematics import HOME_DEG, Fr5Kinematics

FtModel = Callable[[np.ndarray], np.ndarray]


@runtime_checkable
class ArmBackend(Protocol):
    """The arm a controller servoes. Angles in degrees, frames as in ``kinematics``."""

    def joint_positions_deg(self) -> np.ndarray: ...  # (6,)

    def joint_velocities_deg_s(self) -> np.ndarray: ...  # (6,)

    def joint_torques_nm(self) -> np.ndarray: ...  # (6,)

    def set_joint_targets_deg(self, q_deg: np.ndarray) -> None: ...  # position servo target

    def ft_raw(self) -> np.ndarray: ...  # (6,) Fx,Fy,Fz [N], Tx,Ty,Tz [N m], in the sensor frame

    def ft_sensor_T_flange(self) -> np.ndarray: ...  # 4x4 [m]: the F/T sensor frame in the flange

    def step(self, dt_s: float) -> None: ...  # advance the backend's own time by dt_s


class KinematicArm:
    """Ideal first-order joint tracking, no dynamics.

    ``ft_model`` maps the flange pose in the base frame (4x4, m) to a raw F/T reading (6,) in the
    sensor frame; without one the sensor reads zeros. ``sensor_T_flange`` places the sensor
    (default: the flange frame itself).
    """

    def __init__(self, q0_deg: Sequence[float] = HOME_DEG, tau_s: float = 0.01,
                 ft_model: FtModel | None = None, *,
                 sensor_T_flange: np.ndarray | None = None) -> None:
        if tau_s <= 0.0:
            raise ValueError('tau_s must be > 0')
        self._q = np.asarray(q0_deg, dtype=float).copy()
        self._qd = np.zeros(6)
        self._target = self._q.copy()
        self.tau_s = float(tau_s)
        self.ft_model = ft_model
        self._sensor_T_flange = np.eye(4) if sensor_T_flange is None else np.array(sensor_T_flange)
        self._kin = Fr5Kinematics()
        self.t_s = 0.0

    def joint_positions_deg(self) -> np.ndarray:
        return self._q.copy()

    def joint_velocities_deg_s(self) -> np.ndarray:
        return self._qd.copy()

    def joint_torques_nm(self) -> np.ndarray:
        return np.zeros(6)

    def set_joint_targets_deg(self, q_deg: np.ndarray) -> None:
        q = np.asarray(q_deg, dtype=float)
        if q.shape != (6,) or not np.all(np.isfinite(q)):
            raise ValueError('joint target must be 6 finite values')
        self._target = q.copy()

    def ft_raw(self) -> np.ndarray:
        if self.ft_model is None:
            return np.zeros(6)
        return np.asarray(self.ft_model(self._kin.fk_flange(self._q)), dtype=float).reshape(6)

    def ft_sensor_T_flange(self) -> np.ndarray:
        return self._sensor_T_flange.copy()

    def step(self, dt_s: float) -> None:
        if dt_s <= 0.0:
            return
        alpha = 1.0 - np.exp(-dt_s / self.tau_s)
        dq = (self._target - self._q) * alpha
        self._q = self._q + dq
        self._qd = dq / dt_s
        self.t_s += dt_s

    def set_joint_positions_deg(self, q_deg: Sequence[float]) -> None:
        """Place the arm (test helper): position and target jump, velocity zero."""
        self._q = np.asarray(q_deg, dtype=float).copy()
        self._target = self._q.copy()
        self._qd = np.zeros(6)


class HorizontalSpringSurface:
    """A frictionless horizontal spring floor at base height ``z_m``, as an ``ft_model``.

    The contact point is ``contact_T_flange`` (e.g. the probe tip; default the flange origin).
    Below the surface the floor pushes up (+z base) with ``stiffness_n_m`` × penetration; the
    reading is that wrench at the sensor origin in the sensor frame.
    """

    def __init__(self, z_m: float, stiffness_n_m: float = 1000.0, *,
                 contact_T_flange: np.ndarray | None = None,
                 sensor_T_flange: np.ndarray | None = None) -> None:
        self.z_m = float(z_m)
        self.stiffness_n_m = float(stiffness_n_m)
        self.contact_T_flange = np.eye(4) if contact_T_flange is None else np.array(
            contact_T_flange)
        self.sensor_T_flange = np.eye(4) if sensor_T_flange is None else np.array(sensor_T_flange)

    def __call__(self, flange_T_base: np.ndarray) -> np.ndarray:
        contact_T_base = flange_T_base @ self.contact_T_flange
        sensor_T_base = flange_T_base @ self.sensor_T_flange
        depth = self.z_m - contact_T_base[2, 3]
        if depth <= 0.0:
            return np.zeros(6)
        f_base = np.array([0.0, 0.0, self.stiffness_n_m * depth])
        r_sensor = sensor_T_base[:3, :3]
        f_s = r_sensor.T @ f_base
        lever = r_sensor.T @ (contact_T_base[:3, 3] - sensor_T_base[:3, 3])
        return np.concatenate([f_s, np.cross(lever, f_s)])
