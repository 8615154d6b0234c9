"""F/T sensor byte transports behind one small interface, chosen by name from a registry.

- ``serial``: pyserial on a device path (``/dev/ttyACM0``, a udev ``/dev/serial/by-id/...``
  link, or a pty slave path), 921600 baud 8N1 by default.
- ``pty_emulator``: starts an in-process :class:`~ft_driver.sensor_emulator.SensorEmulator` on a
  pty and talks to it through the ``serial`` transport, so the real pyserial path runs.

A transport is opened, read with a timeout, written and closed, repeatedly: the node re-opens it
after an unplug. :meth:`Transport.read` returns ``b''`` when nothing arrived in time; ``read`` and
``write`` raise :class:`TransportError` when the link is gone (I/O error, hang-up, device
removed).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from ft_driver.protocol import BAUDRATE
from ft_driver.sensor_emulator import EmulatorConfig, SensorEmulator
from rus_common.registry import Registry


class TransportError(OSError):
    """The link failed (open refused, device gone, I/O error)."""


@dataclass(frozen=True)
class TransportConfig:
    """device: path of the serial device. baudrate: line rate (a USB CDC-ACM port ignores it).
    emulator: the in-process sensor of ``pty_emulator``."""

    device: str = '/dev/ttyACM0'
    baudrate: int = BAUDRATE
    emulator: EmulatorConfig = field(default_factory=EmulatorConfig)


class Transport:
    """The interface. ``open`` / ``read`` / ``write`` / ``close`` may be called again after a
    failure; ``shutdown`` releases everything for good."""

    name = ''

    def open(self) -> None:
        raise NotImplementedError

    def read(self, timeout_s: float) -> bytes:
        raise NotImplementedError

    def write(self, data: bytes) -> None:
        raise NotImplementedError

    def close(self) -> None:
        raise NotImplementedError

    def describe(self) -> str:
        return self.name

    def shutdown(self) -> None:
        self.close()


TRANSPORTS: Registry[Callable[[TransportConfig], Transport]] = Registry(
    'transport', 'ft_driver.transports')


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
            port = serial.Serial(self.device, self.baudrate, timeout=0.01, write_timeout=0.1,
                                 exclusive=True)
            port.reset_input_buffer()
        except (serial.SerialException, OSError, ValueError) as exc:
            raise TransportError(f'{self.device}: {exc}') from exc
        self._port = port

    def _open_port(self):
        if self._port is None:
            raise TransportError(f'{self.device}: not open')
        return self._port

    def read(self, timeout_s: float) -> bytes:
        import serial

        port = self._open_port()
        try:
            port.timeout = timeout_s
            return port.read(max(1, port.in_waiting))
        except (serial.SerialException, OSError) as exc:
            raise TransportError(f'{self.device}: {exc}') from exc

    def write(self, data: bytes) -> None:
        import serial

        port = self._open_port()
        try:
            port.write(data)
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
    """An in-process PX6D emulator on a pty, read with :class:`SerialTransport`. ``emulator`` is
    exposed for tests and fault injection (``load``, ``faults``, ``stall()``, ``unplug()``,
    ``replug()``)."""

    def __init__(self, config: TransportConfig) -> None:
        self.emulator = SensorEmulator(config.emulator)
        self._serial = SerialTransport(TransportConfig(device=self.emulator.link_path,
                                                       baudrate=config.baudrate))

    def open(self) -> None:
        if not self.emulator.running:
            self.emulator.start()
        self._serial.open()

    def read(self, timeout_s: float) -> bytes:
        return self._serial.read(timeout_s)

    def write(self, data: bytes) -> None:
        self._serial.write(data)

    def close(self) -> None:
        self._serial.close()

    def describe(self) -> str:
        return f'pty emulator {self.emulator.link_path}'

    def shutdown(self) -> None:
        self._serial.close()
        self.emulator.stop()
