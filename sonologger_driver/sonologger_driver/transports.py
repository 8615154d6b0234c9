"""IMU byte transports behind one small interface, chosen by name from a registry.

- ``serial``: pyserial on a device path (``/dev/ttyUSB0``, ``/dev/ttyACM0``, a udev
  ``/dev/serial/by-id/...`` link, or a pty slave path).
- ``pty_emulator``: starts an in-process :class:`~sonologger_driver.board_emulator.BoardEmulator`
  on a pty and reads it through the ``serial`` transport, so the real pyserial path runs.

A transport is opened, read with a timeout and closed, repeatedly: the node re-opens it after an
unplug. :meth:`Transport.read` returns ``b''`` when nothing arrived in time and raises
:class:`TransportError` when the link is gone (read error, hang-up, device removed). The
interface, the pyserial port and the emulator transport are :mod:`rus_common.serial_link`'s.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from rus_common import serial_link
from rus_common.registry import Registry
from rus_common.serial_link import Transport, TransportError
from sonologger_driver.board_emulator import BoardEmulator, EmulatorConfig

__all__ = ['TRANSPORTS', 'PtyEmulatorTransport', 'SerialTransport', 'Transport', 'TransportConfig',
           'TransportError', 'make_transport']


@dataclass(frozen=True)
class TransportConfig:
    """device: path of the serial device. baudrate: line rate (ignored by USB CDC ports).
    emulator: the in-process board of ``pty_emulator``."""

    device: str = '/dev/ttyUSB0'
    baudrate: int = 115200
    emulator: EmulatorConfig = field(default_factory=EmulatorConfig)


TRANSPORTS: Registry[Callable[[TransportConfig], Transport]] = Registry(
    'transport', 'sonologger_driver.transports')


def make_transport(name: str, config: TransportConfig) -> Transport:
    """The transport registered as ``name``; ``KeyError`` naming the known ones otherwise."""
    return TRANSPORTS[name](config)


@TRANSPORTS.register('serial')
class SerialTransport(serial_link.SerialPort):
    """:class:`rus_common.serial_link.SerialPort` on ``config.device``."""

    def __init__(self, config: TransportConfig) -> None:
        super().__init__(config.device, config.baudrate, timeout_s=0.05)


@TRANSPORTS.register('pty_emulator')
class PtyEmulatorTransport(serial_link.PtyEmulatorTransport):
    """An in-process board emulator on a pty, read with :class:`SerialTransport`. ``emulator``
    is exposed for fault injection (``unplug()``, ``replug()``, ``faults``)."""

    def __init__(self, config: TransportConfig) -> None:
        emulator = BoardEmulator(config.emulator)
        super().__init__(emulator, SerialTransport(TransportConfig(device=emulator.link_path,
                                                                   baudrate=config.baudrate)))

    def describe(self) -> str:
        return f'{super().describe()} ({self.emulator.config.profile})'
