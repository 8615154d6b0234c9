"""The rosbag2 directory layout: ``<dir>/metadata.yaml`` beside ``<dir>/<dirname>_0.mcap``.

``metadata.yaml`` is rosbag2's version 9 file (what ``ros2 bag info`` and rosbags' ``Reader``
open); this library's reader never needs it, it reads the MCAP files themselves.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from rus_bag.errors import BagError

METADATA_FILE = 'metadata.yaml'
METADATA_VERSION = 9
ROS_DISTRO = 'jazzy'
COMPRESSIONS = ('zstd', 'lz4', 'none')   # chunk compressions the writer offers
USER_METADATA = 'rus_bag'          # name of the MCAP metadata record of the writer's user pairs


def normalize_topic(topic: str) -> str:
    """Bags store absolute topic names, as ``ros2 bag record`` does: ``us/mask`` -> ``/us/mask``."""
    if not topic or not isinstance(topic, str):
        raise BagError(f'not a topic name: {topic!r}')
    return topic if topic.startswith('/') else '/' + topic


def mcap_name(bag_dir: Path) -> str:
    return f'{bag_dir.name}_0.mcap'


def bag_files(path: str | os.PathLike) -> list[Path]:
    """The MCAP files of a bag: ``path`` itself if it is a file, else the files ``metadata.yaml``
    lists (those that exist), else every ``*.mcap`` in the directory. :class:`BagError` if there
    is none."""
    p = Path(path)
    if p.is_file():
        return [p]
    if not p.exists():
        raise BagError(f'{p}: no such bag (neither a directory nor an .mcap file)')
    if not p.is_dir():
        raise BagError(f'{p}: not a bag directory or .mcap file')
    files: list[Path] = []
    meta = p / METADATA_FILE
    if meta.is_file():
        try:
            info = yaml.safe_load(meta.read_text(encoding='utf-8'))
            rel = info['rosbag2_bagfile_information']['relative_file_paths']
            files = [p / Path(r).name for r in rel if (p / Path(r).name).is_file()]
        except (OSError, yaml.YAMLError, KeyError, TypeError):
            files = []
    if not files:
        files = sorted(p.glob('*.mcap'))
    if not files:
        raise BagError(f'{p}: no .mcap file in the bag directory')
    return files


@dataclass
class TopicRecord:
    """What ``metadata.yaml`` says about one topic."""

    name: str
    msgtype: str
    type_hash: str = ''
    offered_qos: list[dict[str, Any]] = field(default_factory=list)
    count: int = 0


def metadata_document(files: list[str], topics: list[TopicRecord], start_ns: int | None,
                      end_ns: int | None, custom: dict[str, str]) -> dict[str, Any]:
    count = sum(t.count for t in topics)
    start = start_ns if start_ns is not None else 0
    duration = max(0, (end_ns or 0) - start) if start_ns is not None else 0
    return {'rosbag2_bagfile_information': {
        'version': METADATA_VERSION,
        'storage_identifier': 'mcap',
        'duration': {'nanoseconds': duration},
        'starting_time': {'nanoseconds_since_epoch': start},
        'message_count': count,
        'topics_with_message_count': [
            {'topic_metadata': {'name': t.name, 'type': t.msgtype,
                                'serialization_format': 'cdr',
                                'offered_qos_profiles': t.offered_qos,
                                'type_description_hash': t.type_hash},
             'message_count': t.count} for t in topics],
        'compression_format': '',
        'compression_mode': '',
        'relative_file_paths': list(files),
        'files': [{'path': f, 'starting_time': {'nanoseconds_since_epoch': start},
                   'duration': {'nanoseconds': duration}, 'message_count': count}
                  for f in files],
        'custom_data': dict(custom),
        'ros_distro': ROS_DISTRO,
    }}


def write_metadata_yaml(bag_dir: Path, document: dict[str, Any]) -> None:
    """Replace ``metadata.yaml`` atomically (a reader never sees half a file)."""
    tmp = bag_dir / (METADATA_FILE + '.tmp')
    tmp.write_text(yaml.safe_dump(document, default_flow_style=False, sort_keys=False),
                   encoding='utf-8')
    os.replace(tmp, bag_dir / METADATA_FILE)
