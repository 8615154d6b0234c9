"""IMU validation against FR5 kinematics (paper Sec. III-C, Table II). Pure core + thin CLI.

Input: one teleoperated session bag with the robot's ``fr5/tcp_pose`` (the controller's FK of
its joints: the reference) and the probe IMU's ``sonologger/imu`` (raw gyro and accelerometer and
the driver's 6-axis orientation) and ``sonologger/mag``. The same code scores a simulated session
(``sim_datasets.teleop_recording``) and a real one.

Steps and definitions:

1. **Pairing**: every IMU frame whose stamp lies inside the robot stream, with robot states on
   both sides no more than ``max_gap_s`` apart, is paired with the robot TCP pose interpolated to
   its stamp (slerp / linear).
2. **Static poses**: robot stills (TCP rate below ``still_rate_deg_s`` and speed below
   ``still_speed_m_s`` for at least ``min_still_s``); ``n_static`` (7) of them are chosen for the
   widest spread of orientations (greedy farthest point, first still first). At each, the robot
   TCP orientation A_i = R_BT and the IMU orientation B_i = R_ES are the chordal means over the
   still's last ``settle_fraction`` (the filter has settled).
3. **Hand-eye alignment**: A_i X = Z B_i with X = R_PS (sensor -> probe) and Z = R_BE (IMU earth ->
   robot base). X from the relative rotations between the static poses (A_ij X = X B_ij, Park &
   Martin: Kabsch on the log vectors), Z as the chordal mean of A_i X B_i^T, then both refined by
   least squares on the geodesic residuals. The residual RMS is the alignment's quality (paper
   0.81 deg). X is estimated once, from the six-axis estimate (the once-per-mount calibration);
   each estimator gets its own Z from the same seven poses (its own earth frame and heading).
4. **Orientation error** per paired sample: the geodesic angle of (R_BT X)^T Z R_ES: RMS and
   95th percentile. **Drift**: the norm of the least-squares slope (deg/min) of the error's
   rotation vector (base frame) against time.
5. **Nine-axis**: the on-chip rotation vector is modelled as magnetometer-aided fusion, imufusion's
   ``Ahrs.update`` (gyro, accelerometer, magnetometer; magnetic rejection off, as the on-chip
   vector trusts its magnetometer), run here on the recorded raw data.
6. **Translation integration**: from the end of every still that leaves ``horizon_s`` of
   recording, the accelerometer is rotated into the six-axis earth frame, the mean over the
   still's last ``ref_s`` (gravity plus the static bias and tilt error: the "zero at rest" any
   integrator applies) is subtracted, and the rest is integrated twice from zero velocity. The
   error is |Z p_E(tau) - (s_B(tau) - s_B(0))| with s_B the IMU's point on the probe from the
   robot (TCP pose and the shell's CAD lever arm). Reported: the median over windows at tau =
   1..5 s (Table II: at 5 s).

CLI: ``imu_validation [--recording BAG] [--out results/] [--seed S] [--duration-s D]`` writes
``table2_imu_validation.{md,csv,png}``; without ``--recording`` it first simulates the session
(``teleop_imu_recording``) into a temporary bag (``--keep-recording DIR`` keeps it).
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation, Slerp

NS = 1_000_000_000
STANDARD_GRAVITY_M_S2 = 9.80665

PAPER = {
    'duration_s': 84.0, 'paired_samples': 16757, 'static_poses': 7, 'hand_eye_rms_deg': 0.81,
    'six_rms_deg': 2.52, 'six_p95_deg': 3.61, 'six_drift_deg_min': 0.23,
    'nine_rms_deg': 12.55, 'nine_p95_deg': 18.91, 'nine_drift_deg_min': 8.29,
    'translation_5s_mm': 6.3,
}
TOPIC_TCP = '/fr5/tcp_pose'
TOPIC_IMU = '/sonologger/imu'
TOPIC_MAG = '/sonologger/mag'
# The IMU's origin in the probe frame from the shell's CAD (sim_datasets.teleop_recording uses the
# same nominal value; its simulated shell adds a build error).
SENSOR_OFFSET_CAD_M = (0.0, 0.035, -0.110)


# --- rotations -------------------------------------------------------------------------------

def quat_wxyz_to_matrix(q_wxyz: np.ndarray) -> np.ndarray:
    """(N, 4) (w, x, y, z) quaternions to (N, 3, 3) rotation matrices."""
    q = np.atleast_2d(np.asarray(q_wxyz, float))
    return Rotation.from_quat(q[:, [1, 2, 3, 0]]).as_matrix()


def geodesic_deg(Ra: np.ndarray, Rb: np.ndarray) -> np.ndarray:
    """Geodesic angle (deg) between rotations: |log(Ra^T Rb)|, elementwise over (..., 3, 3)."""
    rel = np.swapaxes(np.asarray(Ra, float), -1, -2) @ np.asarray(Rb, float)
    c = (np.trace(rel, axis1=-2, axis2=-1) - 1.0) / 2.0
    v = np.stack([rel[..., 2, 1] - rel[..., 1, 2], rel[..., 0, 2] - rel[..., 2, 0],
                  rel[..., 1, 0] - rel[..., 0, 1]], axis=-1) / 2.0
    return np.degrees(np.arctan2(np.linalg.norm(v, axis=-1), c))   # exact near 0 and 180


def project_so3(M: np.ndarray) -> np.ndarray:
    """The rotation nearest to ``M`` (Frobenius): U diag(1, 1, det) V^T."""
    U, _, Vt = np.linalg.svd(np.asarray(M, float))
    d = np.sign(np.linalg.det(U @ Vt))
    return U @ np.diag([1.0, 1.0, d]) @ Vt


def chordal_mean(R: np.ndarray) -> np.ndarray:
    """Chordal L2 mean of (K, 3, 3) rotations."""
    return project_so3(np.sum(np.asarray(R, float), axis=0))


# --- session ---------------------------------------------------------------------------------

@dataclass(frozen=True)
class Session:
    """A session's streams. Robot: ``robot_t_ns`` (M,), ``tcp_R`` (M, 3, 3), ``tcp_p`` (M, 3) m in
    the robot base. IMU: ``imu_t_ns`` (N,), ``gyro_rad_s``, ``accel_m_s2`` (N, 3), ``mag_ut`` (N, 3)
    or None, ``quat_wxyz`` (N, 4) the recorded 6-axis orientation (sensor -> earth).
    ``metadata``: the bag's key/values (a simulated bag's ``sim_truth`` among them)."""

    robot_t_ns: np.ndarray
    tcp_R: np.ndarray
    tcp_p: np.ndarray
    imu_t_ns: np.ndarray
    gyro_rad_s: np.ndarray
    accel_m_s2: np.ndarray
    mag_ut: np.ndarray | None
    quat_wxyz: np.ndarray
    metadata: dict = field(default_factory=dict)


def _stamp_ns(header) -> int:
    return int(header.stamp.sec) * NS + int(header.stamp.nanosec)


def load_session(path: str | Path) -> Session:
    """Read a bag (rus_bag) into a :class:`Session`; times are the header stamps."""
    from rus_bag import BagReader

    robot_t, tcp_R, tcp_p = [], [], []
    imu_t, gyro, acc, quat = [], [], [], []
    mag_t, mag = [], []
    with BagReader(path) as reader:
        meta = {}
        for k, v in reader.metadata.items():
            try:
                meta[k] = json.loads(v)
            except (TypeError, ValueError):
                meta[k] = v
        for m in reader.messages([TOPIC_TCP, TOPIC_IMU, TOPIC_MAG]):
            msg = m.message()
            if m.topic == TOPIC_TCP:
                robot_t.append(_stamp_ns(msg.header))
                o, p = msg.pose.orientation, msg.pose.position
                tcp_R.append((o.x, o.y, o.z, o.w))
                tcp_p.append((p.x, p.y, p.z))
            elif m.topic == TOPIC_IMU:
                imu_t.append(_stamp_ns(msg.header))
                o, w, a = msg.orientation, msg.angular_velocity, msg.linear_acceleration
                quat.append((o.w, o.x, o.y, o.z))
                gyro.append((w.x, w.y, w.z))
                acc.append((a.x, a.y, a.z))
            else:
                mag_t.append(_stamp_ns(msg.header))
                f = msg.magnetic_field
                mag.append((f.x * 1e6, f.y * 1e6, f.z * 1e6))
    if len(robot_t) < 2 or len(imu_t) < 2:
        raise ValueError(f'{path}: needs {TOPIC_TCP} and {TOPIC_IMU} messages')
    imu_t_a = np.asarray(imu_t, np.int64)
    mag_a = None
    if mag:
        by_t = dict(zip(mag_t, mag, strict=True))
        if all(t in by_t for t in imu_t):
            mag_a = np.asarray([by_t[t] for t in imu_t], float)
    return Session(robot_t_ns=np.asarray(robot_t, np.int64),
                   tcp_R=Rotation.from_quat(np.asarray(tcp_R)).as_matrix(),
                   tcp_p=np.asarray(tcp_p, float), imu_t_ns=imu_t_a,
                   gyro_rad_s=np.asarray(gyro, float), accel_m_s2=np.asarray(acc, float),
                   mag_ut=mag_a, quat_wxyz=np.asarray(quat, float), metadata=meta)


def robot_at(robot_t_ns: np.ndarray, R: np.ndarray, p: np.ndarray, t_ns: np.ndarray,
             max_gap_s: float = 0.05) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Robot pose at the times ``t_ns``: (R (N, 3, 3), p (N, 3), paired (N,) bool). A time is
    paired when it lies inside the robot stream and its two neighbours are <= ``max_gap_s``
    apart; unpaired rows hold the nearest robot pose."""
    rt = np.asarray(robot_t_ns, np.int64)
    t = np.asarray(t_ns, np.int64)
    inside = (t >= rt[0]) & (t <= rt[-1])
    j = np.clip(np.searchsorted(rt, t, side='right'), 1, rt.size - 1)
    gap_ok = (rt[j] - rt[j - 1]) <= max_gap_s * NS
    tc = np.clip(t, rt[0], rt[-1])
    base = rt[0]
    slerp = Slerp((rt - base) / NS, Rotation.from_matrix(R))
    R_out = slerp((tc - base) / NS).as_matrix()
    p_out = np.column_stack([np.interp((tc - base) / NS, (rt - base) / NS, p[:, k])
                             for k in range(3)])
    return R_out, p_out, inside & gap_ok


