"""Graph-test fixtures: the project's node runner as a subprocess, its pids and logs."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
RUNNER = ROOT / 'scripts' / 'run_nodes'


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # A zombie (exited, not yet reaped by its parent) counts as gone.
    try:
        return Path(f'/proc/{pid}/stat').read_text().split(')')[-1].split()[0] != 'Z'
    except OSError:
        return False


class Stack:
    """``scripts/run_nodes`` started with some arguments; ``pids`` maps node name -> pid."""

    def __init__(self, args: list[str], log_dir: Path, env: dict[str, str] | None = None) -> None:
        self.log_dir = log_dir
        self.pids: dict[str, int] = {}
        self.stderr: list[str] = []
        self.proc = subprocess.Popen([sys.executable, str(RUNNER), *args, '--log-dir',
                                      str(log_dir)], stderr=subprocess.PIPE, text=True,
                                     stdin=subprocess.DEVNULL,
                                     env=None if env is None else {**os.environ, **env})
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        for line in self.proc.stderr:
            self.stderr.append(line)
            m = re.search(r'started (\w+) \(pid (\d+)\)', line)
            if m:
                self.pids[m.group(1)] = int(m.group(2))

    def log(self, node: str) -> str:
        path = self.log_dir / f'{node}.log'
        return path.read_text() if path.exists() else ''

    def wait_log(self, node: str, text: str, timeout_s: float = 20.0) -> bool:
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if text in self.log(node):
                return True
            if self.proc.poll() is not None:
                return False
            time.sleep(0.05)
        return False

    def alive(self, node: str) -> bool:
        return _alive(self.pids[node])

    def wait_gone(self, nodes: list[str], timeout_s: float = 10.0) -> bool:
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if not any(self.alive(n) for n in nodes):
                return True
            time.sleep(0.05)
        return False

    def stop(self) -> int:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
        try:
            return self.proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            for pid in self.pids.values():
                try:
                    os.kill(pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
            raise


@pytest.fixture
def start_stack(tmp_path):
    stacks: list[Stack] = []

    def start(*args: str) -> Stack:
        stacks.append(Stack(list(args), tmp_path / f'run{len(stacks)}'))
        return stacks[-1]

    yield start
    for s in stacks:
        s.stop()


CONSOLE_MODE_NAMES = {0: 'IDLE', 1: 'FIND', 2: 'HOLD', 3: 'HOME', 4: 'RETURN'}


def _stamp(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


@pytest.fixture(scope='session')
def console_episode(tmp_path_factory) -> dict:
    """The bag of a lockstep episode with its frames (pose 2, DIMC, Find -> Hold, 20 s from
    contact), and what the operator console must show of it: image count, dx by stamp, the DIMC
    mode changes, the features by stamp."""
    from experiments import blind_test as bt
    from rus_bag import BagReader
    from sim_phantom import blind_poses as bp
    d = tmp_path_factory.mktemp('console_episode')
    cwd = os.getcwd()
    os.chdir(d)                                    # MuJoCo writes MUJOCO_LOG.TXT here
    try:
        spec = bt.EpisodeSpec(0, bp.to_dict(bp.get('pose2')), 'dimc', 20.0,
                              str(d / 'episode'), frames=False, images=True)
        result = bt.run_episode(spec)
    finally:
        os.chdir(cwd)
    truth = {'bag': Path(result.bag), 'images': 0, 'dx': {}, 'modes': [], 'features': {}}
    with BagReader(result.bag) as r:
        for m in r.messages(['/us/image_raw', '/us/features', '/dimc/state']):
            msg = m.message()
            if m.topic == '/us/image_raw':
                truth['images'] += 1
            elif m.topic == '/us/features':
                truth['dx'][_stamp(msg)] = msg.dx
                truth['features'][_stamp(msg)] = (msg.area, msg.dx,
                                                  msg.largest_component_fraction)
            elif not truth['modes'] or truth['modes'][-1] != CONSOLE_MODE_NAMES[msg.mode]:
                truth['modes'].append(CONSOLE_MODE_NAMES[msg.mode])
    assert truth['images'] > 100 and 'HOLD' in truth['modes'], truth['modes']
    return truth


@pytest.fixture(scope='session')
def stack_type() -> type[Stack]:
    """:class:`Stack` itself, for a fixture that starts runners of its own (test_faults)."""
    return Stack
