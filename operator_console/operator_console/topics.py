"""The graph's topics the console shows, and how each message becomes a :class:`Scene` call.

Pure: the adapters read a message's fields by name (rclpy messages and deserialized bag
messages alike) and import no ROS. Names are relative, as the nodes publish them; a bag's
absolute names (``/us/features``) match after the leading ``/``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from operator_console.scene import Scene


class MessageError(ValueError):
    """A message the console cannot show (counted and dropped by the caller)."""


def stamp_ns(msg: Any) -> int:
    s = msg.header.stamp
    return int(s.sec) * 1_000_000_000 + int(s.nanosec)


def image_pixels(msg: Any) -> np.ndarray:
    """A mono8 sensor_msgs/Image as an (height, width) uint8 array."""
    if msg.encoding not in ('mono8', '8UC1'):
        raise MessageError(f'image encoding {msg.encoding!r} (the console shows mono8)')
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    data = np.frombuffer(bytes(msg.data), dtype=np.uint8)
    if step < w or data.size < h * step:
        raise MessageError(f'image {w}x{h} step {step} with {data.size} bytes')
    return data[:h * step].reshape(h, step)[:, :w]


def _sector(scene: Scene, msg: Any) -> None:
    scene.on_image(stamp_ns(msg), image_pixels(msg), 'sector')


def _polar(scene: Scene, msg: Any) -> None:
    scene.on_image(stamp_ns(msg), image_pixels(msg), 'polar')


def _mask(scene: Scene, msg: Any) -> None:
    scene.on_mask(stamp_ns(msg), image_pixels(msg))


def _features(scene: Scene, msg: Any) -> None:
    scene.on_features(stamp_ns(msg), float(msg.area), float(msg.dx),
                      float(msg.largest_component_fraction), bool(msg.valid),
                      str(msg.gate_reason))


def _dimc(scene: Scene, msg: Any) -> None:
    scene.on_dimc(stamp_ns(msg), int(msg.mode), int(msg.find_pass), str(msg.axis),
                  str(msg.reason), bool(msg.task_view), float(msg.best_area),
                  float(msg.cumulative_correction))


def _force(scene: Scene, msg: Any) -> None:
    scene.on_force(stamp_ns(msg), float(msg.force_norm_n), float(msg.force_target_n),
                   bool(msg.enabled))


def _safety(scene: Scene, msg: Any) -> None:
    scene.on_safety(stamp_ns(msg), int(msg.level), str(msg.reason), float(msg.force_norm_n),
                    float(msg.warn_force_n), float(msg.retreat_force_n))


def _robot(scene: Scene, msg: Any) -> None:
    scene.on_robot(stamp_ns(msg), bool(msg.connected), bool(msg.enabled), bool(msg.estop),
                   int(msg.main_code), int(msg.sub_code), float(msg.link_age_s),
                   bool(msg.servo_active))


def _pose(scene: Scene, msg: Any) -> None:
    p, q = msg.pose.position, msg.pose.orientation
    scene.on_pose(stamp_ns(msg), (float(p.x), float(p.y), float(p.z)),
                  (float(q.x), float(q.y), float(q.z), float(q.w)))


def _imu(scene: Scene, msg: Any) -> None:
    q, w = msg.orientation, msg.angular_velocity
    scene.on_imu(stamp_ns(msg), (float(q.x), float(q.y), float(q.z), float(q.w)),
                 (float(w.x), float(w.y), float(w.z)))


# topic -> (message type, QoS data class in rus_common.qos, adapter)
TOPICS: dict[str, tuple[str, str, Callable[[Scene, Any], None]]] = {
    'us/image_sector': ('sensor_msgs/msg/Image', 'sensor', _sector),
    'us/image_raw': ('sensor_msgs/msg/Image', 'sensor', _polar),
    'us/mask': ('sensor_msgs/msg/Image', 'sensor', _mask),
    'us/features': ('rus_interfaces/msg/ImageFeatures', 'sensor', _features),
    'dimc/state': ('rus_interfaces/msg/DimcState', 'state_stream', _dimc),
    'force/state': ('rus_interfaces/msg/ForceState', 'state_stream', _force),
    'safety/state': ('rus_interfaces/msg/SafetyState', 'latched_state', _safety),
    'fr5/status': ('rus_interfaces/msg/RobotStatus', 'state_stream', _robot),
    'fr5/tcp_pose': ('geometry_msgs/msg/PoseStamped', 'sensor', _pose),
    'sonologger/imu': ('sensor_msgs/msg/Imu', 'sensor', _imu),
}


def relative(topic: str) -> str:
    return topic.lstrip('/')


def show(scene: Scene, topic: str, msg: Any) -> bool:
    """Feed one message to the scene; False when the topic is not one the console shows.
    Raises :class:`MessageError` for a message it cannot show."""
    entry = TOPICS.get(relative(topic))
    if entry is None:
        return False
    try:
        entry[2](scene, msg)
    except (AttributeError, TypeError) as exc:
        raise MessageError(f'{topic}: {exc}') from None
    return True
