"""A demonstration corpus on disk and one pass over a session bag.

Corpus layout (the contract with ``sim_datasets.demos`` and a real Sonologger export)::

    mount.yaml            R_PS: the once-per-mount sensor -> probe rotation, 3x3 row-major
    sessions/<id>/        one rosbag2-style bag per session (metadata.yaml + .mcap)
    corpus.yaml, truth/   the generator's ground truth: never read here

:func:`read_session` makes one pass over a bag (a generator over its messages, one MCAP chunk in
memory at a time) and keeps what the analysis needs: the IMU as arrays (a session is minutes
long, so tens of thousands of 200 Hz samples at most) and, per frame, its stamp and a small
decimated copy for the frame-to-frame change. Full frames are not kept: the features need only
a few frames per move, read again later by time window (:func:`read_frames`).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np
import yaml

from dataset_tools.decode import DecodeError, decode_image, decode_imu_batch
from dataset_tools.errors import DatasetError

IMU_TOPIC = 'sonologger/imu'
IMAGE_TOPIC = 'us/image_raw'
FRAME_SHAPE = (512, 128)
DECIMATE = (4, 2)            # rows (samples), cols (beams) of the change image


class CorpusError(DatasetError):
    """The corpus directory or its mount calibration is unusable."""


def list_sessions(corpus: Path | str) -> list[str]:
    """Session ids: the directories under ``sessions/``, sorted."""
    root = Path(corpus) / 'sessions'
    if not root.is_dir():
        raise CorpusError(f'{corpus}: no sessions/ directory')
    return sorted(p.name for p in root.iterdir() if p.is_dir() or p.suffix == '.mcap')


def session_path(corpus: Path | str, session: str) -> Path:
    return Path(corpus) / 'sessions' / session


def load_mount(corpus: Path | str) -> np.ndarray:
    """R_PS (3x3) from ``mount.yaml``; checked to be a rotation."""
    path = Path(corpus) / 'mount.yaml'
    try:
        doc = yaml.safe_load(path.read_text())
        r = np.asarray(doc['R_PS'], float).reshape(3, 3)
    except (OSError, yaml.YAMLError, KeyError, TypeError, ValueError) as exc:
        raise CorpusError(f'{path}: cannot read R_PS (3x3 row-major list): {exc}') from None
    if not np.all(np.isfinite(r)) or not np.allclose(r @ r.T, np.eye(3), atol=1e-4) \
            or np.linalg.det(r) < 0.0:
        raise CorpusError(f'{path}: R_PS is not a rotation matrix')
    return r


class ImuArrays(NamedTuple):
    """IMU samples in stamp order: ``t_ns`` (N,) int64; ``quat`` (N, 4) x, y, z, w of R_ES;
    ``gyro`` (N, 3) rad/s and ``accel`` (N, 3) m/s^2 in the sensor frame."""

    t_ns: np.ndarray
    quat: np.ndarray
    gyro: np.ndarray
    accel: np.ndarray


class FrameSeries(NamedTuple):
    """Per accepted frame: stamp (int64 ns, the host arrival time) and the mean absolute
    difference to the previous frame (gray levels, NaN for the first)."""

    t_ns: np.ndarray
    change: np.ndarray


@dataclass(frozen=True)
class ReadInfo:
    """How a session's bag read: messages yielded, the reader's report, frames dropped."""

    messages: int
    truncated: bool
    error: str
    last_log_time_ns: int | None
    bad_frames: int
    bad_imu: int
    corrupt_chunks: int = 0


class SessionData(NamedTuple):
    imu: ImuArrays
    frames: FrameSeries
    info: ReadInfo


def _stamp(stamp_ns: int, log_time_ns: int) -> int:
    return stamp_ns if stamp_ns > 0 else log_time_ns


def read_session(bag: Path | str) -> SessionData:
    """One pass over a session bag. A truncated or damaged bag yields what is valid (the
    reason is in ``info``); a missing or non-MCAP path raises :class:`rus_bag.BagError`."""
    from rus_bag import BagReader

    reader = BagReader(bag)
    imu_raw: list[bytes] = []
    imu_log: list[int] = []
    t_fr: list[int] = []
    change: list[float] = []
    prev: np.ndarray | None = None
    bad_frames = 0
    dr, dc = DECIMATE
    for m in reader.messages([IMU_TOPIC, IMAGE_TOPIC]):
        if m.topic.endswith(IMU_TOPIC):
            imu_raw.append(m.data)
            imu_log.append(m.log_time_ns)
        else:
            try:
                f = decode_image(m.data)
            except DecodeError:
                bad_frames += 1
                continue
            if f.pixels is None or f.pixels.shape != FRAME_SHAPE:
                bad_frames += 1
                continue
            small = f.pixels[::dr, ::dc].astype(np.int16)
            change.append(math.nan if prev is None
                          else float(np.abs(small - prev).mean()))
            prev = small
            t_fr.append(_stamp(f.stamp_ns, m.log_time_ns))
    # IMU: decoded in one batch (a per-message struct decode was a third of the read).
    stamp, q, w, a, ok = decode_imu_batch(imu_raw)
    ok &= np.isfinite(q).all(1) & np.isfinite(w).all(1) & np.isfinite(a).all(1)
    bad_imu = int((~ok).sum())
    t = np.where(stamp > 0, stamp, np.asarray(imu_log, np.int64).reshape(-1))[ok]
    q, w, a = q[ok], w[ok], a[ok]
    rep = reader.report
    order = np.argsort(t, kind='stable')
    imu = ImuArrays(t[order].astype(np.int64), q[order], w[order], a[order])
    frames = FrameSeries(np.asarray(t_fr, np.int64), np.asarray(change, float))
    info = ReadInfo(rep.messages, rep.truncated, rep.error, rep.last_log_time_ns, bad_frames,
                    bad_imu, rep.corrupt_chunks)
    return SessionData(imu, frames, info)


def read_frames(bag: Path | str,
                windows: list[tuple[int, int]]) -> Iterator[tuple[int, np.ndarray]]:
    """(stamp_ns, polar frame) of the valid mono8 frames whose log time lies in one of the
    ``[start_ns, stop_ns)`` windows; only the chunks overlapping a window are decompressed."""
    from rus_bag import BagReader

    reader = BagReader(bag)
    for start, stop in windows:
        for m in reader.messages([IMAGE_TOPIC], start_ns=start, stop_ns=stop):
            try:
                f = decode_image(m.data)
            except DecodeError:
                continue
            if f.pixels is not None and f.pixels.shape == FRAME_SHAPE:
                yield _stamp(f.stamp_ns, m.log_time_ns), f.pixels
