"""Parameter schema of the DIMC node. Every field is read-only at run time.

``config/dimc_controller.yaml`` is assembled (``dimc_assemble``) from three files whose provenance
it records:

- the **demonstrations** (``rus_dataset analyze`` → ``dimc_demonstration.yaml``): the corrective
  axis, its sign and the dead band of the freehand operators;
- the **self-probe** (``dimc_self_probe`` → ``config/self_probe.yaml``): the robot's own dx gain on
  the centring axis and the axes Find sweeps (the gain comes from the robot, not from the
  demonstrations: the paper's freehand gain was about 3x smaller, same sign);
- the **safety envelope** (``config/dimc_envelope.yaml``): ranges, rates, caps and hysteresis.

The ``HARD_*`` constants are limits no configuration may exceed. A centring axis or sign that
disagrees between the demonstrations and the self-probe stops start-up naming the parameter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from dimc_controller.axes import (
    CENTRING_AXES,
    ROTATION_AXES,
    SEARCH_AXES,
    AxisError,
    check_axis,
)
from rus_common.schema import ParameterValueError, param, validate

HARD_MAX_RANGE_DEG = 30.0          # the authors' widest Find sweep
HARD_MAX_RANGE_MM = 60.0
HARD_MAX_HOME_ROTATION_DEG = 30.0
HARD_MAX_RATE_DEG_S = 5.0          # the supervisor's default angular cap
HARD_MAX_RATE_MM_S = 10.0          # the supervisor's default linear cap
HARD_MAX_CORRECTION_DEG = 10.0
HARD_MAX_PAUSE_FORCE_N = 4.5      # the supervisor's warning: DIMC stops before it
MIN_DX_GAIN = 0.002                # the self-probe's selection threshold, per deg or mm


def parse_axes(text: str) -> tuple[str, ...]:
    """'theta_x, y' -> ('theta_x', 'y'); each a search axis, no repeats."""
    axes = tuple(a.strip() for a in text.split(',') if a.strip())
    for a in axes:
        check_axis(a, SEARCH_AXES)
    if len(set(axes)) != len(axes):
        raise AxisError(f'repeated axis in {text!r}')
    return axes


@dataclass(frozen=True)
class DimcParams:
    # --- from the demonstrations -----------------------------------------------------------
    corrective_axis: str = param('theta_y', "Demonstrations' corrective axis",
                                 choices=CENTRING_AXES, read_only=True)
    corrective_sign: int = param(-1, "Demonstrations' sign: a correction has the sign "
                                 'corrective_sign * sign(dx)', minimum=-1, maximum=1,
                                 read_only=True)
    dead_band: float = param(0.0356, 'No Hold motion while |dx| <= dead band (demonstrations)',
                             unit='image widths', minimum=0.0, maximum=0.2, read_only=True)
    # --- from the self-probe ---------------------------------------------------------------
    centring_axis: str = param('theta_y', 'Self-probe centring axis (largest |dx gain|)',
                               choices=CENTRING_AXES, read_only=True)
    dx_gain: float = param(0.01913, 'Self-probe dx gain on the centring axis, per deg or mm',
                           unit='1/deg or 1/mm', minimum=-1.0, maximum=1.0, read_only=True)
    search_axes: str = param('theta_x,theta_y,y', 'Axes Find sweeps, in order (self-probe)',
                             read_only=True)
    # --- safety envelope -------------------------------------------------------------------
    rate_hz: float = param(10.0, 'Control tick and dimc/cmd_twist rate', unit='Hz',
                           minimum=5.0, maximum=50.0, read_only=True)
    find_range_deg: float = param(12.0, 'First Find half range of the centring rotation',
                                  unit='deg', minimum=1.0, maximum=HARD_MAX_RANGE_DEG,
                                  read_only=True)
    find_range_mm: float = param(25.0, 'First Find half range of the centring translation',
                                 unit='mm', minimum=1.0, maximum=HARD_MAX_RANGE_MM,
                                 read_only=True)
    off_axis_range_scale: float = param(0.5, 'Range of the other axes, fraction of the first',
                                        minimum=0.1, maximum=1.0, read_only=True)
    widen_factor: float = param(1.6, 'Range growth after a pass without a view', minimum=1.0,
                                maximum=3.0, read_only=True)
    max_range_deg: float = param(30.0, 'Widest rotation sweep', unit='deg', minimum=1.0,
                                 maximum=HARD_MAX_RANGE_DEG, read_only=True)
    max_range_mm: float = param(60.0, 'Widest translation sweep', unit='mm', minimum=1.0,
                                maximum=HARD_MAX_RANGE_MM, read_only=True)
    home_rotation_deg: float = param(24.0, 'Rotation from the start that triggers Home',
                                     unit='deg', minimum=1.0,
                                     maximum=HARD_MAX_HOME_ROTATION_DEG, read_only=True)
    find_rate_deg_s: float = param(4.0, 'Sweep rate of a rotation', unit='deg/s',
                                   minimum=0.1, maximum=HARD_MAX_RATE_DEG_S, read_only=True)
    find_rate_mm_s: float = param(5.0, 'Sweep rate of a translation', unit='mm/s',
                                  minimum=0.1, maximum=HARD_MAX_RATE_MM_S, read_only=True)
    home_rate_deg_s: float = param(5.0, 'Home / Return rate of rotations', unit='deg/s',
                                   minimum=0.1, maximum=HARD_MAX_RATE_DEG_S, read_only=True)
    home_rate_mm_s: float = param(8.0, 'Home / Return rate of translations', unit='mm/s',
                                  minimum=0.1, maximum=HARD_MAX_RATE_MM_S, read_only=True)
    approach_gain_per_s: float = param(2.0, 'Proportional gain towards a sweep target',
                                       unit='1/s', minimum=0.1, maximum=20.0, read_only=True)
    arrive_tol_deg: float = param(0.3, 'A rotation target is reached within this', unit='deg',
                                  minimum=0.01, maximum=2.0, read_only=True)
    arrive_tol_mm: float = param(0.5, 'A translation target is reached within this', unit='mm',
                                 minimum=0.01, maximum=5.0, read_only=True)
    move_timeout_s: float = param(20.0, 'A target not reached in this time is given up',
                                  unit='s', minimum=1.0, maximum=120.0, read_only=True)
    hold_gain_per_s: float = param(0.4, 'Hold gain k: rate = -k dx / g', unit='1/s',
                                   minimum=0.0, maximum=2.0, read_only=True)
    rate_limit_deg_s: float = param(3.0, 'Hold rate limit of a rotation', unit='deg/s',
                                    minimum=0.0, maximum=HARD_MAX_RATE_DEG_S, read_only=True)
    max_correction_deg: float = param(6.0, 'Cap on the cumulative Hold rotation', unit='deg',
                                      minimum=0.0, maximum=HARD_MAX_CORRECTION_DEG,
                                      read_only=True)
    found_area: float = param(0.015, 'A pass found the view if its best area reaches this',
                              minimum=0.0, maximum=1.0, read_only=True)
    good_enough_area: float = param(0.04, 'A sweep stops early at a task view this large',
                                    minimum=0.0, maximum=1.0, read_only=True)
    lost_area: float = param(0.005, 'In Hold, an area below this is no view', minimum=0.0,
                             maximum=1.0, read_only=True)
    half_best_fraction: float = param(0.5, 'Hold area below this x best: back to best, Find',
                                      minimum=0.0, maximum=1.0, read_only=True)
    area_filter_frames: int = param(3, 'Median over this many frames for best and half-best',
                                    minimum=1, maximum=15, read_only=True)
    lost_timeout_s: float = param(1.0, 'No view in Hold for this long: back to best, Find',
                                  unit='s', minimum=0.1, maximum=10.0, read_only=True)
    feature_timeout_s: float = param(0.6, 'us/features older than this: zero twist', unit='s',
                                     minimum=0.05, maximum=2.0, read_only=True)
    pose_timeout_s: float = param(0.2, 'fr5/tcp_pose older than this: zero twist', unit='s',
                                  minimum=0.01, maximum=2.0, read_only=True)
    contact_force_n: float = param(1.0, 'Acquisition starts once |F| reaches this', unit='N',
                                   minimum=0.0, maximum=4.0, read_only=True)
    pause_force_n: float = param(4.0, 'No motion from this contact force (the force loop '
                                 'catches up)', unit='N', minimum=0.5,
                                 maximum=HARD_MAX_PAUSE_FORCE_N, read_only=True)
    resume_force_n: float = param(3.5, 'Motion resumes below this force', unit='N',
                                  minimum=0.5, maximum=HARD_MAX_PAUSE_FORCE_N, read_only=True)
    probe_frame: str = param('probe', 'Frame of dimc/cmd_twist', read_only=True)
    # --- provenance (written by dimc_assemble) -----------------------------------------------
    demonstration_source: str = param('', 'File and sha256 the demonstration values came from',
                                      read_only=True)
    self_probe_source: str = param('', 'File and sha256 the self-probe values came from',
                                   read_only=True)
    envelope_source: str = param('', 'File and sha256 the envelope values came from',
                                 read_only=True)

    def __post_init__(self) -> None:
        validate(self)
        if self.corrective_sign not in (-1, 1):
            raise ParameterValueError('corrective_sign', f'must be -1 or 1, got '
                                      f'{self.corrective_sign}')
        try:
            axes = parse_axes(self.search_axes)
        except AxisError as exc:
            raise ParameterValueError('search_axes', str(exc)) from exc
        if not axes:
            raise ParameterValueError('search_axes', 'names no axis')
        if not math.isfinite(self.dx_gain) or abs(self.dx_gain) < MIN_DX_GAIN:
            raise ParameterValueError('dx_gain', f'|{self.dx_gain}| is below the selection '
                                      f'threshold {MIN_DX_GAIN}')
        if self.centring_axis != self.corrective_axis:
            raise ParameterValueError(
                'centring_axis', f'the self-probe centres on {self.centring_axis} but the '
                f'demonstrations correct on {self.corrective_axis}: re-run the self-probe or '
                'check the demonstration corpus')
        # Hold commands -k dx / g: its sign per sign(dx) is -sign(g).
        robot_sign = -1 if self.dx_gain > 0 else 1
        if robot_sign != self.corrective_sign:
            raise ParameterValueError(
                'dx_gain', f'sign disagreement: the self-probe gain {self.dx_gain:+g} makes '
                f'Hold correct with sign {robot_sign:+d} * sign(dx), the demonstrations with '
                f'{self.corrective_sign:+d} * sign(dx)')
        if self.resume_force_n >= self.pause_force_n:
            raise ParameterValueError('resume_force_n', f'must be below pause_force_n '
                                      f'({self.pause_force_n}) for hysteresis')
        if self.lost_area >= self.found_area:
            raise ParameterValueError('lost_area', f'must be below found_area '
                                      f'({self.found_area}) for hysteresis')

    @property
    def axes(self) -> tuple[str, ...]:
        return parse_axes(self.search_axes)

    def first_range(self, axis: str) -> float:
        """Half range of ``axis`` in the first pass [deg or mm]."""
        base = self.find_range_deg if axis in ROTATION_AXES else self.find_range_mm
        return base if axis == self.centring_axis else base * self.off_axis_range_scale

    def range_cap(self, axis: str) -> float:
        return self.max_range_deg if axis in ROTATION_AXES else self.max_range_mm

    def sweep_range(self, axis: str, find_pass: int) -> float:
        """Half range of ``axis`` in pass ``find_pass`` (1-based): widened per pass, capped."""
        return min(self.first_range(axis) * self.widen_factor ** (find_pass - 1),
                   self.range_cap(axis))
