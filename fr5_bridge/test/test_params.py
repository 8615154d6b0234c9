"""The bridge's parameter schema, its hard limits, and the shipped configuration."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
import yaml

from fr5_bridge.convert import pose_to_si, rpy_deg_to_quaternion
from fr5_bridge.params import BridgeParams
from rus_common import safety_limits
from rus_common.params import ParameterValueError

CONFIG = Path(__file__).resolve().parents[2] / 'config' / 'fr5_bridge.yaml'


def test_defaults_and_host_by_backend() -> None:
    p = BridgeParams()
    assert p.resolved_host == '127.0.0.1' and (p.rpc_port, p.state_port) == (20003, 20004)
    assert BridgeParams(backend='fr5').resolved_host == '192.168.58.2'
    assert BridgeParams(backend='fr5', host='192.168.57.2').resolved_host == '192.168.57.2'
    assert p.tool_coord == [0.0, 0.0, 185.0, 0.0, 0.0, 0.0]
    lim = p.servo_limits()
    assert (lim.cmd_period_s, lim.max_step_mm, lim.cmd_timeout_s) == (0.008, 0.08, 0.05)


@pytest.mark.parametrize(('change', 'name'), [
    (dict(backend='ur5'), 'backend'),
    (dict(max_step_mm=0.2), 'max_step_mm'),                  # 25 mm/s at 8 ms
    (dict(cmd_period_s=0.002, max_step_mm=0.01), 'max_step_deg'),   # 20 deg/s
    (dict(cmd_timeout_s=0.01), 'cmd_timeout_s'),             # under two periods
    (dict(state_period_ms=50, state_timeout_s=0.05), 'state_timeout_s'),
    (dict(probe_frame=''), 'probe_frame'),
    (dict(rpc_port=0), 'rpc_port'),
    (dict(cmd_timeout_s=0.5), 'cmd_timeout_s'),              # beyond the hard limit
    (dict(payload_mass_kg=-0.1), 'payload_mass_kg'),
    (dict(payload_mass_kg=6.0), 'payload_mass_kg'),           # beyond the FR5's 5 kg
    (dict(payload_cog_z_mm=600.0), 'payload_cog_z_mm'),
])
def test_bad_values_name_the_parameter(change: dict, name: str) -> None:
    with pytest.raises(ParameterValueError, match=f"'{name}'"):
        BridgeParams(**change)


PAYLOAD_KEYS = ('payload_mass_kg', 'payload_cog_x_mm', 'payload_cog_y_mm', 'payload_cog_z_mm')


def test_shipped_yaml_holds_the_defaults_and_the_sim_probes_payload() -> None:
    values = yaml.safe_load(CONFIG.read_text())['fr5_bridge']['ros__parameters']
    defaults = {f.name: f.default for f in dataclasses.fields(BridgeParams)}
    payload = {k: values.pop(k) for k in PAYLOAD_KEYS}
    assert values == {k: v for k, v in defaults.items() if k not in PAYLOAD_KEYS}
    # Identified against the simulator (fr5_payload_identify): the model's probe below the F/T
    # site is 0.300 kg, its centre of mass 87.5 mm above the TCP on the beam axis.
    assert payload['payload_mass_kg'] == pytest.approx(0.300, rel=0.01)
    cog = [payload[k] for k in PAYLOAD_KEYS[1:]]
    assert cog == pytest.approx([0.0, 0.0, -87.5], abs=2.0)
    assert BridgeParams(**values, **payload).payload.active
    assert not BridgeParams().payload.active                 # off unless configured


def test_rpy_quaternion_is_rz_ry_rx() -> None:
    import numpy as np

    def rot(axis: int, deg: float):
        c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
        m = np.eye(3)
        i, j = [(1, 2), (2, 0), (0, 1)][axis]
        m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
        return m

    rx, ry, rz = 30.0, -50.0, 120.0
    x, y, z, w = rpy_deg_to_quaternion(rx, ry, rz)
    q_mat = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    assert np.allclose(q_mat, rot(2, rz) @ rot(1, ry) @ rot(0, rx))
    pos, quat = pose_to_si((-497.0, -102.0, 477.0, 180.0, 0.0, 90.0))
    assert pos == pytest.approx((-0.497, -0.102, 0.477))
    assert sum(q * q for q in quat) == pytest.approx(1.0)


def test_step_caps_are_bounded_by_the_shared_hard_speed_limits() -> None:
    from fr5_bridge import params as bp
    assert bp.HARD_MAX_LINEAR_SPEED_MM_S is safety_limits.HARD_MAX_LINEAR_SPEED_MM_S
    assert bp.HARD_MAX_ANGULAR_SPEED_DEG_S is safety_limits.HARD_MAX_ANGULAR_SPEED_DEG_S
    for period in (0.002, 0.008, 0.016):
        at_mm = safety_limits.HARD_MAX_LINEAR_SPEED_MM_S * period
        at_deg = safety_limits.HARD_MAX_ANGULAR_SPEED_DEG_S * period
        BridgeParams(cmd_period_s=period, max_step_mm=at_mm, max_step_deg=at_deg,
                     cmd_timeout_s=0.05)
        with pytest.raises(ParameterValueError, match="'max_step_mm'"):
            BridgeParams(cmd_period_s=period, max_step_mm=at_mm * 1.01, max_step_deg=at_deg,
                         cmd_timeout_s=0.05)
        with pytest.raises(ParameterValueError, match="'max_step_deg'"):
            BridgeParams(cmd_period_s=period, max_step_mm=at_mm, max_step_deg=at_deg * 1.01,
                         cmd_timeout_s=0.05)


# ================================================================== the controller address
@pytest.mark.parametrize('host', [
    '192.168.58.999', '192.168.58', '127.1', '1.2.3.4.5', 'fr5 arm', ' 192.168.58.2',
    '192.168.58.2 ', '\t', 'http://192.168.58.2', '192.168.58.2:20003', '[::1]', 'fr5_arm',
    '-fr5', 'fr5-', 'a..b', '.fr5', 'x' * 64 + '.lab', 'é.lab', '0.0.0.0', '::',
    '255.255.255.255', '224.0.0.1', 'ff02::1', '192.168.58.2/24', 'fr5\x00',
])
def test_a_malformed_host_is_refused_naming_it(host: str) -> None:
    with pytest.raises(ParameterValueError, match="parameter 'host'") as err:
        BridgeParams(backend='fr5', host=host)
    assert err.value.name == 'host'
    if host == '192.168.58.999':
        assert "'192.168.58.999'" in str(err.value)


@pytest.mark.parametrize('host', ['192.168.58.2', '10.0.0.7', '127.0.0.1', '::1',
                                  'fe80::1%eth0', 'localhost', 'fr5-arm.lab', 'FR5.local.',
                                  'arm1', ''])
def test_a_host_address_or_name_is_accepted(host: str) -> None:
    assert BridgeParams(backend='fr5', host=host).resolved_host == (host or '192.168.58.2')


def test_an_address_is_checked_without_dns_a_name_resolved_once() -> None:
    """``controller_host``: an address goes to the resolver as a number only (AI_NUMERICHOST,
    no DNS query); a name is looked up once. Either way the clients get the host as given (a
    changed DNS entry is followed)."""
    import socket

    from fr5_bridge.params import controller_host
    from rus_common.schema import ConfigError

    asked: list[tuple] = []

    def resolver(answer):
        def getaddrinfo(host, port, *args, flags=0, **kwargs):
            asked.append((host, port, flags))
            if flags & socket.AI_NUMERICHOST:
                return [(socket.AF_INET, socket.SOCK_STREAM, 6, '', (host, port))]
            if answer is None:
                raise socket.gaierror(socket.EAI_NONAME, 'Name or service not known')
            return [(socket.AF_INET, socket.SOCK_STREAM, 6, '', (answer, port))]
        return getaddrinfo

    assert controller_host(BridgeParams(), resolver(None)) == '127.0.0.1'
    assert controller_host(BridgeParams(backend='fr5', host='::1'), resolver(None)) == '::1'
    assert [flags for *_, flags in asked] == [socket.AI_NUMERICHOST] * 2
    asked.clear()
    p = BridgeParams(backend='fr5', host='fr5-arm.lab')
    assert controller_host(p, resolver('192.168.58.2')) == 'fr5-arm.lab'
    assert asked == [('fr5-arm.lab', p.rpc_port, 0)]
    with pytest.raises(ConfigError, match="parameter 'host': 'fr5-arm.lab' does not resolve"):
        controller_host(p, resolver(None))


def test_an_address_scope_must_name_an_interface_of_this_machine() -> None:
    """The real resolver, numeric only (no DNS): an IPv6 scope naming no interface here."""
    from fr5_bridge.params import controller_host
    from rus_common.schema import ConfigError

    with pytest.raises(ConfigError, match="parameter 'host'"):
        controller_host(BridgeParams(backend='fr5', host='fe80::1%nosuchif0'))
    assert controller_host(BridgeParams(backend='fr5', host='192.0.2.10')) == '192.0.2.10'
