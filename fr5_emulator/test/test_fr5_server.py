"""The emulator over real sockets on ephemeral ports: XML-RPC 20003 (with xmlrpc.client), the
20004 push read by an independent minimal reader written here from the reference (§1.4, §2.2),
the 8080 text port, and the injected wire faults."""

from __future__ import annotations

import errno
import http.client
import socket
import struct
import threading
import time
import xmlrpc.client
from collections.abc import Iterator

import numpy as np
import pytest

from fr5_emulator.arm import KinematicArm
from fr5_emulator.controller import Fr5Controller
from fr5_emulator.server import Fr5Emulator

EX = [0.0] * 4
GAIN = [1.0] * 6
HOME_TCP = [-497.0, -102.0, 477.0]


class StateReader:
    """A minimal 20004 client from the reference alone: scan for 5A 5A, take data_len (u16 at 3,
    must be 1229), read data_len + 7 bytes, check the u16 checksum (sum of the preceding bytes
    mod 65536), decode joints (6 f64 at 16), TCP (at 64) and ft_sensor_data (at 500); drop bad
    frames."""

    def __init__(self, port: int) -> None:
        self.sock = socket.create_connection(('127.0.0.1', port), timeout=2.0)
        self.buf = b''
        self.bad_checksum = 0
        self.skipped_bytes = 0

    def close(self) -> None:
        self.sock.close()

    def drain(self) -> None:
        """Discard what has arrived, so the next frame is fresh (the scan resyncs)."""
        self.sock.setblocking(False)
        try:
            while self.sock.recv(1 << 20):
                pass
        except BlockingIOError:
            pass
        finally:
            self.sock.settimeout(2.0)
        self.buf = b''

    def _fill(self, n: int) -> None:
        while len(self.buf) < n:
            chunk = self.sock.recv(65536)
            if not chunk:
                raise ConnectionError('closed')
            self.buf += chunk

    def frame(self) -> dict:
        while True:
            self._fill(5)
            i = self.buf.find(b'\x5a\x5a')
            if i < 0:
                self.skipped_bytes += len(self.buf) - 1
                self.buf = self.buf[-1:]
                continue
            self.skipped_bytes += i
            self.buf = self.buf[i:]
            self._fill(5)
            (data_len,) = struct.unpack_from('<H', self.buf, 3)
            total = data_len + 7
            if total != 1236:  # the 3.8.7-3.9.4 layout; anything else is a false header
                self.buf = self.buf[2:]
                continue
            self._fill(total)
            raw = self.buf[:total]
            (cs,) = struct.unpack_from('<H', raw, total - 2)
            if cs != sum(raw[:-2]) % 65536:
                self.bad_checksum += 1
                self.buf = self.buf[2:]  # resync after the bad header
                continue
            self.buf = self.buf[total:]
            return {'cnt': raw[2], 'len': total,
                    'joints': struct.unpack_from('<6d', raw, 16),
                    'tcp': struct.unpack_from('<6d', raw, 64),
                    'ft': struct.unpack_from('<6d', raw, 500),
                    'main_code': struct.unpack_from('<i', raw, 7)[0],
                    'sub_code': struct.unpack_from('<i', raw, 11)[0],
                    'estop': raw[549], 'motion_done': struct.unpack_from('<i', raw, 550)[0],
                    'enabled': struct.unpack_from('<i', raw, 771)[0], 't': time.monotonic()}


@pytest.fixture
def emu() -> Iterator[Fr5Emulator]:
    arm = KinematicArm(tau_s=0.003)
    ctl = Fr5Controller(arm)
    with Fr5Emulator(ctl, arm, rpc_port=0, state_port=0, cmd_port=0) as e:
        yield e


@pytest.fixture
def rpc(emu) -> xmlrpc.client.ServerProxy:
    with xmlrpc.client.ServerProxy(f'http://127.0.0.1:{emu.rpc_port}') as proxy:
        yield proxy


@pytest.fixture
def reader(emu) -> Iterator[StateReader]:
    r = StateReader(emu.state_port)
    yield r
    r.close()


