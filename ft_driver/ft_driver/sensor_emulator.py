"""A simulated PX6D on a pty: DATA frames at 1 kHz, START / STOP / TARE honoured and acked,
fault injection, and unplug / replug behind a stable path.

The sensor model (:class:`SensorModel`): the reading, in the sensor's own axes, is
``bias + load - zero + noise``, where ``load`` is the wrench the probe applies to the tissue
(probe frame, set by the test or the operator: ``emulator.load = (0, 0, 5, 0, 0, 0)`` is
pressing with 5 N) turned into sensor axes by the inverse of ``mount`` (the axis map the
driver's ``axes`` parameter must undo), ``bias`` the untared offset (the probe's weight, the
sensor's drift) and ``zero`` what TARE captured. A power-up (replug) forgets the zero and stops
the stream: the driver must send START and tare again.

Streaming follows the sensor's clock, not the host's scheduler: every wake-up of the writer
sends all the frames due since the last one (a host thread's sleeps overshoot; a real sensor's
do not), so the average rate is ``rate_hz`` even when single periods are late. Behind by more
than 0.2 s (the machine stalled), it skips ahead instead of bursting.

:class:`Faults`: per-frame probabilities of corrupting one byte, dropping the frame, or a garbage
burst before it; :meth:`SensorEmulator.stall` stops the stream for a while with the port open;
:meth:`SensorEmulator.unplug` closes the pty (reads fail, the link path disappears) and
:meth:`SensorEmulator.replug` opens a new one behind the same link, as udev gives a USB device a
stable ``/dev/serial/by-id/...`` name.

Fed mode (``EmulatorConfig(fed=True)``): the frames carry the samples a simulator hands to
:meth:`SensorEmulator.feed` (phantom_sim: the world's raw F/T in sensor axes, one per 1 kHz
physics step) instead of the model's ``bias + load + noise``; the sensor's clock is then the
simulator's. TARE zeroes at the mean of the last fed samples.

Console script ``ft_sensor_emulator`` runs one and prints the link path.
"""

from __future__ import annotations

import argparse
import collections
import os
import time
from dataclasses import dataclass, field

import numpy as np

from ft_driver.axes import AxisMap
from ft_driver.protocol import (
    CMD_START,
    CMD_STOP,
    CMD_TARE,
    NOMINAL_RATE_HZ,
    FrameParser,
    encode_ack,
    encode_wrench,
)
from rus_common.serial_link import PtyDevice, add_replug_arguments, serve

LINK_NAME = 'ttyPX6D0'
MAX_BEHIND_S = 0.2


@dataclass(frozen=True)
class EmulatorConfig:
    """rate_hz: DATA frames per second. mount: the sensor's axes as mounted (an axis-map string,
    probe <- sensor; the driver's ``axes`` must equal it). bias: the untared reading, sensor axes
    [N, N m] (default: a 0.3 kg probe hanging on the sensor's -z, plus small offsets).
    noise_n, noise_nm: white noise std per force / torque component. seed: RNG.
    autostart: stream at power-up without START (ours: the sensor waits for START).
    link_path: the stable symlink ('' = a fresh temporary directory).
    fed: the samples come from :meth:`SensorEmulator.feed` (a simulator), not the model."""

    rate_hz: float = NOMINAL_RATE_HZ
    mount: str = 'x,y,z'
    bias: tuple[float, float, float, float, float, float] = (0.12, -0.08, -2.94, 0.004, -0.003,
                                                             0.001)
    noise_n: float = 0.02
    noise_nm: float = 0.0005
    seed: int = 0
    autostart: bool = False
    link_path: str = ''
    fed: bool = False

    def __post_init__(self) -> None:
        if not 1.0 <= self.rate_hz <= 5000.0:
            raise ValueError(f'EmulatorConfig.rate_hz: 1..5000, got {self.rate_hz}')
        AxisMap.parse(self.mount)


