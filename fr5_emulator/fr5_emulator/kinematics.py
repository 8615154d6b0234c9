"""FR5 kinematics: the standard DH chain of the reference (§4.1) built in Pinocchio.

Emulates the controller's own forward and inverse kinematics (GetForwardKin, GetInverseKin, the
TCP and flange poses of the state packet). The model is built in code from the DH table
(``pinocchio.Model`` with one ``JointModelRZ`` per joint); no URDF is read.

Frames and units. Naming follows ``a_T_b`` = the pose of frame ``a`` expressed in frame ``b``
(4x4 homogeneous, metres). The base frame is DH frame 0 (z up along J1); the flange frame is DH
frame 6 (z out of the flange). The tool frame (TCP) is given as ``tool_T_flange``, the TCP pose in
the flange frame, which is what ``SetToolCoord`` sets (mm/deg on the wire). Joint angles are in
degrees at this API. Poses on the wire are ``[x, y, z mm, rx, ry, rz deg]`` with
R = Rz(rz)·Ry(ry)·Rx(rx) (fixed X, then Y, then Z).

Assumptions (the reference is silent): IK ignores the controller's eight configuration branches
(``config`` 0-7) and always returns the converged solution nearest to the seed; a solution is
accepted at 1e-4 mm / 1e-6 rad; each joint is wrapped by ±360° to the value within the joint limits
nearest to the seed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pinocchio as pin

# Standard DH table (§4.1): (a [m], alpha [rad], d [m]) for joints 1..6, theta = q, no offsets.
DH_TABLE: tuple[tuple[float, float, float], ...] = (
    (0.0, np.pi / 2, 0.152),
    (-0.425, 0.0, 0.0),
    (-0.395, 0.0, 0.0),
    (0.0, np.pi / 2, 0.102),
    (0.0, -np.pi / 2, 0.102),
    (0.0, 0.0, 0.100),
)

# Joint limits in degrees (§4.2, URDF column): (min, max) per joint.
JOINT_LIMITS_DEG: tuple[tuple[float, float], ...] = (
    (-175.0, 175.0),
    (-265.0, 85.0),
    (-162.0, 162.0),
    (-265.0, 85.0),
    (-175.0, 175.0),
    (-175.0, 175.0),
)

# Flange straight down (world -z); flange at (-497, -102, 477) mm, rpy (180, 0, 90) deg.
HOME_DEG: tuple[float, ...] = (0.0, -90.0, 90.0, -90.0, -90.0, 0.0)

_LIMITS = np.asarray(JOINT_LIMITS_DEG)
_IK_POS_TOL_M = 1e-7
_IK_ROT_TOL_RAD = 1e-6


def _dh_fixed(a: float, alpha: float, d: float) -> pin.SE3:
    """The constant part Tz(d)·Tx(a)·Rx(alpha) of one standard DH link."""
    ca, sa = np.cos(alpha), np.sin(alpha)
    rot = np.array([[1.0, 0.0, 0.0], [0.0, ca, -sa], [0.0, sa, ca]])
    return pin.SE3(rot, np.array([a, 0.0, d]))


def build_model() -> tuple[pin.Model, int]:
    """The FR5 chain as a Pinocchio model and the id of its ``flange`` frame.

    Joint i rotates about z of DH frame i-1, so its placement in the parent joint frame is the
    fixed part of link i-1 (identity for J1, whose axis is the base z axis).
    """
    model = pin.Model()
    model.name = 'fr5'
    parent = 0
    placement = pin.SE3.Identity()
    for i, (a, alpha, d) in enumerate(DH_TABLE):
        lo, hi = np.deg2rad(JOINT_LIMITS_DEG[i])
        parent = model.addJoint(parent, pin.JointModelRZ(), placement, f'j{i + 1}',
                                np.array([1e3]), np.array([3.2]),
                                np.array([lo]), np.array([hi]))
        placement = _dh_fixed(a, alpha, d)
    flange_id = model.addFrame(pin.Frame('flange', parent, 0, placement, pin.FrameType.OP_FRAME))
    return model, flange_id


def pose_to_matrix(pose_mm_deg: Sequence[float]) -> np.ndarray:
    """``[x, y, z mm, rx, ry, rz deg]`` to a 4x4 transform in metres, R = Rz·Ry·Rx."""
    x, y, z, rx, ry, rz = (float(v) for v in pose_mm_deg)
    cx, sx = np.cos(np.deg2rad(rx)), np.sin(np.deg2rad(rx))
    cy, sy = np.cos(np.deg2rad(ry)), np.sin(np.deg2rad(ry))
    cz, sz = np.cos(np.deg2rad(rz)), np.sin(np.deg2rad(rz))
    t = np.eye(4)
    t[:3, :3] = np.array([
        [cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx],
        [sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx],
        [-sy, cy * sx, cy * cx],
    ])
    t[:3, 3] = np.array([x, y, z]) * 1e-3
    return t


def matrix_to_pose(t: np.ndarray) -> list[float]:
    """A 4x4 transform in metres to ``[x, y, z mm, rx, ry, rz deg]`` (R = Rz·Ry·Rx).

    Angles lie in (-180, 180]; ry in [-90, 90]. At ry = ±90° (gimbal lock) rx is set to 0.
    """
    m = np.asarray(t, dtype=float).tolist()
    sy = -m[2][0]
    ry = math.asin(min(max(sy, -1.0), 1.0))
    if abs(sy) < 1.0 - 1e-12:
        rx = math.atan2(m[2][1], m[2][2])
        rz = math.atan2(m[1][0], m[0][0])
    else:
        rx = 0.0
        rz = math.atan2(-m[0][1], m[1][1])
    out = [m[0][3] * 1e3, m[1][3] * 1e3, m[2][3] * 1e3]
    for ang in (rx, ry, rz):
        deg = math.degrees(ang)
        out.append(180.0 if deg <= -180.0 + 1e-9 else deg)
    return out


def rigid_inverse(t: np.ndarray) -> np.ndarray:
    """Inverse of a rigid 4x4 transform."""
    out = np.eye(4)
    rt = t[:3, :3].T
    out[:3, :3] = rt
    out[:3, 3] = -rt @ t[:3, 3]
    return out


def within_limits(q_deg: Sequence[float], tol_deg: float = 1e-9) -> bool:
    """Whether every joint lies inside ``JOINT_LIMITS_DEG`` (with a tolerance)."""
    q = np.asarray(q_deg, dtype=float)
    return bool(np.all(q >= _LIMITS[:, 0] - tol_deg) and np.all(q <= _LIMITS[:, 1] + tol_deg))


def _wrap_near(q_deg: np.ndarray, seed_deg: np.ndarray) -> np.ndarray:
    """Shift each joint by a multiple of 360° to the in-limit value nearest the seed."""
    out = q_deg.copy()
    for i in range(6):
        best = None
        for k in (-2, -1, 0, 1, 2):
            cand = q_deg[i] + 360.0 * k
            if _LIMITS[i, 0] - 1e-9 <= cand <= _LIMITS[i, 1] + 1e-9:
                if best is None or abs(cand - seed_deg[i]) < abs(best - seed_deg[i]):
                    best = cand
        if best is not None:
            out[i] = best
    return out


class Fr5Kinematics:
    """FK, Jacobian and IK of the FR5 flange and of a TCP fixed to it.

    ``tool_T_flange`` is the default tool (TCP pose in the flange frame, 4x4 m); every method
    takes an optional ``tool`` that overrides it for one call.
    """

    def __init__(self, tool_T_flange: np.ndarray | None = None) -> None:
        self.model, self.flange_id = build_model()
        self.data = self.model.createData()
        self.tool_T_flange = np.eye(4) if tool_T_flange is None else np.array(tool_T_flange)

    def _tool(self, tool: np.ndarray | None) -> np.ndarray:
        return self.tool_T_flange if tool is None else np.asarray(tool, dtype=float)

    def _flange_se3(self, q_rad: np.ndarray) -> pin.SE3:
        pin.framesForwardKinematics(self.model, self.data, q_rad)
        return self.data.oMf[self.flange_id]

    def fk_flange(self, q_deg: Sequence[float]) -> np.ndarray:
        """Flange pose in the base frame (4x4, m) for joints in degrees."""
        return self._flange_se3(np.deg2rad(np.asarray(q_deg, dtype=float))).homogeneous.copy()

    def fk_tcp(self, q_deg: Sequence[float], tool: np.ndarray | None = None) -> np.ndarray:
        """TCP pose in the base frame (4x4, m): flange pose times ``tool_T_flange``."""
        return self.fk_flange(q_deg) @ self._tool(tool)

    def jacobian(self, q_deg: Sequence[float], tool: np.ndarray | None = None) -> np.ndarray:
        """6x6 geometric Jacobian of the TCP: rows (v [m/s], w [rad/s]) in base-frame axes at
        the TCP origin, columns per joint rate in rad/s."""
        q = np.deg2rad(np.asarray(q_deg, dtype=float))
        return self._jacobian_rad(q, self._tool(tool), pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)

    def _jacobian_rad(self, q_rad: np.ndarray, tool: np.ndarray,
                      ref: pin.ReferenceFrame) -> np.ndarray:
        pin.computeJointJacobians(self.model, self.data, q_rad)
        pin.updateFramePlacements(self.model, self.data)
        j_local = pin.getFrameJacobian(self.model, self.data, self.flange_id,
                                       pin.ReferenceFrame.LOCAL)
        tool_se3 = pin.SE3(tool[:3, :3], tool[:3, 3])
        j_tool = tool_se3.inverse().action @ j_local  # LOCAL at the TCP
        if ref == pin.ReferenceFrame.LOCAL:
            return j_tool
        rot = self.data.oMf[self.flange_id].rotation @ tool[:3, :3]
        out = np.empty_like(j_tool)
        out[:3] = rot @ j_tool[:3]
        out[3:] = rot @ j_tool[3:]
        return out

    def ik(self, target_T_base: np.ndarray, q_seed_deg: Sequence[float],
           tool: np.ndarray | None = None, *, max_iter: int = 60) -> np.ndarray | None:
        """Joints (deg) that put the TCP at ``target_T_base``, nearest to the seed, inside the
        joint limits; ``None`` when no such solution is found (the controller's error 112).

        Damped least squares from the seed first; if that fails, from a few fixed restarts, and
        the converged in-limit solution nearest to the seed wins.
        """
        tool_m = self._tool(tool)
        target = pin.SE3(np.asarray(target_T_base, dtype=float)[:3, :3],
                         np.asarray(target_T_base, dtype=float)[:3, 3])
        target_flange = target * pin.SE3(tool_m[:3, :3], tool_m[:3, 3]).inverse()
        seed = np.asarray(q_seed_deg, dtype=float)
        # Cheap reach test: the wrist centre must lie within the arm's reach.
        if np.linalg.norm(target_flange.translation[:2]) > 1.2 or \
                abs(target_flange.translation[2] - 0.152) > 1.2:
            return None
        sol = self._dls(target_flange, seed, max_iter)
        if sol is not None:
            return sol
        best = None
        for restart in self._restarts(seed):
            cand = self._dls(target_flange, restart, max_iter)
            if cand is not None and (best is None or
                                     np.linalg.norm(cand - seed) < np.linalg.norm(best - seed)):
                best = cand
        return best

    @staticmethod
    def _restarts(seed: np.ndarray) -> list[np.ndarray]:
        home = np.asarray(HOME_DEG)
        return [home,
                np.array([seed[0], -90.0, 90.0, -90.0, -90.0, seed[5]]),
                np.array([seed[0], -60.0, 120.0, -150.0, -90.0, seed[5]]),
                np.array([seed[0] + 90.0, -90.0, 90.0, -90.0, -90.0, 0.0]),
                np.array([seed[0] - 90.0, -90.0, 90.0, -90.0, -90.0, 0.0]),
                np.array([seed[0], -120.0, -90.0, -60.0, 90.0, seed[5]]),
                np.array([seed[0], -30.0, 60.0, -120.0, 90.0, seed[5]])]

    def _dls(self, target_flange: pin.SE3, seed_deg: np.ndarray,
             max_iter: int) -> np.ndarray | None:
        q = np.deg2rad(np.clip(seed_deg, _LIMITS[:, 0], _LIMITS[:, 1]))
        lo, hi = np.deg2rad(_LIMITS[:, 0]), np.deg2rad(_LIMITS[:, 1])
        eye = np.eye(6)
        damping = 1e-4
        for _ in range(max_iter):
            current = self._flange_se3(q)
            err = pin.log6(current.actInv(target_flange)).vector  # LOCAL flange frame
            if np.linalg.norm(err[:3]) < _IK_POS_TOL_M and \
                    np.linalg.norm(err[3:]) < _IK_ROT_TOL_RAD:
                q_deg = _wrap_near(np.rad2deg(q), seed_deg)
                return q_deg if within_limits(q_deg, 1e-6) else None
            jac = self._jacobian_rad(q, np.eye(4), pin.ReferenceFrame.LOCAL)
            dq = jac.T @ np.linalg.solve(jac @ jac.T + damping * eye, err)
            step = np.max(np.abs(dq))
            if step > 0.3:
                dq *= 0.3 / step
            q = q + dq
            # Stay near the limits box; a joint may wrap by 2π later, so allow one turn of slack.
            q = np.clip(q, lo - np.pi, hi + np.pi)
        return None
