"""Every node scripts/run_nodes can start (each stack of config/stacks.yaml, and each node alone)
gets params files that apply to it: the command lines are built as the runner builds them and
checked with the start-up check of rus_common.node_main, without starting a process or DDS.

The node's name is read from its console script's source (``main_for('<name>', Factory)``), not
imported: rus_common's tests import no package above it. The factory's own
``super().__init__('<name>')`` must say the same, so the name checked is the node's."""

from __future__ import annotations

import ast
import importlib.metadata
from pathlib import Path
from typing import Any

import pytest

from rus_common.params_file import check_params_files, node_fqn, ros_arguments

ROOT = Path(__file__).resolve().parents[2]
CONFIG = ROOT / 'config'


@pytest.fixture(scope='module')
def run_nodes(run_nodes_script) -> Any:
    return run_nodes_script


def _registry(run_nodes: Any) -> dict:
    return run_nodes.load_registry(CONFIG)


def node_name_of(executable: str) -> str:
    """The name the console script passes to main_for, checked against its factory's
    ``super().__init__`` name."""
    eps = [ep for ep in importlib.metadata.entry_points(group='console_scripts')
           if ep.name == executable]
    assert len(eps) == 1, f'{executable}: {len(eps)} console scripts'
    module = eps[0].value.split(':')[0]
    parts = module.split('.')
    source = ROOT / parts[0] / Path(*parts).with_suffix('.py')
    tree = ast.parse(source.read_text(encoding='utf-8'))
    calls = [c for c in ast.walk(tree) if isinstance(c, ast.Call)
             and isinstance(c.func, ast.Name) and c.func.id == 'main_for']
    assert len(calls) == 1, f'{source}: {len(calls)} main_for calls'
    name, factory = calls[0].args
    assert isinstance(name, ast.Constant) and isinstance(factory, ast.Name), ast.unparse(calls[0])
    cls = next(c for c in ast.walk(tree) if isinstance(c, ast.ClassDef) and c.name == factory.id)
    supers = [c for c in ast.walk(cls) if isinstance(c, ast.Call)
              and isinstance(c.func, ast.Attribute) and c.func.attr == '__init__'
              and isinstance(c.func.value, ast.Call)
              and getattr(c.func.value.func, 'id', '') == 'super']
    assert len(supers) == 1 and isinstance(supers[0].args[0], ast.Constant), source
    assert supers[0].args[0].value == name.value, (
        f'{source}: main_for({name.value!r}) builds a node named {supers[0].args[0].value!r}')
    return name.value


def _commands(run_nodes: Any, names: list[str]) -> list[tuple[str, list[str], str]]:
    """(entry, command line, node name) for each entry that gets a params file."""
    registry = _registry(run_nodes)
    out = []
    for n in names:
        spec = registry['nodes'][n]
        cmd = run_nodes.node_command(n, spec, CONFIG, [])
        if spec.get('params', True):
            out.append((n, cmd, node_name_of(spec['executable'])))
    return out


def test_the_stacks_are_found(run_nodes) -> None:
    registry = _registry(run_nodes)
    assert {'safety', 'sim_force', 'sim_monitoring', 'sim_fstar'} <= set(registry['stacks'])
    files = [f for _, cmd, _ in _commands(run_nodes, list(registry['nodes']))
             for f in ros_arguments(cmd).params_files]
    assert len(files) >= 15 and all(Path(f).is_file() for f in files)


def test_every_stack_gives_each_node_a_file_for_it(run_nodes) -> None:
    registry = _registry(run_nodes)
    checked = set()
    for stack, names in registry['stacks'].items():
        for entry, cmd, name in _commands(run_nodes, names):
            fqn = node_fqn(cmd, name)
            check_params_files(cmd, fqn)        # a ConfigError names the file and its sections
            # The runner's one-node-name-per-process guard reads the same name.
            assert run_nodes.ros_node_name(entry, registry['nodes'][entry], CONFIG) \
                == fqn.lstrip('/'), (stack, entry)
            checked.add(entry)
    assert len(checked) >= 10


def test_every_node_alone_gets_a_file_for_it(run_nodes) -> None:
    registry = _registry(run_nodes)
    for _, cmd, name in _commands(run_nodes, list(registry['nodes'])):
        check_params_files(cmd, node_fqn(cmd, name))


def test_the_check_would_catch_a_file_given_to_the_wrong_node(run_nodes) -> None:
    from rus_common.schema import ConfigError
    cmds = _commands(run_nodes, ['force_admittance', 'safety_supervisor'])
    (_, adm, adm_name), (_, sup, _) = cmds
    swapped = adm[:adm.index('--params-file') + 1] + sup[sup.index('--params-file') + 1:]
    with pytest.raises(ConfigError, match='safety_supervisor.yaml: no section applies to '
                                          'node /force_admittance'):
        check_params_files(swapped, node_fqn(swapped, adm_name))
