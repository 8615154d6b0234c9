"""rus2 against the live graph: the safety stack (safety_supervisor + force_admittance with
config/*.yaml) and the FR5 bridge's three services (service_stub.py: the real bridge needs the
simulated controller), each its own process, started once for the module. Every rus2 is a
subprocess in this run's DDS domain, as a user would run it."""

from __future__ import annotations

import dataclasses
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from force_admittance.params import MAX_FORCE_TARGET_N, AdmittanceParams
from safety_supervisor.params import SupervisorParams

pytestmark = pytest.mark.graph

HERE = Path(__file__).resolve().parent
CONFIG = HERE.parents[1] / 'config'
READY = {'safety_supervisor': 'supervising at', 'force_admittance': 'admittance F* =',
         'fr5_services_stub': 'serving fr5/tare'}


def config(node: str) -> dict:
    with open(CONFIG / f'{node}.yaml', encoding='utf-8') as f:
        return yaml.safe_load(f)[node]['ros__parameters']


def node_command(exe: str, module: str) -> list[str]:
    path = Path(sys.executable).parent / exe
    return [str(path)] if path.exists() else [sys.executable, '-c',
                                              f'from {module} import main; main()']


@pytest.fixture(scope='module')
def stack(tmp_path_factory):
    logs = tmp_path_factory.mktemp('rus_cli_graph')
    commands = {
        'safety_supervisor': [*node_command('safety_supervisor', 'safety_supervisor.node'),
                              '--ros-args', '--params-file',
                              str(CONFIG / 'safety_supervisor.yaml')],
        'force_admittance': [*node_command('force_admittance', 'force_admittance.node'),
                             '--ros-args', '--params-file', str(CONFIG / 'force_admittance.yaml')],
        'fr5_services_stub': [sys.executable, str(HERE / 'service_stub.py')],
    }
    env = dict(os.environ, PYTHONUNBUFFERED='1', RCUTILS_COLORIZED_OUTPUT='0')
    procs = {}
    try:
        for name, cmd in commands.items():
            with open(logs / f'{name}.log', 'w') as log:
                procs[name] = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT,
                                               stdin=subprocess.DEVNULL, env=env)
        end = time.monotonic() + 60.0
        for name, text in READY.items():
            while text not in (logs / f'{name}.log').read_text():
                assert procs[name].poll() is None, (logs / f'{name}.log').read_text()
                assert time.monotonic() < end, f'{name} not up: ' + \
                    (logs / f'{name}.log').read_text()
                time.sleep(0.05)
        yield procs
    finally:
        # SIGTERM: rclpy shuts each node down cleanly (SIGINT may be ignored in a background job).
        for p in procs.values():
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        for p in procs.values():
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


def ok(run: subprocess.CompletedProcess) -> str:
    assert run.returncode == 0, f'exit {run.returncode}\nstdout:\n{run.stdout}\n' \
        f'stderr:\n{run.stderr}'
    return run.stdout


def failed(run: subprocess.CompletedProcess) -> str:
    assert run.returncode != 0, run.stdout
    assert 'Traceback' not in run.stderr, run.stderr
    return run.stderr


# Read-only queries, run at once (each is mostly a discovery wait). A new DDS participant
# may hear from the running nodes only after ~2.5 s on a loaded machine: the lists wait 5 s,
# the commands on one name wait for it up to 10 s (and return as soon as it is there).
WAIT = ['--spin-time', '5']
T = ('--timeout', '10')
QUERIES = {
    'node list': ['node', 'list', *WAIT],
    'topic list': ['topic', 'list', '-t', *WAIT],
    'info wrench': ['topic', 'info', 'ft/wrench', *WAIT],
    'info state': ['topic', 'info', '/safety/state', '-v', *WAIT],
    'service list': ['service', 'list', '-t', *WAIT],
    'param list': ['param', 'list', '/force_admittance', *T],
    'get F*': ['param', 'get', 'force_admittance', 'force_target_n', *T],
    'describe': ['param', 'describe', '/force_admittance', 'force_target_n',
                 'damping_n_s_per_m', *T],
    'dump': ['param', 'dump', '/force_admittance', *T],
    'get_parameters': ['service', 'call', '/force_admittance/get_parameters',
                       'rcl_interfaces/srv/GetParameters', '{names: [damping_n_s_per_m]}',
                       *T],
    'tare': ['service', 'call', '/fr5/tare', 'std_srvs/srv/Trigger', *T],
    'enable': ['service', 'call', 'fr5/enable', 'std_srvs/srv/SetBool', '{data: true}', *T],
}


@pytest.fixture(scope='module')
def queries(stack, rus2_many) -> dict[str, subprocess.CompletedProcess]:
    return rus2_many(QUERIES, parallel=len(QUERIES))


def test_node_list_shows_the_stack_and_hides_rus2(queries) -> None:
    names = ok(queries['node list']).split()
    assert {'/safety_supervisor', '/force_admittance', '/fr5_services_stub'} <= set(names)
    assert not [n for n in names if 'rus2' in n]


