"""The freehand demonstration generator: scenarios, session bags, timing, operator behaviour, IMU.

One small corpus per scenario (3 sessions) is generated once per module; everything else reads it.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.spatial.transform import Rotation

from rus_bag import read_bag
from sim_datasets.demos import (
    DemoConfig,
    DemoConfigError,
    generate_corpus,
    load_scenario,
    n_chunks,
    simulate_session,
)
from sim_datasets.demos.params import SCENARIO_DIR, OperatorParams
from sim_datasets.demos.trajectory import profile

SCENARIOS = ('demo_paper', 'demo_flipped', 'demo_yaw')
N_SESSIONS = 3


@pytest.fixture(scope='module')
def corpora(tmp_path_factory) -> dict[str, tuple[DemoConfig, Path, dict]]:
    out = {}
    for name in SCENARIOS:
        cfg = load_scenario(name, sessions=N_SESSIONS)
        path = tmp_path_factory.mktemp(name)
        summary = generate_corpus(cfg, path, workers=2 if name == 'demo_paper' else 1)
        out[name] = (cfg, path, summary)
    return out


def _truths(path: Path) -> list[dict]:
    return [json.loads(p.read_text()) for p in sorted((path / 'truth').glob('*.json'))]


def _bag(path: Path, session: str) -> dict[str, list]:
    msgs: dict[str, list] = {'/sonologger/imu': [], '/us/image_raw': []}
    for m in read_bag(path / 'sessions' / session):
        msgs[m.topic].append((m.log_time_ns, m.message()))
    return msgs


# --- configuration ------------------------------------------------------------------------------

def test_scenarios_load_and_differ():
    cfgs = [load_scenario(p.stem) for p in sorted(SCENARIO_DIR.glob('demo_*.yaml'))]
    assert {c.name for c in cfgs} >= set(SCENARIOS)
    truths = {(c.operator.corrective_axis, c.operator.sign, c.operator.dead_band,
               c.timing.latency_ms) for c in cfgs}
    assert len(truths) == len(cfgs)
    paper = load_scenario('demo_paper')
    assert paper.sessions == 268 and paper.operator.corrective_axis == 'theta_y'
    assert paper.operator.dead_band == 0.03      # the sign: test_demonstrated_sign_is_the_robots
    assert paper.timing.latency_ms == 200.0
    assert DemoConfig.from_dict(paper.to_dict()) == paper


@pytest.mark.parametrize('doc, match', [
    ({'operator': {'sign': 0}}, 'sign'),
    ({'operator': {'corrective_axis': 'theta_w'}}, 'corrective_axis'),
    ({'operator': {'bogus': 1}}, 'unknown keys'),
    ({'mount': {'axes': ['+x', '+y', '-z']}}, 'proper rotation'),
    ({'operator': {'move_durations': [{'weight': 1, 'lo_s': 0.1, 'hi_s': 9.0}]}}, '0.15, 8'),
])
def test_bad_config_is_rejected(doc, match):
    with pytest.raises(DemoConfigError, match=match):
        DemoConfig.from_dict(doc)


def test_mount_is_a_rotation_not_identity():
    R = load_scenario('demo_paper').mount.R_PS()
    assert np.allclose(R @ R.T, np.eye(3), atol=1e-12) and np.linalg.det(R) > 0.999
    assert np.linalg.norm(R - np.eye(3)) > 1.0


def test_profile_and_chunk_rule():
    u = np.linspace(0.0, 1.0, 1001)
    s = profile(u, 0.12)
    assert s[0] == 0.0 and abs(s[-1] - 1.0) < 1e-12 and np.all(np.diff(s) >= 0.0)
    assert n_chunks(1_600_000_000) == 1 and n_chunks(1_600_000_001) == 2
    assert n_chunks(2_000_000_000) == 2 and n_chunks(2_000_000_001) == 3
    assert n_chunks(150_000_000) == 1 and n_chunks(3_300_000_000) == 6


# --- corpus layout and bags ---------------------------------------------------------------------

@pytest.mark.parametrize('name', SCENARIOS)
def test_layout_and_counts(corpora, name):
    cfg, path, summary = corpora[name]
    doc = yaml.safe_load((path / 'corpus.yaml').read_text())
    ids = [f'session_{i:04d}' for i in range(N_SESSIONS)]
    assert doc['session_ids'] == ids
    assert DemoConfig.from_dict(doc['scenario']) == cfg
    assert sorted(p.name for p in (path / 'sessions').iterdir()) == ids
    mount = np.asarray(yaml.safe_load((path / 'mount.yaml').read_text())['R_PS'])
    assert np.allclose(mount, cfg.mount.R_PS())
    truths = _truths(path)
    c = doc['counts']
    assert c['sessions'] == N_SESSIONS
    assert c['frames'] == sum(len(t['frames']) for t in truths)
    assert c['moves'] == sum(len(t['moves']) for t in truths)
    assert c['chunks'] == sum(m['n_chunks'] for t in truths for m in t['moves'])


@pytest.mark.parametrize('name', SCENARIOS)
def test_bag_topics_and_rates(corpora, name):
    cfg, path, _ = corpora[name]
    truth = _truths(path)[0]
    msgs = _bag(path, 'session_0000')
    imu, img = msgs['/sonologger/imu'], msgs['/us/image_raw']
    assert len(img) == len(truth['frames'])
    t_imu = np.array([t for t, _ in imu])
    assert np.all(np.diff(t_imu) == 5_000_000)                       # 200 Hz
    t_img = np.array([t for t, _ in img])
    period = np.diff(t_img) / 1e6
    assert abs(period.mean() - 100.0) < 1.0 and np.all(np.abs(period - 100.0) < 10.0)
    assert [f['stamp_ns'] for f in truth['frames']] == t_img.tolist()
    m = img[5][1]
    assert (m.height, m.width, m.step, m.encoding, m.header.frame_id) == \
        (512, 128, 128, 'mono8', 'probe')
    assert m.header.stamp.sec * 10**9 + m.header.stamp.nanosec == img[5][0]
    q = imu[10][1]
    assert q.header.frame_id == 'sonologger_imu'
    assert q.header.stamp.sec * 10**9 + q.header.stamp.nanosec == imu[10][0]
    quat = np.array([q.orientation.w, q.orientation.x, q.orientation.y, q.orientation.z])
    assert abs(np.linalg.norm(quat) - 1.0) < 1e-6
    # At rest the accelerometer reads +g along the sensor's "up": the probe's -z axis.
    acc = np.array([[a.linear_acceleration.x, a.linear_acceleration.y,
                     a.linear_acceleration.z] for _, a in imu[:50]]).mean(axis=0)
    up_probe = cfg.mount.R_PS() @ (acc / np.linalg.norm(acc))
    assert up_probe[2] < -0.95
    assert truth['t0_ns'] <= t_imu[0] and t_imu[-1] <= truth['t_end_ns']


# --- timing: moves, stills, latency -----------------------------------------------------------

@pytest.mark.parametrize('name', SCENARIOS)
def test_moves_and_stills_obey_durations(corpora, name):
    cfg, path, _ = corpora[name]
    op = cfg.operator
    for t in _truths(path):
        moves = t['moves']
        assert op.moves_per_session[0] <= len(moves) <= op.moves_per_session[1]
        for a, b in zip(moves[:-1], moves[1:], strict=True):
            still = (b['t_start_ns'] - a['t_end_ns']) / 1e9
            assert op.still_min_s - 1e-9 <= still <= op.still_max_s + 1e-9
        first = (moves[0]['t_start_ns'] - t['t0_ns']) / 1e9
        assert op.first_still_s[0] - 1e-9 <= first <= op.first_still_s[1] + 1e-9
        for m in moves:
            assert 0.15 <= m['duration_s'] <= 8.0
            assert any(d.lo_s - 1e-9 <= m['duration_s'] <= d.hi_s + 1e-9
                       for d in op.move_durations)
            over = m['duration_s'] - 1.6
            assert m['n_chunks'] == (1 if over <= 1e-9 else 1 + math.ceil(over / 0.4 - 1e-9))


@pytest.mark.parametrize('name', SCENARIOS)
def test_frame_content_lags_imu_by_the_latency(corpora, name):
    """Image change (from the bag's frames) starts and stops one latency after the probe's
    motion (the IMU's moves): no frame changes before start + latency, and the change has begun
    within a frame period and the slow start of the velocity ramp (150 ms); it stops
    by end + latency + one period (and not before the ramp's slow end, 250 ms)."""
    cfg, path, _ = corpora[name]
    lat = cfg.timing.latency_ms * 1e6
    period = cfg.timing.frame_period_ms * 1e6
    checked = 0
    for k, t in enumerate(_truths(path)):
        img = _bag(path, f'session_{k:04d}')['/us/image_raw']
        stamps = np.array([s for s, _ in img])
        frames = np.stack([np.frombuffer(bytes(m.data), np.uint8) for _, m in img])
        changed = np.r_[False, np.abs(np.diff(frames.astype(np.int16), axis=0)).mean(
            axis=1) > 5.0]
        for m in t['moves']:
            after = np.flatnonzero(changed & (stamps > m['t_start_ns']))
            first = stamps[after[0]]
            assert m['t_start_ns'] + lat < first <= m['t_start_ns'] + lat + period + 150e6
            before = np.flatnonzero(changed & (stamps < m['t_end_ns'] + lat + period + 150e6))
            last = stamps[before[-1]]
            assert m['t_end_ns'] + lat - 250e6 < last <= m['t_end_ns'] + lat + period
            checked += 1
    assert checked >= 3 * cfg.operator.moves_per_session[0]


def test_frame_content_is_the_pose_at_stamp_minus_latency(corpora):
    cfg, path, _ = corpora['demo_paper']
    t = _truths(path)[0]
    assert t['latency_ns'] == 200_000_000
    for f in t['frames']:
        assert f['stamp_ns'] - f['content_ns'] == t['latency_ns']


# --- behaviour ----------------------------------------------------------------------------------

@pytest.mark.parametrize('name', SCENARIOS)
def test_corrective_moves_follow_the_model(corpora, name):
    cfg, path, _ = corpora[name]
    op = cfg.operator
    ax = op.axis_index
    moves = [m for t in _truths(path) for m in t['moves']]
    assert {m['axis'] for m in moves} == {op.corrective_axis}
    n_corr = 0
    for m in moves:
        if m['intent'] == 'search':
            assert m['dx_perceived'] is None
            continue
        if abs(m['dx_perceived']) <= op.dead_band:
            assert m['intent'] == 'random'              # nothing is corrective inside the band
        if m['intent'] == 'corrective':
            n_corr += 1
            assert abs(m['dx_perceived']) > op.dead_band
            # the demonstrated sign about the chosen axis ...
            assert np.sign(m['commanded_rotvec_deg'][ax]) == op.sign * np.sign(m['dx_perceived']) \
                or abs(m['commanded_rotvec_deg'][ax]) < (3.0 * op.correction_noise_cv
                                                         * op.correction_fraction[1]
                                                         * abs(m['dx_perceived'])
                                                         / op.gain_per_deg)
            # ... and the image does get better
            if m['dx_post'] is not None and abs(m['dx_pre']) > 0.05:
                assert abs(m['dx_post']) < abs(m['dx_pre'])
    assert n_corr >= 3


def _plant_per_deg(pivot_height_m: float, depth_m: float = 0.056) -> float:
    """d dx / d theta_y (per degree) of the synthesizer's image, the lumen under the face at
    ``depth_m``, for the probe turned +-3 deg about a point ``pivot_height_m`` above its face
    (0: the robot's rotation about the TCP), by the generator's own trajectory and perception."""
    from sim_datasets.demos.session import BASE_R, _perception
    from sim_datasets.demos.trajectory import Move, Trajectory, Tremor
    from sim_phantom.ultrasound import BModeSynthesizer, ConvexProbe, UsScene
    from sim_phantom.world import lumen_radii_m
    percept = _perception()
    synth = BModeSynthesizer(ConvexProbe(), seed=1)
    still = Tremor(np.zeros((1, 3)), np.ones((1, 3)), np.zeros((1, 3)))
    dx = []
    for th in (-3.0, 3.0):
        traj = Trajectory(BASE_R, np.zeros(3), pivot_height_m, 0.12, still)
        traj.append(Move(0, 1_000_000_000, (0.0, th, 0.0), (0.0, 0.0, 0.0)))
        R, p = traj.nominal(np.array([2_000_000_000]))
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R[0], p[0]
        f = synth.render(UsScene(T, 0.0, np.array([0.0, 0.0, -depth_m]),
                                 lumen_radii_m(150.0, (1.3, 1.0, 0.9)), 2.5, 0), 0)
        dx.append(percept(f.mask, f.coupling, f.coupled)['dx'])
    return (dx[1] - dx[0]) / 6.0


def test_demonstrated_sign_is_the_robots():
    """The robot turns the probe about its face: +theta_y tilts the beam to +x and the lumen goes
    to -dx, so its corrective sign is +1 (the DIMC refuses demonstrations of the other sign).
    demo_paper's operator (and the default) has that sign, and its own pivot makes its rotations
    physically corrective with about its gain_per_deg; demo_flipped is the opposite operator,
    also physically consistent (a pivot below the lumen)."""
    robot = _plant_per_deg(0.0)
    assert robot == pytest.approx(-0.0037, abs=0.0004)
    robot_sign = -int(np.sign(robot))
    paper, flipped = load_scenario('demo_paper').operator, load_scenario('demo_flipped').operator
    assert paper.sign == OperatorParams().sign == robot_sign
    assert paper.pivot_height_m == OperatorParams().pivot_height_m >= 0.0
    assert flipped.sign == -robot_sign
    for op in (paper, flipped):
        assert op.corrective_axis == 'theta_y'
        g = _plant_per_deg(op.pivot_height_m)
        assert -int(np.sign(g)) == op.sign
        assert abs(g) == pytest.approx(op.gain_per_deg, rel=0.1)


def test_corrective_probability_curve():
    op = load_scenario('demo_paper').operator
    assert op.p_corrective(0.0) == 0.0 and op.p_corrective(op.dead_band) == 0.0
    ps = [op.p_corrective(x) for x in np.linspace(0.031, 0.3, 50)]
    assert np.all(np.diff(ps) > 0.0)
    # sign-match fraction 0.5 + 0.5 P: chance in the band, ~92 % from |dx| = 0.10
    assert 0.90 <= 0.5 + 0.5 * op.p_corrective(0.10) <= 0.94


def test_corrective_fraction_statistically():
    """The operator's decisions on many perceived offsets (the decision rule alone, seeded):
    intent frequency per |dx| bin matches P(|dx|) within binomial error."""
    op = load_scenario('demo_paper').operator
    rng = np.random.default_rng(0)
    dx = rng.uniform(0.0, 0.2, 20000)
    corr = rng.random(dx.size) < np.array([op.p_corrective(x) for x in dx])
    for lo, hi in ((0.0, 0.03), (0.03, 0.06), (0.06, 0.10), (0.10, 0.2)):
        sel = (dx >= lo) & (dx < hi)
        p = np.mean([op.p_corrective(x) for x in dx[sel]])
        assert abs(corr[sel].mean() - p) < 4.0 * math.sqrt(max(p * (1 - p), 1e-4) / sel.sum())


@pytest.mark.parametrize('name', SCENARIOS)
def test_only_the_corrective_axis_carries_the_sign(corpora, name):
    cfg, path, summary = corpora[name]
    op = cfg.operator
    moves = [m for t in _truths(path) for m in t['moves']
             if m['intent'] == 'corrective' and m['dx_pre'] is not None]
    th = np.array([m['rotvec_deg'] for m in moves])
    dx = np.array([m['dx_pre'] for m in moves])
    prod = np.sign(th[:, op.axis_index]) * np.sign(dx) * op.sign
    assert np.mean(prod > 0) >= 0.75
    rho = summary['spearman_move']
    assert np.sign(rho[op.corrective_axis]) == op.sign


# --- IMU ----------------------------------------------------------------------------------------

def test_fused_orientation_gives_the_true_rotations_through_R_PS(corpora):
    """Eq. (1) on the bag's fused quaternions reproduces each move's true probe-frame rotation."""
    cfg, path, _ = corpora['demo_paper']
    R_PS = cfg.mount.R_PS()
    t = _truths(path)[0]
    imu = _bag(path, 'session_0000')['/sonologger/imu']
    t_imu = np.array([s for s, _ in imu])
    q = np.array([[m.orientation.x, m.orientation.y, m.orientation.z, m.orientation.w]
                  for _, m in imu])
    R_ES = Rotation.from_quat(q).as_matrix()
    errs = []
    for m in t['moves']:
        a = np.searchsorted(t_imu, m['t_start_ns'])
        b = np.searchsorted(t_imu, m['t_end_ns'])
        label = Rotation.from_matrix(R_PS @ R_ES[a].T @ R_ES[b] @ R_PS.T).as_rotvec(degrees=True)
        errs.append(np.linalg.norm(label - np.asarray(m['rotvec_deg'])))
    assert np.median(errs) < 1.0 and max(errs) < 2.5, np.round(errs, 2)


# --- determinism --------------------------------------------------------------------------------

def test_sessions_are_deterministic_and_independent(corpora):
    cfg, path, _ = corpora['demo_paper']
    again = simulate_session(cfg, 1)
    stored = json.loads((path / 'truth' / 'session_0001.json').read_text())
    assert json.loads(json.dumps(again.truth)) == stored
    frames = [m.data for m in (b.message() for b in read_bag(
        path / 'sessions' / 'session_0001', topics=['us/image_raw']))]
    assert bytes(frames[7]) == again.frames[7].tobytes()
    other = simulate_session(DemoConfig.from_dict({**cfg.to_dict(), 'seed': 5}), 1)
    assert other.truth['moves'] != stored['moves']


def test_chunk_rule_is_the_generators():
    """The analysis counts chunks by the generator's rule (written twice: the analysis may not
    import the simulator)."""
    from dataset_tools.segmentation import n_chunks_for
    from sim_datasets.demos import n_chunks
    for ms in sorted({*range(150, 8001, 7), 1600, 1601, 2000, 2001, 2400, 3200, 3201}):
        assert n_chunks_for(ms / 1e3) == n_chunks(ms * 1_000_000), ms
