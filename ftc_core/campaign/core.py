"""A campaign: many closed-loop cases around a base scenario, run on local processes or a Dask cluster.

The cases (:mod:`.design`) go out in chunks, at most :data:`IN_FLIGHT_PER_SLOT`
chunks per worker at a time; each finished chunk is written into the
preallocated table (:class:`.result.TableBuilder`) and dropped. Memory therefore
stays at the table itself, whatever the number of cases, and the table is the
same whichever worker ran which chunk.

A chunk is a stride of case indices, ``range(j, n, m)`` for chunk ``j`` of ``m``:
neighbouring cases cost alike (a severe fault makes the cases of its corner of
the grid up to 100 times slower), so consecutive chunks would leave one worker with the
expensive corner at the end while the others wait; strided chunks cost alike.
A cancelled run therefore returns a uniform sample of the campaign.
"""
from __future__ import annotations

import concurrent.futures as cf
import itertools
import multiprocessing as mp
import os
import signal
import sys
import threading
import time
import types
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from multiprocessing import util as mp_util
from multiprocessing.connection import Connection
from typing import Protocol

from tqdm import tqdm

from ..arguments import require
from ..budget import check_work
from ..scenario import ParameterError, Scenario
from . import cases
from .cases import run_chunk
from .design import MAX_CASES, Design, Factorial, Sampled
from .result import CampaignResult, TableBuilder

IN_FLIGHT_PER_SLOT = 2
"""Chunks submitted per worker at a time: one running, one queued, so no worker waits for the next."""
CHUNKS_PER_SLOT = 8
"""A campaign is cut into at least this many chunks per worker (balance, progress, cancellation)."""
MAX_CHUNK = 16
"""Largest chunk [cases]: large enough that a task's overhead does not show (on a Dask cluster too),
short enough for the balance between workers and a prompt cancel (docs/performance.md)."""
POLL_SECONDS = 0.1
"""How often the run looks at its cancel flag while it waits for chunks."""


class Flag(Protocol):
    """Anything with ``is_set()``, such as :class:`threading.Event`."""

    def is_set(self) -> bool: ...


def default_workers() -> int:
    """The number of cores this process may use."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


if "forkserver" in mp.get_all_start_methods():
    from multiprocessing.context import ForkServerContext as _Context
    from multiprocessing.context import ForkServerProcess as _Process
else:                                                     # Windows
    from multiprocessing.context import SpawnContext as _Context
    from multiprocessing.context import SpawnProcess as _Process


@contextmanager
def _main_hidden() -> Iterator[None]:
    """Meanwhile, ``__main__`` is an empty module: a process started now does not import the main script."""
    main = sys.modules["__main__"]
    sys.modules["__main__"] = types.ModuleType("__main__")
    try:
        yield
    finally:
        sys.modules["__main__"] = main


class _WorkerProcess(_Process):
    """A worker process that does not re-run the caller's main script or module.

    multiprocessing imports the parent's ``__main__`` in every new process so that
    functions defined there can be unpickled; a worker runs nothing but
    :func:`~.cases.run_chunk`, and re-running a script without an
    ``if __name__ == "__main__":`` guard would start the campaign again in the
    worker (a script piped to ``python -`` cannot be re-run at all).
    """

    @staticmethod
    def _Popen(process_obj):
        with _main_hidden():
            return _Process._Popen(process_obj)


class _WorkerContext(_Context):
    Process = _WorkerProcess


def _start_worker(lifeline: Connection) -> None:
    """Leave Ctrl-C to the parent, which stops the campaign, and exit when the parent is gone."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_exit_with_parent, args=(lifeline,), daemon=True, name="lifeline").start()


def _exit_with_parent(lifeline: Connection) -> None:
    """Wait for the end of the pipe whose other end the parent holds, then end this process.

    Nothing is ever sent: ``recv`` returns when the parent closes its end, dies or is killed.
    The process's multiprocessing finalizers run first: they release the named semaphores it
    holds (numba's lock of its thread pool), which the resource tracker would report as leaked.
    """
    try:
        lifeline.recv()
    except (EOFError, OSError):
        pass
    try:
        mp_util._run_finalizers(0)
    finally:
        os._exit(1)


class LocalPool(cf.ProcessPoolExecutor):
    """Worker processes for campaigns on this machine (see :func:`local_pool`).

    Each worker holds one end of a pipe (the *lifeline*) whose other end this pool
    holds, and exits as soon as that end closes: when the parent exits, is killed
    (SIGTERM, SIGKILL) or calls :meth:`terminate`.
    """

    def __init__(self, workers: int | None = None):
        context = _WorkerContext()
        if context.get_start_method() == "forkserver":
            context.set_forkserver_preload([cases.__name__])
        lifeline, self._lifeline = context.Pipe(duplex=False)
        super().__init__(max_workers=workers or default_workers(), mp_context=context,
                         initializer=_start_worker, initargs=(lifeline,))

    def terminate(self) -> None:
        """Stop every worker now, the chunks they run included, and shut the pool down."""
        self._lifeline.close()
        self.shutdown(wait=True, cancel_futures=True)


