"""The episode scorer: one control episode (a DIMC run or a static hold, from the lockstep
runner, the live graph or a real session) -> :class:`EpisodeScore`.

    score_file(path, start_s=None, start_ns=None, duration_s=None) -> EpisodeScore
    load_episode(path) -> Episode          # a bag (directory or .mcap) or a features .csv
    score_episode(episode, ...) -> EpisodeScore   # the pure core (numpy + dimc_controller.view)

**The view** is ``dimc_controller.view``'s and nothing else: a frame shows it by
:func:`~dimc_controller.view.shows_view`, it becomes task-relevant once frames have shown it for
``HOLD_S`` continuously, and a gap of more than ``MAX_GAP_S`` between frames breaks a run
(:class:`~dimc_controller.view.ViewTracker` does both). ``time_to_first_view_s`` is from the
start of control to the moment the first 3 s run completed; ``held_fraction_after_first_view``
is ``experiments.monitoring``'s: held time over the time from the first view to the end,
counting the 3 s that earned it, capped at 1.

**Start of control** (int ns on the episode's clock), the first that applies: ``start_ns``
(absolute) or ``start_s`` (seconds after the episode's first message, any topic) given by the
caller; the bag's user metadata key ``control_start_ns`` (``BagWriter(metadata=...)``; the
lockstep runner writes it, on the clock of the header stamps); the first ``dimc/state``
message; the first ``us/features`` frame. Everything before it is ignored (a pre-roll that shows
the view does not count). **End**: ``start + duration_s`` when given, but never after the
episode's last message (a bag cut short ends where it ends); without ``duration_s``, the last
message. Frames and samples count when ``start <= t <= end``.

**Force** (``force/state``'s ``force_norm_n``, else the norm of ``ft/wrench``'s force, else the
CSV's ``force_n``; non-finite samples are dropped): mean, SD (population) and peak over the time
in contact, i.e. the samples from the first ``|F| >= 1.0 N`` after the start (as the
monitoring run). ``time_at_or_above_*`` integrate sample-and-hold: a sample's value holds until
the next sample, the last one until the end. A stretch of more than ``FORCE_MAX_GAP_S`` (0.5 s)
with no sample (between two samples, from the start to the first sample, or from the last sample
to the end) is unknown: not integrated, counted in ``force_gaps`` and ``force_unknown_s``. The
thresholds are the supervisor's defaults, *at or above* as it applies them (warn 4.5 N, retreat
5 N); the fields are named ``time_above_4_5_n_s`` and ``time_above_5_n_s``.

**Supervisor** (``safety/state``): an event is a change of level (as ``experiments.monitoring``
counts them: the level before the start is the reference, an initial OK is not an event);
counted per level name and per ``LEVEL:reason``; ``forced_retreats`` is the count of
``RETREAT:force_retreat``. **DIMC** (``dimc/state``, when present): the mode of the last message
and the number of FIND -> HOLD transitions.

**Bags** (rosbag2/MCAP read with :class:`rus_bag.BagReader`; messages deserialized with
rclpy, imported on use): ``us/features`` (rus_interfaces/ImageFeatures; a frame's mask counts as
present when ``valid``, as DIMC and the monitoring run judge it), ``dimc/state``, ``force/state``
or ``ft/wrench``, ``safety/state``. Times are header stamps (for features: the source frame's
stamp), the log time where a stamp is zero. A truncated or damaged bag is read as far as it is
valid; the score says ``bag_truncated``.

**CSV** (per-frame features from other systems), a header row then one row per frame::

    t_s,area,dx,largest_component_fraction,mask_present,force_n
    0.0,0.051,-0.02,0.93,1,2.41
    0.1,nan,nan,nan,0,

``t_s``: seconds on any clock, non-decreasing (``--start-ns`` is then ``t_s * 1e9``);
``area`` (fraction of the sector), ``dx`` (image widths, +right), ``largest_component_fraction``:
numbers, ``nan`` allowed (such a frame does not show the view); ``mask_present``: 1/0 or
true/false; ``force_n``: |F| [N] at that frame, empty or ``nan`` when unknown. Other columns are
ignored. A missing column, a non-numeric or empty required cell raise :class:`EpisodeError` (a
``ValueError``) naming the column and the row.
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import asdict, dataclass, field
from decimal import Decimal
from pathlib import Path
from typing import Any

import numpy as np

from dataset_tools.errors import DatasetError
from dataset_tools.table import read_rows
from dimc_controller.view import HOLD_S, ViewTracker, shows_view
from rus_bag import BagError, BagReader

CONTACT_N = 1.0
"""|F| at which contact begins (the force statistics cover the time from then on)."""
FORCE_WARN_N = 4.5
FORCE_RETREAT_N = 5.0
FORCE_MAX_GAP_S = 0.5
"""Force samples further apart than this leave the time between them unknown."""
CONTROL_START_KEY = 'control_start_ns'

FEATURES_TOPIC = 'us/features'
DIMC_TOPIC = 'dimc/state'
FORCE_TOPIC = 'force/state'
WRENCH_TOPIC = 'ft/wrench'
SAFETY_TOPIC = 'safety/state'

LEVEL_NAMES = {0: 'OK', 1: 'WARN', 2: 'RETREAT', 3: 'FAULT'}
MODE_NAMES = {0: 'IDLE', 1: 'FIND', 2: 'HOLD', 3: 'HOME', 4: 'RETURN'}
_FIND, _HOLD = 1, 2
CSV_COLUMNS = ('t_s', 'area', 'dx', 'largest_component_fraction', 'mask_present', 'force_n')


class EpisodeError(DatasetError):
    """The input cannot be scored (no such bag, no features, a malformed CSV, a bad start)."""


def _array(values: Any, dtype: Any) -> np.ndarray:
    return np.asarray(values if values is not None else [], dtype=dtype).reshape(-1)


@dataclass(frozen=True)
class Episode:
    """One episode's streams on one clock (int ns), each sorted by time.

    Features: ``feature_ns``, ``area``, ``dx``, ``lcf`` (largest-component fraction),
    ``mask_present``. Force: ``force_ns``, ``force_n`` (|F| [N]). Supervisor: ``safety_ns``,
    ``safety_level``, ``safety_reason``. DIMC: ``dimc_ns``, ``dimc_mode``.
    ``control_start_ns``: the start the stream itself declares (bag metadata), if any.
    """

    feature_ns: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    area: np.ndarray = field(default_factory=lambda: np.zeros(0))
    dx: np.ndarray = field(default_factory=lambda: np.zeros(0))
    lcf: np.ndarray = field(default_factory=lambda: np.zeros(0))
    mask_present: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))
    force_ns: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    force_n: np.ndarray = field(default_factory=lambda: np.zeros(0))
    safety_ns: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    safety_level: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    safety_reason: tuple[str, ...] = ()
    dimc_ns: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    dimc_mode: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    control_start_ns: int | None = None
    source: str = 'arrays'             # 'bag', 'csv' or 'arrays'
    force_source: str | None = None    # topic or column the force came from
    truncated: bool = False            # the bag ended before its footer or had damaged data
    messages: int | None = None        # messages read from the bag
    read_error: str = ''               # the bag reader's report

    def __post_init__(self) -> None:
        put = object.__setattr__
        groups = {'feature_ns': ('area', 'dx', 'lcf', 'mask_present'), 'force_ns': ('force_n',),
                  'safety_ns': ('safety_level', 'safety_reason'), 'dimc_ns': ('dimc_mode',)}
        types = {'area': float, 'dx': float, 'lcf': float, 'mask_present': bool,
                 'force_n': float, 'safety_level': np.int64, 'dimc_mode': np.int64}
        for key, rest in groups.items():
            t = _array(getattr(self, key), np.int64)
            order = np.argsort(t, kind='stable')
            put(self, key, t[order])
            for name in rest:
                if name == 'safety_reason':
                    vals = tuple(str(r) for r in self.safety_reason)
                    if len(vals) != t.size:
                        raise ValueError(f'Episode: {t.size} safety times but {len(vals)} '
                                         'reasons')
                    put(self, name, tuple(vals[i] for i in order))
                    continue
                v = _array(getattr(self, name), types[name])
                if v.size != t.size:
                    raise ValueError(f'Episode: {t.size} {key} but {v.size} {name}')
                put(self, name, v[order])

    @property
    def first_ns(self) -> int | None:
        """Time of the episode's first message on any stream."""
        firsts = [int(t[0]) for t in (self.feature_ns, self.force_ns, self.safety_ns,
                                      self.dimc_ns) if t.size]
        return min(firsts) if firsts else None

    @property
    def last_ns(self) -> int | None:
        lasts = [int(t[-1]) for t in (self.feature_ns, self.force_ns, self.safety_ns,
                                      self.dimc_ns) if t.size]
        return max(lasts) if lasts else None


