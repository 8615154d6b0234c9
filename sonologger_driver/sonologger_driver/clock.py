"""Device time -> host time: one host clock stamps the IMU samples and the ultrasound frames. Pure.

The board stamps each sample with its own free-running microsecond counter (u32, wraps every
71.6 min, crystal drift of tens of ppm). The host only knows when bytes *arrived*, which is the
sampling instant plus a latency that is never negative and varies (USB polling, the serial
driver's latency timer, the reader thread). So for every sample

    o = t_receive_host - t_device = offset(t_device) + latency >= offset(t_device)

and the smallest ``o`` seen over a window is the offset plus the smallest latency, the tightest
bound there is. :class:`HostClockMapper` keeps the minimum of ``o`` per block of ``block_s`` of
device time over the last ``window_s``, fits the drift (the slope of those minima against device
time, least squares) and lowers the line until it passes under every block minimum. A sample's
host stamp is ``t_device + offset(t_device)``, never later than its own receive time and never
earlier than the previous stamp.

A device clock that jumps (board reset, replug) or a host that sees samples arrive impossibly
early resets the estimate (counted in ``resets``); so does a latency above ``reset_threshold_s``
that persists for a whole block.

All times are integer nanoseconds of one host clock (the node uses ``time.monotonic_ns``) and
integer microseconds of the device clock; nothing here reads a clock.
"""

from __future__ import annotations

from collections import deque

DEVICE_TIME_MOD = 1 << 32


class Unwrapper:
    """Unwraps a counter modulo ``modulus``: a step of less than half the range forwards counts
    forwards, anything else backwards (a reset or a stale value)."""

    def __init__(self, modulus: int = DEVICE_TIME_MOD) -> None:
        self.modulus = int(modulus)
        self._last_raw: int | None = None
        self._value = 0

    def reset(self) -> None:
        self._last_raw = None
        self._value = 0

    def unwrap(self, raw: int) -> int:
        """The unwrapped value; the first raw value is returned as is."""
        raw = int(raw) % self.modulus
        if self._last_raw is None:
            self._value = raw
        else:
            delta = (raw - self._last_raw) % self.modulus
            if delta >= self.modulus // 2:
                delta -= self.modulus
            self._value += delta
        self._last_raw = raw
        return self._value


