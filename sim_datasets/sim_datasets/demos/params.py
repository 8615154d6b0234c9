"""Ground-truth parameters of a simulated freehand demonstration corpus (one YAML scenario).

Every number that shapes the corpus is here, in one frozen dataclass tree that is read from and
written back to YAML (``scenarios/demo_*.yaml`` in, ``<corpus>/corpus.yaml`` out). Units: SI
(m, s, N) unless a name says otherwise (``_deg``, ``_ms``, ``_ml``); dx is a fraction of the
sector image width (us_perception.features). See demos/README.md for the definitions.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from scipy.spatial.transform import Rotation

from sim_phantom.imu_model import ImuNoise

SCENARIO_DIR = Path(__file__).resolve().parents[1] / 'scenarios'
AXES = ('theta_x', 'theta_y', 'theta_z')


class DemoConfigError(ValueError):
    """A scenario names an unknown key or a value out of range."""


def _check(cond: bool, name: str, msg: str) -> None:
    if not cond:
        raise DemoConfigError(f'{name}: {msg}')


def _finite(name: str, v: Any, lo: float = -math.inf, hi: float = math.inf) -> None:
    ok = not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v) \
        and lo <= v <= hi
    _check(ok, name, f'must be a finite number in [{lo}, {hi}], got {v!r}')


def _range(name: str, v: tuple[float, float], lo: float = -math.inf,
           hi: float = math.inf) -> None:
    _check(len(v) == 2, name, f'must be [low, high], got {v!r}')
    _finite(f'{name}[0]', v[0], lo, hi)
    _finite(f'{name}[1]', v[1], lo, hi)
    _check(v[0] <= v[1], name, f'low > high in {v!r}')


@dataclass(frozen=True)
class DurationMode:
    """One mode of a duration mixture: drawn with relative ``weight``, uniform in [lo_s, hi_s]."""

    weight: float
    lo_s: float
    hi_s: float

    def __post_init__(self) -> None:
        _finite('DurationMode.weight', self.weight, 0.0)
        _range('DurationMode.[lo_s, hi_s]', (self.lo_s, self.hi_s), 0.0)


@dataclass(frozen=True)
class OperatorParams:
    """The simulated sonographer: its rhythm (stills, moves) and its corrective behaviour."""

    corrective_axis: str = 'theta_y'
    """Probe-frame rotation axis of a corrective move (theta_x, theta_y or theta_z)."""
    sign: int = +1
    """Demonstrated action sign: a corrective move has sign(theta_axis) = sign * sign(dx). +1 on
    theta_y is the robot's: about the face (the DIMC's TCP) a +theta_y tilts the beam towards +x
    and the lumen moves to -dx (d dx / d theta_y = -depth (pi / 180) / image width per degree,
    -0.0037 at 0.056 m), so a theta_y of sign +sign(dx) reduces |dx|. The paper's
    demonstrations and self-probe agree in sign too (Sec. III-D; its +0.01913 per degree and
    rho < 0 are in its own axis convention)."""
    dead_band: float = 0.03
    """|dx| at or below which no move is corrective by intent (moves are random: chance)."""
    p_corrective_max: float = 0.84
    """Probability of a corrective intent far beyond the dead band."""
    corrective_scale: float = 0.02
    """P(corrective | |dx|) = p_max (1 - exp(-(|dx| - dead_band) / scale)) beyond the band."""
    gain_per_deg: float = 0.0096
    """The operator's learnt |d dx / d theta| (dx per degree) that sizes a corrective rotation."""
    correction_fraction: tuple[float, float] = (0.3, 0.8)
    """Fraction of the perceived offset a corrective move removes (uniform)."""
    correction_noise_cv: float = 0.35
    """SD of the corrective-axis rotation around the intended value, as a fraction of it
    (signal-dependent motor noise: a deliberate correction keeps its sign, P(flip) =
    Phi(-1/cv), 0.2 % at 0.35; an additive SD would flip the smallest corrections, those just
    beyond the dead band, and move the observable onset of corrective moves out past it)."""
    random_rot_sd_deg: tuple[float, float, float] = (2.0, 4.0, 3.0)
    """SD of the random rotation about (x, y, z) of every move, deg (non-corrective axes, and
    the corrective axis of a non-corrective move)."""
    revert_gain: float = 0.25
    """Random rotations about the two non-corrective axes are centred on -revert_gain x the
    probe's orientation offset from upright (the operator keeps the probe near upright)."""
    pivot_height_m: float = 0.088
    """Rotations turn about a point on the probe axis this far above the face (negative: below,
    in the tissue); the face stays on the surface. Sets how theta_y moves the image: the lumen's
    image shift is -(depth + pivot_height_m) theta_y, the robot's sign for any pivot above
    -depth. Default 0.088 m: where the fingers hold the handle, the point a hand rocks a probe
    about while the face stays put on the gel; there the plant at the mean lumen depth
    (0.056 m) is -0.144 m (pi / 180) / 0.264 m = -0.0096 per degree, the magnitude of
    gain_per_deg, so the rotation itself makes the intended correction and the slide only
    absorbs its motor noise. (The freehand gain is thus 2.6x the robot's, the same sign; the
    paper's is 3x smaller. Here the slide completes each correction, so the freehand gain is
    gain_per_deg whatever the pivot; matching the paper's ratio needs gain_per_deg near 0.0012,
    corrective rotations ~8x larger (about 45 deg at |dx| = 0.10), so it is left.)"""
    random_slide_sd_m: float = 0.010
    """SD of the lateral slide of a non-corrective move, m."""
    slide_noise_m: float = 0.002
    """SD of the slide error of a corrective move, m."""
    search_slide_m: tuple[float, float] = (0.03, 0.05)
    """Lateral slide of a search move (lumen not visible), m (uniform)."""
    tremor_deg: float = 0.05
    """Amplitude of each of the three hand-tremor sinusoids per axis, deg."""
    tremor_hz: tuple[float, float] = (1.0, 4.0)
    """Frequency range of the tremor sinusoids, Hz."""
    ramp_fraction: float = 0.12
    """Fraction of a move spent accelerating (and again decelerating): raised-cosine velocity
    ramps, constant velocity between."""
    moves_per_session: tuple[int, int] = (5, 9)
    """Number of moves: min + Binomial(max - min, moves_p)."""
    moves_p: float = 0.475
    first_still_s: tuple[float, float] = (0.5, 0.8)
    """Duration of the still that opens a session (uniform), s."""
    still_min_s: float = 0.40
    """Stills after a move: still_min_s + Exponential(still_extra_mean_s), capped at still_max_s."""
    still_extra_mean_s: float = 0.17
    still_max_s: float = 1.2
    move_durations: tuple[DurationMode, ...] = (
        DurationMode(0.45, 0.6, 1.6), DurationMode(0.55, 1.6, 3.2))
    """Mixture of move durations (each 0.15-8 s). The defaults (demo_paper's rhythm) are plain
    uniform ranges: with the 1.6 s / 0.4 s-stride chunk rule they give the paper's four counts
    (README)."""

    def __post_init__(self) -> None:
        n = 'OperatorParams'
        _check(self.corrective_axis in AXES, f'{n}.corrective_axis',
               f'must be one of {AXES}, got {self.corrective_axis!r}')
        _check(self.sign in (-1, 1), f'{n}.sign', f'must be -1 or +1, got {self.sign!r}')
        _finite(f'{n}.dead_band', self.dead_band, 0.0, 0.5)
        _finite(f'{n}.p_corrective_max', self.p_corrective_max, 0.0, 1.0)
        for name in ('corrective_scale', 'gain_per_deg'):
            _finite(f'{n}.{name}', getattr(self, name), 1e-6)
        _range(f'{n}.correction_fraction', self.correction_fraction, 0.0, 2.0)
        _check(len(self.random_rot_sd_deg) == 3, f'{n}.random_rot_sd_deg', 'needs 3 values')
        for i, v in enumerate(self.random_rot_sd_deg):
            _finite(f'{n}.random_rot_sd_deg[{i}]', v, 0.0, 30.0)
        _finite(f'{n}.correction_noise_cv', self.correction_noise_cv, 0.0, 1.0)
        for name in ('revert_gain', 'random_slide_sd_m',
                     'slide_noise_m', 'tremor_deg', 'still_extra_mean_s'):
            _finite(f'{n}.{name}', getattr(self, name), 0.0)
        _finite(f'{n}.pivot_height_m', self.pivot_height_m, -1.0, 1.0)
        _range(f'{n}.search_slide_m', self.search_slide_m, 0.0, 0.2)
        _range(f'{n}.tremor_hz', self.tremor_hz, 0.0, 20.0)
        _finite(f'{n}.ramp_fraction', self.ramp_fraction, 0.01, 0.5)
        lo, hi = self.moves_per_session
        _check(isinstance(lo, int) and isinstance(hi, int) and 1 <= lo <= hi,
               f'{n}.moves_per_session', f'must be integers 1 <= min <= max, got {lo!r}, {hi!r}')
        _finite(f'{n}.moves_p', self.moves_p, 0.0, 1.0)
        _range(f'{n}.first_still_s', self.first_still_s, 0.3)
        _finite(f'{n}.still_min_s', self.still_min_s, 0.3)
        _finite(f'{n}.still_max_s', self.still_max_s, self.still_min_s)
        _check(len(self.move_durations) > 0 and sum(m.weight for m in self.move_durations) > 0,
               f'{n}.move_durations', 'needs at least one mode with weight > 0')
        for m in self.move_durations:
            _check(0.15 <= m.lo_s and m.hi_s <= 8.0, f'{n}.move_durations',
                   f'modes must lie in [0.15, 8] s, got [{m.lo_s}, {m.hi_s}]')

    @property
    def axis_index(self) -> int:
        return AXES.index(self.corrective_axis)

    def p_corrective(self, abs_dx: float) -> float:
        """Probability that a move made at perceived offset |dx| is corrective by intent."""
        if not abs_dx > self.dead_band:
            return 0.0
        return self.p_corrective_max * (1.0 - math.exp(-(abs_dx - self.dead_band)
                                                       / self.corrective_scale))


