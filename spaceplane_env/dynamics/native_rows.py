"""Row-range parallelism for the plant's batch step with workers that never take the GIL.

:mod:`.threads` wakes Python worker threads through ``threading.Event``; each call then hands
the GIL back and forth, which costs a sizeable part of a rigid batch step
(``benchmarks/bench_threads.py`` measures it). Here each
worker thread enters one compiled, ``nogil`` loop (:func:`_worker_loop`) once and stays in it: it
waits for a job on its control row (atomic loads; ``pause`` while spinning, then a Linux futex
sleep), runs the rows of the job through the same compiled batch code as the serial driver
(``batch._run_chunk``) and posts completion on the same row. The calling thread publishes the
jobs, runs the first range of rows itself and waits, all inside one compiled call
(:func:`_run_all`), so no Python code runs between the rows of a call. Rows are independent:
results equal the serial driver bit for bit (``tests/test_native_rows.py``).

Waiting (:mod:`._sync`): a worker spins for at most 0.2 ms after its last job (back-to-back
batch steps keep it awake), then sleeps on a Linux futex that the publisher wakes; the calling
thread spins 0.2 ms, then yields its core between checks, which lets a descheduled worker run
on a loaded machine.

Errors: a job that raises inside a worker is caught there and flagged; the caller then runs
the whole batch serially, which raises the same error with its message in the calling thread
(the kernel is deterministic and its inputs are unchanged; only the outputs are rewritten).

The pool grows to the largest thread count asked for; a call with fewer threads uses the first
workers only. Only where :func:`._sync.available` (Linux x86-64, ``SPACEPLANE_NATIVE_ROWS``
not 0); elsewhere the plant uses :mod:`.threads`. After ``fork()`` the child starts its own
workers on its first call; workers are stopped at interpreter exit.
"""

from __future__ import annotations

import atexit
import os
import threading

import numpy as np
from llvmlite import ir
from numba import carray, njit, types
from numba.extending import intrinsic

from . import _sync as S
from . import batch
from ._sync import C_DONE, C_ERR, C_JOB0, C_JOB1, N_CTRL, SEQ_EXIT, available
from .layout import N_CONTROL

__all__ = [
    "NativeRows",
    "available",
    "publish_plant",
    "run_with_workers",
    "step_batch_native",
    "wait_workers",
]

# The job's slots of a control row (the signalling slots are _sync's).
C_KIND = C_JOB0
C_X, C_U, C_P, C_AT, C_MT, C_IDX, C_XO, C_AUX = range(C_JOB0 + 1, C_JOB0 + 9)
C_NB, C_NX, C_NP, C_NA, C_NAC, C_NMTR, C_NMT, C_NAUX = range(C_JOB0 + 9, C_JOB0 + 17)
C_B0, C_B1 = C_JOB0 + 17, C_JOB0 + 18
C_ARG = C_JOB1  # the test job's extra argument
assert C_B1 < S.C_TS and C_ARG < N_CTRL
JOB_PLANT = 0
JOB_TEST = 1  # tests/test_native_rows.py: fill rows, raise on one


@intrinsic
def _fptr(typingctx, addr):
    """The float64 pointer at address ``addr`` (published by the caller, which keeps the
    array alive until the job is done)."""

    def codegen(context, builder, sig, args):
        return builder.inttoptr(args[0], ir.PointerType(ir.DoubleType()))

    return types.CPointer(types.float64)(addr), codegen


@intrinsic
def _iptr(typingctx, addr):
    """The int64 pointer at address ``addr``."""

    def codegen(context, builder, sig, args):
        return builder.inttoptr(args[0], ir.PointerType(ir.IntType(64)))

    return types.CPointer(types.int64)(addr), codegen


@njit(cache=True, nogil=True)
def _fill_rows(out, bad_row, b0, b1):
    """The test job: ``out[k] = k`` for rows b0 <= k < b1, ValueError at ``bad_row``."""
    for k in range(b0, b1):
        if k == bad_row:
            raise ValueError("bad row")
        out[k] = k


@njit(cache=True, nogil=True)
def _job(C):
    """Run the job published in control row ``C`` (rows C[C_B0] <= b < C[C_B1])."""
    nb = C[C_NB]
    b0 = C[C_B0]
    b1 = C[C_B1]
    if C[C_KIND] == JOB_TEST:
        _fill_rows(carray(_fptr(C[C_X]), nb), C[C_ARG], b0, b1)
        return
    X = carray(_fptr(C[C_X]), (nb, C[C_NX]))
    U = carray(_fptr(C[C_U]), (nb, N_CONTROL))
    P = carray(_fptr(C[C_P]), (nb, C[C_NP]))
    AT = carray(_fptr(C[C_AT]), (nb, C[C_NA], C[C_NAC]))
    MT = carray(_fptr(C[C_MT]), (C[C_NMTR], C[C_NMT]))
    XO = carray(_fptr(C[C_XO]), (nb, C[C_NX]))
    AUX = carray(_fptr(C[C_AUX]), (nb, C[C_NAUX]))
    if C[C_IDX] != 0:
        batch._run_chunk(X, U, P, AT, MT, carray(_iptr(C[C_IDX]), nb), XO, AUX, b0, b1)
    else:
        batch._run_chunk(X, U, P, AT, MT, None, XO, AUX, b0, b1)


