"""Replay equivalence: one lockstep episode, played from its bag through the live nodes (own
processes, DDS, the bag's clock on /clock), gives the lockstep run's features, DIMC commands and
supervisor output.

The lockstep rig writes the episode once for the module (experiments.blind_test: pose2, DIMC,
Find -> Hold, 25 s of control, ``images=True``: ``us/image_raw`` holds every frame as the
simulator publishes it). bag_player plays it in two ways; the live nodes' outputs come from them
alone and this process records them.

- **Recorded features**
  (``test_lockstep_inputs_replayed_through_the_live_nodes_give_its_commands``): us/features,
  fr5/tcp_pose, force/state, ft/wrench, force/cmd_vz through the live dimc_controller and
  safety_supervisor, at the recorded rate. The features arrive when the rig delivered them (30 ms
  after the frame), so DIMC ticks on the inputs the rig's tick saw, and its commands are compared
  one by one.
- **Raw frames** (``test_lockstep_frames_replayed_through_the_live_chain_give_its_outputs``):
  us/image_raw instead of us/features, through the live us_perception -> dimc_controller ->
  safety_supervisor chain, at half speed (``CHAIN_RATE``): at the recorded rate on a loaded 2-core
  machine perception lost 19 of 350 frames once (segmentation 43 ms a frame instead of 7 ms) and
  the supervisor once saw DIMC's stream lapse past its 0.35 s timeout. Perception's features are
  compared frame by frame. DIMC now ticks when perception answers (a median 5 ms of bag time after
  the frame at half speed, 10 ms at full; 95th percentile 10-60 ms), not at the rig's 50 ms, and
  the replay is open loop: the arm moves as recorded whatever the live node commands. In this
  episode two of DIMC's decisions hang on a few milliseconds: contact (|F| hovers at 0.9-1.0 N
  with +-0.04 N noise for half a second before a tick first reads >= 1 N) and the end of a sweep
  leg (within 0.5 mm of the target). Decided one state period apart, the live sweep starts from
  another pose and runs out of phase with the recorded arm: the DIMC core on the bag's inputs,
  ticking 0-100 ms after each frame in 4 ms steps, gives the rig's Find commands at some offsets
  and 73-75 % of all commands at others. So this test compares DIMC's modes, its switch time and
  its commands outside Find; the Find commands are the first test's.

Stated tolerances. Perception: every recorded frame (matched by header stamp) answered (2 %
may be lost in transport), area, dx and largest-component fraction within ``FEATURE_TOL``
(1e-6), the same ``valid`` (mask present) and ``gate_reason``: the same frame through the same
ONNX model and parameters (measured: identical). DIMC: the same ``dimc/state`` mode sequence,
the Find -> Hold switch within 0.3 s, and each live command matched to the rig's command for the
frame it followed (the rig ticks 50 ms after each frame): 90 % of the pairs in which either side
commands motion within 0.2 deg/s and 0.5 mm/s (a proportional approach to a sweep target moves on
during the 20 ms between the two ticks; Idle's and Hold's zero ticks are left out, or they would
carry the fraction); with raw frames, 90 % of the pairs outside Find within the same. Supervisor:
the same ``safety/state`` (level, reason) sequence from its first OK to the end of the bag, each
change within 0.1 s, after leaving out up to two short stale-input retreats of the live one (a
RETREAT for a ``*_stale`` reason back to the level before within 0.1 s, reported: the replay's
transport, see ``stale_blips``); with recorded features, the image-axis twist it forwards for
each matched command (its last ``safety/cmd_twist`` before the next DIMC tick) within the DIMC
tolerance for 90 % of the moving pairs; in both, the beam-axis speed it forwards (the force
loop's, from the bag) within ``VZ_TOL`` (0.2 mm/s) of the rig's at the same stamp for 95 % of
its outputs.

Measured (2 cores): features identical on 350 of 350 frames; with recorded features 98.4 % of
the 122 moving commands within tolerance (the two others: the contact tick and a sweep leg's
tail) and the same for the forwarded twist, Hold -0.02 s; with raw frames Hold within 0.08 s;
the supervisor OK throughout in both, beam axis 98.4 % (95th pct 0.018 mm/s). A live node
configured unlike the rig fails: DIMC's ``approach_gain_per_s`` 3 instead of 2 leaves 78.7 % of
the moving commands; the supervisor's ``warn_force_n`` 2.8 N gives 220 level changes against the
rig's none. (``hold_gain_per_s`` is not covered by this episode: every Hold tick is in the dead
band.)
"""

