"""The layout's rules, read from the source: imports run one way (product code never imports the
simulator), no package imports a peer or a package above it, the package graph has no cycle, and
every package.xml declares exactly what its code imports.

Layers, lowest first (a package may import only packages of a lower layer):

0. ``rus_interfaces``  1. ``rus_common``
2. product nodes: safety_supervisor, force_admittance, fr5_bridge, rus_bag, us_perception,
   sonologger_driver
   rus_cli (the graph's command line where ``ros2`` is absent)
3. ``dataset_tools`` (offline tools over product data), ``operator_console`` (the operator's view)
4. ``fr5_emulator`` (the SITL controller; imports no project package)  5. ``sim_phantom``
6. ``sim_datasets`` (offline generators)  7. ``experiments`` (drivers of the live stack)

Tests may import anything their package.xml declares as a test dependency, as long as the
declared graph stays acyclic (colcon orders by test dependencies too).
"""

from __future__ import annotations

import ast
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

LAYER = {
    'rus_interfaces': 0, 'rus_common': 1,
    'safety_supervisor': 2, 'force_admittance': 2, 'fr5_bridge': 2, 'rus_bag': 2,
    'us_perception': 2, 'sonologger_driver': 2, 'dimc_controller': 2,
    'rus_cli': 2, 'ft_driver': 2,
    'dataset_tools': 3, 'operator_console': 3,
    'fr5_emulator': 4, 'sim_phantom': 5, 'sim_datasets': 6, 'experiments': 7,
}
SIMULATOR = {'fr5_emulator', 'sim_phantom', 'sim_datasets', 'experiments'}

# Third-party modules: (rosdep key in package.xml, distribution in requirements.in).
THIRD_PARTY = {
    'numpy': ('python3-numpy', 'numpy'),
    'yaml': ('python3-yaml', 'PyYAML'),
    'scipy': ('python3-scipy', 'scipy'),
    'cv2': ('python3-opencv', 'opencv-python-headless'),
    'matplotlib': ('python3-matplotlib', 'matplotlib'),
    'serial': ('python3-serial', 'pyserial'),
    'pytest': ('python3-pytest', 'pytest'),
    'hypothesis': ('python3-hypothesis', 'hypothesis'),
    'zstandard': ('python3-zstandard', 'zstandard'),
    'lz4': ('python3-lz4', 'lz4'),
    'tqdm': ('python3-tqdm', 'tqdm'),
    'torch': ('python3-torch', 'torch'),
    'pinocchio': ('pinocchio', 'pin'),
    # No rosdep key of their own yet: rosdep's pip convention (installed from requirements.in).
    'mujoco': ('python3-mujoco-pip', 'mujoco'),
    'onnxruntime': ('python3-onnxruntime-pip', 'onnxruntime'),
    'onnx': ('python3-onnx-pip', 'onnx'),
    'imufusion': ('python3-imufusion-pip', 'imufusion'),
    'mcap': ('python3-mcap-pip', 'mcap'),
    'mcap_ros2': ('python3-mcap-ros2-support-pip', 'mcap-ros2-support'),
    'rosbags': ('python3-rosbags-pip', 'rosbags'),
    'dask': ('python3-dask-pip', 'dask'),
    'distributed': ('python3-distributed-pip', 'distributed'),
    'rerun': ('python3-rerun-sdk-pip', 'rerun-sdk'),
    'rerun_cli': ('python3-rerun-sdk-pip', 'rerun-sdk'),
    'foxglove': ('python3-foxglove-sdk-pip', 'foxglove-sdk'),
    'websockets': ('python3-websockets', 'websockets'),
}
# ROS packages are declared by their own name.
ROS = {'rclpy', 'rcl_interfaces', 'std_srvs', 'ament_index_python', 'builtin_interfaces',
       'rosidl_runtime_py'}


def python_packages() -> list[str]:
    return sorted(p.parent.name for p in ROOT.glob('*/package.xml')
                  if (p.parent / 'setup.py').exists())


def imports_of(files: list[Path]) -> dict[str, list[str]]:
    """Top-level module -> 'file:line' of every absolute import (lazy ones included)."""
    found: dict[str, list[str]] = {}
    for f in files:
        for node in ast.walk(ast.parse(f.read_text(), str(f))):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            else:
                continue
            for name in names:
                top = name.split('.')[0]
                if top not in sys.stdlib_module_names:
                    found.setdefault(top, []).append(f'{f.relative_to(ROOT)}:{node.lineno}')
    return found


def sources(package: str) -> tuple[list[Path], list[Path]]:
    """(runtime modules, test modules) of a package."""
    runtime = sorted((ROOT / package / package).rglob('*.py'))
    tests = sorted((ROOT / package / 'test').rglob('*.py'))
    return runtime, tests


