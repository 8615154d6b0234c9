"""The DIMC core: Find and Hold on the mask features (paper Sec. III-E, Fig. 3). ROS-free.

Inputs (time is an argument, int ns, one clock): mask features per frame (stamped with the
frame's time), the measured TCP pose, the contact force. Output, per control tick: a probe-frame
twist ``(vx, vy, 0, wx, wy, wz)`` [m/s, rad/s] for the safety supervisor (``linear.z`` is never
commanded: the beam axis belongs to the force loop) and a :class:`Status`.

Modes:

- **Idle**: no motion until the probe is coupled and pressed with ``contact_force_n``. The pose
  then becomes the acquisition's *start*; every coordinate is relative to it (axes.py).
- **Find**: the search axes, one at a time: from the pass's base to ``-r``, to ``+r``, tracking
  the (filtered) mask area against the pose where each frame was taken; then to that axis's best
  position, or back to the base if the axis saw nothing (no area above ``lost_area``) or nothing
  better than at the base (by 10 % and 0.001), which is the next axis's base. ``r``
  starts at ``find_range`` (other axes than the centring one at ``off_axis_range_scale`` of it);
  after a pass without a view (best area below ``found_area``) it widens by ``widen_factor`` up
  to ``max_range``. A frame that shows the task-relevant view with a filtered area of at least
  ``good_enough_area`` ends the sweep at once (Hold).
  theta_z is never swept. If the rotation away from the start exceeds ``home_rotation_deg``,
  **Home** drives back to the start at the home rate and Find starts its pass again.
- **Hold**: rate = clip(-k dx / g, +-rate_limit) on the centring axis, nothing while
  ``|dx| <= dead_band``, the cumulative correction since Hold began capped at
  ``max_correction``. A filtered area below ``half_best_fraction`` of Hold's best, or no view
  (area below ``lost_area`` or an invalid frame) for ``lost_timeout_s``: **Return** to the best
  pose, then Find.

Stale features or pose, an uncoupled frame, or a contact force at ``pause_force_n`` (until it is
back under ``resume_force_n``): zero twist, the mode kept, the reason in
``Status.hold_reason``. Where the paper and its authors' code are silent (rates, tolerances,
filters, Return, the force pause), docs/architecture.md §13 says what was chosen.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from enum import IntEnum
from typing import NamedTuple

import numpy as np

from dimc_controller.axes import (
    ROTATION_AXES,
    Pose,
    PoseHistory,
    coord_index,
    coords,
    total_rotation_deg,
    twist_towards,
)
from dimc_controller.params import DimcParams
from dimc_controller.view import shows_view

Twist = tuple[float, float, float, float, float, float]
ZERO: Twist = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
NO_COUPLING = 'no_coupling'
POSE_HISTORY_S = 2.0
CAP_TOLERANCE = 0.01      # [deg or mm]: at the cap within this, Hold stops
IMPROVEMENT = 1.1         # an axis's best must beat the area at its base by 10 % and
IMPROVEMENT_ABS = 0.001   # 0.001 of the sector (U-Net noise is ~0.0005) to move the base


class Mode(IntEnum):
    """Matches rus_interfaces/DimcState."""

    IDLE = 0
    FIND = 1
    HOLD = 2
    HOME = 3
    RETURN = 4


class Frame(NamedTuple):
    """One frame's features (us/features), stamped with the source frame's time."""

    t_ns: int
    area: float
    dx: float
    largest_component_fraction: float
    valid: bool
    gate_reason: str = ''


class Status(NamedTuple):
    mode: Mode
    find_pass: int
    axis: str
    search_range: float
    area: float
    dx: float
    best_area: float
    best_coords: tuple[float, ...]
    best_pose: Pose | None
    coords: tuple[float, ...]
    total_rotation_deg: float
    cumulative_correction: float       # deg
    task_view: bool
    reason: str
    hold_reason: str


class Output(NamedTuple):
    twist: Twist
    status: Status


@dataclass
class _Best:
    area: float = 0.0
    coords: np.ndarray | None = None
    pose: Pose | None = None

    def offer(self, area: float, c: np.ndarray, pose: Pose) -> None:
        if area > self.area:
            self.area, self.coords, self.pose = area, c.copy(), pose


class Dimc:
    """One DIMC instance. Not thread-safe: feed it from one executor thread."""

    def __init__(self, params: DimcParams) -> None:
        self.p = params
        self.axes = params.axes
        self._c = coord_index(params.centring_axis)
        self._poses = PoseHistory(POSE_HISTORY_S)
        self._frames: list[Frame] = []         # frames not yet used by a tick
        self._last_frame: Frame | None = None
        self._areas: deque[float] = deque(maxlen=params.area_filter_frames)
        self._force_n = math.nan
        self._force_t_ns: int | None = None
        self.mode = Mode.IDLE
        self.reason = 'waiting_for_contact'
        self.find_pass = 0
        self._start: Pose | None = None
        self._axis_i = 0
        self._phase = ''                        # Find: 'minus', 'plus', 'settle'
        self._base: np.ndarray = np.zeros(5)    # Find: the current axis's base coordinates
        self._target: np.ndarray | None = None  # Find/Home/Return: where the probe is driven
        self._target_t_ns = 0
        self._axis_best = _Best()
        self._base_area = 0.0
        self._best = _Best()                    # this acquisition's best
        self._hold_best = _Best()
        self._hold_origin = 0.0
        self._lost_since_ns: int | None = None
        self._paused_since_ns: int | None = None
        self.transitions: list[tuple[int, Mode, str]] = []

    # ------------------------------------------------------------------------------ inputs
    def on_pose(self, pose: Pose, t_ns: int) -> None:
        self._poses.add(pose, t_ns)

    def on_force(self, force_norm_n: float, t_ns: int) -> None:
        self._force_n, self._force_t_ns = force_norm_n, t_ns

    def on_frame(self, frame: Frame) -> None:
        self._frames.append(frame)
        self._last_frame = frame

    # ------------------------------------------------------------------------------ tick
    def step(self, t_ns: int) -> Output:
        """The twist and status for the control tick at ``t_ns``."""
        frames, self._frames = self._frames, []
        pose = self._pose_now(t_ns)
        if pose is None:
            return self._out(ZERO, 'pose_stale', None)
        f = self._last_frame
        if f is None or t_ns - f.t_ns > self.p.feature_timeout_s * 1e9:
            return self._out(ZERO, 'features_stale', pose)
        if f.gate_reason == NO_COUPLING:
            return self._out(ZERO, NO_COUPLING, pose)
        if self.mode is Mode.IDLE:
            if not (self._force_n >= self.p.contact_force_n):
                return self._out(ZERO, 'waiting_for_contact', pose)
            self._start = pose
            self._best = _Best()
            self._begin_find(t_ns, pose, 1, 'contact')
        for fr in frames:
            self._observe(fr, t_ns)
        if self._force_paused(t_ns):
            return self._out(ZERO, 'force_high', pose)
        if self.mode is Mode.HOLD:
            return self._hold(t_ns, pose)
        c = coords(pose, self._start)
        if self.mode is Mode.FIND and total_rotation_deg(c) > self.p.home_rotation_deg:
            self._drive(Mode.HOME, np.zeros(5), t_ns,
                        f'rotation {total_rotation_deg(c):.1f} deg > '
                        f'{self.p.home_rotation_deg:g} deg')
        if self.mode is Mode.FIND:
            return self._find(t_ns, pose, c)
        return self._drive_step(t_ns, pose, c)

    # ------------------------------------------------------------------------------ Find
    def _begin_find(self, t_ns: int, pose: Pose, find_pass: int, reason: str) -> None:
        self.find_pass = find_pass
        self._axis_i = 0
        self._set_mode(Mode.FIND, reason, t_ns)
        self._begin_axis(t_ns, coords(pose, self._start))

    def _begin_axis(self, t_ns: int, c: np.ndarray) -> None:
        self._base = c.copy()
        self._base[2] = 0.0                    # theta_z is held at the start's
        self._axis_best = _Best()
        self._base_area = float(np.median(self._areas)) if self._areas else 0.0
        self._phase = 'minus'
        self._aim(t_ns, -self._range())

    def _range(self) -> float:
        return self.p.sweep_range(self.axes[self._axis_i], self.find_pass)

    def _aim(self, t_ns: int, offset: float) -> None:
        self._target = self._base.copy()
        self._target[coord_index(self.axes[self._axis_i])] += offset
        self._target_t_ns = t_ns

    def _find(self, t_ns: int, pose: Pose, c: np.ndarray) -> Output:
        axis = self.axes[self._axis_i]
        if self._arrived(c, t_ns):
            if self._phase == 'minus':
                self._phase = 'plus'
                self._aim(t_ns, +self._range())
            elif self._phase == 'plus':
                self._phase = 'settle'
                # To the axis's best if something was seen there and it beats the base (by
                # more than segmentation noise); else back to the base.
                if self._axis_best.coords is not None \
                        and self._axis_best.area >= self.p.lost_area \
                        and self._axis_best.area > self._base_area * IMPROVEMENT + IMPROVEMENT_ABS:
                    self._target = self._axis_best.coords.copy()
                    self._target[2] = 0.0
                else:
                    self._target = self._base.copy()
                self._target_t_ns = t_ns
            else:
                self._axis_i += 1
                if self._axis_i < len(self.axes):
                    self._begin_axis(t_ns, c)
                elif self._best.area >= self.p.found_area:
                    self._enter_hold(t_ns, c, f'pass {self.find_pass} found area '
                                              f'{self._best.area:.3f}')
                    return self._hold(t_ns, pose)
                else:
                    self.find_pass += 1
                    self._axis_i = 0
                    self.reason = (f'pass {self.find_pass - 1} best area '
                                   f'{self._best.area:.3f} < {self.p.found_area:g}: widen')
                    self.transitions.append((t_ns, self.mode, self.reason))
                    self._begin_axis(t_ns, c)
                axis = self.axes[self._axis_i]
        rate = (self.p.find_rate_deg_s if axis in ROTATION_AXES else self.p.find_rate_mm_s)
        return self._out(self._towards(pose, c, rate, rate), '', pose)

    def _observe(self, fr: Frame, t_ns: int) -> None:
        """Use one frame: best tracking at the pose it was taken, the early stop, Hold's rules."""
        if self._start is None or fr.gate_reason == NO_COUPLING:
            return
        seen = self._pose_at(fr.t_ns)
        if seen is None:
            return
        c = coords(seen, self._start)
        area = fr.area if fr.valid else 0.0
        self._areas.append(area)
        filtered = float(np.median(self._areas))
        if self.mode is Mode.HOLD:
            if fr.valid and filtered >= self.p.lost_area:
                self._hold_best.offer(filtered, c, seen)
                self._best.offer(filtered, c, seen)
                self._lost_since_ns = None
            elif self._lost_since_ns is None:
                self._lost_since_ns = fr.t_ns
            if self._lost_since_ns is not None \
                    and t_ns - self._lost_since_ns > self.p.lost_timeout_s * 1e9:
                self._return_to_best(t_ns, 'view lost for '
                                           f'{(t_ns - self._lost_since_ns) * 1e-9:.1f} s')
            elif filtered < self.p.half_best_fraction * self._hold_best.area \
                    and self._lost_since_ns is None:
                self._return_to_best(t_ns, f'area {filtered:.3f} < '
                                           f'{self.p.half_best_fraction:g} x best '
                                           f'{self._hold_best.area:.3f}')
            return
        if self.mode is not Mode.FIND:
            return
        self._best.offer(filtered, c, seen)
        if self._phase in ('minus', 'plus'):
            self._axis_best.offer(filtered, c, seen)
        if fr.valid and shows_view(fr.area, fr.dx, fr.largest_component_fraction) \
                and filtered >= self.p.good_enough_area:
            self._enter_hold(t_ns, coords(self._pose_now(t_ns), self._start),
                             f'view good enough (area {filtered:.3f}): sweep stopped')

    # ------------------------------------------------------------------------------ Hold
    def _enter_hold(self, t_ns: int, c: np.ndarray, reason: str) -> None:
        self._set_mode(Mode.HOLD, reason, t_ns)
        self._hold_origin = float(c[self._c])
        self._hold_best = _Best()
        if self._best.coords is not None:
            self._hold_best.offer(self._best.area, self._best.coords, self._best.pose)
        self._lost_since_ns = None
        self._target = None

    def _hold(self, t_ns: int, pose: Pose) -> Output:
        p, f = self.p, self._last_frame
        c = coords(pose, self._start)
        if self.mode is not Mode.HOLD:            # a rule in _observe left Hold
            return self._drive_step(t_ns, pose, c)
        if not f.valid:
            return self._out(ZERO, f'invalid_frame:{f.gate_reason}', pose)
        if abs(f.dx) <= p.dead_band:
            return self._out(ZERO, 'in_dead_band', pose)
        cap = p.max_correction_deg           # the centring axis is a rotation (params.py)
        rate = _clip(-p.hold_gain_per_s * f.dx / p.dx_gain, p.rate_limit_deg_s)
        correction = float(c[self._c]) - self._hold_origin
        dt = 1.0 / p.rate_hz
        if abs(correction + rate * dt) > cap and abs(correction + rate * dt) > abs(correction):
            # Never past the cap: only the part of the step that stays inside it.
            room = math.copysign(cap, correction) - correction
            if room * rate <= 0.0 or abs(room) < CAP_TOLERANCE:
                return self._out(ZERO, 'correction_cap', pose)
            rate = room / dt
        rates = np.zeros(5)
        rates[self._c] = rate
        return self._out(twist_towards(pose, self._start, rates), '', pose)

    def _return_to_best(self, t_ns: int, reason: str) -> None:
        target = self._hold_best.coords if self._hold_best.coords is not None \
            else self._best.coords
        self._drive(Mode.RETURN, target if target is not None else np.zeros(5), t_ns, reason)

    # ------------------------------------------------------------------------------ Home / Return
    def _drive(self, mode: Mode, target: np.ndarray, t_ns: int, reason: str) -> None:
        self._set_mode(mode, reason, t_ns)
        self._target = target.copy()
        self._target[2] = 0.0
        self._target_t_ns = t_ns

    def _drive_step(self, t_ns: int, pose: Pose, c: np.ndarray) -> Output:
        if self._arrived(c, t_ns):
            if self.mode is Mode.HOME:
                self._begin_find(t_ns, pose, self.find_pass, 'home reached')
            else:
                self._begin_find(t_ns, pose, 1, 'best pose reached')
            return self._find(t_ns, pose, coords(pose, self._start))
        return self._out(self._towards(pose, c, self.p.home_rate_deg_s, self.p.home_rate_mm_s),
                         '', pose)

    # ------------------------------------------------------------------------------ helpers
    def _towards(self, pose: Pose, c: np.ndarray, rate_deg_s: float,
                 rate_mm_s: float) -> Twist:
        """Proportional approach to the target, each axis rate-limited."""
        err = self._target - c
        rates = self.p.approach_gain_per_s * err
        for i in range(5):
            rates[i] = _clip(rates[i], rate_deg_s if i < 3 else rate_mm_s)
        return twist_towards(pose, self._start, rates)

    def _arrived(self, c: np.ndarray, t_ns: int) -> bool:
        err = np.abs(self._target - c)
        ok = bool(np.all(err[:3] <= self.p.arrive_tol_deg) and
                  np.all(err[3:] <= self.p.arrive_tol_mm))
        # A target that cannot be reached (a blocked motion) is given up, not chased forever.
        return ok or t_ns - self._target_t_ns > self.p.move_timeout_s * 1e9

    def _force_paused(self, t_ns: int) -> bool:
        """DIMC yields to the force loop: no motion from ``pause_force_n`` until the force is
        back under ``resume_force_n`` (a slide or tilt on a tilted probe presses into the
        tissue faster than the admittance loop can follow). Move timers stop meanwhile."""
        f = self._force_n
        if self._paused_since_ns is None and f >= self.p.pause_force_n:
            self._paused_since_ns = t_ns
        elif self._paused_since_ns is not None and f < self.p.resume_force_n:
            self._target_t_ns += t_ns - self._paused_since_ns
            self._paused_since_ns = None
        return self._paused_since_ns is not None

    def _set_mode(self, mode: Mode, reason: str, t_ns: int) -> None:
        self.mode, self.reason = mode, reason
        self.transitions.append((t_ns, mode, reason))

    def _pose_now(self, t_ns: int) -> Pose | None:
        newest = self._poses.latest()
        if newest is None or t_ns - newest[0] > self.p.pose_timeout_s * 1e9:
            return None
        return newest[1]

    def _pose_at(self, t_ns: int) -> Pose | None:
        return self._poses.at(t_ns)

    def _out(self, twist: Twist, hold_reason: str, pose: Pose | None) -> Output:
        f = self._last_frame
        c = coords(pose, self._start) if pose is not None and self._start is not None \
            else np.zeros(5)
        axis, rng, corr = '', 0.0, 0.0
        if self.mode is Mode.FIND:
            axis, rng = self.axes[self._axis_i], self._range()
        elif self.mode is Mode.HOLD:
            axis = self.p.centring_axis
            corr = float(c[self._c]) - self._hold_origin
        best = self._best
        status = Status(
            mode=self.mode, find_pass=self.find_pass, axis=axis, search_range=rng,
            area=f.area if f else math.nan, dx=f.dx if f else math.nan,
            best_area=best.area,
            best_coords=tuple(best.coords) if best.coords is not None else (0.0,) * 5,
            best_pose=best.pose, coords=tuple(float(v) for v in c),
            total_rotation_deg=total_rotation_deg(c), cumulative_correction=corr,
            task_view=bool(f and f.valid and shows_view(f.area, f.dx,
                                                        f.largest_component_fraction)),
            reason=self.reason, hold_reason=hold_reason)
        return Output(twist, status)


def _clip(v: float, limit: float) -> float:
    return max(-limit, min(limit, v))
