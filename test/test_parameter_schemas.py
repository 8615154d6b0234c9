"""Every parameter schema of the project, generated: bad values refused by name, safety ceilings
that neither a YAML nor a run-time call can raise, and the security defaults (loopback binds, one
controller address, localhost-only DDS for the simulator).

The schemas are discovered, not listed: every top-level directory with a ``package.xml`` and a
``setup.py`` is a package, each of its modules that imports :mod:`rus_common.schema` is imported,
and every dataclass whose fields all come from :func:`rus_common.schema.param` is a schema. A new
package's schema is covered as soon as it lands; ``KNOWN_SCHEMAS`` makes sure discovery cannot
silently find nothing.

Covered elsewhere and not repeated here (the node path, ``declare`` -> ``ConfigError``): an invalid
``-p`` override stops start-up naming the parameter in ``safety_supervisor/test/test_node.py``,
``fr5_bridge/test/test_node.py``, ``force_admittance/test/test_node.py``,
``dimc_controller/test/test_node.py``, ``sonologger_driver/test/test_node.py``,
``rus_bag/test/test_nodes.py``, ``sim_phantom/test/test_node.py``,
``us_perception/test/test_node.py`` (``test_bad_start_up_value(s)_name(s)_the_parameter``),
through a real process in
``test/test_runner.py::test_bad_parameter_stops_start_up_naming_it``, and every kind of error
(range, type, int-for-float, unknown name) in ``rus_common/test/test_params.py``.
"""

from __future__ import annotations

import ast
import dataclasses
import importlib
import math
import re
import socket
from pathlib import Path
from typing import Any

import pytest
import yaml

from rus_common import safety_limits as lim
from rus_common.schema import ParameterValueError, allowed_values, from_params_file

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / 'config'


# ================================================================== discovery
def project_packages() -> list[str]:
    return sorted(p.parent.name for p in ROOT.glob('*/package.xml')
                  if (p.parent / 'setup.py').is_file()
                  and (p.parent / p.parent.name / '__init__.py').is_file())


def _schema_modules(package: str) -> list[str]:
    base = ROOT / package
    mods = []
    for path in sorted((base / package).rglob('*.py')):
        if 'rus_common.schema' not in path.read_text(encoding='utf-8', errors='replace'):
            continue
        parts = path.relative_to(base).with_suffix('').parts
        mods.append('.'.join(parts[:-1] if parts[-1] == '__init__' else parts))
    return mods


def _is_schema(obj: Any) -> bool:
    if not (isinstance(obj, type) and dataclasses.is_dataclass(obj)):
        return False
    fields = dataclasses.fields(obj)
    return bool(fields) and all({'description', 'read_only', 'minimum', 'maximum', 'choices'}
                                <= set(f.metadata) for f in fields)


def discover() -> tuple[dict[str, type], dict[str, str]]:
    """(qualified name -> schema class, module -> import error)."""
    schemas: dict[str, type] = {}
    errors: dict[str, str] = {}
    for package in project_packages():
        for name in _schema_modules(package):
            try:
                module = importlib.import_module(name)
            except Exception as exc:  # reported by test_every_schema_module_imports
                errors[name] = f'{type(exc).__name__}: {exc}'
                continue
            for obj in vars(module).values():
                if _is_schema(obj) and obj.__module__ == module.__name__:
                    schemas[f'{obj.__module__}.{obj.__qualname__}'] = obj
    return schemas, errors


SCHEMAS, IMPORT_ERRORS = discover()

KNOWN_SCHEMAS = {
    'force_admittance.params.AdmittanceParams',
    'dimc_controller.params.DimcParams',
    'dimc_controller.self_probe_node.SelfProbeParams',
    'sonologger_driver.params.SonologgerParams',
    'rus_bag.params.RecorderParams',
    'rus_bag.params.PlayerParams',
    'experiments.console.ConsoleParams',
    'experiments.monitor_console.MonitorParams',
    'sim_phantom.params.PhantomSimParams',
    'operator_console.params.OperatorConsoleParams',
    'us_perception.params.PerceptionParams',
    'us_perception.fstar_node.FStarNodeParams',
    'fr5_bridge.params.BridgeParams',
    'safety_supervisor.params.SupervisorParams',
}