@njit(cache=True, nogil=True)
def _worker_loop(C, sysc):
    """A worker's whole life: wait for a new job number in C[C_SEQ], run the job, post the
    number in C[C_DONE]; return on SEQ_EXIT. ``sysc``: libc's ``syscall``."""
    last = S.aload(C, C_DONE)
    while True:
        s = S.wait_new(C, last, sysc)
        if s == SEQ_EXIT:
            return
        err = 0
        try:
            _job(C)
        except Exception:  # the caller reruns the batch serially to raise it with its message
            err = 1
        C[C_ERR] = err
        S.post_done(C, s)
        last = s


@njit(cache=True, nogil=True)
def _post(CC, i, kind, n, seq, sysc):
    """Give worker ``i`` its range (i + 1 of ``CC.shape[0] + 1`` contiguous ranges of ``n``
    rows; range 0 is the caller's) of the job of ``kind`` written into ``CC[i]``, as job
    ``seq``."""
    C = CC[i]
    k = CC.shape[0] + 1
    C[C_KIND] = kind
    C[C_NB] = n
    C[C_B0] = n * (i + 1) // k
    C[C_B1] = n * (i + 2) // k
    S.post(C, seq, sysc)


@njit(cache=True, nogil=True)
def publish_plant(CC, seq, X, U, P, AT, MT, IDX, has_idx, XO, AUX, b_split, sysc):
    """Hand rows ``b_split <= b < n`` of a plant batch step to the workers of ``CC`` as job
    ``seq`` (contiguous ranges, one per worker); the caller steps rows ``[0, b_split)``
    itself, may do other work on its own rows, and then calls :func:`wait_workers` before it
    reads the workers' rows. The arrays must stay alive until then."""
    n = X.shape[0]
    nw = CC.shape[0]
    for i in range(nw):
        C = CC[i]
        C[C_X] = X.ctypes.data
        C[C_U] = U.ctypes.data
        C[C_P] = P.ctypes.data
        C[C_AT] = AT.ctypes.data
        C[C_MT] = MT.ctypes.data
        C[C_IDX] = IDX.ctypes.data if has_idx else 0
        C[C_XO] = XO.ctypes.data
        C[C_AUX] = AUX.ctypes.data
        C[C_NX] = X.shape[1]
        C[C_NP] = P.shape[1]
        C[C_NA] = AT.shape[1]
        C[C_NAC] = AT.shape[2]
        C[C_NMTR] = MT.shape[0]
        C[C_NMT] = MT.shape[1]
        C[C_NAUX] = AUX.shape[1]
        C[C_KIND] = JOB_PLANT
        C[C_NB] = n
        C[C_B0] = b_split + (n - b_split) * i // nw
        C[C_B1] = b_split + (n - b_split) * (i + 1) // nw
        S.post(C, seq, sysc)


@njit(cache=True, nogil=True)
def wait_workers(CC, seq, sysc):
    """Wait until every worker of ``CC`` has finished job ``seq``; whether any raised."""
    return S.wait_all(CC, seq, sysc)


@njit(cache=True, nogil=True)
def _run_all(CC, seq, X, U, P, AT, MT, IDX, has_idx, XO, AUX, sysc):
    """One batch step over the rows of X: the first of ``CC.shape[0] + 1`` contiguous ranges
    on this thread, the others on the workers. Returns whether any range raised (the caller
    reruns the batch serially)."""
    b1 = X.shape[0] // (CC.shape[0] + 1)
    publish_plant(CC, seq, X, U, P, AT, MT, IDX, has_idx, XO, AUX, b1, sysc)
    bad = False
    try:
        if has_idx:
            batch._run_chunk(X, U, P, AT, MT, IDX, XO, AUX, np.int64(0), b1)
        else:
            batch._run_chunk(X, U, P, AT, MT, None, XO, AUX, np.int64(0), b1)
    except Exception:
        bad = True
    return wait_workers(CC, seq, sysc) or bad


