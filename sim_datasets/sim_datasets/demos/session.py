"""One freehand session: the simulated operator on phantom A, the frames it sees, the IMU. Pure.

:func:`simulate_session` is deterministic in (config, index) and touches no file and no clock:
time is session time in integer ns from the session's first still (host time = ``t0_ns`` + it).
The operator acts in a loop: at the end of each still it looks at the last frame that has
*arrived* (stamp <= now; its content is ``latency`` old), decides the next move, performs it,
and holds the next still. Perception is exact: dx and area of the frame's true lumen mask on the
sector image (us_perception.features), so the behaviour's ground truth is in image units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from sim_datasets.demos.params import DemoConfig
from sim_datasets.demos.trajectory import Move, Trajectory, Tremor, relative_rotvec_deg
from sim_phantom.imu_model import ImuNoise, simulate
from sim_phantom.ultrasound import BModeSynthesizer, ConvexProbe, UsScene

CHUNK_NS = 1_600_000_000
CHUNK_STRIDE_NS = 400_000_000
"""Chunk rule: 1.6 s windows at a 0.4 s stride over each accepted still-to-still interval
[t_a, t_b] of duration d: chunk c spans [t_a + 0.4 c, min(t_a + 0.4 c + 1.6, t_b)], and there are
1 + ceil(max(0, d - 1.6) / 0.4) of them (the last one reaches t_b; a move <= 1.6 s is one chunk)."""
SPECKLE_STEP_DEG = 0.02
SPECKLE_STEP_M = 0.0001
BASE_R = np.diag([1.0, -1.0, -1.0])
"""Upright probe over the surface: probe x = world x, probe z = beam down (world -z)."""


class _Perception:
    """True dx / area / gates of a polar mask (what the operator sees in the image)."""

    def __init__(self) -> None:
        from us_perception.features import FeatureExtractor, GateParams
        from us_perception.geometry import ScanConverter
        self.conv = ScanConverter()
        g = self.conv.geometry
        self.gates = GateParams()
        self.extractor = FeatureExtractor(self.conv.sector, g.edge_band(self.gates.edge_band_px),
                                          self.gates)
        self.width_m = g.width_px * g.pixel_m

    def __call__(self, mask_bs: np.ndarray, coupling: float, coupled: bool) -> dict[str, Any]:
        sector = self.conv.convert_mask(np.ascontiguousarray(mask_bs.T))
        f = self.extractor.extract(sector, coupling, coupled)
        visible = bool(coupled and f.area >= self.gates.min_area)
        return {'dx': float(f.dx) if f.area > 0 else None, 'area': float(f.area),
                'visible': visible, 'valid': bool(f.valid), 'gate': f.gate_reason,
                'coupling': float(coupling)}


_PERCEPTION: _Perception | None = None


def _perception() -> _Perception:
    global _PERCEPTION
    if _PERCEPTION is None:
        _PERCEPTION = _Perception()
    return _PERCEPTION


@dataclass(frozen=True)
class SessionData:
    """A simulated session. Times: host ns. ``frames`` (F, samples, beams) uint8 in the published
    layout; ``imu_*`` (N, 3) sensor frame; ``imu_quat_wxyz`` (N, 4) the Fusion6 output."""

    session_id: str
    t0_ns: int
    frame_stamps_ns: np.ndarray
    frames: np.ndarray
    imu_stamps_ns: np.ndarray
    imu_gyro_rad_s: np.ndarray
    imu_accel_m_s2: np.ndarray
    imu_quat_wxyz: np.ndarray
    truth: dict[str, Any]


def session_id(index: int) -> str:
    return f'session_{index:04d}'


def _draw_duration_s(rng: np.random.Generator, modes) -> float:
    w = np.array([m.weight for m in modes], float)
    m = modes[int(rng.choice(len(modes), p=w / w.sum()))]
    return float(rng.uniform(m.lo_s, m.hi_s))


def _ns(s: float) -> int:
    return int(round(s * 1e9))


def n_chunks(duration_ns: int) -> int:
    """Chunks of a move of ``duration_ns`` (module constant ``CHUNK_STRIDE_NS``)."""
    over = int(duration_ns) - CHUNK_NS
    return 1 if over <= 0 else 1 + -(-over // CHUNK_STRIDE_NS)


def simulate_session(cfg: DemoConfig, index: int) -> SessionData:
    """Session ``index`` of the corpus of ``cfg`` (seeded by (cfg.seed, index))."""
    op, ph, tm = cfg.operator, cfg.phantom, cfg.timing
    ss = np.random.SeedSequence([cfg.seed, index])
    r_phantom, r_op, r_frames, r_imu, r_synth = (np.random.default_rng(s) for s in ss.spawn(5))
    percept = _perception()
    probe = ConvexProbe()
    synth = BModeSynthesizer(probe, seed=int(r_synth.integers(2**31)))

    # --- phantom A and the starting pose --------------------------------------------------
    from sim_phantom.world import lumen_radii_m
    volume = float(r_phantom.uniform(*ph.volume_ml))
    radii = lumen_radii_m(volume, tuple(ph.aspect))
    depth = max(float(r_phantom.uniform(*ph.depth_m)), float(radii[2]) + 0.004)
    centre = np.array([float(r_phantom.uniform(*ph.lateral_m)),
                       float(r_phantom.normal(0.0, ph.elevation_sd_m)), -depth])
    force = float(r_phantom.uniform(*ph.force_n))
    start_rv = r_phantom.normal(0.0, 1.0, 3) * np.array([1.5, 2.0, 4.0])
    R0 = BASE_R @ Rotation.from_rotvec(np.radians(start_rv)).as_matrix()
    traj = Trajectory(R0, np.zeros(3), op.pivot_height_m, op.ramp_fraction,
                      Tremor.draw(r_op, op.tremor_deg, tuple(op.tremor_hz)))

    # --- frame arrival grid (drawn long; cut at the session's end) -------------------------
    period = tm.frame_period_ms * 1e6
    latency_ns = _ns(tm.latency_ms / 1e3)
    max_frames = 2000
    jit = np.clip(r_frames.normal(0.0, tm.frame_jitter_ms * 1e6, max_frames),
                  -3e6 * tm.frame_jitter_ms, 3e6 * tm.frame_jitter_ms)
    grid = np.round(np.arange(max_frames) * period + jit).astype(np.int64)
    grid = np.maximum.accumulate(grid)
    frames: list[np.ndarray] = []
    frame_truth: list[dict[str, Any]] = []
    # Speckle is fixed to the tissue: it decorrelates as the probe moves, not with time. The
    # synthesizer draws fresh speckle per frame index, so the index advances only when the
    # hand's deliberate pose (tremor aside) has turned or slid by more than ``SPECKLE_STEP_*``
    # since the last redraw (a held probe gives near-identical frames, a moving one changes
    # every frame from the first frame after the move starts).
    speckle = {'index': 0, 'R': None, 'p': None}

    def render_until(t_ns: int) -> None:
        while len(frames) < max_frames and grid[len(frames)] <= t_ns:
            k = len(frames)
            content = int(grid[k]) - latency_ns
            R, p = traj.pose(np.array([content]))
            T = np.eye(4)
            T[:3, :3], T[:3, 3] = R[0], p[0]
            Rn, pn = traj.nominal(np.array([content]))
            if speckle['R'] is None:
                speckle['R'], speckle['p'] = Rn[0], pn[0]
            turned = np.degrees(np.linalg.norm(
                Rotation.from_matrix(speckle['R'].T @ Rn[0]).as_rotvec()))
            if turned > SPECKLE_STEP_DEG or np.linalg.norm(pn[0] - speckle['p']) > SPECKLE_STEP_M:
                speckle['index'] += 1
                speckle['R'], speckle['p'] = Rn[0], pn[0]
            f = synth.render(UsScene(T, 0.0, centre, radii, force, content), speckle['index'])
            frames.append(np.ascontiguousarray(f.polar.T))
            info = percept(f.mask, f.coupling, f.coupled)
            info.update(stamp_rel_ns=int(grid[k]), content_rel_ns=content,
                        speckle_index=speckle['index'])
            frame_truth.append(info)

    # --- the operator's loop ----------------------------------------------------------------
    axis = op.axis_index
    sd = np.asarray(op.random_rot_sd_deg, float)
    n_moves = op.moves_per_session[0] + int(r_op.binomial(
        op.moves_per_session[1] - op.moves_per_session[0], op.moves_p))
    t = _ns(float(r_op.uniform(*op.first_still_s)))
    last_seen_dx: float | None = None
    search_dir = float(r_op.choice([-1.0, 1.0]))
    failed_searches = 0
    decisions: list[dict[str, Any]] = []
    for _ in range(n_moves):
        render_until(t)
        seen = frame_truth[-1] if frame_truth else None
        offset = relative_rotvec_deg(BASE_R, traj.R_now)
        # The operator keeps the probe near upright on the other axes; the corrective axis is
        # left alone (a pull back there would follow the last correction, hence dx's sign).
        centre_rv = -op.revert_gain * offset
        centre_rv[axis] = 0.0
        rot = r_op.normal(centre_rv, sd)
        e_x = traj.R_now[:, 0].copy()
        e_x[2] = 0.0
        e_x /= np.linalg.norm(e_x)
        intent = 'random'
        k_frac = None
        if seen is None or not seen['visible']:
            intent = 'search'
            if last_seen_dx is not None and failed_searches == 0:
                search_dir = math.copysign(1.0, last_seen_dx)
            elif failed_searches >= 2:
                search_dir, failed_searches = -search_dir, 0
            u = search_dir * float(r_op.uniform(*op.search_slide_m))
            failed_searches += 1
            dx_perceived = None
        else:
            failed_searches = 0
            dx_perceived = float(seen['dx'])
            last_seen_dx = dx_perceived
            if r_op.random() < op.p_corrective(abs(dx_perceived)):
                intent = 'corrective'
                k_frac = float(r_op.uniform(*op.correction_fraction))
                rot[axis] = (op.sign * math.copysign(1.0, dx_perceived) * k_frac
                             * abs(dx_perceived) / op.gain_per_deg
                             * (1.0 + r_op.normal(0.0, op.correction_noise_cv)))
                # The hand completes what the rotation does not: image shift of the lumen is
                # -(depth + pivot height) theta_y from the rotation and -u from a slide u.
                u = (k_frac * dx_perceived * percept.width_m
                     - (depth + op.pivot_height_m) * math.radians(rot[1])
                     + float(r_op.normal(0.0, op.slide_noise_m)))
            else:
                u = float(r_op.normal(0.0, op.random_slide_sd_m))
        d_ns = _ns(_draw_duration_s(r_op, op.move_durations))
        traj.append(Move(t, t + d_ns, tuple(float(v) for v in rot), tuple(u * e_x)))
        decisions.append({'intent': intent, 'dx_perceived': dx_perceived,
                          'correction_fraction': k_frac,
                          'commanded_rotvec_deg': [float(v) for v in rot],
                          'slide_m': float(u)})
        still = min(op.still_min_s + float(r_op.exponential(op.still_extra_mean_s)),
                    op.still_max_s)
        t = t + d_ns + _ns(still)
    t_end = t
    render_until(t_end)

    # --- IMU: the board clamped on the probe -----------------------------------------------
    dt_ns = _ns(1.0 / tm.imu_rate_hz)
    t_imu = np.arange(0, t_end + 1, dt_ns, dtype=np.int64)
    R_wp, p_w = traj.pose(t_imu)
    R_PS = cfg.mount.R_PS()
    R_ws = R_wp @ R_PS
    p_s = p_w + R_wp @ np.asarray(cfg.mount.lever_arm_m)
    scale = float(r_imu.uniform(*cfg.imu.noise_scale))
    n = cfg.imu.noise
    noise = ImuNoise(**{k: v * scale for k, v in n.__dict__.items()})
    imu = simulate(t_imu, R_ws, p_s, noise, r_imu)
    from sonologger_driver.fusion import Fusion6
    fusion = Fusion6(rate_hz=tm.imu_rate_hz, gain=cfg.imu.fusion_gain)
    quat = np.empty((t_imu.size, 4))
    dt_s = dt_ns / 1e9
    for i in range(t_imu.size):
        quat[i] = fusion.update(imu.gyro_rad_s[i], imu.accel_m_s2[i], dt_s)

    # --- truth --------------------------------------------------------------------------------
    t0 = (tm.epoch_s + index * tm.session_spacing_s) * 1_000_000_000
    stamps = np.array([f['stamp_rel_ns'] for f in frame_truth], np.int64)
    content = stamps - latency_ns
    moves = []
    for j, (m, dec) in enumerate(zip(traj.moves, decisions, strict=True)):
        Rt, _ = traj.pose(np.array([m.t_start_ns, m.t_end_ns]))
        pre = int(np.searchsorted(content, m.t_start_ns, side='right')) - 1
        post = int(np.searchsorted(content, m.t_end_ns, side='left'))
        fpre = frame_truth[pre] if pre >= 0 else None
        fpost = frame_truth[post] if post < len(frame_truth) else None
        theta = relative_rotvec_deg(Rt[0], Rt[1])
        dx_pre = fpre['dx'] if fpre is not None and fpre['visible'] else None
        chunks = []
        for c in range(n_chunks(m.t_end_ns - m.t_start_ns)):
            a = m.t_start_ns + c * CHUNK_STRIDE_NS
            b = min(a + CHUNK_NS, m.t_end_ns)
            Rc, _ = traj.pose(np.array([a, b]))
            chunks.append({'t_start_ns': t0 + a, 't_end_ns': t0 + b,
                           'rotvec_deg': relative_rotvec_deg(Rc[0], Rc[1]).tolist()})
        sign_match = None
        if dx_pre is not None and dx_pre != 0.0:
            sign_match = bool(np.sign(theta[axis]) == op.sign * np.sign(dx_pre))
        moves.append({
            'index': j, 't_start_ns': t0 + m.t_start_ns, 't_end_ns': t0 + m.t_end_ns,
            'duration_s': (m.t_end_ns - m.t_start_ns) / 1e9,
            'rotvec_deg': theta.tolist(), 'axis': op.corrective_axis,
            'intent': dec['intent'], 'corrective': dec['intent'] == 'corrective',
            'sign_match': sign_match,
            'dx_pre': dx_pre, 'area_pre': fpre['area'] if fpre else None,
            'visible_pre': bool(fpre['visible']) if fpre else False,
            'valid_pre': bool(fpre['valid']) if fpre else False,
            'pre_frame': pre, 'dx_perceived': dec['dx_perceived'],
            'dx_post': fpost['dx'] if fpost is not None and fpost['visible'] else None,
            'post_frame': post if fpost is not None else None,
            'commanded_rotvec_deg': dec['commanded_rotvec_deg'], 'slide_m': dec['slide_m'],
            'correction_fraction': dec['correction_fraction'],
            'n_chunks': len(chunks), 'chunks': chunks})
    truth = {
        'session_id': session_id(index), 'index': index, 't0_ns': t0,
        't_end_ns': t0 + t_end, 'latency_ns': latency_ns,
        'phantom': {'volume_ml': volume, 'radii_m': radii.tolist(),
                    'centre_m': centre.tolist(), 'force_n': force},
        'start_rotvec_deg': start_rv.tolist(),
        'imu_noise_scale': scale,
        'moves': moves,
        'frames': [{'stamp_ns': t0 + f['stamp_rel_ns'], 'content_ns': t0 + f['content_rel_ns'],
                    'dx': f['dx'], 'area': f['area'], 'visible': f['visible'],
                    'valid': f['valid'], 'gate': f['gate'], 'coupling': f['coupling'],
                    'speckle_index': f['speckle_index']}
                   for f in frame_truth],
    }
    return SessionData(
        session_id=session_id(index), t0_ns=t0, frame_stamps_ns=stamps + t0,
        frames=np.stack(frames), imu_stamps_ns=t_imu + t0, imu_gyro_rad_s=imu.gyro_rad_s,
        imu_accel_m_s2=imu.accel_m_s2, imu_quat_wxyz=quat, truth=truth)