# Schemas whose defaults deliberately do not validate: a value every start must give. The base
# that the generated cases change one field of is the defaults plus these.
REQUIRED_AT_START = {
    'operator_console.params.OperatorConsoleParams': (
        {'rerun_web': True}, 'rerun_web',
        'a console with every output off would show nothing; config/operator_console.yaml '
        'turns the web viewer and Foxglove on'),
    'rus_bag.params.PlayerParams': (
        {'bag': 'bags/session_001'}, 'bag', 'the bag to play is given per run (-p bag:=...)'),
}

# Generated cases whose error names another field than the one changed, each with its reason.
# (schema, field, case) -> the field the error names. Empty today: validate() checks every
# field's type, range and choices before any cross-field check, so one bad field is always the
# one named.
NAMED_OTHERWISE: dict[tuple[str, str, str], tuple[str, str]] = {}


def base_values(schema: str) -> dict[str, Any]:
    return dict(REQUIRED_AT_START.get(schema, ({},))[0])


def _short(schema: str) -> str:
    return schema.rsplit('.', 1)[-1]


def invalid_values(f: dataclasses.Field) -> list[tuple[str, Any]]:
    """(case, value) pairs the schema must refuse for field ``f``."""
    kind = type(f.default)
    lo, hi = f.metadata['minimum'], f.metadata['maximum']
    cases: list[tuple[str, Any]] = []
    if kind is float:
        cases += [('string', 'fast'), ('bool', True), ('none', None), ('nan', math.nan),
                  ('inf', math.inf), ('-inf', -math.inf)]
        if lo is not None:
            cases.append(('below_min', math.nextafter(float(lo), -math.inf)))
        if hi is not None:
            cases.append(('above_max', math.nextafter(float(hi), math.inf)))
    elif kind is int:
        cases += [('string', '3'), ('bool', True), ('float', 1.5),
                  ('integral_float', float(f.default))]
        if lo is not None:
            cases.append(('below_min', int(lo) - 1))
        if hi is not None:
            cases.append(('above_max', int(hi) + 1))
    elif kind is bool:
        cases += [('int', 1), ('zero', 0), ('string', 'true'), ('none', None)]
    elif kind is str:
        cases += [('int', 1), ('float', 1.0), ('bool', True), ('none', None)]
    allowed = allowed_values(f)
    if allowed is not None:
        if kind is str:
            cases.append(('not_a_choice', '__not_a_choice__'))
        elif kind in (int, float):
            cases.append(('not_a_choice', max(allowed) + 1 if hi is None else min(allowed) - 1))
    return cases


GENERATED = [pytest.param(schema, f.name, case, value,
                          id=f'{_short(schema)}.{f.name}-{case}')
             for schema, cls in sorted(SCHEMAS.items())
             for f in dataclasses.fields(cls)
             for case, value in invalid_values(f)]


# ================================================================== discovery and defaults
def test_every_schema_module_imports() -> None:
    assert IMPORT_ERRORS == {}


def test_discovery_finds_at_least_the_known_schemas() -> None:
    assert KNOWN_SCHEMAS <= set(SCHEMAS), sorted(KNOWN_SCHEMAS - set(SCHEMAS))
    assert len(GENERATED) > 500          # the cases were generated, not silently none


