"""The demonstration pipeline: corpus -> latency, segments, labels, features, statistics, DIMC
parameters. Per-session parallel, in two stages, with memory independent of the corpus size.

Stage 1 (per session, one pass over its bag): IMU arrays and per-frame change; the session's
latency curve; stills, moves and chunk labels (IMU only, so independent of the latency). The
session's moves, chunks and frame stamps go to a small per-session file in a work directory;
the parent keeps only the running pooled latency curve.

Both stages run through one executor (``rus_common.executor``): a local process pool of
``workers`` by default, a Dask cluster with ``cluster``. Results come back in session order on
every backend, so the pooled curve, the statistics and the rows of chunks.csv do not depend on
the backend, the number of workers or which session finished first. On a cluster of several
machines the corpus and ``work_dir`` must be on a filesystem every worker sees (stage 1 parks
its per-session files there for stage 2, which may run on another machine).

Reduction: the pooled curve's peak is the latency tau, removed once for every session.

Stage 2 (per session): for each accepted move, the frames whose content time (stamp - tau) is at
or before the move's onset: the 20 preceding frames (their stamps are recorded) and the features
of the latest valid one (``features.py``), read by time window so only the chunks around each
move are decompressed. **Still check**: the features of the first frame whose content lies in
the still before the move, too; when both are valid and their dx differ by more than
``still_dx_tol``, the image was moving in what the IMU called a still (a slow or sliding part of
a move: the gyro sees rotation only) and the move's dx is not the one its decision was made at:
the move stays in chunks.csv and rho, but not in the per-move corrective fraction and dead band
(counted as ``moves_pre_moving``). Rows stream to ``chunks.csv``; the parent keeps per chunk
only theta and dx for the statistics (tens of bytes per chunk).

A session that cannot be used is skipped with a reason (no frames, no IMU, no stills, no
accepted move, unreadable); a truncated bag is used up to its last valid message and reported.
One bad session never stops the run.
"""

from __future__ import annotations

import csv
import math
import os
import pickle
import tempfile
from collections.abc import Callable, Iterable, Iterator
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from dataset_tools import paths
from dataset_tools.corpus import list_sessions, load_mount, read_frames, read_session, session_path
from dataset_tools.errors import ParameterError
from dataset_tools.features import NO_FRAME, LazyPerception, StampedFeatures
from dataset_tools.latency import LatencyCurve, LatencyParams, PooledCurve, session_curve
from dataset_tools.report import DIMC_FILE, OUTPUT_FILES
from dataset_tools.segmentation import SegmentParams, segment
from dataset_tools.splits import split_of
from dataset_tools.stats import DEFAULT_BINS, MIN_TARGET_CHUNKS, Behaviour, behaviour
from rus_common.executor import Executor, LocalPool, make_executor, task_label


@dataclass(frozen=True)
class AnalysisConfig:
    latency: LatencyParams = field(default_factory=LatencyParams)
    segment: SegmentParams = field(default_factory=SegmentParams)
    backend: str = 'onnx'
    model_path: str | None = None
    preceding_frames: int = 20
    fallback_frames: int = 2
    still_dx_tol: float = 0.005
    """Largest dx change across the still before a move for its dx to count (module docstring);
    a held probe's frames agree to ~0.001."""
    workers: int = 2
    latency_ms: float | None = None
    """Use this latency instead of estimating it."""
    bins: tuple[float, ...] = DEFAULT_BINS
    curves_kept: int = 40
    """Per-session latency curves kept for the figure (the first sessions in id order)."""
    progress: bool = True
    cluster: str | None = None
    """Where the per-session jobs run: None, the local pool of ``workers`` processes; a Dask
    scheduler address (``tcp://HOST:8786``) or ``'local'`` / ``'dask-local:N'`` (a Dask cluster
    on this machine); see ``rus_common.executor``."""
    work_dir: str | None = None
    """Parent of the run's temporary work directory (default: the system's temp directory); on a
    multi-machine cluster, one every worker sees."""

    def __post_init__(self) -> None:
        if self.workers < 1:
            raise ParameterError(f'AnalysisConfig.workers: must be >= 1, got {self.workers}')
        if self.preceding_frames < 1 or self.fallback_frames < 0:
            raise ParameterError('AnalysisConfig: preceding_frames >= 1, fallback_frames >= 0')
        if not (math.isfinite(self.still_dx_tol) and self.still_dx_tol > 0):
            raise ParameterError('AnalysisConfig.still_dx_tol: must be a finite number > 0, got '
                                 f'{self.still_dx_tol!r}')
        if self.latency_ms is not None and not math.isfinite(self.latency_ms):
            # NaN was taken for 'not estimated' further on and became 0 ms without a word.
            raise ParameterError('AnalysisConfig.latency_ms: must be a finite number of ms, got '
                                 f'{self.latency_ms!r}')


