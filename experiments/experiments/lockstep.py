"""Lockstep composition of the closed loop in one process, deterministic and faster than real time.

The same cores as the live graph, stepped on one simulated clock (int ns):

    World (1 kHz physics, F/T) ── Fr5Controller (the emulator's controller, no sockets)
      │ every state period (8 ms): the bridge's conversions — ft_sensor_data (tool frame, tared)
      │   → gravity compensation (rus_common.payload, tared where the bridge tares) → |F|;
      │   tcp_pose → Pose
      │   → force_admittance core → safety_supervisor core (on_wrench, on_force_cmd, step)
      │   → fr5_bridge servo shaping (twist_to_increment, limit_increment) → ServoCart mode 2
      │ every frame period (100 ms): B-mode synthesizer → us_perception pipeline (U-Net) →
      │   features, delivered ``features_latency_s`` later
      └ every control period (100 ms): the commander (DIMC, the self-probe, or nothing) → its
        twist → supervisor.on_dimc

With ``RigConfig(wrench_source='sensor')`` the wrench comes from the F/T sensor on its own link,
as on the paper's cart (a PX6D read by ``ft_driver`` at 1 kHz): every ``1 / sensor_rate_hz`` the
world's raw sample in the sensor frame goes through ft_driver's cores (``AxisMap``, the host
``Tare`` taken in the air at activation) and the payload's weight is removed at the newest TCP
orientation; force_admittance and the supervisor's ``on_wrench`` then run per sample, as their
nodes run per message. The supervisor's tick, the pose and the servo stay on the 8 ms period.

What the live graph adds is transport: DDS between processes and TCP to the emulator. The
activation, tare and ServoCart calls are the bridge's own (``fr5_bridge.session``), dispatched
straight into the controller. Ground truth (exact mask, true contact force) is recorded beside
what the controllers saw, for scoring only; no commander reads it.
"""

from __future__ import annotations

import time
from collections import defaultdict
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Protocol

import numpy as np

from dimc_controller.axes import Pose, quaternion_to_matrix
from force_admittance.admittance import admittance_vz, force_norm
from force_admittance.params import AdmittanceParams
from fr5_bridge.convert import pose_to_si
from fr5_bridge.params import BridgeParams
from fr5_bridge.servo import limit_increment, twist_to_increment
from fr5_bridge.session import activation_calls, servo_cart_params
from fr5_emulator.controller import Fr5Controller
from rus_common.payload import GravityCompensator, tool_rotation
from rus_common.schema import from_params_file
from safety_supervisor.params import SupervisorParams
from safety_supervisor.supervisor import SafetySupervisor
from sim_phantom.ultrasound import BModeSynthesizer
from sim_phantom.world import DT_S, World, WorldConfig
from us_perception.features import Features
from us_perception.geometry import ScanConverter
from us_perception.params import PerceptionParams
from us_perception.pipeline import PerceptionPipeline
from us_perception.segmenters import make_segmenter

if TYPE_CHECKING:
    from experiments.episode_bag import EpisodeBag

NS = 1_000_000_000
Twist = tuple[float, float, float, float, float, float]
ZERO: Twist = (0.0,) * 6


class Commander(Protocol):
    """What the rig drives: DIMC, the self-probe, or a scripted stand-in."""

    def on_pose(self, pose: Pose, t_ns: int) -> None: ...

    def on_force(self, force_norm_n: float, t_ns: int) -> None: ...

    def on_features(self, features: Features, stamp_ns: int) -> None: ...

    def step(self, t_ns: int) -> Twist: ...


@dataclass(frozen=True)
class RigParams:
    """The nodes' parameters as the live graph reads them (``config/<node>.yaml``)."""

    supervisor: SupervisorParams
    admittance: AdmittanceParams
    bridge: BridgeParams
    perception: PerceptionParams

    @classmethod
    def from_config(cls, config_dir: Path, **overrides: dict) -> RigParams:
        def load(schema, node, file=None):
            return from_params_file(schema, config_dir / f'{file or node}.yaml', node,
                                    overrides.get(node))
        return cls(supervisor=load(SupervisorParams, 'safety_supervisor'),
                   admittance=load(AdmittanceParams, 'force_admittance'),
                   bridge=load(BridgeParams, 'fr5_bridge'),
                   perception=load(PerceptionParams, 'us_perception'))


