"""Writing a demonstration corpus: one rus_bag bag per session, the truth, corpus.yaml, mount.yaml.

Layout (binding for dataset_tools; demos/README.md):

    <out>/corpus.yaml              scenario (the truth), seed, session ids, counts, truth summary
    <out>/mount.yaml               R_PS (sensor -> probe, 3x3 row-major): known to the analysis
    <out>/sessions/<id>/           a bag: sonologger/imu (sensor_msgs/Imu, 200 Hz),
                                   us/image_raw (sensor_msgs/Image mono8 polar, 10 Hz)
    <out>/truth/<id>.json          per-session truth (scoring only; never read by the analysis)

Sessions are independent (seeded by (seed, index)), so they are generated in worker processes.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterable
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from sim_datasets.demos import stats
from sim_datasets.demos.params import DemoConfig
from sim_datasets.demos.session import SessionData, session_id, simulate_session

IMU_TOPIC = 'sonologger/imu'
IMAGE_TOPIC = 'us/image_raw'
IMU_FRAME = 'sonologger_imu'
IMAGE_FRAME = 'probe'


def _time(t_ns: int) -> Any:
    from builtin_interfaces.msg import Time

    return Time(sec=int(t_ns // 1_000_000_000), nanosec=int(t_ns % 1_000_000_000))


def write_session_bag(path: Path, data: SessionData) -> dict[str, int]:
    """The session's bag at ``path`` (a new directory); log time = header stamp. Returns the
    topic counts."""
    from sensor_msgs.msg import Imu

    from rus_bag import BagWriter
    from rus_common.images import mono8_image
    gyro, acc, quat = data.imu_gyro_rad_s, data.imu_accel_m_s2, data.imu_quat_wxyz
    imu_t = data.imu_stamps_ns
    img_t = data.frame_stamps_ns
    with BagWriter(path, compression='zstd',
                   metadata={'generator': 'sim_datasets.demos', 'session': data.session_id}
                   ) as bag:
        i = k = 0
        while i < imu_t.size or k < img_t.size:
            if k >= img_t.size or (i < imu_t.size and imu_t[i] <= img_t[k]):
                m = Imu()
                m.header.stamp = _time(int(imu_t[i]))
                m.header.frame_id = IMU_FRAME
                q = m.orientation
                q.w, q.x, q.y, q.z = (float(v) for v in quat[i])
                w, a = m.angular_velocity, m.linear_acceleration
                w.x, w.y, w.z = (float(v) for v in gyro[i])
                a.x, a.y, a.z = (float(v) for v in acc[i])
                bag.write(IMU_TOPIC, m, int(imu_t[i]))
                i += 1
            else:
                m = mono8_image(data.frames[k], _time(int(img_t[k])), IMAGE_FRAME)
                bag.write(IMAGE_TOPIC, m, int(img_t[k]))
                k += 1
        return bag.topic_counts()


def _json_default(v: Any) -> Any:
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    if isinstance(v, np.bool_):
        return bool(v)
    raise TypeError(f'not JSON serialisable: {type(v).__name__}')


def generate_one(cfg: DemoConfig, index: int, out: Path) -> dict[str, Any]:
    """Simulate session ``index``, write its bag and truth file; return its truth."""
    data = simulate_session(cfg, index)
    write_session_bag(out / 'sessions' / data.session_id, data)
    (out / 'truth' / f'{data.session_id}.json').write_text(
        json.dumps(data.truth, default=_json_default))
    return data.truth


def _worker(args: tuple[dict[str, Any], int, str]) -> dict[str, Any]:
    doc, index, out = args
    return generate_one(DemoConfig.from_dict(doc), index, Path(out))


def mount_document(cfg: DemoConfig) -> dict[str, Any]:
    R = cfg.mount.R_PS()
    return {'R_PS': [[float(v) for v in row] for row in R],
            'convention': 'v_probe = R_PS v_sensor (sensor -> probe); R_WS = R_WP R_PS; '
                          'label theta_ab = log(R_PS R_ES(a)^T R_ES(b) R_PS^T)^vee',
            'probe_frame': 'x lateral (+x = image right), y elevational, z beam into tissue',
            'sensor_frame_id': IMU_FRAME}


def generate_corpus(cfg: DemoConfig, out: str | os.PathLike, *, workers: int = 2,
                    progress: Callable[[Iterable[Any], int], Iterable[Any]] | None = None
                    ) -> dict[str, Any]:
    """Generate ``cfg.sessions`` sessions under ``out`` (which must not hold a corpus yet).
    Returns the truth summary that is also written to corpus.yaml."""
    out = Path(out)
    if (out / 'sessions').exists() and any((out / 'sessions').iterdir()):
        raise FileExistsError(f'{out}: already holds sessions; corpora are never overwritten')
    (out / 'sessions').mkdir(parents=True, exist_ok=True)
    (out / 'truth').mkdir(exist_ok=True)
    (out / 'mount.yaml').write_text(yaml.safe_dump(mount_document(cfg), sort_keys=False))
    doc = cfg.to_dict()
    jobs = [(doc, i, str(out)) for i in range(cfg.sessions)]
    if workers > 1 and cfg.sessions > 1:
        with get_context('spawn').Pool(min(workers, cfg.sessions)) as pool:
            it = pool.imap(_worker, jobs)
            truths = list(progress(it, len(jobs)) if progress else it)
    else:
        it = map(_worker, jobs)
        truths = list(progress(it, len(jobs)) if progress else it)
    summary = stats.summary(truths, cfg.operator)
    corpus = {'generator': 'sim_datasets.demos', 'scenario': doc,
              'session_ids': [session_id(i) for i in range(cfg.sessions)],
              'counts': summary['counts'],
              'truth_summary': {k: v for k, v in summary.items() if k != 'counts'},
              'mount': mount_document(cfg)}
    (out / 'corpus.yaml').write_text(yaml.safe_dump(_finite(corpus), sort_keys=False))
    return summary


def _finite(v: Any) -> Any:
    """NaN -> None, so corpus.yaml stays plain YAML."""
    if isinstance(v, dict):
        return {k: _finite(x) for k, x in v.items()}
    if isinstance(v, list):
        return [_finite(x) for x in v]
    if isinstance(v, float) and v != v:
        return None
    return v
