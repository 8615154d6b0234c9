"""What the operator sees, as rerun entities: one scene for the live graph and for any bag.

Pure: no ROS. Every ``on_*`` method takes the stream's own time (``t_ns``, the message's header
stamp: ROS time, so the live graph and a replayed bag land on the same ``ros_time`` timeline)
and plain values, and logs to one :class:`rerun.RecordingStream`. The message adapters
(:mod:`operator_console.topics`) turn ROS messages into these calls.

Entities (under the recording's root):

=============================  =====================================================================
``us/image``                   the sector image (``us/image_sector``) or, where a record has no
                               sector, the polar frame (``us/image_raw``)
``us/image/mask``              the U-Net mask as a segmentation overlay on the image
``us/image/centroid``          the mask's centroid (a point; pixel coordinates of the image)
``features/area``,             per-frame features (``us/features``) with the task-relevant-view
``features/dx``,               thresholds of :mod:`dimc_controller.view` drawn as their own
``features/largest_fraction``  series (``features/thresholds/*``)
``features/task_view``         1 while the frame shows the view, else 0
``dimc/mode``                  DIMC's mode as a number (0 Idle … 4 Return), ``dimc/events`` its
                               transitions with their reasons (text log)
``force/norm``, ``force/target``  |F| and F*; ``force/warn``, ``force/retreat`` the supervisor's
                               4.5 N and 5 N lines (from ``safety/state``)
``safety/level``, ``safety/events``  the supervisor's level and each change with its reason
``robot/status``, ``robot/link_age``  the bridge's view of the controller
``world/probe``                the probe pose in the robot base frame (a 3-D transform with axes)
``sonologger/orientation``,    the Sonologger's fused orientation (a 3-D transform with axes)
``sonologger/gyro``            and its angular rate magnitude [rad/s] (``sonologger/imu``)
``status``                     the clinician's plain state: holding, searching, retreating, ...
=============================  =====================================================================
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import rerun as rr

from dimc_controller import view

TIMELINE = 'ros_time'
MODE_NAMES = {0: 'IDLE', 1: 'FIND', 2: 'HOLD', 3: 'HOME', 4: 'RETURN'}
LEVEL_NAMES = {0: 'OK', 1: 'WARN', 2: 'RETREAT', 3: 'FAULT'}
# Mask label 1 drawn half transparent over the image.
MASK_COLOR = (255, 64, 64, 110)


def plain_state(mode: int | None, level: int | None, task_view: bool) -> str:
    """The state a clinician reads: the supervisor's action first, then DIMC's."""
    if level == 2:
        return 'retreating'
    if level == 3:
        return 'stopped'
    if mode is None:
        return 'waiting for the controller'
    if mode == 2:
        return 'holding' if task_view else 'holding (re-centring)'
    if mode in (1, 3, 4):
        return 'searching'
    return 'waiting for contact'


@dataclass
class SceneCounts:
    """What the scene logged, by kind: the console's own record, checked against the .rrd."""

    images: int = 0
    masks: int = 0
    features: int = 0
    dimc: int = 0
    force: int = 0
    safety: int = 0
    robot: int = 0
    poses: int = 0
    imu: int = 0
    mode_changes: list[tuple[int, str]] = field(default_factory=list)
    level_changes: list[tuple[int, str]] = field(default_factory=list)
    last_dx: float = math.nan