def test_topic_list_with_types(queries) -> None:
    lines = ok(queries['topic list']).splitlines()
    assert '/safety/state [rus_interfaces/msg/SafetyState]' in lines
    assert '/force/state [rus_interfaces/msg/ForceState]' in lines
    assert '/ft/wrench [geometry_msgs/msg/WrenchStamped]' in lines


def test_topic_info_counts_and_endpoints(queries) -> None:
    # Both nodes subscribe ft/wrench; nothing publishes it in this stack.
    assert ok(queries['info wrench']).splitlines() == [
        'Type: geometry_msgs/msg/WrenchStamped', 'Publisher count: 0', 'Subscription count: 2']
    out = ok(queries['info state'])
    assert 'Type: rus_interfaces/msg/SafetyState' in out
    assert 'Publisher count: 1' in out and 'Subscription count: 0' in out
    pub = out.split('Publisher count: 1')[1].split('Subscription count')[0]
    assert 'Node name: safety_supervisor' in pub and 'Endpoint type: PUBLISHER' in pub
    assert 'Reliability: RELIABLE' in pub and 'Durability: TRANSIENT_LOCAL' in pub


def test_echo_once_prints_a_safety_state_as_yaml(stack, rus2) -> None:
    # Latched: a transient-local subscription (as the publisher offers) gets it at once.
    out = ok(rus2('topic', 'echo', '/safety/state', '--once', '--timeout', '10',
                  '--spin-time', '10'))
    doc, rest = out.split('---\n')
    assert rest == ''
    state = yaml.safe_load(doc)
    assert state['level'] == 3 and state['reason'] == 'waiting_for_wrench'    # FAULT, no input
    assert state['header']['frame_id'] == 'probe'
    assert state['warn_force_n'] == config('safety_supervisor')['warn_force_n']
    out = ok(rus2('topic', 'echo', 'safety/state', '--field', 'reason', '-n', '2',
                  '--timeout', '10', '--spin-time', '10'))
    assert out == 'waiting_for_wrench\n---\nwaiting_for_wrench\n---\n'


def test_hz_measures_the_supervisors_state_heartbeat(stack, rus2) -> None:
    # safety/state comes at state_rate_hz, and on changes of (level, reason): none here. Over
    # 2 s of messages (-n), however long the subscription takes to match; --duration caps it.
    expected = config('safety_supervisor')['state_rate_hz']
    count = int(2 * expected) + 1
    out = ok(rus2('topic', 'hz', 'safety/state', '-n', str(count), '--duration', '15',
                  '--spin-time', '10'))
    last = re.findall(r'average rate: ([\d.]+)\n\tmin: ([\d.]+)s max: ([\d.]+)s std dev: '
                      r'([\d.]+)s window: (\d+)', out)[-1]
    assert float(last[0]) == pytest.approx(expected, rel=0.2), out
    assert int(last[4]) == count, out


def test_param_get_and_set_of_f_star(queries, rus2) -> None:
    # The value from config/force_admittance.yaml (read in the batch, before any set) ...
    target = config('force_admittance')['force_target_n']
    assert ok(queries['get F*']) == f'Double value is: {target}\n'
    # ... then F* = 2 N, as the README says, and the node holds the new value.
    assert ok(rus2('param', 'set', '/force_admittance', 'force_target_n', '2.0', *T)) == \
        'Set parameter successful\n'
    assert ok(rus2('param', 'get', '/force_admittance', 'force_target_n', *T)) == \
        'Double value is: 2.0\n'


def test_param_list_and_describe(queries) -> None:
    names = ok(queries['param list']).splitlines()
    assert [n.strip() for n in names] == sorted(
        [f.name for f in dataclasses.fields(AdmittanceParams)]
        + ['start_type_description_service', 'use_sim_time'])
    target, damping = ok(queries['describe']).split('Parameter name: damping_n_s_per_m')
    assert 'Type: double' in target and 'Min value: 0.5' in target and 'Read only' not in target
    assert 'Read only: true' in damping


def test_param_dump_is_a_parameter_file_of_the_node(queries) -> None:
    params = yaml.safe_load(ok(queries['dump']))['force_admittance']['ros__parameters']
    assert params == {**config('force_admittance'), 'use_sim_time': False,
                      'start_type_description_service': True}


def test_service_list_with_types(queries) -> None:
    lines = ok(queries['service list']).splitlines()
    assert '/fr5/tare [std_srvs/srv/Trigger]' in lines
    assert '/fr5/enable [std_srvs/srv/SetBool]' in lines
    assert '/force_admittance/set_parameters [rcl_interfaces/srv/SetParameters]' in lines


def test_service_call_on_a_nodes_parameter_service(queries) -> None:
    out = ok(queries['get_parameters'])
    response = yaml.safe_load(out.split('response:\n', 1)[1])
    assert response['values'][0]['double_value'] == config('force_admittance')[
        'damping_n_s_per_m']


