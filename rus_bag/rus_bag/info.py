"""bag_info / ``rus_bag_info``: what a bag holds, like ``ros2 bag info``, and whether it is intact.

    rus_bag_info bags/session_001            # human-readable
    rus_bag_info bags/session_001 --json     # the bag_info() dict as JSON

Every message is read the way the player reads it (each chunk decompressed and checked against
its CRC), so the counts are the messages a reader gets, not what the summary claims: a damaged
chunk is skipped, counted and named, and the summary's count is shown beside the readable one.

Exit codes: 0 the bag is intact; 1 the path is not a bag (missing, no ``.mcap`` file, not MCAP);
3 the bag is damaged or truncated (a chunk failed its CRC, size or decompression check, a record
did not parse, a file has no footer): what could be read is printed all the same.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from typing import Any

from rus_bag.errors import BagError
from rus_bag.reader import BagReader

EXIT_UNREADABLE = 1
EXIT_DAMAGED = 3
PROBLEMS_SHOWN = 10                    # the human-readable report's list; --json has them all


def bag_info(path: str | os.PathLike) -> dict[str, Any]:
    """``{'path', 'files', 'size_bytes', 'topics': {topic: {'type', 'count'}}, 'message_count',
    'summary_message_count', 'start_ns', 'end_ns', 'duration_ns', 'duration_s', 'chunks',
    'corrupt_chunks', 'truncated', 'intact', 'damaged', 'error', 'metadata'}``.

    Counts are the messages :meth:`BagReader.messages` yields (what ``bag_player`` plays);
    ``summary_message_count`` is what the writer's statistics record says (``None`` without
    one). ``truncated``: a file has no valid footer; ``intact``: nothing is damaged, skipped or
    truncated; ``damaged``: one line per problem. Times are log times of the readable messages
    in integer ns (``None`` when there is none)."""
    reader = BagReader(path)
    topics: dict[str, dict[str, Any]] = {}
    for scan in reader.scans:
        for c in scan.channels.values():
            topics.setdefault(c.topic, {'type': c.msgtype, 'count': 0})
    start = end = None
    for m in reader.messages():
        entry = topics.setdefault(m.topic, {'type': m.msgtype, 'count': 0})
        entry['count'] += 1
        start = m.log_time_ns if start is None else min(start, m.log_time_ns)
        end = m.log_time_ns if end is None else max(end, m.log_time_ns)
    report = reader.report
    duration = (end - start) if start is not None and end is not None else 0
    return {
        'path': str(reader.path),
        'files': [str(p) for p in reader.files],
        'size_bytes': sum(p.stat().st_size for p in reader.files),
        'topics': dict(sorted(topics.items())),
        'message_count': report.messages,
        'summary_message_count': reader.summary_message_count,
        'start_ns': start,
        'end_ns': end,
        'duration_ns': duration,
        'duration_s': duration / 1e9,
        'chunks': reader.chunk_count,
        'corrupt_chunks': report.corrupt_chunks,
        'truncated': reader.truncated,
        'intact': report.intact,
        'damaged': list(report.problems),
        'error': report.error,
        'metadata': reader.metadata,
    }


def format_info(info: dict[str, Any]) -> str:
    count, claimed = info['message_count'], info['summary_message_count']
    messages = f'{count}'
    if claimed is not None and claimed != count:
        messages += f' of {claimed} readable ({claimed} written, by the statistics record)'
    lines = [f"Files:        {', '.join(info['files'])}",
             f"Size:         {info['size_bytes'] / 1e6:.3f} MB",
             f"Duration:     {info['duration_s']:.3f} s",
             f"Start:        {info['start_ns']} ns",
             f"End:          {info['end_ns']} ns",
             f'Messages:     {messages}']
    if info['truncated']:
        lines.append('Truncated:    yes: a file has no valid footer (its writer did not close '
                     'it, or it was cut)')
    if info['corrupt_chunks']:
        lines.append(f"Damaged:      {info['corrupt_chunks']} of {info['chunks']} chunks "
                     'skipped: they failed their CRC, size or decompression check (or a '
                     'damaged record header hid them)')
    if info['damaged']:
        shown = info['damaged'][:PROBLEMS_SHOWN]
        lines.append(f"Problems:     {len(info['damaged'])}")
        lines += [f'  {p}' for p in shown]
        if len(info['damaged']) > len(shown):
            lines.append(f'  ... and {len(info["damaged"]) - len(shown)} more (--json lists '
                         'every one)')
    width = max([len(t) for t in info['topics']] + [5])
    lines.append(f"Topics:       {len(info['topics'])}")
    for topic, t in info['topics'].items():
        lines.append(f"  {topic:<{width}}  {t['count']:>9}  {t['type']}")
    for key, value in info['metadata'].items():
        lines.append(f'Metadata:     {key} = {value}')
    return '\n'.join(lines)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        prog='rus_bag_info', description=__doc__.splitlines()[0],
        epilog='exit codes: 0 intact, 1 not a bag, 3 damaged or truncated (what could be read '
               'is printed)')
    parser.add_argument('bag', help='bag directory or .mcap file')
    parser.add_argument('--json', action='store_true', help='print the bag_info() dict as JSON')
    args = parser.parse_args(argv)
    try:
        info = bag_info(args.bag)
    except BagError as exc:
        print(f'rus_bag_info: {exc}', file=sys.stderr)
        sys.exit(EXIT_UNREADABLE)
    print(json.dumps(info, indent=2) if args.json else format_info(info))
    if not info['intact']:
        chunks = (f", {info['corrupt_chunks']} of {info['chunks']} chunks skipped"
                  if info['corrupt_chunks'] else '')
        print(f"rus_bag_info: {args.bag}: not intact: {info['message_count']} messages "
              f'readable{chunks}', file=sys.stderr)
        sys.exit(EXIT_DAMAGED)


if __name__ == '__main__':
    main()
