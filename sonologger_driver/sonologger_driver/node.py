"""ROS 2 node of the Sonologger: the probe's IMU board and its ultrasound frames on one clock.

Threads:

- the **IMU reader** owns the transport: it opens it (exponential back-off), reads whatever
  arrived, feeds :class:`~sonologger_driver.imu.ImuPipeline` (parser, clock mapping, fusion) and
  publishes ``sonologger/imu`` for every sample straight from its thread. A read error, a
  vanished device or ``data_timeout_s`` without a valid sample ends the session: a throttled
  warning, status ``disconnected``, the transport closed, the parser, clock estimate and fusion
  reset, and re-open attempts; the first valid sample after that reports ``reconnected``.
- the **frame reader** (when ``frame_source`` is not ``none``) reads the source, paced at
  ``frame_rate_hz`` unless the device paces itself, and publishes ``us/image_raw``.
- the **executor** publishes ``sonologger/status`` at ``status_rate_hz`` (the readers also
  publish it on a change of link state) and, on the same timer, re-reads the node clock
  against the monotonic one.

One host clock: the cores stamp in ``time.monotonic_ns`` (IMU: the device time mapped to it;
frames: their receive time); each stamp is put on the node clock with one offset (node clock
minus monotonic, :class:`rus_common.stamps.ClockOffset`, changed only when the node clock
really moves), and each topic's stamps only increase (:class:`rus_common.stamps.TopicStamps`).
"""

from __future__ import annotations

import json
import math
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node
from rclpy.time import Time
from sensor_msgs.msg import Image, Imu

from rus_common import link as linkstate
from rus_common import qos
from rus_common.images import mono8_image
from rus_common.link import LinkMonitor
from rus_common.node_main import main_for
from rus_common.params import ConfigError, declare
from rus_common.serial_link import TransportReader
from rus_common.stamps import ClockOffset, TopicStamps, observe_clocks
from sonologger_driver.board_emulator import EmulatorConfig
from sonologger_driver.clock import HostClockMapper
from sonologger_driver.frame_sources import (
    Frame,
    FrameSource,
    FrameSourceError,
    SourceConfig,
    make_source,
)
from sonologger_driver.fusion import Fusion6
from sonologger_driver.imu import ImuPipeline, ImuReading
from sonologger_driver.params import FRAME_SOURCE_NONE, SonologgerParams
from sonologger_driver.transports import TransportConfig, make_transport

READ_TIMEOUT_S = 0.02
FRAME_STALL_S = 5.0
LEVELS = {linkstate.CONNECTED: DiagnosticStatus.OK, linkstate.RECONNECTED: DiagnosticStatus.OK,
          linkstate.CONNECTING: DiagnosticStatus.WARN, linkstate.WAITING: DiagnosticStatus.WARN,
          linkstate.DISCONNECTED: DiagnosticStatus.ERROR}
ENDED = 'ended'


