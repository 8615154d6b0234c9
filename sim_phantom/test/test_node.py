"""phantom_sim in-process: the world runs in real time behind the emulator's sockets, syringe
commands move the surface, sim/truth reports it; bad configuration names the parameter."""

from __future__ import annotations

import xmlrpc.client

import numpy as np
import pytest
from rclpy.parameter import Parameter
from sensor_msgs.msg import Image

from rus_common import qos
from rus_common.params import ConfigError
from rus_interfaces.msg import SimTruth, SyringeCommand
from sim_phantom.node import PhantomSimNode


def make(**overrides) -> PhantomSimNode:
    params = {'rpc_port': 0, 'state_port': 0, 'cmd_port': 0, **overrides}
    return PhantomSimNode(parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])


def test_world_runs_serves_the_protocol_and_takes_syringe_commands(in_process, spin):
    node, probe, ex = in_process(make)
    truths: list[SimTruth] = []
    probe.create_subscription(SimTruth, 'sim/truth', truths.append, qos.state_stream())
    pub = probe.create_publisher(SyringeCommand, 'sim/syringe_cmd', qos.state_stream())
    assert spin(ex, lambda: len(truths) > 20, 5.0)
    first = truths[-1]
    assert first.header.frame_id == 'world' and first.contact_force_n == 0.0
    assert first.sim_time_ns > 0
    # the emulator answers over a real socket, from the world's joints
    rpc = xmlrpc.client.ServerProxy(f'http://127.0.0.1:{node.emulator.rpc_port}')
    err, *tcp = rpc.GetActualTCPPose(1)
    assert err == 0 and tcp[2] == pytest.approx(477.0, abs=0.5)     # tool 0 = flange at home
    assert spin(ex, lambda: pub.get_subscription_count() > 0, 5.0)
    pub.publish(SyringeCommand(volume_ml=20.0, duration_s=0.2))
    # The truth's volume is the syringe's at the world's time; the lift is the one the last
    # physics step set, from the volume at its start (one 1 ms step behind: 19.9 mL of a
    # 100 mL/s ramp, a CI failure): both at 20 mL from the step after the ramp's end.
    assert spin(ex, lambda: truths[-1].syringe_volume_ml == pytest.approx(20.0)
                and truths[-1].surface_lift_m == pytest.approx(20.0 * 4.0e-5), 5.0), \
        (truths[-1].syringe_volume_ml, truths[-1].surface_lift_m)
    lift = truths[-1].surface_lift_m
    assert spin(ex, lambda: truths[-1].surface_z_m - first.surface_z_m > 0.9 * lift, 5.0)
    rtf = [t.real_time_factor for t in truths[-20:]]
    assert all(0.5 < r < 1.5 for r in rtf), rtf        # real time, not a burst


def test_synthetic_frames_and_their_masks(in_process, spin):
    node, probe, ex = in_process(lambda: make(scene='bladder_phantom', us_rate_hz=20.0))
    images: list[Image] = []
    masks: list[Image] = []
    probe.create_subscription(Image, 'us/image_raw', images.append, qos.sensor())
    probe.create_subscription(Image, 'sim/us_mask', masks.append, qos.sensor())
    assert spin(ex, lambda: len(images) >= 10 and len(masks) >= 10, 5.0)
    img = images[-1]
    assert (img.height, img.width, img.encoding, img.step) == (512, 128, 'mono8', 128)
    assert len(img.data) == 512 * 128 and img.header.frame_id == 'probe'
    stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in images]
    assert all(b > a for a, b in zip(stamps, stamps[1:], strict=False))
    by_stamp = {(m.header.stamp.sec, m.header.stamp.nanosec) for m in masks}
    assert (img.header.stamp.sec, img.header.stamp.nanosec) in by_stamp
    # 5 mm above the gel: no coupling, a dark frame and an empty mask
    assert max(masks[-1].data) == 0
    assert np.frombuffer(bytes(img.data), np.uint8).mean() < 60


def test_a_blind_start_pose_is_where_the_emulator_reports_the_arm(in_process, spin):
    from fr5_emulator.kinematics import Fr5Kinematics
    from sim_phantom.blind_poses import get, start_T_world
    node, probe, ex = in_process(lambda: make(scene='bladder_phantom', start_pose='pose3',
                                              syringe_schedule='hydrodistension_short.yaml'))
    rpc = xmlrpc.client.ServerProxy(f'http://127.0.0.1:{node.emulator.rpc_port}')
    err, *q = rpc.GetActualJointPosDegree(1)
    assert err == 0
    scene = node.world.us_scene()
    target = start_T_world(get('pose3'), scene.lumen_centre_m, scene.surface_z_m)
    tcp = Fr5Kinematics(node.world.tool_T_flange()).fk_tcp(q)
    np.testing.assert_allclose(tcp[:3, 3], target[:3, 3], atol=3e-4)
    assert node.world.truth()['syringe_volume_ml'] == pytest.approx(60.0)


@pytest.mark.parametrize(('overrides', 'name'), [
    ({'scene': 'moon'}, 'scene'),
    ({'syringe_schedule': 'no_such.yaml'}, 'syringe_schedule'),
    ({'state_period_ms': 0}, 'state_period_ms'),
    ({'scene': 'bladder_phantom', 'start_pose': 'pose9'}, 'start_pose'),
    ({'start_pose': 'pose1'}, 'start_pose'),          # the force bench has no lumen
])
def test_bad_configuration_names_the_parameter(rclpy_context, overrides, name):
    with pytest.raises(ConfigError, match=f"parameter '{name}'"):
        make(**overrides)


def test_bad_syringe_file_names_the_parameter(rclpy_context, tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('syringe:\n  events:\n    - {t_s: 1.0}\n')
    with pytest.raises(ConfigError, match="parameter 'syringe_schedule'.*malformed"):
        make(syringe_schedule=str(bad))