@pytest.mark.parametrize('schema', sorted(SCHEMAS))
def test_schema_is_frozen_and_every_field_declarable(schema: str) -> None:
    """Frozen (a core cannot change a value behind the node's back), and each field maps to a
    ROS descriptor whose read-only flag and range are the schema's."""
    from rus_common.params import _descriptor

    cls = SCHEMAS[schema]
    assert cls.__dataclass_params__.frozen
    for f in dataclasses.fields(cls):
        assert type(f.default) in (float, int, bool, str), f.name
        assert f.metadata['description'], f'{f.name}: no description'
        d = _descriptor(f)
        assert d.read_only == bool(f.metadata['read_only']), f.name
        lo, hi = f.metadata['minimum'], f.metadata['maximum']
        if lo is not None and hi is not None and type(f.default) is float:
            r = d.floating_point_range[0]
            assert (r.from_value, r.to_value) == (float(lo), float(hi)), f.name


@pytest.mark.parametrize('schema', sorted(SCHEMAS))
def test_defaults_validate(schema: str) -> None:
    cls = SCHEMAS[schema]
    if schema in REQUIRED_AT_START:
        values, name, _reason = REQUIRED_AT_START[schema]
        with pytest.raises(ParameterValueError) as err:
            cls()
        assert err.value.name == name           # the listed reason is still the reason
        cls(**values)
    else:
        cls()


def test_required_at_start_lists_only_discovered_schemas() -> None:
    assert set(REQUIRED_AT_START) <= set(SCHEMAS)
    assert {k[0] for k in NAMED_OTHERWISE} <= set(SCHEMAS)


# ================================================================== generated invalid values
@pytest.mark.parametrize(('schema', 'name', 'case', 'value'), GENERATED)
def test_invalid_value_is_refused_naming_the_parameter(schema: str, name: str, case: str,
                                                       value: Any) -> None:
    cls = SCHEMAS[schema]
    values = base_values(schema)
    values[name] = value
    with pytest.raises(ParameterValueError) as err:
        cls(**values)
    expected = NAMED_OTHERWISE.get((schema, name, case), (name, ''))[0]
    assert err.value.name == expected
    assert f"parameter '{expected}'" in str(err.value)


# ================================================================== shipped parameter files
# ROS node name (the key of a config/*.yaml) -> its schema. A parameter file for a node missing
# here fails test_every_parameter_file_has_a_schema.
NODE_SCHEMAS = {
    'safety_supervisor': 'safety_supervisor.params.SupervisorParams',
    'force_admittance': 'force_admittance.params.AdmittanceParams',
    'fr5_bridge': 'fr5_bridge.params.BridgeParams',
    'phantom_sim': 'sim_phantom.params.PhantomSimParams',
    'us_perception': 'us_perception.params.PerceptionParams',
    'fstar_search': 'us_perception.fstar_node.FStarNodeParams',
    'sonologger_driver': 'sonologger_driver.params.SonologgerParams',
    'bag_recorder': 'rus_bag.params.RecorderParams',
    'bag_player': 'rus_bag.params.PlayerParams',
    'dimc_controller': 'dimc_controller.params.DimcParams',
    'operator_console': 'operator_console.params.OperatorConsoleParams',
    'ft_driver': 'ft_driver.params.FtDriverParams',
}
# Values a shipped file leaves to each run (the file says so in a comment).
PER_RUN = {'bag_player': {'bag': 'bags/session_001'}}
# config/*.yaml that are not ROS parameter files: dimc_assemble's sources, the stack registry.
NOT_PARAMETER_FILES = {'dimc_envelope.yaml', 'self_probe.yaml', 'stacks.yaml'}


def _parameter_files() -> list[tuple[str, str]]:
    out = []
    for path in sorted(CONFIG.glob('*.yaml')):
        doc = yaml.safe_load(path.read_text(encoding='utf-8')) or {}
        for key, block in doc.items():
            if isinstance(block, dict) and 'ros__parameters' in block:
                out.append((path.name, key.lstrip('/')))
    return out


PARAMETER_FILES = _parameter_files()


def test_every_parameter_file_has_a_schema() -> None:
    names = {p.name for p in CONFIG.glob('*.yaml')}
    assert names - {f for f, _ in PARAMETER_FILES} == NOT_PARAMETER_FILES & names
    assert {node for _, node in PARAMETER_FILES} <= set(NODE_SCHEMAS)
    assert len(PARAMETER_FILES) >= 10


