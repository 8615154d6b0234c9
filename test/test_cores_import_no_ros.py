"""Cores import no ROS: every module of every Python package, except the ROS edge named below,
imports with rclpy, rcl_interfaces, rosidl, the message and service packages and rus_interfaces
blocked. The edge is the nodes (``node.py``, ``*_node.py``) and the few modules whose job is ROS
itself; each edge module must really need ROS, so the list cannot go stale."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

EDGE = {
    'rus_common.params': 'declares schemas on a node (rcl_interfaces descriptors)',
    'rus_common.qos': 'rclpy QoS profiles by data class',
    'rus_common.clock': 'the clock a node judges time by (rclpy Clock)',
    'rus_common.node_main': "the nodes' main()",
    'rus_common.images': 'builds sensor_msgs/Image',
    'rus_common.messages': 'builds geometry_msgs stamped messages',
    'rus_bag.writer': 'serializes rclpy messages and records their QoS',
    'rus_bag.qos_meta': 'rclpy QoS profiles to and from rosbag2 metadata',
    'safety_supervisor.ramp_demo': 'a demo publisher node',
    'experiments.live': 'drives the live graph over DDS',
    'experiments.live_agreement': 'starts the live graph (via experiments.live)',
    'experiments.soak': 'starts the live monitoring graph and watches it over DDS',
    'experiments.console': 'a console node',
    'experiments.episode_bag': "writes a lockstep episode as the live graph's messages",
    'experiments.monitor_console': 'a console node (the main job'"'"'s verdict)',
    'operator_console.actions': "calls the bridge's services and the admittance's parameters",
}

_PROBE = r"""
import importlib, importlib.abc, json, sys
BLOCK = ('rclpy', 'rcl_interfaces', 'rosidl', 'rmw', 'builtin_interfaces', 'rus_interfaces',
         'ament_index_python', 'rpyutils')
class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path, target=None):
        top = name.split('.')[0]
        if top.startswith(BLOCK) or top.endswith(('_msgs', '_srvs')):
            raise ImportError(f'ROS is blocked: {name}')
        return None
sys.meta_path.insert(0, Block())
mods = json.loads(sys.argv[1])
ours = {m.split('.')[0] for m in mods}
out = {}
for mod in mods:
    # Each module from a clean slate of the project's modules: a failed import elsewhere must
    # not leave half-imported packages behind that make this one pass or fail.
    for name in [n for n in sys.modules if n.split('.')[0] in ours]:
        del sys.modules[name]
    try:
        importlib.import_module(mod)
        out[mod] = ''
    except Exception as exc:
        out[mod] = f'{type(exc).__name__}: {exc}'
print(json.dumps(out))
"""


def modules() -> list[str]:
    out = []
    for setup in sorted(ROOT.glob('*/setup.py')):
        pkg = setup.parent.name
        for f in sorted((ROOT / pkg / pkg).rglob('*.py')):
            parts = f.relative_to(ROOT / pkg).with_suffix('').parts
            out.append('.'.join(parts[:-1] if parts[-1] == '__init__' else parts))
    return out


def is_node(module: str) -> bool:
    leaf = module.rsplit('.', 1)[-1]
    return leaf == 'node' or leaf.endswith('_node')


@pytest.fixture(scope='module')
def results() -> dict[str, str]:
    run = subprocess.run([sys.executable, '-c', _PROBE, json.dumps(modules())], cwd=ROOT,
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-3000:]
    return json.loads(run.stdout.splitlines()[-1])


def test_every_core_module_imports_without_ros(results: dict[str, str]) -> None:
    bad = {m: err for m, err in results.items() if err and not is_node(m) and m not in EDGE}
    assert not bad, '\n'.join(f'{m}: {e}' for m, e in sorted(bad.items()))


def test_the_edge_list_names_only_modules_that_need_ros(results: dict[str, str]) -> None:
    assert set(EDGE) <= set(results), sorted(set(EDGE) - set(results))
    stale = sorted(m for m in EDGE if not results[m])
    assert not stale, f'these import without ROS now: remove them from EDGE: {stale}'


def test_the_controller_cores_are_among_the_checked(results: dict[str, str]) -> None:
    for core in ('safety_supervisor.supervisor', 'safety_supervisor.params',
                 'force_admittance.admittance', 'force_admittance.params', 'fr5_bridge.servo',
                 'fr5_bridge.protocol', 'us_perception.pipeline', 'sonologger_driver.protocol',
                 'rus_common.schema', 'rus_common.executor', 'rus_bag', 'rus_bag.reader',
                 'dataset_tools.pipeline'):
        assert results.get(core) == '', (core, results.get(core))