@dataclass(frozen=True)
class EpisodeScore:
    """The score of one episode. Times in seconds from the start of control unless named
    otherwise; forces in N; None where the stream gave nothing to compute it from."""

    success: bool                          # the view became task-relevant
    time_to_first_view_s: float | None     # when the first 3 s run completed
    held_s: float                          # total time in runs of >= 3 s
    held_fraction: float                   # held_s / duration_s
    held_fraction_after_first_view: float  # held_s / (duration - first view + 3 s), <= 1
    duration_s: float
    frames: int                            # us/features frames scored
    start_ns: int                          # start of control, on the episode's clock
    start_from: str                        # 'start_ns', 'start_s', 'metadata', 'dimc/state',
    #                                        'us/features'
    start_offset_s: float                  # start of control after the episode's first message
    end_ns: int
    force_source: str | None
    force_samples: int                     # finite samples in the episode
    contact_at_s: float | None             # first |F| >= 1 N
    force_mean_n: float | None             # over the time in contact
    force_sd_n: float | None
    force_peak_n: float | None
    force_peak_at_s: float | None
    time_above_4_5_n_s: float | None       # |F| >= 4.5 N, sample-and-hold, gaps excluded
    time_above_5_n_s: float | None         # |F| >= 5 N
    force_gaps: int                        # stretches > 0.5 s without a force sample
    force_unknown_s: float                 # their total time in the episode
    supervisor_events: dict[str, int]      # level changes per level name
    supervisor_reasons: dict[str, int]     # level changes per 'LEVEL:reason'
    forced_retreats: int                   # 'RETREAT:force_retreat'
    dimc_mode_end: str | None              # None without dimc/state
    find_to_hold: int | None
    source: str
    bag_truncated: bool
    bag_messages: int | None
    bag_error: str

    def as_dict(self) -> dict[str, Any]:
        """A plain dict (JSON-ready: no NaN, dicts copied)."""
        return asdict(self)