@njit(cache=True, nogil=True)
def _run_test(CC, seq, out, bad_row, sysc):
    """:func:`_run_all` for the test job (``out[k] = k``, ValueError at ``bad_row``)."""
    n = out.shape[0]
    for i in range(CC.shape[0]):
        CC[i, C_X] = out.ctypes.data
        CC[i, C_ARG] = bad_row
        _post(CC, i, JOB_TEST, n, seq, sysc)
    bad = False
    try:
        _fill_rows(out, bad_row, 0, n // (CC.shape[0] + 1))
    except Exception:
        bad = True
    return S.wait_all(CC, seq, sysc) or bad


class NativeRows:
    """The calling thread plus ``k - 1`` GIL-free workers (see the module docstring); one
    caller at a time."""

    def __init__(self) -> None:
        self._pid = None
        self._lock = threading.Lock()
        self._seq = 0
        self._threads: list[threading.Thread] = []
        self.CC = np.zeros((0, N_CTRL), np.int64)

    @property
    def n_workers(self) -> int:
        return len(self._threads) if self._pid == os.getpid() else 0

    def _start(self, nw: int) -> None:
        if self._pid == os.getpid():
            self._stop()
        self._pid = os.getpid()
        CC = S.control_rows(nw)
        self.CC = CC
        self._seq = 0
        self._threads = []
        for i in range(nw):
            # the thread's arguments keep its control row alive while it runs
            t = threading.Thread(
                target=_worker_loop, args=(CC[i], S.syscall), daemon=True, name="spaceplane-native"
            )
            t.start()
            self._threads.append(t)

    def _stop(self) -> None:
        """Post the exit job to this process's workers and join them."""
        if self._pid != os.getpid():
            return
        for i in range(len(self._threads)):
            S.post(self.CC[i], SEQ_EXIT, S.syscall)
        for t in self._threads:
            t.join(timeout=5.0)
        self._threads = []

    def _ready(self, k: int) -> np.ndarray:
        """The control rows of ``k - 1`` workers; the pool only grows (a batch smaller than the
        thread count uses fewer workers instead of restarting them)."""
        if self._pid != os.getpid() or len(self._threads) < k - 1:
            self._start(k - 1)
        return self.CC[: k - 1]

    def step(self, X, U, P, AT, MT, MT_index, XO, AUX, k: int) -> None:
        """``batch.step_batch_indexed_serial`` over k threads (k >= 2)."""
        has = MT_index is not None
        idx = MT_index if has else _NO_INDEX
        for a in (X, U, P, AT, MT, XO, AUX):
            # the workers rebuild the arrays from their addresses as C-contiguous float64
            if a.dtype != np.float64 or not a.flags.c_contiguous:
                raise TypeError("plant batch arrays must be C-contiguous float64")
        if has and (idx.dtype != np.int64 or not idx.flags.c_contiguous):
            raise TypeError("MT_index must be a C-contiguous int64 array")
        with self._lock:
            CC = self._ready(k)
            self._seq += 1
            bad = _run_all(CC, self._seq, X, U, P, AT, MT, idx, has, XO, AUX, S.syscall)
        if bad:
            # raises the worker's (or this thread's) error with its message
            batch.step_batch_indexed_serial(X, U, P, AT, MT, MT_index, XO, AUX)

    def run(self, fn, k: int, *args):
        """``fn(CC, seq, sysc, *args)``, a compiled function that publishes job ``seq`` to the
        control rows ``CC`` of ``k - 1`` workers (:func:`publish_plant`) and waits for them
        (:func:`wait_workers`) itself; one caller at a time. Returns what ``fn`` returns."""
        with self._lock:
            CC = self._ready(k)
            self._seq += 1
            return fn(CC, self._seq, S.syscall, *args)

    def run_test(self, out: np.ndarray, bad_row: int, k: int) -> None:
        """The test job over k threads: ``out[r] = r``, ValueError("bad row") at ``bad_row``."""
        with self._lock:
            CC = self._ready(k)
            self._seq += 1
            bad = _run_test(CC, self._seq, out, bad_row, S.syscall)
        if bad:
            raise ValueError("bad row")


_NO_INDEX = np.zeros(1, np.int64)
_RUNNER = NativeRows()
atexit.register(_RUNNER._stop)


def run_with_workers(fn, k: int, *args):
    """:meth:`NativeRows.run` on the process's shared workers (``k`` threads in all, the
    caller's included; k >= 2)."""
    return _RUNNER.run(fn, k, *args)


def step_batch_native(X, U, P, AT, MT, MT_index, XO, AUX, k: int) -> None:
    """One batch step on ``k`` threads, the caller's included (k >= 2; the process's shared
    :class:`NativeRows`)."""
    _RUNNER.step(X, U, P, AT, MT, MT_index, XO, AUX, k)