class SessionRef(NamedTuple):
    """A session to analyse: its id (unique in a run) and bag path."""

    id: str
    path: str


@dataclass(frozen=True)
class SessionReport:
    session: str
    split: str
    status: str                # 'ok', 'truncated' (used up to its last valid message), 'skipped'
    reason: str = ''
    messages: int = 0
    error: str = ''
    last_log_time_ns: int | None = None
    imu_samples: int = 0
    frames: int = 0
    bad_frames: int = 0
    stills: int = 0
    moves: int = 0
    accepted_moves: int = 0
    rejected_short: int = 0
    rejected_long: int = 0
    chunks: int = 0
    target_chunks: int = 0
    latency_peak_ms: float = math.nan
    latency_pairs: int = 0

    @property
    def used(self) -> bool:
        return self.status != 'skipped'


class ChunkRecord(NamedTuple):
    """One row of chunks.csv: a chunk label with the pre-move features of its move."""

    session: str
    split: str
    move: int
    chunk: int
    start_ns: int
    end_ns: int
    move_duration_s: float
    theta_x: float
    theta_y: float
    theta_z: float
    dx: float
    area: float
    largest_component_fraction: float
    coupling_quality: float
    valid: bool
    gate_reason: str
    feature_stamp_ns: int
    preceding_frames: int
    preceding_first_ns: int
    preceding_last_ns: int


class Stage1(NamedTuple):
    report: SessionReport
    curve: LatencyCurve | None


@dataclass
class Result:
    """What :func:`analyze` returns (and writes)."""

    latency_ms: float
    latency_curve: LatencyCurve
    session_curves: dict[str, LatencyCurve]
    reports: list[SessionReport]
    behaviour: Behaviour | None
    counts: dict[str, int]
    move_durations_s: np.ndarray
    out: Path | None = None


# --- per-session work ------------------------------------------------------------------------

def _skip(ref: SessionRef, reason: str, **kw: Any) -> Stage1:
    return Stage1(SessionReport(ref.id, split_of(ref.id), 'skipped', reason, **kw), None)


def stage1(ref: SessionRef, r_ps: np.ndarray, config: AnalysisConfig, work: Path) -> Stage1:
    """Read one session, compute its latency curve and segmentation, park them in ``work``."""
    try:
        data = read_session(ref.path)
    except Exception as exc:
        return _skip(ref, f'unreadable: {exc}')
    info = data.info
    base = dict(messages=info.messages, error=info.error,
                last_log_time_ns=info.last_log_time_ns, imu_samples=int(data.imu.t_ns.size),
                frames=int(data.frames.t_ns.size), bad_frames=info.bad_frames)
    if info.messages == 0 and (info.truncated or info.error):
        why = (f'{info.corrupt_chunks} damaged chunk(s) skipped' if info.corrupt_chunks
               else 'the bag is cut or damaged before its first message')
        return _skip(ref, f'unreadable: no valid message ({why})', **base)
    if data.frames.t_ns.size == 0:
        return _skip(ref, 'no_frames', **base)
    if data.imu.t_ns.size < 10:
        return _skip(ref, 'no_imu', **base)
    seg = segment(data.imu, r_ps, config.segment)
    curve = session_curve(data.imu, data.frames, config.latency,
                          moves=[(m.onset_ns, m.offset_ns) for m in seg.moves])
    if not seg.stills:
        return _skip(ref, 'no_stills', **base)
    accepted = [m for m in seg.moves if m.accepted]
    base.update(stills=len(seg.stills), moves=len(seg.moves), accepted_moves=len(accepted),
                rejected_short=sum(m.reason == 'short' for m in seg.moves),
                rejected_long=sum(m.reason == 'long' for m in seg.moves),
                chunks=len(seg.chunks),
                latency_peak_ms=curve.peak_ms if curve else math.nan,
                latency_pairs=curve.n if curve else 0)
    if not accepted:
        return _skip(ref, 'no_moves', **base)
    status = 'truncated' if info.truncated else 'ok'
    # The still each accepted move leaves: the one that ends at its anchor a.
    still_start = {m.index: next((a for a, b in seg.stills if a <= m.anchor_a_ns <= b),
                                 m.anchor_a_ns) for m in accepted}
    with open(_park(work, ref.id), 'wb') as f:
        pickle.dump((accepted, seg.chunks, data.frames.t_ns, still_start), f,
                    pickle.HIGHEST_PROTOCOL)
    return Stage1(SessionReport(ref.id, split_of(ref.id), status, '', **base), curve)


