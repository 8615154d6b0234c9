"""Independent jobs (corpus sessions, lockstep episodes) through one interface: a local process
pool by default, a Dask distributed cluster when the user passes its address. ROS-free.

    with make_executor(address, workers=2) as ex:     # address None: the local pool
        for result in ex.map(fn, tasks):               # results in task order
            ...

``fn`` is a top-level (importable) function of one argument and each task and result is
picklable; on a cluster every worker must be able to import ``fn``'s module (the project's
packages installed in the workers' environment) and read the paths a task names (a filesystem
every worker sees). ``map`` yields results in task order whatever order they complete in, so a
run's reduction (sums, rows written) is the same on any backend and any number of workers; it
holds at most the results that completed ahead of the next one in order. A task that raises
stops the map with :class:`TaskFailed`, which names the task (its index and label) and chains
the task's own exception.

Addresses (``make_executor``'s ``address``):

- ``None`` or ``''``: :class:`LocalPool`, ``workers`` processes (``spawn``); with one worker or
  one task the tasks run inline in this process.
- ``'tcp://HOST:PORT'`` (or any address ``distributed.Client`` takes, e.g. ``HOST:8786``): the
  Dask scheduler at that address (``dask scheduler`` and ``dask worker tcp://HOST:8786`` on the
  machines); :class:`DaskExecutor`.
- ``'local'`` or ``'dask-local:N'``: a Dask ``LocalCluster`` of ``workers`` (or ``N``) worker
  processes with one thread each on 127.0.0.1, started here and closed with the executor (Dask
  on one machine, without setting up a scheduler).

Dask is imported only for a Dask address, so the local pool needs nothing beyond the standard
library. ``python -m rus_common.executor ADDRESS`` checks a cluster: it runs seeded numpy tasks
through the local pool and through ADDRESS and says whether every result is bit-identical.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import sys
from collections.abc import Callable, Iterator, Sequence
from typing import Any, Protocol, TypeVar

T = TypeVar('T')
R = TypeVar('R')

CONNECT_TIMEOUT_S = 10.0
"""How long :class:`DaskExecutor` waits for the scheduler at an address (a LocalCluster it starts
has distributed's own start-up timeout)."""


class ExecutorError(RuntimeError):
    """An executor could not be set up: bad address, unreachable scheduler, Dask missing."""


class TaskFailed(RuntimeError):
    """Task ``index`` (of ``total``) raised; ``__cause__`` is its exception."""

    def __init__(self, index: int, total: int, label: str, exc: BaseException) -> None:
        self.index, self.total, self.label = index, total, label
        super().__init__(f'task {index} of {total} ({label}) failed: '
                         f'{type(exc).__name__}: {exc}')


def task_label(task: Any, limit: int = 120) -> str:
    """A task's repr, cut to ``limit`` characters (the default label in :class:`TaskFailed`)."""
    text = repr(task)
    return text if len(text) <= limit else text[:limit - 3] + '...'


class Executor(Protocol):
    """What every backend offers. Use it as a context manager (``close`` on exit)."""

    def map(self, fn: Callable[[T], R], tasks: Sequence[T], *,
            label: Callable[[T], str] = task_label) -> Iterator[R]:
        """``fn(task)`` for every task, yielded in task order; ``label(task)`` names a failed
        task in :class:`TaskFailed`."""
        ...

    def describe(self) -> str:
        """One line for logs: the backend and its size."""
        ...

    def close(self) -> None: ...

    def __enter__(self) -> Executor: ...

    def __exit__(self, *exc: object) -> None: ...


class _Closing:
    """``with``: ``close()`` on exit."""

    def __enter__(self):
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class LocalPool(_Closing):
    """``workers`` processes on this machine (started with ``spawn`` on the first map that needs
    them, kept until ``close``); one worker or one task runs inline."""

    def __init__(self, workers: int = 2) -> None:
        if workers < 1:
            raise ValueError(f'LocalPool: workers must be >= 1, got {workers}')
        self.workers = workers
        self._pool: Any = None

    def map(self, fn: Callable[[T], R], tasks: Sequence[T], *,
            label: Callable[[T], str] = task_label) -> Iterator[R]:
        tasks = list(tasks)
        if self.workers <= 1 or len(tasks) <= 1:
            for i, t in enumerate(tasks):
                try:
                    r = fn(t)
                except Exception as exc:
                    raise TaskFailed(i, len(tasks), label(t), exc) from exc
                yield r
            return
        if self._pool is None:
            # spawn, not fork: a forked worker inherits locks held by the parent's other threads
            # (ONNX Runtime's pool, rclpy executors in a test process) and can hang on them.
            self._pool = mp.get_context('spawn').Pool(self.workers)
        it = self._pool.imap(fn, tasks, chunksize=1)
        done = False
        try:
            for i, t in enumerate(tasks):
                try:
                    r = next(it)
                except Exception as exc:
                    raise TaskFailed(i, len(tasks), label(t), exc) from exc
                yield r
            done = True
        finally:
            if not done:          # a failed task or a consumer that stopped: drop the rest
                self.close()

    def describe(self) -> str:
        return f'local process pool, {self.workers} worker(s)'

    def close(self) -> None:
        if self._pool is not None:
            # terminate, as Pool's own __exit__ does: a map left early (a failed task, a consumer
            # that stopped) must not wait for the tasks still queued.
            self._pool.terminate()
            self._pool.join()
            self._pool = None


class _Call:
    """``fn`` and one task, opaque to Dask: it unpacks tuples, lists and dicts among a submit's
    arguments (and reads a tuple that starts with a callable as a task of its graph spec)."""

    __slots__ = ('fn', 'task')

    def __init__(self, fn: Callable, task: Any) -> None:
        self.fn, self.task = fn, task

    def __getstate__(self) -> tuple:
        return self.fn, self.task

    def __setstate__(self, state: tuple) -> None:
        self.fn, self.task = state


def _run(call: _Call) -> Any:
    return call.fn(call.task)


def _import_distributed():
    try:
        import distributed
    except ImportError as exc:
        raise ExecutorError('a cluster address needs Dask distributed: pip install dask '
                            'distributed (both are in requirements.in)') from exc
    return distributed


def local_cluster_workers(address: str, workers: int) -> int | None:
    """Worker count of a ``'local'`` / ``'dask-local:N'`` address, None for any other."""
    if address == 'local' or address == 'dask-local':
        return workers
    if address.startswith('dask-local:'):
        n = address.split(':', 1)[1]
        if not n.isdigit() or int(n) < 1:
            raise ExecutorError(f"cluster address '{address}': N in dask-local:N must be an "
                                'integer >= 1')
        return int(n)
    return None


def _connect(client_type: type, target: Any, timeout_s: float) -> Any:
    """``Client(target)``, closed here when it fails. A Client whose ``__init__`` raised is
    otherwise closed by its ``__del__`` whenever the garbage collector gets to it, and that
    takes distributed's LoopRunner class lock: collected while the next Client or LocalCluster
    holds that lock, it deadlocks the thread (seen: a LocalCluster start after a refused address
    hung until a timeout killed it)."""
    client = client_type.__new__(client_type)
    try:
        client.__init__(target, timeout=timeout_s, set_as_default=False)
    except BaseException:
        with contextlib.suppress(Exception):
            client.close()
        raise
    return client


class DaskExecutor(_Closing):
    """Tasks on a Dask distributed cluster: the scheduler at ``address``, or a LocalCluster that
    this object starts (``'local'``, ``'dask-local:N'``) and closes."""

    def __init__(self, address: str, workers: int = 2,
                 connect_timeout_s: float = CONNECT_TIMEOUT_S) -> None:
        distributed = _import_distributed()
        self.address = address
        self._cluster: Any = None
        n_local = local_cluster_workers(address, workers)
        try:
            if n_local is not None:
                self._cluster = distributed.LocalCluster(
                    n_workers=n_local, threads_per_worker=1, processes=True, host='127.0.0.1',
                    dashboard_address=None)
                target: Any = self._cluster
            else:
                target = address
            self.client = _connect(distributed.Client, target, connect_timeout_s)
        except Exception as exc:
            if self._cluster is not None:
                self._cluster.close()
            what = (f'could not start a Dask LocalCluster of {n_local} worker(s)'
                    if n_local is not None else
                    f"could not connect to the Dask scheduler at '{address}' (waited at most "
                    f'{connect_timeout_s:g} s)')
            raise ExecutorError(f'{what}: {type(exc).__name__}: {exc}') from exc

    def map(self, fn: Callable[[T], R], tasks: Sequence[T], *,
            label: Callable[[T], str] = task_label) -> Iterator[R]:
        tasks = list(tasks)
        futures: list[Any] = [self.client.submit(_run, _Call(fn, t), pure=False)
                              for t in tasks]
        try:
            for i, (t, fut) in enumerate(zip(tasks, futures, strict=True)):
                try:
                    r = fut.result()
                except Exception as exc:
                    raise TaskFailed(i, len(tasks), label(t), exc) from exc
                futures[i] = None         # the cluster may drop the result now
                fut.release()
                yield r
        finally:
            pending = [f for f in futures if f is not None]
            if pending:
                self.client.cancel(pending)

    def describe(self) -> str:
        try:
            threads = self.client.nthreads()
        except Exception:
            threads = {}
        size = f'{len(threads)} worker(s), {sum(threads.values())} thread(s)'
        if self._cluster is not None:
            return f'Dask LocalCluster at {self._cluster.scheduler_address}, {size}'
        return f'Dask cluster at {self.address}, {size}'

    def close(self) -> None:
        self.client.close()
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None


def make_executor(address: str | None = None, workers: int = 2, *,
                  connect_timeout_s: float = CONNECT_TIMEOUT_S) -> LocalPool | DaskExecutor:
    """The executor for ``address`` (module docstring): None or '' is the local pool of
    ``workers`` processes; anything else is Dask (``workers`` sizes only a ``'local'``
    cluster). Raises :class:`ExecutorError` when the cluster cannot be reached or started."""
    if workers < 1:
        raise ValueError(f'make_executor: workers must be >= 1, got {workers}')
    if not address:
        return LocalPool(workers)
    return DaskExecutor(address.strip(), workers, connect_timeout_s)


# --- a cluster check: the same seeded numpy tasks here and there ----------------------------

def check_task(seed_n: tuple[int, int]) -> dict[str, Any]:
    """A deterministic, non-trivial numpy job: a seeded random walk of ``n`` steps, its sorted
    values, power spectrum, histogram and a least-squares fit; bit-identical wherever it runs
    with the same numpy."""
    import numpy as np

    seed, n = seed_n
    rng = np.random.default_rng(seed)
    walk = np.cumsum(rng.standard_normal((n, 3)), axis=0)
    spectrum = np.abs(np.fft.rfft(walk[:, 0])) ** 2
    hist, edges = np.histogram(walk[:, 1], bins=32)
    a = np.column_stack([np.ones(n), np.arange(n, dtype=float)])
    coef = np.linalg.lstsq(a, walk[:, 2], rcond=None)[0]
    return {'seed': seed, 'sorted': np.sort(walk, axis=0), 'spectrum': spectrum,
            'hist': hist, 'edges': edges, 'coef': coef, 'sum': float(walk.sum())}


def same_results(a: dict[str, Any], b: dict[str, Any]) -> bool:
    """Two :func:`check_task` results are equal bit for bit."""
    import numpy as np

    if a.keys() != b.keys():
        return False
    for k in a:
        x, y = a[k], b[k]
        if isinstance(x, np.ndarray):
            if not (isinstance(y, np.ndarray) and x.dtype == y.dtype and x.shape == y.shape
                    and x.tobytes() == y.tobytes()):
                return False
        elif type(x) is not type(y) or repr(x) != repr(y):
            return False
    return True


def main(argv: list[str] | None = None) -> int:
    import argparse

    p = argparse.ArgumentParser(prog='python -m rus_common.executor',
                                description="Check that a cluster gives the local pool's "
                                'results bit for bit.')
    p.add_argument('address', help="a Dask scheduler address (tcp://HOST:8786), 'local' or "
                   "'dask-local:N'")
    p.add_argument('--tasks', type=int, default=8)
    p.add_argument('--workers', type=int, default=2)
    args = p.parse_args(argv)
    tasks = [(seed, 20_000 + 1_000 * seed) for seed in range(args.tasks)]
    with make_executor(None, args.workers) as ex:
        here = list(ex.map(check_task, tasks))
    try:
        with make_executor(args.address, args.workers) as ex:
            print(ex.describe())
            there = list(ex.map(check_task, tasks))
    except (ExecutorError, TaskFailed) as exc:
        print(exc, file=sys.stderr)
        return 2
    bad = [i for i, (a, b) in enumerate(zip(here, there, strict=True)) if not same_results(a, b)]
    print(f'{len(tasks) - len(bad)} of {len(tasks)} results bit-identical'
          + (f'; differ: tasks {bad}' if bad else ''))
    return 1 if bad else 0


if __name__ == '__main__':
    sys.exit(main())
