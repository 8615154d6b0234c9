"""IMU byte transports behind one small interface, chosen by name from a registry.

- ``serial``: pyserial on a device path (``/dev/ttyUSB0``, ``/dev/ttyACM0``, a udev
  ``/dev/serial/by-id/...`` link, or a pty slave path).
- ``pty_emulator``: starts an in-process :class:`~sonologger_driver.board_emulator.BoardEmulator`
  on a pty and reads it through the ``serial`` transport, so the real pyserial path runs.

A transport is opened, read with a timeout and closed, repeatedly: the node re-opens it after an
unplug. :meth:`Transport.read` returns ``b''`` when nothing arrived in time and raises
:class:`TransportError` when the link is gone (read error, hang-up, device removed).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from rus_common.registry import Registry
from sonologger_driver.board_emulator import BoardEmulator, EmulatorConfig


class TransportError(OSError):
    """The link failed (open refused, device gone, read error)."""


@dataclass(frozen=True)
class TransportConfig:
    """device: path of the serial device. baudrate: line rate (ignored by USB CDC ports).
    emulator: the in-process board of ``pty_emulator``."""

    device: str = '/dev/ttyUSB0'
    baudrate: int = 115200
    emulator: EmulatorConfig = field(default_factory=EmulatorConfig)


class Transport:
    """The interface. ``open`` / ``read`` / ``close`` may be called again after a failure;
    ``shutdown`` releases everything for good."""

    name = ''

    def open(self) -> None:
        raise NotImplementedError

    def read(self, timeout_s: float) -> bytes:
        raise NotImplementedError

    def close(self) -> None:
        raise NotImplementedError

    def describe(self) -> str:
        return self.name

    def shutdown(self) -> None:
        self.close()


TRANSPORTS: Registry[Callable[[TransportConfig], Transport]] = Registry(
    'transport', 'sonologger_driver.transports')


def make_transport(name: str, config: TransportConfig) -> Transport:
    """The transport registered as ``name``; ``KeyError`` naming the known ones otherwise."""
    return TRANSPORTS[name](config)


@TRANSPORTS.register('serial')
class SerialTransport(Transport):
    """pyserial, 8N1, no flow control, exclusive (flock) so two readers cannot split the stream.
    Input that queued while nobody read (stale samples) is flushed at every open."""

    def __init__(self, config: TransportConfig) -> None:
        self.device = config.device
        self.baudrate = config.baudrate
        self._port = None

    def open(self) -> None:
        import serial

        self.close()
        try:
            port = serial.Serial(self.device, self.baudrate, timeout=0.05, exclusive=True)
            port.reset_input_buffer()
        except (serial.SerialException, OSError, ValueError) as exc:
            raise TransportError(f'{self.device}: {exc}') from exc
        self._port = port

    def read(self, timeout_s: float) -> bytes:
        import serial

        port = self._port
        if port is None:
            raise TransportError(f'{self.device}: not open')
        try:
            port.timeout = timeout_s
            return port.read(max(1, port.in_waiting))
        except (serial.SerialException, OSError) as exc:
            raise TransportError(f'{self.device}: {exc}') from exc

    def close(self) -> None:
        port, self._port = self._port, None
        if port is not None:
            try:
                port.close()
            except OSError:
                pass             # closing a port whose device vanished

    def describe(self) -> str:
        return f'serial {self.device} @ {self.baudrate} baud'


@TRANSPORTS.register('pty_emulator')
class PtyEmulatorTransport(Transport):
    """An in-process board emulator on a pty, read with :class:`SerialTransport`. ``emulator``
    is exposed for fault injection (``unplug()``, ``replug()``, ``faults``)."""

    def __init__(self, config: TransportConfig) -> None:
        self.emulator = BoardEmulator(config.emulator)
        self._serial = SerialTransport(TransportConfig(device=self.emulator.link_path,
                                                       baudrate=config.baudrate))

    def open(self) -> None:
        if not self.emulator.running:
            self.emulator.start()
        self._serial.open()

    def read(self, timeout_s: float) -> bytes:
        return self._serial.read(timeout_s)

    def close(self) -> None:
        self._serial.close()

    def describe(self) -> str:
        return f'pty emulator {self.emulator.link_path} ({self.emulator.config.profile})'

    def shutdown(self) -> None:
        self.close()
        self.emulator.stop()