def still_intervals(t_ns: np.ndarray, R: np.ndarray, p: np.ndarray, *,
                    still_rate_deg_s: float = 0.05, still_speed_m_s: float = 2e-4,
                    min_still_s: float = 0.5) -> list[tuple[int, int]]:
    """(start_ns, end_ns) of the intervals where the pose stream (``t_ns``, ``R``, ``p``) is still
    for at least ``min_still_s``."""
    t = np.asarray(t_ns, np.int64)
    dt = np.diff(t) / NS
    rate = geodesic_deg(R[:-1], R[1:]) / dt
    speed = np.linalg.norm(np.diff(p, axis=0), axis=1) / dt
    still = (rate < still_rate_deg_s) & (speed < still_speed_m_s)
    out = []
    k = 0
    while k < still.size:
        if not still[k]:
            k += 1
            continue
        e = k
        while e + 1 < still.size and still[e + 1]:
            e += 1
        if (t[e + 1] - t[k]) >= min_still_s * NS:
            out.append((int(t[k]), int(t[e + 1])))
        k = e + 1
    return out


def select_static_poses(R_still: np.ndarray, n: int = 7) -> list[int]:
    """Indices (sorted) of ``n`` rotations among ``R_still`` (K, 3, 3) chosen by greedy farthest
    point on the geodesic distance, starting from the first (deterministic)."""
    k = len(R_still)
    if k < n:
        raise ValueError(f'select_static_poses: {k} stills, need {n}')
    chosen = [0]
    dmin = geodesic_deg(np.broadcast_to(R_still[0], R_still.shape), R_still)
    while len(chosen) < n:
        i = int(np.argmax(dmin))
        chosen.append(i)
        dmin = np.minimum(dmin, geodesic_deg(np.broadcast_to(R_still[i], R_still.shape),
                                             R_still))
    return sorted(chosen)


