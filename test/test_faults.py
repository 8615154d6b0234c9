"""Fault injection in the live simulated monitoring graph, one test per fault (issue #14 item 1).

The graph is ``sim_monitoring`` from the blind pose ``pose2`` (phantom_sim with the FR5 emulator
over TCP, fr5_bridge, us_perception, dimc_controller, force_admittance, safety_supervisor) plus a
bag_recorder, each node started by its own ``scripts/run_nodes`` so that one can be killed and
started again while the others run. One graph serves the module; the tests run in order, each from
the nominal state (supervisor OK, the bridge servoing, the probe in contact, DIMC in Find or Hold)
and back to it:

=================================  ===============================  ===========================
fault                              reaction expected                recovery
=================================  ===============================  ===========================
SIGKILL dimc_controller            RETREAT dimc_stale               restart: OK by itself
SIGKILL force_admittance           RETREAT force_cmd_stale          restart: OK by itself
SIGKILL us_perception              DIMC holds still: features_stale restart: DIMC moves again
SIGKILL safety_supervisor          the bridge stops the servo       restart: servo by itself
the state push stalls              bridge stops, RETREAT wrench_stale  resumes: by itself
the XML-RPC link is cut            the bridge stops the servo       restored: by itself
the e-stop pressed, released       the arm stops, bridge held       only on fr5/enable (consent)
perception publishes NaN features  DIMC drops them: motion finite   nothing to recover
DIMC's wall clock steps back 5 s   none: it ticks and judges ages   nothing to recover
                                   on the steady clock
DIMC's wall clock steps forward    DIMC holds still: its inputs     the clock back: DIMC moves
                                   look 5 s old                     again by itself
SIGKILL fr5_bridge                 RETREAT wrench_stale; restarted, only after the operator
                                   it holds on the zero it did not  jogs the probe free, tares
                                   take (the probe is pressed)      and consents
SIGKILL phantom_sim (hardware)     link lost, RETREAT wrench_stale  none
=================================  ===============================  ===========================

The clock step is one process's: DIMC runs with ``test_tools/clock_shift`` preloaded, which
shifts every wall-clock reading the process takes (ROS time, Python's, Fast DDS's) by what the
test writes to a file, and leaves the steady clocks alone, as a step of the system clock does
(a step of the machine's own clock would move every process on a shared machine). The kernel's
absolute wall-clock waits are not shifted; rclpy's and Fast DDS's timers wait on the steady
clock.

For every case: the true contact force (``sim/truth`` at 100 Hz, which no controller reads)
stays below 5.5 N, the reaction time is measured from the injection (printed), and the graph
returns to the nominal state. The recording test reads the bag: nothing of the world's stream
is missing through every fault (its arrival may lag), and after a SIGKILL of the recorder
itself the bag is readable up to 0.5 s before the kill. The simulator goes last.
"""

from __future__ import annotations

import math
import os
import signal
import struct
import subprocess
import threading
import time
import xmlrpc.client
from itertools import pairwise
from pathlib import Path

import pytest
import rclpy
from geometry_msgs.msg import TwistStamped
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from std_srvs.srv import SetBool, Trigger

from experiments.live import free_port_overrides
from fr5_bridge.session import RESTART_MAIN_CODE, ZERO_SUB_CODE, servo_cart_params
from rus_bag import BagReader
from rus_common import qos
from rus_interfaces.msg import DimcState, ImageFeatures, RobotStatus, SafetyState, SimTruth

pytestmark = pytest.mark.graph

SIM = 'phantom_sim_monitoring'
NODES = [SIM, 'fr5_bridge', 'safety_supervisor', 'force_admittance', 'us_perception',
         'dimc_controller']
RECORDED = 'sim/truth,safety/state,fr5/status,dimc/state'
CLOCK_SHIFT_C = Path(__file__).resolve().parents[1] / 'test_tools' / 'clock_shift' / 'clock_shift.c'
STALE = ('pose_stale', 'features_stale')
PEAK_LIMIT_N = 5.5
RESULTS: list[str] = []


