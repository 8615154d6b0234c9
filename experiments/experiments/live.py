"""The live force stack for experiments: real processes over DDS, the bridge over TCP.

:class:`LiveBench` starts ``scripts/run_nodes --stack sim_force`` (phantom_sim with the FR5
emulator, fr5_bridge, force_admittance, safety_supervisor), and runs one rclpy node in this process
that records ``ft/wrench``, ``fr5/tcp_pose``, ``safety/state`` and ``fr5/status`` and commands what
an experimenter would: the admittance set point and loop switch (parameter service) and the
syringe (``sim/syringe_cmd``). It never commands the robot: only the supervisor's
``safety/cmd_twist`` moves the arm, as in every other run.
"""

from __future__ import annotations

import math
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import rclpy
from geometry_msgs.msg import PoseStamped, WrenchStamped
from rcl_interfaces.srv import SetParameters
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from experiments.bench import Bench, BenchError, Recording
from rus_common import qos
from rus_common.params import parameter_messages
from rus_interfaces.msg import RobotStatus, SafetyState, SyringeCommand

ROOT = Path(__file__).resolve().parents[2]
RUNNER = ROOT / 'scripts' / 'run_nodes'


def _die_with_parent() -> None:
    """In the child, before exec: SIGTERM when the experiment process dies (Linux), so a
    killed experiment never leaves a stack running (run_nodes then stops its nodes)."""
    if sys.platform.startswith('linux'):
        import ctypes
        PR_SET_PDEATHSIG = 1
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)


class _Driver(Node):

    def __init__(self, context: Context) -> None:
        super().__init__('force_bench_driver', context=context)
        self.rec = Recording()
        self.lock = threading.Lock()
        self.status: RobotStatus | None = None
        self.safety: SafetyState | None = None
        self.create_subscription(WrenchStamped, 'ft/wrench', self._on_wrench, qos.sensor())
        self.create_subscription(PoseStamped, 'fr5/tcp_pose', self._on_pose, qos.sensor())
        self.create_subscription(SafetyState, 'safety/state', self._on_safety,
                                 qos.latched_state())
        self.create_subscription(RobotStatus, 'fr5/status', self._on_status, qos.state_stream())
        self.syringe_pub = self.create_publisher(SyringeCommand, 'sim/syringe_cmd',
                                                 qos.state_stream())
        self.param_client = self.create_client(SetParameters, 'force_admittance/set_parameters')

    @staticmethod
    def _ns(stamp) -> int:
        return stamp.sec * 1_000_000_000 + stamp.nanosec

    def _on_wrench(self, msg: WrenchStamped) -> None:
        f = msg.wrench.force
        with self.lock:
            self.rec.force_t.append(self._ns(msg.header.stamp))
            self.rec.force_n.append(math.sqrt(f.x * f.x + f.y * f.y + f.z * f.z))

    def _on_pose(self, msg: PoseStamped) -> None:
        with self.lock:
            self.rec.tcp_t.append(self._ns(msg.header.stamp))
            self.rec.tcp_z.append(msg.pose.position.z)

    def _on_safety(self, msg: SafetyState) -> None:
        self.safety = msg
        with self.lock:
            self.rec.safety.append((self._ns(msg.header.stamp), msg.level, msg.reason))

    def _on_status(self, msg: RobotStatus) -> None:
        self.status = msg



def free_tcp_ports(n: int) -> list[int]:
    """``n`` distinct loopback TCP ports that are free now (so parallel runs never collide)."""
    socks = []
    try:
        for _ in range(n):
            s = socket.socket()
            s.bind(('127.0.0.1', 0))
            socks.append(s)
        return [s.getsockname()[1] for s in socks]
    finally:
        for s in socks:
            s.close()


def free_port_overrides(sim: str = 'phantom_sim', bridge: str | None = 'fr5_bridge'
                        ) -> list[str]:
    """``scripts/run_nodes`` arguments that give the simulator's emulator (the stack's node
    ``sim``) and the bridge (the stack's node ``bridge``; None: the stack has none) the same free
    TCP ports, so a run never collides with a demo or another run on the machine."""
    rpc, state, cmd = free_tcp_ports(3)
    out = ['-p', f'{sim}:rpc_port:={rpc}', '-p', f'{sim}:state_port:={state}',
           '-p', f'{sim}:cmd_port:={cmd}']
    if bridge:
        out += ['-p', f'{bridge}:rpc_port:={rpc}', '-p', f'{bridge}:state_port:={state}']
    return out


STACKS = {'sim_force': ('phantom_sim', 'fr5_bridge'),
          'sim_force_sensor': ('phantom_sim_sensor', 'fr5_bridge_sensor')}
"""The force-bench stacks a LiveBench can start: (simulator node, bridge node)."""


