"""ROS 2 node of the PX6D F/T sensor: ``ft/wrench`` at the sensor's rate, ``ft/tare``, status.

Threads:

- the **reader** owns the transport: it opens it (exponential back-off, ``rus_common.link``),
  sends START, reads whatever arrived, feeds :class:`~ft_driver.protocol.FrameParser`, maps the
  sensor axes to the probe frame (:class:`~ft_driver.axes.AxisMap`), subtracts the host zero
  (:class:`~ft_driver.tare.Tare`) and publishes ``ft/wrench`` for every sample straight from its
  thread. A read error, a vanished device or ``data_timeout_s`` without a valid wrench ends the
  session: a warning, status ``disconnected`` (the wrench is stale: nothing is published, so the
  supervisor's own timeout retreats), the transport closed, re-open attempts; the first valid
  wrench after that reports ``reconnected``. Tares run on this thread too, so the commands and
  the samples that follow them are ordered.
- the **executor** serves ``ft/tare`` (it asks the reader for a tare and waits for its end) and
  publishes ``ft/status`` at ``status_rate_hz`` (the reader also publishes it on a change), and on
  the same timer re-reads the node clock against the monotonic one.

Tare: with ``tare_at_start`` nothing is published before the first tare. A reconnect after a
tared session in which the device went away (a read or write error, a failed re-open, or a
different device node at the re-open: a replug powers the sensor up without its zero) holds
``ft/wrench`` until ``ft/tare`` succeeds, with the probe **in the air**; ``retare_on_reconnect``
tares by itself instead (benches only: this node cannot tell air from contact). A stream that
only stopped (``data_timeout_s`` with the same device node open throughout: the sensor stayed
powered, e.g. a stalled simulator) keeps its zero and resumes publishing when data returns.

Gravity compensation (``payload_mass_kg`` > 0): the tare zeroes the probe's weight only in the
pose it was taken in, so the node follows the tool orientation on ``fr5/tcp_pose`` and removes
the weight's change since the tare from the force (``rus_common.payload``, the bridge's code for
the controller's F/T). The tare's orientation is the newest pose when it completes (the first
one after it when none had come); until one is known nothing is published. Torques are about the
sensor's origin and are not compensated (only the force is used downstream).

One host clock: samples are stamped at reception on ``time.monotonic_ns`` (a batch spread back
at the nominal period, :class:`~ft_driver.clock.ReceiveStamper`) and put on the node clock with
one offset (:class:`rus_common.stamps.ClockOffset`); the stamps only increase.
"""

from __future__ import annotations

import json
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped, WrenchStamped
from rclpy.node import Node
from std_srvs.srv import Trigger

from ft_driver.axes import AxisMap
from ft_driver.clock import ReceiveStamper
from ft_driver.params import FtDriverParams
from ft_driver.protocol import (
    CMD_ACK,
    CMD_DATA,
    CMD_START,
    CMD_STOP,
    CMD_TARE,
    FrameParser,
    encode_command,
)
from ft_driver.sensor_emulator import EmulatorConfig
from ft_driver.tare import Tare
from ft_driver.transports import TransportConfig, TransportError, make_transport
from rus_common import link as linkstate
from rus_common import qos
from rus_common.link import LinkMonitor
from rus_common.messages import stamp, wrench_stamped
from rus_common.node_main import main_for
from rus_common.params import declare
from rus_common.payload import GravityCompensator, PayloadError, rotation_from_quaternion
from rus_common.serial_link import TransportReader
from rus_common.stamps import ClockOffset, TopicStamps, observe_clocks

READ_TIMEOUT_S = 0.005
HELD = 'held_needs_tare'
LEVELS = {linkstate.CONNECTED: DiagnosticStatus.OK, linkstate.RECONNECTED: DiagnosticStatus.OK,
          linkstate.CONNECTING: DiagnosticStatus.WARN, linkstate.WAITING: DiagnosticStatus.WARN,
          linkstate.DISCONNECTED: DiagnosticStatus.ERROR}


