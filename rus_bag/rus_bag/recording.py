"""Which discovered topics the recorder takes, ROS-free."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from fnmatch import fnmatchcase


def is_hidden(topic: str) -> bool:
    """ROS hides names with a component starting with ``_`` (``/_internal/x``)."""
    return any(part.startswith('_') for part in topic.split('/') if part)


class TopicSelector:
    """``include`` empty: every topic that is not hidden or excluded. Else exactly the listed
    topics (fnmatch patterns allowed) less the excluded ones. Names are resolved with
    ``resolve`` (the node's ``resolve_topic_name``: relative names join its namespace)."""

    def __init__(self, include: Iterable[str], exclude: Iterable[str],
                 resolve: Callable[[str], str] = lambda n: n if n.startswith('/') else '/' + n
                 ) -> None:
        self.include = [resolve(t) for t in include]
        self.exclude = [resolve(t) for t in exclude]

    @property
    def record_all(self) -> bool:
        return not self.include

    def wants(self, topic: str) -> bool:
        if any(fnmatchcase(topic, pattern) for pattern in self.exclude):
            return False
        if self.record_all:
            return not is_hidden(topic)
        return any(fnmatchcase(topic, pattern) for pattern in self.include)

    def missing(self, recorded: Iterable[str]) -> list[str]:
        """Listed topics (not patterns) that are not recorded yet."""
        done = set(recorded)
        return [t for t in self.include if t not in done and not any(c in t for c in '*?[')
                and self.wants(t)]