# --- the core --------------------------------------------------------------------------------

def resolve_start(episode: Episode, *, start_s: float | None = None,
                  start_ns: int | None = None) -> tuple[int, str]:
    """(start of control [ns], which rule gave it); see the module docstring."""
    if start_s is not None and start_ns is not None:
        raise EpisodeError('give the start of control as start_s or start_ns, not both')
    first = episode.first_ns
    if first is None:
        raise EpisodeError('the episode has no messages')
    if start_ns is not None:
        return int(start_ns), 'start_ns'
    if start_s is not None:
        if not math.isfinite(start_s) or start_s < 0:
            raise EpisodeError(f'start_s must be a finite number >= 0, got {start_s}')
        return first + round(start_s * 1e9), 'start_s'
    if episode.control_start_ns is not None:
        return int(episode.control_start_ns), 'metadata'
    if episode.dimc_ns.size:
        return int(episode.dimc_ns[0]), DIMC_TOPIC
    if episode.feature_ns.size:
        return int(episode.feature_ns[0]), FEATURES_TOPIC
    raise EpisodeError('no start of control: no control_start_ns, dimc/state or us/features')


def _force_time(t: np.ndarray, f: np.ndarray, start: int, end: int,
                thresholds: tuple[float, ...]) -> tuple[list[int], int, int]:
    """Sample-and-hold time [ns] at or above each threshold within [start, end], the number of
    gaps (stretches > FORCE_MAX_GAP_S without a sample) and their time in the window."""
    max_gap = round(FORCE_MAX_GAP_S * 1e9)
    above = [0] * len(thresholds)
    gaps = unknown = 0
    inside = np.flatnonzero((t >= start) & (t <= end))
    if not inside.size:
        return above, (1 if end > start else 0), end - start
    lo, hi = int(inside[0]), int(inside[-1])
    k0 = lo - 1 if lo > 0 else lo          # a sample just before the start holds into it
    if k0 == lo and int(t[lo]) - start > max_gap:
        gaps += 1
        unknown += int(t[lo]) - start
    for k in range(k0, hi + 1):
        t0 = int(t[k])
        t1 = int(t[k + 1]) if k + 1 <= hi else end
        a, b = max(t0, start), min(t1, end)
        if b <= a:
            continue
        if t1 - t0 > max_gap:
            gaps += 1
            unknown += b - a
            continue
        for j, thr in enumerate(thresholds):
            if f[k] >= thr:
                above[j] += b - a
    return above, gaps, unknown


