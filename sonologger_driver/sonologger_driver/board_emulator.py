"""An emulator of the Sonologger IMU board on a pty, with fault injection.

Pure parts (no I/O, testable without a pty):

- :class:`MotionModel` / :class:`BoardModel`: what the board measures at sample ``k``: a board
  held still (``static``), rocked about its y axis (``rock``: +-``amplitude_deg`` with period
  ``period_s``) or spun about its z axis at ``rate_dps`` (``spin``), with white noise and a
  constant gyro bias; the board's clock starts at ``device_time_start_us`` (default 2 s before
  the u32 wrap, so every session exercises the unwrap) and runs ``drift_ppm`` fast.
- :class:`Faults`: per-frame probabilities of corrupting a byte, truncating a frame, inserting a
  garbage burst, shuffling bytes across a frame boundary, duplicating or dropping a frame.

:class:`BoardEmulator` writes the frames at ``rate_hz`` (absolute-deadline sleeps) to the master
side of a pty. Its stable path :attr:`BoardEmulator.link_path` is a symlink to the pty slave, as
udev gives a USB board a stable ``/dev/serial/by-id/...`` name. :meth:`unplug` closes the pty
(the reader's next read fails, the link disappears); :meth:`replug` opens a new pty, points the
link at it and, like a board that lost power, restarts the sequence and the device clock.

Console script ``sonologger_board_emulator`` runs one and prints the link path.
"""

from __future__ import annotations

import argparse
import math
import os
import time
from dataclasses import dataclass, field

import numpy as np

from rus_common.serial_link import PtyDevice, add_replug_arguments, serve
from sonologger_driver.protocol import (
    DEVICE_TIME_MOD,
    SEQ_MOD,
    STANDARD_GRAVITY_M_S2,
    encode_sample,
)

PROFILES = ('static', 'rock', 'spin')
LINK_NAME = 'ttySONO0'