class LiveBench(Bench):
    """One session: a force-bench stack (``sim_force``, or ``sim_force_sensor`` with the wrench
    from ft_driver at 1 kHz; its sensor link in ``log_dir``) with a world seed, on free ports,
    and the recording driver."""

    def __init__(self, seed: int, log_dir: Path, *, state_period_ms: int = 8,
                 stack: str = 'sim_force', sensor_rate_hz: float = 1000.0) -> None:
        if stack not in STACKS:
            raise ValueError(f'LiveBench stack: one of {sorted(STACKS)}, got {stack!r}')
        sim, bridge = STACKS[stack]
        self.seed = seed
        self.log_dir = Path(log_dir)
        self.args = ['--stack', stack, '-p', f'{sim}:seed:={seed}',
                     '-p', f'{bridge}:state_period_ms:={state_period_ms}',
                     '--log-dir', str(self.log_dir), *free_port_overrides(sim, bridge)]
        if stack == 'sim_force_sensor':
            self.sensor_link = self.log_dir / 'px6d' / 'ttyPX6D0'
            self.args += ['-p', f'{sim}:ft_sensor_link:={self.sensor_link}',
                          '-p', f'ft_driver_sim:device:={self.sensor_link}',
                          '-p', f'{sim}:ft_sensor_rate_hz:={sensor_rate_hz:.1f}',
                          '-p', f'ft_driver_sim:rate_hz:={sensor_rate_hz:.1f}']
        self.proc: subprocess.Popen | None = None
        self.context: Context | None = None
        self.driver: _Driver | None = None
        self._executor: SingleThreadedExecutor | None = None
        self._spin: threading.Thread | None = None

    # --- lifecycle -------------------------------------------------------------------------------
    def __enter__(self) -> LiveBench:
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.proc = subprocess.Popen([sys.executable, str(RUNNER), *self.args],
                                     stdin=subprocess.DEVNULL,
                                     stdout=open(self.log_dir / 'run_nodes.out', 'w'),
                                     stderr=subprocess.STDOUT, env=dict(os.environ),
                                     preexec_fn=_die_with_parent)
        self.context = Context()
        rclpy.init(context=self.context)
        self.driver = _Driver(self.context)
        self._executor = SingleThreadedExecutor(context=self.context)
        self._executor.add_node(self.driver)
        self._spin = threading.Thread(target=self._executor.spin, daemon=True)
        self._spin.start()
        return self

    def __exit__(self, *exc) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        if self._executor is not None:
            self._executor.shutdown(timeout_sec=1.0)
        if self.driver is not None:
            self.driver.destroy_node()
        if self.context is not None:
            rclpy.try_shutdown(context=self.context)

    def _check_alive(self) -> None:
        if self.proc is not None and self.proc.poll() is not None:
            raise BenchError(f'the stack stopped (exit {self.proc.returncode}); logs in '
                             f'{self.log_dir}')

    def sleep(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self._check_alive()
            time.sleep(min(0.05, max(0.0, end - time.monotonic())))

    def now_ns(self) -> int:
        return self.driver.get_clock().now().nanoseconds

    # --- experimenter's actions ------------------------------------------------------------------
    def wait_ready(self, timeout_s: float = 60.0) -> None:
        """Until the bridge servos, wrenches flow and the supervisor is not faulted."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            self._check_alive()
            d = self.driver
            s, st = d.status, d.safety
            if (st is not None and s is not None and s.servo_active
                    and st.level in (SafetyState.OK, SafetyState.WARN) and d.rec.force_t):
                return
            time.sleep(0.1)
        raise BenchError(f'stack not ready after {timeout_s:g} s (status {self.driver.status}, '
                         f'safety {self.driver.safety}); logs in {self.log_dir}')

    def set_admittance(self, *, force_target_n: float | None = None,
                       enabled: bool | None = None, timeout_s: float = 30.0,
                       attempt_s: float = 5.0) -> None:
        """Set force_admittance's run-time parameters through its set_parameters service.

        The call is idempotent, so an attempt that gets no answer within ``attempt_s`` is sent
        again: a Fast DDS service can match the request writer before the reply reader, and the
        first reply is then lost (ros2/rclpy#1191) - seen on a loaded 2-core machine right
        after the stack started."""
        params = parameter_messages({
            'force_target_n': None if force_target_n is None else float(force_target_n),
            'enabled': None if enabled is None else bool(enabled)})
        client = self.driver.param_client
        end = time.monotonic() + timeout_s
        if not client.wait_for_service(timeout_sec=timeout_s):
            raise BenchError('force_admittance/set_parameters not available')
        attempts = 0
        while True:
            attempts += 1
            future = client.call_async(SetParameters.Request(parameters=params))
            give_up = min(end, time.monotonic() + attempt_s)
            while not future.done() and time.monotonic() < give_up:
                self._check_alive()
                time.sleep(0.01)
            if future.done():
                break
            client.remove_pending_request(future)
            if time.monotonic() >= end:
                raise BenchError(f'set_parameters got no answer in {timeout_s:g} s '
                                 f'({attempts} attempts)')
        for r in future.result().results:
            if not r.successful:
                raise BenchError(f'force_admittance refused the parameters: {r.reason}')

    def syringe(self, volume_ml: float, duration_s: float) -> int:
        """Start a syringe event now; returns its start time (node clock, ns)."""
        msg = SyringeCommand(volume_ml=float(volume_ml), duration_s=float(duration_s))
        t = self.now_ns()
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t, 1_000_000_000)
        self.driver.syringe_pub.publish(msg)
        return t

    def recent_force(self, window_s: float) -> tuple[np.ndarray, np.ndarray]:
        with self.driver.lock:
            t = np.array(self.driver.rec.force_t[-5000:], dtype=np.int64)
            f = np.array(self.driver.rec.force_n[-5000:])
        sel = t >= (t[-1] - int(window_s * 1e9) if t.size else 0)
        return t[sel], f[sel]

    def arrays(self, since_ns: int = 0) -> dict[str, np.ndarray]:
        with self.driver.lock:
            return self.driver.rec.arrays(since_ns)

    def safety_log(self) -> list[tuple[int, int, str]]:
        with self.driver.lock:
            return list(self.driver.rec.safety)
