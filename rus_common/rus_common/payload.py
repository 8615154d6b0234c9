"""Gravity compensation of the probe's F/T wrench, as a pure core: identification and compensation.

Used by whichever node publishes ``ft/wrench``: fr5_bridge (the controller's F/T) or ft_driver
(the sensor on its own link), so both paths remove the same weight the same way.

The bridge tares the F/T sensor once, in the working pose. When the probe is tilted afterwards,
its weight moves between the sensor's axes (about 1 N in ``|F|`` at 20 deg for the 0.3 kg
simulated probe), which the admittance loop and the supervisor would read as contact. This
module removes that share, given the payload's mass and centre of mass.

Frames and signs (``docs/architecture.md`` §2; checked against the simulator by
``sim_phantom/test/test_payload_compensation.py``):

- The wrench is ``ft_sensor_data`` with FT_SetRCS 0: forces [N] along the axes of the tool
  (= probe) frame, torques [N m] about the TCP. ``R`` is the tool orientation in the robot base
  frame, from the controller's pose (rx, ry, rz [deg], R = Rz(rz) Ry(ry) Rx(rx)): its columns
  are the tool axes in base coordinates. The base z axis points up (an upright arm), so gravity
  is ``(0, 0, -g)`` in the base frame.
- The reading is the force the probe applies to its surroundings (pressing reads +z). The
  sensor holds the probe up, so at rest it reads the opposite of the probe's weight
  ``w = R^T (0, 0, -m g)``: the payload's share of the reading is ``f_g = -w = m g R^T e_z``
  (``e_z`` the base's up axis; -m g on the tool z when the probe points straight down) and
  ``t_g = c x f_g``, ``c`` the centre of mass relative to the TCP in tool axes [m].
  An identification whose readings follow the other sign finds a negative mass and refuses it.

Identification (:func:`identify_payload`): from N >= 3 static poses in the air, two linear least
squares, as arm vendors' load identification does. Force: ``f_i = m g R_i^T e_z + b_f``
(unknowns m and the sensor's bias b_f). Torque: ``t_i = p x (g R_i^T e_z) + b_t`` with
``p = m c`` (unknowns p and b_t), so ``c = p / m``. The bias absorbs whatever zero the sensor
had. The poses must tilt the probe about two different axes (:class:`PayloadError` otherwise).

Compensation (:class:`GravityCompensator`): the sensor was zeroed at the tare orientation
``R_tare``, so the tared reading holds ``f_g(R_now) - f_g(R_tare)`` of gravity, which is
subtracted: ``compensated = tared - (gravity(R_now) - gravity(R_tare))``, for forces and torques.
At the tare pose it is the identity.

No ROS. The per-frame compensation is plain Python (no array overhead at 125 Hz); the fit uses
numpy.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from rus_common.schema import param, validate

STANDARD_GRAVITY_M_S2 = 9.80665

Vec3 = tuple[float, float, float]
Wrench = tuple[float, float, float, float, float, float]   # Fx, Fy, Fz [N], Tx, Ty, Tz [N m]
Rotation = tuple[Vec3, Vec3, Vec3]                          # rows of a 3x3 rotation matrix

# Identification defaults (arguments of identify_payload).
MIN_TILT_DEG = 5.0             # rms spread of the gravity direction, along its 2nd principal axis
MAX_FORCE_RMS_N = 0.2          # rms force residual of the fit, per component
MAX_TORQUE_RMS_NM = 0.02       # rms torque residual of the fit, per component
MIN_MASS_KG = 0.01             # lighter than this: no payload to identify


class PayloadError(ValueError):
    """The payload cannot be identified from these samples (too few, too little tilt, a bad
    fit, a non-positive mass), or a payload value is invalid."""


# ====================================================================== rotations
def rotation_from_rpy_deg(rx_deg: float, ry_deg: float, rz_deg: float) -> Rotation:
    """R = Rz(rz) Ry(ry) Rx(rx) [angles in deg, fixed axes X, then Y, then Z]: the controller's
    pose convention. The columns are the tool axes in base coordinates."""
    a, b, c = math.radians(rx_deg), math.radians(ry_deg), math.radians(rz_deg)
    ca, sa, cb, sb, cc, sc = math.cos(a), math.sin(a), math.cos(b), math.sin(b), \
        math.cos(c), math.sin(c)
    return ((cc * cb, cc * sb * sa - sc * ca, cc * sb * ca + sc * sa),
            (sc * cb, sc * sb * sa + cc * ca, sc * sb * ca - cc * sa),
            (-sb, cb * sa, cb * ca))


def rotation_from_quaternion(x: float, y: float, z: float, w: float) -> Rotation:
    """The rotation of a unit quaternion (a ``geometry_msgs/Pose`` orientation, normalised
    here), as rows; :class:`PayloadError` for a zero or non-finite one."""
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if not (math.isfinite(n) and n > 1e-9):
        raise PayloadError('quaternion: must be finite and non-zero')
    x, y, z, w = x / n, y / n, z / n, w / n
    return ((1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)),
            (2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)),
            (2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)))


def tool_rotation(pose_mm_deg: Sequence[float]) -> Rotation:
    """The tool orientation of a controller pose (x, y, z [mm], rx, ry, rz [deg])."""
    return rotation_from_rpy_deg(pose_mm_deg[3], pose_mm_deg[4], pose_mm_deg[5])


def up_in_tool(rotation: Rotation) -> Vec3:
    """The base frame's up axis (+z) in tool coordinates: ``R^T e_z``, the bottom row of R."""
    r = rotation[2]
    return (r[0], r[1], r[2])