class HostClockMapper:
    """Maps device timestamps (u32 us) to host time (int ns) with offset and drift estimation.

    window_s: how much device time the offset/drift fit looks back over, s.
    block_s: one minimum of (receive - device) is kept per block of device time, s.
    reset_threshold_s: a residual beyond this resets the estimate (immediately when a sample
      would arrive before it was taken; after a whole block when every sample is late by more).
    max_drift_ppm: fitted slopes are clipped to this (crystals are within +-100 ppm).
    """

    def __init__(self, window_s: float = 20.0, block_s: float = 1.0,
                 reset_threshold_s: float = 0.5, max_drift_ppm: float = 500.0) -> None:
        if not (block_s > 0.0 and window_s >= 2.0 * block_s):
            raise ValueError('HostClockMapper: need block_s > 0 and window_s >= 2 block_s')
        if not reset_threshold_s > 0.0 or not max_drift_ppm >= 0.0:
            raise ValueError('HostClockMapper: reset_threshold_s > 0, max_drift_ppm >= 0')
        self.block_ns = int(round(block_s * 1e9))
        self.window_blocks = int(window_s / block_s)
        self.reset_threshold_ns = int(round(reset_threshold_s * 1e9))
        self.max_drift = max_drift_ppm * 1e-6
        self.resets = 0
        self.samples = 0
        self._unwrap = Unwrapper()
        self.reset(count=False)

    def reset(self, count: bool = True) -> None:
        """Forget the estimate (a new connection: the board's clock may have restarted)."""
        if count:
            self.resets += 1
        self._unwrap.reset()
        self._origin_us: int | None = None
        self._blocks: deque[tuple[int, int, int]] = deque()   # (block index, d_ns, min o_ns)
        self._a = 0.0                # offset line: o(d) = a + b (d - d_ref)
        self._b = 0.0
        self._d_ref = 0
        self._late_since_d: int | None = None
        self._last_stamp: int | None = None

    # ------------------------------------------------------------------ estimate
    @property
    def offset_ns(self) -> int:
        """Current offset estimate at the newest sample (host ns - device ns since the origin)."""
        return int(round(self._a + self._b * (self._blocks[-1][1] - self._d_ref))) \
            if self._blocks else 0

    @property
    def drift_ppm(self) -> float:
        """Fitted host-minus-device rate, ppm (positive: the device clock runs slow)."""
        return self._b * 1e6

    def _line(self, d_ns: int) -> float:
        return self._a + self._b * (d_ns - self._d_ref)

    def _refit(self) -> None:
        pts = list(self._blocks)
        done = pts[:-1]                     # the current block's minimum is still settling
        if len(done) >= 2:
            n = len(done)
            md = sum(p[1] for p in done) / n
            mo = sum(p[2] for p in done) / n
            sdd = sum((p[1] - md) ** 2 for p in done)
            b = sum((p[1] - md) * (p[2] - mo) for p in done) / sdd if sdd > 0 else 0.0
            b = max(-self.max_drift, min(self.max_drift, b))
            self._d_ref, self._b = int(md), b
            self._a = mo
        else:
            self._d_ref, self._b = pts[-1][1], 0.0
            self._a = float(min(p[2] for p in pts))
        # Lower the line until it passes under every block minimum (latency >= 0).
        self._a -= max(0.0, max(self._line(p[1]) - p[2] for p in pts))

    # ------------------------------------------------------------------ mapping
    def map(self, device_time_us: int, t_recv_ns: int) -> int:
        """Host time (ns) of the sample stamped ``device_time_us`` by the board and received at
        host time ``t_recv_ns``."""
        return self.map_batch([device_time_us], t_recv_ns)[0]

    def map_batch(self, device_times_us: list[int], t_recv_ns: int) -> list[int]:
        """Host times (ns) of samples that arrived together at ``t_recv_ns``, in order. The
        newest of them bounds the offset best, so it updates the estimate before any is
        stamped (the older ones of a burst are not all pushed to the receive time)."""
        if not device_times_us:
            return []
        us = [self._unwrap.unwrap(t) for t in device_times_us]
        if self._origin_us is None:
            self._origin_us = us[0]
        ds = [(u - self._origin_us) * 1000 for u in us]
        for i in range(1, len(ds)):             # the board restarted inside this batch
            if ds[i] < ds[i - 1] - self.reset_threshold_ns:
                head = self._stamp(ds[:i], t_recv_ns)
                return head + self._restart(device_times_us[i:], t_recv_ns)
        d = ds[-1]
        o = t_recv_ns - d
        if self._blocks:
            residual = o - self._line(d)
            if d < self._blocks[-1][1] - self.reset_threshold_ns \
                    or residual < -self.reset_threshold_ns:
                return self._restart(device_times_us, t_recv_ns)
            if residual > self.reset_threshold_ns:
                if self._late_since_d is None:
                    self._late_since_d = d
                elif d - self._late_since_d >= self.block_ns:
                    return self._restart(device_times_us, t_recv_ns)
            else:
                self._late_since_d = None
        self.samples += len(ds)
        k = d // self.block_ns
        if self._blocks and self._blocks[-1][0] == k:
            if o < self._blocks[-1][2]:
                self._blocks[-1] = (k, d, o)
                self._refit()
        else:
            self._blocks.append((k, d, o))
            while self._blocks[0][0] <= k - self.window_blocks:
                self._blocks.popleft()
            self._refit()
        return self._stamp(ds, t_recv_ns)

    def _stamp(self, ds: list[int], t_recv_ns: int) -> list[int]:
        out = []
        last = self._last_stamp
        for d in ds:
            stamp = int(round(d + self._line(d))) if self._blocks else t_recv_ns
            if last is not None:
                stamp = max(stamp, last + 1)
            stamp = min(stamp, t_recv_ns)
            out.append(stamp)
            last = stamp
        self._last_stamp = last
        return out

    def _restart(self, device_times_us: list[int], t_recv_ns: int) -> list[int]:
        last = self._last_stamp
        self.reset()
        self._last_stamp = last                 # stamps stay monotonic across the restart
        return self.map_batch(device_times_us, t_recv_ns)
