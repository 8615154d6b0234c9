"""The XML-RPC client against the emulator's port: keep-alive, typed errors, timeouts."""

from __future__ import annotations

import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

from fr5_bridge.client import RpcCallError, RpcClient, RpcFault, RpcLinkError, RpcTimeout
from fr5_emulator import server
from fr5_emulator.arm import KinematicArm
from fr5_emulator.controller import Fr5Controller

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def emu():
    arm = KinematicArm()
    e = server.Fr5Emulator(Fr5Controller(arm), arm, rpc_port=0, state_port=0, cmd_port=0)
    e.start()
    yield e
    e.stop()


def test_one_kept_alive_connection_and_unwrapped_getters(emu) -> None:
    rpc = RpcClient('127.0.0.1', emu.rpc_port, 1.0)
    assert isinstance(rpc.get('GetControllerIP')[0], str)
    conn = rpc._transport._connection[1]
    for _ in range(20):
        rpc.command('Mode', 0)
    assert rpc._transport._connection[1] is conn and rpc.calls == 21
    assert len(rpc.get('GetActualJointPosDegree', 1)) == 6


def test_faults_and_error_codes_are_typed(emu) -> None:
    rpc = RpcClient('127.0.0.1', emu.rpc_port, 1.0)
    with pytest.raises(RpcFault) as unknown:
        rpc.call('NoSuchMethod')
    assert unknown.value.code == -506
    with pytest.raises(RpcFault) as arity:
        rpc.command('Mode')
    assert arity.value.code == -502
    with pytest.raises(RpcCallError) as bad:
        rpc.command('Mode', 7)                          # not 0/1: a parameter-value error
    assert bad.value.code != 0 and bad.value.method == 'Mode'
    rpc.command('Mode', 0)                              # the connection survived all three


def test_timeout_then_reconnect(emu) -> None:
    rpc = RpcClient('127.0.0.1', emu.rpc_port, 0.1)
    emu.inject.rpc_delay(0.3)
    t0 = time.monotonic()
    with pytest.raises(RpcTimeout):
        rpc.command('StopMotion')
    assert time.monotonic() - t0 < 0.25 and rpc.timeouts == 1
    emu.inject.rpc_delay(0.0)
    time.sleep(0.3)                                     # the late reply goes to a closed socket
    rpc.command('StopMotion')
    assert rpc.get('GetRobotErrorCode') is not None


def test_refused_connection_is_a_link_error() -> None:
    with pytest.raises(RpcLinkError):
        RpcClient('127.0.0.1', 1, 0.2).call('GetControllerIP')


def test_bad_parameter_exits_2_naming_it() -> None:
    exe = Path(sys.executable).parent / 'fr5_bridge'
    cmd = [str(exe)] if exe.exists() else [sys.executable, '-c',
                                          'from fr5_bridge.node import main; main()']
    proc = subprocess.run([*cmd, '--ros-args', '-p', 'backend:=ur5'], capture_output=True,
                          text=True, timeout=30)
    assert proc.returncode == 2
    assert "parameter 'backend'" in proc.stderr + proc.stdout


# ================================================================== the state link's log
def _wait(cond, timeout_s: float) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end and not cond():
        time.sleep(0.01)
    return cond()


def test_state_link_refused_is_one_warning_then_reminders_with_time_and_attempts(
        log_lines) -> None:
    from fr5_bridge.client import StateLink

    log = log_lines
    link = StateLink('127.0.0.1', 1, lambda s, t: None, backoff_min_s=0.01, backoff_max_s=0.02,
                     log=log, reminder_s=0.3)
    link.start()
    try:
        assert _wait(lambda: link.connect_failures >= 40 and len(log.lines) >= 2, 10.0)
    finally:
        link.stop()
    assert {level for level, _ in log.lines} == {'warn'}, log.lines
    assert 'refused' in log.lines[0][1] and '127.0.0.1:1' in log.lines[0][1]
    assert len(log.lines) < link.connect_failures / 4, (len(log.lines), link.connect_failures)
    assert re.search(r'still failing after [\d.]+ s, \d+ attempts', log.lines[1][1]), log.lines


def test_state_link_loss_is_a_warning_and_its_recovery_info(emu, log_lines) -> None:
    from fr5_bridge.client import StateLink

    log = log_lines
    link = StateLink('127.0.0.1', emu.state_port, lambda s, t: None, stall_reconnect_s=0.2,
                     log=log)
    link.start()
    try:
        assert _wait(lambda: link.last_state is not None, 5.0)
        emu.inject.stall_state()
        assert _wait(lambda: link.disconnects >= 1, 5.0)
        emu.inject.resume_state()
        assert _wait(lambda: link.monitor.reconnects >= 1, 5.0)
    finally:
        link.stop()
    warns = [text for level, text in log.lines if level == 'warn']
    assert warns and 'lost' in warns[0] and '0.2 s' in warns[0], log.lines
    assert log.lines[-1][0] == 'info' and 'reconnected' in log.lines[-1][1], log.lines
    assert not [line for line in log.lines if line[0] == 'error'], log.lines


@pytest.mark.parametrize(('payload', 'repeat', 'seen'), [
    (b'', 1, 'nothing'),                                   # accepts, closes at once
    (b'SSH-2.0-OpenSSH_9.6\r\n', 1, 'SSH-2.0'),             # a banner, then closes
    (b'HTTP/1.1 400 Bad Request\r\n\r\n' * 4, 200, 'HTTP/1.1 400'),   # keeps talking
])
def test_state_link_on_a_port_of_another_protocol_warns_once_with_what_it_sent(
        talker, log_lines, payload: bytes, repeat: int, seen: str) -> None:
    from fr5_bridge.client import StateLink

    other = talker(payload, repeat=repeat, gap_s=0.01)
    log = log_lines
    link = StateLink('127.0.0.1', other.port, lambda s, t: None, stall_reconnect_s=0.3,
                     backoff_min_s=0.01, backoff_max_s=0.05, log=log)
    link.start()
    try:
        assert _wait(lambda: link.connects >= 5, 10.0)
    finally:
        link.stop()
    warns = [text for level, text in log.lines if level == 'warn']
    assert len(warns) == 1 and seen in warns[0], log.lines
    assert 'state_port' in warns[0] and 'no valid state frame' in warns[0], warns
    assert len(log.lines) <= 2, log.lines               # + the first connect, at INFO


def test_a_reply_that_is_not_http_is_a_short_link_error(talker) -> None:
    """The wrong port (the state push's, binary frames): the error shows the start of what came
    back, escaped, not kilobytes of it."""
    from fr5_bridge.protocol import RobotState, encode_frame

    frames = talker(encode_frame(RobotState()), repeat=20, gap_s=0.02)
    with pytest.raises(RpcLinkError) as err:
        RpcClient('127.0.0.1', frames.port, 1.0).call('GetControllerIP')
    text = str(err.value)
    assert len(text) < 300 and text.isprintable(), text
    assert "b'ZZ" in text and str(frames.port) in text and '20003' in text, text
