"""The one way the graph builds a mono8 ``sensor_msgs/Image`` from a 2-D uint8 array."""

from __future__ import annotations

import numpy as np
from sensor_msgs.msg import Image


def mono8_image(array: np.ndarray, stamp, frame_id: str) -> Image:
    """A (rows, cols) uint8 array as a mono8 Image (row-major, no padding); ``stamp`` is a
    ``builtin_interfaces/Time``. ``ValueError`` for anything but a 2-D uint8 array."""
    a = np.ascontiguousarray(array)
    if a.ndim != 2 or a.dtype != np.uint8:
        raise ValueError(f'mono8_image: expected a 2-D uint8 array, got {a.dtype} {a.shape}')
    msg = Image(height=a.shape[0], width=a.shape[1], encoding='mono8', is_bigendian=0,
                step=a.shape[1], data=a.tobytes())
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    return msg