# --- hand-eye alignment ----------------------------------------------------------------------

@dataclass(frozen=True)
class HandEye:
    """A_i X = Z B_i: ``R_PS`` = X (sensor -> probe), ``R_BE`` = Z (IMU earth -> robot base);
    ``residuals_deg`` (K,) the geodesic residual per pose; ``rms_deg`` their RMS."""

    R_PS: np.ndarray
    R_BE: np.ndarray
    residuals_deg: np.ndarray
    rms_deg: float


def _residuals(A: np.ndarray, B: np.ndarray, X: np.ndarray, Z: np.ndarray) -> np.ndarray:
    return geodesic_deg(A @ X, Z @ B)


def align_earth(A: np.ndarray, B: np.ndarray, R_PS: np.ndarray) -> HandEye:
    """Z for a known X: the chordal mean of A_i X B_i^T (what each estimator's own earth frame
    needs once the mount is calibrated)."""
    Z = chordal_mean(A @ R_PS @ np.swapaxes(B, -1, -2))
    res = _residuals(A, B, R_PS, Z)
    return HandEye(R_PS=R_PS, R_BE=Z, residuals_deg=res,
                   rms_deg=float(np.sqrt(np.mean(res ** 2))))


def hand_eye(A: np.ndarray, B: np.ndarray, *, refine: bool = True) -> HandEye:
    """Solve A_i X = Z B_i for rotations (K >= 3 poses, with rotations about two or more
    non-parallel axes between them). A: (K, 3, 3) robot R_BT; B: (K, 3, 3) IMU R_ES."""
    A = np.asarray(A, float)
    B = np.asarray(B, float)
    k = len(A)
    if k < 3 or B.shape != A.shape:
        raise ValueError('hand_eye: need K >= 3 pose pairs of equal count')
    alphas, betas = [], []
    for i in range(k):
        for j in range(i + 1, k):
            a = Rotation.from_matrix(A[i].T @ A[j]).as_rotvec()
            b = Rotation.from_matrix(B[i].T @ B[j]).as_rotvec()
            alphas.append(a)
            betas.append(b)
    H = np.asarray(alphas).T @ np.asarray(betas)        # sum alpha beta^T
    if np.linalg.matrix_rank(H, tol=1e-6 * max(np.abs(H).max(), 1e-12)) < 2:
        raise ValueError('hand_eye: the static poses rotate about fewer than two axes')
    X = project_so3(H)
    Z = align_earth(A, B, X).R_BE
    if refine:
        def fun(x: np.ndarray) -> np.ndarray:
            Xr = Rotation.from_rotvec(x[:3]).as_matrix() @ X
            Zr = Rotation.from_rotvec(x[3:]).as_matrix() @ Z
            rel = np.swapaxes(A @ Xr, -1, -2) @ Zr @ B
            return Rotation.from_matrix(rel).as_rotvec().ravel()
        sol = least_squares(fun, np.zeros(6), method='lm')
        X = Rotation.from_rotvec(sol.x[:3]).as_matrix() @ X
        Z = Rotation.from_rotvec(sol.x[3:]).as_matrix() @ Z
    res = _residuals(A, B, X, Z)
    return HandEye(R_PS=X, R_BE=Z, residuals_deg=res, rms_deg=float(np.sqrt(np.mean(res ** 2))))


# --- errors ----------------------------------------------------------------------------------

