"""The monitoring graph split over two DDS hosts (issue #14 item 3).

Two network namespaces on this machine joined by a veth pair, link-local addresses only
(169.254.77.1/16 and .2/16, a multicast route for discovery), DDS over UDP between them
(``ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET``; ``FASTDDS_BUILTIN_TRANSPORTS=UDPv4``, so no shared
memory: the two sides share /dev/shm and would otherwise bypass the link):

- **cart**: phantom_sim (world + FR5 emulator on its own loopback), fr5_bridge, force_admittance,
  safety_supervisor and monitor_console (the episode's judge, as the operator's screen on the
  cart);
- **gpu**: us_perception and dimc_controller.

An episode runs as the monitoring test's (pose2, Find, Hold through a short fill and withdrawal, 5
s after it). Once DIMC on the gpu side sweeps (Find) the link is taken down for 2 s: the
supervisor, on the cart, must retreat on the lost DIMC stream within 100 ms of its deadline
(``dimc_timeout_s``, from the last command received, which is at most one DIMC period before the
cut); with the link back the graph recovers by itself (OK again) and the episode runs to its end,
its summary written. Whether the view was found and held is printed, not judged: that is the
monitoring test's, and on a slow phase of this host Find takes minutes.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from experiments.live import free_port_overrides

pytestmark = pytest.mark.graph

ROOT = Path(__file__).resolve().parents[1]
RUNNER = ROOT / 'scripts' / 'run_nodes'
PID = os.getpid() % 10000
CART, GPU = f'rus_cart_{PID}', f'rus_gpu_{PID}'
VETH = {CART: f'rusc{PID}', GPU: f'rusg{PID}'}
ADDR = {CART: '169.254.77.1', GPU: '169.254.77.2'}
SIM = 'phantom_sim_monitoring'
ON_CART = [SIM, 'fr5_bridge', 'safety_supervisor', 'force_admittance', 'monitor_console']
ON_GPU = ['us_perception', 'dimc_controller']
DOWN_S = 2.0
CONSOLE = ['-p', 'monitor_console:settle_s:=3.0', '-p', 'monitor_console:fill_s:=10.0',
           '-p', 'monitor_console:plateau_s:=3.0', '-p', 'monitor_console:after_s:=5.0',
           '-p', 'monitor_console:find_timeout_s:=90.0']
DIMC_TIMEOUT_S = yaml.safe_load((ROOT / 'config' / 'safety_supervisor.yaml').read_text())[
    'safety_supervisor']['ros__parameters']['dimc_timeout_s']
DIMC_PERIOD_S = 1.0 / yaml.safe_load((ROOT / 'config' / 'dimc_controller.yaml').read_text())[
    'dimc_controller']['ros__parameters']['rate_hz']
_LOG_TIME = re.compile(r'\[(\d+\.\d+)\] \[safety_supervisor\]: (\w+)(?:: (\w+))?')


def ip(*args: str) -> None:
    subprocess.run(['ip', *args], check=True, capture_output=True, text=True)


@pytest.fixture
def two_hosts():
    try:
        ip('netns', 'add', CART)
    except (FileNotFoundError, subprocess.CalledProcessError) as exc:
        detail = getattr(exc, 'stderr', '') or exc
        pytest.skip(f'network namespaces unavailable here (needs iproute2 and CAP_SYS_ADMIN / '
                    f'CAP_NET_ADMIN, as root): {detail}')
    try:
        ip('netns', 'add', GPU)
        ip('link', 'add', VETH[CART], 'type', 'veth', 'peer', 'name', VETH[GPU])
        for ns in (CART, GPU):
            ip('link', 'set', VETH[ns], 'netns', ns)
            ip('-n', ns, 'addr', 'add', f'{ADDR[ns]}/16', 'dev', VETH[ns])
            ip('-n', ns, 'link', 'set', 'lo', 'up')
            ip('-n', ns, 'link', 'set', VETH[ns], 'up')
            ip('-n', ns, 'route', 'add', '224.0.0.0/4', 'dev', VETH[ns])
        yield
    finally:
        for ns in (CART, GPU):
            subprocess.run(['ip', 'netns', 'del', ns], capture_output=True)


def start(ns: str, nodes: list[str], args: list[str], log_dir: Path) -> subprocess.Popen:
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='SUBNET',
               FASTDDS_BUILTIN_TRANSPORTS='UDPv4')
    log_dir.mkdir(parents=True, exist_ok=True)
    return subprocess.Popen(
        ['ip', 'netns', 'exec', ns, 'env', *[f'{k}={v}' for k, v in env.items()
                                             if k.startswith(('ROS_', 'FASTDDS_', 'RMW_'))],
         sys.executable, str(RUNNER), *nodes, '--log-dir', str(log_dir), *args],
        stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
        stderr=open(log_dir / 'run_nodes.err', 'w'))


def supervisor_events(log: str) -> list[tuple[float, str, str]]:
    """(log time [s, epoch], level, reason) of each level change the supervisor logged."""
    return [(float(t), level, reason or '') for t, level, reason in _LOG_TIME.findall(log)
            if level in ('OK', 'WARN', 'RETREAT', 'FAULT')]


@pytest.mark.timeout(420)
def test_the_graph_over_two_hosts_completes_an_episode_and_retreats_when_the_link_drops(
        two_hosts, tmp_path):
    summary_path = tmp_path / 'summary.json'
    cart_args = ['-p', f'{SIM}:start_pose:=pose2', *free_port_overrides(SIM), *CONSOLE,
                 '-p', f'monitor_console:summary_path:={summary_path}',
                 '--until', 'monitor_console']
    cart = start(CART, ON_CART, cart_args, tmp_path / 'cart')
    gpu = start(GPU, ON_GPU, [], tmp_path / 'gpu')
    console_log = tmp_path / 'cart' / 'monitor_console.log'
    supervisor_log = tmp_path / 'cart' / 'safety_supervisor.log'
    try:
        end = time.monotonic() + 240.0
        # DIMC (gpu) sweeping on the cart's frames: the graph is working across the link.
        while 'FIND' not in (console_log.read_text() if console_log.exists() else ''):
            assert cart.poll() is None and gpu.poll() is None, \
                (tmp_path / 'cart' / 'run_nodes.err').read_text()[-2000:]
            assert time.monotonic() < end, 'DIMC never in Find over the two hosts: ' + \
                console_log.read_text()[-3000:]
            time.sleep(0.2)
        time.sleep(3.0)
        before = len(supervisor_events(supervisor_log.read_text()))
        ip('-n', CART, 'link', 'set', VETH[CART], 'down')
        t_down = time.time()
        time.sleep(DOWN_S)
        ip('-n', CART, 'link', 'set', VETH[CART], 'up')
        t_up = time.time()
        code = cart.wait(timeout=200)
    finally:
        for p in (cart, gpu):
            if p.poll() is None:
                p.terminate()
                try:
                    p.wait(timeout=20)
                except subprocess.TimeoutExpired:
                    p.kill()
    log = console_log.read_text()
    # The episode ran to its end over the two hosts (the console's verdict is printed: the
    # view's finding is the monitoring test's to judge, and slows with the host).
    assert code in (0, 1) and summary_path.exists(), log[-4000:]
    summary = json.loads(summary_path.read_text())
    events = supervisor_events(supervisor_log.read_text())[before:]
    retreat = next((e for e in events if e[1] == 'RETREAT' and e[2] == 'dimc_stale'), None)
    assert retreat is not None, events
    react_s = retreat[0] - t_down
    # The last DIMC command came at most one period before the cut; the deadline runs from it.
    assert DIMC_TIMEOUT_S - DIMC_PERIOD_S - 0.05 <= react_s <= DIMC_TIMEOUT_S + 0.1, \
        (react_s, events)
    ok_after = next((e for e in events if e[1] == 'OK' and e[0] > t_up - 0.5), None)
    assert ok_after is not None, events
    print(f'\ntwo hosts: retreat {react_s * 1e3:.0f} ms after the link went down (deadline '
          f'{DIMC_TIMEOUT_S * 1e3:.0f} ms from the last command), OK {ok_after[0] - t_up:.2f} s '
          f'after it came back; episode {"passed" if summary["passed"] else "not passed"} '
          f'({summary.get("verdict", "")}); first view {summary["time_to_first_view_s"]} s')
