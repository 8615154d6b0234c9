"""rus_common.serial_link on its own: a minimal pty device through the pyserial port (the stable
link, unplug, replug), the port's errors, and the resync buffer's accounting."""

from __future__ import annotations

import os
import time
from dataclasses import dataclass

import pytest

from rus_common.serial_link import (
    PtyDevice,
    PtyEmulatorTransport,
    ResyncingParser,
    SerialPort,
    TransportError,
)


class Ticker(PtyDevice):
    """Writes b'tick' every 10 ms; counts its power-ups in ``boots``."""

    link_name = 'ttyTICK0'
    temp_prefix = 'ticker-'

    def __init__(self) -> None:
        super().__init__()
        self.boots = 0

    def _power_up(self) -> None:
        self.boots += 1

    def _run(self) -> None:
        while not self._stop.is_set():
            with self._lock:
                if self._master is not None:
                    try:
                        os.write(self._master, b'tick')
                    except OSError:
                        pass
            time.sleep(0.01)


def _read_some(t, want: int = 4, timeout_s: float = 2.0) -> bytes:
    got = b''
    end = time.monotonic() + timeout_s
    while len(got) < want and time.monotonic() < end:
        got += t.read(0.05)
    return got


def test_a_pty_device_behind_its_stable_link_survives_a_replug() -> None:
    dev = Ticker()
    t = PtyEmulatorTransport(dev, SerialPort(dev.link_path, 115200))
    try:
        assert t.identity() is None                    # not opened yet: unknown
        t.open()
        assert dev.running and dev.plugged and os.path.islink(dev.link_path)
        assert os.path.basename(dev.link_path) == 'ttyTICK0'
        assert b'tick' in _read_some(t, 8)
        first, identity = dev.slave_path, t.identity()
        t.close()
        t.open()                                       # the same device node again
        assert identity is not None and t.identity() == identity
        dev.unplug()
        assert not dev.plugged and not os.path.lexists(dev.link_path)
        with pytest.raises(TransportError):
            for _ in range(50):
                t.read(0.02)
        dev.replug()
        t.open()
        assert dev.power_ups == dev.boots == 2 and os.path.islink(dev.link_path)
        assert os.readlink(dev.link_path) == dev.slave_path and dev.slave_path
        assert b'tick' in _read_some(t, 8), first
        # A new device node, even where the pty's number was reused (first == slave_path).
        assert t.identity() != identity, (first, dev.slave_path)
        assert t.describe().startswith('pty emulator ')
    finally:
        t.shutdown()
    assert not dev.running and not os.path.exists(os.path.dirname(dev.link_path))


def test_the_serial_port_raises_transport_errors() -> None:
    port = SerialPort('/nonexistent/ttyNONE0', 115200)
    with pytest.raises(TransportError, match='ttyNONE0'):
        port.open()
    with pytest.raises(TransportError, match='not open'):
        port.read(0.01)
    with pytest.raises(TransportError, match='not open'):
        port.write(b'x')
    port.close()                        # closing a port that never opened is fine
    assert isinstance(TransportError('x'), OSError)


@dataclass
class _Stats:
    resyncs: int = 0
    discarded_bytes: int = 0


class _Frames(ResyncingParser):
    """Frames of 4 bytes: sync 'AB', then two bytes."""

    sync = b'AB'
    stats_type = _Stats

    def feed(self, data: bytes) -> list[bytes]:
        self._buf += data
        out = []
        while self._hunt():
            if len(self._buf) < 4:
                break
            out.append(bytes(self._buf[:4]))
            self._took(4)
        return out


def test_the_resync_buffer_counts_every_skipped_byte_once_per_run() -> None:
    p = _Frames()
    assert p.feed(b'xxABcdyA') == [b'ABcd']
    assert p.pending_bytes == 1                       # a trailing 'A' waits for its 'B'
    assert p.feed(b'Befzz') == [b'ABef']
    # 'xx', then 'y' (the 'A' kept), then 'zz': three runs, five bytes, nothing held back.
    assert (p.stats.resyncs, p.stats.discarded_bytes, p.pending_bytes) == (3, 5, 0)
    p.reset_stats()
    assert p.stats == _Stats()
