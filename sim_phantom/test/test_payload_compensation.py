"""The probe's gravity compensation against the MuJoCo world, served by the FR5 emulator over real
sockets: ``fr5_payload_identify`` finds the model's probe mass and centre of mass, and with the
shipped compensation (config/fr5_bridge.yaml) the bridge's session keeps |F| of a probe tilted
+-20 deg about each of its axes in the air under 0.1 N, where the tared reading alone shows
the weight moving between the sensor's axes.

The world runs in real time as in phantom_sim (``RealtimeRunner``). The arm is moved with the
controller's blocking MoveJ; the F/T frames are the bridge's own (``StateLink``), each
compensated with its own TCP orientation by :class:`fr5_bridge.session.BridgeSession`, as the
bridge node publishes them. Means over 12 frames (0.1 s) average the sensor's 0.022 N noise.
"""

from __future__ import annotations

import math
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from fr5_bridge import identify as ident
from fr5_bridge.client import RpcClient, StateLink
from fr5_bridge.params import BridgeParams
from fr5_bridge.session import BridgeSession, run_calls, tare_calls
from fr5_emulator.controller import Fr5Controller
from fr5_emulator.server import Fr5Emulator
from sim_phantom.realtime import RealtimeRunner
from sim_phantom.world import World, WorldConfig

CONFIG = Path(__file__).resolve().parents[2] / 'config' / 'fr5_bridge.yaml'
LIFT_MM = 80.0          # the home pose is 5 mm above the pad: lift before tilting
TILT_DEG = 20.0
WINDOW_FRAMES = 12      # 0.1 s of 8 ms frames
SETTLE_S = 0.5
AXES = 'xyz'


class Sim:
    """The world, the controller emulator on ephemeral ports and the world's real-time thread."""

    def __init__(self) -> None:
        self.world = World(WorldConfig(scene='force_bench', seed=0))
        self.ctrl = Fr5Controller(self.world, state_period_ms=8)
        self.emu = Fr5Emulator(self.ctrl, self.world, rpc_port=0, state_port=0, cmd_port=0,
                               own_clock=False)
        self.runner = RealtimeRunner(lambda dt: self.emu.tick(self.world.t_ns, dt))
        self.emu.start()
        self.runner.start()

    def params(self, **values) -> BridgeParams:
        return BridgeParams(host='127.0.0.1', rpc_port=self.emu.rpc_port,
                            state_port=self.emu.state_port, **values)

    def probe_truth(self) -> tuple[float, np.ndarray]:
        """Mass [kg] below the F/T site and its centre of mass relative to the TCP in the TCP
        frame [mm], from the model."""
        m, d = self.world.model, self.world.data
        with self.ctrl.lock:
            body = m.body('probe').id
            com = d.subtree_com[body].copy()
            tcp = m.site('tcp').id
            pos, rot = d.site_xpos[tcp].copy(), d.site_xmat[tcp].reshape(3, 3).copy()
        return float(m.body_subtreemass[body]), rot.T @ (com - pos) * 1e3

    def close(self) -> None:
        self.runner.stop()
        self.emu.stop()


@pytest.fixture
def sim(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)          # MuJoCo writes MUJOCO_LOG.TXT into the cwd on warnings
    s = Sim()
    yield s
    s.close()
    assert s.runner.error is None
    assert not s.world.warnings()


def test_identification_finds_the_models_probe(sim) -> None:
    mass, com_mm = sim.probe_truth()
    assert mass == pytest.approx(0.30) and com_mm == pytest.approx([0.0, 0.0, -87.5], abs=0.1)
    g = -float(sim.world.model.opt.gravity[2])
    plan = ident.Plan(lift_mm=LIFT_MM, vel_pct=50.0, settle_s=0.3, average_s=0.3)
    lines: list[str] = []
    t0 = time.monotonic()
    fit = ident.identify(sim.params(), plan, gravity_m_s2=g, say=lines.append)
    took = time.monotonic() - t0
    print(ident.report(fit), f'\n({took:.1f} s)')
    assert fit.payload.mass_kg == pytest.approx(mass, rel=0.01)
    assert fit.payload.cog_mm == pytest.approx(tuple(com_mm), abs=2.0)
    assert fit.force_rms_n < 0.02 and fit.samples == 7
    # Back where it started: the home pose above the pad.
    home = sim.world.model.key('home').qpos[:6]
    assert np.degrees(sim.world.data.qpos[:6]) == pytest.approx(np.degrees(home), abs=0.05)
    # The shipped configuration holds what the tool finds for this probe.
    shipped = yaml.safe_load(CONFIG.read_text())['fr5_bridge']['ros__parameters']
    assert shipped['payload_mass_kg'] == pytest.approx(fit.payload.mass_kg * g / 9.80665,
                                                       rel=0.01)
    assert shipped['payload_cog_z_mm'] == pytest.approx(fit.payload.cog_mm[2], abs=2.0)


