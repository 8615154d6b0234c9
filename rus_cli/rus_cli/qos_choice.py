"""The QoS a subscription of ``topic echo`` / ``topic hz`` asks for (no ROS).

DDS matches a subscription with a publisher only when the publisher offers at least what the
subscription requests: a reliable request misses a best-effort publisher, a transient-local
request misses a volatile one. So the subscription asks reliable only if every publisher offers
it, and transient local (the last latched sample, e.g. ``safety/state``) only if every publisher
keeps it. With no publisher known yet it asks for the least (best effort, volatile), which
matches whatever comes. Policies are named by rclpy's lower-case enum names.
"""

from __future__ import annotations

from collections.abc import Iterable

RELIABILITIES = ('reliable', 'best_effort')
DURABILITIES = ('transient_local', 'volatile')


def compatible(offered: Iterable[tuple[str, str]]) -> tuple[str, str]:
    """``(reliability, durability)`` that matches every ``(reliability, durability)`` offered."""
    offered = list(offered)
    if not offered:
        return 'best_effort', 'volatile'
    reliability = 'reliable' if all(r == 'reliable' for r, _ in offered) else 'best_effort'
    durability = ('transient_local' if all(d == 'transient_local' for _, d in offered)
                  else 'volatile')
    return reliability, durability


def choose(offered: Iterable[tuple[str, str]], reliability: str | None = None,
           durability: str | None = None) -> tuple[str, str]:
    """:func:`compatible`, with the user's ``--qos-reliability`` / ``--qos-durability`` first."""
    auto_rel, auto_dur = compatible(offered)
    return reliability or auto_rel, durability or auto_dur