@pytest.mark.parametrize(('file', 'node'), PARAMETER_FILES)
def test_shipped_parameter_file_builds_its_schema(file: str, node: str) -> None:
    schema = NODE_SCHEMAS[node]
    assert schema in SCHEMAS, f'{file}: schema {schema} not discovered'
    p = from_params_file(SCHEMAS[schema], CONFIG / file, node, PER_RUN.get(node))
    assert dataclasses.is_dataclass(p)


# ================================================================== safety ceilings
from safety_supervisor import params as sp  # noqa: E402

DEG = math.pi / 180.0
MM = 1e-3
_SUP = {f.name: f for f in dataclasses.fields(sp.SupervisorParams)}

# Every threshold, cap, retreat setting and deadline of the supervisor and the limit that binds
# its schema maximum. The forces are the paper's envelope (4.5 N warning, 5 N forced retreat,
# Fig. 4c); the speeds rus_common.safety_limits (20 mm/s, 15 deg/s).
SUPERVISOR_CEILINGS = {
    'warn_force_n': 4.5,
    'retreat_force_n': 5.0,
    'retreat_speed_m_s': lim.HARD_MAX_LINEAR_SPEED_M_S,
    'max_linear_speed_m_s': lim.HARD_MAX_LINEAR_SPEED_M_S,
    'max_angular_speed_rad_s': lim.HARD_MAX_ANGULAR_SPEED_RAD_S,
    'wrench_timeout_s': sp.HARD_MAX_WRENCH_TIMEOUT_S,
    'dimc_timeout_s': sp.HARD_MAX_COMMAND_TIMEOUT_S,
    'admittance_timeout_s': sp.HARD_MAX_COMMAND_TIMEOUT_S,
    'retreat_max_travel_m': sp.HARD_MAX_RETREAT_TRAVEL_M,
}
# The input-rejection thresholds are no cap: an input beyond them is refused (retreat), one below
# them is still clamped to max_*_speed. Raising them cannot raise the output speed.
NOT_CEILINGS = {'reject_linear_speed_m_s', 'reject_angular_speed_rad_s'}


def test_hard_constants_are_the_papers_envelope_and_the_shared_limits() -> None:
    assert (sp.HARD_WARN_FORCE_N, sp.HARD_RETREAT_FORCE_N) == (4.5, 5.0)
    assert sp.HARD_MAX_WRENCH_TIMEOUT_S <= 0.2 and sp.HARD_MAX_COMMAND_TIMEOUT_S <= 1.0
    assert lim.HARD_MAX_LINEAR_SPEED_M_S <= 0.02
    assert lim.HARD_MAX_ANGULAR_SPEED_DEG_S <= 15.0


@pytest.mark.parametrize('name', sorted(SUPERVISOR_CEILINGS))
def test_supervisor_threshold_is_read_only_and_bounded_by_its_hard_limit(name: str) -> None:
    f = _SUP[name]
    assert f.metadata['read_only'], f'{name} can be changed at run time'
    assert f.metadata['maximum'] is not None and f.metadata['maximum'] <= SUPERVISOR_CEILINGS[name]
    assert f.default <= f.metadata['maximum']


def test_every_supervisor_field_is_read_only_and_classified() -> None:
    assert all(f.metadata['read_only'] for f in _SUP.values())
    numeric = {n for n, f in _SUP.items() if type(f.default) is float}
    rates = {'rate_hz', 'state_rate_hz'}       # a faster loop is stricter, never laxer
    assert numeric == set(SUPERVISOR_CEILINGS) | NOT_CEILINGS | rates


def _maximum(schema: type, name: str) -> float:
    return {f.name: f for f in dataclasses.fields(schema)}[name].metadata['maximum']


SUP_MAX_LINEAR_M_S = _SUP['max_linear_speed_m_s'].metadata['maximum']
SUP_MAX_ANGULAR_RAD_S = _SUP['max_angular_speed_rad_s'].metadata['maximum']


