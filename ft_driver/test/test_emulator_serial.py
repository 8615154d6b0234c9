"""The PX6D emulator on a real pty, read and commanded with real pyserial through the
transports: the 1 kHz stream, START / STOP / TARE, faults on the wire, stall, unplug and replug.

The rate bound is a property of the emulator and the serial path (the emulator sends by its
own clock, whatever its thread's sleeps do), not a timing benchmark: it is loose."""

from __future__ import annotations

import os
import time

import numpy as np
import pytest

from ft_driver.axes import AxisMap
from ft_driver.protocol import (
    CMD_ACK,
    CMD_DATA,
    CMD_START,
    CMD_STOP,
    CMD_TARE,
    FrameParser,
    encode_command,
)
from ft_driver.sensor_emulator import EmulatorConfig, Faults, SensorEmulator
from ft_driver.transports import (
    TRANSPORTS,
    PtyEmulatorTransport,
    SerialTransport,
    TransportConfig,
    TransportError,
    make_transport,
)


def _read(transport, parser: FrameParser, seconds: float, until=None) -> list:
    out = []
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        out += parser.feed(transport.read(0.02))
        if until is not None and until(out):
            break
    return out


def _wrenches(frames) -> list:
    return [f.wrench for f in frames if f.command == CMD_DATA]


@pytest.fixture
def emulator():
    emu = SensorEmulator(EmulatorConfig(seed=1))
    emu.start()
    yield emu
    emu.stop()


@pytest.fixture
def port(emulator):
    t = make_transport('serial', TransportConfig(device=emulator.link_path))
    t.open()
    yield t
    t.close()


def test_registry_names_and_refuses_unknown() -> None:
    assert {'serial', 'pty_emulator'} <= set(TRANSPORTS)
    with pytest.raises(KeyError, match='known: pty_emulator, serial'):
        make_transport('usb', TransportConfig())
    assert isinstance(make_transport('serial', TransportConfig()), SerialTransport)


def test_silent_until_start_then_1khz_until_stop(emulator, port) -> None:
    p = FrameParser()
    assert _read(port, p, 0.2) == []                      # ours: the sensor waits for START
    port.write(encode_command(CMD_START))
    first = _read(port, p, 2.0, until=lambda fs: any(f.command == CMD_DATA for f in fs))
    assert first and first[0].command == CMD_ACK and first[0].payload == bytes((CMD_START,))
    t0, n0 = time.monotonic(), p.stats.wrenches
    _read(port, p, 2.0)
    rate = (p.stats.wrenches - n0) / (time.monotonic() - t0)
    assert rate >= 950.0, rate
    assert p.stats.errors == 0 and p.stats.discarded_bytes == 0
    port.write(encode_command(CMD_STOP))
    _read(port, p, 0.1)                                   # what was in flight
    n = p.stats.wrenches
    assert _wrenches(_read(port, p, 0.2)) == [] and p.stats.wrenches == n
    assert emulator.commands == [CMD_START, CMD_STOP] and p.stats.acks == 2


def test_tare_zeroes_the_sensor_and_a_load_then_reads_in_sensor_axes() -> None:
    emu_cfg = EmulatorConfig(mount='-y,x,z', noise_n=0.0, noise_nm=0.0)
    with SensorEmulator(emu_cfg) as emu:
        t = SerialTransport(TransportConfig(device=emu.link_path))
        t.open()
        try:
            p = FrameParser()
            t.write(encode_command(CMD_START))
            raw = _wrenches(_read(t, p, 2.0, until=lambda fs: len(_wrenches(fs)) > 10))
            assert raw[-1][2] == pytest.approx(-2.94, abs=1e-5)   # the untared probe weight
            t.write(encode_command(CMD_TARE))
            acks = [f for f in _read(t, p, 2.0, until=lambda fs: any(
                f.command == CMD_ACK for f in fs)) if f.command == CMD_ACK]
            assert acks[0].payload == bytes((CMD_TARE,)) and emu.model.tares == 1
            _read(t, p, 0.05)
            assert _wrenches(_read(t, p, 0.1))[-1] == pytest.approx((0.0,) * 6, abs=1e-6)
            emu.load = (3.0, 0.0, 5.0, 0.0, 0.0, 0.0)     # probe frame: +x, pressing +z
            _read(t, p, 0.05)
            w = _wrenches(_read(t, p, 0.1))[-1]
            # mount '-y,x,z': probe x = -sensor y, so the sensor reads -3 N on its y
            assert w == pytest.approx((0.0, -3.0, 5.0, 0.0, 0.0, 0.0), abs=1e-5)
            assert AxisMap.parse('-y,x,z').wrench(w) == pytest.approx(emu.load, abs=1e-5)
        finally:
            t.close()