@dataclass(frozen=True)
class PhantomParams:
    """Phantom A: a gel block (surface z = 0) with one ellipsoidal lumen, drawn per session."""

    volume_ml: tuple[float, float] = (110.0, 190.0)
    aspect: tuple[float, float, float] = (1.3, 1.0, 0.9)
    depth_m: tuple[float, float] = (0.050, 0.062)
    """Depth of the lumen centre below the surface (uniform), m."""
    lateral_m: tuple[float, float] = (-0.11, 0.11)
    """Start offset of the lumen centre along world x from under the probe (uniform), m."""
    elevation_sd_m: float = 0.004
    force_n: tuple[float, float] = (1.5, 3.5)
    """The operator's contact force, constant per session (uniform), N."""

    def __post_init__(self) -> None:
        n = 'PhantomParams'
        _range(f'{n}.volume_ml', self.volume_ml, 1.0, 2000.0)
        _check(len(self.aspect) == 3, f'{n}.aspect', 'needs 3 values')
        for i, v in enumerate(self.aspect):
            _finite(f'{n}.aspect[{i}]', v, 0.1, 10.0)
        _range(f'{n}.depth_m', self.depth_m, 0.0, 0.18)
        _range(f'{n}.lateral_m', self.lateral_m, -0.2, 0.2)
        _finite(f'{n}.elevation_sd_m', self.elevation_sd_m, 0.0, 0.1)
        _range(f'{n}.force_n', self.force_n, 0.2, 20.0)


