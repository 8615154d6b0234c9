"""Fig. 2e (latency), 2f (corpus composition) and 2g (behaviour), matplotlib Agg."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from dataset_tools.pipeline import AnalysisConfig, Result


def _plt():
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    return plt


def fig_latency(result: Result, path: Path) -> None:
    plt = _plt()
    fig, ax = plt.subplots(figsize=(5.0, 3.4))
    c = result.latency_curve
    for s in sorted(result.session_curves):
        sc = result.session_curves[s]
        ax.plot(sc.lags_ms, sc.r, color='0.6', lw=0.5, alpha=0.7)
    ax.plot(c.lags_ms, c.r, color='C0', lw=2.2,
            label=f'pooled ({result.counts.get("latency_sessions", 0)} sessions)')
    if math.isfinite(result.latency_ms):
        ax.axvline(result.latency_ms, color='C3', ls='--', lw=1,
                   label=f'peak {result.latency_ms:.0f} ms')
    ax.set_xlabel('lag of gyro magnitude behind image change (ms)')
    ax.set_ylabel('correlation')
    ax.set_title(f'(e) image latency; thin: {len(result.session_curves)} sessions')
    ax.legend(fontsize=8, loc='lower right')
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def fig_corpus(result: Result, config: AnalysisConfig, path: Path) -> None:
    plt = _plt()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(8.0, 3.2))
    c = result.counts
    names = ['sessions', 'frames', 'move\nsegments', 'chunks']
    vals = [c['sessions'], c['frames'], c['moves'], c['chunks']]
    a1.bar(names, vals, color=['C0', 'C1', 'C2', 'C4'])
    a1.set_yscale('log')
    for i, v in enumerate(vals):
        a1.text(i, v, f'{v:,}', ha='center', va='bottom', fontsize=8)
    a1.set_title('(f) corpus composition')
    d = result.move_durations_s
    seg = config.segment
    if d.size:
        a2.hist(d, bins=np.arange(0.0, seg.max_move_s + 0.4, 0.2), color='C2')
    edge = seg.chunk_s
    while edge <= min(seg.max_move_s, 4.0 * seg.chunk_s):
        a2.axvline(edge, color='0.5', ls=':', lw=0.8)
        edge += seg.chunk_stride_s
    a2.set_xlabel(f'accepted move duration (s); dotted: +1 chunk ({seg.chunk_s} s, '
                  f'{seg.chunk_stride_s} s stride)')
    a2.set_ylabel('moves')
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def fig_behaviour(result: Result, path: Path) -> None:
    plt = _plt()
    b = result.behaviour
    assert b is not None
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(8.0, 3.2))
    rhos = [a.rho for a in b.axes]
    a1.bar([a.axis for a in b.axes], rhos,
           color=['C3' if i == b.axis_index else '0.6' for i in range(3)])
    for i, r in enumerate(rhos):
        a1.text(i, r, f'{r:.2f}', ha='center', va='bottom' if r >= 0 else 'top', fontsize=8)
    a1.axhline(0, color='k', lw=0.6)
    a1.set_ylabel('Spearman rho with pre-move dx')
    a1.set_title(f'(g) n = {b.n} chunks')
    labels, fr = [], []
    for x in b.bins:
        hi = '' if math.isinf(x.hi) else f'{x.hi:.2f}'
        labels.append(f'{x.lo:.2f}-{hi}' if hi else f'>={x.lo:.2f}')
        fr.append(x.fraction * 100 if x.n else 0.0)
    a2.bar(labels, fr, color='C0')
    for i, x in enumerate(b.bins):
        a2.text(i, fr[i], f'n={x.n}', ha='center', va='bottom', fontsize=8)
    a2.axhline(50, color='k', ls='--', lw=0.8, label='chance')
    a2.set_ylim(0, 105)
    a2.set_xlabel(f'|dx| bin (dead band {b.dead_band.dead_band:.3f})')
    a2.set_ylabel(f'corrective {b.axis} moves (%)')
    a2.legend(fontsize=8, loc='lower right')
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
