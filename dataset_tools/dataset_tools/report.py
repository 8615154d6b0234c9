"""Outputs of an analysis: tables, figures (Fig. 2e, 2f, 2g), summary and the DIMC parameters.

Files under the output directory:

- ``sessions.csv``: one row per listed session (split, status, skip reason, read report, counts,
  per-session latency peak).
- ``chunks.csv``: one row per chunk (written while the pipeline runs).
- ``latency.csv``: lag (ms), pooled correlation and the kept per-session curves.
- ``stats.json``: latency, corpus counts, per-axis rho, bins, dead band.
- ``summary.md``: the same for people, with the bad-input report.
- ``fig2e_latency.png``, ``fig2f_corpus.png``, ``fig2g_behaviour.png``.
- the DIMC parameter file (default ``dimc_demonstration.yaml``), in the ROS 2 parameter format.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import asdict, fields
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import yaml

if TYPE_CHECKING:
    from dataset_tools.pipeline import AnalysisConfig, Result

DIMC_NODE = 'dimc_controller'
DIMC_FILE = 'dimc_demonstration.yaml'
OUTPUT_FILES = ('sessions.csv', 'chunks.csv', 'latency.csv', 'stats.json', 'summary.md',
                'fig2e_latency.png', 'fig2f_corpus.png', 'fig2g_behaviour.png')
"""The files written under the output directory (and DIMC_FILE unless another path is given)."""


def dimc_document(result: Result, corpus: Path | str) -> dict[str, Any]:
    """The DIMC parameters (axis, sign, dead band) with their provenance, as a ROS 2 parameter
    document. ``corrective_sign``: a corrective rotation about ``corrective_axis`` has the sign
    ``corrective_sign * sign(dx)``."""
    b = result.behaviour
    if b is None:
        raise ValueError('no behaviour statistics: too few target-present chunks')
    params = {
        'corrective_axis': b.axis,
        'corrective_axis_index': b.axis_index,
        'corrective_sign': b.sign,
        'dead_band': round(b.dead_band.dead_band, 4),
        'demonstration': {
            'corpus': str(corpus),
            'sessions': result.counts['sessions'],
            'frames': result.counts['frames'],
            'moves': result.counts['moves'],
            'chunks': result.counts['chunks'],
            'target_chunks': b.n,
            'latency_ms': round(result.latency_ms, 2),
            'rho_theta_x': round(b.axes[0].rho, 4),
            'rho_theta_y': round(b.axes[1].rho, 4),
            'rho_theta_z': round(b.axes[2].rho, 4),
            'dead_band_ci90': [round(b.dead_band.ci_low, 4), round(b.dead_band.ci_high, 4)],
            'corrective_fraction_above': round(b.dead_band.p_above, 4),
            'estimator': 'rus_dataset analyze: axis = argmax |Spearman rho(theta_i, dx)|, '
                         'sign = sign(rho), dead band = posterior mean of the hinge-exponential '
                         'onset of the corrective fraction (flat priors on d, rise s and step A; '
                         '90 % credible interval)',
        },
    }
    return {DIMC_NODE: {'ros__parameters': params}}


def write_dimc(result: Result, corpus: Path | str, path: Path | str) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    head = ('# DIMC parameters measured from freehand demonstrations (rus_dataset analyze).\n'
            '# corrective_sign: a corrective rotation about corrective_axis has the sign\n'
            '# corrective_sign * sign(dx); dead_band in units of dx (image widths).\n')
    path.write_text(head + yaml.safe_dump(dimc_document(result, corpus), sort_keys=False))
    return path


def _fmt(v: Any) -> Any:
    if isinstance(v, float):
        return '' if math.isnan(v) else f'{v:.6g}'
    return '' if v is None else v


def write_outputs(result: Result, corpus: Path | str, config: AnalysisConfig,
                  dimc_path: Path | str | None = None) -> None:
    out = result.out
    assert out is not None
    from dataset_tools.pipeline import SessionReport

    names = [f.name for f in fields(SessionReport)]
    with open(out / 'sessions.csv', 'w', newline='') as f:
        w = csv.writer(f)
        w.writerow(names)
        for r in result.reports:
            w.writerow([_fmt(getattr(r, n)) for n in names])
    curve = result.latency_curve
    with open(out / 'latency.csv', 'w', newline='') as f:
        w = csv.writer(f)
        ids = sorted(result.session_curves)
        w.writerow(['lag_ms', 'pooled_r', *ids])
        for i, lag in enumerate(curve.lags_ms):
            w.writerow([f'{lag:g}', _fmt(float(curve.r[i])),
                        *[_fmt(float(result.session_curves[s].r[i])) for s in ids]])
    stats = stats_document(result, corpus, config)
    (out / 'stats.json').write_text(json.dumps(stats, indent=2))
    (out / 'summary.md').write_text(summary_markdown(stats, result))
    from dataset_tools.figures import fig_behaviour, fig_corpus, fig_latency
    fig_latency(result, out / 'fig2e_latency.png')
    fig_corpus(result, config, out / 'fig2f_corpus.png')
    if result.behaviour is not None:
        fig_behaviour(result, out / 'fig2g_behaviour.png')
        write_dimc(result, corpus, dimc_path or out / DIMC_FILE)


def stats_document(result: Result, corpus: Path | str, config: AnalysisConfig) -> dict:
    b = result.behaviour
    doc: dict[str, Any] = {
        'corpus': str(corpus),
        'latency_ms': result.latency_ms,
        'latency_estimated': config.latency_ms is None,
        'counts': result.counts,
        'backend': config.backend,
    }
    if b is not None:
        doc['axes'] = [asdict(a) for a in b.axes]
        doc['axis'], doc['sign'], doc['n'] = b.axis, b.sign, b.n
        doc['bins'] = [dict(asdict(x), fraction=x.fraction) for x in b.bins]
        doc['dead_band'] = asdict(b.dead_band)
    doc['skipped'] = [{'session': r.session, 'reason': r.reason} for r in result.reports
                      if r.status == 'skipped']
    doc['truncated'] = [{'session': r.session, 'messages': r.messages, 'error': r.error,
                         'last_log_time_ns': r.last_log_time_ns}
                        for r in result.reports if r.status == 'truncated']
    return json.loads(json.dumps(doc, default=_json_default).replace('Infinity', '"inf"'))


def _json_default(v: Any) -> Any:
    if isinstance(v, np.generic):
        return v.item()
    raise TypeError(type(v))


def summary_markdown(stats: dict, result: Result) -> str:
    c = stats['counts']
    lines = ['# Demonstration analysis', '', f'Corpus: `{stats["corpus"]}`', '',
             '## Corpus (Fig. 2f)', '',
             '| sessions | frames | move segments | chunks | target-present chunks |',
             '|---:|---:|---:|---:|---:|',
             f'| {c["sessions"]} | {c["frames"]} | {c["moves"]} | {c["chunks"]} | '
             f'{c["target_chunks"]} |', '',
             f'Listed sessions: {c["sessions_listed"]}; skipped: {c["sessions_skipped"]}; '
             f'truncated (used up to the last valid message): {c["sessions_truncated"]}.', '',
             '## Latency (Fig. 2e)', '',
             f'Effective image latency: **{stats["latency_ms"]:.1f} ms** '
             f'({"pooled peak over " + str(c["latency_sessions"]) + " sessions" if stats["latency_estimated"] else "given"}); '  # noqa: E501
             'removed once for all sessions.', '']
    if 'axes' in stats:
        lines += ['## Behaviour (Fig. 2g)', '', '| axis | Spearman rho | p | n |',
                  '|---|---:|---:|---:|']
        for a in stats['axes']:
            lines.append(f'| {a["axis"]} | {a["rho"]:.3f} | {a["p_value"]:.2g} | {a["n"]} |')
        db = stats['dead_band']
        lines += ['', f'Corrective axis **{stats["axis"]}**, sign **{stats["sign"]:+d}**, '
                  f'dead band **{db["dead_band"]:.3f}** (90 % credible '
                  f'{db["ci_low"]:.3f}..{db["ci_high"]:.3f}; corrective fraction above it '
                  f'{db["p_above"]:.2f}).', '', '| abs(dx) bin | n | corrective | fraction |',
                  '|---|---:|---:|---:|']
        for x in stats['bins']:
            hi = '' if x['hi'] in ('inf', math.inf) else f'{x["hi"]:.2f}'
            frac = x['fraction']
            frac_s = f'{frac:.2f}' if isinstance(frac, float) and not math.isnan(frac) else '-'
            lines.append(f'| {x["lo"]:.2f}..{hi} | {x["n"]} | {x["corrective"]} | {frac_s} |')
    else:
        lines += ['## Behaviour', '', 'Too few target-present chunks for statistics.']
    lines += ['', '## Bad input', '']
    if stats['truncated']:
        lines += ['Truncated bags (read up to their last valid message):', '',
                  '| session | messages read | last log time (ns) | error |', '|---|---:|---:|---|']
        for t in stats['truncated']:
            lines.append(f'| {t["session"]} | {t["messages"]} | {t["last_log_time_ns"]} | '
                         f'{t["error"]} |')
        lines.append('')
    if stats['skipped']:
        lines += ['Skipped sessions:', '', '| session | reason |', '|---|---|']
        lines += [f'| {s["session"]} | {s["reason"]} |' for s in stats['skipped']]
        lines.append('')
    if not stats['truncated'] and not stats['skipped']:
        lines.append('None.')
    return '\n'.join(lines) + '\n'