def _park(work: Path, session: str) -> Path:
    return work / (session.replace(os.sep, '_') + '.pkl')


_EXTRACTORS: dict[tuple[str, str | None], LazyPerception] = {}


def _extractor(config: AnalysisConfig) -> LazyPerception:
    key = (config.backend, config.model_path)
    if key not in _EXTRACTORS:
        _EXTRACTORS[key] = LazyPerception(config.backend, config.model_path)
    return _EXTRACTORS[key]


class MoveRecord(NamedTuple):
    """A move's label (Eq. 1 between its anchors, deg) with the features before it: the unit of
    the corrective fraction and the dead band (chunks of one move share its dx)."""

    session: str
    move: int
    theta: tuple[float, float, float]
    dx: float
    valid: bool
    still_dx_change: float
    """|dx| change from the still's first frame to the pre-move frame (NaN: not measurable,
    e.g. one frame in the still or an invalid first frame)."""


def stage2(ref: SessionRef, tau_ns: int, config: AnalysisConfig, work: Path,
           extractor: LazyPerception | None = None
           ) -> tuple[list[ChunkRecord], list[MoveRecord]]:
    """Pre-move frames and features of one parked session's accepted moves -> chunk rows and
    move rows."""
    with open(_park(work, ref.id), 'rb') as f:
        moves, chunks, t_fr, still_start = pickle.load(f)
    _park(work, ref.id).unlink()
    ex = extractor or _extractor(config)
    split = split_of(ref.id)
    content = t_fr - tau_ns
    per_move: dict[int, tuple[StampedFeatures, int, int, int]] = {}
    plan: list[tuple[int, list[int]]] = []
    check: dict[int, int] = {}                 # move -> first frame showing its still
    for mv in moves:
        last = int(np.searchsorted(content, mv.onset_ns, side='right')) - 1
        if last < 0:
            per_move[mv.index] = (NO_FRAME, 0, 0, 0)
            continue
        first = max(0, last - config.preceding_frames + 1)
        cand = list(range(last, max(first, last - config.fallback_frames) - 1, -1))
        per_move[mv.index] = (NO_FRAME, last - first + 1, int(t_fr[first]), int(t_fr[last]))
        plan.append((mv.index, cand))
        k = int(np.searchsorted(content, still_start[mv.index], side='left'))
        if k < cand[-1]:
            check[mv.index] = k
    windows = []
    for mi, cand in plan:
        lo, hi = int(t_fr[check.get(mi, cand[-1])]), int(t_fr[cand[0]])
        windows.append((lo - 50_000_000, hi + 500_000_000))   # log time >= stamp
    wanted = {int(t_fr[i]) for _, cand in plan for i in cand} | {int(t_fr[k])
                                                                  for k in check.values()}
    frames: dict[int, np.ndarray] = {}
    if windows:
        for stamp, px in read_frames(ref.path, _merge(windows)):
            if stamp in wanted and stamp not in frames:
                frames[stamp] = px.copy()
    for mi, cand in plan:
        best: StampedFeatures | None = None
        for i in cand:
            px = frames.get(int(t_fr[i]))
            if px is None:
                continue
            feat = ex.features(int(t_fr[i]), px)
            if best is None:
                best = feat
            if feat.features.valid:
                best = feat
                break
        _, n, a, b = per_move[mi]
        per_move[mi] = (best or NO_FRAME, n, a, b)
    change: dict[int, float] = {}
    for mi, k in check.items():
        px = frames.get(int(t_fr[k]))
        best = per_move[mi][0]
        if px is None or not best.features.valid:
            continue
        feat = ex.features(int(t_fr[k]), px).features
        if feat.valid:
            change[mi] = abs(best.features.dx - feat.dx)
    by_index = {m.index: m for m in moves}
    rows = []
    for c in chunks:
        (stamp_ns, feat), n, a, b = per_move[c.move]
        rows.append(ChunkRecord(ref.id, split, c.move, c.index, c.start_ns, c.end_ns,
                                by_index[c.move].duration_s, *c.theta_deg, feat.dx, feat.area,
                                feat.largest_component_fraction, feat.coupling_quality,
                                feat.valid, feat.gate_reason, stamp_ns, n, a, b))
    move_rows = [MoveRecord(ref.id, m.index, m.theta_deg, per_move[m.index][0].features.dx,
                            per_move[m.index][0].features.valid, change.get(m.index, math.nan))
                 for m in moves]
    return rows, move_rows


