"""A small, fast synthetic demonstration corpus in the corpus format (for tests and benchmarks).

This is *not* the project's demonstration generator (``sim_datasets.demos``, which renders frames
with the B-mode synthesizer): it is a cheap stand-in with the same layout and a known ground
truth, so the pipeline's unit tests do not depend on the simulator. Layout::

    corpus.yaml              the generator's parameters (the truth; the pipeline never reads it)
    mount.yaml               R_PS: sensor -> probe rotation (3x3, row-major)
    sessions/<id>/           one rosbag2-style bag: sonologger/imu (200 Hz), us/image_raw (10 Hz)
    truth/<id>.json          per-move and per-chunk truth (tests only)

The simulated operator alternates stills and moves. Before each move it looks at the target's
lateral offset dx (in the image it saw ``latency`` ago is irrelevant here: the operator acts on
the true view). With |dx| >= ``dead_band`` it corrects with probability ``p_correct``: it rotates
about ``axis`` with sign ``sign * sign(dx)`` by an amount that removes a fraction of dx (the
image plant is dx += -sign * plant_per_deg * theta). Otherwise that axis gets a random-signed
rotation. The two other axes get random rotations; a random lateral translation adds dx noise.

Frames: a fixed smooth speckle texture shifted along the beams by the accumulated rotation (so
frame-to-frame change follows gyro magnitude), with a dark disk (the lumen) at the current dx;
frame content at stamp t shows the probe at t - latency; stamps jitter by a few ms.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import yaml
from scipy.ndimage import gaussian_filter
from scipy.spatial.transform import Rotation

from dataset_tools.decode import encode_image, encode_imu
from dataset_tools.segmentation import n_chunks_for
from us_perception.geometry import SectorGeometry

IMU_TOPIC = 'sonologger/imu'
IMAGE_TOPIC = 'us/image_raw'
CHUNK_S = 1.6
CHUNK_STRIDE_S = 0.4
GRAVITY = 9.81


@dataclass(frozen=True)
class SynthParams:
    """Ground truth of a synthetic corpus. Angles in degrees, times in seconds."""

    latency_s: float = 0.20
    axis: int = 1                      # 0: theta_x, 1: theta_y, 2: theta_z
    sign: int = 1                      # corrective theta has sign sign * sign(dx) (the robot's)
    dead_band: float = 0.03
    p_correct: float = 0.92
    plant_per_deg: float = 0.012       # |d dx / d theta| on the corrective axis
    session_s: float = 20.0
    still_s: tuple[float, float] = (0.7, 1.6)
    move_s: tuple[float, float] = (0.5, 3.6)
    other_axes_deg: float = 3.0
    random_axis_deg: tuple[float, float] = (0.5, 5.0)
    translation_dx_sd: float = 0.02
    p_no_target: float = 0.05          # a move whose pre-move view has no target
    imu_hz: float = 200.0
    frame_hz: float = 10.0
    stamp_jitter_s: float = 0.004
    gyro_noise: float = 0.003
    gyro_bias: float = 0.004
    accel_noise: float = 0.02
    seed: int = 0

    def __post_init__(self) -> None:
        if self.axis not in (0, 1, 2):
            raise ValueError(f'SynthParams.axis: must be 0, 1 or 2, got {self.axis!r}')
        if self.sign not in (-1, 1):
            raise ValueError(f'SynthParams.sign: must be -1 or +1, got {self.sign!r}')


@dataclass
class _Move:
    t0: float
    t1: float
    theta: np.ndarray            # deg, probe frame
    dx_before: float
    dx_after: float
    target: bool
    corrective_intent: bool
    translation: np.ndarray = field(default_factory=lambda: np.zeros(3))   # m


def _min_jerk(u: np.ndarray) -> np.ndarray:
    u = np.clip(u, 0.0, 1.0)
    return u ** 3 * (10.0 - 15.0 * u + 6.0 * u ** 2)


def _min_jerk_acc(u: np.ndarray) -> np.ndarray:
    u = np.clip(u, 0.0, 1.0)
    return 60.0 * u - 180.0 * u ** 2 + 120.0 * u ** 3


def _plan(p: SynthParams, rng: np.random.Generator) -> list[_Move]:
    moves: list[_Move] = []
    t = float(rng.uniform(*p.still_s))
    dx = float(rng.uniform(-0.2, 0.2))
    while True:
        d = float(rng.uniform(*p.move_s))
        if t + d + p.still_s[0] > p.session_s:
            break
        theta = rng.normal(0.0, p.other_axes_deg, 3)
        target = bool(rng.random() >= p.p_no_target)
        intent = bool(abs(dx) >= p.dead_band and rng.random() < p.p_correct)
        if intent:
            mag = rng.uniform(0.5, 1.1) * abs(dx) / p.plant_per_deg
            theta[p.axis] = p.sign * math.copysign(mag, dx)
        else:
            theta[p.axis] = rng.choice((-1.0, 1.0)) * rng.uniform(*p.random_axis_deg)
        shift = float(rng.normal(0.0, p.translation_dx_sd))
        dx_after = dx - p.sign * p.plant_per_deg * theta[p.axis] + shift
        if abs(dx_after) > 0.22:                       # the operator keeps the target in view
            dx_after = math.copysign(0.22 - (abs(dx_after) - 0.22) % 0.1, dx_after)
            shift = dx_after - (dx - p.sign * p.plant_per_deg * theta[p.axis])
        trans = np.array([shift * 0.264, rng.normal(0.0, 0.003), 0.0])   # m (dx * image width)
        moves.append(_Move(t, t + d, theta, dx, dx_after, target, intent, trans))
        dx = dx_after
        t += d + float(rng.uniform(*p.still_s))
    return moves


def _polar_coords(g: SectorGeometry) -> tuple[np.ndarray, np.ndarray]:
    """Sector-pixel column and row of every polar sample (samples x beams)."""
    th = np.linspace(-g.half_fov_rad, g.half_fov_rad, g.beams)[None, :]
    rr = g.radius_m + np.linspace(0.0, g.depth_m, g.samples)[:, None]
    col = rr * np.sin(th) / g.pixel_m + g.centre_col
    row = (rr * np.cos(th) - g.top_m) / g.pixel_m - 0.5
    return col.astype(np.float32), row.astype(np.float32)


def _texture(g: SectorGeometry, rng: np.random.Generator) -> np.ndarray:
    raw = rng.normal(0.0, 1.0, (g.samples, g.beams * 4))
    tex = gaussian_filter(raw, (3.0, 1.5), mode='wrap')
    return (130.0 + 18.0 * tex / tex.std()).astype(np.float32)


def write_session(bag_dir: Path, truth_path: Path, p: SynthParams, session_seed: int,
                  r_ps: np.ndarray, *, with_frames: bool = True, with_stills: bool = True) -> dict:
    """One synthetic session; returns its truth document (also written to ``truth_path``)."""
    from rus_bag import BagWriter

    rng = np.random.default_rng(session_seed)
    g = SectorGeometry()
    moves = _plan(p, rng) if with_stills else []
    dt = 1.0 / p.imu_hz
    t = np.arange(0.0, p.session_s, dt)
    # Probe orientation and position as piecewise min-jerk moves.
    rot_p = [Rotation.from_euler('xyz', rng.uniform(-20, 20, 3), degrees=True)]
    pos_acc = np.zeros((t.size, 3))
    omega_p = np.zeros((t.size, 3))
    seg = np.zeros(t.size, int) - 1
    s_all = np.zeros(t.size)
    for i, m in enumerate(moves):
        sel = (t >= m.t0) & (t < m.t1)
        seg[sel] = i
        d = m.t1 - m.t0
        u = (t[sel] - m.t0) / d
        s_all[sel] = _min_jerk(u)
        sdot = 30.0 * u ** 2 * (1 - u) ** 2 / d
        omega_p[sel] = np.radians(m.theta)[None, :] * sdot[:, None]
        pos_acc[sel] = m.translation[None, :] * (_min_jerk_acc(u) / d ** 2)[:, None]
    if not with_stills:
        # Continuous motion: sum of sines on every axis, never still.
        omega_p = 0.4 * np.sin(2 * np.pi * np.outer(t, [0.37, 0.51, 0.23]) + [0.0, 1.0, 2.0])
    # Orientation: R_EP(t) = R_EP(start of move) exp(s(t) theta) inside a move (the moves turn
    # about one fixed body axis), constant in a still; vectorized per segment.
    r_ps = Rotation.from_matrix(r_ps)
    r_ps_inv = r_ps.inv()
    if with_stills:
        rotvec = np.zeros((t.size, 3))
        base_idx = np.zeros(t.size, int)
        starts = [rot_p[0]]
        for i, m in enumerate(moves):
            sel = seg == i
            rotvec[sel] = np.radians(m.theta)[None, :] * s_all[sel][:, None]
            after = t >= m.t1
            starts.append(starts[-1] * Rotation.from_rotvec(np.radians(m.theta)))
            base_idx[sel] = i
            base_idx[after] = i + 1
        r_base = Rotation.concatenate(starts)[base_idx]
        r_ep = r_base * Rotation.from_rotvec(rotvec)
    else:
        steps = Rotation.from_rotvec(omega_p * dt)
        r_list = [rot_p[0]]
        for k in range(t.size - 1):
            r_list.append(r_list[-1] * steps[k])
        r_ep = Rotation.concatenate(r_list)
    r_es = r_ep * r_ps                                   # R_ES = R_EP R_PS
    quats = r_es.as_quat()
    gyro_s = r_ps_inv.apply(omega_p)
    bias = rng.normal(0.0, p.gyro_bias, 3)
    gyro_s = gyro_s + bias + rng.normal(0.0, p.gyro_noise, gyro_s.shape)
    g_e = np.array([0.0, 0.0, GRAVITY])
    accel_s = r_es.inv().apply(g_e)
    accel_s += r_ps_inv.apply(pos_acc)                 # translation accel (probe frame ~ body)
    accel_s += rng.normal(0.0, p.accel_noise, accel_s.shape)
    # Image content: dx and texture shift at content time.
    dx_t = np.empty(t.size)
    target_t = np.ones(t.size, bool)
    dx_cur = moves[0].dx_before if moves else 0.0
    for k in range(t.size):
        i = seg[k]
        if i >= 0:
            m = moves[i]
            dx_cur = m.dx_before + s_all[k] * (m.dx_after - m.dx_before)
        else:
            nxt = [m for m in moves if m.t0 > t[k]]
            prev = [m for m in moves if m.t1 <= t[k]]
            dx_cur = nxt[0].dx_before if nxt else (prev[-1].dx_after if prev else dx_cur)
        dx_t[k] = dx_cur
    for m in moves:
        if not m.target:     # no target in view during the still before this move
            prev_end = max([q.t1 for q in moves if q.t1 <= m.t0], default=0.0)
            target_t[(t >= prev_end) & (t < m.t0)] = False
    phase = np.concatenate([[0.0], np.cumsum(np.linalg.norm(omega_p, axis=1) * dt)])[:-1]
    cols_per_rad = 40.0
    tex = _texture(g, rng)
    pcol, prow = _polar_coords(g)
    blob_row, blob_r = 95.0, 18.0
    noise = [rng.normal(0.0, 4.0, (g.samples, g.beams)).astype(np.float32) for _ in range(7)]
    frame_period = 1.0 / p.frame_hz
    stamps = np.arange(p.latency_s + 0.05, p.session_s, frame_period)
    stamps = stamps + rng.uniform(0.0, p.stamp_jitter_s, stamps.size)
    truth_moves = []
    for i, m in enumerate(moves):
        n_chunks = n_chunks_for(m.t1 - m.t0, CHUNK_S, CHUNK_STRIDE_S)
        chunks = []
        for c in range(n_chunks):
            a = m.t0 + c * CHUNK_STRIDE_S
            b = min(a + CHUNK_S, m.t1)
            frac = float(_min_jerk(np.array([(b - m.t0) / (m.t1 - m.t0)]))[0]
                         - _min_jerk(np.array([(a - m.t0) / (m.t1 - m.t0)]))[0])
            chunks.append({'t0_ns': int(round(a * 1e9)), 't1_ns': int(round(b * 1e9)),
                           'theta_deg': [float(v) for v in m.theta * frac]})
        truth_moves.append({
            'index': i, 't0_ns': int(round(m.t0 * 1e9)), 't1_ns': int(round(m.t1 * 1e9)),
            'theta_deg': [float(v) for v in m.theta], 'dx_before': m.dx_before,
            'dx_after': m.dx_after, 'target': bool(m.target),
            'corrective_intent': bool(m.corrective_intent),
            'chunks': chunks})
    t0_ns = 1_700_000_000_000_000_000 + session_seed * 1_000_000_000_000
    bag_dir.parent.mkdir(parents=True, exist_ok=True)
    with BagWriter(bag_dir, compression_level=1) as w:
        w.add_topic(IMU_TOPIC, 'sensor_msgs/msg/Imu')
        w.add_topic(IMAGE_TOPIC, 'sensor_msgs/msg/Image')
        events = [(float(tk), 0, k) for k, tk in enumerate(t)]
        if with_frames:
            events += [(float(s), 1, k) for k, s in enumerate(stamps)]
        events.sort()
        for ts, kind, k in events:
            ns = t0_ns + int(round(ts * 1e9))
            if kind == 0:
                w.write_raw(IMU_TOPIC, 'sensor_msgs/msg/Imu',
                            encode_imu(ns, quats[k], gyro_s[k], accel_s[k]), ns)
            else:
                tc = ts - p.latency_s                       # content time
                kc = min(max(int(round(tc / dt)), 0), t.size - 1)
                shift = phase[kc] * cols_per_rad
                i0 = int(math.floor(shift))
                fr = shift - i0
                base = (1 - fr) * np.roll(tex, -i0, axis=1)[:, :g.beams] \
                    + fr * np.roll(tex, -i0 - 1, axis=1)[:, :g.beams]
                if target_t[kc]:
                    xc = g.centre_col + dx_t[kc] * g.width_px
                    inside = (pcol - xc) ** 2 + (prow - blob_row) ** 2 < blob_r ** 2
                    base = np.where(inside, 18.0, base)
                img = np.clip(base + noise[k % len(noise)], 0, 255).astype(np.uint8)
                w.write_raw(IMAGE_TOPIC, 'sensor_msgs/msg/Image', encode_image(ns, img), ns)
    doc = {'session_seed': session_seed, 't0_ns': t0_ns, 'latency_s': p.latency_s,
           'moves': truth_moves}
    truth_path.parent.mkdir(parents=True, exist_ok=True)
    truth_path.write_text(json.dumps(doc))
    return doc


def write_corpus(out: Path | str, params: SynthParams = SynthParams(), sessions: int = 8, *,
                 no_still_sessions: int = 0, no_frame_sessions: int = 0) -> Path:
    """A corpus of ``sessions`` good sessions (+ optional bad ones) under ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(params.seed)
    r_ps = Rotation.from_euler('xyz', rng.uniform(-180, 180, 3), degrees=True).as_matrix()
    (out / 'mount.yaml').write_text(yaml.safe_dump(
        {'R_PS': [[float(v) for v in row] for row in r_ps]}))
    doc = asdict(params)
    doc.update(sessions=sessions, generator='dataset_tools.synthetic')
    (out / 'corpus.yaml').write_text(yaml.safe_dump(doc))
    n = 0
    for i in range(sessions):
        write_session(out / 'sessions' / f's{i:03d}', out / 'truth' / f's{i:03d}.json', params,
                      params.seed * 1000 + i, r_ps)
        n += 1
    for i in range(no_still_sessions):
        write_session(out / 'sessions' / f'nostill{i}', out / 'truth' / f'nostill{i}.json',
                      params, params.seed * 1000 + 500 + i, r_ps, with_stills=False)
    for i in range(no_frame_sessions):
        write_session(out / 'sessions' / f'noframe{i}', out / 'truth' / f'noframe{i}.json',
                      params, params.seed * 1000 + 700 + i, r_ps, with_frames=False)
    return out
