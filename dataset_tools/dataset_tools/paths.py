"""Checks of the paths a run will write, made before any work: a run that cannot write its
results fails at once with :class:`OutputError` naming the path, not after minutes of work (and
never by replacing a file with a directory or the reverse)."""

from __future__ import annotations

import os
from pathlib import Path

from dataset_tools.errors import OutputError


def _existing_ancestor(path: Path) -> Path:
    for p in (path, *path.parents):
        if p.exists():
            return p
    return Path('.')


def output_dir(path: Path | str, what: str = 'output directory') -> Path:
    """``path`` as a directory to write into: an existing directory, or one that can be made
    (its nearest existing ancestor is a writable directory)."""
    path = Path(path)
    if path.exists():
        if not path.is_dir():
            raise OutputError(f'{what} {path}: exists and is not a directory')
        if not os.access(path, os.W_OK | os.X_OK):
            raise OutputError(f'{what} {path}: not writable')
        return path
    base = _existing_ancestor(path.parent)
    if not base.is_dir():
        raise OutputError(f'{what} {path}: cannot be made: {base} is not a directory')
    if not os.access(base, os.W_OK | os.X_OK):
        raise OutputError(f'{what} {path}: cannot be made: {base} is not writable')
    return path


def output_file(path: Path | str, what: str = 'output file') -> Path:
    """``path`` as a file to (over)write: not a directory, in a directory :func:`output_dir`
    accepts."""
    path = Path(path)
    if path.is_dir():
        raise OutputError(f'{what} {path}: is a directory')
    if path.exists() and not os.access(path, os.W_OK):
        raise OutputError(f'{what} {path}: not writable')
    output_dir(path.parent, f'directory of the {what}')
    return path


def work_dir(path: Path | str | None) -> Path | None:
    """The parent of a run's temporary files: an existing, writable directory (``None``: the
    system's temporary directory)."""
    if path is None:
        return None
    path = Path(path)
    if not path.is_dir():
        raise OutputError(f'work directory {path}: '
                          f'{"not a directory" if path.exists() else "does not exist"}')
    if not os.access(path, os.W_OK | os.X_OK):
        raise OutputError(f'work directory {path}: not writable')
    return path