def _dimc_rate_fields() -> dict[str, float]:
    """DIMC's rate limits, each with its unit's factor to SI (m/s or rad/s)."""
    from dimc_controller.params import DimcParams

    out = {}
    for f in dataclasses.fields(DimcParams):
        if f.name.endswith('_deg_s'):
            out[f.name] = DEG
        elif f.name.endswith('_mm_s'):
            out[f.name] = MM
    return out


def test_dimc_rate_limits_cannot_exceed_the_supervisors_caps() -> None:
    """Each DIMC rate's schema maximum is within the supervisor's cap maximum (the hard limit)
    and within the supervisor's default cap, which DIMC's hard limits are documented to be."""
    from dimc_controller.params import DimcParams

    rates = _dimc_rate_fields()
    assert set(rates) == {'find_rate_deg_s', 'find_rate_mm_s', 'home_rate_deg_s',
                          'home_rate_mm_s', 'rate_limit_deg_s'}
    sup_default = sp.SupervisorParams()
    for name, to_si in rates.items():
        f = {f.name: f for f in dataclasses.fields(DimcParams)}[name]
        assert f.metadata['read_only'], name
        angular = to_si == DEG
        cap_max = SUP_MAX_ANGULAR_RAD_S if angular else SUP_MAX_LINEAR_M_S
        cap_default = (sup_default.max_angular_speed_rad_s if angular
                       else sup_default.max_linear_speed_m_s)
        assert f.metadata['maximum'] * to_si <= cap_max + 1e-12, name
        assert f.metadata['maximum'] * to_si <= cap_default + 1e-12, name


def test_admittance_speed_cap_cannot_exceed_the_supervisors() -> None:
    from force_admittance.params import MAX_FORCE_TARGET_N, AdmittanceParams

    f = {f.name: f for f in dataclasses.fields(AdmittanceParams)}
    assert f['max_speed_m_s'].metadata['read_only']
    assert f['max_speed_m_s'].metadata['maximum'] <= SUP_MAX_LINEAR_M_S
    # F* is the one run-time parameter (validated by on_update): below the warning threshold.
    assert f['force_target_n'].metadata['maximum'] == MAX_FORCE_TARGET_N < sp.HARD_WARN_FORCE_N


def test_force_set_points_elsewhere_stay_below_the_warning() -> None:
    from dimc_controller.params import DimcParams
    from us_perception.fstar_node import FStarNodeParams

    assert _maximum(DimcParams, 'pause_force_n') <= sp.HARD_WARN_FORCE_N
    assert _maximum(DimcParams, 'resume_force_n') <= sp.HARD_WARN_FORCE_N
    assert _maximum(DimcParams, 'contact_force_n') < sp.HARD_WARN_FORCE_N
    assert _maximum(FStarNodeParams, 'force_max_n') < sp.HARD_WARN_FORCE_N


@pytest.mark.parametrize('period_s', [0.001, 0.002, 0.004, 0.008, 0.012, 0.016])
def test_bridge_step_caps_cannot_exceed_the_supervisors_caps(period_s: float) -> None:
    """The largest step the bridge schema accepts at each servo period, as a speed, is within the
    supervisor's cap maxima. (The schema's own 1.0 mm / 1.0 deg field maxima are looser; the
    cross-field check on max_step / cmd_period_s is what binds; fr5_bridge/test/test_params.py
    tests that check at its boundary.)"""
    from fr5_bridge.params import BridgeParams

    fields = {f.name: f for f in dataclasses.fields(BridgeParams)}
    assert fields['max_step_mm'].metadata['read_only'] and fields['max_step_deg'].metadata[
        'read_only'] and fields['cmd_period_s'].metadata['read_only']
    base = dict(cmd_period_s=period_s, cmd_timeout_s=max(0.05, 2 * period_s))

    def largest(name: str, other: str) -> float:
        lo, hi = 0.0, fields[name].metadata['maximum']
        for _ in range(60):
            mid = (lo + hi) / 2
            try:
                BridgeParams(**base, **{name: mid, other: 0.0})
                lo = mid
            except ParameterValueError as exc:
                assert exc.name == name
                hi = mid
        return lo

    # The bridge's check allows 1e-9 mm/s or deg/s of float rounding: a relative 1e-10.
    assert largest('max_step_mm', 'max_step_deg') * MM / period_s <= SUP_MAX_LINEAR_M_S * (
        1 + 1e-9)
    assert largest('max_step_deg', 'max_step_mm') * DEG / period_s <= SUP_MAX_ANGULAR_RAD_S * (
        1 + 1e-9)