def wait_for(cond, timeout_s=2.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if cond():
            return True
        time.sleep(0.005)
    return False


def servo_cart(rpc, mode, pose, cmd_t=0.008):
    return rpc.ServoCart(mode, list(pose), GAIN, EX, 0.0, 0.0, cmd_t, 0.0, 0.0)


# ---------------------------------------------------------------- XML-RPC conventions
def test_getters_return_err_list_and_setters_bare_int(rpc):
    assert rpc.GetControllerIP() == [0, '127.0.0.1']
    err, *pose = rpc.GetActualTCPPose(0)
    assert err == 0 and len(pose) == 6
    np.testing.assert_allclose(pose[:3], HOME_TCP, atol=1e-6)
    assert rpc.GetActualJointPosDegree(1) == [0, 0.0, -90.0, 90.0, -90.0, -90.0, 0.0]
    assert rpc.GetRobotErrorCode() == [0, 0, 0]
    assert rpc.GetRobotMotionDone() == [0, 1]
    assert rpc.GetRobotRealtimeStateSamplePeriod() == [0, 8]
    assert len(rpc.GetJointSoftLimitDeg(0)) == 13
    assert rpc.GetSoftwareVersion()[0] == 0 and rpc.GetSDKVersion()[0] == 0
    assert rpc.FT_GetConfig()[0] == 0
    for setter in (lambda: rpc.Mode(0), lambda: rpc.RobotEnable(1), rpc.ResetAllError,
                   lambda: rpc.FT_Activate(1), lambda: rpc.FT_SetRCS(0, [0.0] * 6),
                   lambda: rpc.FT_SetConfig(24, 0, 0, 0), lambda: rpc.FT_SetZero(0),
                   lambda: rpc.SetRobotStopOnComDisc([3, 0, 0])):
        result = setter()
        assert result == 0 and isinstance(result, int)


def test_faults_minus_506_and_minus_502(rpc):
    with pytest.raises(xmlrpc.client.Fault) as exc:
        rpc.NoSuchMethod(1)
    assert exc.value.faultCode == -506
    with pytest.raises(xmlrpc.client.Fault) as exc:
        rpc.FT_GetForceTorqueRCS()
    assert exc.value.faultCode == -502
    with pytest.raises(xmlrpc.client.Fault) as exc:
        rpc.GetForwardKin([0.0] * 5)
    assert exc.value.faultCode == -502
    with pytest.raises(xmlrpc.client.Fault) as exc:
        rpc.RobotEnable('yes')
    assert exc.value.faultCode == -502


def test_any_path_and_one_connection_per_call(emu):
    body = xmlrpc.client.dumps((), 'GetRobotErrorCode').encode()
    for path in ('/RPC2', '/', '/anything'):
        conn = http.client.HTTPConnection('127.0.0.1', emu.rpc_port, timeout=2)
        conn.request('POST', path, body, {'Content-Type': 'text/xml', 'Connection': 'close'})
        resp = conn.getresponse()
        assert resp.status == 200
        assert xmlrpc.client.loads(resp.read())[0][0] == [0, 0, 0]
        conn.close()


def test_keep_alive_serves_many_calls_on_one_connection(emu):
    conn = http.client.HTTPConnection('127.0.0.1', emu.rpc_port, timeout=2)
    body = xmlrpc.client.dumps((), 'GetRobotMotionDone').encode()
    for _ in range(20):
        conn.request('POST', '/RPC2', body, {'Content-Type': 'text/xml'})
        resp = conn.getresponse()
        assert xmlrpc.client.loads(resp.read())[0][0] == [0, 1]
    assert conn.sock is not None  # never reopened
    conn.close()


def test_14_while_disabled_or_faulted_and_112_unreachable(emu, rpc):
    assert rpc.RobotEnable(0) == 0
    assert rpc.ServoMoveStart() == 14
    assert rpc.RobotEnable(1) == 0
    emu.controller.inject_fault(1, 5)
    assert rpc.GetActualJointPosDegree(0)[0] == 14
    assert rpc.GetActualTCPPose(0)[0] == 14
    assert rpc.ServoMoveStart() == 14
    assert rpc.GetRobotErrorCode() == [0, 1, 5]
    assert rpc.ResetAllError() == 0
    assert rpc.GetActualJointPosDegree(0)[0] == 0
    assert rpc.GetInverseKin(0, [2500.0, 0.0, 0.0, 0.0, 0.0, 0.0], -1)[0] == 112


# ---------------------------------------------------------------- servo over the wire
def test_servo_cart_tool_increments_move_the_tcp_along_tool_axes(emu, rpc):
    assert rpc.SetToolCoord(1, [0.0, 0.0, 100.0, 0.0, 0.0, 0.0], 0, 0, 0, 0) == 0
    start = np.array(rpc.GetActualTCPPose(0)[1:])
    assert rpc.ServoMoveStart() == 0
    for _ in range(50):  # 50 × (0.2, 0.1, 0.4) mm in the tool frame, every 8 ms
        assert servo_cart(rpc, 2, [0.2, 0.1, 0.4, 0.0, 0.0, 0.0]) == 0
        time.sleep(0.008)
    assert wait_for(lambda: rpc.GetRobotMotionDone() == [0, 1])
    end = np.array(rpc.GetActualTCPPose(0)[1:])
    # At home the tool (flange) orientation is Rz(90)·Rx(180): tool x = base +y,
    # tool y = base +x, tool z = base -z.
    np.testing.assert_allclose(end[:3] - start[:3], [5.0, 10.0, -20.0], atol=0.01)
    np.testing.assert_allclose(end[3:], start[3:], atol=1e-3)
    assert rpc.ServoMoveEnd() == 0
    assert servo_cart(rpc, 2, [0.2, 0.0, 0.0, 0.0, 0.0, 0.0]) == 14
    assert emu.controller.servo_cmd_count == 50


def test_servo_cart_modes_0_and_1(rpc):
    start = np.array(rpc.GetActualTCPPose(0)[1:])
    rpc.ServoMoveStart()
    for _ in range(10):
        assert servo_cart(rpc, 1, [1.0, -0.5, 0.0, 0.0, 0.0, 0.0]) == 0
    assert wait_for(lambda: rpc.GetRobotMotionDone() == [0, 1])
    np.testing.assert_allclose(np.array(rpc.GetActualTCPPose(0)[1:4]) - start[:3],
                               [10.0, -5.0, 0.0], atol=0.01)
    target = [float(v) for v in start]
    target[2] -= 15.0
    here = np.array(rpc.GetActualTCPPose(0)[1:4])
    for k in range(1, 31):                 # absolute targets along the line, 0.5 mm apart
        xyz = here + (np.array(target[:3]) - here) * k / 30
        assert servo_cart(rpc, 0, [*(float(v) for v in xyz), *target[3:]]) == 0
        time.sleep(0.008)
    time.sleep(0.05)
    assert wait_for(lambda: rpc.GetRobotMotionDone() == [0, 1])
    np.testing.assert_allclose(rpc.GetActualTCPPose(0)[1:4], target[:3], atol=0.01)


def test_stop_motion_stops_a_servo_stream(emu, rpc, reader):
    rpc.ServoMoveStart()
    for _ in range(5):                     # a stream at its command period, as a client sends it
        servo_cart(rpc, 1, [0.5, 0.0, 0.0, 0.0, 0.0, 0.0])
        time.sleep(0.008)
    # The controller runs on its own clock: under load all five commands can arrive before its
    # first step, and a stop then would find the TCP still at home (a CI failure).
    assert wait_for(lambda: rpc.GetActualTCPPose(0)[1] > HOME_TCP[0] + 0.1)
    assert rpc.StopMotion() == 0
    assert wait_for(lambda: rpc.GetRobotMotionDone() == [0, 1])
    # The pose at the stop from the controller itself: the first pushed frame after a drain may
    # have been sampled before the stop and sent after it (a CI failure, 0.02 mm off).
    a = rpc.GetActualTCPPose(0)[1:]
    time.sleep(0.1)
    reader.drain()
    np.testing.assert_allclose(reader.frame()['tcp'], a, atol=1e-6)
    np.testing.assert_allclose(rpc.GetActualTCPPose(0)[1:], a, atol=1e-6)
    assert a[0] > HOME_TCP[0]  # it had moved some way before the stop
    assert servo_cart(rpc, 1, [0.5, 0.0, 0.0, 0.0, 0.0, 0.0]) == 14


def test_blocking_movej_returns_in_position(rpc):
    q = [5.0, -85.0, 85.0, -90.0, -90.0, 10.0]
    t0 = time.monotonic()
    assert rpc.MoveJ(q, [0.0] * 6, 0, 0, 100.0, 0.0, 100.0, EX, -1.0, 0, [0.0] * 6) == 0
    assert time.monotonic() - t0 > 0.04  # the move took time (≥ 1.875 × 5° / 180°/s)
    np.testing.assert_allclose(rpc.GetActualJointPosDegree(0)[1:], q, atol=0.05)


def test_soft_limit_latch_cleared_by_reset(rpc, reader):
    rpc.ServoMoveStart()
    assert rpc.ServoJ([0.0, -90.0, 90.0, -90.0, -90.0, 200.0], EX, 0.0, 0.0, 0.008, 0.0,
                      0.0, 0) == 29
    assert rpc.GetRobotErrorCode() == [0, 1, 22]
    assert wait_for(lambda: (lambda f: (f['main_code'], f['sub_code']) == (1, 22))(
        reader.frame()))
    assert rpc.ServoMoveStart() == 14
    assert rpc.ResetAllError() == 0
    assert rpc.GetRobotErrorCode() == [0, 0, 0]
    assert rpc.ServoMoveStart() == 0


def test_estop_on_the_wire(emu, rpc, reader):
    emu.controller.set_estop(True)
    assert wait_for(lambda: (lambda f: f['estop'] == 1 and f['enabled'] == 0)(reader.frame()))
    assert rpc.ServoMoveStart() == 14
    emu.controller.set_estop(False)
    assert rpc.RobotEnable(1) == 14
    assert rpc.ResetAllError() == 0 and rpc.RobotEnable(1) == 0
    assert wait_for(lambda: (lambda f: f['estop'] == 0 and f['enabled'] == 1)(reader.frame()))
    assert rpc.ServoMoveStart() == 0


# ---------------------------------------------------------------- 20004
def test_independent_reader_decodes_frames_and_sees_the_counter(rpc, reader):
    frames = [reader.frame() for _ in range(40)]
    assert {f['len'] for f in frames} == {1236}
    assert all((b['cnt'] - a['cnt']) % 256 == 1 for a, b in zip(frames, frames[1:],
                                                                 strict=False))
    f = frames[-1]
    np.testing.assert_allclose(f['joints'], [0, -90, 90, -90, -90, 0], atol=1e-9)
    np.testing.assert_allclose(f['tcp'][:3], HOME_TCP, atol=1e-6)
    assert f['ft'] == (0.0,) * 6 and f['motion_done'] == 1 and f['enabled'] == 1
    assert reader.bad_checksum == 0 and reader.skipped_bytes == 0


def test_period_setting_changes_the_push_rate(rpc, reader):
    def rate(n=60):
        reader.drain()
        reader.frame()
        t0 = reader.frame()['t']
        for _ in range(n):
            t1 = reader.frame()['t']
        return n / (t1 - t0)

    assert 100 < rate() < 150  # default 8 ms
    assert rpc.SetRobotRealtimeStateSamplePeriod(2) == 0
    assert rpc.GetRobotRealtimeStateSamplePeriod() == [0, 2]
    time.sleep(0.05)
    assert rate(200) > 350  # 2 ms → ~500 Hz
    assert rpc.SetRobotRealtimeStateSamplePeriod(20) == 0
    time.sleep(0.05)
    assert 35 < rate(20) < 60
    assert rpc.SetRobotRealtimeStateSamplePeriod(0) == 4
    assert rpc.SetRobotRealtimeStateSamplePeriod(1001) == 4


def test_many_clients_and_a_stuck_one_blocks_nobody(emu, rpc):
    stuck = socket.create_connection(('127.0.0.1', emu.state_port))
    stuck.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)  # never reads
    readers = [StateReader(emu.state_port) for _ in range(3)]
    try:
        rpc.SetRobotRealtimeStateSamplePeriod(1)
        t0 = time.monotonic()
        counts = [0, 0, 0]
        while time.monotonic() - t0 < 1.0:
            for i, r in enumerate(readers):
                r.frame()
                counts[i] += 1
        assert min(counts) > 300
        assert rpc.GetRobotMotionDone() == [0, 1]  # the RPC side is alive
    finally:
        stuck.close()
        for r in readers:
            r.close()