from __future__ import annotations

import bisect
import contextlib
import math
import time
from dataclasses import dataclass, field

import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import TwistStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.time import Time

from experiments import blind_test as bt
from rus_bag import BagReader
from rus_interfaces.msg import DimcState, ImageFeatures, SafetyState
from sim_phantom import blind_poses as bp

pytestmark = pytest.mark.graph
ROBOT_FORCE = '/fr5/tcp_pose,/force/state,/ft/wrench,/force/cmd_vz'
REPLAY_RATE = 1.0                          # recorded features: the recorded timing
CHAIN_RATE = 0.5                           # raw frames: half speed (see the module docstring)
DURATION_S = 25.0
HOLD_TOL_NS = 300_000_000
LEVEL_TOL_NS = 100_000_000
MAX_STALE_BLIPS = 2                        # short stale-input retreats of the replay (stale_blips)
FEATURE_TOL = 1e-6
FEATURES_ANSWERED = 0.98
RATE_TOL = (math.radians(0.2), 0.0005)     # rad/s, m/s
VZ_TOL = 0.0002                            # m/s
IMAGE_AXES = [0, 1, 3, 4, 5]               # of (vx, vy, vz, wx, wy, wz): all but the beam axis
LEVELS = {SafetyState.OK: 'OK', SafetyState.WARN: 'WARN', SafetyState.RETREAT: 'RETREAT',
          SafetyState.FAULT: 'FAULT'}
MODES = {DimcState.IDLE: 'Idle', DimcState.FIND: 'Find', DimcState.HOLD: 'Hold'}


def _ns(msg) -> int:
    return Time.from_msg(msg.header.stamp).nanoseconds


def twist_of(m: TwistStamped) -> np.ndarray:
    v, w = m.twist.linear, m.twist.angular
    return np.array([v.x, v.y, v.z, w.x, w.y, w.z])


def features_of(m: ImageFeatures) -> tuple:
    return (m.area, m.dx, m.largest_component_fraction, bool(m.valid), m.gate_reason)


@dataclass
class Streams:
    """One side's outputs, each ``(header stamp ns, value...)`` in stamp order."""

    features: dict = field(default_factory=dict)        # stamp -> features_of
    cmd: list = field(default_factory=list)             # (t, twist)
    mode: list = field(default_factory=list)            # (t, mode)
    safety: list = field(default_factory=list)          # (t, twist)
    levels: list = field(default_factory=list)          # (t, level, reason)

    def sort(self) -> None:
        for seq in (self.cmd, self.mode, self.safety, self.levels):
            seq.sort(key=lambda e: e[0])


@dataclass
class Episode:
    result: bt.EpisodeResult
    rig: Streams
    wall_s: float

    @property
    def start_ns(self) -> int:
        return self.rig.safety[0][0]

    @property
    def end_ns(self) -> int:
        return self.rig.safety[-1][0]


@pytest.fixture(scope='module')
def episode(tmp_path_factory) -> Episode:
    where = tmp_path_factory.mktemp('lockstep_episode')
    t0 = time.monotonic()
    with contextlib.chdir(where):          # MuJoCo writes MUJOCO_LOG.TXT into the cwd
        result = bt.run_episode(bt.EpisodeSpec(0, bp.to_dict(bp.get('pose2')), 'dimc',
                                               DURATION_S, str(where / 'episode'),
                                               frames=False, images=True))
    assert result.score['success'], result.score       # Find -> Hold happened in the episode
    rig = Streams()
    with BagReader(result.bag) as r:
        for m in r.messages(['/us/features', '/dimc/cmd_twist', '/dimc/state',
                             '/safety/cmd_twist', '/safety/state']):
            msg = m.message()
            t = _ns(msg)
            if m.topic == '/us/features':
                rig.features[t] = features_of(msg)
            elif m.topic == '/dimc/cmd_twist':
                rig.cmd.append((t, twist_of(msg)))
            elif m.topic == '/dimc/state':
                rig.mode.append((t, msg.mode))
            elif m.topic == '/safety/cmd_twist':
                rig.safety.append((t, twist_of(msg)))
            else:
                rig.levels.append((t, msg.level, msg.reason))
    rig.sort()
    return Episode(result, rig, time.monotonic() - t0)