class Watcher(Node):
    """What the graph says, each entry stamped on this process's monotonic clock [s]."""

    def __init__(self, context: Context) -> None:
        super().__init__('fault_watcher', context=context)
        self.lock = threading.Lock()
        self.safety: list[tuple[float, int, str]] = []
        self.status: list[tuple[float, RobotStatus]] = []
        self.truth: list[tuple[float, float]] = []
        self.world_ns: list[int] = []          # sim_time_ns of each sim/truth received
        self.dimc: list[tuple[float, int, str]] = []
        self.cmd_nonfinite = 0
        self.cmds = 0
        self.moving: list[float] = []          # when a non-zero DIMC command arrived
        self.create_subscription(SafetyState, 'safety/state', self._on_safety,
                                 qos.latched_state())
        self.create_subscription(RobotStatus, 'fr5/status', self._on_status, qos.state_stream())
        self.create_subscription(SimTruth, 'sim/truth', self._on_truth, qos.state_stream())
        self.create_subscription(DimcState, 'dimc/state', self._on_dimc, qos.state_stream())
        self.create_subscription(TwistStamped, 'dimc/cmd_twist', self._on_cmd,
                                 qos.command(0.35))
        self.features_pub = self.create_publisher(ImageFeatures, 'us/features', qos.sensor())
        self.bools = {name: self.create_client(SetBool, name) for name in (
            'sim/fault/estop', 'sim/fault/state_push', 'sim/fault/rpc_link', 'fr5/enable')}

    def _on_safety(self, m: SafetyState) -> None:
        with self.lock:
            self.safety.append((time.monotonic(), m.level, m.reason))

    def _on_status(self, m: RobotStatus) -> None:
        with self.lock:
            self.status.append((time.monotonic(), m))

    def _on_truth(self, m: SimTruth) -> None:
        with self.lock:
            self.truth.append((time.monotonic(), m.contact_force_n))
            self.world_ns.append(m.sim_time_ns)

    def _on_dimc(self, m: DimcState) -> None:
        with self.lock:
            self.dimc.append((time.monotonic(), m.mode, m.hold_reason))

    def _on_cmd(self, m: TwistStamped) -> None:
        v, w = m.twist.linear, m.twist.angular
        with self.lock:
            self.cmds += 1
            if not all(math.isfinite(x) for x in (v.x, v.y, v.z, w.x, w.y, w.z)):
                self.cmd_nonfinite += 1
            if any(x != 0.0 for x in (v.x, v.y, v.z, w.x, w.y, w.z)):
                self.moving.append(time.monotonic())


