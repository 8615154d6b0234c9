"""F/T sensor byte transports behind one small interface, chosen by name from a registry.

- ``serial``: pyserial on a device path (``/dev/ttyACM0``, a udev ``/dev/serial/by-id/...``
  link, or a pty slave path), 921600 baud 8N1 by default.
- ``pty_emulator``: starts an in-process :class:`~ft_driver.sensor_emulator.SensorEmulator` on a
  pty and talks to it through the ``serial`` transport, so the real pyserial path runs.

A transport is opened, read with a timeout, written and closed, repeatedly: the node re-opens it
after an unplug. :meth:`Transport.read` returns ``b''`` when nothing arrived in time; ``read`` and
``write`` raise :class:`TransportError` when the link is gone (I/O error, hang-up, device
removed). The interface, the pyserial port and the emulator transport are
:mod:`rus_common.serial_link`'s.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from ft_driver.protocol import BAUDRATE
from ft_driver.sensor_emulator import EmulatorConfig, SensorEmulator
from rus_common import serial_link
from rus_common.registry import Registry
from rus_common.serial_link import Transport, TransportError

__all__ = ['TRANSPORTS', 'PtyEmulatorTransport', 'SerialTransport', 'Transport', 'TransportConfig',
           'TransportError', 'make_transport']


@dataclass(frozen=True)
class TransportConfig:
    """device: path of the serial device. baudrate: line rate (a USB CDC-ACM port ignores it).
    emulator: the in-process sensor of ``pty_emulator``."""

    device: str = '/dev/ttyACM0'
    baudrate: int = BAUDRATE
    emulator: EmulatorConfig = field(default_factory=EmulatorConfig)


TRANSPORTS: Registry[Callable[[TransportConfig], Transport]] = Registry(
    'transport', 'ft_driver.transports')


def make_transport(name: str, config: TransportConfig) -> Transport:
    """The transport registered as ``name``; ``KeyError`` naming the known ones otherwise."""
    return TRANSPORTS[name](config)


@TRANSPORTS.register('serial')
class SerialTransport(serial_link.SerialPort):
    """:class:`rus_common.serial_link.SerialPort` on ``config.device``; a write blocks at most
    0.1 s."""

    def __init__(self, config: TransportConfig) -> None:
        super().__init__(config.device, config.baudrate, timeout_s=0.01, write_timeout_s=0.1)


@TRANSPORTS.register('pty_emulator')
class PtyEmulatorTransport(serial_link.PtyEmulatorTransport):
    """An in-process PX6D emulator on a pty, read with :class:`SerialTransport`. ``emulator`` is
    exposed for tests and fault injection (``load``, ``faults``, ``stall()``, ``unplug()``,
    ``replug()``)."""

    def __init__(self, config: TransportConfig) -> None:
        emulator = SensorEmulator(config.emulator)
        super().__init__(emulator, SerialTransport(TransportConfig(device=emulator.link_path,
                                                                   baudrate=config.baudrate)))
