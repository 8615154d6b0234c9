"""Finished sweep episodes, kept so that a seed sweep can stop and go on later.

A 20-seed sweep is 280 episodes of 120 s: hours on one 2-core machine. Each finished episode is
appended to a JSON-lines file (one record per line, flushed and fsynced; by default
``results/blind_test/sweep_episodes.jsonl``, beside the summary it feeds, so it can be committed
and carried to another machine), and a sweep that is killed, paused for another job or split over
several sessions goes on where it stopped: the next ``sweep`` runs only the episodes the file does
not hold, and a ``sweep`` over seeds that are all in the file runs nothing and only summarizes.

A record counts only under the **fingerprint** it was made with: a SHA-256 over every file that
decides an episode's outcome (the shipped configuration, the U-Net model and the source of the
packages the lockstep runner steps; tests and prose left out, and of the Python source only its
syntax tree without docstrings, so a comment, a docstring or a rewrap does not count). Change any
of them and the old records are ignored (and reported), never mixed with new ones. A torn last
line (the process killed mid-write) is skipped and counted.
"""

from __future__ import annotations

import ast
import hashlib
import json
import os
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

# What an episode's outcome depends on: the configuration and the code the lockstep runner steps
# (the world and synthesizer, perception and its model, DIMC, admittance, supervisor, the bridge's
# shaping and the emulated controller, the scorer, the bag that is scored, the runner itself).
FINGERPRINT_PATHS = (
    'config', 'dimc_controller/dimc_controller', 'us_perception/us_perception',
    'force_admittance/force_admittance', 'safety_supervisor/safety_supervisor',
    'fr5_bridge/fr5_bridge', 'fr5_emulator/fr5_emulator', 'sim_phantom/sim_phantom',
    'experiments/experiments', 'rus_common/rus_common', 'dataset_tools/dataset_tools',
    'rus_bag/rus_bag',
)
_SKIP_DIRS = {'__pycache__', 'test'}
_SKIP_SUFFIXES = {'.pyc', '.md'}


def fingerprint(root: Path = ROOT, paths: Iterable[str] = FINGERPRINT_PATHS) -> str:
    """SHA-256 (hex, first 16 digits) over the relative path and bytes of every file under
    ``paths``, in sorted order."""
    h = hashlib.sha256()
    for rel in paths:
        base = root / rel
        if not base.is_dir():
            raise FileNotFoundError(f'fingerprint: {base} is not a directory')
        for dirpath, dirnames, filenames in os.walk(base):
            dirnames[:] = sorted(d for d in dirnames if d not in _SKIP_DIRS)
            for name in sorted(filenames):
                p = Path(dirpath) / name
                if p.suffix in _SKIP_SUFFIXES:
                    continue
                h.update(str(p.relative_to(root)).encode() + b'\0')
                h.update(_code_of(p) if p.suffix == '.py' else p.read_bytes())
                h.update(b'\0')
    return h.hexdigest()[:16]


def _code_of(path: Path) -> bytes:
    """What a Python file does: its syntax tree without docstrings (comments, layout and
    docstrings change nothing an episode does)."""
    tree = ast.parse(path.read_bytes(), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if (body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant)
                    and isinstance(body[0].value.value, str)):
                node.body = body[1:] or [ast.Pass()]
    return ast.dump(tree).encode()


def episode_key(seed: int, pose_name: str, condition: str, duration_s: float) -> str:
    return f'{seed}/{pose_name}/{condition}/{duration_s:g}'


@dataclass
class Loaded:
    records: dict[str, dict] = field(default_factory=dict)   # key -> record, this fingerprint
    other_fingerprint: int = 0                              # records ignored: made otherwise
    torn: int = 0                                           # lines that did not parse


class SweepCache:
    """The JSON-lines file of finished episodes under one fingerprint."""

    def __init__(self, path: Path, fingerprint: str) -> None:
        self.path = Path(path)
        self.fingerprint = fingerprint

    def load(self) -> Loaded:
        out = Loaded()
        if not self.path.exists():
            return out
        with open(self.path, encoding='utf-8') as f:
            for line in f:
                if not line.strip():
                    continue
                try:
                    rec = json.loads(line)
                    key = rec['key']
                    fp = rec['fingerprint']
                except (json.JSONDecodeError, KeyError, TypeError):
                    out.torn += 1
                    continue
                if fp != self.fingerprint:
                    out.other_fingerprint += 1
                    continue
                out.records[key] = rec
        return out

    def add(self, key: str, record: dict) -> None:
        """Append one finished episode; on disk when this returns."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        line = json.dumps({'key': key, 'fingerprint': self.fingerprint, **record},
                          sort_keys=True)
        with open(self.path, 'a', encoding='utf-8') as f:
            if f.tell() > 0 and not _ends_with_newline(self.path):
                f.write('\n')              # a torn line before: keep this record on its own
            f.write(line + '\n')
            f.flush()
            os.fsync(f.fileno())


def _ends_with_newline(path: Path) -> bool:
    with open(path, 'rb') as f:
        f.seek(-1, os.SEEK_END)
        return f.read(1) == b'\n'
