"""Scripted inputs for exercising the safety stack without a robot: a force ramp and command
streams that stop part-way. Used by the README demo and the graph tests. Times in seconds."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class RampScenario:
    peak_n: float = 6.0           # ramp 0 -> peak -> 0 along the probe's beam axis
    rise_s: float = 6.0
    hold_s: float = 1.0
    dimc_stop_s: float = 15.0     # DIMC stream stops here (command loss)
    end_s: float = 16.5
    dimc_wy_rad_s: float = 0.02   # a small in-plane correction, passed through below 5 N

    def force_n(self, t_s: float) -> float:
        """Contact force at ``t_s`` after the start: up, hold at the peak, down, then zero."""
        if t_s <= 0.0:
            return 0.0
        if t_s < self.rise_s:
            return self.peak_n * t_s / self.rise_s
        if t_s < self.rise_s + self.hold_s:
            return self.peak_n
        down = t_s - self.rise_s - self.hold_s
        return max(0.0, self.peak_n * (1.0 - down / self.rise_s))

    def dimc_active(self, t_s: float) -> bool:
        return t_s < self.dimc_stop_s