def test_shipped_caps_are_within_the_shipped_supervisors() -> None:
    """config/: DIMC's rates, the admittance clamp and the bridge's steps per period do not
    exceed the caps config/safety_supervisor.yaml gives the supervisor."""
    from dimc_controller.params import DimcParams
    from force_admittance.params import AdmittanceParams
    from fr5_bridge.params import BridgeParams

    sup = from_params_file(sp.SupervisorParams, CONFIG / 'safety_supervisor.yaml',
                           'safety_supervisor')
    dimc = from_params_file(DimcParams, CONFIG / 'dimc_controller.yaml', 'dimc_controller')
    adm = from_params_file(AdmittanceParams, CONFIG / 'force_admittance.yaml',
                           'force_admittance')
    br = from_params_file(BridgeParams, CONFIG / 'fr5_bridge.yaml', 'fr5_bridge')
    for name, to_si in _dimc_rate_fields().items():
        cap = sup.max_angular_speed_rad_s if to_si == DEG else sup.max_linear_speed_m_s
        assert getattr(dimc, name) * to_si <= cap + 1e-12, name
    assert adm.max_speed_m_s <= sup.max_linear_speed_m_s
    assert br.max_step_mm * MM / br.cmd_period_s <= sup.max_linear_speed_m_s + 1e-12
    assert br.max_step_deg * DEG / br.cmd_period_s <= sup.max_angular_speed_rad_s + 1e-9
    assert dimc.pause_force_n < sup.warn_force_n


def _raised(name: str) -> float:
    return math.nextafter(_SUP[name].metadata['maximum'], math.inf) * 1.5


def test_supervisor_node_refuses_every_threshold_change_at_run_time(in_process) -> None:
    """Through the ROS parameter service path: raising any threshold beyond its hard limit, and
    even a change within the limits, is refused; the values in force stay the start-up ones."""
    from rclpy.parameter import Parameter

    from safety_supervisor.node import SafetySupervisorNode

    node, _, _ = in_process(SafetySupervisorNode)
    before = node.params
    for name in sorted(SUPERVISOR_CEILINGS):
        for value in (_raised(name), _SUP[name].default * 0.9):
            result = node.set_parameters([Parameter(name, value=value)])[0]
            assert not result.successful, (name, value)
            assert node.get_parameter(name).value == getattr(before, name)
    both = node.set_parameters_atomically([Parameter('warn_force_n', value=9.0),
                                           Parameter('retreat_force_n', value=10.0)])
    assert not both.successful
    assert node.params == before


def test_dimc_rate_limits_are_refused_at_run_time(in_process) -> None:
    from rclpy.parameter import Parameter

    from dimc_controller.node import DimcNode

    node, _, _ = in_process(DimcNode)
    before = node.params
    for name in sorted(_dimc_rate_fields()):
        result = node.set_parameters([Parameter(name, value=_maximum(type(before), name) * 3)])
        assert not result[0].successful, name
    assert node.params == before


# ================================================================== run-time updates
def _declaring_modules() -> dict[str, list[Path]]:
    """Schema class name -> the product modules that call ``declare(self, Schema)``."""
    out: dict[str, list[Path]] = {}
    for package in project_packages():
        for path in (ROOT / package / package).rglob('*.py'):
            for m in re.finditer(r'\bdeclare\(self,\s*(\w+)\)', path.read_text(encoding='utf-8')):
                out.setdefault(m.group(1), []).append(path)
    return out