@dataclass(frozen=True)
class RigConfig:
    world: WorldConfig = field(default_factory=lambda: WorldConfig(scene='bladder_phantom'))
    frame_period_s: float = 0.1
    """B-mode frame period; 0: no frames and no perception (the force bench has no image)."""
    control_period_s: float = 0.1
    features_latency_s: float = 0.03     # about the perception node's frame -> features time
    control_phase_s: float = 0.05        # control ticks fall between frames, as in the graph
    wrench_source: str = 'controller'
    """'controller': ``ft_sensor_data`` of the 8 ms state push (the FR5 path); 'sensor': the F/T
    sensor read at ``sensor_rate_hz`` through ft_driver's cores (the paper's cart)."""
    sensor_rate_hz: float = 1000.0
    sensor_axes: str = 'x,y,z'
    """ft_driver's ``axes`` parameter: the sensor axis of each probe axis."""
    sensor_tare_samples: int = 100
    perception: str = 'pipeline'
    """'pipeline': the us_perception pipeline on the synthesized frame (the live graph's);
    'exact': the features of the synthesizer's exact mask (ground truth, to study the controller
    apart from segmentation errors; never for a reported result)."""

    def __post_init__(self) -> None:
        if self.frame_period_s < 0:
            raise ValueError(f'RigConfig.frame_period_s: >= 0, got {self.frame_period_s}')
        if self.wrench_source not in ('controller', 'sensor'):
            raise ValueError(f"RigConfig.wrench_source: 'controller' or 'sensor', got "
                             f'{self.wrench_source!r}')
        if not 0 < self.sensor_rate_hz <= 1000.0 or 1000.0 % self.sensor_rate_hz:
            raise ValueError(f'RigConfig.sensor_rate_hz: a divisor of the 1 kHz physics, got '
                             f'{self.sensor_rate_hz}')
        if self.perception not in ('pipeline', 'exact'):
            raise ValueError(f"RigConfig.perception: 'pipeline' or 'exact', got "
                             f'{self.perception!r}')


@dataclass
class Trace:
    """What happened, sampled per frame (features, truth) and per state period (force)."""

    frame_t_ns: list[int] = field(default_factory=list)
    area: list[float] = field(default_factory=list)
    dx: list[float] = field(default_factory=list)
    largest_fraction: list[float] = field(default_factory=list)
    valid: list[bool] = field(default_factory=list)
    gate_reason: list[str] = field(default_factory=list)
    true_area_px: list[int] = field(default_factory=list)   # exact mask pixels (polar)
    force_t_ns: list[int] = field(default_factory=list)
    force_n: list[float] = field(default_factory=list)      # measured |F| (compensated)
    tcp_t_ns: list[int] = field(default_factory=list)
    tcp_z_m: list[float] = field(default_factory=list)      # fr5/tcp_pose z, per state period
    true_force_n: list[float] = field(default_factory=list)
    level: list[int] = field(default_factory=list)
    level_changes: list[tuple[int, int, str]] = field(default_factory=list)


def pose_of(tcp_pose_mm_deg) -> Pose:
    """A controller TCP pose (mm, deg) as the bridge publishes it, then as DIMC reads it."""
    (x, y, z), q = pose_to_si(tcp_pose_mm_deg)
    return Pose(np.array([x, y, z]), quaternion_to_matrix(*q))


