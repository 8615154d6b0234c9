"""F* search (paper Sec. III-F): the lowest safe contact force with near-best image quality,

    F* = min { F : Q(F) >= Q_max - delta_Q },

taken after the raw-image coupling gate. The routine steps the admittance set point through the
safe range (0.5-4.0 N, the admittance envelope), lets the force settle at each level, then averages
the coupling quality Q of the frames it sees there (us/features.coupling_quality).

Choices (the paper gives the definition, not these details):
- Eligibility: a level counts only if at least ``min_pass_fraction`` of its frames pass the
  coupling gate; Q_max is the best eligible level mean.
- Noise-aware delta_Q = max(delta_min, k_sigma * s), with s the pooled frame-to-frame standard
  deviation of Q over the levels within delta_min of Q_max: a level is "near best" when its mean
  is within k_sigma frame-noise SDs of the best (a difference the quality measure cannot resolve
  frame by frame is not worth more force).
- If no level is eligible there is no F*: the report says why, and the caller keeps its F*.

``FStarSearch`` is the sequencer, pure and clocked by its caller (t_ns): feed it the force state
and the features; it says which set point to command and when the search is done.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np

SAFE_MIN_N, SAFE_MAX_N = 0.5, 4.0          # = force_admittance's set-point envelope
MEAN_WINDOW_NS = 1_000_000_000             # running mean of |F| for the settling test


@dataclass(frozen=True)
class FStarParams:
    forces_n: tuple[float, ...] = tuple(np.round(np.arange(0.5, 4.01, 0.25), 2))
    """Set points to visit, in order, N (inside 0.5-4.0 N)."""
    settle_band_n: float = 0.05
    """Settled: the 1 s running mean of |F| within this band of the set point (the admittance
    dead band; single samples carry the F/T noise) ..."""
    settle_hold_s: float = 1.0
    """... continuously for this long."""
    settle_timeout_s: float = 60.0
    """Measure anyway after this long (and flag the level as unsettled)."""
    approach_timeout_s: float = 180.0
    """The same for the first level, which may start with the probe in the air (the admittance
    approaches at (F* - 0) / B_z: 0.1 mm/s at 0.5 N)."""
    measure_s: float = 3.0
    """Averaging time per level (30 frames at 10 Hz)."""
    min_pass_fraction: float = 0.9
    """A level is eligible when this fraction of its frames passes the coupling gate."""
    delta_min: float = 0.01
    """Smallest delta_Q."""
    k_sigma: float = 2.0
    """delta_Q in frame-noise standard deviations."""

    def __post_init__(self) -> None:
        if not self.forces_n:
            raise ValueError('FStarParams.forces_n: give at least one set point')
        for f in self.forces_n:
            if not (isinstance(f, (int, float)) and SAFE_MIN_N <= f <= SAFE_MAX_N):
                raise ValueError(f'FStarParams.forces_n: {f!r} is outside the safe range '
                                 f'{SAFE_MIN_N}-{SAFE_MAX_N} N')
        for name in ('settle_band_n', 'settle_hold_s', 'settle_timeout_s', 'approach_timeout_s',
                     'measure_s',
                     'delta_min', 'k_sigma'):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0.0):
                raise ValueError(f'FStarParams.{name}: must be a number > 0, got {v!r}')
        if not 0.0 < self.min_pass_fraction <= 1.0:
            raise ValueError('FStarParams.min_pass_fraction: must be in (0, 1]')


@dataclass(frozen=True)
class Level:
    """What was measured at one set point."""

    force_target_n: float
    force_mean_n: float
    quality_mean: float
    quality_sd: float
    frames: int
    pass_fraction: float
    settled: bool
    settle_s: float


@dataclass(frozen=True)
class FStarResult:
    levels: tuple[Level, ...]
    fstar_n: float | None
    q_max: float | None
    delta_q: float | None
    reason: str = ''        # why there is no F*, '' when there is one


def choose(levels: list[Level] | tuple[Level, ...], params: FStarParams) -> FStarResult:
    """F* from measured levels (any order)."""
    ok = [lv for lv in levels if lv.frames > 0 and lv.pass_fraction >= params.min_pass_fraction]
    if not ok:
        return FStarResult(tuple(levels), None, None, None,
                           'no level passed the coupling gate often enough')
    q_max = max(lv.quality_mean for lv in ok)
    top = [lv for lv in ok if lv.quality_mean >= q_max - params.delta_min]
    n = sum(lv.frames for lv in top)
    pooled = math.sqrt(sum((lv.frames - 1) * lv.quality_sd ** 2 for lv in top)
                       / max(1, n - len(top)))
    delta = max(params.delta_min, params.k_sigma * pooled)
    near = [lv.force_target_n for lv in ok if lv.quality_mean >= q_max - delta]
    return FStarResult(tuple(levels), min(near), q_max, delta)


@dataclass
class _Acc:
    q: list[float] = field(default_factory=list)
    passed: int = 0
    forces: list[float] = field(default_factory=list)


class FStarSearch:
    """Sequencer: ``set_point()`` is the admittance target to command now; call ``on_force``
    with every force state and ``on_features`` with every feature message; ``done`` turns true
    after the last level, and ``result`` holds the curve and F*."""

    def __init__(self, params: FStarParams, t_ns: int) -> None:
        self.params = params
        self._i = 0
        self._phase = 'settle'
        self._phase_t = t_ns
        self._in_band_since: int | None = None
        self._settle_s = 0.0
        self._settled = False
        self._acc = _Acc()
        self._window: deque[tuple[int, float]] = deque()
        self.levels: list[Level] = []
        self.result: FStarResult | None = None

    @property
    def done(self) -> bool:
        return self.result is not None

    def set_point(self) -> float:
        return self.params.forces_n[min(self._i, len(self.params.forces_n) - 1)]

    @property
    def phase(self) -> str:
        return 'done' if self.done else self._phase

    def on_force(self, t_ns: int, force_norm_n: float) -> None:
        if self.done:
            return
        p = self.params
        if self._phase == 'settle':
            win = self._window
            win.append((t_ns, force_norm_n))
            while win and win[0][0] < t_ns - MEAN_WINDOW_NS:
                win.popleft()
            mean = sum(f for _, f in win) / len(win)
            full = t_ns - win[0][0] >= 0.9 * MEAN_WINDOW_NS
            if full and abs(mean - self.set_point()) <= p.settle_band_n:
                self._in_band_since = self._in_band_since or t_ns
                if t_ns - self._in_band_since >= p.settle_hold_s * 1e9:
                    self._start_measuring(t_ns, settled=True)
            else:
                self._in_band_since = None
                timeout = p.approach_timeout_s if self._i == 0 else p.settle_timeout_s
                if t_ns - self._phase_t >= timeout * 1e9:
                    self._start_measuring(t_ns, settled=False)
        elif self._phase == 'measure':
            self._acc.forces.append(force_norm_n)
            if t_ns - self._phase_t >= p.measure_s * 1e9:
                self._finish_level(t_ns)

    def on_features(self, t_ns: int, coupling_quality: float, gate_passed: bool) -> None:
        """``gate_passed``: the frame passed the coupling gate (gate_reason != 'no_coupling')."""
        if self.done or self._phase != 'measure' or t_ns < self._phase_t:
            return
        self._acc.q.append(coupling_quality)
        self._acc.passed += bool(gate_passed)

    def _start_measuring(self, t_ns: int, settled: bool) -> None:
        self._settle_s = (t_ns - self._phase_t) / 1e9
        self._settled = settled
        self._phase, self._phase_t = 'measure', t_ns
        self._acc = _Acc()

    def _finish_level(self, t_ns: int) -> None:
        a = self._acc
        q = np.asarray(a.q, float)
        self.levels.append(Level(
            force_target_n=self.set_point(),
            force_mean_n=float(np.mean(a.forces)) if a.forces else math.nan,
            quality_mean=float(q.mean()) if q.size else math.nan,
            quality_sd=float(q.std(ddof=1)) if q.size > 1 else 0.0, frames=int(q.size),
            pass_fraction=a.passed / q.size if q.size else 0.0, settled=self._settled,
            settle_s=self._settle_s))
        self._i += 1
        if self._i >= len(self.params.forces_n):
            self.result = choose(self.levels, self.params)
        else:
            self._phase, self._phase_t, self._in_band_since = 'settle', t_ns, None
            self._window.clear()


def write_report(result: FStarResult, params: FStarParams, out_dir, command: str) -> list:
    """results-style outputs: fstar.csv (one row per level), fstar.md, fstar.png. Returns the
    paths written."""
    import csv
    from pathlib import Path

    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    cols = ['force_target_n', 'force_mean_n', 'quality_mean', 'quality_sd', 'frames',
            'pass_fraction', 'settled', 'settle_s']
    with open(out / 'fstar.csv', 'w', newline='') as f:
        w = csv.writer(f)
        w.writerow(cols)
        for lv in result.levels:
            w.writerow([getattr(lv, c) for c in cols])
    lines = ['# F* search (simulated bladder phantom)', '', f'Command: `{command}`', '']
    if result.fstar_n is None:
        lines.append(f'No F*: {result.reason}.')
    else:
        lines.append(f'**F\\* = {result.fstar_n:g} N**: the lowest set point with Q >= Q_max - '
                     f'delta_Q = {result.q_max:.4f} - {result.delta_q:.4f} (delta_Q = max('
                     f'{params.delta_min:g}, {params.k_sigma:g} x pooled frame SD near the best).')
    lines += ['', '| F target (N) | mean F (N) | Q mean | Q SD | frames | gate pass | settled |',
              '|---|---|---|---|---|---|---|']
    for lv in result.levels:
        lines.append(f'| {lv.force_target_n:.2f} | {lv.force_mean_n:.3f} | {lv.quality_mean:.4f} '
                     f'| {lv.quality_sd:.4f} | {lv.frames} | {100 * lv.pass_fraction:.0f} % | '
                     f'{"yes" if lv.settled else "no"} ({lv.settle_s:.1f} s) |')
    (out / 'fstar.md').write_text('\n'.join(lines) + '\n')
    fig, ax = plt.subplots(figsize=(5.0, 3.2), dpi=120)
    x = [lv.force_mean_n for lv in result.levels]
    ax.errorbar(x, [lv.quality_mean for lv in result.levels],
                yerr=[lv.quality_sd for lv in result.levels], fmt='o-', ms=3, capsize=2,
                label='Q per level (mean, SD)')
    if result.fstar_n is not None:
        ax.axhline(result.q_max - result.delta_q, color='0.5', ls='--', lw=0.8,
                   label='Q_max - delta_Q')
        ax.axvline(result.fstar_n, color='C3', lw=1.0, label=f'F* = {result.fstar_n:g} N')
    ax.set_xlabel('contact force |F| (N)')
    ax.set_ylabel('coupling quality Q')
    ax.legend(fontsize=7, loc='lower right')
    fig.tight_layout()
    fig.savefig(out / 'fstar.png')
    plt.close(fig)
    return [out / 'fstar.csv', out / 'fstar.md', out / 'fstar.png']
