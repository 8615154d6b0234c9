"""A lockstep episode as the live graph's bag: its topics, names, types and rates, in MCAP.

The lockstep runner (experiments.lockstep) hands this recorder what each stage of the loop
produced; the messages are built by the nodes' own builders (``features_message``,
``force_messages``, the supervisor's and DIMC's ``state_message``, ``rus_common.messages``), so
every tool that reads a bag of the live graph (dataset_tools' episode scorer, rus_bag's player,
Foxglove) reads these too. Log time and header stamps are the simulated clock (int ns from the
world's start); nothing reads a wall clock, so the same seed gives a byte-identical file.

Topics (rate): ``ft/wrench``, ``fr5/tcp_pose``, ``force/cmd_vz``, ``force/state``,
``safety/cmd_twist`` (every 8 ms state period, as the bridge and the nodes downstream of it
publish); ``safety/state`` (every change of level or reason, and a 10 Hz heartbeat);
``us/features`` (per frame, logged when perception would have published it, stamped with the
frame's time); ``dimc/cmd_twist`` and ``dimc/state`` (per control tick, when a commander runs);
``sim/truth`` (10 Hz, scoring only); ``us/image_raw`` (per frame, only with ``images=True``: 1200
frames of 128 x 512 polar samples are ~80 MB a 120 s episode).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from dimc_controller.node import cmd_message
from dimc_controller.node import state_message as dimc_state_message
from force_admittance.admittance import AdmittanceOutput
from force_admittance.node import force_messages
from fr5_bridge.convert import pose_to_si
from rus_bag import BagWriter
from rus_common.messages import pose_stamped, stamp, twist_stamped, wrench_stamped
from safety_supervisor.node import state_message as safety_state_message
from safety_supervisor.supervisor import Output as SafetyOutput
from sim_phantom.node import polar_image, truth_message
from us_perception.features import Features
from us_perception.node import features_message

HEARTBEAT_NS = 100_000_000      # safety_supervisor's state_rate_hz 10
TRUTH_NS = 100_000_000          # sim/truth at 10 Hz
TOPICS = {
    'ft/wrench': 'geometry_msgs/msg/WrenchStamped',
    'fr5/tcp_pose': 'geometry_msgs/msg/PoseStamped',
    'force/cmd_vz': 'geometry_msgs/msg/TwistStamped',
    'force/state': 'rus_interfaces/msg/ForceState',
    'safety/cmd_twist': 'geometry_msgs/msg/TwistStamped',
    'safety/state': 'rus_interfaces/msg/SafetyState',
    'us/features': 'rus_interfaces/msg/ImageFeatures',
    'dimc/cmd_twist': 'geometry_msgs/msg/TwistStamped',
    'dimc/state': 'rus_interfaces/msg/DimcState',
    'sim/truth': 'rus_interfaces/msg/SimTruth',
}



def offered_qos(topic: str):
    """The QoS the live graph's publisher of ``topic`` offers (stored for rus_bag's player, so
    a played lockstep bag matches the nodes' subscriptions, deadlines included)."""
    from rus_common import qos
    return {'ft/wrench': qos.sensor, 'fr5/tcp_pose': qos.sensor, 'us/image_raw': qos.sensor,
            'force/cmd_vz': lambda: qos.command(qos.FORCE_CMD_PERIOD_S),
            'safety/cmd_twist': lambda: qos.command(qos.SAFETY_CMD_PERIOD_S),
            'dimc/cmd_twist': lambda: qos.command(qos.DIMC_CMD_PERIOD_S),
            'safety/state': qos.latched_state}.get(topic, qos.state_stream)()


class EpisodeBag:
    """Writes one lockstep episode; a context manager (closing finishes the MCAP summary)."""

    def __init__(self, path: str | Path, rig_params, *, metadata: dict[str, Any] | None = None,
                 images: bool = False) -> None:
        self.p = rig_params
        self.images = images
        self.writer = BagWriter(path, metadata=metadata or {}, reproducible=True)
        for topic, msgtype in TOPICS.items():
            self.writer.add_topic(topic, msgtype, offered_qos=[offered_qos(topic)])
        if images:
            self.writer.add_topic('us/image_raw', 'sensor_msgs/msg/Image',
                                  offered_qos=[offered_qos('us/image_raw')])
        self._safety_key: tuple[int, str] | None = None
        self._heartbeat_ns: int | None = None
        self._truth_ns: int | None = None

    @property
    def path(self) -> Path:
        return self.writer.path

    def __enter__(self) -> EpisodeBag:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        if not self.writer.closed:
            self.writer.close()

    # --- what the loop produced ------------------------------------------------------------------
    def on_state(self, t_ns: int, wrench: tuple[float, ...], tcp_pose_mm_deg,
                 admittance: AdmittanceOutput, safety: SafetyOutput, supervisor) -> None:
        """One 8 ms state period: the bridge's wrench and pose, the admittance loop's answer to
        that wrench, the supervisor's command and (on change or heartbeat) its state."""
        w, p = self.writer, self.p
        st = stamp(t_ns)
        frame = p.bridge.probe_frame
        w.write('ft/wrench', wrench_stamped(wrench, st, frame), t_ns)
        w.write('fr5/tcp_pose', pose_stamped(*pose_to_si(tcp_pose_mm_deg), st,
                                             p.bridge.base_frame), t_ns)
        cmd, force_state = force_messages(admittance, p.admittance, st)
        w.write('force/cmd_vz', cmd, t_ns)
        w.write('force/state', force_state, t_ns)
        w.write('safety/cmd_twist', twist_stamped(safety.twist, st, p.supervisor.probe_frame),
                t_ns)
        key = (int(safety.level), safety.reason)
        if key != self._safety_key or self._heartbeat_ns is None \
                or t_ns - self._heartbeat_ns >= HEARTBEAT_NS:
            self._safety_key, self._heartbeat_ns = key, t_ns
            w.write('safety/state', safety_state_message(safety, supervisor, p.supervisor, t_ns,
                                                         st), t_ns)

    def wants_truth(self, t_ns: int) -> bool:
        return self._truth_ns is None or t_ns - self._truth_ns >= TRUTH_NS

    def on_truth(self, t_ns: int, truth: dict) -> None:
        """``World.truth()`` at 10 Hz (real_time_factor 0: it has no meaning in lockstep)."""
        self._truth_ns = t_ns
        self.writer.write('sim/truth', truth_message(truth, 0.0, stamp(t_ns)), t_ns)

    def on_frame(self, t_ns: int, polar) -> None:
        """The frame as the simulator published it (only with ``images=True``)."""
        if self.images:
            self.writer.write('us/image_raw', polar_image(polar, stamp(t_ns), 'probe'), t_ns)

    def on_features(self, stamp_ns: int, log_ns: int, f: Features) -> None:
        """A frame's features, stamped with the frame's time, logged when they were delivered."""
        self.writer.write('us/features',
                          features_message(f, stamp(stamp_ns), self.p.perception.probe_frame),
                          log_ns)

    def on_command(self, t_ns: int, twist, dimc_output=None) -> None:
        """A control tick: the commander's twist (DIMC's ``Output`` gives dimc/state too)."""
        st = stamp(t_ns)
        frame = self.p.supervisor.probe_frame
        if dimc_output is not None:
            self.writer.write('dimc/cmd_twist', cmd_message(dimc_output, st, frame), t_ns)
            self.writer.write('dimc/state', dimc_state_message(dimc_output, st, frame), t_ns)
        else:
            self.writer.write('dimc/cmd_twist', twist_stamped(twist, st, frame), t_ns)
