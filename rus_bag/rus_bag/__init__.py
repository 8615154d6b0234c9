"""rus_bag: the project's MCAP bags (ROS 2 CDR, rosbag2 directory layout).

    from rus_bag import BagWriter, read_bag, BagReader, BagMessage, ReadReport, BagError

A bag is ``<dir>/metadata.yaml`` + ``<dir>/<dirname>_0.mcap``; ``ros2 bag``, rosbags and
Foxglove open it. See ``rus_bag/README.md``.
"""

from typing import Any

from rus_bag.errors import BagError
from rus_bag.info import bag_info
from rus_bag.reader import BagMessage, BagReader, ReadReport, read_bag

__all__ = ['BagError', 'BagMessage', 'BagReader', 'BagWriter', 'ReadReport', 'bag_info',
           'read_bag']


def __getattr__(name: str) -> Any:
    # The writer serializes rclpy messages; reading needs no ROS, so it is imported on use.
    if name == 'BagWriter':
        from rus_bag.writer import BagWriter
        return BagWriter
    raise AttributeError(f'module {__name__!r} has no attribute {name!r}')
