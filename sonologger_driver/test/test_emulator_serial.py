"""The board emulator on a real pty, read with real pyserial through the transports: streaming,
faults on the wire, unplug (reads fail, the link vanishes), replug (the board powers up again)."""

from __future__ import annotations

import os
import subprocess
import sys
import time

import numpy as np
import pytest

from rus_common.link import CONNECTED, DISCONNECTED, RECONNECTED, LinkMonitor
from sonologger_driver.board_emulator import BoardEmulator, EmulatorConfig, Faults, MotionModel
from sonologger_driver.imu import ImuPipeline
from sonologger_driver.transports import (
    TRANSPORTS,
    PtyEmulatorTransport,
    SerialTransport,
    TransportConfig,
    TransportError,
    make_transport,
)


def _read_for(transport, pipe: ImuPipeline, seconds: float) -> list:
    out = []
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        data = transport.read(0.02)
        if data:
            out += pipe.feed(data, time.monotonic_ns())
    return out


def _read_until(transport, pipe: ImuPipeline, n: int, timeout_s: float) -> list:
    out = []
    end = time.monotonic() + timeout_s
    while len(out) < n and time.monotonic() < end:
        data = transport.read(0.02)
        if data:
            out += pipe.feed(data, time.monotonic_ns())
    return out


@pytest.fixture
def emulator():
    emu = BoardEmulator(EmulatorConfig(motion=MotionModel(profile='rock'), seed=1))
    emu.start()
    yield emu
    emu.stop()


def test_registry_names_and_refuses_unknown() -> None:
    assert {'serial', 'pty_emulator'} <= set(TRANSPORTS)
    with pytest.raises(KeyError, match='known: pty_emulator, serial'):
        make_transport('usb', TransportConfig())


def test_serial_streams_the_emulated_board_in_order(emulator) -> None:
    t = make_transport('serial', TransportConfig(device=emulator.link_path))
    assert isinstance(t, SerialTransport)
    t.open()
    try:
        pipe = ImuPipeline()
        readings = _read_until(t, pipe, 60, 10.0)
        assert len(readings) >= 60
        seqs = [r.seq for r in readings]
        assert seqs == list(range(seqs[0], seqs[0] + len(seqs)))
        s = pipe.parser.stats
        assert s.crc_errors == s.discarded_bytes == s.seq_gaps == 0
        stamps = np.array([r.t_ns for r in readings])
        assert np.all(np.diff(stamps) > 0) and stamps[-1] <= time.monotonic_ns()
        g = np.linalg.norm([r.accel_m_s2 for r in readings], axis=1)
        assert np.all(np.abs(g - 9.81) < 0.2)
    finally:
        t.close()


def test_faults_on_the_wire_resync_with_counted_errors(emulator) -> None:
    emulator.faults = Faults(corrupt=0.05, truncate=0.05, garbage=0.05, shuffle=0.05,
                             duplicate=0.05, drop=0.05)
    t = SerialTransport(TransportConfig(device=emulator.link_path))
    t.open()
    try:
        pipe = ImuPipeline()
        readings = _read_until(t, pipe, 150, 15.0)
        s = pipe.parser.stats
        assert len(readings) >= 150
        seqs = [r.seq for r in readings]
        assert seqs == sorted(set(seqs))
        assert s.crc_errors + s.bad_type > 0 and s.resyncs > 0 and s.seq_gaps > 0
        assert sum(emulator.faults.injected.values()) > 0
    finally:
        t.close()


def test_unplug_fails_the_read_and_replug_streams_again(emulator) -> None:
    t = SerialTransport(TransportConfig(device=emulator.link_path))
    link = LinkMonitor(data_timeout_s=0.5, backoff_min_s=0.05, backoff_max_s=0.2)
    pipe = ImuPipeline()
    t.open()
    link.opened(time.monotonic_ns())
    assert _read_until(t, pipe, 5, 5.0)
    assert link.data(time.monotonic_ns()) == CONNECTED
    emulator.unplug()
    assert not os.path.exists(emulator.link_path)
    with pytest.raises(TransportError):
        _read_for(t, pipe, 2.0)
    t.close()
    pipe.reset()
    assert link.lost(time.monotonic_ns(), 'unplugged').startswith(DISCONNECTED)
    with pytest.raises(TransportError):
        t.open()                                    # the device is gone
    emulator.replug()
    t.open()
    readings = _read_until(t, pipe, 5, 5.0)
    assert readings and readings[0].seq < 50        # the board powered up again
    assert link.data(time.monotonic_ns()).startswith(RECONNECTED)
    assert link.disconnects == link.reconnects == 1 and emulator.power_ups == 2
    t.close()


def test_pty_emulator_transport_owns_its_board() -> None:
    t = make_transport('pty_emulator', TransportConfig())
    assert isinstance(t, PtyEmulatorTransport)
    try:
        t.open()
        assert _read_until(t, ImuPipeline(), 5, 5.0)
        assert 'pty emulator' in t.describe()
    finally:
        t.shutdown()
    assert not t.emulator.running


def test_console_script_prints_the_link_path() -> None:
    code = 'from sonologger_driver.board_emulator import main; main()'
    proc = subprocess.Popen([sys.executable, '-c', code, '--duration', '1.5', '--profile', 'spin'],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        path = proc.stdout.readline().strip()
        assert path.endswith('ttySONO0') and os.path.islink(path)
        t = SerialTransport(TransportConfig(device=path))
        t.open()
        readings = _read_until(t, ImuPipeline(), 5, 5.0)
        t.close()
        assert readings
        assert readings[-1].gyro_rad_s[2] == pytest.approx(np.radians(30.0), abs=0.02)
    finally:
        proc.wait(10)
    assert proc.returncode == 0