def _cross(a: Sequence[float], b: Sequence[float]) -> Vec3:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


# ====================================================================== the payload
@dataclass(frozen=True)
class Payload:
    """What the F/T sensor carries: its mass [kg] and centre of mass ``com_m`` [m], relative to
    the TCP, in tool (probe) axes. Mass 0 means no compensation."""

    mass_kg: float
    com_m: Vec3 = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        values = (self.mass_kg, *self.com_m)
        if len(self.com_m) != 3 or not all(math.isfinite(v) for v in values):
            raise PayloadError(f'payload must be finite with a 3-vector centre of mass, got '
                               f'{self.mass_kg!r} kg at {self.com_m!r} m')
        if self.mass_kg < 0.0:
            raise PayloadError(f'payload mass must be >= 0 kg, got {self.mass_kg} kg')

    @classmethod
    def from_params(cls, mass_kg: float, cog_mm: Sequence[float]) -> Payload:
        """From the bridge's parameters (``payload_mass_kg``, ``payload_cog_{x,y,z}_mm``)."""
        x, y, z = cog_mm
        return cls(float(mass_kg), (x * 1e-3, y * 1e-3, z * 1e-3))

    @property
    def cog_mm(self) -> Vec3:
        x, y, z = self.com_m
        return (x * 1e3, y * 1e3, z * 1e3)

    @property
    def active(self) -> bool:
        return self.mass_kg > 0.0

    def gravity_wrench(self, rotation: Rotation,
                       gravity_m_s2: float = STANDARD_GRAVITY_M_S2) -> Wrench:
        """The payload's weight as the sensor reads it at tool orientation ``rotation``: force
        ``m g R^T e_z`` [N] in tool axes and torque ``c x f`` [N m] about the TCP (see the
        module docstring for the sign)."""
        k = self.mass_kg * gravity_m_s2
        u = up_in_tool(rotation)
        f = (k * u[0], k * u[1], k * u[2])
        t = _cross(self.com_m, f)
        return (f[0], f[1], f[2], t[0], t[1], t[2])


# ====================================================================== compensation
MAX_PAYLOAD_KG = 5.0           # the FR5's rated payload


@dataclass(frozen=True)
class PayloadParams:
    """The payload parameters of a node that publishes ``ft/wrench`` (fr5_bridge, ft_driver):
    its parameter schema inherits these."""

    payload_mass_kg: float = param(0.0, 'Mass the F/T sensor carries (the probe below the '
                                   'sensor), for the gravity compensation of ft/wrench; 0 = '
                                   'off. Identify it with fr5_payload_identify', unit='kg',
                                   minimum=0.0, maximum=MAX_PAYLOAD_KG, read_only=True)
    payload_cog_x_mm: float = param(0.0, 'Centre of mass of the payload relative to the probe '
                                    'TCP, probe frame: x', unit='mm', minimum=-500.0,
                                    maximum=500.0, read_only=True)
    payload_cog_y_mm: float = param(0.0, 'Centre of mass of the payload relative to the probe '
                                    'TCP, probe frame: y', unit='mm', minimum=-500.0,
                                    maximum=500.0, read_only=True)
    payload_cog_z_mm: float = param(0.0, 'Centre of mass of the payload relative to the probe '
                                    'TCP, probe frame: z (negative: above the face, towards '
                                    'the flange)', unit='mm', minimum=-500.0, maximum=500.0,
                                    read_only=True)

    def __post_init__(self) -> None:
        validate(self)

    @property
    def payload(self) -> Payload:
        """The gravity compensation's payload (mass 0: off)."""
        return Payload.from_params(self.payload_mass_kg, (
            self.payload_cog_x_mm, self.payload_cog_y_mm, self.payload_cog_z_mm))


