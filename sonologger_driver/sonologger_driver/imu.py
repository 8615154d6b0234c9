"""The IMU stream core: bytes in, host-stamped fused samples out. Pure (time is an argument).

:class:`ImuPipeline` chains the :class:`~sonologger_driver.protocol.FrameParser`, the
:class:`~sonologger_driver.clock.HostClockMapper` and :class:`~sonologger_driver.fusion.Fusion6`.
The fusion step uses the *device* time between consecutive samples (exact, no host jitter); a
gap longer than ``max_gap_s`` (lost frames, a stall) integrates one nominal period instead and is
counted. :meth:`ImuPipeline.reset` starts a new connection: buffered bytes, sequence, clock
estimate and orientation are forgotten; the parser's counters are kept.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from sonologger_driver.clock import HostClockMapper, Unwrapper
from sonologger_driver.fusion import Fusion6
from sonologger_driver.protocol import FrameParser


class ImuReading(NamedTuple):
    """One sample ready to publish. Board frame S; SI units.

    t_ns: host time of the sampling instant (the host clock the frames are stamped on), ns.
    quaternion: (w, x, y, z) of the board in the fusion's earth frame (NWU, heading arbitrary).
    """

    seq: int
    device_time_us: int
    t_ns: int
    accel_m_s2: np.ndarray
    gyro_rad_s: np.ndarray
    quaternion: tuple[float, float, float, float]


class ImuPipeline:
    """Parser + clock mapping + fusion for one board."""

    def __init__(self, fusion: Fusion6 | None = None, clock: HostClockMapper | None = None,
                 max_gap_s: float = 0.1) -> None:
        self.parser = FrameParser()
        self.clock = clock if clock is not None else HostClockMapper()
        self.fusion = fusion if fusion is not None else Fusion6()
        self.nominal_dt_s = 1.0 / self.fusion.rate_hz
        self.max_gap_us = int(max_gap_s * 1e6)
        self.long_gaps = 0
        self._unwrap = Unwrapper()
        self._last_us: int | None = None

    def reset(self) -> None:
        self.parser.reset()
        self.clock.reset()
        self.fusion.reset()
        self._unwrap.reset()
        self._last_us = None

    def feed(self, data: bytes, t_recv_ns: int) -> list[ImuReading]:
        """Bytes read at host time ``t_recv_ns`` (ns) -> the samples they completed."""
        samples = self.parser.feed(data)
        stamps = self.clock.map_batch([s.device_time_us for s in samples], t_recv_ns)
        out = []
        for s, t_ns in zip(samples, stamps, strict=True):
            u = self._unwrap.unwrap(s.device_time_us)
            dt = self.nominal_dt_s
            if self._last_us is not None:
                step = u - self._last_us
                if 0 < step <= self.max_gap_us:
                    dt = step * 1e-6
                else:
                    self.long_gaps += 1
            self._last_us = u
            q = self.fusion.update(s.gyro_rad_s, s.accel_m_s2, dt)
            out.append(ImuReading(s.seq, s.device_time_us, t_ns, s.accel_m_s2, s.gyro_rad_s, q))
        return out
