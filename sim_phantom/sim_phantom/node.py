"""phantom_sim: the simulated hardware as one process.

Runs the MuJoCo world in real time (1 kHz physics and F/T), serves the FR5 controller protocol on
``host`` (XML-RPC ``rpc_port``, state push ``state_port``, text commands ``cmd_port``) backed by
that world, takes syringe events on ``sim/syringe_cmd``, publishes the probe's synthetic B-mode
frames on ``us/image_raw`` (polar, mono8: rows = samples along the beam, columns = beams from
the probe's −x side) and simulator ground truth on ``sim/truth`` and ``sim/us_mask`` (the exact
lumen mask of each frame, same stamp, 0/255). Ground truth is for scoring and consoles only: no
controller subscribes to ``sim/``.
The robot is reached only through the emulator's TCP protocol, as on the real arm.

Fault injection (``std_srvs/SetBool``, the simulated hardware's faults, for the fault tests and
a user's own): ``sim/fault/estop`` presses (true) or releases (false) the controller's
emergency stop; ``sim/fault/state_push`` false stalls the 20004 state push (sockets open), true
resumes it; ``sim/fault/rpc_link`` false cuts the XML-RPC link (connections reset), true
restores it.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import Image
from std_srvs.srv import SetBool

from fr5_emulator.controller import Fr5Controller
from fr5_emulator.server import Fr5Emulator
from ft_driver.sensor_emulator import EmulatorConfig, SensorEmulator
from rus_common import qos
from rus_common.images import mono8_image
from rus_common.node_main import main_for
from rus_common.params import ConfigError, declare
from rus_interfaces.msg import SimTruth, SyringeCommand
from sim_phantom import blind_poses
from sim_phantom.params import PhantomSimParams
from sim_phantom.realtime import RealtimeRunner
from sim_phantom.syringe import SyringeError, SyringeSchedule
from sim_phantom.ultrasound import BModeSynthesizer
from sim_phantom.world import World, WorldConfig

SCENARIO_DIR = Path(__file__).resolve().parent / 'scenarios'


def resolve_schedule(value: str) -> SyringeSchedule | None:
    """Load a syringe schedule: a path, or a file name in the package's scenarios/ folder."""
    if not value:
        return None
    path = Path(value)
    if not path.is_file():
        path = SCENARIO_DIR / value
    if not path.is_file():
        raise ConfigError(f"parameter 'syringe_schedule': no such file: {value}")
    try:
        return SyringeSchedule.from_yaml(path)
    except (SyringeError, OSError, ValueError) as exc:
        raise ConfigError(f"parameter 'syringe_schedule': {path}: {exc}") from exc


def polar_image(polar: np.ndarray, stamp, frame_id: str) -> Image:
    """A (beams, samples) uint8 frame as a mono8 Image: rows = samples (depth, the face at the
    top), columns = beams (left = the probe's -x side)."""
    return mono8_image(polar.T, stamp, frame_id)