def _supervisor(episode: Episode, start: int, end: int) -> tuple[dict[str, int],
                                                                 dict[str, int]]:
    counts: dict[str, int] = {}
    reasons: dict[str, int] = {}
    level: str | None = None
    for t, lv, why in zip(episode.safety_ns, episode.safety_level, episode.safety_reason,
                          strict=True):
        if t > end:
            break
        name = LEVEL_NAMES.get(int(lv), str(int(lv)))
        if name != level and t >= start and (level is not None or name != 'OK'):
            counts[name] = counts.get(name, 0) + 1
            if why:
                key = f'{name}:{why}'
                reasons[key] = reasons.get(key, 0) + 1
        level = name
    return counts, reasons


def _dimc(episode: Episode, start: int, end: int) -> tuple[str | None, int | None]:
    if not episode.dimc_ns.size:
        return None, None
    keep = episode.dimc_ns <= end
    modes = episode.dimc_mode[keep]
    times = episode.dimc_ns[keep]
    if not modes.size:
        return None, 0
    transitions = (modes[:-1] == _FIND) & (modes[1:] == _HOLD) & (times[1:] >= start)
    last = int(modes[-1])            # the mode in force at the end (the last state published)
    return MODE_NAMES.get(last, str(last)), int(transitions.sum())


def score_episode(episode: Episode, *, start_s: float | None = None,
                  start_ns: int | None = None, duration_s: float | None = None) -> EpisodeScore:
    """Score ``episode`` from the start of control (see :func:`resolve_start`) for at most
    ``duration_s`` seconds. Raises :class:`EpisodeError` for an episode without features or a
    start after its last message."""
    if not episode.feature_ns.size:
        damaged = (f' (the bag is damaged or cut: {episode.messages} messages readable)'
                   if episode.truncated else '')
        raise EpisodeError(f'the episode has no us/features frames{damaged}')
    if duration_s is not None and not (math.isfinite(duration_s) and duration_s > 0):
        raise EpisodeError(f'duration_s must be a finite number > 0, got {duration_s}')
    start, start_from = resolve_start(episode, start_s=start_s, start_ns=start_ns)
    last = episode.last_ns
    assert last is not None
    if start > last:
        raise EpisodeError(f"the start of control ({start} ns) is after the episode's last "
                           f'message ({last} ns)')
    end = last if duration_s is None else min(last, start + round(duration_s * 1e9))
    duration = (end - start) * 1e-9

    view = ViewTracker()
    view.start_ns = start          # judged from the start of control, not the first frame
    sel = (episode.feature_ns >= start) & (episode.feature_ns <= end)
    for t, a, x, c, m in zip(episode.feature_ns[sel], episode.area[sel], episode.dx[sel],
                             episode.lcf[sel], episode.mask_present[sel], strict=True):
        view.update(int(t), shows_view(float(a), float(x), float(c), bool(m)))
    first = view.time_to_first_view_s()
    held = view.held_ns * 1e-9
    after = duration - first + HOLD_S if first is not None else 0.0

    finite = np.isfinite(episode.force_n)
    ft, fv = episode.force_ns[finite], episode.force_n[finite]
    fin = (ft >= start) & (ft <= end)
    contact = fin & (fv >= CONTACT_N)
    mean = sd = peak = peak_at = contact_at = None
    above: list[float | None] = [None, None]
    gaps = unknown = 0
    if fin.any():
        ns, gaps, unknown = _force_time(ft, fv, start, end, (FORCE_WARN_N, FORCE_RETREAT_N))
        above = [v * 1e-9 for v in ns]
    if contact.any():
        k0 = int(np.flatnonzero(contact)[0])
        idx = np.flatnonzero(fin)
        idx = idx[idx >= k0]
        f = fv[idx]
        contact_at = (int(ft[k0]) - start) * 1e-9
        mean, sd, peak = float(f.mean()), float(f.std()), float(f.max())
        peak_at = (int(ft[idx[int(f.argmax())]]) - start) * 1e-9

    counts, reasons = _supervisor(episode, start, end)
    mode_end, find_to_hold = _dimc(episode, start, end)
    first_ns = episode.first_ns
    assert first_ns is not None
    return EpisodeScore(
        success=first is not None, time_to_first_view_s=first, held_s=held,
        held_fraction=held / duration if duration > 0 else 0.0,
        held_fraction_after_first_view=min(1.0, held / after) if after > 0 else 0.0,
        duration_s=duration, frames=int(sel.sum()), start_ns=start, start_from=start_from,
        start_offset_s=(start - first_ns) * 1e-9, end_ns=end,
        force_source=episode.force_source if ft.size else None, force_samples=int(fin.sum()),
        contact_at_s=contact_at, force_mean_n=mean, force_sd_n=sd, force_peak_n=peak,
        force_peak_at_s=peak_at, time_above_4_5_n_s=above[0], time_above_5_n_s=above[1],
        force_gaps=gaps, force_unknown_s=unknown * 1e-9, supervisor_events=counts,
        supervisor_reasons=reasons, forced_retreats=reasons.get('RETREAT:force_retreat', 0),
        dimc_mode_end=mode_end, find_to_hold=find_to_hold, source=episode.source,
        bag_truncated=episode.truncated, bag_messages=episode.messages,
        bag_error=episode.read_error)