class Scene:
    """Log the graph's streams to ``rec``; see the module docstring for the entities."""

    def __init__(self, rec: rr.RecordingStream) -> None:
        self.rec = rec
        self.counts = SceneCounts()
        self._mode: int | None = None
        self._level: int | None = None
        self._task_view = False
        self._state: str | None = None
        self._image_source: str | None = None
        self._log_static()

    # --- static layout ------------------------------------------------------------------------
    def _log_static(self) -> None:
        log = self.rec.log
        log('us/image/mask', rr.AnnotationContext([(0, 'background', (0, 0, 0, 0)),
                                                   (1, 'lumen', MASK_COLOR)]), static=True)
        for name, color in (('features/area', (80, 160, 255)), ('features/dx', (255, 180, 0)),
                            ('features/largest_fraction', (120, 220, 120)),
                            ('force/norm', (80, 160, 255)), ('force/target', (120, 220, 120))):
            log(name, rr.SeriesLines(colors=[color], names=[name.split('/')[-1]]), static=True)
        for name in ('features/thresholds/area_min', 'features/thresholds/dx_max',
                     'features/thresholds/dx_min', 'features/thresholds/largest_fraction_min'):
            log(name, rr.SeriesLines(colors=[(160, 160, 160)], names=[name.split('/')[-1]],
                                     widths=[1.0]), static=True)
        log('force/warn', rr.SeriesLines(colors=[(255, 200, 0)], names=['4.5 N block']),
            static=True)
        log('force/retreat', rr.SeriesLines(colors=[(255, 40, 40)], names=['5 N retreat']),
            static=True)
        log('features/task_view', rr.SeriesPoints(colors=[(0, 200, 0)], names=['task view'],
                                                 marker_sizes=[2.0]), static=True)
        log('dimc/mode', rr.SeriesPoints(names=['DIMC mode (0 idle, 1 find, 2 hold, 3 home, '
                                                '4 return)'], marker_sizes=[2.0]), static=True)
        log('safety/level', rr.SeriesPoints(names=['supervisor (0 ok, 1 warn, 2 retreat, '
                                                   '3 fault)'], marker_sizes=[2.0]), static=True)
        log('world', rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        log('world/probe', rr.TransformAxes3D(0.05), static=True)
        log('sonologger/orientation', rr.TransformAxes3D(0.05), static=True)
        log('sonologger/gyro', rr.SeriesLines(names=['|gyro| [rad/s]']), static=True)
        log('world/probe/body', rr.Boxes3D(centers=[(0.0, 0.0, -0.06)],
                                           half_sizes=[(0.02, 0.008, 0.06)],
                                           colors=[(200, 200, 220)]), static=True)

    def _at(self, t_ns: int) -> None:
        self.rec.set_time(TIMELINE, timestamp=np.datetime64(int(t_ns), 'ns'))

    def _update_state(self, t_ns: int) -> None:
        state = plain_state(self._mode, self._level, self._task_view)
        if state != self._state:
            self._state = state
            self.rec.log('status', rr.TextDocument(f'# {state}', media_type='text/markdown'))
            self.rec.log('events', rr.TextLog(f'state: {state}', level='INFO'))

    # --- streams ------------------------------------------------------------------------------
    def on_image(self, t_ns: int, pixels: np.ndarray, source: str) -> None:
        """A mono8 frame; ``source`` 'sector' or 'polar'. A record with sector images shows
        only those (the polar frame is the same data before scan conversion)."""
        if source == 'polar' and self._image_source == 'sector':
            return
        self._image_source = source if self._image_source != 'sector' else 'sector'
        self._at(t_ns)
        self.rec.log('us/image', rr.Image(pixels))
        self.counts.images += 1

    def on_mask(self, t_ns: int, mask: np.ndarray) -> None:
        """The mask (0 / 255, the image's size): overlay and centroid."""
        self._at(t_ns)
        labels = (mask > 0).astype(np.uint8)
        self.rec.log('us/image/mask', rr.SegmentationImage(labels))
        ys, xs = np.nonzero(labels)
        if xs.size:
            self.rec.log('us/image/centroid', rr.Points2D([(float(xs.mean()), float(ys.mean()))],
                                                          radii=[4.0], colors=[(255, 255, 0)]))
        else:
            self.rec.log('us/image/centroid', rr.Clear(recursive=False))
        self.counts.masks += 1

    def on_features(self, t_ns: int, area: float, dx: float, largest_fraction: float,
                    valid: bool, gate_reason: str) -> None:
        self._at(t_ns)
        log = self.rec.log
        log('features/area', rr.Scalars(area))
        log('features/dx', rr.Scalars(dx))
        log('features/largest_fraction', rr.Scalars(largest_fraction))
        log('features/thresholds/area_min', rr.Scalars(view.MIN_AREA))
        log('features/thresholds/dx_max', rr.Scalars(view.MAX_ABS_DX))
        log('features/thresholds/dx_min', rr.Scalars(-view.MAX_ABS_DX))
        log('features/thresholds/largest_fraction_min', rr.Scalars(view.MIN_LARGEST_FRACTION))
        shows = valid and view.shows_view(area, dx, largest_fraction, mask_present=area > 0.0)
        log('features/task_view', rr.Scalars(1.0 if shows else 0.0))
        if not valid:
            log('features/gate', rr.TextLog(f'frame rejected: {gate_reason}', level='WARN'))
        self.counts.features += 1
        self.counts.last_dx = dx

    def on_dimc(self, t_ns: int, mode: int, find_pass: int, axis: str, reason: str,
                task_view: bool, best_area: float, cumulative_correction: float) -> None:
        self._at(t_ns)
        self.rec.log('dimc/mode', rr.Scalars(float(mode)))
        self.rec.log('dimc/best_area', rr.Scalars(best_area))
        self.rec.log('dimc/cumulative_correction', rr.Scalars(cumulative_correction))
        if mode != self._mode:
            name = MODE_NAMES.get(mode, str(mode))
            detail = f' pass {find_pass}' if mode == 1 else ''
            axis_s = f' on {axis}' if axis else ''
            self.rec.log('dimc/events', rr.TextLog(f'{name}{detail}{axis_s}: {reason}',
                                                   level='INFO'))
            self.counts.mode_changes.append((t_ns, name))
            self._mode = mode
        self._task_view = task_view
        self.counts.dimc += 1
        self._update_state(t_ns)

    def on_force(self, t_ns: int, force_norm_n: float, force_target_n: float,
                 enabled: bool) -> None:
        self._at(t_ns)
        self.rec.log('force/norm', rr.Scalars(force_norm_n))
        if enabled:
            self.rec.log('force/target', rr.Scalars(force_target_n))
        self.counts.force += 1

    def on_safety(self, t_ns: int, level: int, reason: str, force_norm_n: float,
                  warn_force_n: float, retreat_force_n: float) -> None:
        self._at(t_ns)
        self.rec.log('safety/level', rr.Scalars(float(level)))
        if math.isfinite(warn_force_n):
            self.rec.log('force/warn', rr.Scalars(warn_force_n))
        if math.isfinite(retreat_force_n):
            self.rec.log('force/retreat', rr.Scalars(retreat_force_n))
        if level != self._level:
            name = LEVEL_NAMES.get(level, str(level))
            text = f'supervisor {name}' + (f': {reason}' if reason else '')
            self.rec.log('safety/events', rr.TextLog(
                text, level='INFO' if level == 0 else 'WARN' if level == 1 else 'ERROR'))
            self.counts.level_changes.append((t_ns, name))
            self._level = level
        self.counts.safety += 1
        self._update_state(t_ns)

    def on_robot(self, t_ns: int, connected: bool, enabled: bool, estop: bool, main_code: int,
                 sub_code: int, link_age_s: float, servo_active: bool) -> None:
        self._at(t_ns)
        self.rec.log('robot/link_age', rr.Scalars(link_age_s))
        text = (f'connected {connected}, enabled {enabled}, servo {servo_active}, '
                f'e-stop {estop}, fault {main_code}/{sub_code}')
        self.rec.log('robot/status', rr.TextDocument(text))
        self.counts.robot += 1

    def on_imu(self, t_ns: int, quaternion_xyzw: tuple[float, float, float, float],
               gyro_rad_s: tuple[float, float, float]) -> None:
        self._at(t_ns)
        self.rec.log('sonologger/orientation',
                     rr.Transform3D(quaternion=rr.Quaternion(xyzw=quaternion_xyzw)))
        self.rec.log('sonologger/gyro', rr.Scalars(float(np.linalg.norm(gyro_rad_s))))
        self.counts.imu += 1

    def on_pose(self, t_ns: int, position_m: tuple[float, float, float],
                quaternion_xyzw: tuple[float, float, float, float]) -> None:
        self._at(t_ns)
        self.rec.log('world/probe', rr.Transform3D(translation=position_m,
                                                   quaternion=rr.Quaternion(xyzw=quaternion_xyzw)))
        self.counts.poses += 1


def blueprint():
    """The console's layout: the image large on the left; features, force, mode and supervisor
    level on one time axis on the right, with the clinician's state and the event log."""
    import rerun.blueprint as rrb
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.Spatial2DView(name='image', origin='us/image'),
                rrb.TextDocumentView(name='state', origin='status'),
                row_shares=[5, 1]),
            rrb.Vertical(
                rrb.TimeSeriesView(name='features', origin='features'),
                rrb.TimeSeriesView(name='force', origin='force'),
                rrb.TimeSeriesView(name='DIMC mode and supervisor level',
                                   contents=['dimc/mode', 'safety/level']),
                rrb.TextLogView(name='events', contents=['dimc/events', 'safety/events',
                                                         'events', 'operator/actions']),
                rrb.Spatial3DView(name='probe', origin='/',
                                  contents=['world/**', 'sonologger/orientation/**'])),
            column_shares=[3, 2]),
        collapse_panels=True)