class SensorModel:
    """The sensor's reading, one power-up: ``sample()`` in sensor axes."""

    def __init__(self, config: EmulatorConfig, rng: np.random.Generator) -> None:
        self.config = config
        self.rng = rng
        self.to_sensor = AxisMap.parse(config.mount).inverse()
        self.zero = np.zeros(6)
        self.streaming = config.autostart
        self.tares = 0

    def clean(self, load_probe) -> np.ndarray:
        return np.asarray(self.config.bias, float) + np.asarray(self.to_sensor.wrench(load_probe))

    def sample(self, load_probe) -> np.ndarray:
        c = self.config
        noise = np.concatenate((self.rng.normal(0.0, c.noise_n, 3),
                                self.rng.normal(0.0, c.noise_nm, 3)))
        return self.clean(load_probe) - self.zero + noise

    def tare(self, load_probe) -> None:
        self.zero = self.clean(load_probe)
        self.tares += 1


@dataclass
class Faults:
    """Per-frame fault probabilities (0 = never); ``injected`` counts what was done."""

    corrupt: float = 0.0            # XOR one random byte with a non-zero value
    drop: float = 0.0               # do not send the frame
    garbage: float = 0.0            # 1..32 random bytes before the frame
    injected: dict[str, int] = field(default_factory=dict)

    def any(self) -> bool:
        return bool(self.corrupt or self.drop or self.garbage)

    def _count(self, name: str, n: int = 1) -> None:
        self.injected[name] = self.injected.get(name, 0) + n

    def apply(self, frame: bytes, rng: np.random.Generator) -> bytes:
        if rng.random() < self.drop:
            self._count('drop')
            return b''
        out = b''
        if rng.random() < self.garbage:
            g = rng.integers(0, 256, int(rng.integers(1, 33)), dtype=np.uint8).tobytes()
            self._count('garbage')
            self._count('garbage_bytes', len(g))
            out = g
        body = bytearray(frame)
        if rng.random() < self.corrupt:
            self._count('corrupt')
            body[int(rng.integers(0, len(body)))] ^= int(rng.integers(1, 256))
        return out + bytes(body)