class SonologgerDriverNode(Node, TransportReader):

    read_timeout_s = READ_TIMEOUT_S
    log_prefix = 'IMU: '
    sample_noun = 'IMU sample'

    def __init__(self, **kwargs) -> None:
        super().__init__('sonologger_driver', **kwargs)
        self.params = p = declare(self, SonologgerParams)
        self._log = self.get_logger()
        emulator = EmulatorConfig(rate_hz=p.imu_rate_hz, seed=p.emulator_seed,
                                  profile=p.emulator_profile)
        self.transport = make_transport(p.transport, TransportConfig(
            device=p.device, baudrate=p.baudrate, emulator=emulator))
        self.source: FrameSource | None = None
        if p.frame_source != FRAME_SOURCE_NONE:
            try:
                self.source = make_source(p.frame_source, SourceConfig(
                    uri=p.frame_source_uri, loop=p.frame_loop, layout=p.layout,
                    now_ns=time.monotonic_ns))
            except ValueError as exc:
                raise ConfigError(f"parameter 'frame_source_uri': {exc}") from exc
        self.pipeline = ImuPipeline(
            Fusion6(rate_hz=p.imu_rate_hz, gain=p.fusion_gain,
                    acceleration_rejection_deg=p.fusion_accel_rejection_deg,
                    rejection_timeout_s=p.fusion_rejection_timeout_s,
                    gyro_offset_correction=p.gyro_offset_correction),
            HostClockMapper())
        self.link = LinkMonitor(p.data_timeout_s, p.reconnect_min_s, p.reconnect_max_s)
        self.frame_link = LinkMonitor(FRAME_STALL_S, p.reconnect_min_s, p.reconnect_max_s)
        self.events: list[str] = []           # link state changes, in order (tests, status)
        self.imu_published = 0
        self.frames_published = 0
        self.frame_errors = 0
        self.internal_errors = 0
        self.clock_offset = ClockOffset()
        self.observe_clock()
        self._imu_stamps = TopicStamps(self.clock_offset)
        self._frame_stamps = TopicStamps(self.clock_offset)
        self._rate_mark = (time.monotonic_ns(), 0, 0)
        self._rates = (0.0, 0.0)

        tilt = math.radians(p.tilt_std_deg) ** 2
        self._orientation_cov = [tilt, 0.0, 0.0, 0.0, tilt, 0.0, 0.0, 0.0, math.pi ** 2]
        g2, a2 = p.gyro_noise_rad_s ** 2, p.accel_noise_m_s2 ** 2
        self._gyro_cov = [g2, 0.0, 0.0, 0.0, g2, 0.0, 0.0, 0.0, g2]
        self._accel_cov = [a2, 0.0, 0.0, 0.0, a2, 0.0, 0.0, 0.0, a2]

        self._imu_pub = self.create_publisher(Imu, 'sonologger/imu', qos.sensor())
        self._image_pub = self.create_publisher(Image, 'us/image_raw', qos.sensor())
        self._status_pub = self.create_publisher(DiagnosticArray, 'sonologger/status',
                                                 qos.state_stream())
        self._status_lock = threading.Lock()
        self.create_timer(1.0 / p.status_rate_hz, self._on_status_timer)

        self._stop = threading.Event()
        self._threads = [threading.Thread(target=self._reader_loop, name='sonologger_imu',
                                          daemon=True)]
        if self.source is not None:
            self._threads.append(threading.Thread(target=self._frame_loop,
                                                  name='sonologger_frames', daemon=True))
        self._log.info(f'Sonologger: IMU over {self.transport.describe()} at {p.imu_rate_hz:g} '
                       f'Hz; frames from {self.source.describe() if self.source else "none"}'
                       f'{f" ({p.layout})" if self.source else ""}')
        for t in self._threads:
            t.start()

    # ================================================================== clock
    def observe_clock(self) -> None:
        """Re-read the node clock against the monotonic one (executor thread, and at start)."""
        clock = self.get_clock()
        observe_clocks(self.clock_offset, lambda: clock.now().nanoseconds)

    def _stamp(self, stamps: TopicStamps, t_mono_ns: int):
        return Time(nanoseconds=stamps.ros_ns(t_mono_ns),
                    clock_type=self.get_clock().clock_type).to_msg()

    # ================================================================== IMU reader thread
    # (the loop is rus_common.serial_link.TransportReader._reader_loop)
    def _on_read(self, data: bytes, t_recv_ns: int) -> None:
        if not data:
            return
        readings = self.pipeline.feed(data, t_recv_ns)
        if readings:
            self._publish_imu(readings)
            self._event(self.link.data(t_recv_ns), 'imu')

    def _link_event(self, event: str | None) -> None:
        self._event(event, 'imu')

    def _lose(self, why: str, device_gone: bool) -> None:
        self.transport.close()
        # A new session either way: stale bytes, clock and attitude go (the board keeps no
        # state the host relies on, so a replug needs nothing more).
        self.pipeline.reset()
        event = self.link.lost(time.monotonic_ns(), why)
        if event:
            self._log.warn(f'IMU link lost ({why}); status disconnected, re-opening with '
                           'back-off', throttle_duration_sec=1.0)
            self._event(event, 'imu', log=False)

    def _publish_imu(self, readings: list[ImuReading]) -> None:
        frame_id = self.params.imu_frame_id
        for r in readings:
            msg = Imu()
            msg.header.stamp = self._stamp(self._imu_stamps, r.t_ns)
            msg.header.frame_id = frame_id
            q = msg.orientation
            q.w, q.x, q.y, q.z = r.quaternion
            msg.orientation_covariance = self._orientation_cov
            w, a = msg.angular_velocity, msg.linear_acceleration
            w.x, w.y, w.z = (float(v) for v in r.gyro_rad_s)
            a.x, a.y, a.z = (float(v) for v in r.accel_m_s2)
            msg.angular_velocity_covariance = self._gyro_cov
            msg.linear_acceleration_covariance = self._accel_cov
            self._imu_pub.publish(msg)
        self.imu_published += len(readings)

    # ================================================================== frame reader thread
    def _frame_loop(self) -> None:
        source, link = self.source, self.frame_link
        period = 1.0 / self.params.frame_rate_hz
        next_t = time.monotonic()
        while not self._stop.is_set():
            now = time.monotonic_ns()
            if not link.is_open:
                if not link.should_open(now):
                    self._stop.wait(0.01)
                    continue
                try:
                    source.open()
                except FrameSourceError as exc:
                    link.open_failed(now, str(exc))
                    self._log.warn(f'frames: {exc}; retrying', throttle_duration_sec=5.0)
                    continue
                self._event(link.opened(now), 'frames')
                next_t = time.monotonic()
            if not source.paced_by_device:
                delay = next_t - time.monotonic()
                if delay > 0.0 and self._stop.wait(delay):
                    break
                next_t = max(next_t + period, time.monotonic() - period)
            try:
                frame = source.read()
            except (FrameSourceError, ValueError) as exc:
                self.frame_errors += 1
                source.close()
                event = link.lost(time.monotonic_ns(), str(exc))
                self._log.warn(f'frames lost ({exc}); re-opening', throttle_duration_sec=1.0)
                self._event(event, 'frames', log=False)
                continue
            if frame is None:
                link.state = ENDED
                self._event(f'{ENDED}: end of {source.describe()}', 'frames')
                return
            try:
                self._publish_frame(frame)
            except Exception as exc:  # contained here: the frame thread must live on
                if self._stop.is_set() or not self.context.ok():
                    return
                self.internal_errors += 1
                self._log.error(f'frames: {type(exc).__name__}: {exc}',
                                throttle_duration_sec=1.0)
                continue
            self._event(link.data(frame.t_ns), 'frames')

    def _publish_frame(self, frame: Frame) -> None:
        self._image_pub.publish(mono8_image(frame.image, self._stamp(self._frame_stamps,
                                                                     frame.t_ns),
                                            self.params.image_frame_id))
        self.frames_published += 1

    # ================================================================== status
    def _event(self, event: str | None, stream: str, log: bool = True) -> None:
        if not event:
            return
        self.events.append(f'{stream} {event}')
        if log:
            self._log.info(f'{stream}: {event}')
        self.publish_status()

    def status(self) -> DiagnosticArray:
        now = time.monotonic_ns()
        t0, n_imu0, n_img0 = self._rate_mark
        if now - t0 >= 5e8:
            dt = (now - t0) * 1e-9
            self._rates = ((self.imu_published - n_imu0) / dt,
                           (self.frames_published - n_img0) / dt)
            self._rate_mark = (now, self.imu_published, self.frames_published)
        p, link = self.params, self.link
        clock = self.pipeline.clock
        imu_values = {
            'state': link.state, 'transport': p.transport, 'device': self.transport.describe(),
            'samples_published': self.imu_published, 'rate_hz': round(self._rates[0], 1),
            **self.pipeline.parser.stats.as_dict(), 'long_gaps': self.pipeline.long_gaps,
            'clock_drift_ppm': round(clock.drift_ppm, 1), 'clock_resets': clock.resets,
            'disconnects': link.disconnects, 'reconnects': link.reconnects,
            'open_failures': link.open_failures, 'internal_errors': self.internal_errors,
            'last_error': link.last_error,
            'retry_in_s': link.retry_in_s}
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        arr.status.append(self._diag('imu', link.state, imu_values, self.transport.describe()))
        if self.source is not None:
            fl = self.frame_link
            frame_values = {
                'state': fl.state, 'source': p.frame_source, 'uri': p.frame_source_uri,
                'layout': p.layout, 'frames_published': self.frames_published,
                'rate_hz': round(self._rates[1], 1), 'errors': self.frame_errors,
                'disconnects': fl.disconnects, 'reconnects': fl.reconnects,
                'last_error': fl.last_error}
            arr.status.append(self._diag('frames', fl.state, frame_values,
                                         self.source.describe()))
        return arr

    def _diag(self, name: str, state: str, values: dict, hardware_id: str) -> DiagnosticStatus:
        s = DiagnosticStatus(name=f'sonologger_driver: {name}', hardware_id=hardware_id,
                             level=LEVELS.get(state, DiagnosticStatus.OK), message=state)
        s.values = [KeyValue(key=k, value=v if isinstance(v, str) else json.dumps(v))
                    for k, v in values.items()]
        return s

    def _on_status_timer(self) -> None:
        self.observe_clock()
        self.publish_status()

    def publish_status(self) -> None:
        with self._status_lock:
            if self._stop.is_set():
                return
            self._status_pub.publish(self.status())

    def destroy_node(self) -> None:
        self._stop.set()
        for t in self._threads:
            t.join(2.0)
        self.transport.shutdown()
        if self.source is not None:
            self.source.close()
        super().destroy_node()


main = main_for('sonologger_driver', SonologgerDriverNode)