@dataclass(frozen=True)
class TimingParams:
    """Streams and the image latency. All stamps are host time of one laptop clock."""

    latency_ms: float = 200.0
    """Frame stamped t shows the probe at t - latency (exact; the same in every session)."""
    frame_period_ms: float = 100.0
    frame_jitter_ms: float = 1.0
    """SD of the arrival jitter of frame stamps around the 10 Hz grid, ms (content moves with
    the stamp: the latency stays exact)."""
    imu_rate_hz: float = 200.0
    epoch_s: int = 1_750_000_000
    """Host time of session 0's start, s; session i starts ``session_spacing_s`` later each."""
    session_spacing_s: int = 120

    def __post_init__(self) -> None:
        n = 'TimingParams'
        _finite(f'{n}.latency_ms', self.latency_ms, 0.0, 2000.0)
        _finite(f'{n}.frame_period_ms', self.frame_period_ms, 10.0, 1000.0)
        _finite(f'{n}.frame_jitter_ms', self.frame_jitter_ms, 0.0, 10.0)
        _finite(f'{n}.imu_rate_hz', self.imu_rate_hz, 10.0, 2000.0)
        _check(isinstance(self.epoch_s, int) and self.epoch_s >= 0, f'{n}.epoch_s',
               'must be an integer >= 0')
        _check(isinstance(self.session_spacing_s, int) and self.session_spacing_s >= 60,
               f'{n}.session_spacing_s', 'must be an integer >= 60')


@dataclass(frozen=True)
class ImuParams:
    """The probe-clamped BNO085: error model (scaled per session) and the fusion."""

    noise: ImuNoise = field(default_factory=ImuNoise)
    noise_scale: tuple[float, float] = (0.7, 1.4)
    """Per-session factor on every ImuNoise SD (uniform)."""
    fusion_gain: float = 0.5
    """Fusion6 (imufusion) complementary gain, as the driver's default."""

    def __post_init__(self) -> None:
        _range('ImuParams.noise_scale', self.noise_scale, 0.0, 10.0)
        _finite('ImuParams.fusion_gain', self.fusion_gain, 0.0, 10.0)


