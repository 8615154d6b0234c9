"""The executor interface: results in task order, a failed task named, a bad cluster address
refused at once, and the same seeded numpy jobs bit-identical on the local process pool and on
a Dask cluster (a LocalCluster of two worker processes on 127.0.0.1, reached by its address as
a real cluster would be)."""

from __future__ import annotations

import math
import time
from collections.abc import Iterator

import distributed
import numpy as np
import pytest

from rus_common.executor import (
    DaskExecutor,
    ExecutorError,
    LocalPool,
    TaskFailed,
    check_task,
    local_cluster_workers,
    make_executor,
    same_results,
)

# The first task is ~500x the others: on two workers the later ones finish first.
UNEVEN = [(0, 600_000), (1, 1_000), (2, 1_000), (3, 1_000), (4, 1_000)]
SEEDED = [(seed, 20_000 + 7_000 * seed) for seed in range(6)]


@pytest.fixture(scope='module')
def cluster() -> Iterator[distributed.LocalCluster]:
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host='127.0.0.1', dashboard_address=None) as c:
        yield c


def assert_bit_identical(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for k, x in a.items():
        y = b[k]
        if isinstance(x, np.ndarray):
            assert (x.dtype, x.shape) == (y.dtype, y.shape), k
            assert x.tobytes() == y.tobytes(), k
        else:
            assert type(x) is type(y) and repr(x) == repr(y), k


@pytest.mark.parametrize('workers', [1, 2])
def test_local_pool_yields_in_task_order(workers: int) -> None:
    with make_executor(None, workers) as ex:
        assert isinstance(ex, LocalPool)
        got = list(ex.map(check_task, UNEVEN))
        assert [r['seed'] for r in got] == [0, 1, 2, 3, 4]
        again = list(ex.map(check_task, UNEVEN[1:]))          # the pool serves a second map
    for r, s in zip(got[1:], again, strict=True):
        assert_bit_identical(r, s)


def test_one_worker_or_one_task_runs_inline() -> None:
    # A lambda cannot be pickled to a worker process: these ran here.
    with LocalPool(1) as ex:
        assert list(ex.map(lambda t: 2 * t, [1, 2, 3])) == [2, 4, 6]
    with LocalPool(2) as ex:
        assert list(ex.map(lambda t: -t, [5])) == [-5]
        assert ex._pool is None


@pytest.mark.parametrize('workers', [1, 2])
def test_a_failed_task_is_named(workers: int) -> None:
    with make_executor(None, workers) as ex:
        with pytest.raises(TaskFailed, match=r'task 1 of 3 \(-1\.0\) failed: ValueError') as e:
            list(ex.map(math.sqrt, [4.0, -1.0, 9.0]))
        assert e.value.index == 1 and isinstance(e.value.__cause__, ValueError)
        with pytest.raises(TaskFailed, match=r'task 2 of 3 \(the one at -2\)'):
            list(ex.map(math.sqrt, [1.0, 4.0, -2.0], label=lambda t: f'the one at {t:g}'))


def test_a_map_left_early_stops_the_pool() -> None:
    ex = LocalPool(2)
    it = ex.map(check_task, UNEVEN)
    next(it)
    it.close()
    assert ex._pool is None
    ex.close()


@pytest.mark.timeout(30)
def test_a_bad_cluster_address_fails_clearly_and_fast() -> None:
    t0 = time.monotonic()
    with pytest.raises(ExecutorError, match=r"scheduler at 'tcp://127\.0\.0\.1:1'.*Timed out"):
        make_executor('tcp://127.0.0.1:1', connect_timeout_s=2.0)
    assert time.monotonic() - t0 < 8.0
    with pytest.raises(ExecutorError, match="'nonsense'"):
        make_executor('nonsense')
    with pytest.raises(ExecutorError, match="'dask-local:x'"):
        make_executor('dask-local:x')


def test_local_cluster_addresses() -> None:
    assert local_cluster_workers('local', 3) == 3
    assert local_cluster_workers('dask-local:4', 3) == 4
    assert local_cluster_workers('tcp://127.0.0.1:8786', 3) is None
    with pytest.raises(ExecutorError):
        local_cluster_workers('dask-local:0', 3)


@pytest.mark.timeout(60)
def test_dask_cluster_gives_the_local_pools_results_bit_for_bit(cluster) -> None:
    with make_executor(None, 2) as ex:
        here = list(ex.map(check_task, SEEDED))
    with make_executor(cluster.scheduler_address) as ex:
        assert isinstance(ex, DaskExecutor)
        assert ex.describe() == (f'Dask cluster at {cluster.scheduler_address}, 2 worker(s), '
                                 '2 thread(s)')
        there = list(ex.map(check_task, SEEDED))
        # ... and in task order when the first task is the slowest.
        assert [r['seed'] for r in ex.map(check_task, UNEVEN)] == [0, 1, 2, 3, 4]
    assert len(here) == len(there) == len(SEEDED)
    for a, b in zip(here, there, strict=True):
        assert_bit_identical(a, b)
        assert same_results(a, b)
    # Not trivially equal: the seeds give different walks.
    assert not same_results(here[0], here[1])


@pytest.mark.timeout(60)
def test_a_failed_task_on_the_cluster_is_named(cluster) -> None:
    with make_executor(cluster.scheduler_address) as ex:
        with pytest.raises(TaskFailed, match=r'task 1 of 3 \(-1\.0\) failed: ValueError'):
            list(ex.map(math.sqrt, [4.0, -1.0, 9.0]))
        # Tuples, lists and dicts reach the task as they are (Dask unpacks them otherwise).
        assert list(ex.map(len, [(math.sqrt, 1), [3], {'a': 1}])) == [2, 1, 1]
