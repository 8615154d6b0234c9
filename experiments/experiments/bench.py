"""What every force-bench experiment needs from a bench, whichever runs it.

Two benches run the same experiments (``experiments.force_bench``): :class:`LiveBench`
(``experiments.live``: the sim_force stack as real processes over DDS and TCP, in real time) and
:class:`LockstepBench` (``experiments.lockstep_bench``: the same cores stepped on one simulated
clock in this process, deterministic and faster than real time). Both record what the
experimenter's driver records (``ft/wrench`` |F|, ``fr5/tcp_pose`` z, ``safety/state``) and take
the same actions (admittance set point and loop switch, syringe events). This module holds the
recording and the waits, written once against the bench's own clock (``now_ns``, ``sleep``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

NS = 1_000_000_000


class BenchError(RuntimeError):
    """The stack did not come up or did not do what an experiment needs."""


@dataclass
class Recording:
    """Append-only samples; arrays on demand. Times are the bench clock's nanoseconds."""

    force_t: list[int] = field(default_factory=list)
    force_n: list[float] = field(default_factory=list)
    tcp_t: list[int] = field(default_factory=list)
    tcp_z: list[float] = field(default_factory=list)
    safety: list[tuple[int, int, str]] = field(default_factory=list)

    def arrays(self, since_ns: int = 0) -> dict[str, np.ndarray]:
        ft, f = np.array(self.force_t, dtype=np.int64), np.array(self.force_n)
        tt, z = np.array(self.tcp_t, dtype=np.int64), np.array(self.tcp_z)
        a, b = ft >= since_ns, tt >= since_ns
        return {'force_t': ft[a], 'force_n': f[a], 'tcp_t': tt[b], 'tcp_z': z[b]}


class Bench:
    """The experimenter's view of one session. Subclasses give the clock, the recording and the
    actions."""

    def now_ns(self) -> int:
        raise NotImplementedError

    def sleep(self, seconds: float) -> None:
        raise NotImplementedError

    def recent_force(self, window_s: float) -> tuple[np.ndarray, np.ndarray]:
        """(stamps ns, |F|) of the last ``window_s`` of ft/wrench."""
        raise NotImplementedError

    def mean_force(self, window_s: float = 1.0) -> float:
        t, f = self.recent_force(window_s)
        return float(f.mean()) if f.size else math.nan

    def wait_settled(self, target_n: float, band_n: float = 0.08, stable_s: float = 2.0,
                     timeout_s: float = 120.0) -> float:
        """Until the 1 s mean |F| stays within band of target for stable_s; returns seconds.

        The band is wider than the admittance dead band (0.05 N): inside the dead band the loop
        stops, the tissue creeps, and the 1 s mean can sit just outside 0.05 N for minutes while
        v_z = e / B_z corrects at tens of um/s (seen at 4 N: 3.943 N after 150 s). Settling only
        starts a recording; what the experiments report is measured over the hold after it."""
        t0 = self.now_ns()
        since = None
        while self.now_ns() - t0 < timeout_s * NS:
            self.sleep(0.1)
            m = self.mean_force(1.0)
            now = self.now_ns()
            if math.isfinite(m) and abs(m - target_n) <= band_n:
                since = since if since is not None else now
                if now - since >= stable_s * NS:
                    return (now - t0) / NS
            else:
                since = None
        raise BenchError(f'|F| did not settle at {target_n} N within {timeout_s:g} s '
                         f'(1 s mean {self.mean_force(1.0):.3f} N)')
