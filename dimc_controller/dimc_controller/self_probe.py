"""The 60 s robot self-probe: how the image answers each axis of motion. ROS-free.

Once the mask area reaches ``start_area`` (0.010), the probe moves one axis at a time in the order
theta_x, theta_y, theta_z, x, y. Each slot is ``move_s`` (1.5 s) of motion at 3 deg/s or 5 mm/s
(4.5 deg or 7.5 mm), then ``rest_s`` (1.5 s) of rest; per axis two + slots then two - slots, so
every axis ends where it began: 20 slots, 60 s. The commands go through the safety supervisor like
every other (``dimc/cmd_twist``; the beam axis stays the force loop's).

Per slot, the change of dx, of the area and of the measured displacement along the axis is taken
between the rest before the slot and the slot's own rest (the mean over the last ``settle_s`` of
each rest, when the image has caught up with the pose). A slot counts if it has at least
``min_frames`` frames and the mask is visible in at least half of them. Per axis, the gains are the
least-squares slopes of d(dx) and d(area) against the displacement (through the origin: no motion,
no change), with their R^2 and the sign agreement (the fraction of counted slots whose own ratio
has the fitted sign).

Selection (theta_z excluded from both, it spins the image about the beam): the centring axis is the
rotation (theta_x or theta_y: see ``CENTRING_AXES``) with the largest |dx gain| among those with
sign agreement >= 0.7 and |gain| >= 0.002; the search axes are the others (translations
included) ranked by |area gain|, the best two, then the centring axis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from dimc_controller.axes import (
    AXES,
    CENTRING_AXES,
    ROTATION_AXES,
    SEARCH_AXES,
    Pose,
    PoseHistory,
    axis_twist,
    coord_index,
    coords,
)

Twist = tuple[float, float, float, float, float, float]
ZERO: Twist = (0.0,) * 6
MIN_SIGN_AGREEMENT = 0.7

MIN_DX_GAIN = 0.002
SEARCH_AXIS_COUNT = 2


class SelfProbeError(RuntimeError):
    """The self-probe could not produce a usable result (no axis qualifies, nothing seen)."""


@dataclass(frozen=True)
class SelfProbeConfig:
    start_area: float = 0.010
    move_s: float = 1.5
    rest_s: float = 1.5
    rate_deg_s: float = 3.0
    rate_mm_s: float = 5.0
    settle_s: float = 0.5
    min_frames: int = 5
    min_visible_fraction: float = 0.5
    slots_per_sign: int = 2
    axes: tuple[str, ...] = AXES
    start_timeout_s: float = 60.0

    def __post_init__(self) -> None:
        for name in ('move_s', 'rest_s', 'rate_deg_s', 'rate_mm_s', 'settle_s'):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f'SelfProbeConfig.{name}: must be > 0, got {v!r}')
        if self.settle_s > self.rest_s:
            raise ValueError('SelfProbeConfig.settle_s: must not exceed rest_s')

    @property
    def slot_s(self) -> float:
        return self.move_s + self.rest_s

    def slots(self) -> list[tuple[str, int]]:
        """(axis, sign) of every slot, in order."""
        return [(a, s) for a in self.axes
                for s in [1] * self.slots_per_sign + [-1] * self.slots_per_sign]

    @property
    def duration_s(self) -> float:
        return len(self.slots()) * self.slot_s


@dataclass(frozen=True)
class Sample:
    """One frame during the self-probe: time [ns], phase, coordinates at the frame's stamp."""

    t_ns: int
    slot: int                      # -1 before the first slot
    resting: bool
    coords: tuple[float, ...]
    area: float
    dx: float
    visible: bool


@dataclass(frozen=True)
class AxisFit:
    axis: str
    unit: str
    slots_used: int
    displacement: tuple[float, ...]   # per counted slot [deg or mm]
    d_dx: tuple[float, ...]
    d_area: tuple[float, ...]
    dx_gain: float                   # per deg or mm
    dx_r2: float
    dx_sign_agreement: float
    area_gain: float
    area_r2: float
    area_sign_agreement: float

    def as_dict(self) -> dict:
        return {'unit': self.unit, 'slots_used': self.slots_used,
                'dx_gain': _r(self.dx_gain), 'dx_r2': _r(self.dx_r2),
                'dx_sign_agreement': _r(self.dx_sign_agreement),
                'area_gain': _r(self.area_gain), 'area_r2': _r(self.area_r2),
                'area_sign_agreement': _r(self.area_sign_agreement),
                'displacement': [_r(v) for v in self.displacement],
                'd_dx': [_r(v) for v in self.d_dx], 'd_area': [_r(v) for v in self.d_area]}


