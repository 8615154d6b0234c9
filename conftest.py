"""Test-wide set-up: each pytest run gets its own DDS domain on localhost only, so concurrent
runs on one machine never see each other's nodes. Shared fixtures for rclpy tests."""

from __future__ import annotations

import importlib.machinery
import importlib.util
import os
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

# Before anything imports rclpy: the domain is read at context initialisation. Under
# pytest-xdist (scripts/test runs the core and node tests in two worker processes) each worker
# inherits the controller's domain and moves to one of its own, the next ones along.
os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))
if os.environ.get('PYTEST_XDIST_WORKER', '').startswith('gw'):
    _worker = int(os.environ['PYTEST_XDIST_WORKER'][2:])
    os.environ['ROS_DOMAIN_ID'] = str(1 + (int(os.environ['ROS_DOMAIN_ID']) + _worker) % 100)
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('RCUTILS_COLORIZED_OUTPUT', '0')


@pytest.fixture
def rclpy_context() -> Iterator[None]:
    """rclpy initialised for one test, shut down after it."""
    import rclpy

    rclpy.init()
    try:
        yield
    finally:
        rclpy.try_shutdown()


def spin_until(executor, condition: Callable[[], bool], timeout_s: float,
               step_s: float = 0.01) -> bool:
    """Spin ``executor`` until ``condition()`` holds or ``timeout_s`` passes; return it."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if condition():
            return True
        executor.spin_once(timeout_sec=step_s)
    return condition()


@pytest.fixture
def spin() -> Callable[..., bool]:
    return spin_until


@pytest.fixture
def in_process(rclpy_context):
    """``start(node_factory)`` -> (node, probe, executor): the node under test, a probe node to
    publish and subscribe from, and one executor spinning both; all destroyed after the test."""
    from rclpy.executors import SingleThreadedExecutor

    made = []

    def start(factory):
        import rclpy

        node = factory()
        probe = rclpy.create_node(f'probe_{node.get_name()}_test')
        ex = SingleThreadedExecutor()
        ex.add_node(node)
        ex.add_node(probe)
        made.append((node, probe, ex))
        return node, probe, ex

    yield start
    for node, probe, ex in made:
        ex.shutdown()
        probe.destroy_node()
        node.destroy_node()


# A skip must say which hardware is missing: anything else that does not run on a fresh clone is
# a benchmark, not a test. A skip whose reason names no hardware fails the run.
HARDWARE_WORDS = ('hardware', 'device', '/dev/', 'GPU', 'serial port', 'real arm', 'FR5 arm')
_bad_skips: list[str] = []


def pytest_runtest_logreport(report) -> None:
    if report.skipped and not hasattr(report, 'wasxfail'):
        reason = str(report.longrepr[-1]) if isinstance(report.longrepr, tuple) else \
            str(report.longrepr)
        if not any(w.lower() in reason.lower() for w in HARDWARE_WORDS):
            _bad_skips.append(f'{report.nodeid}: {reason}')


def pytest_sessionfinish(session, exitstatus) -> None:
    if _bad_skips and exitstatus == 0:
        session.exitstatus = 1


def pytest_terminal_summary(terminalreporter) -> None:
    if _bad_skips:
        terminalreporter.section('skips that name no missing hardware (each fails the run)')
        for line in _bad_skips:
            terminalreporter.write_line(line)


@pytest.fixture(scope='module')
def run_nodes_script() -> Iterator[Any]:
    """scripts/run_nodes loaded as a module (its registry, command lines, DDS environment), for
    tests that check what it would start without starting anything."""
    mp = pytest.MonkeyPatch()
    # VIRTUAL_ENV set: the script's re-exec under the project's venv is skipped.
    mp.setenv('VIRTUAL_ENV', str(Path(__file__).resolve().parent / '.venv'))
    try:
        path = Path(__file__).resolve().parent / 'scripts' / 'run_nodes'
        loader = importlib.machinery.SourceFileLoader('run_nodes_under_test', str(path))
        spec = importlib.util.spec_from_loader(loader.name, loader)
        module = importlib.util.module_from_spec(spec)
        loader.exec_module(module)
        yield module
    finally:
        mp.undo()