def _merge(windows: list[tuple[int, int]]) -> list[tuple[int, int]]:
    out: list[list[int]] = []
    for lo, hi in sorted(windows):
        if out and lo <= out[-1][1]:
            out[-1][1] = max(out[-1][1], hi)
        else:
            out.append([lo, hi])
    return [(a, b) for a, b in out]


# --- the run ---------------------------------------------------------------------------------

def _stage1_task(args: tuple) -> Stage1:
    return stage1(*args)


def _stage2_task(args: tuple) -> tuple[str, tuple[list[ChunkRecord], list[MoveRecord]] | str]:
    ref = args[0]
    try:
        return ref.id, stage2(*args)
    except Exception as exc:
        return ref.id, f'stage 2 failed: {exc}'


def _session_label(task: tuple) -> str:
    ref = task[0] if task else None
    return f"session '{ref.id}' ({ref.path})" if isinstance(ref, SessionRef) else task_label(task)


def _map(fn: Callable, tasks: list[tuple], pool: Executor | int, desc: str,
         progress: bool) -> Iterator[Any]:
    """``fn`` over ``tasks`` (each starting with its SessionRef) in task order, with a progress
    bar. ``pool``: an executor (``rus_common.executor``; left open), or a worker count for a
    local pool of this call only (one worker or one task: inline). A task that raises stops the
    run with ``rus_common.executor.TaskFailed`` naming its session."""
    from tqdm import tqdm

    ex = LocalPool(pool) if isinstance(pool, int) else pool
    bar = tqdm(total=len(tasks), desc=desc, unit='session', disable=not progress,
               dynamic_ncols=True)
    try:
        for r in ex.map(fn, tasks, label=_session_label):
            yield r
            bar.update()
    finally:
        bar.close()
        if ex is not pool:
            ex.close()


def session_refs(corpus: Path | str, repeat: int = 1) -> list[SessionRef]:
    """The corpus's sessions (absolute paths: a cluster's workers do not share our working
    directory); ``repeat`` > 1 lists each again under ``<id>~k`` (benchmarks)."""
    corpus = Path(corpus).resolve()
    ids = list_sessions(corpus)
    refs = []
    for k in range(repeat):
        for s in ids:
            refs.append(SessionRef(s if k == 0 else f'{s}~{k}', str(session_path(corpus, s))))
    return refs


CHUNK_FIELDS = ChunkRecord._fields


