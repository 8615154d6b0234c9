"""Parameter schema of the Sonologger driver. Everything is read-only: it shapes threads and
connections made at start-up."""

from __future__ import annotations

from dataclasses import dataclass

from rus_common.schema import ParameterValueError, param, validate
from sonologger_driver.board_emulator import PROFILES
from sonologger_driver.frame_sources import FRAME_SOURCES, LAYOUTS
from sonologger_driver.transports import TRANSPORTS

FRAME_SOURCE_NONE = 'none'


@dataclass(frozen=True)
class SonologgerParams:
    transport: str = param('serial', "IMU link: 'serial' (a device path) or 'pty_emulator' (an "
                           'in-process board emulator on a pty)', read_only=True,
                           choices=lambda: sorted(TRANSPORTS))
    device: str = param('/dev/ttyUSB0', "Serial device of the IMU board (transport 'serial'); "
                        'a /dev/serial/by-id/ link survives replugging best', read_only=True)
    baudrate: int = param(115200, 'Serial line rate (a USB CDC board ignores it); 200 Hz x 23 '
                          'bytes needs >= 57600', unit='baud', minimum=57600, maximum=4000000,
                          read_only=True)
    imu_rate_hz: float = param(200.0, 'Nominal sample rate of the board (the fusion rate)',
                               unit='Hz', minimum=10.0, maximum=2000.0, read_only=True)
    fusion_gain: float = param(0.5, 'imufusion AHRS gain (accelerometer weight)', minimum=0.0,
                               maximum=10.0, read_only=True)
    fusion_accel_rejection_deg: float = param(10.0, 'Ignore the accelerometer when it disagrees '
                                              'with the estimate by more than this (0 = off)',
                                              unit='deg', minimum=0.0, maximum=90.0,
                                              read_only=True)
    fusion_rejection_timeout_s: float = param(5.0, 'Longest accelerometer rejection before the '
                                              'filter recovers', unit='s', minimum=0.0,
                                              maximum=60.0, read_only=True)
    gyro_offset_correction: bool = param(False, "imufusion's run-time gyro offset estimate while "
                                         'still (< 3 dps for 3 s)', read_only=True)
    imu_frame_id: str = param('sonologger_imu', 'frame_id of sonologger/imu (the board frame S)',
                              read_only=True)
    tilt_std_deg: float = param(2.5, 'Orientation covariance: roll/pitch standard deviation '
                                '(heading is unobservable without a magnetometer: its variance '
                                'is pi^2)', unit='deg', minimum=0.0, maximum=90.0, read_only=True)
    gyro_noise_rad_s: float = param(0.0025, 'angular_velocity covariance: standard deviation per '
                                    'axis', unit='rad/s', minimum=0.0, maximum=1.0,
                                    read_only=True)
    accel_noise_m_s2: float = param(0.015, 'linear_acceleration covariance: standard deviation '
                                    'per axis', unit='m/s^2', minimum=0.0, maximum=10.0,
                                    read_only=True)
    data_timeout_s: float = param(0.5, 'No valid IMU sample for this long: the link counts as '
                                  'lost and is re-opened', unit='s', minimum=0.05, maximum=10.0,
                                  read_only=True)
    reconnect_min_s: float = param(0.1, 'First re-open delay after a loss (doubles per failure)',
                                   unit='s', minimum=0.01, maximum=10.0, read_only=True)
    reconnect_max_s: float = param(2.0, 'Longest re-open delay', unit='s', minimum=0.01,
                                   maximum=60.0, read_only=True)
    status_rate_hz: float = param(2.0, 'Heartbeat rate of sonologger/status (also sent on a '
                                  'change of link state)', unit='Hz', minimum=0.1, maximum=50.0,
                                  read_only=True)
    frame_source: str = param(FRAME_SOURCE_NONE, "Ultrasound frames: 'none', 'opencv_device', "
                              "'video_file', 'image_folder' or 'sim'", read_only=True,
                              choices=lambda: [FRAME_SOURCE_NONE, *sorted(FRAME_SOURCES)])
    frame_source_uri: str = param('', 'Device index or path, file, folder, or for sim '
                                  "'seed=N'", read_only=True)
    frame_rate_hz: float = param(10.0, 'Publication rate of file, folder and sim frames (a '
                                 'device paces itself)', unit='Hz', minimum=0.1, maximum=120.0,
                                 read_only=True)
    frame_loop: bool = param(True, 'Restart a video file or image folder at its end',
                             read_only=True)
    layout: str = param('polar', "What the source gives: 'polar' (rows = samples along the "
                        "beam, columns = beams from the probe's -x side) or 'sector'",
                        read_only=True, choices=LAYOUTS)
    image_frame_id: str = param('probe', 'frame_id of us/image_raw', read_only=True)
    emulator_profile: str = param('rock', "pty_emulator motion: 'static', 'rock' (about board "
                                  "y) or 'spin' (about board z)", read_only=True,
                                  choices=PROFILES)
    emulator_seed: int = param(0, 'pty_emulator noise seed', minimum=0, maximum=2 ** 31 - 1,
                               read_only=True)

    def __post_init__(self) -> None:
        validate(self)
        if self.transport == 'serial' and not self.device:
            raise ParameterValueError('device', "must name a serial device for transport 'serial'")
        if self.reconnect_max_s < self.reconnect_min_s:
            raise ParameterValueError('reconnect_max_s', f'must be >= reconnect_min_s '
                                      f'({self.reconnect_min_s:g} s)')
        if self.data_timeout_s < 5.0 / self.imu_rate_hz:
            raise ParameterValueError('data_timeout_s', 'must cover at least five IMU periods '
                                      f'({5.0 / self.imu_rate_hz:g} s)')
        needs_uri = ('opencv_device', 'video_file', 'image_folder')
        if self.frame_source in needs_uri and not self.frame_source_uri:
            raise ParameterValueError('frame_source_uri', f"must be set for frame_source "
                                      f"'{self.frame_source}'")
        if self.frame_source == 'sim' and self.layout != 'polar':
            raise ParameterValueError('layout', "frame_source 'sim' gives polar frames")
        for name in ('imu_frame_id', 'image_frame_id'):
            if not getattr(self, name):
                raise ParameterValueError(name, 'must not be empty')