class LockstepRig:
    """One episode's world and stack. The published wrench is the bridge's: the tared
    tool-frame F/T without the payload's weight (``rus_common.payload``, the bridge's
    ``payload_*`` parameters; off when the mass is 0)."""

    def __init__(self, params: RigParams, config: RigConfig = RigConfig(),
                 bag: EpisodeBag | None = None) -> None:
        self.params, self.config = params, config
        self.bag = bag
        """Where the episode is written as the live graph's topics (experiments.episode_bag)."""
        self.world = World(config.world)
        b = params.bridge
        self.controller = Fr5Controller(self.world, state_period_ms=b.state_period_ms)
        self.supervisor = SafetySupervisor(params.supervisor)
        self.perception: PerceptionPipeline | None = None
        self.synth: BModeSynthesizer | None = None
        if config.frame_period_s > 0:
            pc = params.perception.pipeline_config()
            conv = ScanConverter(pc.geometry)
            seg = make_segmenter(params.perception.segmenter, model_path=None,
                                 threads=params.perception.threads, shape=conv.sector_shape,
                                 sector_mask=conv.sector)
            self.perception = PerceptionPipeline(pc, seg)
            self.synth = BModeSynthesizer(seed=config.world.seed)
        payload = params.bridge.payload
        self.gravity = GravityCompensator(payload) if payload.active else None
        self.limits = b.servo_limits()
        self.sensor: SensorPath | None = (SensorPath(config) if config.wrench_source == 'sensor'
                                          else None)
        self.t_ns = 0
        self.frames = 0
        self.trace = Trace()
        self._increment = (0.0,) * 6
        self._last_force_out = None
        self._pending: list[tuple[int, Features]] = []
        self._state_ns = b.state_period_ms * 1_000_000
        self._servo_started = False
        self._schedule: list[int] | None = None
        self.stage_s: dict[str, float] = defaultdict(float)
        """Wall seconds per stage of the loop (physics, state, servo, synth, perception,
        commander, bag), for the runner's profile."""
        self.last_sector: np.ndarray | None = None
        """The newest frame's scan-converted image (uint8), as us_perception publishes it."""
        self._activate()

    def _dispatch(self, method: str, params) -> object:
        with self.controller.lock:
            out = self.controller.dispatch(method, list(params))
        if isinstance(out, int) and out != 0:
            raise RuntimeError(f'{method}{tuple(params)} -> error {out}')
        if isinstance(out, list) and out and out[0] != 0:
            raise RuntimeError(f'{method}{tuple(params)} -> error {out[0]}')
        return out

    def _activate(self) -> None:
        """The bridge's activation sequence, tare included, then a few settled state periods."""
        for call in activation_calls(self.params.bridge.session_config(), tare=False):
            self._dispatch(call.method, call.params)
        self._advance(int(0.2 * NS))
        for call in activation_calls(self.params.bridge.session_config(), tare=True)[-2:]:
            self._dispatch(call.method, call.params)
        if self.sensor is not None:          # ft_driver's tare_at_start, in the same pose
            self.sensor.tare(self)
        tcp = self.controller.snapshot().tcp_pose
        self.tare_pose = pose_of(tcp)
        self._rotation = tool_rotation(tcp)
        if self.gravity is not None:
            self.gravity.set_tare(self._rotation)

    def _advance(self, dt_ns: int) -> None:
        end = self.t_ns + dt_ns
        step_ns = int(DT_S * NS)
        while self.t_ns < end:
            self.controller.tick(self.t_ns)
            self.world.step(DT_S)
            self.t_ns += step_ns

    def run(self, duration_s: float, commander: Commander | None = None,
            on_frame: Callable[[LockstepRig, Features], None] | None = None) -> Trace:
        """Step the loop for ``duration_s`` of simulated time. Runs resume where the last one
        stopped: the frame, control and state schedules carry over, so two runs of 1 s are one
        run of 2 s (with the same commander)."""
        cfg = self.config
        end = self.t_ns + int(round(duration_s * NS))
        frame_ns = int(round(cfg.frame_period_s * NS))
        frames = frame_ns > 0
        control_ns = int(round(cfg.control_period_s * NS))
        latency_ns = int(round(cfg.features_latency_s * NS))
        if self._schedule is None:
            self._schedule = [self.t_ns, self.t_ns + int(round(cfg.control_phase_s * NS)),
                              self.t_ns]
        next_frame, next_control, next_state = self._schedule
        step_ns = int(DT_S * NS)
        stage = self.stage_s
        clock = time.perf_counter
        sensor = self.sensor
        while self.t_ns < end:
            t = self.t_ns
            if sensor is not None and t >= sensor.next_ns:
                sensor.next_ns += sensor.period_ns
                self._sensor_sample(t, commander)
            if t >= next_state:
                next_state += self._state_ns
                self._state_period(t, commander)
            if frames and t >= next_frame:
                next_frame += frame_ns
                feats = self._frame(t)
                self._pending.append((t + latency_ns, t, feats))
                if on_frame is not None:
                    on_frame(self, feats)
            c0 = clock()
            while self._pending and self._pending[0][0] <= t:
                _, stamp, feats = self._pending.pop(0)
                if self.bag is not None:
                    self.bag.on_features(stamp, t, feats)
                if commander is not None:
                    commander.on_features(feats, stamp)     # stamped with the frame's time
            if t >= next_control:
                next_control += control_ns
                if commander is not None:
                    twist = commander.step(t)
                    self.supervisor.on_dimc(twist, t)
                    if self.bag is not None:
                        self.bag.on_command(t, twist, getattr(commander, 'last_output', None))
            c1 = clock()
            self.controller.tick(t)
            self.world.step(DT_S)
            self.t_ns += step_ns
            stage['commander'] += c1 - c0
            stage['physics'] += clock() - c1
        self._schedule = [next_frame, next_control, next_state]
        return self.trace

    def _wrench(self, t: int, ft: tuple[float, ...], commander: Commander | None):
        """One published wrench (ft/wrench): the admittance loop and the supervisor's input, as
        their nodes take each message; recorded."""
        f = ft[:3]
        norm = force_norm(f)
        out = admittance_vz(norm, self.params.admittance)
        self.supervisor.on_force_cmd(out.vz_m_s, t)
        self.supervisor.on_wrench(tuple(f), t)
        if commander is not None:
            commander.on_force(norm, t)
        tr = self.trace
        tr.force_t_ns.append(t)
        tr.force_n.append(norm)
        tr.true_force_n.append(float(np.linalg.norm(self.world.contact_force_world())))
        return out

    def _sensor_sample(self, t: int, commander: Commander | None) -> None:
        c0 = time.perf_counter()
        w = self.sensor.read(self.world)
        if self.gravity is not None:
            w = self.gravity.compensate_force(w, self._rotation)
        self._last_force_out = self._wrench(t, w, commander)
        self.stage_s['state'] += time.perf_counter() - c0

    def _state_period(self, t: int, commander: Commander | None) -> None:
        c0 = time.perf_counter()
        snap = self.controller.snapshot()
        pose = pose_of(snap.tcp_pose)
        self._rotation = tool_rotation(snap.tcp_pose)
        if self.sensor is None:
            ft = tuple(float(v) for v in snap.ft_data)
            if self.gravity is not None:
                ft = self.gravity.compensate(ft, self._rotation)
            out = self._wrench(t, ft, commander)
        else:
            ft, out = self.sensor.last, self._last_force_out
        if commander is not None:
            commander.on_pose(pose, t)
        sup = self.supervisor.step(t)
        c1 = time.perf_counter()
        if self.bag is not None:
            self.bag.on_state(t, ft, snap.tcp_pose, out, sup, self.supervisor)
            if self.bag.wants_truth(t):
                self.bag.on_truth(t, self.world.truth())
        c2 = time.perf_counter()
        tr = self.trace
        if not tr.level or tr.level[-1] != int(sup.level):
            tr.level_changes.append((t, int(sup.level), sup.reason))
        tr.tcp_t_ns.append(t)
        tr.tcp_z_m.append(float(pose.p[2]))
        tr.level.append(int(sup.level))
        c3 = time.perf_counter()
        self._servo(sup.twist)
        stage = self.stage_s
        stage['state'] += (c1 - c0) + (c3 - c2)
        stage['bag'] += c2 - c1
        stage['servo'] += time.perf_counter() - c3

    def _servo(self, twist: Twist) -> None:
        b = self.params.bridge
        inc = limit_increment(twist_to_increment(twist, b.cmd_period_s), self._increment,
                              self.limits)
        self._increment = inc
        if not self._servo_started:
            self._dispatch('ServoMoveStart', ())
            self._servo_started = True
        self._dispatch('ServoCart', servo_cart_params(inc, b.cmd_period_s))

    def _frame(self, t: int) -> Features:
        c0 = time.perf_counter()
        with self.controller.lock:
            scene = self.world.us_scene()
        frame = self.synth.render(scene, self.frames)
        self.frames += 1
        c1 = time.perf_counter()
        if self.bag is not None:
            self.bag.on_frame(t, frame.polar)
        c2 = time.perf_counter()
        result = self.perception.process(np.ascontiguousarray(frame.polar.T))
        self.last_sector = result.sector
        stage = self.stage_s
        stage['synth'] += c1 - c0
        stage['bag'] += c2 - c1
        stage['perception'] += time.perf_counter() - c2
        f = result.features
        if self.config.perception == 'exact' and f.gate_reason != 'no_coupling':
            exact = self.perception.converter.convert_mask(np.ascontiguousarray(frame.mask.T))
            f = self.perception.extractor.extract(exact, f.coupling_quality, True)
        tr = self.trace
        tr.frame_t_ns.append(t)
        tr.area.append(f.area)
        tr.dx.append(f.dx)
        tr.largest_fraction.append(f.largest_component_fraction)
        tr.valid.append(f.valid)
        tr.gate_reason.append(f.gate_reason)
        tr.true_area_px.append(int(frame.mask.sum()))
        return f


