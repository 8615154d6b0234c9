"""The one exception the bag library raises."""

from __future__ import annotations


class BagError(Exception):
    """A path is not a readable bag, or a bag cannot be written as asked. The message names the
    path (or the message type) at fault."""