@pytest.mark.parametrize('schema', sorted(SCHEMAS))
def test_writable_parameters_are_validated_at_run_time(schema: str) -> None:
    """A schema with a field that is not read-only belongs to a node that passes run-time
    changes through the schema (rus_common.params.on_update)."""
    cls = SCHEMAS[schema]
    writable = [f.name for f in dataclasses.fields(cls) if not f.metadata['read_only']]
    if not writable:
        return
    modules = _declaring_modules().get(cls.__name__, [])
    assert modules, f'no node declares {cls.__name__}'
    ok = all('on_update(' in m.read_text(encoding='utf-8') for m in modules)
    # (A writable field without on_update is accepted by rclpy, a float one even as a string,
    # while the node keeps its start-up value: read_only=True where the node reads it once.)
    assert ok, f'{cls.__name__}: {", ".join(writable)} writable but no on_update'


# ================================================================== security defaults
def test_the_emulator_binds_loopback_by_default() -> None:
    import inspect

    from fr5_emulator.main import parse_args
    from fr5_emulator.server import Fr5Emulator
    from sim_phantom.params import PhantomSimParams

    assert inspect.signature(Fr5Emulator).parameters['host'].default == '127.0.0.1'
    assert PhantomSimParams().host == '127.0.0.1'
    assert parse_args([]).host == '127.0.0.1'               # the standalone fr5_emulator
    for file, node in PARAMETER_FILES:
        if node == 'phantom_sim':
            p = from_params_file(PhantomSimParams, CONFIG / file, node)
            assert p.host == '127.0.0.1', file


def test_the_emulator_listens_only_on_loopback() -> None:
    """Bound sockets, not only parameters: every listening socket is on 127.0.0.1."""
    from fr5_emulator.arm import KinematicArm
    from fr5_emulator.controller import Fr5Controller
    from fr5_emulator.server import Fr5Emulator

    arm = KinematicArm()
    emu = Fr5Emulator(Fr5Controller(arm), arm, rpc_port=0, state_port=0, cmd_port=0)
    emu.start()
    try:
        addrs = [s.getsockname() for s in _listening_sockets(emu)]
        assert len(addrs) == 3 and {a[0] for a in addrs} == {'127.0.0.1'}, addrs
    finally:
        emu.stop()


def _listening_sockets(emu: Any) -> list[socket.socket]:
    found = []
    for value in vars(emu).values():
        sock = value if isinstance(value, socket.socket) else getattr(value, 'socket', None)
        if isinstance(sock, socket.socket):
            found.append(sock)
    return found


def test_the_console_binds_loopback_by_default() -> None:
    from operator_console.params import OperatorConsoleParams

    p = OperatorConsoleParams(rerun_web=True)
    assert (p.rerun_host, p.foxglove_host) == ('127.0.0.1', '127.0.0.1')
    shipped = from_params_file(OperatorConsoleParams, CONFIG / 'operator_console.yaml',
                               'operator_console')
    assert (shipped.rerun_host, shipped.foxglove_host) == ('127.0.0.1', '127.0.0.1')
    assert shipped.allow_actions is False


def test_the_bridge_has_one_configured_controller_address() -> None:
    from fr5_bridge.params import BACKEND_HOSTS, BridgeParams

    hosts = [f.name for f in dataclasses.fields(BridgeParams)
             if 'host' in f.name or 'addr' in f.name]
    assert hosts == ['host']
    assert BridgeParams().resolved_host == '127.0.0.1'
    assert BACKEND_HOSTS == {'sim': '127.0.0.1', 'fr5': '192.168.58.2'}
    assert BridgeParams(backend='fr5', host='192.0.2.10').resolved_host == '192.0.2.10'