def declared(package: str) -> tuple[set[str], set[str]]:
    """(run-time keys: depend + exec_depend, test-only keys) of a package.xml."""
    xml = ET.parse(ROOT / package / 'package.xml').getroot()
    run = {e.text.strip() for tag in ('depend', 'exec_depend') for e in xml.iter(tag)}
    test = {e.text.strip() for e in xml.iter('test_depend')}
    return run, test


def key_of(module: str) -> str | None:
    """The package.xml key for an imported module; None for the package itself."""
    if module in LAYER or module in ROS or module.endswith('_msgs'):
        return module
    if module in THIRD_PARTY:
        return THIRD_PARTY[module][0]
    raise AssertionError(f"module '{module}' has no package.xml key in this test's tables")


def test_every_package_has_a_layer() -> None:
    packages = {p.parent.name for p in ROOT.glob('*/package.xml')}
    assert packages == set(LAYER), 'give a new package its layer in LAYER'


@pytest.mark.parametrize('package', python_packages())
def test_runtime_imports_only_lower_layers(package: str) -> None:
    runtime, _ = sources(package)
    bad = [f'{where}: imports {module} (layer {LAYER[module]} >= {LAYER[package]})'
           for module, places in imports_of(runtime).items()
           if module in LAYER and module != package and LAYER[module] >= LAYER[package]
           for where in places]
    assert not bad, '\n'.join(bad)


@pytest.mark.parametrize('package', sorted(set(python_packages()) - SIMULATOR))
def test_product_code_never_imports_the_simulator(package: str) -> None:
    runtime, _ = sources(package)
    bad = [f'{where}: {module}' for module, places in imports_of(runtime).items()
           if module in SIMULATOR for where in places]
    assert not bad, '\n'.join(bad)


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """A cycle of ``graph`` (node -> successors) as a path, or None."""
    state: dict[str, int] = {}

    def visit(node: str, path: list[str]) -> list[str] | None:
        state[node] = 1
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return [*path, node, nxt]
            if nxt not in state and (found := visit(nxt, [*path, node])):
                return found
        state[node] = 2
        return None

    for p in sorted(graph):
        if p not in state and (found := visit(p, [])):
            return found
    return None


def test_the_import_graph_has_no_cycle() -> None:
    graph = {p: {m for m in imports_of(sources(p)[0]) if m in LAYER and m != p}
             for p in python_packages()}
    cycle = find_cycle(graph)
    assert cycle is None, 'import cycle: ' + ' -> '.join(cycle or [])


def test_the_declared_graph_has_no_cycle_test_dependencies_included() -> None:
    """colcon orders packages by every declared dependency, test_depend included: a product
    package whose tests need a package built on it (dataset_tools' tests on sim_datasets'
    corpora) cannot be built. Such tests live in the higher package."""
    graph = {}
    for p in LAYER:
        xml = ET.parse(ROOT / p / 'package.xml').getroot()
        graph[p] = {e.text.strip() for e in xml.iter() if e.tag.endswith('depend') and e.text
                    and e.text.strip() in LAYER}
    cycle = find_cycle(graph)
    assert cycle is None, 'dependency cycle: ' + ' -> '.join(cycle or [])


@pytest.mark.parametrize('package', python_packages())
def test_package_xml_declares_what_the_code_imports(package: str) -> None:
    runtime, tests = sources(package)
    run_keys, test_keys = declared(package)
    need_run = {key_of(m): places for m, places in imports_of(runtime).items() if m != package}
    need_test = {key_of(m): places for m, places in imports_of(tests).items() if m != package}
    missing = [f'{key} (exec_depend; {places[0]})' for key, places in sorted(need_run.items())
               if key not in run_keys]
    missing += [f'{key} (test_depend; {places[0]})' for key, places in sorted(need_test.items())
                if key not in run_keys | test_keys]
    unused = sorted((run_keys - set(need_run)) | (test_keys - set(need_test) - set(need_run)))
    assert not missing, f'{package}/package.xml lacks: ' + ', '.join(missing)
    assert not unused, f'{package}/package.xml declares what no code imports: {unused}'


def test_every_third_party_module_is_pinned() -> None:
    wanted = {line.split('==')[0].split('[')[0].strip().lower()
              for line in (ROOT / 'requirements.in').read_text().splitlines()
              if line.strip() and not line.startswith('#')}
    used = {m for p in python_packages() for m in imports_of([*sources(p)[0], *sources(p)[1]])}
    missing = sorted(THIRD_PARTY[m][1] for m in used & set(THIRD_PARTY)
                     if THIRD_PARTY[m][1].lower() not in wanted)
    assert not missing, f'requirements.in lacks {missing}'
