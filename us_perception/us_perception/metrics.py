"""Segmentation quality against a ground-truth mask."""

from __future__ import annotations

import numpy as np


def dice(pred: np.ndarray, truth: np.ndarray) -> float:
    """Dice coefficient 2|P & T| / (|P| + |T|) of two boolean masks of one shape; 1.0 when both
    are empty."""
    p, t = np.asarray(pred, bool), np.asarray(truth, bool)
    if p.shape != t.shape:
        raise ValueError(f'dice: masks of shapes {p.shape} and {t.shape}')
    s = int(p.sum()) + int(t.sum())
    return 1.0 if s == 0 else 2.0 * int(np.logical_and(p, t).sum()) / s