class PhantomSimNode(Node):

    def __init__(self, **kwargs) -> None:
        super().__init__('phantom_sim', **kwargs)
        p = self.params = declare(self, PhantomSimParams)
        self.world = World(WorldConfig(
            scene=p.scene, seed=p.seed, syringe=resolve_schedule(p.syringe_schedule),
            start_pose=blind_poses.parse(p.start_pose) if p.start_pose else None))
        self.controller = Fr5Controller(self.world, state_period_ms=p.state_period_ms)
        self.emulator = Fr5Emulator(self.controller, self.world, host=p.host,
                                    rpc_port=p.rpc_port, state_port=p.state_port,
                                    cmd_port=p.cmd_port, own_clock=False)
        self.runner = RealtimeRunner(self._tick)
        self.synth = BModeSynthesizer(seed=p.seed)
        self.frames = 0
        self._image_pub = self.create_publisher(Image, 'us/image_raw', qos.sensor())
        self._mask_pub = self.create_publisher(Image, 'sim/us_mask', qos.sensor())
        self._truth_pub = self.create_publisher(SimTruth, 'sim/truth', qos.state_stream())
        self.create_subscription(SyringeCommand, 'sim/syringe_cmd', self._on_syringe,
                                 qos.state_stream())
        self.ft_sensor = None
        if p.ft_sensor_link:
            Path(p.ft_sensor_link).parent.mkdir(parents=True, exist_ok=True)
            # The world's F/T site is the sensor; its axes are the probe's (mount x,y,z).
            self.ft_sensor = SensorEmulator(EmulatorConfig(
                fed=True, link_path=p.ft_sensor_link, seed=p.seed,
                rate_hz=p.ft_sensor_rate_hz)).start()
            self._ft_every = round(1000.0 / p.ft_sensor_rate_hz)
            self._ft_steps = 0
            self.create_service(SetBool, 'sim/ft_sensor_plug', self._on_plug)
        inject = self.emulator.inject
        self._faults = {
            'sim/fault/estop': (self.controller.set_estop, 'e-stop pressed', 'e-stop released'),
            'sim/fault/state_push': (
                lambda up: inject.resume_state() if up else inject.stall_state(None),
                'state push resumed', 'state push stalled'),
            'sim/fault/rpc_link': (inject.set_rpc_link, 'XML-RPC link restored',
                                   'XML-RPC link cut')}
        for name in self._faults:
            self.create_service(SetBool, name, lambda req, resp, name=name:
                                self._on_fault(name, req, resp))
        self.emulator.start()
        self.runner.start()
        self.create_timer(1.0 / p.truth_rate_hz, self._publish_truth)
        if p.us_rate_hz > 0.0:
            self.create_timer(1.0 / p.us_rate_hz, self._publish_frame)
        self.get_logger().info(
            f'scene {p.scene} (seed {p.seed}, start {p.start_pose or "home"}); FR5 emulator on '
            f'{p.host}: XML-RPC '
            f'{self.emulator.rpc_port}, state {self.emulator.state_port}, text '
            f'{self.emulator.cmd_port}; state push {p.state_period_ms} ms')

    def _tick(self, dt_s: float) -> None:
        self.emulator.tick(self.world.t_ns, dt_s)
        if self.ft_sensor is not None:
            self._ft_steps += 1
            if self._ft_steps >= self._ft_every:
                self._ft_steps = 0
                self.ft_sensor.feed(self.world.ft_raw())

    def _on_plug(self, request: SetBool.Request, response: SetBool.Response):
        """sim/ft_sensor_plug: false pulls the sensor's USB cable, true plugs it back (a
        power-up: no zero, waiting for START)."""
        if request.data:
            self.ft_sensor.replug()
        else:
            self.ft_sensor.unplug()
        response.success, response.message = True, 'plugged' if request.data else 'unplugged'
        self.get_logger().warn(f'F/T sensor {response.message}')
        return response

    def _on_fault(self, name: str, request: SetBool.Request,
                  response: SetBool.Response) -> SetBool.Response:
        apply, on_true, on_false = self._faults[name]
        apply(bool(request.data))
        response.success, response.message = True, on_true if request.data else on_false
        self.get_logger().warn(f'{name}: {response.message}')
        return response

    def _on_syringe(self, msg: SyringeCommand) -> None:
        if not (math.isfinite(msg.volume_ml) and math.isfinite(msg.duration_s)):
            self.get_logger().warn('sim/syringe_cmd: non-finite command dropped')
            return
        with self.controller.lock:
            try:
                self.world.syringe.command(self.world.t_ns, msg.volume_ml, msg.duration_s)
            except SyringeError as exc:
                self.get_logger().warn(f'sim/syringe_cmd: {exc}')
                return
        self.get_logger().info(f'syringe: {msg.volume_ml:+.1f} mL over {msg.duration_s:g} s')

    def _publish_truth(self) -> None:
        if self.runner.error is not None:
            self.get_logger().fatal(f'world stopped: {self.runner.error!r}')
            raise RuntimeError('world thread failed') from self.runner.error
        with self.controller.lock:
            t = self.world.truth()
        self._truth_pub.publish(truth_message(t, self.runner.real_time_factor(),
                                              self.get_clock().now().to_msg()))

    def _publish_frame(self) -> None:
        with self.controller.lock:
            scene = self.world.us_scene()
        frame = self.synth.render(scene, self.frames)      # outside the lock: ~6 ms
        self.frames += 1
        stamp = self.get_clock().now().to_msg()
        self._image_pub.publish(polar_image(frame.polar, stamp, 'probe'))
        self._mask_pub.publish(polar_image(frame.mask * np.uint8(255), stamp, 'probe'))

    def destroy_node(self) -> None:
        self.runner.stop()
        self.emulator.stop()
        if self.ft_sensor is not None:
            self.ft_sensor.stop()
        super().destroy_node()


def truth_message(truth: dict, real_time_factor: float, stamp) -> SimTruth:
    """``sim/truth`` from ``World.truth()`` (scoring only; no controller subscribes)."""
    t = truth
    msg = SimTruth(sim_time_ns=t['t_ns'], contact_force_n=t['contact_force_n'],
                   contact_fz_world_n=t['contact_fz_world_n'],
                   surface_z_m=t['surface_z_m'], surface_lift_m=t['surface_lift_m'],
                   indentation_m=t['indentation_m'],
                   syringe_volume_ml=t['syringe_volume_ml'], tcp_x_m=t['tcp_x_m'],
                   tcp_y_m=t['tcp_y_m'], tcp_z_m=t['tcp_z_m'],
                   real_time_factor=float(real_time_factor))
    msg.header.stamp = stamp
    msg.header.frame_id = 'world'
    return msg


main = main_for('phantom_sim', PhantomSimNode)