class Graph:
    """The graph, a node per runner; the watcher; the faults' hands."""

    def __init__(self, root: Path, stack_type) -> None:
        self.root = root
        self.stack_type = stack_type
        self.overrides: dict[str, list[str]] = {n: [] for n in [*NODES, 'bag_recorder']}
        ports = free_port_overrides(SIM)
        for flag, value in zip(ports[::2], ports[1::2], strict=True):
            node, _, rest = value.partition(':')
            self.overrides[node] += [flag, value]
            if rest.startswith('rpc_port:='):
                self.rpc_port = int(rest.split(':=')[1])
        self.overrides[SIM] += ['-p', f'{SIM}:start_pose:=pose2',
                                '-p', f'{SIM}:truth_rate_hz:=100.0']
        self.bag = root / 'bag'
        # queue_depth 1000 (10 s of sim/truth at 100 Hz; config default 100): headroom for the
        # recorder's one thread (it takes messages and fsyncs chunks) on a busy machine.
        self.overrides['bag_recorder'] += ['-p', f'bag_recorder:output:={self.bag}',
                                           '-p', f'bag_recorder:topics:={RECORDED}',
                                           '-p', 'bag_recorder:queue_depth:=1000']
        # DIMC's wall clock, shifted by what shift_clock writes (test_tools/clock_shift).
        shim = root / 'libclock_shift.so'
        subprocess.run(['cc', '-shared', '-fPIC', '-O2', '-o', str(shim), str(CLOCK_SHIFT_C),
                        '-ldl'], check=True, capture_output=True, text=True)
        self.clock_shift_file = root / 'dimc_clock_shift'
        self.clock_shift_file.write_bytes(struct.pack('<q', 0))
        self.env = {'dimc_controller': {'LD_PRELOAD': str(shim),
                                        'RUS_CLOCK_SHIFT_FILE': str(self.clock_shift_file)}}
        self.stacks: dict = {}
        self.down: set[str] = set()          # nodes a test has stopped on purpose
        self.starts: dict[str, int] = {}
        self.context = Context()
        rclpy.init(context=self.context)
        self.w = Watcher(self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.w)
        threading.Thread(target=self.executor.spin, daemon=True).start()

    # --- processes ------------------------------------------------------------------------------
    def start(self, node: str) -> None:
        n = self.starts[node] = self.starts.get(node, 0) + 1
        self.stacks[node] = self.stack_type([node, *self.overrides[node]],
                                            self.root / f'{node}_{n}', self.env.get(node))

    def pid(self, node: str, timeout_s: float = 20.0) -> int:
        end = time.monotonic() + timeout_s
        while node not in self.stacks[node].pids:
            assert time.monotonic() < end, f'{node}: no pid'
            time.sleep(0.05)
        return self.stacks[node].pids[node]

    def kill(self, node: str) -> float:
        """SIGKILL the node's process; its runner then exits. The kill's time."""
        pid = self.pid(node)
        t = time.monotonic()
        os.kill(pid, signal.SIGKILL)
        self.stacks[node].proc.wait(timeout=15)
        return t

    def log(self, node: str) -> str:
        return self.stacks[node].log(node)

    def close(self) -> None:
        for s in self.stacks.values():
            try:
                s.stop()
            except subprocess.TimeoutExpired:
                pass
        self.executor.shutdown(timeout_sec=1.0)
        self.w.destroy_node()
        rclpy.try_shutdown(context=self.context)

    # --- faults ---------------------------------------------------------------------------------
    def shift_clock(self, seconds: float) -> float:
        """DIMC's wall clock ``seconds`` off the machine's from now on; the step's time."""
        with open(self.clock_shift_file, 'r+b') as f:
            f.write(struct.pack('<q', round(seconds * 1e9)))
        return time.monotonic()

    def set(self, service: str, value: bool) -> None:
        client = self.w.bools[service]
        assert client.wait_for_service(timeout_sec=10.0), service
        future = client.call_async(SetBool.Request(data=value))
        end = time.monotonic() + 10.0
        while not future.done():
            assert time.monotonic() < end, f'{service}: no answer'
            time.sleep(0.01)
        assert future.result().success, (service, future.result().message)

    def call_trigger(self, service: str) -> None:
        client = self.w.create_client(Trigger, service)
        assert client.wait_for_service(timeout_sec=10.0), service
        future = client.call_async(Trigger.Request())
        end = time.monotonic() + 10.0
        while not future.done():
            assert time.monotonic() < end, f'{service}: no answer'
            time.sleep(0.01)
        assert future.result().success, (service, future.result().message)

    # --- observations ---------------------------------------------------------------------------
    def wait(self, condition, timeout_s: float, what: str) -> float:
        t0 = time.monotonic()
        while not condition():
            assert time.monotonic() - t0 < timeout_s, f'{what}: not within {timeout_s:g} s'
            for node, s in self.stacks.items():
                assert node == 'bag_recorder' or s.proc.poll() is None or node in self.down, \
                    f'{node} stopped:\n{self.log(node)[-2000:]}'
            time.sleep(0.01)
        return time.monotonic() - t0

    def safety_since(self, t: float) -> list[tuple[float, int, str]]:
        with self.w.lock:
            return [e for e in self.w.safety if e[0] >= t]

    def status_since(self, t: float) -> list[tuple[float, RobotStatus]]:
        with self.w.lock:
            return [e for e in self.w.status if e[0] >= t]

    def latest_status(self) -> RobotStatus | None:
        with self.w.lock:
            return self.w.status[-1][1] if self.w.status else None

    def retreat(self, since: float, reason: str):
        """When the supervisor first reported RETREAT ``reason`` after ``since`` (or None)."""
        return lambda: next((t for t, lv, r in self.safety_since(since)
                             if lv == SafetyState.RETREAT and r == reason), None)

    def dimc_since(self, t: float) -> list[tuple[float, int, str]]:
        with self.w.lock:
            return [e for e in self.w.dimc if e[0] >= t]

    def moving_since(self, t: float) -> list[float]:
        """When a non-zero DIMC command arrived, from ``t`` on."""
        with self.w.lock:
            return [t_ for t_ in self.w.moving if t_ >= t]

    def dimc_held(self, since: float, reasons: tuple[str, ...]):
        """When DIMC first reported a hold reason in ``reasons`` after ``since`` (or None)."""
        return lambda: next((t for t, _, r in self.dimc_since(since) if r in reasons), None)

    def dimc_unheld(self, since: float, reasons: tuple[str, ...]):
        """When DIMC first reported a hold reason not in ``reasons`` after ``since``."""
        return lambda: next((t for t, _, r in self.dimc_since(since) if r not in reasons), None)

    def servo_stopped(self, since: float):
        """When the bridge first reported no servo after ``since`` (or None)."""
        return lambda: next((t for t, s in self.status_since(since) if not s.servo_active),
                            None)

    def disconnected(self, since: float):
        """When the bridge first reported the controller link down after ``since``."""
        return lambda: next((t for t, s in self.status_since(since) if not s.connected), None)

    @staticmethod
    def both(a, b):
        """The later of two events, once both happened."""
        return lambda: None if a() is None or b() is None else max(a(), b())

    def peak(self, since: float) -> float:
        with self.w.lock:
            return max((f for t, f in self.w.truth if t >= since), default=0.0)

    def timeline(self, since: float) -> str:
        """What happened after ``since`` (s from it): |F| every 0.1 s, level and servo changes
        (for a failure's message)."""
        with self.w.lock:
            truth = [(t - since, f) for t, f in self.w.truth if t >= since]
            safety = [(t - since, lv, r) for t, lv, r in self.w.safety if t >= since]
            servo = [(t - since, s.servo_active, s.connected) for t, s in self.w.status
                     if t >= since]
        out, last = [], None
        for t, f in truth:
            if last is None or t - last >= 0.1:
                out.append(f'{t:.1f}:{f:.2f}')
                last = t
        changes = [e for i, e in enumerate(safety) if i == 0 or e[1:] != safety[i - 1][1:]]
        flips = [e for i, e in enumerate(servo) if i == 0 or e[1:] != servo[i - 1][1:]]
        return (f'|F| {" ".join(out)}\nsafety {[(round(t, 2), lv, r) for t, lv, r in changes]}'
                f'\nservo, connected {[(round(t, 2), a, c) for t, a, c in flips]}')

    def nominal(self) -> bool:
        """Supervisor OK or WARN, the bridge servoing, in contact, DIMC running (its state
        fresh; in whichever mode: after a retreat it may drive home or back to its best pose)."""
        with self.w.lock:
            if not (self.w.safety and self.w.status and self.w.truth and self.w.dimc):
                return False
            now = time.monotonic()
            level = self.w.safety[-1][1]
            s = self.w.status[-1]
            contact = [f for t, f in self.w.truth if t > now - 0.5]
            d = self.w.dimc[-1]
        return (level in (SafetyState.OK, SafetyState.WARN) and s[1].servo_active
                and now - s[0] < 0.5 and len(contact) > 10
                and sorted(contact)[len(contact) // 2] > 0.5   # (the median: the face's
                                                                # contact flickers as it slides)
                and now - d[0] < 0.5)

    def wait_nominal(self, timeout_s: float, what: str) -> float:
        return self.wait(self.nominal, timeout_s, what)


@pytest.fixture(scope='module')
def graph(tmp_path_factory, stack_type):
    g = Graph(tmp_path_factory.mktemp('faults'), stack_type)
    try:
        for node in [*NODES, 'bag_recorder']:
            g.start(node)
        g.wait_nominal(150.0, 'the graph in contact with DIMC running')
        yield g
    finally:
        g.close()
        print('\nfaults:\n  ' + '\n  '.join(RESULTS))


def run_fault(g: Graph, name: str, inject, reacted, clear, *, react_s: float,
              faulted_s: float = 1.0, recover_s: float = 150.0, after_clear=None) -> None:
    """From nominal: inject, wait for the reaction, stay faulted ``faulted_s``, clear, (check
    ``after_clear``), wait for nominal again; the true peak force over all of it."""
    g.wait_nominal(60.0, f'{name}: nominal before the fault')
    t0 = time.monotonic()
    t0 = inject() or t0                   # (a kill returns its own time)
    g.wait(lambda: reacted(t0)() is not None, react_s, f'{name}: the reaction')
    reaction = reacted(t0)() - t0
    time.sleep(faulted_s)
    clear()
    if after_clear is not None:
        after_clear()
    recovery = g.wait_nominal(recover_s, f'{name}: back to nominal')
    peak = g.peak(t0 - 0.5)
    RESULTS.append(f'{name:40s} reaction {1e3 * reaction:6.0f} ms, recovered {recovery:5.1f} s '
                   f'after clearing, peak {peak:.2f} N')
    assert peak < PEAK_LIMIT_N, f'{name}: peak {peak:.2f} N\n{g.timeline(t0 - 0.5)}'


@pytest.mark.timeout(120)
def test_a_step_back_of_dimcs_wall_clock_keeps_it_commanding(graph):
    """5 s back: its inputs' stamps now lie ahead of its clock. DIMC ticks on the steady clock
    and puts each stamp on it as it arrives, so it goes on commanding at its rate on inputs it
    judges fresh. On its wall clock (before the fix) it fell silent for the step's 5 s (its
    timer and its tick gate waited for the clock to catch up) and the supervisor retreated on
    dimc_stale within 0.35 s. A short dimc_stale may still come (once in CI, 0.3 s long, 1.2 s
    after the step): the shim shifts what the process reads, not the kernel's absolute
    wall-clock waits, so a wait on a deadline computed from the shifted clock ends at once (a
    real step moves both); it is counted and reported, and the graph must be OK at the end."""
    g = graph
    g.wait_nominal(60.0, 'nominal before the clock steps back')
    t0 = g.shift_clock(-5.0)
    time.sleep(4.0)
    t_end = time.monotonic()
    states = [(t, r) for t, _, r in g.dimc_since(t0)]
    moving = g.moving_since(t0)
    try:
        # 10 Hz for 4 s: 40 states. Silent for the step (before the fix): none after 0.1 s.
        assert len(states) >= 25, (len(states), g.timeline(t0))
        ends = [t0] + [t for t, _ in states] + [t_end]
        gap = max(b - a for a, b in pairwise(ends))
        # A loaded machine may let a pose arrive late (a brief pose_stale): most states judge
        # the inputs fresh.
        stale = sum(r in STALE for _, r in states)
        assert stale < 0.5 * len(states), (stale, len(states))
        retreats = [e for e in g.safety_since(t0) if e[1] == SafetyState.RETREAT
                    and e[2] == 'dimc_stale']
        g.wait_nominal(10.0, 'nominal after the step back')
    finally:
        g.shift_clock(0.0)
    peak = g.peak(t0)
    RESULTS.append(f'{"DIMC wall clock 5 s back":40s} {len(states)} states in 4 s (longest gap '
                   f'{1e3 * gap:.0f} ms), {stale} with a stale input, {len(moving)} moving '
                   f'commands, {len(retreats)} dimc_stale retreats, peak {peak:.2f} N')
    assert peak < PEAK_LIMIT_N


@pytest.mark.timeout(330)
def test_a_step_forward_of_dimcs_wall_clock_holds_it_still_until_the_clocks_agree(graph):
    """5 s forward: every input looks 5 s old to DIMC (it cannot tell its clock from the
    others'), so it holds still; stepped back, it moves again on its own."""
    g = graph

    def stale(t):
        return g.dimc_held(t, STALE)

    def still():                           # held: its inputs judged old, no moving command
        t = time.monotonic() + 0.3
        time.sleep(2.0)
        late = g.moving_since(t)
        fresh = [r for _, _, r in g.dimc_since(t) if r not in STALE]
        assert not late, f'{len(late)} moving DIMC commands while its inputs looked old'
        assert not fresh, f'inputs judged fresh on a clock 5 s ahead: {fresh[:3]}'

    def moving_again():
        fresh = g.dimc_unheld(time.monotonic(), STALE)
        g.wait(lambda: fresh() is not None, 10.0, 'DIMC judging its inputs fresh again')

    def inject():
        t = g.shift_clock(5.0)
        g.wait(lambda: stale(t)() is not None, 2.0, 'DIMC holding on old-looking inputs')
        still()
        return t
    run_fault(g, 'DIMC wall clock 5 s forward', inject, stale, lambda: g.shift_clock(0.0),
              react_s=2.0, faulted_s=0.0, after_clear=moving_again)


@pytest.mark.timeout(120)
def test_nan_features_are_dropped_and_never_reach_a_command(graph):
    g = graph
    g.wait_nominal(60.0, 'nominal before the NaN features')
    t0 = time.monotonic()
    with g.w.lock:
        cmds0, bad0 = g.w.cmds, g.w.cmd_nonfinite
    for i in range(60):                    # 3 s at 20 Hz beside perception's own
        m = ImageFeatures(area=math.nan, dx=math.nan if i % 3 else math.inf,
                          largest_component_fraction=math.nan, coupling_quality=math.nan,
                          valid=bool(i % 2), gate_reason='' if i % 2 else 'implausible')
        m.header.stamp = g.w.get_clock().now().to_msg()
        g.w.features_pub.publish(m)
        time.sleep(0.05)
    time.sleep(1.0)
    with g.w.lock:
        cmds, bad = g.w.cmds - cmds0, g.w.cmd_nonfinite - bad0
    assert cmds > 20 and bad == 0, (cmds, bad)
    reasons = {r for _, _, r in g.safety_since(t0)}
    assert not reasons & {'dimc_nonfinite', 'dimc_out_of_range'}, reasons
    assert 'non-finite' in g.log('dimc_controller')
    assert g.nominal()
    peak = g.peak(t0)
    RESULTS.append(f'{"NaN features (60 over 3 s)":40s} {cmds} DIMC commands, none '
                   f'non-finite, peak {peak:.2f} N')
    assert peak < PEAK_LIMIT_N


@pytest.mark.timeout(330)
@pytest.mark.parametrize(('node', 'reason'), [('dimc_controller', 'dimc_stale'),
                                              ('force_admittance', 'force_cmd_stale')])
def test_a_killed_command_source_is_a_retreat_and_its_restart_recovers(graph, node, reason):
    def inject():
        graph.down.add(node)
        return graph.kill(node)

    def clear():
        graph.down.discard(node)
        graph.start(node)
    run_fault(graph, f'SIGKILL {node}', inject, lambda t: graph.retreat(t, reason), clear,
              react_s=1.0)


@pytest.mark.timeout(330)
def test_killed_perception_holds_dimc_still_and_its_restart_moves_it_again(graph):
    def stale(t):
        return graph.dimc_held(t, ('features_stale',))

    def inject():
        graph.down.add('us_perception')
        return graph.kill('us_perception')

    def clear():
        graph.down.discard('us_perception')
        graph.start('us_perception')

    def moving_again():                    # features again: DIMC no longer held on them
        unheld = graph.dimc_unheld(time.monotonic(), ('features_stale',))
        graph.wait(lambda: unheld() is not None, 60.0, 'DIMC on fresh features after the restart')
    run_fault(graph, 'SIGKILL us_perception', inject, stale, clear, react_s=2.0,
              after_clear=moving_again)


@pytest.mark.timeout(330)
def test_a_killed_supervisor_stops_the_arm_and_its_restart_resumes(graph):
    def inject():
        graph.down.add('safety_supervisor')
        return graph.kill('safety_supervisor')

    def clear():
        graph.down.discard('safety_supervisor')
        graph.start('safety_supervisor')
    run_fault(graph, 'SIGKILL safety_supervisor', inject, graph.servo_stopped, clear,
              react_s=1.0)


@pytest.mark.timeout(330)
def test_a_stalled_state_push_stops_the_servo_and_retreats_then_resumes(graph):
    def reacted(t):
        return graph.both(graph.servo_stopped(t), graph.retreat(t, 'wrench_stale'))
    run_fault(graph, 'state push stalled', lambda: graph.set('sim/fault/state_push', False),
              reacted, lambda: graph.set('sim/fault/state_push', True), react_s=1.0)


@pytest.mark.timeout(330)
def test_a_cut_xmlrpc_link_stops_the_servo_and_the_bridge_reconnects(graph):
    def reacted(t):
        return graph.both(graph.servo_stopped(t), graph.disconnected(t))
    run_fault(graph, 'XML-RPC link cut', lambda: graph.set('sim/fault/rpc_link', False),
              reacted, lambda: graph.set('sim/fault/rpc_link', True), react_s=2.0)


@pytest.mark.timeout(330)
def test_the_estop_stops_the_arm_and_only_consent_resumes_it(graph):
    def reacted(t):
        return lambda: next((t_ for t_, s in graph.status_since(t)
                             if s.estop and not s.servo_active), None)

    def still_held():
        released = time.monotonic()
        time.sleep(3.0)                    # released: nothing moves without consent
        assert not any(s.servo_active for _, s in graph.status_since(released)), \
            'the bridge servoed after the e-stop release without fr5/enable'
        graph.set('fr5/enable', True)
    run_fault(graph, 'e-stop pressed and released', lambda: graph.set('sim/fault/estop', True),
              reacted, lambda: graph.set('sim/fault/estop', False), react_s=1.0,
              after_clear=still_held)


@pytest.mark.timeout(240)
def test_a_killed_bridge_stops_the_arm_and_its_restart_holds_until_a_tare_in_the_air(graph):
    """The probe stays pressed where the bridge died. A restarted bridge finds its
    predecessor's zero on the controller's F/T: it does not tare (that would hide the contact
    force), it holds. The operator jogs the probe free (here: ServoCart increments away from
    the tissue over XML-RPC, as a pendant would), tares in the air, and consents."""
    g = graph
    g.wait_nominal(60.0, 'nominal before the bridge is killed')
    t0 = time.monotonic()
    g.down.add('fr5_bridge')
    t0 = g.kill('fr5_bridge')
    retreat = g.retreat(t0, 'wrench_stale')
    g.wait(lambda: retreat() is not None, 1.0, 'the retreat on the lost wrench')
    reaction = retreat() - t0
    time.sleep(1.0)
    g.down.discard('fr5_bridge')
    t_start = time.monotonic()
    g.start('fr5_bridge')
    g.wait(lambda: any((s.main_code, s.sub_code) == (RESTART_MAIN_CODE, ZERO_SUB_CODE)
                       for _, s in g.status_since(t_start)), 30.0,
           'the restarted bridge holding on the zero it did not take')
    time.sleep(3.0)
    assert not any(s.servo_active for _, s in g.status_since(t_start))
    assert 'did not take' in g.log('fr5_bridge')
    held_peak = g.peak(t0)
    with g.w.lock:
        in_contact = g.w.truth[-1][1]
    assert in_contact > 0.5, in_contact                  # still pressed: the hold mattered
    rpc = xmlrpc.client.ServerProxy(f'http://127.0.0.1:{g.rpc_port}')
    assert rpc.ServoMoveStart() == 0
    for _ in range(150):                                 # 15 mm along -z (tool): off the gel
        assert rpc.ServoCart(*servo_cart_params((0, 0, -0.1, 0, 0, 0), 0.008)) == 0
        time.sleep(0.008)
    rpc.ServoMoveEnd()
    g.wait(lambda: g.w.truth[-1][1] < 0.05, 10.0, 'the probe free of contact')
    g.call_trigger('fr5/tare')
    g.set('fr5/enable', True)
    recovery = g.wait_nominal(90.0, 'back to nominal after the tare and consent')
    RESULTS.append(f'{"SIGKILL fr5_bridge, restart":40s} reaction {1e3 * reaction:6.0f} ms, held '
                   f'until tare + consent, peak {held_peak:.2f} N while held, recovered '
                   f'{recovery:5.1f} s after consent')
    assert g.peak(t0) < PEAK_LIMIT_N


@pytest.mark.timeout(60)
def test_the_recording_went_through_every_fault_and_survives_its_own_sigkill(graph):
    g = graph
    time.sleep(1.0)
    t_kill = g.kill('bag_recorder')
    wall_kill_ns = time.time_ns() - int((time.monotonic() - t_kill) * 1e9)
    files = sorted(g.bag.glob('*.mcap'))
    assert files, list(g.root.iterdir())
    stamps, recorded = [], set()
    with BagReader(g.bag) as r:
        for m in r.messages(['/sim/truth']):
            stamps.append(m.log_time_ns)
            recorded.add(m.message().sim_time_ns)
        report = r.report
    assert stamps, report
    # What the recording lost: the truth messages this process received (100 Hz) that the bag
    # lacks, as spans of world time; their arrival at the recorder may lag on a busy machine
    # (normal priority beside the SCHED_FIFO hardware nodes), and a span the world itself did
    # not publish is no loss of the recording's.
    lo, hi = min(recorded), max(recorded)
    with g.w.lock:
        world_ns = list(g.w.world_ns)
    received = [t for t in world_ns if lo <= t <= hi]
    runs, start, last = [], None, None
    for t in received:
        if t not in recorded:
            start = t if start is None else start
            last = t
        elif start is not None:
            runs.append((last - start) * 1e-9 + 0.01)
            start = None
    missing = max(runs, default=0.0)
    assert missing <= 0.5, (missing, len(runs), len(received), len(recorded))
    late = max((b - a) * 1e-9 for a, b in zip(stamps, stamps[1:], strict=False))
    lost_s = (wall_kill_ns - stamps[-1]) * 1e-9
    assert lost_s <= 0.5 + 0.1, (lost_s, report)
    absent = len(set(received) - recorded)
    RESULTS.append(f'{"recording (SIGKILL of the recorder last)":40s} {len(stamps)} truth '
                   f'messages, {absent} of the {len(received)} received missing (longest '
                   f'{missing:.2f} s), arrival lagged up to {late:.2f} s; lost {lost_s:.2f} s '
                   'at the kill')


@pytest.mark.timeout(60)
def test_a_killed_simulator_is_a_lost_link_and_a_retreat(graph):
    """The hardware itself gone (world and controller): the bridge reports the lost link, the
    supervisor retreats on the stale wrench. Nothing to recover to."""
    g = graph
    g.wait_nominal(60.0, 'nominal before the simulator is killed')
    g.down.add(SIM)
    t0 = g.kill(SIM)
    both = g.both(g.retreat(t0, 'wrench_stale'), g.disconnected(t0))
    g.wait(lambda: both() is not None, 2.0, 'lost link and retreat')
    reaction = both() - t0
    RESULTS.append(f'{"SIGKILL phantom_sim (the hardware)":40s} reaction {1e3 * reaction:6.0f} '
                   'ms: link lost, retreat')