def _rot_x(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _rot_y(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class MotionModel:
    """The board's motion and sensor errors. Angles in degrees; board frame S.

    roll_deg, pitch_deg: the rest tilt (R0 = Rx(roll) Ry(pitch), board -> earth, z up).
    profile: 'static' | 'rock' | 'spin'. amplitude_deg, period_s: the rock about board y.
    rate_dps: the spin about board z. accel_noise_m_s2, gyro_noise_rad_s: white noise std per
    sample. gyro_bias_rad_s: constant gyro offset.
    """

    roll_deg: float = 0.0
    pitch_deg: float = 0.0
    profile: str = 'static'
    amplitude_deg: float = 10.0
    period_s: float = 5.0
    rate_dps: float = 30.0
    accel_noise_m_s2: float = 0.015
    gyro_noise_rad_s: float = 0.0025
    gyro_bias_rad_s: tuple[float, float, float] = (0.002, -0.001, 0.0015)

    def __post_init__(self) -> None:
        if self.profile not in PROFILES:
            raise ValueError(f"MotionModel.profile: '{self.profile}' is not one of {PROFILES}")
        if not self.period_s > 0.0:
            raise ValueError('MotionModel.period_s: must be > 0')

    def truth(self, t_s: float) -> tuple[np.ndarray, np.ndarray]:
        """(R board -> earth (3, 3), angular velocity in the board frame, rad/s) at ``t_s``."""
        r0 = _rot_x(math.radians(self.roll_deg)) @ _rot_y(math.radians(self.pitch_deg))
        if self.profile == 'rock':
            w = 2.0 * math.pi / self.period_s
            a = math.radians(self.amplitude_deg)
            return r0 @ _rot_y(a * math.sin(w * t_s)), np.array([0.0, a * w * math.cos(w * t_s),
                                                                 0.0])
        if self.profile == 'spin':
            rate = math.radians(self.rate_dps)
            return r0 @ _rot_z(rate * t_s), np.array([0.0, 0.0, rate])
        return r0, np.zeros(3)


@dataclass(frozen=True)
class EmulatorConfig:
    """rate_hz: samples per second. seed: noise and fault RNG. drift_ppm: the board clock runs
    this much fast. device_time_start_us: the board clock at power-up. link_path: the stable
    symlink to create ('' = a fresh temporary directory)."""

    motion: MotionModel = field(default_factory=MotionModel)
    rate_hz: float = 200.0
    seed: int = 0
    drift_ppm: float = 30.0
    device_time_start_us: int = DEVICE_TIME_MOD - 2_000_000
    link_path: str = ''
    profile: str = ''             # shorthand for motion.profile (set by the node's parameter)

    def __post_init__(self) -> None:
        if self.profile and self.profile != self.motion.profile:
            object.__setattr__(self, 'motion', MotionModel(**{**self.motion.__dict__,
                                                              'profile': self.profile}))
        object.__setattr__(self, 'profile', self.motion.profile)
        if not 1.0 <= self.rate_hz <= 2000.0:
            raise ValueError(f'EmulatorConfig.rate_hz: 1..2000, got {self.rate_hz}')


class BoardModel:
    """Sample ``k`` of one power-up of the board: (seq, device_time_us, accel, gyro)."""

    def __init__(self, config: EmulatorConfig, rng: np.random.Generator) -> None:
        self.config = config
        self.rng = rng

    def sample(self, k: int) -> tuple[int, int, np.ndarray, np.ndarray]:
        c, m = self.config, self.config.motion
        t_s = k / c.rate_hz
        rot, omega = m.truth(t_s)
        accel = rot.T @ np.array([0.0, 0.0, STANDARD_GRAVITY_M_S2])      # specific force at rest
        accel = accel + self.rng.normal(0.0, m.accel_noise_m_s2, 3)
        gyro = omega + np.asarray(m.gyro_bias_rad_s) + self.rng.normal(0.0, m.gyro_noise_rad_s, 3)
        device_us = c.device_time_start_us + int(round(t_s * 1e6 * (1.0 + c.drift_ppm * 1e-6)))
        return k % SEQ_MOD, device_us % DEVICE_TIME_MOD, accel, gyro

    def frame(self, k: int) -> bytes:
        return encode_sample(*self.sample(k))


@dataclass
class Faults:
    """Per-frame fault probabilities (0 = never). ``apply`` returns the bytes to send for one
    frame and counts what it injected in ``injected``."""

    corrupt: float = 0.0            # flip bits in one random byte
    truncate: float = 0.0           # send only a random prefix
    garbage: float = 0.0            # a burst of 1..64 random bytes before the frame
    shuffle: float = 0.0            # permute a random span across this frame and the next
    duplicate: float = 0.0          # send the frame twice
    drop: float = 0.0               # do not send it (a sequence gap)
    injected: dict[str, int] = field(default_factory=dict)
    _held: bytes = field(default=b'', init=False, repr=False)

    def any(self) -> bool:
        return any((self.corrupt, self.truncate, self.garbage, self.shuffle, self.duplicate,
                    self.drop))

    def _count(self, name: str) -> None:
        self.injected[name] = self.injected.get(name, 0) + 1

    def apply(self, frame: bytes, rng: np.random.Generator) -> bytes:
        out = bytearray()
        if self._held:                      # the first half of a shuffle pair
            pair = bytearray(self._held + frame)
            self._held = b''
            i, j = sorted(rng.integers(0, len(pair), 2))
            span = pair[i:j + 1]
            rng.shuffle(span)
            pair[i:j + 1] = span
            return bytes(pair)
        if rng.random() < self.drop:
            self._count('drop')
            return b''
        if rng.random() < self.garbage:
            self._count('garbage')
            out += rng.integers(0, 256, int(rng.integers(1, 65)), dtype=np.uint8).tobytes()
        body = bytearray(frame)
        if rng.random() < self.corrupt:
            self._count('corrupt')
            body[int(rng.integers(0, len(body)))] ^= int(rng.integers(1, 256))
        if rng.random() < self.truncate:
            self._count('truncate')
            body = body[:int(rng.integers(1, len(body)))]
        if rng.random() < self.shuffle:
            self._count('shuffle')
            self._held = bytes(out + body)
            return b''
        out += body
        if rng.random() < self.duplicate:
            self._count('duplicate')
            out += body
        return bytes(out)


class BoardEmulator(PtyDevice):
    """The board on a pty (:class:`rus_common.serial_link.PtyDevice`). ``start()`` / ``stop()``;
    ``unplug()`` / ``replug()``; ``faults`` may be changed at any time. Thread-safe for those
    calls."""

    link_name = LINK_NAME
    temp_prefix = 'sonologger-'
    thread_name = 'sonologger_board'

    def __init__(self, config: EmulatorConfig | None = None) -> None:
        self.config = config if config is not None else EmulatorConfig()
        super().__init__(self.config.link_path)
        self.faults = Faults()
        self.frames_written = 0      # frames generated while plugged (sent or dropped)
        self.bytes_written = 0
        self.overflow_drops = 0      # frames dropped because nobody read and the pty was full
        self._rng = np.random.default_rng(self.config.seed)
        self._board: BoardModel | None = None
        self._k = 0

    def _power_up(self) -> None:
        """Like a board that lost power: sequence 0, the device clock reset."""
        self._board = BoardModel(self.config, self._rng)
        self._k = 0

    # ------------------------------------------------------------------ writer
    def _run(self) -> None:
        period = 1.0 / self.config.rate_hz
        next_t = time.monotonic()
        while not self._stop.is_set():
            next_t += period
            delay = next_t - time.monotonic()
            if delay > 0.0:
                time.sleep(delay)
            elif delay < -0.5:            # far behind (machine stalled): do not burst-catch-up
                next_t = time.monotonic()
            self._tick()

    def _tick(self) -> None:
        with self._lock:
            if self._master is None or self._board is None:
                return
            frame = self._board.frame(self._k)
            self._k += 1
            self.frames_written += 1
            data = self.faults.apply(frame, self._rng) if self.faults.any() else frame
            if not data:
                return
            try:
                n = os.write(self._master, data)
                self.bytes_written += n
            except BlockingIOError:
                self.overflow_drops += 1      # a UART with nobody listening
            except OSError:
                pass


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description='Sonologger IMU board emulator on a pty.')
    ap.add_argument('--rate', type=float, default=200.0, help='samples per second')
    ap.add_argument('--profile', choices=PROFILES, default='rock')
    ap.add_argument('--seed', type=int, default=0)
    ap.add_argument('--link', default='', help='stable symlink path (default: a temp dir)')
    for name in ('corrupt', 'truncate', 'garbage', 'shuffle', 'duplicate', 'drop'):
        ap.add_argument(f'--{name}', type=float, default=0.0, metavar='P',
                        help=f'per-frame probability of a {name} fault')
    add_replug_arguments(ap)
    a = ap.parse_args(argv)
    emu = BoardEmulator(EmulatorConfig(rate_hz=a.rate, seed=a.seed, link_path=a.link,
                                       motion=MotionModel(profile=a.profile)))
    emu.faults = Faults(corrupt=a.corrupt, truncate=a.truncate, garbage=a.garbage,
                        shuffle=a.shuffle, duplicate=a.duplicate, drop=a.drop)
    serve(emu, a, lambda: f'# pty slave {emu.slave_path}; {a.rate:g} Hz, profile '
                          f'{a.profile}; sonologger_driver --ros-args -p '
                          f'device:={emu.link_path}')


if __name__ == '__main__':
    main()