def local_pool(workers: int | None = None) -> LocalPool:
    """Worker processes for campaigns on this machine.

    They start from a fork server that has imported :mod:`ftc_core` once (a fresh
    interpreter where there is none), so a new worker neither re-imports the
    package nor inherits the caller's threads, nor re-runs the caller's script
    (a script needs no ``if __name__ == "__main__":`` guard, and one piped to
    ``python -`` works); numba loads its compiled kernels from the on-disk cache in
    each worker once, on its first case, and the worker is reused for every later
    chunk. Workers ignore Ctrl-C and exit with their parent. As ``__main__`` is not
    imported, they run functions of importable modules only (not of the script).

    Parameters
    ----------
    workers : int, optional
        Number of processes; default :func:`default_workers`.
    """
    return LocalPool(workers)


def default_chunk_size(n_cases: int, slots: int) -> int:
    """Cases per chunk: at least :data:`CHUNKS_PER_SLOT` chunks per worker, at most :data:`MAX_CHUNK` cases."""
    return max(1, min(MAX_CHUNK, n_cases // (CHUNKS_PER_SLOT * max(slots, 1))))


def _executor(client) -> cf.Executor:
    """``client`` as a :class:`concurrent.futures.Executor` (a Dask client through its executor)."""
    if isinstance(client, cf.Executor):
        return client
    if hasattr(client, "get_executor"):                   # dask.distributed.Client
        return client.get_executor(pure=False)
    raise TypeError(f"client must be a dask.distributed.Client or a concurrent.futures.Executor, "
                    f"got {type(client).__name__}")


def _slots(client) -> int:
    """How many chunks ``client`` runs at once: a Dask client's threads, else the local cores."""
    nthreads = getattr(client, "nthreads", None)
    return max(1, sum(nthreads().values())) if callable(nthreads) else default_workers()


class Campaign:
    """The full factorial of varied :class:`~ftc_core.Scenario` parameters times noise seeds.

    Each case is run like a single scenario (:func:`~ftc_core.simulate`, online
    :func:`~ftc_core.classify`, the offline class, :func:`~ftc_core.outcome`),
    independently of the others: its noise is fixed by its seed.

    Parameters
    ----------
    base : Scenario, optional
        The values of every parameter not varied; the defaults if omitted.
    vary : dict of str to sequence, optional
        Parameter name -> its values; every combination is run (the last name
        varies fastest). Any :class:`Scenario` parameter but ``seed``.
    seeds : sequence of int
        The noise seeds of every combination (fastest of all).
    max_cases : int
        The largest number of cases accepted (default :data:`~.design.MAX_CASES`).

    Raises
    ------
    ValueError
        If a name is not a parameter, a grid is empty, a value is not of its
        parameter's type, ``seeds`` are not integers or there are more than
        ``max_cases`` cases. Values out of range or combinations that
        :class:`Scenario` rejects are not raised: their cases get
        ``status="invalid"`` (unless every case is, see :meth:`run`).

    Examples
    --------
    A script that runs a campaign on local processes needs no guard (the workers
    do not re-run it), but one keeps it importable::

        import numpy as np
        from ftc_core import Campaign

        if __name__ == "__main__":
            c = Campaign(vary={"fa1": np.linspace(-1, 1, 41), "ta1": [2, 4, 6]}, seeds=range(5))
            result = c.run()
            print(result.confusion())
    """

    def __init__(self, base: Scenario | None = None, vary: Mapping[str, Sequence] | None = None,
                 seeds: Sequence[int] = (0,), max_cases: int = MAX_CASES):
        base = base if base is not None else Scenario()
        require("base", base, Scenario)
        self._base = {k: v for k, v in base.param.values().items() if k != "name"}
        self._design: Design = Factorial.of(vary or {}, seeds, max_cases)

    @classmethod
    def sampled(cls, base: Scenario | None = None, ranges: Mapping[str, tuple[float, float]] | None = None,
                n: int = 100, seeds: Sequence[int] = (0,), draw_seed: int = 0,
                max_cases: int = MAX_CASES) -> "Campaign":
        """``n`` points drawn uniformly within ``ranges`` (name -> ``(low, high)``), times ``seeds``.

        Point ``p`` is drawn from its own random stream ``(draw_seed, p)``: the same
        ``draw_seed`` gives the same points, and a larger ``n`` only adds points.
        """
        campaign = cls(base, seeds=(0,))
        campaign._design = Sampled.of(ranges or {}, n, seeds, draw_seed, max_cases)
        return campaign

    @property
    def design(self) -> Design:
        """The cases: their varied values and seeds by case index."""
        return self._design

    @property
    def base(self) -> Scenario:
        """A copy of the base scenario."""
        return Scenario(**self._base)

    @property
    def varied(self) -> tuple[str, ...]:
        """The varied parameters."""
        return self._design.names

    def __len__(self) -> int:
        return len(self._design)

    def __repr__(self) -> str:
        return (f"Campaign({len(self)} cases: {type(self._design).__name__.lower()} over "
                f"{', '.join(self.varied) or 'nothing'} x {len(self._design.seeds)} seeds)")

    def case(self, i: int) -> dict:
        """The varied values and ``seed`` of case ``i`` (as the table's row ``case == i`` holds them)."""
        return self._design.case(i)

    def values(self, i: int) -> dict:
        """Every parameter value of case ``i``: the base values, with the case's varied values and seed."""
        return {**self._base, **self.case(i)}

    def scenario(self, i: int) -> Scenario:
        """The scenario of case ``i``; ``ValueError`` if its parameters are invalid."""
        return Scenario(**self.values(i))

    def check(self, max_work: float | None = None) -> None:
        """Raise ``ValueError`` if every case is invalid, with the reason, before any runs.

        The first case is built and checked as a run would be (:class:`Scenario`,
        :meth:`Scenario.validate`, :func:`~ftc_core.budget.check_work`). If it is
        refused for parameters none of which is varied, every case is refused alike.
        """
        try:
            scenario = self.scenario(0)
            scenario.validate()
            check_work(scenario, max_work)
        except ValueError as exc:                          # a varied value may repair it: the cases say
            names = exc.names if isinstance(exc, ParameterError) else ()
            if names and not set(names) & set(self.varied):
                raise ValueError(f"every case of the campaign is invalid: {exc}") from None

    def run(self, client=None, progress: bool | Callable[[int, int], None] = True, cancel: Flag | None = None,
            workers: int | None = None, chunk_size: int | None = None,
            max_work: float | None = None) -> CampaignResult:
        """Run every case; the table is the same whichever machine runs it.

        Parameters
        ----------
        client : dask.distributed.Client or concurrent.futures.Executor, optional
            Where to run. Default: a pool of local processes (:func:`local_pool`),
            started for this run and shut down after it.
        progress : bool or callable
            ``True``: a tqdm bar; a callable ``progress(done, total)`` is called in
            the caller's thread after each chunk (a GUI's indicator); ``False``: silent.
        cancel : threading.Event or any object with ``is_set()``, optional
            Once set, the run stops within :data:`POLL_SECONDS` plus the chunks
            already running, and returns the cases done so far (``cancelled=True``).
        workers : int, optional
            Local processes (default: the cores available), or the chunks to keep
            busy on ``client`` (default: a Dask client's threads, else the cores).
        chunk_size : int, optional
            Cases per chunk; default :func:`default_chunk_size`.
        max_work : float, optional
            The work limit of each case (:func:`~ftc_core.simulate`'s ``max_work``);
            a case over it is ``"invalid"``.

        Returns
        -------
        CampaignResult

        Raises
        ------
        ValueError
            If ``workers`` or ``chunk_size`` is not a positive integer, or every case is
            invalid (:meth:`check`), before any case runs.
        KeyboardInterrupt
            On Ctrl-C, after the queued chunks are cancelled and the local workers are
            stopped, the running chunks with them.
        """
        for name, value in (("workers", workers), ("chunk_size", chunk_size)):
            if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value < 1):
                raise ValueError(f"{name} must be a positive integer, got {value!r}")
        self.check(max_work)
        design, n = self._design, len(self._design)
        slots = workers or (default_workers() if client is None else _slots(client))
        size = chunk_size or default_chunk_size(n, slots)
        executor = local_pool(slots) if client is None else _executor(client)
        table = TableBuilder(design)
        m = -(-n // size)                                      # chunks
        chunks, pending, done, cancelled = (range(j, n, m) for j in range(m)), {}, 0, False
        bar = tqdm(total=n, unit="case", desc="campaign", disable=progress is not True)
        t0 = time.perf_counter()
        stopped = True                                        # until the loop ends normally
        try:
            while True:
                for chunk in itertools.islice(chunks, max(0, IN_FLIGHT_PER_SLOT * slots - len(pending))):
                    pending[executor.submit(run_chunk, self._base, design, chunk, max_work)] = chunk
                if not pending:
                    break
                finished, _ = cf.wait(pending, timeout=POLL_SECONDS, return_when=cf.FIRST_COMPLETED)
                for future in finished:
                    chunk = pending.pop(future)
                    table.fill(chunk, future.result())
                    done += len(chunk)
                    bar.update(len(chunk))
                    if callable(progress):
                        progress(done, n)
                if cancel is not None and cancel.is_set():
                    cancelled = True
                    break
            stopped = False
        finally:
            for future in pending:
                future.cancel()
            if client is None and stopped:                # Ctrl-C or an error: do not wait for the chunks
                executor.terminate()
            elif client is None:
                executor.shutdown(wait=True, cancel_futures=True)
            bar.close()
        return CampaignResult(table.table(), design, dict(self._base), cancelled, time.perf_counter() - t0)