def _reliable(depth: int, latched: bool = False) -> QoSProfile:
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched
                      else DurabilityPolicy.VOLATILE)


def replay(ep: Episode, start_stack, spin, nodes: list[str], played: str, rate: float,
           overrides: list[str]) -> tuple[Streams, object]:
    """Play ``played`` from the episode's bag (and /clock) through ``nodes``; what they publish."""
    node = rclpy.create_node('replay_probe')
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    live = Streams()
    node.create_subscription(ImageFeatures, 'us/features',
                             lambda m: live.features.setdefault(_ns(m), features_of(m)),
                             _reliable(50))
    node.create_subscription(TwistStamped, 'dimc/cmd_twist',
                             lambda m: live.cmd.append((_ns(m), twist_of(m))), _reliable(50))
    node.create_subscription(DimcState, 'dimc/state',
                             lambda m: live.mode.append((_ns(m), m.mode)), _reliable(50))
    node.create_subscription(TwistStamped, 'safety/cmd_twist',
                             lambda m: live.safety.append((_ns(m), twist_of(m))), _reliable(200))
    node.create_subscription(SafetyState, 'safety/state',
                             lambda m: live.levels.append((_ns(m), m.level, m.reason)),
                             _reliable(200, latched=True))
    args = [*nodes, 'bag_player', '--until', 'bag_player']
    for n in nodes:
        args += ['-p', f'{n}:use_sim_time:=true']
    args += ['-p', f'bag_player:bag:={ep.result.bag}', '-p', 'bag_player:clock:=true',
             '-p', f'bag_player:rate:={rate}', '-p', f'bag_player:topics:={played}',
             '-p', 'bag_player:wait_for_subscribers:=5', '-p', 'bag_player:delay_s:=2.0']
    for o in overrides:
        args += ['-p', o]
    stack = start_stack(*args)
    total_s = (ep.end_ns - ep.start_ns) * 1e-9 / rate
    try:
        assert spin(ex, lambda: stack.proc.poll() is not None, total_s + 90.0), \
            ''.join(stack.stderr)[-3000:]
        spin(ex, lambda: False, 0.5)
    finally:
        node.destroy_node()
    assert stack.proc.returncode == 0, ''.join(stack.stderr)[-3000:]
    live.sort()
    return live, stack


# --- comparisons -------------------------------------------------------------------------------

def changes(seq: list[tuple]) -> list[tuple]:
    """The entries of ``(t, value...)`` whose value differs from the one before."""
    out: list[tuple] = []
    for e in seq:
        if not out or out[-1][1:] != e[1:]:
            out.append(e)
    return out


def rate_ok(e: np.ndarray) -> np.ndarray:
    """Per row of |error| over IMAGE_AXES (vx, vy, wx, wy, wz): within RATE_TOL."""
    return (e[:, 2:] <= RATE_TOL[0]).all(axis=1) & (e[:, :2] <= RATE_TOL[1]).all(axis=1)


def _pct(e: np.ndarray) -> str:
    return (f'95th pct |error| {np.degrees(np.percentile(e[:, 2:], 95)):.3f} deg/s, '
            f'{1e3 * np.percentile(e[:, :2], 95):.3f} mm/s')


def check_features(ep: Episode, live: Streams, log) -> str:
    rig = ep.rig.features
    common = sorted(set(rig) & set(live.features))
    lost = sorted(set(rig) - set(live.features))
    assert len(common) >= FEATURES_ANSWERED * len(rig), \
        (f'perception answered {len(common)} of the {len(rig)} recorded frames; first lost '
         f'(stamp ns): {lost[:5]}; perception log: {log[-1500:]}')
    d = np.array([[abs(rig[t][i] - live.features[t][i]) for i in range(3)] for t in common])
    flags = [(t, rig[t][3:], live.features[t][3:]) for t in common
             if rig[t][3:] != live.features[t][3:]]
    assert not flags, \
        f'valid/gate_reason differ on {len(flags)} frames: (stamp, rig, live) {flags[:5]}'
    worst = [common[int(k)] for k in np.argmax(d, axis=0)]
    assert d.max() <= FEATURE_TOL, \
        (f'features differ by more than {FEATURE_TOL:g}: max |d| (area, dx, largest fraction) '
         f'{d.max(axis=0)}; rig {[rig[t][:3] for t in worst]}, live '
         f'{[live.features[t][:3] for t in worst]}')
    return (f'perception answered {len(common)} of {len(rig)} frames: max |d area| '
            f'{d[:, 0].max():.1e}, |d dx| {d[:, 1].max():.1e}, |d largest fraction| '
            f'{d[:, 2].max():.1e}, valid and gate_reason equal')