class GravityCompensator:
    """Removes the payload's weight from a tared wrench.

    :meth:`set_tare` takes the tool orientation at which the sensor was zeroed; until then the
    compensator is not :attr:`ready` and :meth:`compensate` refuses (the zero's pose is unknown).
    """

    def __init__(self, payload: Payload, gravity_m_s2: float = STANDARD_GRAVITY_M_S2) -> None:
        if not (math.isfinite(gravity_m_s2) and gravity_m_s2 > 0.0):
            raise PayloadError(f'gravity must be > 0 m/s^2, got {gravity_m_s2}')
        self.payload = payload
        self.gravity_m_s2 = float(gravity_m_s2)
        self._tare_rotation: Rotation | None = None
        self._tare_wrench: Wrench | None = None

    @property
    def ready(self) -> bool:
        return self._tare_rotation is not None

    @property
    def tare_rotation(self) -> Rotation | None:
        return self._tare_rotation

    def set_tare(self, rotation: Rotation) -> None:
        """The sensor was zeroed (FT_SetZero) with the tool at ``rotation``."""
        self._tare_rotation = rotation
        self._tare_wrench = self.payload.gravity_wrench(rotation, self.gravity_m_s2)

    def clear_tare(self) -> None:
        self._tare_rotation = self._tare_wrench = None

    def correction(self, rotation: Rotation) -> Wrench:
        """What gravity adds to the tared reading at ``rotation``:
        ``gravity(R_now) - gravity(R_tare)`` [N, N m], tool frame, torques about the TCP."""
        if self._tare_wrench is None:
            raise PayloadError('no tare orientation: the sensor zero was not taken by a tare '
                               'whose pose is known')
        now = self.payload.gravity_wrench(rotation, self.gravity_m_s2)
        return tuple(n - t for n, t in zip(now, self._tare_wrench, strict=True))  # type: ignore

    def compensate(self, wrench: Sequence[float], rotation: Rotation) -> Wrench:
        """The tared ``wrench`` (Fx, Fy, Fz [N], Tx, Ty, Tz [N m], tool frame, about the TCP)
        measured at tool orientation ``rotation``, without the payload's weight."""
        corr = self.correction(rotation)
        return tuple(w - c for w, c in zip(wrench, corr, strict=True))  # type: ignore

    def compensate_force(self, wrench: Sequence[float], rotation: Rotation) -> Wrench:
        """:meth:`compensate` for the force only, torques as read: for a sensor whose torques
        are about its own origin, not the TCP (ft_driver)."""
        c = self.correction(rotation)
        return (wrench[0] - c[0], wrench[1] - c[1], wrench[2] - c[2], *wrench[3:6])  # type: ignore


# ====================================================================== identification
class StaticSample(NamedTuple):
    """One static pose in the air: the tool orientation and the mean wrench read there
    (Fx, Fy, Fz [N], Tx, Ty, Tz [N m], tool frame, torques about the TCP)."""

    rotation: Rotation
    wrench: Sequence[float]

    @classmethod
    def from_pose(cls, tcp_pose_mm_deg: Sequence[float], wrench: Sequence[float]
                  ) -> StaticSample:
        """From the controller's TCP pose (x, y, z [mm], rx, ry, rz [deg]) and F/T reading."""
        return cls(tool_rotation(tcp_pose_mm_deg), tuple(float(v) for v in wrench))


@dataclass(frozen=True)
class PayloadFit:
    """An identification: the payload and how well the model explains the samples."""

    payload: Payload
    force_bias_n: Vec3                 # the sensor's force offset the fit found (tool frame)
    torque_bias_nm: Vec3
    force_residuals_n: tuple[Vec3, ...]     # per sample: measured - model
    torque_residuals_nm: tuple[Vec3, ...]
    force_rms_n: float                 # rms over every component of every sample
    torque_rms_nm: float
    tilt_spread_deg: tuple[float, float]    # rms spread of the gravity direction, two axes
    gravity_m_s2: float

    @property
    def samples(self) -> int:
        return len(self.force_residuals_n)


def _skew(u: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])


def tilt_spread_deg(rotations: Sequence[Rotation]) -> tuple[float, float]:
    """How far the samples tilt the gravity direction: the rms spread [deg] of the up axis in
    tool coordinates about its mean, along its first and second principal axes. The mass needs
    the first > 0, the centre of mass (all three coordinates) the second > 0."""
    u = np.array([up_in_tool(r) for r in rotations], dtype=float)
    if len(u) < 2:
        return (0.0, 0.0)
    s = np.linalg.svd(u - u.mean(axis=0), compute_uv=False) / math.sqrt(len(u))
    s = np.concatenate([s, [0.0, 0.0]])
    spread = [math.degrees(math.asin(min(1.0, float(v)))) for v in s[:2]]
    return (spread[0], spread[1])