class FtDriverNode(Node, TransportReader):

    read_timeout_s = READ_TIMEOUT_S
    sample_noun = 'wrench'

    def __init__(self, **kwargs) -> None:
        super().__init__('ft_driver', **kwargs)
        self.params = p = declare(self, FtDriverParams)
        self._log = self.get_logger()
        self.axes = AxisMap.parse(p.axes)
        self.transport = make_transport(p.transport, TransportConfig(
            device=p.device, baudrate=p.baudrate,
            emulator=EmulatorConfig(rate_hz=p.rate_hz, mount=p.emulator_mount,
                                    seed=p.emulator_seed)))
        self.parser = FrameParser()
        self.stamper = ReceiveStamper(p.rate_hz)
        self.tare = Tare(p.tare_samples, p.tare_ack_timeout_s, p.tare_timeout_s)
        self.link = LinkMonitor(p.data_timeout_s, p.reconnect_min_s, p.reconnect_max_s)
        self.held = p.tare_at_start           # ft/wrench held until a tare succeeds
        self._auto_tare = p.tare_at_start     # the reader tares on the next data by itself
        self.events: list[str] = []           # link and tare events, in order (tests, status)
        self.published = 0
        self.internal_errors = 0
        self.last_wrench_ns: int | None = None    # monotonic receive time of the newest wrench
        self.clock_offset = ClockOffset()
        self.observe_clock()
        self._stamps = TopicStamps(self.clock_offset)
        self._rate_mark = (time.monotonic_ns(), 0)
        self._rate = 0.0
        self._tare_request = threading.Event()
        self._tare_done = threading.Event()
        self._device: object | None = None    # the device node of the last open (identity)

        self.gravity = GravityCompensator(p.payload) if p.payload.active else None
        self._rotation = None                 # newest tool orientation (fr5/tcp_pose)
        self._tare_pose_pending = False       # a tare completed before any pose came
        self.held_for_pose = 0                # samples not published: tare orientation unknown
        if self.gravity is not None:
            self.create_subscription(PoseStamped, 'fr5/tcp_pose', self._on_pose, qos.sensor())
        self._wrench_pub = self.create_publisher(WrenchStamped, 'ft/wrench', qos.sensor())
        self._status_pub = self.create_publisher(DiagnosticArray, 'ft/status',
                                                 qos.state_stream())
        self.create_service(Trigger, 'ft/tare', self._on_tare)
        self._status_lock = threading.Lock()
        self.create_timer(1.0 / p.status_rate_hz, self._on_status_timer)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._reader_loop, name='ft_reader', daemon=True)
        self._log.info(f'PX6D over {self.transport.describe()} at {p.rate_hz:g} Hz; axes '
                       f"'{self.axes}' -> {p.frame_id}; "
                       f'{"tare at start (probe in the air)" if p.tare_at_start else "no tare"}; '
                       + (f'gravity compensation {p.payload.mass_kg:g} kg (fr5/tcp_pose)'
                          if self.gravity is not None else 'no gravity compensation'))
        self._thread.start()

    # ================================================================== clock
    def observe_clock(self) -> None:
        clock = self.get_clock()
        observe_clocks(self.clock_offset, lambda: clock.now().nanoseconds)

    # ================================================================== reader thread
    # (the loop is rus_common.serial_link.TransportReader._reader_loop)
    def _start_session(self) -> None:
        identity = self.transport.identity()
        if identity != self._device:
            if self._device is not None:
                self._zero_lost()             # another device node: replugged, powered up
            self._device = identity
        self.transport.write(encode_command(CMD_START))
        self.parser.reset()
        self.stamper.reset()

    def _open_failed(self) -> None:
        self._zero_lost()                     # the device is not there: it lost power

    def _before_read(self, now_ns: int) -> None:
        if self._tare_request.is_set():
            self._tare_request.clear()
            self._begin_tare(now_ns)

    def _on_read(self, data: bytes, t_recv_ns: int) -> None:
        if data:
            self._handle(self.parser.feed(data), t_recv_ns)
        elif self.tare.running:
            self._tare_result(self.tare.poll(t_recv_ns))

    def _link_event(self, event: str | None) -> None:
        self._event(event)

    def _handle(self, frames: list, t_recv: int) -> None:
        n = sum(1 for f in frames if f.command == CMD_DATA)
        if n:
            self.last_wrench_ns = t_recv
            self._event(self.link.data(t_recv))
            if self._auto_tare and not self.tare.running:
                self._begin_tare(t_recv)
        stamps = iter(self.stamper.stamps(n, t_recv))
        axes, tare, pub, frame_id = self.axes, self.tare, self._wrench_pub, self.params.frame_id
        # In order: the samples before the sensor's ACK of TARE are not yet zeroed by it.
        for f in frames:
            if f.command != CMD_DATA:
                if f.command == CMD_ACK and f.payload[:1] == bytes((CMD_TARE,)):
                    tare.on_ack(t_recv)
                continue
            t = next(stamps)
            w = axes.wrench(f.wrench)
            if tare.running:
                self._tare_result(tare.on_sample(w, t))
                continue
            if self.held:
                continue
            w = tare.apply(w)
            if self.gravity is not None:
                if not self.gravity.ready or self._rotation is None:
                    self.held_for_pose += 1
                    continue
                w = self.gravity.compensate_force(w, self._rotation)
            pub.publish(wrench_stamped(w, stamp(self._stamps.ros_ns(t)), frame_id))
            self.published += 1

    def _begin_tare(self, t_ns: int) -> None:
        self.tare.request(t_ns)
        self.transport.write(encode_command(CMD_TARE))
        self._event('tare started', log=False)

    def _tare_result(self, result: str | None) -> None:
        if result is None:
            return
        if self.tare.valid and not self.tare.running and result.startswith('tared'):
            if self.gravity is not None:
                rotation = self._rotation
                if rotation is None:
                    self.gravity.clear_tare()
                    self._tare_pose_pending = True
                else:
                    self.gravity.set_tare(rotation)
            self.held = False
            self._auto_tare = False
            self._event(result)
        else:
            self._log.warn(result)
            self._event(result, log=False)
        self._tare_done.set()

    def _on_pose(self, msg: PoseStamped) -> None:
        q = msg.pose.orientation
        try:
            rotation = rotation_from_quaternion(q.x, q.y, q.z, q.w)
        except PayloadError:
            self._log.warn('fr5/tcp_pose: bad orientation dropped', throttle_duration_sec=1.0)
            return
        self._rotation = rotation
        if self._tare_pose_pending:
            self._tare_pose_pending = False
            self.gravity.set_tare(rotation)

    def _lose(self, why: str, device_gone: bool) -> None:
        self.transport.close()
        self.parser.reset()
        self.stamper.reset()
        # A tare asked for in this session must not run in the next one (the probe may be in
        # contact by then): it fails now, and the caller may ask again.
        self._tare_request.clear()
        was_running = self.tare.running
        if device_gone:
            self._zero_lost()                 # (a running tare fails with it)
        else:
            self.tare.abort('the link was lost during the tare')
        if was_running:
            self._tare_done.set()             # the waiting ft/tare call fails now
        event = self.link.lost(time.monotonic_ns(), why)
        if event:
            if self.held:
                then = ('re-tares by itself when it returns' if self._auto_tare else
                        'ft/wrench held until ft/tare (probe in the air)')
            else:
                then = 'the device is still there: its zero is kept if it stays'
            self._log.warn(f'F/T link lost ({why}); ft/wrench stale, re-opening with back-off; '
                           f'{then}', throttle_duration_sec=1.0)
            self._event(event, log=False)

    def _zero_lost(self) -> None:
        """The sensor may have lost its zero (a replug powers it up): after a tare, hold
        ``ft/wrench`` until a new one."""
        if not (self.tare.valid or self.tare.running):
            return
        self.tare.invalidate()
        self.held = True
        self._auto_tare = self.params.retare_on_reconnect

    # ================================================================== tare service
    def _on_tare(self, _request: Trigger.Request, response: Trigger.Response):
        if self.link.state not in linkstate.STREAMING:
            response.success = False
            response.message = f'no sensor data (link {self.link.state}); not tared'
            return response
        self._tare_done.clear()
        self._tare_request.set()
        finished = self._tare_done.wait(self.params.tare_timeout_s + 0.5)
        self._tare_request.clear()            # not taken up in time: withdrawn
        result = self.tare.last_result if finished else 'tare failed: no result in time'
        response.success = finished and result.startswith('tared') and self.tare.valid
        response.message = result
        return response

    # ================================================================== status
    def _event(self, event: str | None, log: bool = True) -> None:
        if not event:
            return
        self.events.append(event)
        if log:
            self._log.info(event)
        self.publish_status()

    @property
    def state(self) -> str:
        """The link state, or ``held_needs_tare`` while streaming without a valid tare."""
        if self.link.state in linkstate.STREAMING and self.held:
            return HELD
        return self.link.state

    def status(self) -> DiagnosticArray:
        now = time.monotonic_ns()
        t0, n0 = self._rate_mark
        if now - t0 >= 5e8:
            self._rate = (self.published - n0) / ((now - t0) * 1e-9)
            self._rate_mark = (now, self.published)
        p, link, tare = self.params, self.link, self.tare
        stale = None if self.last_wrench_ns is None else round((now - self.last_wrench_ns) * 1e-9,
                                                                3)
        values = {
            'state': self.state, 'transport': p.transport, 'device': self.transport.describe(),
            'axes': str(self.axes), 'published': self.published, 'rate_hz': round(self._rate, 1),
            'stale_s': stale, **self.parser.stats.as_dict(), 'tare': tare.state,
            'tare_valid': tare.valid, 'tare_offset': [round(v, 4) for v in tare.offset],
            'tares_done': tare.done, 'tares_failed': tare.failed,
            'last_tare': tare.last_result, 'disconnects': link.disconnects,
            'reconnects': link.reconnects, 'open_failures': link.open_failures,
            'internal_errors': self.internal_errors, 'last_error': link.last_error,
            'retry_in_s': link.retry_in_s}
        state = self.state
        level = DiagnosticStatus.WARN if state == HELD else LEVELS.get(state,
                                                                       DiagnosticStatus.OK)
        s = DiagnosticStatus(name='ft_driver: px6d', hardware_id=self.transport.describe(),
                             level=level, message=state)
        s.values = [KeyValue(key=k, value=v if isinstance(v, str) else json.dumps(v))
                    for k, v in values.items()]
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        arr.status.append(s)
        return arr

    def _on_status_timer(self) -> None:
        self.observe_clock()
        if self.link.state == linkstate.DISCONNECTED and self.last_wrench_ns is not None:
            self._log.warn(f'F/T sensor gone: no wrench for '
                           f'{(time.monotonic_ns() - self.last_wrench_ns) * 1e-9:.1f} s '
                           f'({self.link.last_error})', throttle_duration_sec=5.0)
        self.publish_status()

    def publish_status(self) -> None:
        with self._status_lock:
            if self._stop.is_set():
                return
            self._status_pub.publish(self.status())

    def destroy_node(self) -> None:
        self._stop.set()
        self._tare_done.set()
        self._thread.join(2.0)
        try:
            self.transport.write(encode_command(CMD_STOP))
        except TransportError:
            pass
        self.transport.shutdown()
        super().destroy_node()


main = main_for('ft_driver', FtDriverNode)