class SensorEmulator(PtyDevice):
    """The PX6D on a pty (:class:`rus_common.serial_link.PtyDevice`). ``start()`` / ``stop()``;
    ``unplug()`` / ``replug()``; ``stall(s)``; ``load`` and ``faults`` may be changed at any
    time."""

    link_name = LINK_NAME
    temp_prefix = 'px6d-'
    thread_name = 'px6d_emulator'

    def __init__(self, config: EmulatorConfig | None = None) -> None:
        self.config = config if config is not None else EmulatorConfig()
        super().__init__(self.config.link_path)
        self.load: tuple[float, ...] = (0.0,) * 6     # probe frame: what the probe applies
        self.faults = Faults()
        self.frames_sent = 0            # DATA frames generated while streaming (sent or dropped)
        self.bytes_written = 0
        self.overflow_drops = 0         # writes the full pty refused or cut (nobody reading)
        self.commands: list[int] = []   # commands received, in order
        self.parser = FrameParser()     # host -> sensor
        self._rng = np.random.default_rng(self.config.seed)
        self.model: SensorModel | None = None
        self._stall_until = 0.0
        backlog = max(1, int(MAX_BEHIND_S * self.config.rate_hz))
        self._fed: collections.deque = collections.deque(maxlen=backlog)
        self._recent: collections.deque = collections.deque(maxlen=20)
        self.fed_dropped = 0            # fed samples older than the backlog (writer starved)

    def feed(self, sample) -> None:
        """Fed mode: one raw sample (sensor axes [N, N m]) at the simulator's sensor rate."""
        if len(self._fed) == self._fed.maxlen:
            self.fed_dropped += 1
        self._fed.append(sample)

    @property
    def streaming(self) -> bool:
        return self.model is not None and self.model.streaming

    def _power_up(self) -> None:
        """The sensor powers up: no zero, not streaming."""
        self.model = SensorModel(self.config, self._rng)
        self.parser.reset()

    def stall(self, seconds: float) -> None:
        """Send nothing for ``seconds`` with the port open (a hung sensor)."""
        self._stall_until = time.monotonic() + seconds

    # ------------------------------------------------------------------ writer
    def _run(self) -> None:
        if self.config.fed:
            return self._run_fed()
        period = 1.0 / self.config.rate_hz
        next_t = time.monotonic()
        while not self._stop.is_set():
            now = time.monotonic()
            self._read_commands()
            due = 0
            while next_t <= now:
                due += 1
                next_t += period
            if now - next_t > MAX_BEHIND_S:
                next_t, due = now, 1
            if due:
                self._send(due)
            delay = next_t - time.monotonic()
            if delay > 0.0:
                time.sleep(min(delay, 0.002))

    def _run_fed(self) -> None:
        """Send what the simulator fed, as it comes (its clock is the sensor's)."""
        while not self._stop.is_set():
            self._read_commands()
            samples = []
            while self._fed:
                samples.append(self._fed.popleft())
            if samples:
                self._recent.extend(samples[-self._recent.maxlen:])
                self._send(len(samples), samples)
            time.sleep(0.001)

    def _read_commands(self) -> None:
        with self._lock:
            if self._master is None:
                return
            try:
                data = os.read(self._master, 4096)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                return
            for frame in self.parser.feed(data):
                self._command(frame.command)

    def _command(self, cmd: int) -> None:
        m = self.model
        if m is None:
            return
        self.commands.append(cmd)
        if cmd == CMD_START:
            m.streaming = True
        elif cmd == CMD_STOP:
            m.streaming = False
        elif cmd == CMD_TARE:
            if self.config.fed:
                if self._recent:
                    m.zero = np.mean(np.asarray(self._recent, dtype=float), axis=0)
                    m.tares += 1
            else:
                m.tare(self.load)
        else:
            return
        self._write(encode_ack(cmd))

    def _write(self, data: bytes) -> bool:
        try:
            n = os.write(self._master, data)
            self.bytes_written += n
            return n == len(data)             # a partial write: the rest is lost, as on a UART
        except BlockingIOError:
            return False                  # a UART with nobody listening
        except OSError:
            return False

    def _send(self, n: int, fed: list | None = None) -> None:
        with self._lock:
            m = self.model
            if self._master is None or m is None or not m.streaming:
                return
            if time.monotonic() < self._stall_until:
                return
            chunks = []
            for i in range(n):
                reading = (m.sample(self.load) if fed is None
                           else np.asarray(fed[i], dtype=float) - m.zero)
                frame = encode_wrench(reading)
                self.frames_sent += 1
                chunks.append(self.faults.apply(frame, self._rng) if self.faults.any()
                              else frame)
            data = b''.join(chunks)
            if data and not self._write(data):
                self.overflow_drops += 1


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description='PaXini PX6D F/T sensor emulator on a pty.')
    ap.add_argument('--rate', type=float, default=NOMINAL_RATE_HZ, help='frames per second')
    ap.add_argument('--mount', default='x,y,z', help="sensor axes as mounted (e.g. '-y,x,z')")
    ap.add_argument('--fz', type=float, default=0.0, help='probe-frame force Fz [N] applied')
    ap.add_argument('--seed', type=int, default=0)
    ap.add_argument('--link', default='', help='stable symlink path (default: a temp dir)')
    for name in ('corrupt', 'drop', 'garbage'):
        ap.add_argument(f'--{name}', type=float, default=0.0, metavar='P',
                        help=f'per-frame probability of a {name} fault')
    add_replug_arguments(ap)
    a = ap.parse_args(argv)
    emu = SensorEmulator(EmulatorConfig(rate_hz=a.rate, mount=a.mount, seed=a.seed,
                                        link_path=a.link))
    emu.load = (0.0, 0.0, a.fz, 0.0, 0.0, 0.0)
    emu.faults = Faults(corrupt=a.corrupt, drop=a.drop, garbage=a.garbage)
    serve(emu, a, lambda: f'# pty slave {emu.slave_path}; {a.rate:g} Hz; ft_driver '
                          f'--ros-args -p device:={emu.link_path}')


if __name__ == '__main__':
    main()
