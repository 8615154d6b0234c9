"""Ground-truth statistics of a corpus, computed from the per-session truth (scoring only).

These are the numbers a blind analysis of the bags should reproduce: counts (sessions, frames,
moves, chunks by the ceil(d / 1.6 s) rule), the Spearman rho between the pre-move dx and the
move's rotation about each axis, and the fraction of sign-matching ("corrective") moves per |dx|
bin. Pure; inputs are the ``truth`` dicts of :func:`sim_datasets.demos.session.simulate_session`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

import numpy as np
from scipy.stats import spearmanr

from sim_datasets.demos.params import AXES, OperatorParams


def counts(truths: Iterable[dict[str, Any]]) -> dict[str, int]:
    n = f = m = c = 0
    for t in truths:
        n += 1
        f += len(t['frames'])
        m += len(t['moves'])
        c += sum(mv['n_chunks'] for mv in t['moves'])
    return {'sessions': n, 'frames': f, 'moves': m, 'chunks': c}


def _pairs(truths: Iterable[dict[str, Any]], per: str, require_valid: bool
           ) -> tuple[np.ndarray, np.ndarray]:
    dx, th = [], []
    for t in truths:
        for mv in t['moves']:
            if mv['dx_pre'] is None or (require_valid and not mv['valid_pre']):
                continue
            if per == 'move':
                dx.append(mv['dx_pre'])
                th.append(mv['rotvec_deg'])
            else:
                for ch in mv['chunks']:
                    dx.append(mv['dx_pre'])
                    th.append(ch['rotvec_deg'])
    return np.asarray(dx, float), np.asarray(th, float).reshape(-1, 3)


def spearman(truths: list[dict[str, Any]], per: str = 'move',
             require_valid: bool = False) -> dict[str, Any]:
    """Spearman rho of pre-move dx against theta_x, theta_y, theta_z.

    per='move': one pair per target-present move (dx at the last frame showing the pose before
    the move, the move's whole rotation); per='chunk': one pair per chunk of such a move (the
    move's dx, the chunk's own rotation). require_valid: only moves whose pre-move frame passes
    the perception gates (no edge contact etc.)."""
    dx, th = _pairs(truths, per, require_valid)
    out: dict[str, Any] = {'n': int(dx.size)}
    for i, a in enumerate(AXES):
        out[a] = float(spearmanr(dx, th[:, i]).statistic) if dx.size > 2 else math.nan
    return out


def move_labels(truths: Iterable[dict[str, Any]]) -> tuple[np.ndarray, np.ndarray]:
    """|dx_pre| and the sign-match label of every target-present, gate-valid move: what a blind
    analysis estimates the dead band from, here without perception or IMU error."""
    a, c = [], []
    for t in truths:
        for mv in t['moves']:
            if mv['dx_pre'] is not None and mv['sign_match'] is not None and mv['valid_pre']:
                a.append(abs(mv['dx_pre']))
                c.append(bool(mv['sign_match']))
    return np.asarray(a, float), np.asarray(c, bool)


def corrective_fraction(truths: list[dict[str, Any]], op: OperatorParams,
                        edges: tuple[float, ...] | None = None) -> list[dict[str, Any]]:
    """Per |dx_pre| bin: the fraction of target-present moves whose rotation about the corrective
    axis has the sign ``op.sign * sign(dx)`` (what an analysis calls corrective), and the
    fraction that were corrective by the operator's intent."""
    if edges is None:
        db = op.dead_band
        edges = (0.0, db, db + (0.10 - db) / 2.0, 0.10, math.inf) if db < 0.09 \
            else (0.0, db / 2.0, db, db + 0.05, math.inf)
    rows = []
    moves = [mv for t in truths for mv in t['moves'] if mv['dx_pre'] is not None]
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        sel = [mv for mv in moves if lo <= abs(mv['dx_pre']) < hi and mv['sign_match'] is not None]
        n = len(sel)
        rows.append({'lo': lo, 'hi': hi if math.isfinite(hi) else None, 'n': n,
                     'sign_match': sum(mv['sign_match'] for mv in sel) / n if n else None,
                     'intent': sum(mv['corrective'] for mv in sel) / n if n else None})
    return rows


def summary(truths: list[dict[str, Any]], op: OperatorParams) -> dict[str, Any]:
    """Everything above, as plain data for corpus.yaml."""
    return {'counts': counts(truths),
            'spearman_move': spearman(truths, 'move'),
            'spearman_chunk': spearman(truths, 'chunk'),
            'spearman_move_valid': spearman(truths, 'move', require_valid=True),
            'spearman_chunk_valid': spearman(truths, 'chunk', require_valid=True),
            'corrective_fraction': corrective_fraction(truths, op),
            'moves_by_intent': {k: sum(mv['intent'] == k for t in truths for mv in t['moves'])
                                for k in ('corrective', 'random', 'search')}}