class SensorPath:
    """The F/T sensor on its own link, through ft_driver's cores: the raw sample in the sensor
    frame -> ``AxisMap`` (probe axes) -> the host ``Tare``. What the sensor emulator would
    frame and the driver would parse is byte transport, tested in ft_driver."""

    def __init__(self, config: RigConfig) -> None:
        from ft_driver.axes import AxisMap
        from ft_driver.tare import Tare
        self.axes = AxisMap.parse(config.sensor_axes)
        self.tare_core = Tare(samples=config.sensor_tare_samples)
        self.period_ns = int(round(NS / config.sensor_rate_hz))
        self.next_ns = 0
        self.last: tuple[float, ...] = (0.0,) * 6

    def tare(self, rig: LockstepRig) -> None:
        """ft_driver's tare at start: the next samples in the air become the host zero
        (no sensor ACK in the model: the host zero alone, after the ACK timeout)."""
        core = self.tare_core
        core.request(rig.t_ns)
        while core.running:
            rig._advance(self.period_ns)
            core.on_sample(self.axes.wrench(rig.world.ft_raw()), rig.t_ns)
        if not core.valid:
            raise RuntimeError(f'sensor tare: {core.last_result}')
        self.next_ns = rig.t_ns

    def read(self, world: World) -> tuple[float, ...]:
        self.last = self.tare_core.apply(self.axes.wrench(world.ft_raw()))
        return self.last


