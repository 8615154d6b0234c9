"""Session-wise train/val/test splits, deterministic in the session id.

A session's split is fixed by the SHA-256 of its id, mapped to [0, 1): below ``train`` it is
'train', below ``train + val`` 'val', else 'test'. It does not depend on which other sessions
are in the corpus, so adding sessions never moves an old one (and every frame and chunk of a
session lands in one split: the splits assess reproducibility across sessions).
"""

from __future__ import annotations

import hashlib

SPLITS = ('train', 'val', 'test')


def split_of(session_id: str, train: float = 0.7, val: float = 0.15) -> str:
    if not (0.0 <= train and 0.0 <= val and train + val <= 1.0):
        raise ValueError(f'split fractions train={train}, val={val} must be >= 0 with sum <= 1')
    h = int.from_bytes(hashlib.sha256(session_id.encode()).digest()[:8], 'big') / 2.0 ** 64
    if h < train:
        return 'train'
    if h < train + val:
        return 'val'
    return 'test'