class Probe:
    """The bridge's session over the bridge's state link; the arm moved by MoveJ."""

    def __init__(self, sim: Sim) -> None:
        params = sim.params(**{k: v for k, v in yaml.safe_load(CONFIG.read_text())[
            'fr5_bridge']['ros__parameters'].items() if k.startswith('payload_')})
        assert params.payload.active
        self.params = params
        self.session = BridgeSession(params.session_config(), params.servo_limits())
        self.lock = threading.Lock()
        self.frames: list[tuple[int, tuple, tuple]] = []    # (t_ns, tared ft, published)
        self.rpc = RpcClient('127.0.0.1', params.rpc_port, 1.0)
        self.motion = RpcClient('127.0.0.1', params.rpc_port, 10.0)
        self.arm = ident.Identifier(self.rpc, self.motion, params,
                                    ident.Plan(vel_pct=100.0, settle_s=SETTLE_S))
        self.link = StateLink('127.0.0.1', params.state_port, self._on_state)
        self.link.start()

    def _on_state(self, state, t_ns: int) -> None:
        with self.lock:
            v = self.session.on_state(state, t_ns)
            if v.publish_wrench:
                self.frames.append((t_ns, tuple(state.ft), tuple(v.wrench)))

    def tare(self) -> None:
        """fr5/tare as the bridge runs it (FT_SetZero 0, settle, 1), then the session's
        tare_done (the tare orientation: the newest frame)."""
        with self.lock:
            assert self.session.request_tare(time.monotonic_ns()).ok
        run_calls(tare_calls(self.session.cfg), self.rpc, sleep=time.sleep, note=print)
        with self.lock:
            self.session.tare_done(time.monotonic_ns())

    def tilt(self, axis: int, deg: float) -> list[float]:
        """Joint target of the current pose turned by ``deg`` about the tool axis ``axis``
        (about the TCP)."""
        offset = [0.0] * 6
        offset[3 + axis] = deg
        return [float(v) for v in self.rpc.get('GetInverseKin', 2, offset, -1)]

    def mean_force(self) -> tuple[np.ndarray, np.ndarray]:
        """Mean F [N] over the next WINDOW_FRAMES frames (0.1 s): tared only, and as
        published."""
        t0 = time.monotonic_ns()
        end = time.monotonic() + 2.0
        while True:
            with self.lock:
                win = [f for f in self.frames if f[0] >= t0][:WINDOW_FRAMES]
            if len(win) == WINDOW_FRAMES or time.monotonic() > end:
                break
            time.sleep(0.01)
        assert len(win) == WINDOW_FRAMES, len(win)
        return (np.mean([f[1][:3] for f in win], axis=0),
                np.mean([f[2][:3] for f in win], axis=0))

    def close(self) -> None:
        self.link.stop()
        self.rpc.close()
        self.motion.close()


def tilt_table(p: Probe, centre: list[float]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Tared at ``centre``: mean F tared and compensated there ('tare') and at +-TILT_DEG about
    each tool axis."""
    time.sleep(SETTLE_S)
    out = {'tare': p.mean_force()}
    for axis in range(3):
        targets = [p.tilt(axis, TILT_DEG), p.tilt(axis, -TILT_DEG)]     # from the centre
        for sign, q in zip('+-', targets, strict=True):
            p.arm.move(q)
            out[f'{sign}{AXES[axis]}'] = p.mean_force()
        p.arm.move(centre)
    return out


def test_compensated_force_stays_under_0_1_n_when_the_probe_tilts_in_the_air(sim) -> None:
    t0 = time.monotonic()
    p = Probe(sim)
    try:
        p.arm.activate()
        lifted = [float(v) for v in p.rpc.get('GetInverseKin', 1, [0, 0, LIFT_MM, 0, 0, 0], -1)]
        p.arm.move(lifted)
        # 1. The working pose: probe pointing down. About its x and y axes the weight moves
        # by 2 m g sin(10 deg) = 1.02 N; about z (the beam, vertical) nothing changes.
        p.tare()
        down = tilt_table(p, lifted)
        # 2. A working pose tilted 45 deg about the probe's x axis: about z the weight's
        # lateral share turns too (0.72 N, as about y).
        tilted = p.tilt(0, 45.0)
        p.arm.move(tilted)
        p.tare()
        side = tilt_table(p, tilted)
        p.arm.move(lifted)
    finally:
        p.close()
    def norms(table):
        tare = table['tare'][1]
        return {k: (np.linalg.norm(raw), np.linalg.norm(out), np.linalg.norm(out - tare))
                for k, (raw, out) in table.items()}

    down, side = norms(down), norms(side)
    report = [f'{name:>9} {k:>4}: |F| tared {raw:.3f} N, compensated {out:.3f} N '
              f'(change from the tare pose {change:.3f} N)'
              for name, table in (('down', down), ('tilted 45', side))
              for k, (raw, out, change) in table.items()]
    print('\n'.join(report), f'\n({time.monotonic() - t0:.1f} s)')
    for table in (down, side):
        # What is left is mostly the tare's own zero: the emulator's FT_SetZero takes one
        # 1 kHz sample (0.022 N noise per axis), which the 'tare' row shows.
        assert all(out < 0.1 for _, out, _ in table.values()), report
        assert all(change < 0.05 for _, _, change in table.values()), report
    weight = 0.30 * 9.81
    for k in ('+x', '-x', '+y', '-y'):
        assert down[k][0] == pytest.approx(2 * weight * math.sin(math.radians(10)), abs=0.1)
    assert down['+z'][0] < 0.1 and down['-z'][0] < 0.1
    assert all(raw > 0.5 for k, (raw, _, _) in side.items() if k != 'tare'), report