def orientation_errors(R_BT: np.ndarray, R_ES: np.ndarray, R_PS: np.ndarray,
                       R_BE: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per sample: the geodesic error (deg) and the error rotation vector (deg, base frame) of the
    IMU's probe orientation Z R_ES X^T against the robot's R_BT."""
    R_imu = R_BE @ R_ES @ R_PS.T
    E = R_imu @ np.swapaxes(R_BT, -1, -2)
    rv = np.degrees(Rotation.from_matrix(E).as_rotvec())
    return np.linalg.norm(rv, axis=1), rv


def drift_deg_min(t_ns: np.ndarray, rotvec_deg: np.ndarray) -> float:
    """|slope| (deg/min) of the least-squares line through each component of ``rotvec_deg``
    (N, 3) against time."""
    t_min = (np.asarray(t_ns, np.int64) - int(t_ns[0])) / NS / 60.0
    X = np.column_stack([t_min, np.ones_like(t_min)])
    coef, *_ = np.linalg.lstsq(X, np.asarray(rotvec_deg, float), rcond=None)
    return float(np.linalg.norm(coef[0]))


def device_periods_s(t_ns: np.ndarray, rate_hz: float) -> np.ndarray:
    """(N,) the period before each frame in whole device ticks (a lost frame = two ticks), from
    host stamps that carry jitter; the first frame gets one tick."""
    period = 1.0 / rate_hz
    d = np.diff(np.asarray(t_ns, np.int64)) / NS
    ticks = np.maximum(1, np.round(d / period))
    return np.concatenate([[period], ticks * period])


def triad_quaternion(accel: np.ndarray, mag: np.ndarray) -> np.ndarray:
    """(w, x, y, z) of the sensor -> earth (NWU) rotation from one accelerometer reading (up)
    and one magnetometer reading (north = its horizontal part)."""
    up = np.asarray(accel, float) / np.linalg.norm(accel)
    m = np.asarray(mag, float)
    north = m - (m @ up) * up
    north /= np.linalg.norm(north)
    R_es = np.vstack([north, np.cross(up, north), up])
    x, y, z, w = Rotation.from_matrix(R_es).as_quat()
    return np.array([w, x, y, z])


def fuse_nine_axis(dt_s: np.ndarray, gyro_rad_s: np.ndarray, accel_m_s2: np.ndarray,
                   mag_ut: np.ndarray, *, rate_hz: float = 200.0, gain: float = 0.5
                   ) -> np.ndarray:
    """(N, 4) (w, x, y, z): magnetometer-aided fusion (imufusion ``Ahrs.update``, NWU earth
    frame, magnetic rejection off), the model of the BNO085's on-chip rotation vector."""
    import imufusion
    ahrs = imufusion.Ahrs()
    ahrs.set_settings(imufusion.AhrsSettings(
        sample_rate=rate_hz, convention=imufusion.CONVENTION_NWU, gain=gain,
        gyroscope_range=2000.0, acceleration_rejection=10.0, magnetic_rejection=0.0,
        rejection_timeout=5.0))
    g_dps = np.degrees(np.asarray(gyro_rad_s, float))
    a_g = np.asarray(accel_m_s2, float) / STANDARD_GRAVITY_M_S2
    m = np.asarray(mag_ut, float)
    # The on-chip vector has been running before the recording starts: begin at the accelerometer
    # and magnetometer's own (TRIAD) orientation instead of imufusion's start-up ramp.
    ahrs.set_quaternion(triad_quaternion(a_g[0], m[0]))
    ahrs.skip_startup()
    out = np.empty((len(g_dps), 4))
    for i in range(len(g_dps)):
        ahrs.set_sample_period(float(dt_s[i]))
        ahrs.update(g_dps[i], a_g[i], m[i])
        out[i] = ahrs.get_quaternion()
    return out


def fuse_six_axis(dt_s: np.ndarray, gyro_rad_s: np.ndarray, accel_m_s2: np.ndarray, *,
                  rate_hz: float = 200.0, gain: float = 0.5) -> np.ndarray:
    """(N, 4) (w, x, y, z): the driver's 6-axis fusion (``sonologger_driver.fusion.Fusion6``)."""
    from sonologger_driver.fusion import Fusion6
    f = Fusion6(rate_hz=rate_hz, gain=gain)
    return np.array([f.update(g, a, float(d))
                     for g, a, d in zip(gyro_rad_s, accel_m_s2, dt_s, strict=True)])


@dataclass(frozen=True)
class TranslationResult:
    """``horizons_s`` (H,); ``errors_mm`` (W, H) per window; ``travel_mm`` (W, H) the robot's
    displacement of the IMU point; ``median_mm`` (H,) over windows; ``window_start_ns`` (W,)."""

    horizons_s: np.ndarray
    errors_mm: np.ndarray
    travel_mm: np.ndarray
    median_mm: np.ndarray
    window_start_ns: np.ndarray


def translation_errors(t_ns: np.ndarray, accel_m_s2: np.ndarray, R_ES: np.ndarray,
                       R_BE: np.ndarray, sensor_p_b: np.ndarray,
                       stills: Sequence[tuple[int, int]], *, horizon_s: float = 5.0,
                       ref_s: float = 0.5, horizons_s: Sequence[float] = (1, 2, 3, 4, 5)
                       ) -> TranslationResult:
    """Double integration of the gravity-removed accelerometer from the end of each still (see
    the module docstring, step 6). ``sensor_p_b`` (N, 3): the IMU point from the robot at each
    IMU stamp (base frame, m); ``t_ns`` the IMU stamps (device ticks define dt)."""
    t = np.asarray(t_ns, np.int64)
    a_e = np.einsum('nij,nj->ni', R_ES, accel_m_s2)
    hz = np.asarray(horizons_s, float)
    errs, travel, starts = [], [], []
    for s0, s1 in stills:
        if s1 - s0 < ref_s * NS or s1 + horizon_s * NS > t[-1]:
            continue
        ref = (t >= s1 - ref_s * NS) & (t <= s1)
        win = np.flatnonzero((t >= s1) & (t <= s1 + horizon_s * NS + NS // 100))
        if ref.sum() < 10 or win.size < 10:
            continue
        a = a_e[win] - a_e[ref].mean(axis=0)
        tau = (t[win] - t[win[0]]) / NS
        dt = np.diff(tau)
        v = np.vstack([np.zeros(3), np.cumsum(0.5 * (a[1:] + a[:-1]) * dt[:, None], axis=0)])
        p = np.vstack([np.zeros(3), np.cumsum(0.5 * (v[1:] + v[:-1]) * dt[:, None], axis=0)])
        d_imu = p @ R_BE.T
        d_rob = sensor_p_b[win] - sensor_p_b[win[0]]
        e = np.linalg.norm(d_imu - d_rob, axis=1) * 1e3
        errs.append(np.interp(hz, tau, e))
        travel.append(np.interp(hz, tau, np.linalg.norm(d_rob, axis=1) * 1e3))
        starts.append(int(s1))
    if not errs:
        raise ValueError('translation_errors: no still is followed by a full window')
    E = np.asarray(errs)
    return TranslationResult(horizons_s=hz, errors_mm=E, travel_mm=np.asarray(travel),
                             median_mm=np.median(E, axis=0),
                             window_start_ns=np.asarray(starts, np.int64))


@dataclass(frozen=True)
class ZuptResult:
    """Still-to-still segments with a zero-velocity update at both ends: ``durations_s`` (S,),
    ``errors_mm`` (S,) the displacement error at the next still, ``travel_mm`` (S,)."""

    durations_s: np.ndarray
    errors_mm: np.ndarray
    travel_mm: np.ndarray

    @property
    def median_mm(self) -> float:
        return float(np.median(self.errors_mm))


def zupt_translation_errors(t_ns: np.ndarray, accel_m_s2: np.ndarray, R_ES: np.ndarray,
                            R_BE: np.ndarray, sensor_p_b: np.ndarray,
                            stills: Sequence[tuple[int, int]], *, ref_s: float = 0.5
                            ) -> ZuptResult:
    """Each move between two stills, integrated from the first still's end to the next still's
    start with the first still's mean removed and the velocity drift removed linearly so that the
    velocity is zero again at the next still (what a still-move-still segmenter allows)."""
    t = np.asarray(t_ns, np.int64)
    a_e = np.einsum('nij,nj->ni', R_ES, accel_m_s2)
    durs, errs, travel = [], [], []
    for (s0, s1), (n0, _) in zip(stills[:-1], stills[1:], strict=True):
        ref = (t >= s1 - ref_s * NS) & (t <= s1)
        win = np.flatnonzero((t >= s1) & (t <= n0))
        if s1 - s0 < ref_s * NS or ref.sum() < 10 or win.size < 10:
            continue
        a = a_e[win] - a_e[ref].mean(axis=0)
        tau = (t[win] - t[win[0]]) / NS
        dt = np.diff(tau)
        v = np.vstack([np.zeros(3), np.cumsum(0.5 * (a[1:] + a[:-1]) * dt[:, None], axis=0)])
        v -= np.outer(tau / tau[-1], v[-1])
        p = np.vstack([np.zeros(3), np.cumsum(0.5 * (v[1:] + v[:-1]) * dt[:, None], axis=0)])
        d_rob = sensor_p_b[win[-1]] - sensor_p_b[win[0]]
        errs.append(float(np.linalg.norm(R_BE @ p[-1] - d_rob)) * 1e3)
        travel.append(float(np.linalg.norm(d_rob)) * 1e3)
        durs.append(float(tau[-1]))
    if not errs:
        raise ValueError('zupt_translation_errors: no still-to-still segment')
    return ZuptResult(np.asarray(durs), np.asarray(errs), np.asarray(travel))


# --- the table -------------------------------------------------------------------------------

@dataclass(frozen=True)
class EstimatorResult:
    """One orientation estimator: ``rms_deg``, ``p95_deg``, ``drift_deg_min``, ``max_deg``,
    its own earth alignment residual RMS, and the per-sample error (deg)."""

    name: str
    rms_deg: float
    p95_deg: float
    drift_deg_min: float
    max_deg: float
    align_rms_deg: float
    errors_deg: np.ndarray = field(repr=False)


@dataclass(frozen=True)
class ValidationResult:
    duration_s: float
    paired_samples: int
    imu_frames: int
    static_pose_ns: np.ndarray
    hand_eye: HandEye
    six: EstimatorResult
    nine: EstimatorResult | None
    translation: TranslationResult
    zupt: ZuptResult
    t_paired_ns: np.ndarray = field(repr=False)
    truth_R_PS_error_deg: float | None = None


@dataclass(frozen=True)
class ValidationConfig:
    """Analysis settings (units in the names)."""

    n_static: int = 7
    max_gap_s: float = 0.05
    still_rate_deg_s: float = 0.05
    still_speed_m_s: float = 2e-4
    min_still_s: float = 0.5
    settle_fraction: float = 0.5
    imu_rate_hz: float = 200.0
    nine_axis_gain: float = 0.5
    horizon_s: float = 5.0
    ref_s: float = 0.5
    sensor_offset_m: tuple[float, float, float] = SENSOR_OFFSET_CAD_M

    def __post_init__(self) -> None:
        if self.n_static < 3:
            raise ValueError('ValidationConfig.n_static: at least 3')
        if not 0.0 < self.settle_fraction <= 1.0:
            raise ValueError('ValidationConfig.settle_fraction: in (0, 1]')


def _estimator(name: str, t_ns: np.ndarray, A_all: np.ndarray, R_es: np.ndarray,
               A: np.ndarray, B: np.ndarray, R_PS: np.ndarray) -> EstimatorResult:
    al = align_earth(A, B, R_PS)
    err, rv = orientation_errors(A_all, R_es, R_PS, al.R_BE)
    return EstimatorResult(name=name, rms_deg=float(np.sqrt(np.mean(err ** 2))),
                           p95_deg=float(np.percentile(err, 95)),
                           drift_deg_min=drift_deg_min(t_ns, rv), max_deg=float(err.max()),
                           align_rms_deg=al.rms_deg, errors_deg=err)


def validate(s: Session, cfg: ValidationConfig = ValidationConfig()) -> ValidationResult:
    """Table II from one session."""
    R_rob, p_rob, paired = robot_at(s.robot_t_ns, s.tcp_R, s.tcp_p, s.imu_t_ns, cfg.max_gap_s)
    stills = still_intervals(s.robot_t_ns, s.tcp_R, s.tcp_p,
                             still_rate_deg_s=cfg.still_rate_deg_s,
                             still_speed_m_s=cfg.still_speed_m_s, min_still_s=cfg.min_still_s)
    R6 = quat_wxyz_to_matrix(s.quat_wxyz)
    dt = device_periods_s(s.imu_t_ns, cfg.imu_rate_hz)
    R9 = None
    if s.mag_ut is not None:
        R9 = quat_wxyz_to_matrix(fuse_nine_axis(dt, s.gyro_rad_s, s.accel_m_s2, s.mag_ut,
                                                rate_hz=cfg.imu_rate_hz,
                                                gain=cfg.nine_axis_gain))

    def mean_over(R: np.ndarray, t0: int, t1: int) -> np.ndarray:
        a = t1 - cfg.settle_fraction * (t1 - t0)
        sel = paired & (s.imu_t_ns >= a) & (s.imu_t_ns <= t1)
        return chordal_mean(R[sel])

    usable = [(a, b) for a, b in stills
              if np.count_nonzero(paired & (s.imu_t_ns >= b - cfg.settle_fraction * (b - a))
                                  & (s.imu_t_ns <= b)) >= 5]
    A_still = np.array([mean_over(R_rob, a, b) for a, b in usable])
    pick = select_static_poses(A_still, cfg.n_static)
    poses = [usable[i] for i in pick]
    A = A_still[pick]
    B6 = np.array([mean_over(R6, a, b) for a, b in poses])
    he = hand_eye(A, B6)

    tp = s.imu_t_ns[paired]
    A_all = R_rob[paired]
    six = _estimator('six-axis', tp, A_all, R6[paired], A, B6, he.R_PS)
    nine = None
    if R9 is not None:
        B9 = np.array([mean_over(R9, a, b) for a, b in poses])
        nine = _estimator('nine-axis', tp, A_all, R9[paired], A, B9, he.R_PS)

    lever = np.asarray(cfg.sensor_offset_m)
    sensor_p = p_rob + np.einsum('nij,j->ni', R_rob, lever)
    Z6 = align_earth(A, B6, he.R_PS).R_BE
    tr = translation_errors(s.imu_t_ns, s.accel_m_s2, R6, Z6, sensor_p, stills,
                            horizon_s=cfg.horizon_s, ref_s=cfg.ref_s)
    zu = zupt_translation_errors(s.imu_t_ns, s.accel_m_s2, R6, Z6, sensor_p, stills,
                                 ref_s=cfg.ref_s)
    truth_err = None
    truth = s.metadata.get('sim_truth')
    if isinstance(truth, dict) and 'R_PS' in truth:
        truth_err = float(geodesic_deg(np.asarray(truth['R_PS']), he.R_PS))
    return ValidationResult(duration_s=(s.robot_t_ns[-1] - s.robot_t_ns[0]) / NS,
                            paired_samples=int(paired.sum()), imu_frames=int(s.imu_t_ns.size),
                            static_pose_ns=np.array(poses, np.int64), hand_eye=he, six=six,
                            nine=nine, translation=tr, zupt=zu, t_paired_ns=tp,
                            truth_R_PS_error_deg=truth_err)


# --- outputs ---------------------------------------------------------------------------------

def table_rows(r: ValidationResult) -> list[dict]:
    """The CSV rows: quantity, configuration, simulated value, paper value, unit."""
    P = PAPER
    rows = [
        ('recording', 'duration', r.duration_s, P['duration_s'], 's'),
        ('recording', 'paired samples', r.paired_samples, P['paired_samples'], 'count'),
        ('hand-eye', 'static poses', len(r.static_pose_ns), P['static_poses'], 'count'),
        ('hand-eye', 'residual RMS', r.hand_eye.rms_deg, P['hand_eye_rms_deg'], 'deg'),
        ('six-axis', 'RMS', r.six.rms_deg, P['six_rms_deg'], 'deg'),
        ('six-axis', '95th percentile', r.six.p95_deg, P['six_p95_deg'], 'deg'),
        ('six-axis', 'drift', r.six.drift_deg_min, P['six_drift_deg_min'], 'deg/min'),
        ('six-axis', 'max', r.six.max_deg, None, 'deg'),
    ]
    if r.nine is not None:
        rows += [
            ('nine-axis', 'RMS', r.nine.rms_deg, P['nine_rms_deg'], 'deg'),
            ('nine-axis', '95th percentile', r.nine.p95_deg, P['nine_p95_deg'], 'deg'),
            ('nine-axis', 'drift', r.nine.drift_deg_min, P['nine_drift_deg_min'], 'deg/min'),
            ('nine-axis', 'max', r.nine.max_deg, None, 'deg'),
            ('nine-axis', 'earth alignment residual RMS', r.nine.align_rms_deg, None, 'deg'),
        ]
    tr = r.translation
    for h, m in zip(tr.horizons_s, tr.median_mm, strict=True):
        paper = P['translation_5s_mm'] if h == 5.0 else None
        rows.append(('translation', f'median error at {h:g} s', m, paper, 'mm'))
    rows.append(('translation', 'windows', tr.errors_mm.shape[0], None, 'count'))
    zu = r.zupt
    rows += [('translation, still-to-still ZUPT', 'median error at the next still',
              zu.median_mm, None, 'mm'),
             ('translation, still-to-still ZUPT', 'median segment duration',
              float(np.median(zu.durations_s)), None, 's'),
             ('translation, still-to-still ZUPT', 'segments', zu.errors_mm.size, None, 'count')]
    if r.truth_R_PS_error_deg is not None:
        rows.append(('hand-eye', 'R_PS error vs sim truth', r.truth_R_PS_error_deg, None, 'deg'))
    return [dict(quantity=q, configuration=c, simulated=v, paper=p, unit=u)
            for q, c, v, p, u in rows]


def _fmt(v: float | None, nd: int = 2) -> str:
    return '—' if v is None else f'{v:.{nd}f}'


def markdown(r: ValidationResult, command: str) -> str:
    """The Table II counterpart as Markdown (simulated value, paper value in brackets)."""
    P = PAPER
    tr = r.translation
    i5 = int(np.argmin(np.abs(tr.horizons_s - 5.0)))
    lines = [
        '# Table II (simulated): probe-mounted IMU validation against FR5 kinematics',
        '',
        f'Same {r.duration_s:.0f} s teleoperated recording ({r.paired_samples} paired samples; '
        f'paper {P["duration_s"]:.0f} s, {P["paired_samples"]}), same hand-eye alignment '
        f'({len(r.static_pose_ns)} static poses, {r.hand_eye.rms_deg:.2f}° RMS residual; '
        f'paper {P["static_poses"]}, {P["hand_eye_rms_deg"]:.2f}°). Paper values in brackets.',
        '',
        '| Quantity / configuration | RMS / 95th pct. | Drift | Role in DIMC |',
        '|---|---|---|---|',
        f'| Six-axis fusion, no magnetometer | {r.six.rms_deg:.2f}° / {r.six.p95_deg:.2f}° '
        f'({P["six_rms_deg"]:.2f}° / {P["six_p95_deg"]:.2f}°) | '
        f'{r.six.drift_deg_min:.2f}°/min ({P["six_drift_deg_min"]:.2f}°/min) | '
        'Used for short relative rotation labels |',
    ]
    if r.nine is not None:
        lines.append(
            f'| Nine-axis on-chip rotation vector | {r.nine.rms_deg:.2f}° / '
            f'{r.nine.p95_deg:.2f}° ({P["nine_rms_deg"]:.2f}° / {P["nine_p95_deg"]:.2f}°) | '
            f'{r.nine.drift_deg_min:.2f}°/min ({P["nine_drift_deg_min"]:.2f}°/min) | '
            'Rejected: magnetic distortion near the robot |')
    lines += [
        f'| IMU translation integration | {tr.median_mm[i5]:.1f} mm at '
        f'{tr.horizons_s[i5]:g} s ({P["translation_5s_mm"]:.1f} mm at 5 s) | accum. '
        f'({" → ".join(f"{m:.1f}" for m in tr.median_mm)} mm at '
        f'{", ".join(f"{h:g}" for h in tr.horizons_s)} s) | Recorded; excluded from DIMC |',
        f'| … with a zero-velocity update at the next still | {r.zupt.median_mm:.1f} mm '
        f'(median over {r.zupt.errors_mm.size} moves of '
        f'{np.min(r.zupt.durations_s):.1f}–{np.max(r.zupt.durations_s):.1f} s) | — | '
        'supplementary (not in the paper) |',
        '',
        'Definitions (dataset_tools/imu_validation.py): geodesic angle of (R_BT R_PS)^T R_BE '
        'R_ES per paired IMU sample (robot TCP pose slerped to the IMU stamp); drift = |slope| '
        'of the least-squares line through the error rotation vector against time; R_PS from '
        'the seven static poses (Park-Martin on the relative rotations, refined jointly with '
        'R_BE), each estimator with its own R_BE from the same poses; translation = median over '
        f'{tr.errors_mm.shape[0]} windows that start at the end of a still (zero velocity, the '
        "still's last 0.5 s mean removed) of the integrated displacement error.",
    ]
    if r.truth_R_PS_error_deg is not None:
        lines.append('')
        lines.append(f'Simulation check: the estimated R_PS is {r.truth_R_PS_error_deg:.2f}° '
                     "from the simulator's hidden mount rotation.")
        lines += ['', SIM_NOTE]
    lines += ['', f'Command: `{command}`', '']
    return '\n'.join(lines)


SIM_NOTE = (
    'Where the simulated numbers come from (sim_datasets/teleop_recording.py): the FR5 jogs the '
    'probe in its tool frame (15 minimum-jerk moves with pauses, solved by the FR5 IK); the real '
    'arm has 0.05° encoder zero offsets; the IMU (BNO085 residuals after its on-chip '
    'calibration: gyro offset 1e-4 rad/s, noise 0.0025 rad/s, accelerometer offset 0.03 m/s², '
    'noise 0.015 m/s², 1 % scale and cross-axis errors) sits at an unknown mount; its '
    'magnetometer sees the earth field plus dipoles in the wrist and forearm housings and the '
    "wrist drives' rotor magnets (0.05-0.2 A m², turning 100x faster than their joints). The "
    'six-axis error is the sum of small terms (gyro offset -> heading drift, scale errors, '
    "accelerometer errors -> tilt): the real recording's 2.52° includes effects this model "
    "leaves out. The nine-axis error is the arm's field: without it (--no-distortion) the same "
    'fusion is as good as the six-axis one. Translation integration is dominated by the '
    "gravity left after the fused frame's tilt error (the filter leans towards the specific "
    'force while the probe accelerates; 1 % accelerometer scale errors as it tilts): even an '
    'error-free IMU gives ~30 mm at 5 s; with a zero-velocity update at the next still, '
    'translation-only moves stay within a few millimetres.')


def write_results(r: ValidationResult, out: Path, command: str) -> list[Path]:
    """``table2_imu_validation.{md,csv,png}`` under ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    md = out / 'table2_imu_validation.md'
    md.write_text(markdown(r, command))
    cs = out / 'table2_imu_validation.csv'
    with cs.open('w', newline='') as f:
        w = csv.DictWriter(f, fieldnames=['quantity', 'configuration', 'simulated', 'paper',
                                          'unit'])
        w.writeheader()
        for row in table_rows(r):
            w.writerow({k: ('' if v is None else v) for k, v in row.items()})
    png = out / 'table2_imu_validation.png'
    _figure(r, png)
    return [md, cs, png]


def _figure(r: ValidationResult, path: Path) -> None:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 3.8), gridspec_kw={'width_ratios': [2, 1]})
    t = (r.t_paired_ns - r.t_paired_ns[0]) / NS
    ax1.plot(t, r.six.errors_deg, lw=0.8, label=f'six-axis (RMS {r.six.rms_deg:.2f}°)')
    if r.nine is not None:
        ax1.plot(t, r.nine.errors_deg, lw=0.8, label=f'nine-axis (RMS {r.nine.rms_deg:.2f}°)')
    for a, b in r.static_pose_ns:
        ax1.axvspan((a - r.t_paired_ns[0]) / NS, (b - r.t_paired_ns[0]) / NS, color='0.85',
                    lw=0)
    ax1.axhline(PAPER['six_rms_deg'], color='C0', ls=':', lw=1, label='paper RMS')
    ax1.axhline(PAPER['nine_rms_deg'], color='C1', ls=':', lw=1)
    ax1.set_xlabel('time [s] (grey: the seven static poses)')
    ax1.set_ylabel('geodesic error vs FR5 kinematics [°]')
    ax1.legend(loc='upper left', fontsize=8)
    tr = r.translation
    for e in tr.errors_mm:
        ax2.plot(tr.horizons_s, e, color='0.7', lw=0.7)
    ax2.plot(tr.horizons_s, tr.median_mm, 'k-o', ms=3, label='median over windows')
    ax2.plot([5.0], [PAPER['translation_5s_mm']], 'r*', ms=10, label='paper (5 s)')
    ax2.set_yscale('log')
    ax2.set_xlabel('integration time [s]')
    ax2.set_ylabel('translation error [mm]')
    ax2.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def report(bag: Path, out: Path, command: str) -> int:
    """Validate the session bag ``bag`` and write Table II to ``out``; ``command`` is recorded
    as the command that regenerates it. Returns the exit status."""
    try:
        result = validate(load_session(bag))
    except ValueError as exc:
        print(f'imu_validation: {exc}', file=sys.stderr)
        return 1
    for p in write_results(result, out, command):
        print(p)
    print(markdown(result, command))
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """``imu_validation --recording BAG [--out results/]``; a simulated recording is made and
    validated by ``imu_validation_sim`` (sim_datasets)."""
    ap = argparse.ArgumentParser(prog='imu_validation', description=__doc__.split('\n')[0])
    ap.add_argument('--recording', type=Path, required=True,
                    help='session bag (a simulated one: imu_validation_sim)')
    ap.add_argument('--out', type=Path, default=Path('results'))
    args = ap.parse_args(argv)
    return report(args.recording, args.out, f'imu_validation --recording {args.recording}')


if __name__ == '__main__':
    sys.exit(main())
