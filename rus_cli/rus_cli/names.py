"""Graph names as ros2cli treats them (no ROS): absolute names, hidden names."""

from __future__ import annotations


def absolute(name: str) -> str:
    """``force_admittance`` -> ``/force_admittance``; an absolute name stays as it is."""
    name = name.strip()
    if len(name) > 1:
        name = name.rstrip('/')
    return name if name.startswith('/') else '/' + name


def full_node_name(namespace: str, name: str) -> str:
    """``('/', 'n')`` -> ``/n``; ``('/arm', 'n')`` -> ``/arm/n``."""
    return namespace.rstrip('/') + '/' + name


def is_hidden(name: str) -> bool:
    """A name with a token starting ``_`` is hidden (rus2's own node, ``_rus2_<pid>``)."""
    return any(token.startswith('_') for token in name.split('/'))