class DimcCommander:
    """The DIMC core as the rig's commander; keeps every tick's status."""

    def __init__(self, dimc) -> None:
        from dimc_controller.controller import Frame
        self._frame = Frame
        self.dimc = dimc
        self.statuses: list[tuple[int, object]] = []
        self.last_output = None

    def on_pose(self, pose: Pose, t_ns: int) -> None:
        self.dimc.on_pose(pose, t_ns)

    def on_force(self, force_norm_n: float, t_ns: int) -> None:
        self.dimc.on_force(force_norm_n, t_ns)

    def on_features(self, f: Features, stamp_ns: int) -> None:
        self.dimc.on_frame(self._frame(stamp_ns, f.area, f.dx, f.largest_component_fraction,
                                       f.valid, f.gate_reason))

    def step(self, t_ns: int) -> Twist:
        out = self.dimc.step(t_ns)
        self.statuses.append((t_ns, out.status))
        self.last_output = out
        return out.twist


class SelfProbeCommander:
    """The self-probe core as the rig's commander."""

    def __init__(self, probe) -> None:
        self.probe = probe

    def on_pose(self, pose: Pose, t_ns: int) -> None:
        self.probe.on_pose(pose, t_ns)

    def on_force(self, force_norm_n: float, t_ns: int) -> None:
        pass

    def on_features(self, f: Features, stamp_ns: int) -> None:
        self.probe.on_frame(stamp_ns, f.area, f.dx, f.valid)

    def step(self, t_ns: int) -> Twist:
        return self.probe.step(t_ns)
