"""Row-range parallelism for the batch kernels: the calling thread plus persistent workers.

numba's ``prange`` wakes its whole thread pool for every launch; with the workqueue layer (the
only one that neither spin-waits under load nor breaks ``fork()``, see ``kernel.py``) the
calling thread waits while the workers run, and a launch on this 2-core machine cost about as
much as a third of a 256-vehicle step. Here the calling thread runs the first range of rows
itself and ``k - 1`` persistent worker threads run the others, each through a ``nogil``
compiled function on its own contiguous rows; only the workers are woken. The rows are
independent, so the split does not change any result.

Workers sleep on an event between calls (no spinning under load). After ``fork()`` the child
has no workers: they are started again on its first call (the parent's process id is kept).
"""

from __future__ import annotations

import os
import threading

import numba

__all__ = ["RowRunner", "run_rows"]


class _Worker:
    def __init__(self) -> None:
        self.go = threading.Event()
        self.done = threading.Event()
        self.job = None
        self.error: BaseException | None = None
        self.thread = threading.Thread(target=self._loop, daemon=True, name="spaceplane-rows")
        self.thread.start()

    def _loop(self) -> None:
        while True:
            self.go.wait()
            self.go.clear()
            fn, args = self.job
            try:
                fn(*args)
            except BaseException as exc:  # re-raised in the calling thread
                self.error = exc
            self.done.set()


class RowRunner:
    """Runs ``fn(*args, b0, b1)`` over rows [0, n) split into contiguous ranges, one per thread
    (``numba.get_num_threads()`` of them, the calling thread included)."""

    def __init__(self) -> None:
        self._pid = os.getpid()
        self._workers: list[_Worker] = []
        self._lock = threading.Lock()

    def _pool(self, k: int) -> list[_Worker]:
        if self._pid != os.getpid():  # forked: the parent's threads do not exist here
            self._pid = os.getpid()
            self._workers = []
        while len(self._workers) < k:
            self._workers.append(_Worker())
        return self._workers[:k]

    def __call__(self, fn, n: int, *args) -> None:
        k = max(1, min(numba.get_num_threads(), n))
        if k == 1:
            fn(*args, 0, n)
            return
        # one caller at a time: the workers' job slots are shared
        with self._lock:
            workers = self._pool(k - 1)
            bounds = [n * i // k for i in range(k + 1)]
            for i, w in enumerate(workers):
                b0, b1 = bounds[i + 1], bounds[i + 2]
                w.error = None
                w.done.clear()
                w.job = (fn, (*args, b0, b1))
                w.go.set()
            err = None
            try:
                fn(*args, bounds[0], bounds[1])
            except BaseException as exc:
                err = exc
            for w in workers:
                w.done.wait()
                if err is None and w.error is not None:
                    err = w.error
            if err is not None:
                raise err


_RUNNER = RowRunner()


def run_rows(fn, n: int, *args) -> None:
    """``fn(*args, b0, b1)`` over rows [0, n) on the process's shared :class:`RowRunner`."""
    _RUNNER(fn, n, *args)
