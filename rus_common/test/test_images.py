"""mono8_image: the one builder of mono8 Images."""

from __future__ import annotations

import numpy as np
import pytest
from builtin_interfaces.msg import Time

from rus_common.images import mono8_image


def test_rows_columns_and_bytes_round_trip():
    a = np.arange(12, dtype=np.uint8).reshape(3, 4)
    m = mono8_image(a[:, ::-1], Time(sec=7, nanosec=9), 'probe')      # a strided view
    assert (m.height, m.width, m.step, m.encoding, m.is_bigendian) == (3, 4, 4, 'mono8', 0)
    assert (m.header.stamp.sec, m.header.stamp.nanosec, m.header.frame_id) == (7, 9, 'probe')
    back = np.frombuffer(bytes(m.data), np.uint8).reshape(3, 4)
    assert np.array_equal(back, a[:, ::-1])


@pytest.mark.parametrize('bad', [np.zeros((2, 2), np.float32), np.zeros((2, 2, 3), np.uint8),
                                 np.zeros(4, np.uint8)])
def test_anything_but_2d_uint8_is_refused(bad):
    with pytest.raises(ValueError, match='mono8_image'):
        mono8_image(bad, Time(), '')
