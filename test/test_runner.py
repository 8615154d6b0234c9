"""scripts/run_nodes: one process per node, signal forwarding, failing loudly."""

from __future__ import annotations

import os
import signal

import pytest

pytestmark = pytest.mark.graph


def test_bad_parameter_stops_start_up_naming_it(start_stack) -> None:
    stack = start_stack('safety_supervisor', '-p', 'safety_supervisor:retreat_force_n:=6.0')
    assert stack.proc.wait(timeout=30) == 1
    assert "invalid configuration: parameter 'retreat_force_n'" in stack.log('safety_supervisor')
    assert any('safety_supervisor died with exit code 2' in line for line in stack.stderr)


@pytest.mark.parametrize('args', [('--stack', 'safety', 'safety_supervisor'),
                                  ('phantom_sim', 'phantom_sim_bladder'),
                                  ('force_admittance', 'force_admittance')])
def test_a_node_named_twice_is_refused_before_anything_starts(start_stack, args) -> None:
    stack = start_stack(*args)
    assert stack.proc.wait(timeout=30) == 2
    assert any('would run twice' in line for line in stack.stderr), stack.stderr
    assert stack.pids == {}


def test_sigterm_reaches_every_node_and_exits_cleanly(start_stack) -> None:
    stack = start_stack('--stack', 'safety')
    assert stack.wait_log('safety_supervisor', 'supervising at')
    assert stack.wait_log('force_admittance', 'admittance F*')
    nodes = list(stack.pids)
    assert sorted(nodes) == ['force_admittance', 'safety_supervisor']
    assert all(stack.alive(n) for n in nodes)
    stack.proc.send_signal(signal.SIGTERM)
    assert stack.proc.wait(timeout=15) == 0
    assert stack.wait_gone(nodes)


def test_a_dying_node_stops_the_rest_and_fails_the_run(start_stack) -> None:
    stack = start_stack('--stack', 'safety')
    assert stack.wait_log('force_admittance', 'admittance F*')
    assert stack.wait_log('safety_supervisor', 'supervising at')
    os.kill(stack.pids['force_admittance'], signal.SIGKILL)
    assert stack.proc.wait(timeout=15) == 1
    assert any('force_admittance died with exit code -9' in line for line in stack.stderr)
    assert stack.wait_gone(['safety_supervisor'])


def test_rt_priority_runs_the_supervisor_under_sched_fifo(start_stack) -> None:
    stack = start_stack('--stack', 'safety', '--rt-priority', 'force_admittance=0')
    assert stack.wait_log('safety_supervisor', 'supervising at')
    assert stack.wait_log('force_admittance', 'admittance F*')
    fifo_denied = any('not permitted' in line for line in stack.stderr)
    expected = os.sched_getscheduler(0) if fifo_denied else os.SCHED_FIFO
    assert os.sched_getscheduler(stack.pids['safety_supervisor']) == expected
    assert os.sched_getscheduler(stack.pids['force_admittance']) == os.SCHED_OTHER
    assert stack.stop() == 0