def test_injected_checksum_truncate_and_garbage(emu, reader):
    def gaps_after(inject, n=6):
        reader.drain()
        seq = [reader.frame()['cnt']]
        gaps_after.skipped = reader.skipped_bytes
        inject()
        seq += [reader.frame()['cnt'] for _ in range(n)]
        gaps_after.skipped = reader.skipped_bytes - gaps_after.skipped
        return [(b - a) % 256 for a, b in zip(seq, seq[1:], strict=False)]

    # Three frames with a wrong checksum: dropped by the reader, visible as one gap of 4.
    gaps = gaps_after(lambda: emu.inject.corrupt_frames(3, 'checksum'))
    assert reader.bad_checksum == 3
    assert sorted(gaps)[-1] == 4 and gaps.count(1) == len(gaps) - 1
    # A truncated frame followed by normal ones: exactly that frame is lost.
    gaps = gaps_after(lambda: emu.inject.corrupt_frames(1, 'truncate'))
    assert sorted(gaps)[-1] == 2 and gaps.count(1) == len(gaps) - 1
    # Garbage between frames: skipped by the header scan, no frame lost.
    gaps = gaps_after(lambda: emu.inject.corrupt_frames(2, 'garbage'))
    assert gaps_after.skipped >= 6  # two runs of 3-40 random bytes
    assert set(gaps) == {1}