def identify_payload(samples: Sequence[StaticSample], *,
                     gravity_m_s2: float = STANDARD_GRAVITY_M_S2,
                     min_tilt_deg: float = MIN_TILT_DEG,
                     max_force_rms_n: float = MAX_FORCE_RMS_N,
                     max_torque_rms_nm: float = MAX_TORQUE_RMS_NM,
                     min_mass_kg: float = MIN_MASS_KG) -> PayloadFit:
    """Mass and centre of mass of the payload from static poses in the air (module docstring).

    Raises :class:`PayloadError` when there are fewer than 3 samples, when they tilt the probe
    by less than ``min_tilt_deg`` about either of two axes (:func:`tilt_spread_deg`), when the
    mass comes out below ``min_mass_kg`` (negative: the readings have the opposite sign), or
    when the rms residual exceeds ``max_force_rms_n`` [N] or ``max_torque_rms_nm`` [N m].
    """
    n = len(samples)
    if n < 3:
        raise PayloadError(f'{n} poses: at least 3 are needed (better 5 or more)')
    wrenches = np.array([tuple(s.wrench) for s in samples], dtype=float)
    if wrenches.shape != (n, 6) or not np.all(np.isfinite(wrenches)):
        raise PayloadError('every sample needs a finite 6-component wrench')
    spread = tilt_spread_deg([s.rotation for s in samples])
    if spread[0] < min_tilt_deg:
        raise PayloadError(f'the poses tilt the probe by {spread[0]:.2f} deg (rms): the weight '
                           'cannot be told from the sensor bias; tilt by at least '
                           f'{min_tilt_deg:g} deg')
    if spread[1] < min_tilt_deg:
        raise PayloadError(f'the poses tilt the probe about one axis only (second axis '
                           f'{spread[1]:.2f} deg rms): the centre of mass is not observable; '
                           f'tilt about a second axis by at least {min_tilt_deg:g} deg')
    g_dirs = np.array([up_in_tool(s.rotation) for s in samples], dtype=float) * gravity_m_s2
    eye = np.eye(3)

    # Force: f_i = m (g R_i^T e_z) + b_f.
    a_f = np.vstack([np.hstack([g.reshape(3, 1), eye]) for g in g_dirs])
    x_f, *_ = np.linalg.lstsq(a_f, wrenches[:, :3].reshape(-1), rcond=None)
    mass, b_f = float(x_f[0]), x_f[1:]
    if not mass >= min_mass_kg:
        hint = (' (negative: the readings follow the opposite sign convention, or the F/T data '
                'is not in the tool frame)') if mass < 0.0 else ''
        raise PayloadError(f'identified mass {mass:.4f} kg is below {min_mass_kg:g} kg{hint}')
    # Torque: t_i = p x (g R_i^T e_z) + b_t = -[g_i]x p + b_t, p = m c.
    a_t = np.vstack([np.hstack([-_skew(g), eye]) for g in g_dirs])
    x_t, *_ = np.linalg.lstsq(a_t, wrenches[:, 3:].reshape(-1), rcond=None)
    com = x_t[:3] / mass
    b_t = x_t[3:]

    res_f = (wrenches[:, :3].reshape(-1) - a_f @ x_f).reshape(n, 3)
    res_t = (wrenches[:, 3:].reshape(-1) - a_t @ x_t).reshape(n, 3)
    rms_f = float(np.sqrt(np.mean(res_f ** 2)))
    rms_t = float(np.sqrt(np.mean(res_t ** 2)))
    if rms_f > max_force_rms_n:
        raise PayloadError(f'force residual {rms_f:.3f} N rms exceeds {max_force_rms_n:g} N: '
                           'the readings do not follow a rigid payload (contact, motion, a '
                           'loose probe?)')
    if rms_t > max_torque_rms_nm:
        raise PayloadError(f'torque residual {rms_t:.4f} N m rms exceeds '
                           f'{max_torque_rms_nm:g} N m')

    def vec(v: np.ndarray) -> Vec3:
        return (float(v[0]), float(v[1]), float(v[2]))

    return PayloadFit(
        payload=Payload(mass, vec(com)), force_bias_n=vec(b_f), torque_bias_nm=vec(b_t),
        force_residuals_n=tuple(vec(r) for r in res_f),
        torque_residuals_nm=tuple(vec(r) for r in res_t),
        force_rms_n=rms_f, torque_rms_nm=rms_t, tilt_spread_deg=spread,
        gravity_m_s2=float(gravity_m_s2))
