"""``operator_console --bag BAG --rrd OUT.rrd``: a recorded session as a rerun recording.

Any bag of this project (the live graph's ``bag_recorder``, a lockstep episode, a Sonologger
session) or any rosbag2 MCAP with these topics: every message the console shows goes through the
same :class:`~operator_console.scene.Scene` as on the live graph, on the bag's own stamps. No
graph is started (the messages are deserialized with rclpy's CDR reader, nothing else of ROS).
A truncated bag is read as far as it is valid, and the summary says so. Prints a JSON summary
on stdout: what was logged, by kind, and the messages dropped.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import rerun as rr

from operator_console.scene import Scene, blueprint
from operator_console.topics import TOPICS, MessageError, relative, show
from rus_bag import BagError, BagReader


def bag_to_rrd(bag: str | Path, rrd: str | Path, *, name: str = 'operator_console') -> dict:
    """Write ``rrd`` from ``bag``; the summary (counts, dropped, truncated)."""
    rec = rr.RecordingStream(name, recording_id=str(Path(bag).resolve()))
    rec.set_log_time_enabled(False)        # the bag's stamps only: the same bag, the same .rrd
    rec.save(str(rrd), default_blueprint=blueprint())
    scene = Scene(rec)
    reader = BagReader(bag)
    dropped: dict[str, int] = {}
    first_error: dict[str, str] = {}
    for m in reader.messages([f'/{t}' for t in TOPICS]):
        try:
            show(scene, m.topic, m.message())
        except (MessageError, BagError, ValueError, TypeError) as exc:
            t = relative(m.topic)
            dropped[t] = dropped.get(t, 0) + 1
            first_error.setdefault(t, str(exc))
    rec.flush()
    rec.disconnect()
    report = reader.report
    c = scene.counts
    return {'bag': str(bag), 'rrd': str(rrd), 'images': c.images, 'masks': c.masks,
            'features': c.features, 'dimc': c.dimc, 'force': c.force, 'safety': c.safety,
            'robot': c.robot, 'poses': c.poses, 'imu': c.imu,
            'mode_changes': [[t, m] for t, m in c.mode_changes],
            'level_changes': [[t, m] for t, m in c.level_changes],
            'last_dx': None if c.last_dx != c.last_dx else c.last_dx,
            'dropped': dropped, 'first_error': first_error,
            'truncated': report.truncated, 'read_error': report.error}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='operator_console --bag',
                                 description='Write the .rrd of a recorded session.')
    ap.add_argument('--bag', required=True, help='bag directory or .mcap file')
    ap.add_argument('--rrd', help='output .rrd (default: next to the bag, BAG.rrd)')
    args = ap.parse_args(argv)
    bag = Path(args.bag)
    rrd = Path(args.rrd) if args.rrd else bag.with_suffix('.rrd') if bag.suffix == '.mcap' \
        else bag.parent / f'{bag.name}.rrd'
    try:
        summary = bag_to_rrd(bag, rrd)
    except BagError as exc:
        print(f'operator_console: {exc}', file=sys.stderr)
        return 1
    print(json.dumps(summary, indent=1))
    return 0