def test_injected_checksum_frames_carry_plausible_data(emu):
    sock = socket.create_connection(('127.0.0.1', emu.state_port), timeout=2)
    try:
        emu.inject.corrupt_frames(1000, 'checksum')
        buf = b''
        while len(buf) < 1236 * 3:
            buf += sock.recv(65536)
        i = buf.find(b'\x5a\x5a')
        raw = buf[i:i + 1236]
        assert struct.unpack_from('<H', raw, 1234)[0] != sum(raw[:-2]) % 65536
        np.testing.assert_allclose(struct.unpack_from('<6d', raw, 16),
                                   [0, -90, 90, -90, -90, 0], atol=1e-9)
    finally:
        emu.inject.corrupt_frames(0)
        sock.close()


def test_stall_resume_and_drop(emu, reader):
    reader.frame()
    emu.inject.stall_state(None)
    time.sleep(0.03)
    reader.sock.settimeout(0.2)
    reader.buf = b''
    with pytest.raises(TimeoutError):
        while True:
            reader._fill(len(reader.buf) + 1)
    emu.inject.resume_state()
    reader.sock.settimeout(2.0)
    reader.buf = b''
    assert reader.frame()['len'] == 1236
    emu.inject.stall_state(0.1)
    t0 = time.monotonic()
    reader.buf = b''
    reader.frame()
    assert time.monotonic() - t0 > 0.05
    emu.inject.drop_state_clients()
    with pytest.raises(ConnectionError):
        for _ in range(1000):
            reader.frame()
    assert wait_for(lambda: emu.state_client_count() == 0)
    again = StateReader(emu.state_port)  # the port still accepts
    assert again.frame()['len'] == 1236
    again.close()


