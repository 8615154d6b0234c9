"""rus_cli's tests: ``rus2`` as the user runs it, a subprocess in this run's DDS domain.

The root conftest.py gives each pytest run its own ``ROS_DOMAIN_ID`` and keeps discovery on
localhost; every ``rus2`` and node started here inherits both through the environment.
"""

from __future__ import annotations

import importlib
import os
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pytest

PKG_DIR = Path(__file__).resolve().parents[1]     # holds the rus_cli Python package


def _importable() -> bool:
    try:
        importlib.import_module('rus_cli.cli')
        return True
    except ImportError:
        return False


# A venv set up before this package existed has no editable install of it: the tests then
# import it from the tree (the folder `rus_cli/` alone would be read as a namespace package).
if not _importable():
    sys.modules.pop('rus_cli', None)
    sys.path.insert(0, str(PKG_DIR))
    importlib.invalidate_caches()


def rus2_command() -> list[str]:
    """The ``rus2`` console script of this venv, else ``python -m rus_cli``."""
    exe = Path(sys.executable).parent / 'rus2'
    return [str(exe)] if exe.exists() else [sys.executable, '-m', 'rus_cli']


def rus2_env(**extra: str) -> dict[str, str]:
    """This process's environment (the run's ROS domain), rus_cli importable, and ``extra``."""
    env = dict(os.environ)
    env['PYTHONPATH'] = os.pathsep.join(p for p in (str(PKG_DIR), env.get('PYTHONPATH')) if p)
    env.setdefault('RCUTILS_COLORIZED_OUTPUT', '0')
    env.update(extra)
    return env


def run_rus2(*args: str, timeout_s: float = 30.0, **env: str) -> subprocess.CompletedProcess:
    """Run ``rus2 --no-defer ARGS`` (rus2's own commands, even where a ros2 is installed)."""
    return subprocess.run([*rus2_command(), '--no-defer', *args], env=rus2_env(**env),
                          capture_output=True, text=True, timeout=timeout_s,
                          stdin=subprocess.DEVNULL)


def run_many(commands: dict[str, list[str]], parallel: int = 4,
             timeout_s: float = 60.0) -> dict[str, subprocess.CompletedProcess]:
    """Run several ``rus2 --no-defer ARGS`` at once, at most ``parallel`` at a time.

    Most of a rus2's time is waiting for discovery, so independent queries overlap well.
    """
    pending = list(commands.items())
    running: dict[str, tuple[list[str], subprocess.Popen]] = {}
    done: dict[str, subprocess.CompletedProcess] = {}
    end = time.monotonic() + timeout_s
    while pending or running:
        while pending and len(running) < parallel:
            key, args = pending.pop(0)
            running[key] = (args, subprocess.Popen(
                [*rus2_command(), '--no-defer', *args], env=rus2_env(),
                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                stdin=subprocess.DEVNULL))
        key = next(iter(running))
        args, proc = running.pop(key)
        try:
            out, err = proc.communicate(timeout=max(0.1, end - time.monotonic()))
        except subprocess.TimeoutExpired:
            for _, p in running.values():
                p.kill()
            proc.kill()
            raise
        done[key] = subprocess.CompletedProcess(args, proc.returncode, out, err)
    return done


@pytest.fixture(scope='session')
def rus2() -> Callable[..., subprocess.CompletedProcess]:
    """``rus2(*args, timeout_s=30, **env)``: :func:`run_rus2`."""
    return run_rus2


@pytest.fixture(scope='session')
def rus2_many() -> Callable[..., dict[str, subprocess.CompletedProcess]]:
    """``rus2_many({key: args}, parallel=4)``: :func:`run_many`."""
    return run_many


@pytest.fixture(scope='session')
def rus2_cmd() -> tuple[list[str], Callable[..., dict[str, str]]]:
    """``(command, env(**extra))`` to start ``rus2`` by hand (the deferral tests)."""
    return rus2_command(), rus2_env