@dataclass(frozen=True)
class SelfProbeResult:
    fits: dict[str, AxisFit]
    centring_axis: str
    dx_gain: float
    search_axes: tuple[str, ...]

    def as_dict(self) -> dict:
        return {'centring_axis': self.centring_axis, 'dx_gain': _r(self.dx_gain),
                'search_axes': ','.join(self.search_axes),
                'selection': {'min_sign_agreement': MIN_SIGN_AGREEMENT,
                              'min_abs_dx_gain': MIN_DX_GAIN, 'excluded': 'theta_z'},
                'axes': {a: f.as_dict() for a, f in self.fits.items()}}


def _r(v: float) -> float:
    return float(f'{v:.6g}') if math.isfinite(v) else float('nan')


def _slope(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float]:
    """Least-squares slope through the origin, its R^2 (about zero), and the sign agreement."""
    sxx = float(x @ x)
    if len(x) == 0 or sxx <= 0.0:
        return math.nan, math.nan, math.nan
    g = float(x @ y) / sxx
    syy = float(y @ y)
    r2 = 1.0 - float(((y - g * x) ** 2).sum()) / syy if syy > 0.0 else math.nan
    ratio = y * x
    agree = float(np.mean(np.sign(ratio) == np.sign(g))) if g != 0.0 else 0.0
    return g, r2, agree


def fit_axes(samples: list[Sample], config: SelfProbeConfig) -> dict[str, AxisFit]:
    """Per-axis gains from the frames of a run (see the module docstring)."""
    slots = config.slots()
    settle_ns = config.settle_s * 1e9

    def rest_mean(k: int) -> tuple[np.ndarray, float, float, int] | None:
        """Mean coords, dx, area over the settled end of slot k's rest (k = -1: before)."""
        rows = [s for s in samples if s.slot == k and s.resting]
        if not rows:
            return None
        t_end = rows[-1].t_ns
        rows = [s for s in rows if t_end - s.t_ns <= settle_ns]
        vis = [s for s in rows if s.visible]
        if not vis:
            return np.mean([s.coords for s in rows], axis=0), math.nan, math.nan, 0
        return (np.mean([s.coords for s in rows], axis=0), float(np.mean([s.dx for s in vis])),
                float(np.mean([s.area for s in vis])), len(vis))

    rests = {k: rest_mean(k) for k in range(-1, len(slots))}
    fits: dict[str, AxisFit] = {}
    for axis in dict.fromkeys(a for a, _ in slots):
        i = coord_index(axis)
        disp, ddx, darea = [], [], []
        for k, (a, _sign) in enumerate(slots):
            if a != axis:
                continue
            rows = [s for s in samples if s.slot == k]
            if len(rows) < config.min_frames:
                continue
            if np.mean([s.visible for s in rows]) < config.min_visible_fraction:
                continue
            before, after = rests.get(k - 1), rests.get(k)
            if before is None or after is None or not (before[3] and after[3]):
                continue
            disp.append(float(after[0][i] - before[0][i]))
            ddx.append(after[1] - before[1])
            darea.append(after[2] - before[2])
        x = np.array(disp)
        gdx, r2dx, agdx = _slope(x, np.array(ddx))
        gar, r2ar, agar = _slope(x, np.array(darea))
        fits[axis] = AxisFit(axis, 'deg' if axis in ROTATION_AXES else 'mm', len(disp),
                             tuple(disp), tuple(ddx), tuple(darea), gdx, r2dx, agdx,
                             gar, r2ar, agar)
    return fits


def select(fits: dict[str, AxisFit]) -> SelfProbeResult:
    """The centring axis and the search axes from the fits (theta_z excluded from both)."""
    candidates = [f for a, f in fits.items() if a in CENTRING_AXES and math.isfinite(f.dx_gain)
                  and f.dx_sign_agreement >= MIN_SIGN_AGREEMENT
                  and abs(f.dx_gain) >= MIN_DX_GAIN]
    if not candidates:
        raise SelfProbeError(
            f'no axis of {", ".join(CENTRING_AXES)} qualifies as the centring axis (sign '
            f'agreement >= {MIN_SIGN_AGREEMENT}, |dx gain| >= {MIN_DX_GAIN}): '
            + ', '.join(f'{a} {f.dx_gain:+.4g} ({f.dx_sign_agreement:.2f})'
                        for a, f in fits.items()))
    centre = max(candidates, key=lambda f: abs(f.dx_gain))
    rest = [f for a, f in fits.items() if a in SEARCH_AXES and a != centre.axis
            and math.isfinite(f.area_gain)]
    rest.sort(key=lambda f: abs(f.area_gain), reverse=True)
    search = tuple(f.axis for f in rest[:SEARCH_AXIS_COUNT]) + (centre.axis,)
    return SelfProbeResult(fits, centre.axis, centre.dx_gain, search)