def test_rpc_delay_lets_a_client_time_out(emu):
    emu.inject.rpc_delay(0.5)
    conn = http.client.HTTPConnection('127.0.0.1', emu.rpc_port, timeout=0.1)
    conn.request('POST', '/RPC2', xmlrpc.client.dumps((), 'GetRobotMotionDone').encode())
    with pytest.raises(TimeoutError):
        conn.getresponse()
    conn.close()
    emu.inject.rpc_delay(0)
    with xmlrpc.client.ServerProxy(f'http://127.0.0.1:{emu.rpc_port}') as p:
        assert p.GetRobotMotionDone() == [0, 1]


def test_a_cut_rpc_link_fails_calls_on_open_and_new_connections_until_restored(emu):
    keep = http.client.HTTPConnection('127.0.0.1', emu.rpc_port, timeout=2.0)
    body = xmlrpc.client.dumps((), 'GetRobotMotionDone').encode()
    keep.request('POST', '/RPC2', body)
    assert xmlrpc.client.loads(keep.getresponse().read())[0] == ([0, 1],)
    emu.inject.set_rpc_link(False)
    with pytest.raises((http.client.HTTPException, OSError)):     # the open connection
        keep.request('POST', '/RPC2', body)
        keep.getresponse()
    keep.close()
    with pytest.raises((http.client.HTTPException, OSError)):     # and a new one
        with xmlrpc.client.ServerProxy(f'http://127.0.0.1:{emu.rpc_port}') as p:
            p.GetRobotMotionDone()
    emu.inject.set_rpc_link(True)
    with xmlrpc.client.ServerProxy(f'http://127.0.0.1:{emu.rpc_port}') as p:
        assert p.GetRobotMotionDone() == [0, 1]