def check_modes(ep: Episode, live: Streams) -> str:
    def names(seq):
        return [MODES.get(m, str(m)) for _, m in changes(seq)]
    assert names(live.mode) == names(ep.rig.mode), \
        f'DIMC modes differ: live {names(live.mode)}, rig {names(ep.rig.mode)}'

    def first_hold(seq):
        return next(t for t, m in seq if m == DimcState.HOLD)
    dt = first_hold(live.mode) - first_hold(ep.rig.mode)
    assert abs(dt) <= HOLD_TOL_NS, \
        f"DIMC's Find -> Hold {dt * 1e-9:+.2f} s from the rig's (tolerance 0.3 s)"
    return f'modes {" -> ".join(names(live.mode))}, Hold {dt * 1e-9:+.2f} s'


def pair_commands(ep: Episode, live: Streams) -> list[tuple[int, int]]:
    """(live index, rig index): each live command and the rig's for the frame it followed (the
    rig's first tick after the newest frame stamped at or before the live tick)."""
    frames = sorted(ep.rig.features)
    rig_t = [t for t, _ in ep.rig.cmd]
    pairs = []
    for i, (t, _) in enumerate(live.cmd):
        f = bisect.bisect_right(frames, t)
        if not f:
            continue
        k = bisect.bisect_right(rig_t, frames[f - 1])
        if k < len(rig_t) and (f == len(frames) or rig_t[k] < frames[f]):
            pairs.append((i, k))
    assert len(pairs) >= 0.8 * len(ep.rig.cmd), \
        (f"{len(pairs)} live DIMC commands matched to the rig's {len(ep.rig.cmd)} ticks "
         f'({len(live.cmd)} live)')
    return pairs


def tick_offsets_ms(ep: Episode, live: Streams) -> np.ndarray:
    frames = sorted(ep.rig.features)
    out = []
    for t, _ in live.cmd:
        f = bisect.bisect_right(frames, t)
        if f:
            out.append((t - frames[f - 1]) * 1e-6)
    return np.array(out)


def check_commands(ep: Episode, live: Streams, pairs, select, what: str) -> str:
    e = np.array([np.abs(live.cmd[i][1] - ep.rig.cmd[k][1])[IMAGE_AXES] for i, k in pairs
                  if select(i, k)])
    assert len(e), f'no {what} to compare'
    ok = rate_ok(e)
    assert ok.mean() >= 0.9, \
        (f'{100 * ok.mean():.1f} % of the {len(e)} {what} within '
         f'{math.degrees(RATE_TOL[0]):g} deg/s and {1e3 * RATE_TOL[1]:g} mm/s of the '
         f"rig's (need 90 %); {_pct(e)}")
    return f'{100 * ok.mean():.1f} % of {len(e)} {what} within tolerance, {_pct(e)}'


def _last_before(seq: list, lo: int, hi: int | None):
    """The value of the last ``(t, value)`` with lo <= t < hi (``hi`` None: no bound)."""
    k = bisect.bisect_left(seq, hi, key=lambda e: e[0]) if hi is not None else len(seq)
    return seq[k - 1][1] if k > 0 and seq[k - 1][0] >= lo else None


def stale_blips(seq: list[tuple]) -> tuple[list[tuple], list[tuple]]:
    """``seq`` (level changes) without its short stale-input retreats, and those retreats: a
    RETREAT for a ``*_stale`` reason that is back to the level before it within ``LEVEL_TOL_NS``.
    The replay's transport makes them (bag_player, /clock and the data on separate DDS readers, on
    a loaded machine: one 10 ms ``wrench_stale`` at 0.50 s in 1 of about 30 CI runs); the rig,
    stepping the same core on its own clock, cannot."""
    kept: list[tuple] = []
    blips: list[tuple] = []
    n = 0
    while n < len(seq):
        e, nxt = seq[n], seq[n + 1] if n + 1 < len(seq) else None
        if (e[1] == SafetyState.RETREAT and e[2].endswith('_stale') and kept and nxt is not None
                and nxt[1:] == kept[-1][1:] and nxt[0] - e[0] <= LEVEL_TOL_NS):
            blips.append((e, nxt))                 # the retreat and its return, both left out
            n += 2
        else:
            kept.append(e)
            n += 1
    return kept, blips


