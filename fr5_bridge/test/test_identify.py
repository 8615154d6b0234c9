"""fr5_payload_identify against the FR5 emulator over real sockets, with a kinematic arm whose
F/T sensor carries a known payload: the poses stay within the limits, the arm comes back to
where it started, the fit recovers the payload, and --write edits only the payload keys."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

from fr5_bridge import identify as ident
from fr5_bridge.params import BridgeParams
from fr5_emulator import server as emulator
from fr5_emulator.arm import KinematicArm
from fr5_emulator.controller import Fr5Controller
from fr5_emulator.kinematics import HOME_DEG

CONFIG = Path(__file__).resolve().parents[2] / 'config' / 'fr5_bridge.yaml'
G = 9.80665
MASS = 0.30
COM_IN_FLANGE = np.array([0.002, -0.001, 0.0975])       # 97.5 mm along the flange axis
BIAS = np.array([0.3, -0.2, 0.1, 0.01, -0.004, 0.002])
FAST = ident.Plan(amplitude_deg=25.0, vel_pct=100.0, settle_s=0.05, average_s=0.05)


def hanging_probe(flange_T_base: np.ndarray) -> np.ndarray:
    """The raw reading of a sensor at the flange holding MASS at COM_IN_FLANGE: minus the
    weight's wrench about the sensor origin, in sensor axes, plus a bias."""
    w = flange_T_base[:3, :3].T @ np.array([0.0, 0.0, -MASS * G])
    return np.concatenate([-w, -np.cross(COM_IN_FLANGE, w)]) + BIAS


@pytest.fixture
def emu():
    arm = KinematicArm(q0_deg=HOME_DEG, tau_s=0.005, ft_model=hanging_probe)
    ctrl = Fr5Controller(arm, state_period_ms=8)
    e = emulator.Fr5Emulator(ctrl, arm, host='127.0.0.1', rpc_port=0, state_port=0,
                             cmd_port=0, own_clock=True)
    e.start()
    yield e
    e.stop()


def params_for(e) -> BridgeParams:
    return BridgeParams(host='127.0.0.1', rpc_port=e.rpc_port, rpc_timeout_s=0.5)


def test_identifies_the_payload_and_returns_to_the_start(emu) -> None:
    lines: list[str] = []
    fit = ident.identify(params_for(emu), FAST, say=lines.append)
    assert fit.payload.mass_kg == pytest.approx(MASS, rel=1e-4)
    # The TCP is 185 mm along the flange axis: the COM is 87.5 mm above it.
    assert fit.payload.cog_mm == pytest.approx((2.0, -1.0, -87.5), abs=0.2)
    assert fit.force_rms_n < 1e-3 and fit.samples == 7
    assert sum(line.startswith('pose ') for line in lines) == 7
    ctrl = emu.controller
    assert np.allclose(ctrl.joint_target_deg, HOME_DEG, atol=1e-9)
    moves = [c.params[0] for c in ctrl.calls if c.name == 'MoveJ']
    assert len(moves) == 8                                     # 7 poses, then home
    spans = np.ptp(np.array(moves), axis=0)
    assert np.allclose(spans[:3], 0.0) and np.allclose(spans[3:], 50.0)   # wrist only, +-25
    names = [c.name for c in ctrl.calls]
    assert 'FT_SetZero' not in names                           # the fit finds the bias
    assert ctrl.tool_id == 1 and ctrl.ft_rcs == 0
    values = ident.param_values(fit)
    assert list(values) == list(ident.PARAM_KEYS)
    assert yaml.safe_load(ident.yaml_snippet(values))['fr5_bridge']['ros__parameters'] == values


def test_a_pose_beyond_the_limits_is_refused_before_any_motion(emu) -> None:
    q = list(HOME_DEG)
    q[4] = 160.0                                               # j5 near its +174 limit
    with emu.controller.lock:
        emu.arm.set_joint_positions_deg(q)
        emu.controller.StopMotion()
    with pytest.raises(ident.IdentifyError, match='j5 = 185.0 deg would leave its limits'):
        ident.identify(params_for(emu), FAST, say=lambda _: None)
    assert not [c for c in emu.controller.calls if c.name == 'MoveJ']


def test_cli_writes_the_payload_keys_and_keeps_the_rest(emu, tmp_path, capsys) -> None:
    target = tmp_path / 'fr5_bridge.yaml'
    shutil.copy(CONFIG, target)
    before = target.read_text().splitlines()
    rc = ident.main(['--config', str(CONFIG), '--host', '127.0.0.1', '--rpc-port',
                     str(emu.rpc_port), '--vel', '100', '--settle-s', '0.05', '--average-s',
                     '0.05', '--yes', '--write', str(target)])
    out = capsys.readouterr().out
    assert rc == 0, out
    assert 'mass 0.3000 kg' in out and 'payload_cog_z_mm: -87.5' in out
    after = target.read_text().splitlines()
    changed = [(a, b) for a, b in zip(before, after, strict=True) if a != b]
    assert {b.split(':')[0].strip() for _, b in changed} <= set(ident.PARAM_KEYS)
    assert all('#' in b for a, b in changed if '#' in a)           # comments kept
    got = yaml.safe_load(target.read_text())['fr5_bridge']['ros__parameters']
    assert got['payload_mass_kg'] == pytest.approx(MASS, abs=1e-4)
    assert got['payload_cog_z_mm'] == pytest.approx(-87.5, abs=0.2)
    BridgeParams(**got)                                          # a valid bridge configuration


def test_write_appends_missing_keys_to_the_block(tmp_path) -> None:
    f = tmp_path / 'p.yaml'
    f.write_text('other:\n  ros__parameters:\n    a: 1\nfr5_bridge:\n  ros__parameters:\n'
                 '    backend: sim   # c\n\nnext:\n  ros__parameters:\n    payload_mass_kg: 7\n')
    values = {'payload_mass_kg': 0.3, 'payload_cog_x_mm': 0.0, 'payload_cog_y_mm': 0.0,
              'payload_cog_z_mm': -87.5}
    ident.write_params(f, values, comment='identified')
    doc = yaml.safe_load(f.read_text())
    assert doc['fr5_bridge']['ros__parameters'] == {'backend': 'sim', **values}
    assert doc['next']['ros__parameters'] == {'payload_mass_kg': 7}
    assert '    payload_mass_kg: 0.3  # identified\n' in f.read_text()
    ident.write_params(f, {**values, 'payload_mass_kg': 0.25})
    assert yaml.safe_load(f.read_text())['fr5_bridge']['ros__parameters'][
        'payload_mass_kg'] == 0.25
    other = tmp_path / 'other.yaml'
    other.write_text('a: 1\n')
    with pytest.raises(ident.IdentifyError, match='no top-level fr5_bridge'):
        ident.write_params(other, values)


def test_without_yes_it_asks_and_does_not_move(emu, monkeypatch, capsys) -> None:
    import io
    monkeypatch.setattr('sys.stdin', io.StringIO('\n'))
    rc = ident.main(['--host', '127.0.0.1', '--rpc-port', str(emu.rpc_port)])
    assert rc == 1 and 'not moving' in capsys.readouterr().out
    assert not emu.controller.calls