@dataclass(frozen=True)
class MountParams:
    """The sensor on the probe: v_probe = R_PS v_sensor, R_PS = Exp(error) @ P (P a signed axis
    permutation: probe axis i = ``axes[i]`` of the sensor) and its position in the probe frame."""

    axes: tuple[str, str, str] = ('+y', '-z', '-x')
    error_deg: tuple[float, float, float] = (2.0, -1.5, 3.0)
    """Mounting error, a rotation vector in the probe frame, deg."""
    lever_arm_m: tuple[float, float, float] = (0.0, 0.025, -0.08)
    """Sensor origin in the probe frame, m (on the shell, 8 cm up the handle)."""

    def __post_init__(self) -> None:
        try:
            self.permutation()
        except (ValueError, KeyError, IndexError) as exc:
            raise DemoConfigError(f'MountParams.axes: {exc}') from None
        for name in ('error_deg', 'lever_arm_m'):
            v = getattr(self, name)
            _check(len(v) == 3, f'MountParams.{name}', 'needs 3 values')
            for i, x in enumerate(v):
                _finite(f'MountParams.{name}[{i}]', x, -45.0, 45.0)

    def permutation(self) -> np.ndarray:
        P = np.zeros((3, 3))
        for i, a in enumerate(self.axes):
            if len(a) != 2 or a[0] not in '+-' or a[1] not in 'xyz':
                raise ValueError(f'axis {a!r} is not one of +x, -x, +y, -y, +z, -z')
            P[i, 'xyz'.index(a[1])] = 1.0 if a[0] == '+' else -1.0
        if abs(np.linalg.det(P) - 1.0) > 1e-9:
            raise ValueError(f'{self.axes} is not a proper rotation (det {np.linalg.det(P):+.0f})')
        return P

    def R_PS(self) -> np.ndarray:
        err = Rotation.from_rotvec(np.radians(self.error_deg)).as_matrix()
        return err @ self.permutation()


@dataclass(frozen=True)
class DemoConfig:
    """One scenario: everything that, with the seed, determines the corpus."""

    name: str = 'demo_paper'
    description: str = ''
    seed: int = 0
    sessions: int = 268
    operator: OperatorParams = field(default_factory=OperatorParams)
    phantom: PhantomParams = field(default_factory=PhantomParams)
    timing: TimingParams = field(default_factory=TimingParams)
    imu: ImuParams = field(default_factory=ImuParams)
    mount: MountParams = field(default_factory=MountParams)

    def __post_init__(self) -> None:
        _check(isinstance(self.seed, int) and self.seed >= 0, 'DemoConfig.seed',
               f'must be an integer >= 0, got {self.seed!r}')
        _check(isinstance(self.sessions, int) and self.sessions >= 1, 'DemoConfig.sessions',
               f'must be an integer >= 1, got {self.sessions!r}')

    def to_dict(self) -> dict[str, Any]:
        return _plain(asdict(self))

    @classmethod
    def from_dict(cls, doc: dict[str, Any]) -> DemoConfig:
        return _build(cls, doc, 'scenario')


def _plain(v: Any) -> Any:
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    return v


_NESTED = {'operator': OperatorParams, 'phantom': PhantomParams, 'timing': TimingParams,
           'imu': ImuParams, 'mount': MountParams, 'noise': ImuNoise}


def _build(cls: type, doc: Any, where: str) -> Any:
    if not isinstance(doc, dict):
        raise DemoConfigError(f'{where}: must be a mapping, got {type(doc).__name__}')
    known = {f.name for f in fields(cls)}
    unknown = set(doc) - known
    if unknown:
        raise DemoConfigError(f'{where}: unknown keys {sorted(unknown)} (known: {sorted(known)})')
    kwargs: dict[str, Any] = {}
    for k, v in doc.items():
        if k in _NESTED:
            kwargs[k] = _build(_NESTED[k], v, f'{where}.{k}')
        elif k == 'move_durations':
            kwargs[k] = tuple(_build(DurationMode, m, f'{where}.{k}[{i}]')
                              for i, m in enumerate(v))
        elif isinstance(v, list):
            kwargs[k] = tuple(v)
        else:
            kwargs[k] = v
    try:
        return cls(**kwargs)
    except (TypeError, ValueError) as exc:
        if isinstance(exc, DemoConfigError):
            raise
        raise DemoConfigError(f'{where}: {exc}') from None


def load_scenario(name_or_path: str | Path, **overrides: Any) -> DemoConfig:
    """A scenario by name (``demo_paper`` = ``scenarios/demo_paper.yaml``) or path; top-level
    ``overrides`` (e.g. seed, sessions) replace the file's values."""
    p = Path(name_or_path)
    if not p.suffix:
        p = SCENARIO_DIR / f'{p.name}.yaml'
    if not p.is_file():
        known = sorted(q.stem for q in SCENARIO_DIR.glob('demo_*.yaml'))
        raise DemoConfigError(f'scenario {name_or_path!r} not found (known: {known})')
    doc = yaml.safe_load(p.read_text()) or {}
    doc.setdefault('name', p.stem)
    doc.update({k: v for k, v in overrides.items() if v is not None})
    return DemoConfig.from_dict(doc)
