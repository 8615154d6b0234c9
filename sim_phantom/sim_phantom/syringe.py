"""Syringe-driven volume: the tube under the bench pad or the phantom's lumen (pure, time in ns).

A schedule is scenario data: a list of events, each a volume change delivered at a constant rate
over ``duration_s`` (injections positive, withdrawals negative). The live phantom_sim node also
queues events at run time (its syringe service). The plunger never goes below empty or beyond the
barrel (``capacity_ml``, 500 mL as on the bench): the volume is clipped to 0..capacity.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import yaml

NS_PER_S = 1_000_000_000


class SyringeError(ValueError):
    """A schedule or command is malformed."""


@dataclass(frozen=True)
class SyringeEvent:
    t_s: float          # start time [s] from the start of the scenario
    volume_ml: float    # volume delivered into the line [mL]; negative = withdrawal
    duration_s: float   # delivery time [s]; the rate is constant over it

    def __post_init__(self) -> None:
        if not self.t_s >= 0.0:
            raise SyringeError(f'event t_s must be >= 0, got {self.t_s}')
        if not self.duration_s > 0.0:
            raise SyringeError(f'event duration_s must be > 0, got {self.duration_s}')
        if not abs(self.volume_ml) < 1.0e4:
            raise SyringeError(f'event volume_ml out of range: {self.volume_ml}')


@dataclass(frozen=True)
class SyringeSchedule:
    """Initial line volume and the events of one scenario."""

    initial_ml: float
    events: tuple[SyringeEvent, ...]
    capacity_ml: float = 500.0

    @classmethod
    def from_dict(cls, data: dict) -> SyringeSchedule:
        try:
            events = tuple(SyringeEvent(float(e['t_s']), float(e['volume_ml']),
                                        float(e['duration_s'])) for e in data.get('events', []))
            out = cls(float(data.get('initial_ml', 0.0)), events,
                      float(data.get('capacity_ml', 500.0)))
        except (KeyError, TypeError) as exc:
            raise SyringeError(f'malformed syringe schedule: {exc!r}') from exc
        if not 0.0 <= out.initial_ml <= out.capacity_ml:
            raise SyringeError(f'initial_ml {out.initial_ml} outside 0..{out.capacity_ml}')
        return out

    @classmethod
    def from_yaml(cls, path: str | Path) -> SyringeSchedule:
        with open(path, encoding='utf-8') as f:
            data = yaml.safe_load(f) or {}
        return cls.from_dict(data.get('syringe', data))


class Syringe:
    """Line volume over time from a schedule plus events queued at run time."""

    def __init__(self, schedule: SyringeSchedule | None = None) -> None:
        schedule = schedule or SyringeSchedule(0.0, ())
        self.capacity_ml = schedule.capacity_ml
        self._initial_ml = schedule.initial_ml
        self._events: list[tuple[int, int, float]] = []  # (start_ns, end_ns, rate ml/ns)
        for e in schedule.events:
            self._add(int(e.t_s * NS_PER_S), e.volume_ml, e.duration_s)

    def _add(self, start_ns: int, volume_ml: float, duration_s: float) -> None:
        dur_ns = max(1, int(duration_s * NS_PER_S))
        self._events.append((start_ns, start_ns + dur_ns, volume_ml / dur_ns))
        self._events.sort()

    def command(self, t_ns: int, volume_ml: float, duration_s: float) -> None:
        """Queue an event starting at ``t_ns`` (the live syringe service)."""
        SyringeEvent(t_ns / NS_PER_S, volume_ml, duration_s)
        self._add(t_ns, volume_ml, duration_s)

    def volume_ml(self, t_ns: int) -> float:
        """Line volume at ``t_ns``. The plunger stops at empty and at full: each event's
        contribution is clipped to 0..capacity in start order (overlapping events are summed)."""
        v = self._initial_ml
        for start, end, rate in self._events:
            if t_ns <= start:
                break
            v = min(max(v + rate * (min(t_ns, end) - start), 0.0), self.capacity_ml)
        return v

    def busy(self, t_ns: int) -> bool:
        return any(start <= t_ns < end for start, end, _ in self._events)