def check_levels(ep: Episode, live: Streams) -> tuple[str, int]:
    def from_first_ok(seq):
        ch = changes([s for s in seq if s[0] <= ep.end_ns])
        k = next((n for n, s in enumerate(ch) if s[1] == SafetyState.OK), len(ch))
        return ch[k:]

    def text(seq):
        shown = ', '.join(f'{(t - ep.start_ns) * 1e-9:.2f} s {LEVELS.get(lv, lv)}'
                          f'{" " + r if r else ""}' for t, lv, r in seq[:6])
        return f'[{shown}{", ..." if len(seq) > 6 else ""}] ({len(seq)} changes)'
    lv_live, lv_rig = from_first_ok(live.levels), from_first_ok(ep.rig.levels)
    lv_live, blips = stale_blips(lv_live)
    assert len(blips) <= MAX_STALE_BLIPS, \
        (f'{len(blips)} short stale-input retreats of the live supervisor (at most '
         f'{MAX_STALE_BLIPS}): {[(round((a[0] - ep.start_ns) * 1e-9, 2), a[2]) for a, _ in blips]}')
    assert lv_live and lv_live[0][0] - ep.start_ns <= 1_000_000_000, \
        f"the live supervisor was not OK within 1 s of the bag's start: {changes(live.levels)}"
    if [s[1:] for s in lv_live] != [s[1:] for s in lv_rig]:
        ct = np.array([t for t, _ in live.cmd if ep.start_ns <= t <= ep.end_ns])
        gap = int(np.argmax(np.diff(ct))) if len(ct) > 1 else 0
        gaps = (f'; the longest gap between live DIMC commands: {np.diff(ct)[gap] * 1e-9:.2f} s '
                f'after {(ct[gap] - ep.start_ns) * 1e-9:.2f} s') if len(ct) > 1 else ''
        raise AssertionError(f'supervisor levels differ: live {text(lv_live)}, rig '
                             f'{text(lv_rig)}{gaps}')
    late = [(a[0] - b[0]) * 1e-9 for a, b in zip(lv_live[1:], lv_rig[1:], strict=True)
            if abs(a[0] - b[0]) > LEVEL_TOL_NS]
    assert not late, f"supervisor level changes off the rig's by {late} s"
    blipped = (f'; {len(blips)} short stale-input retreats left out: '
               + ', '.join(f'{(a[0] - ep.start_ns) * 1e-9:.2f} s {a[2]} '
                           f'{(b[0] - a[0]) * 1e-6:.0f} ms' for a, b in blips)) if blips else ''
    return f'supervisor levels {text(lv_live)}{blipped}', lv_live[0][0]


def check_vz(ep: Episode, live: Streams, ok_ns: int) -> str:
    rs_t = [t for t, _ in ep.rig.safety]
    d = []
    for t, v in live.safety:
        if ok_ns <= t <= ep.end_ns:
            k = bisect.bisect_right(rs_t, t)
            if k:
                d.append(abs(v[2] - ep.rig.safety[k - 1][1][2]))
    d = np.array(d)
    assert len(d) >= 0.5 * len(rs_t), \
        f"{len(d)} live supervisor outputs received for the rig's {len(rs_t)}"
    ok = (d <= VZ_TOL).mean()
    assert ok >= 0.95, \
        (f'{100 * ok:.1f} % of the {len(d)} forwarded beam-axis speeds within '
         f"{1e3 * VZ_TOL:g} mm/s of the rig's (need 95 %); 95th pct "
         f'{1e3 * np.percentile(d, 95):.3f} mm/s')
    return (f'beam axis {100 * ok:.1f} % of {len(d)} within {1e3 * VZ_TOL:g} mm/s (95th pct '
            f'{1e3 * np.percentile(d, 95):.3f} mm/s)')