# ---------------------------------------------------------------- 8080 and lifecycle
def test_text_port_stop(emu, rpc):
    rpc.ServoMoveStart()
    assert emu.controller.servo_active
    with socket.create_connection(('127.0.0.1', emu.cmd_port), timeout=2) as s:
        s.sendall(b'/f/bIII44III102III4IIISTOPIII/b/f')
        reply = b''
        while not reply.endswith(b'/b/f'):
            reply += s.recv(1024)
    parts = reply.decode().split('III')
    assert parts[0] == '/f/b' and parts[2] == '102' and parts[4] == '1'
    assert not emu.controller.servo_active


def test_stop_is_quick_and_releases_the_ports():
    arm = KinematicArm()
    emu = Fr5Emulator(Fr5Controller(arm), arm, rpc_port=0, state_port=0, cmd_port=0)
    emu.start()
    keep = xmlrpc.client.ServerProxy(f'http://127.0.0.1:{emu.rpc_port}')
    keep.GetRobotMotionDone()  # an open keep-alive connection
    r = StateReader(emu.state_port)
    r.frame()
    c = socket.create_connection(('127.0.0.1', emu.cmd_port))
    before = threading.active_count()
    t0 = time.monotonic()
    emu.stop()
    assert time.monotonic() - t0 < 1.0
    assert threading.active_count() < before
    assert all(not t.name.startswith('fr5-') for t in threading.enumerate())
    for port in (emu.rpc_port, emu.state_port, emu.cmd_port):
        with pytest.raises(OSError):
            socket.create_connection(('127.0.0.1', port), timeout=0.2)
    r.close()
    c.close()
    keep('close')()


def test_external_clock_tick(emu):
    arm = KinematicArm(tau_s=0.003)
    ctl = Fr5Controller(arm)
    ext = Fr5Emulator(ctl, arm, rpc_port=0, state_port=0, cmd_port=0, own_clock=False)
    with ext:
        with xmlrpc.client.ServerProxy(f'http://127.0.0.1:{ext.rpc_port}') as p:
            p.ServoMoveStart()
            assert servo_cart(p, 1, [0.0, 0.0, 1.0, 0.0, 0.0, 0.0], cmd_t=0.016) == 0
            z0 = p.GetActualTCPPose(0)[3]
            time.sleep(0.05)
            assert p.GetActualTCPPose(0)[3] == z0  # nobody ticks: nothing moves
            for k in range(100):
                ext.tick(k * 1_000_000, 0.001)
            assert p.GetActualTCPPose(0)[3] == pytest.approx(z0 + 1.0, abs=1e-3)


# ---------------------------------------------------------------- XML-RPC connection hygiene
def _xml(method: str) -> bytes:
    return xmlrpc.client.dumps((), method).encode()


def _closed_by_server(sock: socket.socket, timeout_s: float = 5.0) -> bool:
    """Whether the server ends the connection (EOF or reset) within ``timeout_s``."""
    sock.settimeout(timeout_s)
    try:
        while True:
            if not sock.recv(4096):
                return True
    except ConnectionResetError:
        return True
    except TimeoutError:
        return False


