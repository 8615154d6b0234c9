"""The XML-RPC client against the emulator's port: keep-alive, typed errors, timeouts."""

from __future__ import annotations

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
