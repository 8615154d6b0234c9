"""Perception in the live graph: phantom_sim's frames -> us_perception over DDS, as processes.

1. The probe is brought onto the simulated bladder phantom by the force loop (phantom_sim,
   fr5_bridge, safety_supervisor, force_admittance, us_perception). Every frame on us/image_raw
   gets a us/features message with the frame's own stamp, and once in contact the features agree
   with the simulator's exact mask (sim/us_mask, same stamp; read here by the test only).
2. The F* search (sim_fstar stack, three levels) steps the admittance set point, writes its
   curve and exits 0 with an F*. The admittance runs at a third of its damping (B_z 1496 N s/m,
   a 4 s time constant on the 0.374 N/mm phantom instead of 12 s), so each level settles in a
   third of the time: the search waits for the settle band whatever the loop's speed.
"""

from __future__ import annotations

import csv
import subprocess
import threading
import time

import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import Image

from experiments.live import free_port_overrides
from rus_common import qos
from rus_interfaces.msg import ImageFeatures
from us_perception.features import FeatureExtractor, GateParams
from us_perception.geometry import ScanConverter

pytestmark = pytest.mark.graph
CONTACT_STACK = ['phantom_sim_bladder', 'fr5_bridge', 'safety_supervisor', 'force_admittance',
                 'us_perception']


def _ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


class Listener:
    """Records us/image_raw stamps, us/features and sim/us_mask by stamp, in a spin thread."""

    def __init__(self) -> None:
        self.node = rclpy.create_node('perception_graph_test')
        self.lock = threading.Lock()
        self.frames: list[int] = []
        self.features: dict[int, ImageFeatures] = {}
        self.truth: dict[int, np.ndarray] = {}
        self.node.create_subscription(Image, 'us/image_raw', self._on_frame, qos.sensor())
        self.node.create_subscription(ImageFeatures, 'us/features', self._on_features,
                                      qos.state_stream())
        self.node.create_subscription(Image, 'sim/us_mask', self._on_truth, qos.sensor())
        self.ex = SingleThreadedExecutor()
        self.ex.add_node(self.node)
        self.thread = threading.Thread(target=self.ex.spin, daemon=True)
        self.thread.start()

    def _on_frame(self, msg: Image) -> None:
        with self.lock:
            self.frames.append(_ns(msg.header.stamp))

    def _on_features(self, msg: ImageFeatures) -> None:
        with self.lock:
            self.features[_ns(msg.header.stamp)] = msg

    def _on_truth(self, msg: Image) -> None:
        m = np.frombuffer(msg.data, np.uint8).reshape(msg.height, msg.width)
        with self.lock:
            self.truth[_ns(msg.header.stamp)] = (m > 0).astype(np.uint8)

    def close(self) -> None:
        self.ex.shutdown(timeout_sec=1.0)
        self.node.destroy_node()


@pytest.mark.timeout(300)
def test_every_frame_gets_features_with_its_stamp_and_they_match_the_truth(start_stack,
                                                                           rclpy_context):
    stack = start_stack(*CONTACT_STACK, *free_port_overrides('phantom_sim_bladder'))
    listener = Listener()
    try:
        end = time.monotonic() + 150.0
        valid_run = 0
        while time.monotonic() < end and valid_run < 40:
            assert stack.proc.poll() is None, stack.log('us_perception')[-2000:]
            time.sleep(0.5)
            with listener.lock:
                recent = [listener.features[t] for t in sorted(listener.features)[-40:]]
            valid_run = sum(f.valid for f in recent)
        assert valid_run >= 40, (f'features never became valid: {recent[-3:]}\n'
                                 + stack.log('force_admittance')[-1500:])
        time.sleep(1.0)                              # the last frames' features in flight
        with listener.lock:
            frames = list(listener.frames)
            feats = dict(listener.features)
            truth = dict(listener.truth)
    finally:
        listener.close()
    # Discovery is per pair of nodes: perception may match phantom_sim before or after this test
    # does. From the later of the two first messages on, every frame the test saw (except the
    # last few still in flight) has its features, and every feature has a frame's stamp.
    first = max(min(feats), min(frames))
    frames = [t for t in frames if t >= first]
    assert len(frames) >= 100
    missing = [t for t in frames[:-3] if t not in feats]
    assert not missing, f'{len(missing)} of {len(frames)} frames without features'
    invented = {t for t in feats if t >= first} - set(frames) - set(truth)
    assert not invented, f'{len(invented)} feature stamps match no frame'
    conv = ScanConverter()
    fx = FeatureExtractor(conv.sector, conv.geometry.edge_band(2), GateParams())
    checked = 0
    for t, f in feats.items():
        if not f.valid or t not in truth:
            continue
        gt = fx.extract(conv.convert_mask(truth[t]), 1.0, True)
        assert abs(f.dx - gt.dx) <= 0.01, (f, gt)
        assert abs(f.area - gt.area) <= 0.10 * gt.area, (f, gt)
        checked += 1
    assert checked >= 30


@pytest.mark.timeout(420)
def test_fstar_search_in_simulation_reports_a_curve_and_an_fstar(start_stack, tmp_path):
    out = tmp_path / 'fstar'
    overrides = ['force_min_n:=1.0', 'force_max_n:=3.0', 'force_step_n:=1.0', 'measure_s:=2.0',
                 'settle_band_n:=0.08', f'output_dir:={out}']
    stack = start_stack('--stack', 'sim_fstar', '--until', 'fstar_search',
                        *[a for o in overrides for a in ('-p', f'fstar_search:{o}')],
                        '-p', 'force_admittance:damping_n_s_per_m:=1496.0',
                        *free_port_overrides('phantom_sim_bladder'))
    try:
        code = stack.proc.wait(timeout=380)
    except subprocess.TimeoutExpired:
        pytest.fail('the F* search did not finish:\n' + stack.log('fstar_search')[-3000:])
    log = stack.log('fstar_search')
    assert code == 0, log[-3000:] + stack.log('force_admittance')[-1000:]
    with open(out / 'fstar.csv', encoding='utf-8') as f:
        rows = list(csv.DictReader(f))
    assert [float(r['force_target_n']) for r in rows] == [1.0, 2.0, 3.0]
    q = [float(r['quality_mean']) for r in rows]
    assert q[0] < q[1] <= q[2] + 0.01                 # quality rises with force and saturates
    for r in rows:
        assert abs(float(r['force_mean_n']) - float(r['force_target_n'])) < 0.15
        assert int(r['frames']) >= 15 and float(r['pass_fraction']) == 1.0
    assert 'F* = ' in log and (out / 'fstar.png').stat().st_size > 1000