@dataclass
class SelfProbe:
    """The self-probe as a controller: feed poses and frames, call :meth:`step` at the command
    rate, read :attr:`done` and :meth:`result`."""

    config: SelfProbeConfig = field(default_factory=SelfProbeConfig)
    samples: list[Sample] = field(default_factory=list)
    start_ns: int | None = None       # first slot's start
    waiting_since_ns: int | None = None
    done: bool = False
    _ref: Pose | None = None
    _pose: Pose | None = None
    _poses: PoseHistory = field(default_factory=PoseHistory)
    _area: float = 0.0

    def on_pose(self, pose: Pose, t_ns: int) -> None:
        self._pose = pose
        self._poses.add(pose, t_ns)

    def on_frame(self, t_ns: int, area: float, dx: float, valid: bool) -> None:
        """One frame's features (stamp = the frame's time)."""
        self._area = area if valid else 0.0
        if self.start_ns is None or self._ref is None or self.done:
            return
        pose = self._poses.at(t_ns)
        slot, resting = self.phase(t_ns)
        if pose is None or slot >= len(self.config.slots()):
            return
        self.samples.append(Sample(t_ns, slot, resting, tuple(coords(pose, self._ref)),
                                   area, dx, bool(valid and area > 0.0)))

    def phase(self, t_ns: int) -> tuple[int, bool]:
        """(slot index, resting) at ``t_ns``; slot -1 = the rest before the first slot."""
        if self.start_ns is None or t_ns < self.start_ns:
            return -1, True
        elapsed = (t_ns - self.start_ns) * 1e-9
        k = int(elapsed // self.config.slot_s)
        return k, elapsed - k * self.config.slot_s >= self.config.move_s

    def step(self, t_ns: int) -> Twist:
        c = self.config
        if self.done or self._pose is None:
            return ZERO
        if self.start_ns is None:
            if self.waiting_since_ns is None:
                self.waiting_since_ns = t_ns
            if t_ns - self.waiting_since_ns > c.start_timeout_s * 1e9:
                raise SelfProbeError(f'the mask area never reached {c.start_area} in '
                                     f'{c.start_timeout_s:g} s: put the target in view')
            if self._area >= c.start_area:
                # A settled rest before the first slot is its baseline.
                self.start_ns = t_ns + int(c.rest_s * 1e9)
                self._ref = self._pose
            return ZERO
        slot, resting = self.phase(t_ns)
        slots = c.slots()
        if slot >= len(slots):
            self.done = True
            return ZERO
        if slot < 0 or resting:
            return ZERO
        axis, sign = slots[slot]
        rate = c.rate_deg_s if axis in ROTATION_AXES else c.rate_mm_s
        return axis_twist(axis, sign * rate)

    def result(self) -> SelfProbeResult:
        if not self.done:
            raise SelfProbeError('the self-probe has not finished')
        return select(fit_axes(self.samples, self.config))


def render_result(result: SelfProbeResult, config: SelfProbeConfig, meta: dict) -> str:
    """``self_probe.yaml``: the selection, every fit, and how the run was made."""
    import yaml
    doc = {'self_probe': {**result.as_dict(),
                          'protocol': {'axes': ','.join(config.axes), 'move_s': config.move_s,
                                       'rest_s': config.rest_s, 'rate_deg_s': config.rate_deg_s,
                                       'rate_mm_s': config.rate_mm_s,
                                       'slots_per_sign': config.slots_per_sign,
                                       'start_area': config.start_area,
                                       'settle_s': config.settle_s},
                          'run': meta}}
    head = ('# Robot self-probe (dimc_self_probe): the image response per axis, measured by the\n'
            '# robot on the target (dimc_controller/self_probe.py). A source of\n'
            '# config/dimc_controller.yaml (dimc_assemble). Gains per deg or mm; dx in image\n'
            '# widths, area in sector fractions.\n')
    return head + yaml.safe_dump(doc, sort_keys=False, width=100)