# --- loading ---------------------------------------------------------------------------------

def _stamp_ns(msg: Any, log_ns: int) -> int:
    s = msg.header.stamp
    ns = int(s.sec) * 1_000_000_000 + int(s.nanosec)
    return ns if ns else log_ns


def _decode(bm: Any) -> Any:
    """The rclpy message of a :class:`rus_bag.BagMessage`, None if its bytes are malformed."""
    try:
        return bm.message()
    except BagError:
        raise                          # the type is not installed: nothing will decode
    except ImportError as exc:
        raise BagError(f'reading messages needs rclpy: {exc}') from None
    except Exception:                  # rclpy raises its own types on malformed CDR
        return None


def load_bag(path: str | os.PathLike) -> Episode:
    """The streams of a rosbag2/MCAP bag (directory or ``.mcap`` file), read as far as valid.
    Messages that do not deserialize are skipped (counted in ``read_error``)."""
    try:
        reader = BagReader(path)
    except BagError as exc:
        raise EpisodeError(str(exc)) from None
    feats: list[tuple[int, float, float, float, bool]] = []
    force: list[tuple[int, float]] = []
    wrench: list[Any] = []
    safety: list[tuple[int, int, str]] = []
    dimc: list[tuple[int, int]] = []
    bad = 0
    topics = [FEATURES_TOPIC, DIMC_TOPIC, FORCE_TOPIC, WRENCH_TOPIC, SAFETY_TOPIC]
    try:
        for bm in reader.messages(topics):
            if bm.topic == '/' + WRENCH_TOPIC:
                wrench.append(bm)          # decoded only if there is no force/state
                continue
            m = _decode(bm)
            if m is None:
                bad += 1
                continue
            t = _stamp_ns(m, bm.log_time_ns)
            if bm.topic == '/' + FEATURES_TOPIC:
                feats.append((t, m.area, m.dx, m.largest_component_fraction, bool(m.valid)))
            elif bm.topic == '/' + FORCE_TOPIC:
                force.append((t, m.force_norm_n))
            elif bm.topic == '/' + SAFETY_TOPIC:
                safety.append((t, int(m.level), str(m.reason)))
            elif bm.topic == '/' + DIMC_TOPIC:
                dimc.append((t, int(m.mode)))
        force_source: str | None = FORCE_TOPIC if force else None
        if not force and wrench:
            force_source = WRENCH_TOPIC
            for bm in wrench:
                m = _decode(bm)
                if m is None:
                    bad += 1
                    continue
                f = m.wrench.force
                force.append((_stamp_ns(m, bm.log_time_ns), math.sqrt(f.x * f.x + f.y * f.y
                                                                      + f.z * f.z)))
    except BagError as exc:
        raise EpisodeError(str(exc)) from None
    report = reader.report
    start = reader.metadata.get(CONTROL_START_KEY)
    control_start = None
    if start is not None:
        try:
            control_start = int(start)
        except ValueError:
            raise EpisodeError(f'{path}: bag metadata {CONTROL_START_KEY} = {start!r} is not '
                               'integer nanoseconds') from None
    error = report.error
    if bad:
        error = '; '.join(filter(None, [error, f'{bad} messages did not deserialize']))
    fc = list(zip(*feats, strict=True)) or [[]] * 5
    oc = list(zip(*force, strict=True)) or [[]] * 2
    sc = list(zip(*safety, strict=True)) or [[]] * 3
    dc = list(zip(*dimc, strict=True)) or [[]] * 2
    return Episode(feature_ns=fc[0], area=fc[1], dx=fc[2], lcf=fc[3], mask_present=fc[4],
                   force_ns=oc[0], force_n=oc[1], safety_ns=sc[0], safety_level=sc[1],
                   safety_reason=tuple(sc[2]), dimc_ns=dc[0], dimc_mode=dc[1],
                   control_start_ns=control_start, source='bag', force_source=force_source,
                   truncated=report.truncated, messages=report.messages, read_error=error)


