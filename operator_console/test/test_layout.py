"""The Foxglove layout shipped with the console names only topics the console serves, and only
fields their messages have."""

from __future__ import annotations

import json
import re
from pathlib import Path

from operator_console.topics import TOPICS
from rus_bag.msgdefs import msg_text

LAYOUT = Path(__file__).resolve().parents[1] / 'layouts' / 'foxglove.json'


def fields(msgtype: str) -> set[str]:
    out = set()
    for line in msg_text(msgtype).splitlines():
        line = line.split('#')[0].strip()
        if line and '=' not in line.split()[1 if len(line.split()) > 1 else 0]:
            out.add(line.split()[1])
    return out


def test_every_panel_reads_a_served_topic_and_an_existing_field():
    layout = json.loads(LAYOUT.read_text())
    refs = re.findall(r'"(?:value|topicPath|imageTopic)": "(/[^"]+)"', LAYOUT.read_text())
    assert len(refs) >= 10
    for ref in refs:
        topic, _, field = ref.lstrip('/').partition('.')
        assert topic in TOPICS, ref
        if field:
            assert field in fields(TOPICS[topic][0]), ref
    panels = set(layout['configById'])

    def leaves(node):
        if isinstance(node, str):
            return {node}
        return leaves(node['first']) | leaves(node['second'])
    assert leaves(layout['layout']) == panels