def test_wire_faults_are_dropped_and_counted(emulator, port) -> None:
    emulator.faults = Faults(corrupt=0.1, drop=0.05, garbage=0.1)
    p = FrameParser()
    port.write(encode_command(CMD_START))
    _read(port, p, 1.5)
    inj, s = emulator.faults.injected, p.stats
    assert inj['corrupt'] > 20 and inj['drop'] > 10 and inj['garbage'] > 20
    assert s.errors > 0 and s.discarded_bytes >= inj['garbage_bytes']
    assert s.wrenches > 0.7 * emulator.frames_sent
    assert s.wrenches + inj['corrupt'] + inj['drop'] >= emulator.frames_sent - 50  # in flight


def test_stall_stops_the_bytes_with_the_port_open(emulator, port) -> None:
    p = FrameParser()
    port.write(encode_command(CMD_START))
    _read(port, p, 0.3)
    emulator.stall(0.5)
    _read(port, p, 0.05)
    n = p.stats.wrenches
    _read(port, p, 0.3)
    assert p.stats.wrenches == n
    _read(port, p, 0.5)
    assert p.stats.wrenches > n + 100


def test_unplug_fails_the_reader_and_replug_powers_up_behind_the_same_path(emulator,
                                                                         port) -> None:
    p = FrameParser()
    port.write(encode_command(CMD_START))
    emulator.load = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    port.write(encode_command(CMD_TARE))
    _read(port, p, 0.3)
    assert emulator.model.tares == 1
    emulator.unplug()
    assert not os.path.exists(emulator.link_path)
    with pytest.raises(TransportError):
        for _ in range(50):
            port.read(0.02)
    port.close()
    with pytest.raises(TransportError):
        port.open()
    emulator.replug()
    assert os.path.islink(emulator.link_path) and emulator.power_ups == 2
    port.open()
    assert not emulator.streaming and emulator.model.tares == 0    # power-up: no zero, silent
    p = FrameParser()
    port.write(encode_command(CMD_START))
    w = _wrenches(_read(port, p, 2.0, until=lambda fs: len(_wrenches(fs)) > 50))
    assert len(w) > 50 and w[-1][2] == pytest.approx(-2.94, abs=0.2)


def test_pty_emulator_transport_starts_its_emulator() -> None:
    t = make_transport('pty_emulator', TransportConfig())
    assert isinstance(t, PtyEmulatorTransport)
    try:
        t.open()
        p = FrameParser()
        t.write(encode_command(CMD_START))
        assert len(_wrenches(_read(t, p, 2.0, until=lambda fs: len(_wrenches(fs)) > 20))) > 20
        assert 'pty emulator' in t.describe()
    finally:
        t.shutdown()
    assert not t.emulator.running


def test_a_fed_emulator_sends_the_simulators_samples_one_frame_each_and_tares_on_them():
    """Fed mode (phantom_sim): every sample handed to feed() goes out as one DATA frame, in
    order, less the zero; TARE zeroes at the mean of the last samples."""
    with SensorEmulator(EmulatorConfig(fed=True)) as emu:
        t = make_transport('serial', TransportConfig(device=emu.link_path))
        t.open()
        try:
            parser = FrameParser()
            t.write(encode_command(CMD_START))
            _read(t, parser, 0.3, until=lambda fr: any(f.command == CMD_ACK for f in fr))
            sent = [(0.1 * k, -0.2, 3.0 + 0.001 * k, 0.0, 0.0, 0.01) for k in range(200)]
            for s in sent:
                emu.feed(s)
            got = _wrenches(_read(t, parser, 2.0, until=lambda fr: len(_wrenches(fr)) >= 200))
            assert np.allclose(got, sent, atol=1e-5)               # float32 on the wire
            for _ in range(20):
                emu.feed((1.0, 2.0, 3.0, 0.0, 0.0, 0.0))
            time.sleep(0.05)
            t.write(encode_command(CMD_TARE))
            _read(t, parser, 0.5, until=lambda fr: any(
                f.command == CMD_ACK and f.payload[:1] == bytes((CMD_TARE,)) for f in fr))
            emu.feed((1.5, 2.0, 3.0, 0.0, 0.0, 0.0))
            (w,) = _wrenches(_read(t, parser, 1.0, until=lambda fr: bool(_wrenches(fr))))
            assert w == pytest.approx((0.5, 0.0, 0.0, 0.0, 0.0, 0.0), abs=1e-5)
        finally:
            t.close()
