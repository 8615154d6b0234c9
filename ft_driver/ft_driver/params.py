"""Parameter schema of the F/T driver. Everything is read-only: it shapes the connection, the
axes and the tare made at start-up."""

from __future__ import annotations

from dataclasses import dataclass

from ft_driver.axes import AxisMap
from ft_driver.protocol import BAUDRATE, NOMINAL_RATE_HZ
from ft_driver.transports import TRANSPORTS
from rus_common.payload import PayloadParams
from rus_common.schema import ParameterValueError, param, validate


@dataclass(frozen=True)
class FtDriverParams(PayloadParams):
    transport: str = param('serial', "F/T link: 'serial' (a device path) or 'pty_emulator' (an "
                           'in-process PX6D emulator on a pty)', read_only=True,
                           choices=lambda: sorted(TRANSPORTS))
    device: str = param('/dev/ttyACM0', "Serial device of the PX6D (transport 'serial'); a "
                        '/dev/serial/by-id/ link survives replugging best', read_only=True)
    baudrate: int = param(BAUDRATE, 'Serial line rate (a USB CDC-ACM port ignores it); 1 kHz x '
                          '30 bytes needs >= 460800', unit='baud', minimum=460800,
                          maximum=4000000, read_only=True)
    rate_hz: float = param(NOMINAL_RATE_HZ, "The sensor's nominal rate: spacing of the stamps of "
                           'frames read together, and the emulator rate', unit='Hz',
                           minimum=10.0, maximum=5000.0, read_only=True)
    axes: str = param('x,y,z', 'Sensor axes -> probe frame: the sensor axis (with sign) of each '
                      "probe axis, e.g. 'x,y,z' or '-y,x,z'; a rotation (pressing must read +z)",
                      read_only=True)
    frame_id: str = param('probe', 'frame_id of ft/wrench (the probe frame)', read_only=True)
    tare_at_start: bool = param(True, 'Tare (sensor TARE + host zero) on the first data, and '
                                'publish nothing before: start with the probe in the air',
                                read_only=True)
    retare_on_reconnect: bool = param(False, 'After a reconnect of a tared sensor, tare again by '
                                      'itself (only where the probe is known to be in the air: '
                                      'benches); false: hold ft/wrench until ft/tare is called',
                                      read_only=True)
    tare_samples: int = param(100, 'Samples averaged into the host zero', minimum=1,
                              maximum=10000, read_only=True)
    tare_ack_timeout_s: float = param(0.1, "Wait this long for the sensor's ACK of TARE, then "
                                      'zero in the host alone', unit='s', minimum=0.001,
                                      maximum=5.0, read_only=True)
    tare_timeout_s: float = param(1.0, 'A tare not done within this fails', unit='s',
                                  minimum=0.01, maximum=30.0, read_only=True)
    data_timeout_s: float = param(0.1, 'No valid wrench for this long: the link counts as lost '
                                  'and is re-opened', unit='s', minimum=0.005, maximum=10.0,
                                  read_only=True)
    reconnect_min_s: float = param(0.1, 'First re-open delay after a loss (doubles per failure)',
                                   unit='s', minimum=0.01, maximum=10.0, read_only=True)
    reconnect_max_s: float = param(2.0, 'Longest re-open delay', unit='s', minimum=0.01,
                                   maximum=60.0, read_only=True)
    status_rate_hz: float = param(2.0, 'Heartbeat rate of ft/status (also sent on a change of '
                                  'link or tare state)', unit='Hz', minimum=0.1, maximum=50.0,
                                  read_only=True)
    emulator_mount: str = param('x,y,z', "pty_emulator: the emulated sensor's axes as mounted "
                                '(set axes to the same to read pressing as +z)', read_only=True)
    emulator_seed: int = param(0, 'pty_emulator noise seed', minimum=0, maximum=2 ** 31 - 1,
                               read_only=True)

    def __post_init__(self) -> None:
        validate(self)
        for name in ('axes', 'emulator_mount'):
            try:
                AxisMap.parse(getattr(self, name))
            except ValueError as exc:
                raise ParameterValueError(name, str(exc)) from exc
        if self.transport == 'serial' and not self.device:
            raise ParameterValueError('device', "must name a serial device for transport 'serial'")
        if self.reconnect_max_s < self.reconnect_min_s:
            raise ParameterValueError('reconnect_max_s', f'must be >= reconnect_min_s '
                                      f'({self.reconnect_min_s:g} s)')
        if self.data_timeout_s < 5.0 / self.rate_hz:
            raise ParameterValueError('data_timeout_s', 'must cover at least five sensor periods '
                                      f'({5.0 / self.rate_hz:g} s)')
        if self.tare_ack_timeout_s >= self.tare_timeout_s:
            raise ParameterValueError('tare_ack_timeout_s', 'must be < tare_timeout_s')
        need_s = self.tare_ack_timeout_s + self.tare_samples / self.rate_hz
        if self.tare_timeout_s < need_s:
            raise ParameterValueError('tare_timeout_s', 'must cover the ACK wait and '
                                      f'tare_samples at rate_hz ({need_s:g} s)')
        if not self.frame_id:
            raise ParameterValueError('frame_id', 'must not be empty')
