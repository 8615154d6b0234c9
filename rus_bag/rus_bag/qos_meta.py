"""QoS profiles as bags store them, and the profiles the recorder and the player choose.

A channel's ``offered_qos_profiles`` metadata is a YAML list with one entry per publisher seen
while recording, in rosbag2's version 9 form (lower-case policy names, durations as
``{sec, nsec}``), so ``ros2 bag`` and rosbags read it. ``metadata.yaml`` holds the same list.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import yaml
from rclpy.duration import Duration
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    LivelinessPolicy,
    QoSProfile,
    ReliabilityPolicy,
)

# rmw's "infinite": a duration this long (or 0, "unspecified") means no limit.
INFINITE_NS = 9223372036854775807
RECORD_DEPTH = 100
PLAYBACK_DEPTH = 100

_POLICIES: dict[str, Any] = {
    'history': HistoryPolicy, 'reliability': ReliabilityPolicy,
    'durability': DurabilityPolicy, 'liveliness': LivelinessPolicy}
_DURATIONS = ('deadline', 'lifespan', 'liveliness_lease_duration')


def _finite_ns(d: Duration) -> int | None:
    ns = d.nanoseconds
    return None if ns <= 0 or ns >= INFINITE_NS else ns


def profile_to_dict(p: QoSProfile) -> dict[str, Any]:
    """One offered profile in rosbag2's metadata version 9 form."""
    out: dict[str, Any] = {'history': p.history.name.lower(), 'depth': int(p.depth),
                           'reliability': p.reliability.name.lower(),
                           'durability': p.durability.name.lower()}
    for key in _DURATIONS:
        ns = _finite_ns(getattr(p, key))
        ns = INFINITE_NS if ns is None else ns
        out[key] = {'sec': ns // 1_000_000_000, 'nsec': ns % 1_000_000_000}
    out['liveliness'] = p.liveliness.name.lower()
    out['avoid_ros_namespace_conventions'] = bool(p.avoid_ros_namespace_conventions)
    return out


def _policy(kind: Any, value: Any) -> Any:
    if isinstance(value, int):
        return kind(value)
    return kind[str(value).upper()]


def dict_to_profile(d: dict[str, Any]) -> QoSProfile:
    """The inverse of :func:`profile_to_dict`; also reads the integer enums of version 8."""
    kwargs: dict[str, Any] = {'depth': int(d.get('depth', 0) or 0)}
    for key, kind in _POLICIES.items():
        if key in d:
            kwargs[key] = _policy(kind, d[key])
    for key in _DURATIONS:
        v = d.get(key)
        if isinstance(v, dict):
            ns = int(v.get('sec', 0)) * 1_000_000_000 + int(v.get('nsec', 0))
            if 0 < ns < INFINITE_NS:
                kwargs[key] = Duration(nanoseconds=ns)
    kwargs['avoid_ros_namespace_conventions'] = bool(d.get('avoid_ros_namespace_conventions'))
    if kwargs.get('history') in (None, HistoryPolicy.UNKNOWN, HistoryPolicy.SYSTEM_DEFAULT):
        kwargs['history'] = HistoryPolicy.KEEP_LAST
    kwargs['depth'] = max(kwargs['depth'], 1)
    return QoSProfile(**kwargs)


def dump_profiles(profiles: Iterable[QoSProfile]) -> list[dict[str, Any]]:
    return [profile_to_dict(p) for p in profiles]


def dump_profiles_yaml(profiles: Iterable[QoSProfile]) -> str:
    dicts = dump_profiles(profiles)
    return yaml.safe_dump(dicts, default_flow_style=False, sort_keys=False).strip() if dicts \
        else ''


def load_profiles(value: str | list | None) -> list[QoSProfile]:
    """Profiles from channel metadata (YAML text) or ``metadata.yaml`` (a list). Anything that
    does not parse gives no profiles: playback then falls back to its defaults."""
    try:
        items = yaml.safe_load(value) if isinstance(value, str) else value
        return [dict_to_profile(d) for d in items or []]
    except (yaml.YAMLError, KeyError, ValueError, TypeError, AttributeError):
        return []


def recording_qos(offered: list[QoSProfile], depth: int = RECORD_DEPTH) -> QoSProfile:
    """The subscription that receives from every publisher in ``offered`` (rosbag2's rule):
    reliable only if they all are (best effort matches both, and never slows a sensor stream
    down), transient local only if they all are (so latched state recorded late is still
    delivered), no deadline or liveliness request (those would refuse some publishers)."""
    reliable = bool(offered) and all(
        p.reliability == ReliabilityPolicy.RELIABLE for p in offered)
    latched = bool(offered) and all(
        p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in offered)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def playback_qos(offered: list[QoSProfile], *, latched: bool = False,
                 depth: int = PLAYBACK_DEPTH) -> QoSProfile:
    """The publisher that replays a topic recorded from ``offered``.

    Reliable always: a reliable publisher matches reliable and best-effort subscribers alike.
    Transient local when every recorded publisher offered it, or when ``latched`` says the topic
    is latched state, with the recorded depth. The recorded deadline and liveliness lease are
    offered again where all publishers agreed on one, because a subscriber that requests a
    deadline (the supervisor's command inputs) matches no publisher that offers none. Liveliness
    stays automatic (the project's publishers all use it).
    """
    transient = latched or (bool(offered) and all(
        p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in offered))
    kwargs: dict[str, Any] = {}
    for key in ('deadline', 'liveliness_lease_duration'):
        values = {_finite_ns(getattr(p, key)) for p in offered}
        if len(values) == 1 and (ns := values.pop()) is not None:
            kwargs[key] = Duration(nanoseconds=ns)
    if transient:
        depth = max([1, *(p.depth for p in offered)])
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if transient else DurabilityPolicy.VOLATILE,
        **kwargs)
