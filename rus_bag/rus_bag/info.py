"""bag_info / ``rus_bag_info``: what a bag holds, like ``ros2 bag info``.

    rus_bag_info bags/session_001            # human-readable
    rus_bag_info bags/session_001 --json     # the bag_info() dict as JSON

A finished bag is summarised from its statistics record without decompressing anything; a
truncated one is counted message by message (and says so).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from typing import Any

from rus_bag.errors import BagError
from rus_bag.reader import BagReader


def bag_info(path: str | os.PathLike) -> dict[str, Any]:
    """``{'path', 'files', 'size_bytes', 'topics': {topic: {'type', 'count'}}, 'message_count',
    'start_ns', 'end_ns', 'duration_ns', 'duration_s', 'truncated', 'error', 'metadata'}``.
    Times are log times in integer ns (``None`` for a bag without messages)."""
    reader = BagReader(path)
    topics: dict[str, dict[str, Any]] = {}
    for scan in reader.scans:
        for c in scan.channels.values():
            topics.setdefault(c.topic, {'type': c.msgtype, 'count': 0})
    start = end = None
    error = ''
    if not reader.truncated and all(s.statistics is not None for s in reader.scans):
        for scan in reader.scans:
            for cid, n in (scan.statistics or {}).items():
                if cid in scan.channels:
                    topics[scan.channels[cid].topic]['count'] += n
        if sum(t['count'] for t in topics.values()):
            start, end = reader.start_time_ns, reader.end_time_ns
    else:
        for m in reader.messages():
            entry = topics.setdefault(m.topic, {'type': m.msgtype, 'count': 0})
            entry['count'] += 1
            start = m.log_time_ns if start is None else min(start, m.log_time_ns)
            end = m.log_time_ns if end is None else max(end, m.log_time_ns)
        error = reader.report.error
    duration = (end - start) if start is not None and end is not None else 0
    return {
        'path': str(reader.path),
        'files': [str(p) for p in reader.files],
        'size_bytes': sum(p.stat().st_size for p in reader.files),
        'topics': dict(sorted(topics.items())),
        'message_count': sum(t['count'] for t in topics.values()),
        'start_ns': start,
        'end_ns': end,
        'duration_ns': duration,
        'duration_s': duration / 1e9,
        'truncated': reader.truncated,
        'error': error or '; '.join(s.problem for s in reader.scans if s.problem),
        'metadata': reader.metadata,
    }


def format_info(info: dict[str, Any]) -> str:
    lines = [f"Files:        {', '.join(info['files'])}",
             f"Size:         {info['size_bytes'] / 1e6:.3f} MB",
             f"Duration:     {info['duration_s']:.3f} s",
             f"Start:        {info['start_ns']} ns",
             f"End:          {info['end_ns']} ns",
             f"Messages:     {info['message_count']}"]
    if info['truncated']:
        lines.append(f"Truncated:    yes: {info['error']}")
    width = max([len(t) for t in info['topics']] + [5])
    lines.append(f"Topics:       {len(info['topics'])}")
    for topic, t in info['topics'].items():
        lines.append(f"  {topic:<{width}}  {t['count']:>9}  {t['type']}")
    for key, value in info['metadata'].items():
        lines.append(f'Metadata:     {key} = {value}')
    return '\n'.join(lines)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog='rus_bag_info', description=__doc__.splitlines()[0])
    parser.add_argument('bag', help='bag directory or .mcap file')
    parser.add_argument('--json', action='store_true', help='print the bag_info() dict as JSON')
    args = parser.parse_args(argv)
    try:
        info = bag_info(args.bag)
    except BagError as exc:
        print(f'rus_bag_info: {exc}', file=sys.stderr)
        sys.exit(1)
    print(json.dumps(info, indent=2) if args.json else format_info(info))


if __name__ == '__main__':
    main()
