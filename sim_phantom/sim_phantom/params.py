"""Parameter schema of the phantom_sim node."""

from __future__ import annotations

from dataclasses import dataclass

from rus_common.schema import ParameterValueError, param, validate
from sim_phantom.blind_poses import parse
from sim_phantom.world import SCENES


@dataclass(frozen=True)
class PhantomSimParams:
    scene: str = param('force_bench', 'World scene: force_bench or bladder_phantom',
                       read_only=True)
    seed: int = param(0, 'Seed of the F/T sensor bias and noise (one calibration session)',
                      minimum=0, read_only=True)
    syringe_schedule: str = param('', 'Syringe schedule YAML (scenario data); empty: none',
                                  read_only=True)
    start_pose: str = param('', 'Blind start pose of the arm (sim_phantom.blind_poses: pose1 .. '
                            'pose8, or NAME:x_mm,y_mm,rx_deg,ry_deg[,rz_deg] for a drawn one; '
                            'bladder_phantom only); empty: the home keyframe',
                            read_only=True)
    host: str = param('127.0.0.1', 'Address the FR5 emulator binds (loopback unless told)',
                      read_only=True)
    rpc_port: int = param(20003, 'XML-RPC port', minimum=0, maximum=65535, read_only=True)
    state_port: int = param(20004, 'Real-time state push port', minimum=0, maximum=65535,
                            read_only=True)
    cmd_port: int = param(8080, 'Instant-command text port', minimum=0, maximum=65535,
                          read_only=True)
    state_period_ms: int = param(8, 'Initial state push period (clients may change it)',
                                 unit='ms', minimum=1, maximum=1000, read_only=True)
    truth_rate_hz: float = param(100.0, 'Rate of sim/truth', unit='Hz', minimum=1.0,
                                 maximum=1000.0, read_only=True)
    ft_sensor_link: str = param('', "Serve the simulated PX6D F/T sensor (the paper's cart: "
                                'the wrench on its own USB link, read by ft_driver) on a pty '
                                "behind this symlink path, fed with the world's F/T at 1 kHz; "
                                "empty: none (the wrench only in the controller's state push)",
                                read_only=True)
    ft_sensor_rate_hz: float = param(1000.0, 'Sample rate of the simulated F/T sensor (a divisor '
                                     'of the 1 kHz physics rate: one sample every 1000 / rate '
                                     'steps)', unit='Hz', minimum=1.0, maximum=1000.0,
                                     read_only=True)
    us_rate_hz: float = param(10.0, 'Rate of the synthetic B-mode frames on us/image_raw '
                              '(0: none)', unit='Hz', minimum=0.0, maximum=60.0, read_only=True)

    def __post_init__(self) -> None:
        validate(self)
        if self.scene not in SCENES:
            raise ParameterValueError('scene', f'unknown scene {self.scene!r} '
                                      f'(known: {", ".join(sorted(SCENES))})')
        if self.start_pose:
            try:
                parse(self.start_pose)
            except ValueError as exc:
                raise ParameterValueError('start_pose', str(exc)) from None
        if abs(1000.0 / self.ft_sensor_rate_hz - round(1000.0 / self.ft_sensor_rate_hz)) > 1e-9:
            raise ParameterValueError('ft_sensor_rate_hz', 'must divide the 1 kHz physics rate, '
                                      f'got {self.ft_sensor_rate_hz:g}')
        if self.start_pose and self.scene != 'bladder_phantom':
            raise ParameterValueError('start_pose', f'blind poses are on the bladder phantom, '
                                      f'not scene {self.scene!r}')
