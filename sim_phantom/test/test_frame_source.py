"""The simulator's 'sim' frame source, found by the Sonologger driver through its entry-point
group (the driver does not import the simulator), and the driver node running on it."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from rclpy.parameter import Parameter
from sensor_msgs.msg import Image

from rus_common import qos
from rus_common.params import ConfigError
from sim_phantom.ultrasound.frame_source import SimSource
from sonologger_driver.frame_sources import FRAME_SOURCES, SourceConfig, make_source
from sonologger_driver.node import SonologgerDriverNode


def _clock():
    ticks = itertools.count(1000, 100)
    return lambda: next(ticks)


def test_the_driver_finds_the_sim_source_through_its_entry_point() -> None:
    assert 'sim' in FRAME_SOURCES and FRAME_SOURCES['sim'] is SimSource
    assert SimSource.name == 'sim'
    with pytest.raises(ValueError, match='polar'):
        make_source('sim', SourceConfig(layout='sector'))
    with pytest.raises(ValueError, match='seed'):
        make_source('sim', SourceConfig(uri='banana'))


def test_sim_source_gives_polar_frames_of_the_fixed_scene() -> None:
    src = make_source('sim', SourceConfig(uri='seed=3', now_ns=_clock()))
    src.open()
    a, b = src.read(), src.read()
    assert a.image.shape == (512, 128) and a.image.dtype == np.uint8   # rows = samples
    assert not np.array_equal(a.image, b.image)            # fresh speckle per frame
    # The lumen 6 cm deep on the centre beam is dark against the tissue around it.
    depth_row = int(round(0.06 / 0.18 * 511))
    centre = a.image[depth_row - 10:depth_row + 10, 60:68].mean()
    tissue = a.image[40:80, 60:68].mean()
    assert centre < 0.5 * tissue
    again = make_source('sim', SourceConfig(uri='seed=3'))
    again.open()
    assert np.array_equal(again.read().image, a.image)     # deterministic per seed and index


@pytest.mark.parametrize(('overrides', 'name'), [
    ({'frame_source': 'sim', 'frame_source_uri': 'banana'}, 'frame_source_uri'),
    ({'frame_source': 'sim', 'layout': 'sector'}, 'layout')])
def test_bad_sim_source_parameters_stop_the_driver_naming_them(rclpy_context, overrides,
                                                               name: str) -> None:
    with pytest.raises(ConfigError, match=f"'{name}'"):
        SonologgerDriverNode(parameter_overrides=[Parameter(k, value=v)
                                                  for k, v in overrides.items()])


def test_the_driver_publishes_sim_frames(in_process, spin) -> None:
    node, probe, ex = in_process(lambda: SonologgerDriverNode(parameter_overrides=[
        Parameter('transport', value='pty_emulator'), Parameter('frame_source', value='sim'),
        Parameter('frame_rate_hz', value=20.0)]))
    got: list[Image] = []
    probe.create_subscription(Image, 'us/image_raw', got.append, qos.sensor())
    assert spin(ex, lambda: len(got) >= 3, 10.0)
    img = got[-1]
    assert (img.encoding, img.height, img.width, img.header.frame_id) == ('mono8', 512, 128,
                                                                          'probe')
