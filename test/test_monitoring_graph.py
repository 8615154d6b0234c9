"""The main job as real processes, shortened: contact-adaptive monitoring from one blind pose.

phantom_sim (MuJoCo world + FR5 emulator over TCP, the probe above the gel at a blind pose),
fr5_bridge, us_perception (the U-Net), dimc_controller, force_admittance and safety_supervisor
over DDS, with monitor_console judging the run: the force loop makes contact, Find acquires the
lumen, Hold keeps it while the syringe fills and withdraws. The console exits 0 only if the
task-relevant view was found and then held; its summary is read back and checked here too.
"""

from __future__ import annotations

import json
import subprocess

import pytest

from experiments.live import free_port_overrides

pytestmark = pytest.mark.graph

CI_POSE = 'pose2'
# The console's experiment, shortened: fill 80 mL over 10 s once the view is held 3 s, 3 s at
# 140 mL, withdraw over 10 s, 5 s more.
CI_SYRINGE = ['-p', 'monitor_console:settle_s:=3.0', '-p', 'monitor_console:fill_s:=10.0',
              '-p', 'monitor_console:plateau_s:=3.0', '-p', 'monitor_console:after_s:=5.0',
              '-p', 'monitor_console:find_timeout_s:=150.0']


@pytest.mark.timeout(360)
def test_one_blind_pose_is_found_and_held_through_a_fill_and_withdrawal(start_stack, tmp_path):
    summary_path = tmp_path / 'summary.json'
    stack = start_stack(
        '--stack', 'sim_monitoring_demo', '--until', 'monitor_console',
        '-p', f'phantom_sim_monitoring:start_pose:={CI_POSE}',
        *CI_SYRINGE,
        '-p', f'monitor_console:summary_path:={summary_path}',
        *free_port_overrides('phantom_sim_monitoring'))
    try:
        code = stack.proc.wait(timeout=300)
    except subprocess.TimeoutExpired:
        pytest.fail('the run did not finish:\n' + stack.log('monitor_console')[-3000:])
    log = stack.log('monitor_console')
    assert code == 0, log[-4000:] + stack.log('dimc_controller')[-2000:]
    summary = json.loads(summary_path.read_text())
    assert summary['passed'] and summary['time_to_first_view_s'] is not None
    assert summary['held_fraction_after_first_view'] >= 0.8
    # The force envelope held: the supervisor bounds |F| at its 5 N retreat limit (the paper's
    # own peak is 5.07 N). A peak at the limit must have been answered by a forced retreat, and
    # the overshoot past it stays small. Usually the peak is about 4.3 N, during Find's tilt
    # sweeps; on a loaded CI machine it reached 5.016 N. (Short retreats on a stale wrench are
    # the supervisor answering a state stall of a loaded 2-core machine.)
    assert summary['force_peak_n'] < 5.5, summary
    if summary['force_peak_n'] >= 5.0:
        assert summary['supervisor_reasons'].get('RETREAT:force_retreat', 0) >= 1, summary
    # Find ran before Hold; the syringe changed the lumen during the run.
    assert 'FIND' in log and 'HOLD' in log
    volumes = [float(v.split('mL')[0]) for v in log.split('syringe=')[1:]]
    assert max(volumes) > 120.0 and volumes[-1] < 70.0, volumes
