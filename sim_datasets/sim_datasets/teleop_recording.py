"""A teleoperated FR5 recording with the probe-clamped IMU: the session behind Table II. Pure core.

The paper validates the Sonologger IMU against FR5 kinematics on one 84 s teleoperated recording
(Sec. III-C, Table II). This module builds its simulated counterpart:

1. **Script** (:class:`Move`): what an operator does on the teach pendant, jogging in the tool
   (probe) frame: axis-wise and combined rotations and translations, each a minimum-jerk profile,
   each followed by a pause. ``DEFAULT_SCRIPT`` lasts 84 s.
2. **Robot**: the Cartesian TCP path from the script is solved by the FR5's Pinocchio IK
   (``fr5_emulator.kinematics``) at ``ik_rate_hz`` and the joints are cubic-spline interpolated
   (the controller's own servo interpolation). The robot reports joints and the *nominal* FK TCP
   pose at ``robot_rate_hz`` (125 Hz: the 8 ms state push), stamped on the host clock.
3. **Truth seen by the IMU**: the real arm differs from its DH model by small encoder zero offsets
   (``joint_offset_sd_deg``); the IMU sits on the probe at an unknown mount rotation ``R_PS``
   (sensor -> probe: a nominal board orientation plus a few degrees of clamp misalignment) and a
   lever arm ``t_PS`` (the shell's CAD value plus a build error). The robot base is level to
   ``base_tilt_deg`` and turned ``base_yaw_deg`` from magnetic north.
4. **IMU** (``sim_phantom.imu_model.simulate``): gyro and specific force at 200 Hz with the
   ``BNO085_CALIBRATED`` error model, plus gyro and accelerometer scale-factor and cross-axis
   errors (1 %). The magnetometer reads the earth field plus the **steel arm's field**: dipoles
   fixed in the wrist and forearm housings, and the wrist drives' rotor magnets, which turn 100
   times faster than their joints (:class:`ArmDipole`, ``FR5_ARM_DIPOLES``); they all move with
   the joints, so the distortion at the probe changes as the arm moves.
5. **Link**: the IMU stamps carry the driver's clock-mapping residual (constant offset plus
   jitter) and a fraction of the frames is lost on the serial link (CRC failures); the robot's
   stamps are host receive times, a state push late. The ``sonologger/imu`` orientation is the
   driver's 6-axis fusion (``sonologger_driver.fusion.Fusion6``) of the frames that arrive.

Frames: world ``W`` = the earth frame NWU (x magnetic north, z up; gravity (0, 0, -9.81), the
earth field ``imu_model.EARTH_FIELD_UT``); base ``B`` = ``fr5_base`` (DH frame 0); probe ``P`` =
the TCP frame (x lateral, y elevational, z beam); sensor ``S``. ``R_ab`` maps b-vectors to a.
Units: s, int ns, m, rad (deg where the name says so), uT.

The CLI writes a rus_bag MCAP bag: ``fr5/joint_states`` and ``fr5/tcp_pose`` (the kinematics
reference), ``sonologger/imu`` (sensor_msgs/Imu) and ``sonologger/mag`` (sensor_msgs/MagneticField,
tesla). The simulator's hidden truth (R_PS, t_PS, offsets, dipoles) is stored in the bag's
metadata under ``sim_truth`` for tests; the analysis (``dataset_tools.imu_validation``) never
needs it.
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import sys
import tempfile
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np
import pinocchio as pin
from scipy.interpolate import CubicSpline
from scipy.spatial.transform import Rotation

from fr5_emulator.kinematics import HOME_DEG, Fr5Kinematics
from sim_phantom.imu_model import EARTH_FIELD_UT, ImuNoise, simulate

NS = 1_000_000_000
TOOL_Z_M = 0.185                       # probe TCP along the flange z axis (fr5_bridge tool_z_mm)

# The BNO085 reports calibrated gyro and accelerometer data (its on-chip ZRO and accelerometer
# calibration run at rest); these are the residual errors after that calibration, at 200 Hz.
# Gyro noise ~0.014 deg/s/sqrt(Hz) over a 100 Hz band; residual gyro offset 0.006 deg/s
# (a heading drift of ~0.3 deg/min); accelerometer noise ~150 ug/sqrt(Hz); residual offset 3 mg.
BNO085_CALIBRATED = ImuNoise(gyro_noise_rad_s=0.0025, gyro_bias_rad_s=1.0e-4,
                             gyro_bias_walk_rad_s_sqrt_s=3.0e-6, accel_noise_m_s2=0.015,
                             accel_bias_m_s2=0.03, mag_noise_ut=0.4)


@dataclass(frozen=True)
class Move:
    """One pendant jog in the tool frame of its start pose, then a pause.

    ``rot_deg``: rotation vector (deg) about the start pose's probe axes; ``trans_mm``: translation
    (mm) along them; both follow one minimum-jerk profile over ``duration_s``; ``hold_s``: the
    pause after it.
    """

    duration_s: float
    rot_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)
    trans_mm: tuple[float, float, float] = (0.0, 0.0, 0.0)
    hold_s: float = 2.0

    def __post_init__(self) -> None:
        if not (self.duration_s > 0.0 and self.hold_s >= 0.0):
            raise ValueError(f'Move: duration_s must be > 0 and hold_s >= 0, got {self}')


# 84 s: a 4 s still, then axis-wise rotations (y, x, z), axis-wise translations, combined moves
# and returns, with 1.5-3 s pauses (the kind of session an operator jogs on the pendant).
DEFAULT_SCRIPT: tuple[Move, ...] = (
    Move(3.0, rot_deg=(0.0, 20.0, 0.0), hold_s=3.0),
    Move(2.5, rot_deg=(15.0, 0.0, 0.0), hold_s=3.0),
    Move(3.0, rot_deg=(0.0, 0.0, 30.0), hold_s=3.0),
    Move(2.5, trans_mm=(40.0, 0.0, 0.0), hold_s=2.0),
    Move(2.0, trans_mm=(0.0, -30.0, 0.0), hold_s=2.0),
    Move(1.5, trans_mm=(0.0, 0.0, 15.0), hold_s=2.0),
    Move(4.0, rot_deg=(-10.0, -35.0, 0.0), hold_s=3.0),
    Move(4.0, rot_deg=(0.0, 0.0, -50.0), trans_mm=(-40.0, 0.0, 0.0), hold_s=3.0),
    Move(4.0, rot_deg=(20.0, 10.0, 15.0), hold_s=3.0),
    Move(3.0, trans_mm=(0.0, 30.0, -15.0), hold_s=2.0),
    Move(4.0, rot_deg=(-25.0, 5.0, 5.0), hold_s=3.0),
    Move(1.5, rot_deg=(0.0, 8.0, 0.0), hold_s=1.0),
    Move(1.5, rot_deg=(0.0, -8.0, 0.0), hold_s=2.0),
    Move(3.0, rot_deg=(0.0, 0.0, 20.0), trans_mm=(20.0, 0.0, 0.0), hold_s=3.0),
    Move(3.0, rot_deg=(5.0, 12.0, 0.0), hold_s=2.5),
)
DEFAULT_LEAD_S = 4.0


def script_duration_s(script: Sequence[Move], lead_s: float = DEFAULT_LEAD_S) -> float:
    """Total length of a script (lead-in still + moves + pauses), s."""
    return lead_s + sum(m.duration_s + m.hold_s for m in script)


def scaled_script(duration_s: float, script: Sequence[Move] = DEFAULT_SCRIPT,
                  lead_s: float = DEFAULT_LEAD_S) -> tuple[tuple[Move, ...], float]:
    """The script (and lead-in) with every duration scaled so it lasts ``duration_s`` (a short
    recording with the same moves, faster)."""
    k = duration_s / script_duration_s(script, lead_s)
    return tuple(replace(m, duration_s=m.duration_s * k, hold_s=m.hold_s * k)
                 for m in script), lead_s * k


@dataclass(frozen=True)
class ArmDipole:
    """A magnetic dipole in FR5 link ``link`` (1..6; Pinocchio joint frame ``link``, i.e. DH
    frame link-1 turned by q_link): position ``position_m`` and moment ``moment_ut_m3``
    (mu0 m / 4 pi, uT m^3; 1 A m^2 = 0.1 uT m^3), both in that link's frame.

    ``spin``: a drive's rotor magnet, which turns ``spin`` times faster than its output link
    about the link's z axis (its joint axis): the moment is turned by Rz(spin * q_link) in the
    link frame (a harmonic drive of ratio 101 on the output: spin = 100). 0: fixed in the link
    (housing steel, an energised holding brake)."""

    link: int
    position_m: tuple[float, float, float]
    moment_ut_m3: tuple[float, float, float]
    spin: float = 0.0

    def __post_init__(self) -> None:
        if self.link not in range(1, 7):
            raise ValueError(f'ArmDipole.link must be 1..6, got {self.link}')


# The steel arm near the probe (moments 0.05-0.2 A m^2 = 0.005-0.02 uT m^3, a few uT at the IMU,
# 0.13-0.25 m away, against the 20 uT horizontal earth field):
# - fixed in the housings: the J6 drive and brake in the wrist-2 housing (link 5), the J5 drive in
#   wrist 1 (link 4), the J4 drive at the forearm's end (link 3), the elbow drive (link 2);
# - the rotor magnets of the three wrist drives, on their joint axes, turning 100 times faster
#   than the joint (harmonic drives, ratio 101): any wrist motion leaves them at a new angle, so
#   the field at the probe depends on the arm's exact configuration, not only on its pose.
FR5_ARM_DIPOLES: tuple[ArmDipole, ...] = (
    ArmDipole(5, (0.0, 0.0, 0.04), (0.012, -0.006, 0.010)),
    ArmDipole(4, (0.0, 0.0, 0.03), (-0.010, 0.015, 0.006)),
    ArmDipole(3, (0.0, 0.0, 0.05), (0.008, 0.010, -0.012)),
    ArmDipole(2, (-0.30, 0.0, 0.0), (0.015, 0.0, 0.010)),
    ArmDipole(6, (0.0, 0.0, 0.05), (0.015, 0.0, 0.003), spin=100.0),
    ArmDipole(5, (0.0, 0.0, 0.0), (0.018, 0.0, 0.004), spin=100.0),
    ArmDipole(4, (0.0, 0.0, 0.0), (0.018, 0.0, 0.004), spin=100.0),
)


def arm_field_ut(kin: Fr5Kinematics, q_rad: np.ndarray, p_b: np.ndarray,
                 dipoles: Sequence[ArmDipole]) -> np.ndarray:
    """(N, 3) field of ``dipoles`` (uT, base frame) at points ``p_b`` (N, 3) for joints
    ``q_rad`` (N, 6) of the real arm. B = (3 (m . u) u - m) / r^3 for each dipole, summed."""
    q_rad = np.atleast_2d(q_rad)
    p_b = np.atleast_2d(p_b)
    out = np.zeros_like(p_b)
    if not dipoles:
        return out
    for k, q in enumerate(q_rad):
        pin.forwardKinematics(kin.model, kin.data, q)
        for d in dipoles:
            m_i = kin.data.oMi[d.link]
            c = m_i.rotation @ np.asarray(d.position_m) + m_i.translation
            m0 = np.asarray(d.moment_ut_m3, float)
            if d.spin:
                a = d.spin * q[d.link - 1]
                ca, sa = math.cos(a), math.sin(a)
                m0 = np.array([ca * m0[0] - sa * m0[1], sa * m0[0] + ca * m0[1], m0[2]])
            m = m_i.rotation @ m0
            r = p_b[k] - c
            dist = float(np.linalg.norm(r))
            u = r / dist
            out[k] += (3.0 * float(u @ m) * u - m) / dist ** 3
    return out


@dataclass(frozen=True)
class RecordingConfig:
    """Everything that fixes one simulated session (with ``seed``, which draws the unknowns)."""

    seed: int = 0
    script: tuple[Move, ...] = DEFAULT_SCRIPT
    lead_s: float = DEFAULT_LEAD_S
    imu_rate_hz: float = 200.0
    robot_rate_hz: float = 125.0
    ik_rate_hz: float = 50.0
    start_deg: tuple[float, ...] = HOME_DEG
    tool_z_m: float = TOOL_Z_M
    # Sensor mount: the board's nominal orientation in the shell (sensor x = probe -y, sensor
    # y = probe x, sensor z = probe z), then a clamp misalignment of this SD per axis.
    mount_nominal_rotvec_deg: tuple[float, float, float] = (0.0, 0.0, 90.0)
    mount_misalign_sd_deg: float = 2.0
    # The IMU's origin in the probe frame (shell CAD: 110 mm up the probe from the TCP, 35 mm
    # towards +y) and the build error of the real one.
    sensor_offset_m: tuple[float, float, float] = (0.0, 0.035, -0.110)
    sensor_offset_sd_m: float = 0.001
    joint_offset_sd_deg: float = 0.05
    base_yaw_deg: float = 35.0
    base_tilt_deg: float = 0.05
    noise: ImuNoise = BNO085_CALIBRATED
    gyro_scale_sd: float = 0.01         # per-axis sensitivity error (1 %)
    gyro_cross_axis_sd: float = 0.01    # cross-axis sensitivity (1 %)
    accel_scale_sd: float = 0.01        # accelerometer sensitivity and cross-axis errors: the
    accel_cross_axis_sd: float = 0.01   # orientation-dependent tilt error at rest
    dipoles: tuple[ArmDipole, ...] = FR5_ARM_DIPOLES
    stamp_offset_ns: int = 3_000_000    # driver clock-mapping residual: IMU stamps 3 ms late
    stamp_jitter_ns: int = 300_000
    robot_latency_ns: int = 12_000_000  # state push: a state is 8-16 ms old on arrival
    robot_jitter_ns: int = 1_000_000
    drop_probability: float = 0.0025    # serial frames lost (CRC), per frame
    fusion_gain: float = 0.5            # sonologger_driver Fusion6 default

    def __post_init__(self) -> None:
        if not self.script:
            raise ValueError('RecordingConfig.script: needs at least one move')
        for name in ('imu_rate_hz', 'robot_rate_hz', 'ik_rate_hz'):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f'RecordingConfig.{name}: must be > 0, got {v!r}')
        if not 0.0 <= self.drop_probability < 0.5:
            raise ValueError('RecordingConfig.drop_probability: must be in [0, 0.5)')
        if len(self.start_deg) != 6:
            raise ValueError('RecordingConfig.start_deg: six joints')

    @property
    def duration_s(self) -> float:
        return script_duration_s(self.script, self.lead_s)


@dataclass(frozen=True)
class RecordingTruth:
    """The unknowns the simulator drew: what the hand-eye alignment should recover."""

    R_PS: np.ndarray                  # (3, 3) sensor -> probe
    t_PS_m: np.ndarray                # (3,) sensor origin in the probe frame (real shell)
    R_WB: np.ndarray                  # (3, 3) base -> world (earth NWU)
    joint_offsets_deg: np.ndarray     # (6,) real joint = reported joint + offset

    def as_dict(self) -> dict:
        return {'R_PS': self.R_PS.tolist(), 't_PS_m': self.t_PS_m.tolist(),
                'R_WB': self.R_WB.tolist(), 'joint_offsets_deg': self.joint_offsets_deg.tolist()}


@dataclass(frozen=True)
class Recording:
    """One session. Robot: ``robot_t_ns`` (M,), ``q_rad`` (M, 6) reported joints, ``tcp_T``
    (M, 4, 4) nominal FK TCP pose in ``fr5_base``. IMU (received frames only): ``imu_t_ns`` (N,)
    host stamps, ``gyro_rad_s``, ``accel_m_s2``, ``mag_ut`` (N, 3) sensor frame, ``quat_wxyz``
    (N, 4) the driver's 6-axis fusion. ``truth``: the simulator's hidden values."""

    robot_t_ns: np.ndarray
    q_rad: np.ndarray
    tcp_T: np.ndarray
    imu_t_ns: np.ndarray
    gyro_rad_s: np.ndarray
    accel_m_s2: np.ndarray
    mag_ut: np.ndarray
    quat_wxyz: np.ndarray
    truth: RecordingTruth
    config: RecordingConfig = field(repr=False)


def min_jerk(tau: np.ndarray) -> np.ndarray:
    """The minimum-jerk profile s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 on [0, 1], clipped."""
    tau = np.clip(tau, 0.0, 1.0)
    return tau ** 3 * (10.0 + tau * (-15.0 + 6.0 * tau))


def tcp_path(script: Sequence[Move], T0: np.ndarray, t_s: np.ndarray,
             lead_s: float = DEFAULT_LEAD_S) -> np.ndarray:
    """(N, 4, 4) TCP poses (base frame, m) of the script at times ``t_s`` (s from the start):
    each move applies s(tau) of its tool-frame rotation and translation to its start pose."""
    t_s = np.asarray(t_s, float)
    out = np.tile(np.asarray(T0, float), (t_s.size, 1, 1))
    start = np.asarray(T0, float).copy()
    t_move = lead_s
    for m in script:
        rv = np.deg2rad(np.asarray(m.rot_deg, float))
        dp = np.asarray(m.trans_mm, float) * 1e-3
        sel = t_s >= t_move
        s = min_jerk((t_s[sel] - t_move) / m.duration_s)
        rel = Rotation.from_rotvec(s[:, None] * rv).as_matrix()
        out[sel, :3, :3] = start[:3, :3] @ rel
        out[sel, :3, 3] = start[:3, 3] + (s[:, None] * dp) @ start[:3, :3].T
        end = start.copy()
        end[:3, :3] = start[:3, :3] @ Rotation.from_rotvec(rv).as_matrix()
        end[:3, 3] = start[:3, 3] + start[:3, :3] @ dp
        start = end
        t_move += m.duration_s + m.hold_s
    return out


def joint_trajectory(kin: Fr5Kinematics, T_path: np.ndarray,
                     q0_deg: Sequence[float]) -> np.ndarray:
    """(N, 6) joints (deg) reaching each TCP pose of ``T_path``, each IK seeded by the last
    solution (a continuous branch). Raises ValueError where the path leaves the workspace."""
    q = np.asarray(q0_deg, float)
    out = np.empty((len(T_path), 6))
    for i, T in enumerate(T_path):
        sol = kin.ik(T, q)
        if sol is None:
            raise ValueError(f'joint_trajectory: no IK solution at path sample {i}')
        out[i] = q = sol
    return out


def _sample_times_ns(duration_s: float, rate_hz: float, phase_ns: int = 0) -> np.ndarray:
    period = round(NS / rate_hz)
    n = int((duration_s * NS - phase_ns) // period) + 1
    return phase_ns + np.arange(n, dtype=np.int64) * period


def build_recording(cfg: RecordingConfig) -> Recording:
    """Simulate one session (deterministic for ``cfg``): robot stream, IMU stream, truth."""
    # Independent streams per component, so changing one model leaves the others' draws alone.
    rng_truth, rng_imu, rng_link = (np.random.default_rng(s) for s in
                                    np.random.SeedSequence(cfg.seed).spawn(3))
    tool = np.eye(4)
    tool[2, 3] = cfg.tool_z_m
    kin = Fr5Kinematics(tool)
    T0 = kin.fk_tcp(cfg.start_deg)
    duration = cfg.duration_s

    # Truth.
    R_PS = (Rotation.from_rotvec(rng_truth.normal(0.0, cfg.mount_misalign_sd_deg, 3),
                                 degrees=True)
            * Rotation.from_rotvec(cfg.mount_nominal_rotvec_deg, degrees=True)).as_matrix()
    t_PS = np.asarray(cfg.sensor_offset_m) + rng_truth.normal(0.0, cfg.sensor_offset_sd_m, 3)
    tilt_axis = rng_truth.normal(size=2)
    tilt_axis = np.append(tilt_axis / np.linalg.norm(tilt_axis), 0.0)
    R_WB = (Rotation.from_rotvec(tilt_axis * math.radians(cfg.base_tilt_deg))
            * Rotation.from_euler('z', cfg.base_yaw_deg, degrees=True)).as_matrix()
    q_off = rng_truth.normal(0.0, cfg.joint_offset_sd_deg, 6)
    gyro_m = np.eye(3) + np.diag(rng_truth.normal(0.0, cfg.gyro_scale_sd, 3))
    cross = rng_truth.normal(0.0, cfg.gyro_cross_axis_sd, (3, 3))
    gyro_m += cross - np.diag(np.diag(cross))
    acc_m = np.eye(3) + np.diag(rng_truth.normal(0.0, cfg.accel_scale_sd, 3))
    cross = rng_truth.normal(0.0, cfg.accel_cross_axis_sd, (3, 3))
    acc_m += cross - np.diag(np.diag(cross))

    # Robot: IK at the knots, spline in joint space.
    t_knot = np.arange(0.0, duration + 1.0 / cfg.ik_rate_hz, 1.0 / cfg.ik_rate_hz)
    q_knot = joint_trajectory(kin, tcp_path(cfg.script, T0, t_knot, cfg.lead_s), cfg.start_deg)
    spline = CubicSpline(t_knot, np.deg2rad(q_knot), axis=0)
    robot_t = _sample_times_ns(duration, cfg.robot_rate_hz)
    q_rob = spline(robot_t / NS)
    tcp_T = np.array([kin.fk_tcp(np.rad2deg(q)) for q in q_rob])

    # What the IMU experiences: the real arm (offset joints) at the IMU's own sample instants.
    imu_true_t = _sample_times_ns(duration, cfg.imu_rate_hz, phase_ns=1_300_000)
    q_real = spline(imu_true_t / NS) + np.deg2rad(q_off)
    T_real = np.array([kin.fk_tcp(np.rad2deg(q)) for q in q_real])
    R_BS = T_real[:, :3, :3] @ R_PS
    p_BS = T_real[:, :3, 3] + T_real[:, :3, :3] @ t_PS
    R_WS = R_WB @ R_BS
    imu = simulate(imu_true_t, R_WS, p_BS @ R_WB.T, cfg.noise, rng_imu, magnetometer=False)
    gyro = imu.gyro_rad_s @ gyro_m.T
    accel = imu.accel_m_s2 @ acc_m.T
    b_w = EARTH_FIELD_UT + arm_field_ut(kin, q_real, p_BS, cfg.dipoles) @ R_WB.T
    mag = np.einsum('nji,nj->ni', R_WS, b_w) + rng_imu.normal(0.0, cfg.noise.mag_noise_ut,
                                                            b_w.shape)

    # Link: dropped frames, stamps on the host clock; the driver's 6-axis fusion on what arrives,
    # each update with the device-clock period since the previous received frame.
    keep = rng_link.random(imu_true_t.size) >= cfg.drop_probability
    keep[0] = True
    stamps = imu_true_t + cfg.stamp_offset_ns + np.round(
        rng_link.normal(0.0, cfg.stamp_jitter_ns, imu_true_t.size)).astype(np.int64)
    from sonologger_driver.fusion import Fusion6
    fusion = Fusion6(rate_hz=cfg.imu_rate_hz, gain=cfg.fusion_gain)
    idx = np.flatnonzero(keep)
    quat = np.empty((idx.size, 4))
    prev = None
    for j, i in enumerate(idx):
        dt = 1.0 / cfg.imu_rate_hz if prev is None else (imu_true_t[i] - imu_true_t[prev]) / NS
        quat[j] = fusion.update(gyro[i], accel[i], dt)
        prev = i
    robot_stamps = robot_t + cfg.robot_latency_ns + np.round(
        rng_link.normal(0.0, cfg.robot_jitter_ns, robot_t.size)).astype(np.int64)
    robot_stamps = np.maximum.accumulate(robot_stamps)
    return Recording(robot_t_ns=robot_stamps, q_rad=q_rob, tcp_T=tcp_T, imu_t_ns=stamps[idx],
                     gyro_rad_s=gyro[idx], accel_m_s2=accel[idx], mag_ut=mag[idx],
                     quat_wxyz=quat, truth=RecordingTruth(R_PS, t_PS, R_WB, q_off), config=cfg)


# --- bag -------------------------------------------------------------------------------------

TOPIC_JOINTS = 'fr5/joint_states'
TOPIC_TCP = 'fr5/tcp_pose'
TOPIC_IMU = 'sonologger/imu'
TOPIC_MAG = 'sonologger/mag'
BASE_FRAME = 'fr5_base'
IMU_FRAME = 'sonologger_imu'


def _stamp(msg_header, t_ns: int) -> None:
    msg_header.stamp.sec = int(t_ns // NS)
    msg_header.stamp.nanosec = int(t_ns % NS)


def write_bag(rec: Recording, path: str | Path) -> Path:
    """Write ``rec`` as a rus_bag bag directory at ``path`` (must not exist); log time = stamp."""
    from geometry_msgs.msg import PoseStamped
    from sensor_msgs.msg import Imu, JointState, MagneticField

    from rus_bag import BagWriter
    from rus_common.qos import sensor

    cfg = rec.config
    meta = {'generator': 'teleop_imu_recording', 'seed': cfg.seed,
            'duration_s': cfg.duration_s, 'sim_truth': rec.truth.as_dict(),
            'tool_z_m': cfg.tool_z_m, 'sensor_offset_cad_m': list(cfg.sensor_offset_m),
            'config': json.loads(json.dumps(asdict(cfg), default=str))}
    events: list[tuple[int, int, int]] = [(int(t), 0, i) for i, t in enumerate(rec.robot_t_ns)]
    events += [(int(t), 1, i) for i, t in enumerate(rec.imu_t_ns)]
    events.sort()
    js, pose, imu, mag = JointState(), PoseStamped(), Imu(), MagneticField()
    js.name = [f'j{i}' for i in range(1, 7)]
    js.header.frame_id = BASE_FRAME
    pose.header.frame_id = BASE_FRAME
    imu.header.frame_id = mag.header.frame_id = IMU_FRAME
    imu.orientation_covariance[0] = 0.0
    with BagWriter(path, metadata=meta) as bag:
        for name, mtype in ((TOPIC_JOINTS, 'sensor_msgs/msg/JointState'),
                            (TOPIC_TCP, 'geometry_msgs/msg/PoseStamped'),
                            (TOPIC_IMU, 'sensor_msgs/msg/Imu'),
                            (TOPIC_MAG, 'sensor_msgs/msg/MagneticField')):
            bag.add_topic(name, mtype, offered_qos=[sensor()])
        for t, kind, i in events:
            if kind == 0:
                _stamp(js.header, t)
                js.position = [float(v) for v in rec.q_rad[i]]
                bag.write(TOPIC_JOINTS, js, t)
                _stamp(pose.header, t)
                T = rec.tcp_T[i]
                x, y, z, w = Rotation.from_matrix(T[:3, :3]).as_quat()
                pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = (
                    float(v) for v in T[:3, 3])
                o = pose.pose.orientation
                o.x, o.y, o.z, o.w = float(x), float(y), float(z), float(w)
                bag.write(TOPIC_TCP, pose, t)
            else:
                _stamp(imu.header, t)
                qw, qx, qy, qz = rec.quat_wxyz[i]
                o = imu.orientation
                o.w, o.x, o.y, o.z = float(qw), float(qx), float(qy), float(qz)
                g, a = rec.gyro_rad_s[i], rec.accel_m_s2[i]
                av, la = imu.angular_velocity, imu.linear_acceleration
                av.x, av.y, av.z = float(g[0]), float(g[1]), float(g[2])
                la.x, la.y, la.z = float(a[0]), float(a[1]), float(a[2])
                bag.write(TOPIC_IMU, imu, t)
                _stamp(mag.header, t)
                b = rec.mag_ut[i] * 1e-6
                f = mag.magnetic_field
                f.x, f.y, f.z = float(b[0]), float(b[1]), float(b[2])
                bag.write(TOPIC_MAG, mag, t)
    return Path(path)


def main(argv: Sequence[str] | None = None) -> int:
    """``teleop_imu_recording --out DIR [--seed S] [--duration-s D] [--no-distortion]``."""
    ap = argparse.ArgumentParser(prog='teleop_imu_recording', description=__doc__.split('\n')[0])
    ap.add_argument('--out', required=True, type=Path, help='bag directory to create')
    ap.add_argument('--seed', type=int, default=0)
    ap.add_argument('--duration-s', type=float, default=None,
                    help='scale the default 84 s script to this length')
    ap.add_argument('--no-distortion', action='store_true',
                    help='no steel-arm field (the magnetometer sees the earth field only)')
    args = ap.parse_args(argv)
    cfg = config_for(args.seed, args.duration_s, distortion=not args.no_distortion)
    rec = build_recording(cfg)
    try:
        write_bag(rec, args.out)
    except Exception as exc:  # BagError: the directory exists, cannot write
        print(f'teleop_imu_recording: {exc}', file=sys.stderr)
        return 1
    print(f'{args.out}: {rec.robot_t_ns.size} robot states, {rec.imu_t_ns.size} IMU frames, '
          f'{cfg.duration_s:.1f} s')
    return 0


def table2_main(argv: Sequence[str] | None = None) -> int:
    """``imu_validation_sim [--out results/] [--seed S] [--duration-s D] [--no-distortion]
    [--keep-recording BAG]``: simulate the recording and run dataset_tools' Table II on it."""
    from dataset_tools.imu_validation import report

    ap = argparse.ArgumentParser(prog='imu_validation_sim',
                                 description='Table II on a simulated teleoperated recording')
    ap.add_argument('--out', type=Path, default=Path('results'))
    ap.add_argument('--seed', type=int, default=0, help='seed of the simulated recording')
    ap.add_argument('--duration-s', type=float, default=None,
                    help='simulated recording length (default: the 84 s script)')
    ap.add_argument('--no-distortion', action='store_true',
                    help="simulate without the steel arm's magnetic field (the control case)")
    ap.add_argument('--keep-recording', type=Path, default=None,
                    help='where to keep the simulated bag (replaced); default: a temporary one')
    args = ap.parse_args(argv)
    command = 'imu_validation_sim' + ('' if args.seed == 0 else f' --seed {args.seed}') + (
        '' if args.duration_s is None else f' --duration-s {args.duration_s:g}') + (
        ' --no-distortion' if args.no_distortion else '')
    with tempfile.TemporaryDirectory(prefix='imu_validation_') as tmp:
        bag = args.keep_recording or Path(tmp) / 'recording'
        if bag.exists():
            shutil.rmtree(bag)
        write_bag(build_recording(config_for(args.seed, args.duration_s,
                                             distortion=not args.no_distortion)), bag)
        return report(bag, args.out, command)


def config_for(seed: int = 0, duration_s: float | None = None, *,
               distortion: bool = True) -> RecordingConfig:
    """The default session, optionally time-scaled to ``duration_s`` and without the arm field."""
    kw: dict = {'seed': seed}
    if duration_s is not None:
        kw['script'], kw['lead_s'] = scaled_script(duration_s)
    if not distortion:
        kw['dipoles'] = ()
    return RecordingConfig(**kw)


if __name__ == '__main__':
    sys.exit(main())