def test_a_silent_or_half_sent_connection_is_released_after_the_idle_timeout():
    arm = KinematicArm()
    ctl = Fr5Controller(arm)
    with Fr5Emulator(ctl, arm, rpc_port=0, state_port=0, cmd_port=0,
                     rpc_idle_timeout_s=0.3) as emu:
        time.sleep(0.1)
        threads_before = threading.active_count()
        addr = ('127.0.0.1', emu.rpc_port)
        silent = socket.create_connection(addr)
        half_headers = socket.create_connection(addr)
        half_headers.sendall(b'POST /RPC2 HTTP/1.1\r\nHost: x\r\n')
        half_body = socket.create_connection(addr)       # a whole call, but 10 bytes short
        body = _xml('GetSDKVersion')
        half_body.sendall(b'POST /RPC2 HTTP/1.1\r\nContent-Type: text/xml\r\nContent-Length: '
                          + str(len(body) + 10).encode() + b'\r\n\r\n' + body)
        trickle = socket.create_connection(addr)         # one byte every 0.1 s: never idle
        stop = threading.Event()

        def drip() -> None:
            for b in b'POST /RPC2 HTTP/1.1\r\nHost: x\r\n' * 4:
                if stop.wait(0.1):
                    return
                try:
                    trickle.send(bytes([b]))
                except OSError:
                    return

        dripper = threading.Thread(target=drip, daemon=True)
        dripper.start()
        socks = (silent, half_headers, half_body, trickle)
        try:
            assert wait_for(lambda: emu.rpc_connection_count() == 4)
            assert threading.active_count() >= threads_before + 4     # a handler thread each
            assert all(_closed_by_server(s) for s in socks)
            assert wait_for(lambda: emu.rpc_connection_count() == 0, 5.0)
            assert wait_for(lambda: threading.active_count() <= threads_before + 1, 5.0)
            assert 'GetSDKVersion' not in [c.name for c in ctl.calls]  # never completed
            # A keep-alive client calling more often than the timeout keeps its connection...
            conn = http.client.HTTPConnection(*addr, timeout=2)
            opened = []
            for _ in range(4):
                conn.request('POST', '/RPC2', _xml('GetRobotMotionDone'))
                assert xmlrpc.client.loads(conn.getresponse().read())[0][0] == [0, 1]
                opened.append(conn.sock)
                time.sleep(0.1)
            assert all(s is opened[0] for s in opened)         # never reopened
            conn.close()
            # ...and xmlrpc.client (the bridge's transport) reconnects after a longer gap.
            with xmlrpc.client.ServerProxy(f'http://127.0.0.1:{emu.rpc_port}') as p:
                assert p.GetRobotMotionDone() == [0, 1]
                time.sleep(0.6)
                assert p.GetRobotMotionDone() == [0, 1]
        finally:
            stop.set()
            for s in socks:
                s.close()


def test_a_burst_of_64_connections_is_held_in_the_backlog_and_all_answered(emu):
    # While the server does not accept (its loop paused, as when busy), the kernel completes
    # the connections up to the listen backlog; once it accepts again, each is answered.
    emu._rpc.shutdown()
    socks = []
    try:
        for _ in range(64):
            socks.append(socket.create_connection(('127.0.0.1', emu.rpc_port), timeout=2.0))
        body = _xml('GetRobotMotionDone')
        request = (b'POST /RPC2 HTTP/1.1\r\nContent-Type: text/xml\r\nConnection: close\r\n'
                   b'Content-Length: ' + str(len(body)).encode() + b'\r\n\r\n' + body)
        for s in socks:
            s.sendall(request)
        threading.Thread(target=emu._rpc.serve_forever, kwargs={'poll_interval': 0.05},
                         daemon=True).start()
        for s in socks:
            s.settimeout(10.0)
            reply = b''
            while chunk := s.recv(65536):
                reply += chunk
            assert reply.startswith(b'HTTP/1.1 200') and b'<int>1</int>' in reply
    finally:
        for s in socks:
            s.close()


@pytest.mark.parametrize(('port_arg', 'service'), [('rpc_port', 'XML-RPC'),
                                                   ('state_port', 'state push'),
                                                   ('cmd_port', 'text')])
def test_binding_an_occupied_port_names_the_service_host_and_port(port_arg, service):
    taken = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    taken.bind(('127.0.0.1', 0))
    taken.listen(1)
    port = taken.getsockname()[1]
    ports = {'rpc_port': 0, 'state_port': 0, 'cmd_port': 0, port_arg: port}
    arm = KinematicArm()
    emu = Fr5Emulator(Fr5Controller(arm), arm, **ports)
    try:
        with pytest.raises(OSError) as exc:
            emu.start()
        text = str(exc.value)
        assert f'127.0.0.1:{port}' in text and service in text, text
        assert exc.value.errno == errno.EADDRINUSE
        assert not emu._started
    finally:
        emu.stop()
        taken.close()
