"""The packages also build the standard way: colcon, as on a real Jazzy install, into the ROS
install layout (executables in lib/<package>/ for ``ros2 run``, ament index markers)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = sorted(p.parent.name for p in ROOT.glob('*/package.xml'))


@pytest.fixture(scope='module')
def colcon_install(tmp_path_factory) -> Path:
    colcon = Path(sys.executable).parent / 'colcon'
    if not colcon.exists():
        pytest.fail('colcon is missing from the venv: run scripts/setup')
    ws = tmp_path_factory.mktemp('colcon_ws')
    for name in PACKAGES:
        shutil.copytree(ROOT / name, ws / 'src' / name,
                        ignore=shutil.ignore_patterns('__pycache__', '*.egg-info', '.hypothesis'))
    prefix = sys.prefix
    env = dict(os.environ, AMENT_PREFIX_PATH=prefix, CMAKE_PREFIX_PATH=prefix,
               PATH=f'{Path(sys.executable).parent}{os.pathsep}{os.environ["PATH"]}')
    # The wheel workaround is the only addition to a plain colcon build.
    run = subprocess.run(
        [str(colcon), 'build', '--event-handlers', 'console_direct-', '--cmake-args',
         '-DRUS_PYPI_WHEELS=ON', f'-DPython3_EXECUTABLE={sys.executable}', '-DBUILD_TESTING=OFF'],
        cwd=ws, env=env, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    return ws / 'install'


def test_every_package_builds_with_colcon(colcon_install: Path) -> None:
    for name in PACKAGES:
        share = colcon_install / name / 'share'
        assert (share / 'ament_index' / 'resource_index' / 'packages' / name).exists(), name
        assert (share / name / 'package.xml').exists(), name
    built = list((colcon_install / 'rus_interfaces').rglob('_safety_state.py'))
    assert built, 'rus_interfaces Python bindings'


def test_every_runner_executable_is_where_ros2_run_looks(colcon_install: Path) -> None:
    nodes = yaml.safe_load((ROOT / 'config' / 'stacks.yaml').read_text())['nodes']
    for spec in nodes.values():
        exe = colcon_install / spec['package'] / 'lib' / spec['package'] / spec['executable']
        assert exe.exists() and os.access(exe, os.X_OK), exe


def test_colcon_installed_node_runs_from_the_install(colcon_install: Path) -> None:
    exe = colcon_install / 'safety_supervisor' / 'lib' / 'safety_supervisor' / 'safety_supervisor'
    script = (f'source {colcon_install}/setup.bash && '
              'python -c "import safety_supervisor; print(safety_supervisor.__file__)" && '
              f'{exe} --ros-args -p retreat_force_n:=9.0')
    env = dict(os.environ, AMENT_PREFIX_PATH=sys.prefix,
               PATH=f'{Path(sys.executable).parent}{os.pathsep}{os.environ["PATH"]}')
    run = subprocess.run(['bash', '-c', script], env=env, capture_output=True, text=True,
                         timeout=60)
    assert run.stdout.splitlines()[0].startswith(str(colcon_install)), run.stdout
    assert run.returncode == 2, run.stdout + run.stderr
    assert "parameter 'retreat_force_n'" in run.stdout + run.stderr