def check_forwarded(ep: Episode, live: Streams, pairs, select) -> str:
    """The image-axis twist the supervisor forwards for each matched DIMC command."""
    fwd = []
    chosen = [(i, k) for i, k in pairs if select(i, k)]
    for i, k in chosen:
        hi = live.cmd[i + 1][0] if i + 1 < len(live.cmd) else None
        a = _last_before(live.safety, live.cmd[i][0], hi)
        hi = ep.rig.cmd[k + 1][0] if k + 1 < len(ep.rig.cmd) else None
        b = _last_before(ep.rig.safety, ep.rig.cmd[k][0], hi)
        if a is not None and b is not None:
            fwd.append(np.abs(a - b)[IMAGE_AXES])
    assert len(fwd) >= 0.8 * len(chosen), (len(fwd), len(chosen), len(live.safety))
    e = np.array(fwd)
    ok = rate_ok(e)
    assert ok.mean() >= 0.9, \
        (f'{100 * ok.mean():.1f} % of the {len(e)} forwarded image-axis twists within '
         f'{math.degrees(RATE_TOL[0]):g} deg/s and {1e3 * RATE_TOL[1]:g} mm/s of the '
         f"rig's (need 90 %); {_pct(e)}")
    return f'forwarded image axes {100 * ok.mean():.1f} % of {len(e)} within tolerance'


def _moving(ep: Episode, live: Streams):
    return lambda i, k: bool(np.abs(live.cmd[i][1]).max() > 0.0
                             or np.abs(ep.rig.cmd[k][1]).max() > 0.0)


# --- the tests ---------------------------------------------------------------------------------

@pytest.mark.timeout(420)
def test_lockstep_inputs_replayed_through_the_live_nodes_give_its_commands(
        episode, start_stack, rclpy_context, spin):
    t0 = time.monotonic()
    live, _ = replay(episode, start_stack, spin, ['dimc_controller', 'safety_supervisor'],
                     f'/us/features,{ROBOT_FORCE}', REPLAY_RATE, [])
    report = [check_modes(episode, live)]
    pairs = pair_commands(episode, live)
    offsets = tick_offsets_ms(episode, live)
    report.append(f'DIMC ticks {np.median(offsets):.0f} ms after the frame (median; 95th pct '
                  f'{np.percentile(offsets, 95):.0f} ms), {len(pairs)} of {len(live.cmd)} live '
                  f'commands matched to {len(episode.rig.cmd)} rig ticks')
    moving = _moving(episode, live)
    report.append(check_commands(episode, live, pairs, moving, 'moving commands'))
    text, ok_ns = check_levels(episode, live)
    report.append(text)
    report.append(check_forwarded(episode, live, pairs, moving))
    report.append(check_vz(episode, live, ok_ns))
    print('\nreplay (recorded features): ' + '; '.join(report)
          + f'; wall {time.monotonic() - t0:.0f} s (+ episode {episode.wall_s:.0f} s)')


@pytest.mark.timeout(420)
def test_lockstep_frames_replayed_through_the_live_chain_give_its_outputs(
        episode, start_stack, rclpy_context, spin):
    t0 = time.monotonic()
    live, stack = replay(episode, start_stack, spin,
                         ['us_perception', 'dimc_controller', 'safety_supervisor'],
                         f'/us/image_raw,{ROBOT_FORCE}', CHAIN_RATE,
                         ['us_perception:publish_images:=false'])
    report = [check_features(episode, live, stack.log('us_perception'))]
    report.append(check_modes(episode, live))
    pairs = pair_commands(episode, live)
    offsets = tick_offsets_ms(episode, live)
    report.append(f'DIMC ticks {np.median(offsets):.0f} ms after the frame (median; 95th pct '
                  f'{np.percentile(offsets, 95):.0f} ms)')
    rig_mode = dict(episode.rig.mode)

    def outside_find(i: int, k: int) -> bool:
        return rig_mode.get(episode.rig.cmd[k][0]) != DimcState.FIND
    report.append(check_commands(episode, live, pairs, outside_find, 'commands outside Find'))
    text, ok_ns = check_levels(episode, live)
    report.append(text)
    report.append(check_vz(episode, live, ok_ns))
    print('\nreplay (raw frames): ' + '; '.join(report)
          + f'; wall {time.monotonic() - t0:.0f} s')