def load_csv(path: str | os.PathLike) -> Episode:
    """The per-frame features CSV of the module docstring. Raises :class:`EpisodeError`
    naming the column and the row (1 = the first row after the header) of the first bad
    cell."""
    path = Path(path)
    rows: list[tuple[int, float, float, float, bool, float]] = []
    prev = None
    for r in read_rows(path, CSV_COLUMNS, EpisodeError):
        t = r.time_ns('t_s')
        if prev is not None and t < prev:
            raise r.error('t_s', f'{r.text("t_s")} is earlier than the row before')
        prev = t
        rows.append((t, r.number('area'), r.number('dx'),
                     r.number('largest_component_fraction'), r.flag('mask_present'),
                     r.number('force_n', allow_empty=True)))
    if not rows:
        raise EpisodeError(f'{path}: no rows after the header')
    t, area, dx, lcf, mask, force = (list(c) for c in zip(*rows, strict=True))
    fa = np.asarray(force)
    keep = np.isfinite(fa)
    return Episode(feature_ns=t, area=area, dx=dx, lcf=lcf, mask_present=mask,
                   force_ns=np.asarray(t, np.int64)[keep], force_n=fa[keep], source='csv',
                   force_source='force_n')


def write_csv(path: str | os.PathLike, episode: Episode) -> Path:
    """The features of ``episode`` as the CSV :func:`load_csv` reads, each frame with the
    newest force sample at or before it (empty when there is none within FORCE_MAX_GAP_S)."""
    path = Path(path)
    idx = np.searchsorted(episode.force_ns, episode.feature_ns, side='right') - 1
    with open(path, 'w', newline='', encoding='utf-8') as f:
        w = csv.writer(f)
        w.writerow(CSV_COLUMNS)
        for i, t in enumerate(episode.feature_ns):
            k = int(idx[i])
            force = ''
            if k >= 0 and t - episode.force_ns[k] <= FORCE_MAX_GAP_S * 1e9 \
                    and math.isfinite(episode.force_n[k]):
                force = repr(float(episode.force_n[k]))
            w.writerow([format(Decimal(int(t)).scaleb(-9), 'f'), repr(float(episode.area[i])),
                        repr(float(episode.dx[i])), repr(float(episode.lcf[i])),
                        int(bool(episode.mask_present[i])), force])
    return path


def load_episode(path: str | os.PathLike) -> Episode:
    """A ``.csv`` file by :func:`load_csv`, anything else as a bag by :func:`load_bag`."""
    return load_csv(path) if Path(path).suffix.lower() == '.csv' else load_bag(path)


def score_file(path: str | os.PathLike, *, start_s: float | None = None,
               start_ns: int | None = None, duration_s: float | None = None) -> EpisodeScore:
    """:func:`score_episode` of :func:`load_episode`."""
    return score_episode(load_episode(path), start_s=start_s, start_ns=start_ns,
                         duration_s=duration_s)