def test_service_calls_on_the_bridges_services(queries) -> None:
    out = ok(queries['tare'])
    assert out.startswith('requester: making request: {}\n')
    response = yaml.safe_load(out.split('response:\n', 1)[1])
    assert response['success'] is True and response['message'].startswith('tared')
    out = ok(queries['enable'])
    assert 'requester: making request: {data: true}' in out
    assert yaml.safe_load(out.split('response:\n', 1)[1]) == {
        'success': True, 'message': 'enabled: True'}


def test_the_refused_parameters_are_the_schemas_limits() -> None:
    """What the refusals below rest on: F*'s range, and read-only limits."""
    assert MAX_FORCE_TARGET_N == 4.0
    read_only = [f.name for f in dataclasses.fields(AdmittanceParams)
                 if f.metadata.get('read_only')]
    assert 'damping_n_s_per_m' in read_only and 'force_target_n' not in read_only
    # Every supervisor limit is read-only: not even a stricter warning force is taken.
    assert all(f.metadata.get('read_only') for f in dataclasses.fields(SupervisorParams))


# Each wrong command, and what its one line on stderr must say. They run at once (most of
# their time is a wait); those that must see the graph first wait for it up to 10 s.
ERRORS = {
    'missing service': (['service', 'call', '/fr5/calibrate', 'std_srvs/srv/Trigger',
                         '--timeout', '1'], "service '/fr5/calibrate' not available within 1 s"),
    'service of another type': (
        ['service', 'call', '/fr5/tare', 'std_srvs/srv/SetBool', '{data: true}', *T],
        "service '/fr5/tare' has type std_srvs/srv/Trigger, not std_srvs/srv/SetBool"),
    'unknown service type': (['service', 'call', '/fr5/tare', 'std_srvs/srv/Tare'],
                             "unknown service type 'std_srvs/srv/Tare'"),
    'bad request value': (['service', 'call', '/fr5/enable', 'std_srvs/srv/SetBool',
                           '{data: maybe}'], "field 'data' (boolean) cannot take 'maybe'"),
    'unknown topic': (['topic', 'echo', '/safety/stat', '--once', '--spin-time', '0.5'],
                      "unknown topic '/safety/stat'"),
    'unknown topic info': (['topic', 'info', '/safety/stat', '--spin-time', '0.5'],
                           "unknown topic '/safety/stat'"),
    'topic of another type': (['topic', 'hz', '/safety/state', 'std_msgs/msg/String',
                               '--duration', '1', '--spin-time', '10'],
                              "topic '/safety/state' has type rus_interfaces/msg/SafetyState"),
    'unknown message type': (['topic', 'echo', '/safety/state', 'no_msgs/msg/State', '--once'],
                             "unknown message type 'no_msgs/msg/State'"),
    'unknown field': (['topic', 'echo', '/safety/state', '--field', 'levle', '--once',
                       '--spin-time', '10'], "SafetyState has no field 'levle'"),
    'unknown node': (['param', 'get', '/force_admitance', 'force_target_n', '--timeout', '1'],
                     "node '/force_admitance' not found"),
    'unknown parameter': (['param', 'get', '/force_admittance', 'force_target', *T],
                          "parameter 'force_target' is not set on /force_admittance"),
    'undeclared parameter': (['param', 'set', '/force_admittance', 'force_target', '2.0', *T],
                             'Setting parameter failed'),
    'bad parameter value': (['param', 'set', '/force_admittance', 'force_target_n',
                             '[2.0, x]'], 'one type'),
    # The node's refusals, with its reason (rclpy's words for the descriptor's range and
    # read_only flag, which rus_common.params declares from the schema).
    'F* out of range': (['param', 'set', '/force_admittance', 'force_target_n',
                         str(MAX_FORCE_TARGET_N + 5.0), *T],
                        ('Setting parameter failed: Parameter force_target_n out of range',
                         f'Max: {MAX_FORCE_TARGET_N}')),
    'read-only damping': (['param', 'set', '/force_admittance', 'damping_n_s_per_m', '1000.0',
                           *T], 'Setting parameter failed: Trying to set a read-only '
                          'parameter: damping_n_s_per_m'),
    'read-only supervisor limit': (['param', 'set', '/safety_supervisor', 'warn_force_n', '4.0',
                                    *T], 'read-only parameter: warn_force_n'),
}


@pytest.fixture(scope='module')
def error_runs(stack, rus2_many) -> dict[str, subprocess.CompletedProcess]:
    return rus2_many({case: args for case, (args, _) in ERRORS.items()}, parallel=len(ERRORS))


@pytest.mark.parametrize('case', list(ERRORS))
def test_errors_name_what_is_wrong_and_exit_non_zero(error_runs, case) -> None:
    err = failed(error_runs[case])
    words = ERRORS[case][1]
    for phrase in (words,) if isinstance(words, str) else words:
        assert phrase in err