def test_the_bridge_node_connects_only_to_its_controller(monkeypatch, in_process, spin) -> None:
    """Every Python-level socket connect of the process while the bridge runs (the state link
    thread, the XML-RPC client) goes to params.host at rpc_port or state_port. The connects are
    faked (refused), so no packet leaves this machine; 192.0.2.10 is TEST-NET-1. (monkeypatch
    comes first: it is undone after in_process has stopped the bridge's threads.)"""
    from rclpy.parameter import Parameter

    from fr5_bridge.client import RpcLinkError
    from fr5_bridge.node import Fr5BridgeNode

    seen: list[Any] = []

    def refuse(self, address):
        seen.append(address)
        raise ConnectionRefusedError(111, 'refused by the test')

    monkeypatch.setattr(socket.socket, 'connect', refuse)
    monkeypatch.setattr(socket.socket, 'connect_ex', lambda self, a: (seen.append(a), 111)[1])
    host = '192.0.2.10'
    node, _, ex = in_process(lambda: Fr5BridgeNode(parameter_overrides=[
        Parameter('backend', value='fr5'), Parameter('host', value=host),
        Parameter('rpc_port', value=30003), Parameter('state_port', value=30004)]))
    assert node.host == host
    with pytest.raises(RpcLinkError):
        node.rpc.call('GetControllerIP')
    # The state link thread and the activation's XML-RPC calls both try, by themselves.
    assert spin(ex, lambda: {a[1] for a in seen} >= {30003, 30004}, 5.0), seen
    spin(ex, lambda: False, 0.3)
    assert seen and {tuple(a[:2]) for a in seen} <= {(host, 30003), (host, 30004)}, seen


def test_the_bridge_code_opens_sockets_only_through_its_two_clients() -> None:
    """Inspection: in fr5_bridge, only client.py makes connections, and the node builds both
    clients from the one resolved host."""
    for path in (ROOT / 'fr5_bridge' / 'fr5_bridge').glob('*.py'):
        src = path.read_text(encoding='utf-8')
        uses = re.findall(r'create_connection|\.connect\(|ServerProxy\(|HTTPConnection\(|'
                          r'urlopen\(|sendto\(', src)
        if path.name != 'client.py':
            assert not uses, (path.name, uses)
    tree = ast.parse((ROOT / 'fr5_bridge' / 'fr5_bridge' / 'node.py').read_text())
    calls = [c for c in ast.walk(tree) if isinstance(c, ast.Call)
             and isinstance(c.func, ast.Name) and c.func.id in ('RpcClient', 'StateLink')]
    assert len(calls) == 2
    assert all(ast.unparse(c.args[0]) == 'self.host' for c in calls)


def test_simulated_stacks_run_localhost_only_dds(run_nodes_script) -> None:
    run_nodes = run_nodes_script
    registry = run_nodes.load_registry(CONFIG)
    sim = [name for name, stack in registry['stacks'].items()
           if any(registry['nodes'][n]['package'] in ('sim_phantom', 'fr5_emulator')
                  for n in stack)]
    assert {'sim_force', 'sim_monitoring', 'sim_monitoring_demo'} <= set(sim)
    for name, stack in registry['stacks'].items():
        env = run_nodes.dds_environment(stack, registry, {})
        assert env == ({'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'} if name in sim else {})
        # The caller's choice stands.
        assert run_nodes.dds_environment(
            stack, registry, {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET'}) == {}
    # Named nodes, not only --stack: the simulator alone is enough.
    assert run_nodes.dds_environment(['phantom_sim'], registry, {})
    # main() applies it to the environment the nodes inherit.
    src = (ROOT / 'scripts' / 'run_nodes').read_text(encoding='utf-8')
    assert 'os.environ.update(dds)' in src


@pytest.mark.parametrize('script', ['demo', 'force_demo'])
def test_demo_scripts_default_to_localhost_dds(script: str) -> None:
    src = (ROOT / 'scripts' / script).read_text(encoding='utf-8')
    assert 'export ROS_AUTOMATIC_DISCOVERY_RANGE=${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}' \
        in src