def analyze(corpus: Path | str, out: Path | str | None = None,
            config: AnalysisConfig = AnalysisConfig(), *,
            sessions: Iterable[SessionRef] | None = None,
            dimc_path: Path | str | None = None) -> Result:
    """The whole pipeline. With ``out``, writes the tables, figures, summary and the DIMC
    parameter file (``dimc_path``, default ``<out>/dimc_demonstration.yaml``)."""
    corpus = Path(corpus)
    r_ps = load_mount(corpus)
    out_dir = Path(out) if out is not None else None
    check_outputs(out_dir, dimc_path, config)
    refs = list(sessions) if sessions is not None else session_refs(corpus)
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
    keep = set(sorted(r.id for r in refs)[:config.curves_kept])
    pooled = PooledCurve(config.latency.lags_ms)
    curves: dict[str, LatencyCurve] = {}
    reports: dict[str, SessionReport] = {}
    with make_executor(config.cluster, config.workers) as ex, \
            tempfile.TemporaryDirectory(prefix='rus_dataset_', dir=config.work_dir) as tmp:
        work = Path(tmp)
        tasks = [(ref, r_ps, config, work) for ref in refs]
        for s1 in _map(_stage1_task, tasks, ex, 'stage 1: read, latency, segment',
                       config.progress):
            reports[s1.report.session] = s1.report
            if s1.curve is not None and s1.report.used:
                pooled.add(s1.curve)
                if s1.report.session in keep:
                    curves[s1.report.session] = s1.curve
        pooled_curve = pooled.curve
        tau_ms = config.latency_ms if config.latency_ms is not None else pooled_curve.peak_ms
        if not math.isfinite(tau_ms):
            tau_ms = 0.0
        tau_ns = int(round(tau_ms * 1e6))
        used = [ref for ref in refs if reports[ref.id].used]
        theta: list[tuple[float, float, float]] = []
        dxs: list[float] = []
        m_theta: list[tuple[float, float, float]] = []
        m_dx: list[float] = []
        durations: dict[tuple[str, int], float] = {}
        counts = dict(chunks=0, target_chunks=0, moves_pre_moving=0)
        csv_file = open(out_dir / 'chunks.csv', 'w', newline='') if out_dir else None
        try:
            writer = csv.writer(csv_file) if csv_file else None
            if writer:
                writer.writerow(CHUNK_FIELDS)
            tasks2 = [(ref, tau_ns, config, work) for ref in used]
            for sid, got in _map(_stage2_task, tasks2, ex, 'stage 2: frames, features',
                                 config.progress):
                if isinstance(got, str):
                    reports[sid] = _replace(reports[sid], status='skipped', reason=got)
                    continue
                rows, mrows = got
                for m in mrows:
                    if m.valid and math.isfinite(m.dx):
                        if m.still_dx_change > config.still_dx_tol:     # NaN: kept
                            counts['moves_pre_moving'] += 1
                            continue
                        m_theta.append(m.theta)
                        m_dx.append(m.dx)
                n_target = 0
                for r in rows:
                    counts['chunks'] += 1
                    durations[(r.session, r.move)] = r.move_duration_s
                    if r.valid and math.isfinite(r.dx):
                        n_target += 1
                        theta.append((r.theta_x, r.theta_y, r.theta_z))
                        dxs.append(r.dx)
                    if writer:
                        writer.writerow(_csv_row(r))
                counts['target_chunks'] += n_target
                reports[sid] = _replace(reports[sid], target_chunks=n_target)
        finally:
            if csv_file:
                csv_file.close()
    ordered = [reports[r.id] for r in refs]
    ok = [r for r in ordered if r.used]
    counts.update(sessions=len(ok), sessions_listed=len(ordered),
                  sessions_skipped=len(ordered) - len(ok),
                  sessions_truncated=sum(r.status == 'truncated' for r in ordered),
                  frames=sum(r.frames for r in ok), moves=sum(r.accepted_moves for r in ok),
                  latency_sessions=pooled.sessions)
    beh = behaviour(np.asarray(theta), np.asarray(dxs), config.bins,
                    move_theta=np.asarray(m_theta), move_dx=np.asarray(m_dx)) \
        if len(dxs) >= MIN_TARGET_CHUNKS else None
    result = Result(tau_ms, pooled_curve, curves, ordered, beh, counts,
                    np.fromiter(durations.values(), float, len(durations)), out_dir)
    if out_dir is not None:
        from dataset_tools.report import write_outputs
        write_outputs(result, corpus, config, dimc_path)
    return result


def check_outputs(out: Path | None, dimc_path: Path | str | None,
                  config: AnalysisConfig) -> None:
    """Every path :func:`analyze` will write, checked before any work (:mod:`paths`): the
    output directory and its files, the DIMC parameter file and the work directory.
    :class:`dataset_tools.errors.OutputError` names the first that cannot be written."""
    paths.work_dir(config.work_dir)
    if out is not None:
        paths.output_dir(out)
        for name in OUTPUT_FILES:
            paths.output_file(out / name)
    dimc = dimc_path if dimc_path is not None else (out / DIMC_FILE if out is not None else None)
    if dimc is not None:
        paths.output_file(dimc, 'DIMC parameter file')


def _replace(report: SessionReport, **kw: Any) -> SessionReport:
    d = asdict(report)
    d.update(kw)
    return SessionReport(**d)


def _csv_row(r: ChunkRecord) -> list:
    return [f'{v:.6g}' if isinstance(v, float) else int(v) if isinstance(v, bool) else v
            for v in r]
