"""Signalling between threads without the GIL: atomics and spin-then-sleep waits (Linux x86-64).

A worker and the thread that hands it jobs share one control row (int64 slots, 256 bytes,
64-byte aligned so that two rows never share a cache line). The handing thread stores a new
job number in ``C_SEQ`` (:func:`post`); the worker waits for it (:func:`wait_new`), does the
job and stores the number in ``C_DONE`` (:func:`post_done`), which the handing thread waits for
(:func:`wait_done`). All four are compiled ``nogil`` functions; every store and load of these
slots is sequentially consistent.

Waiting: the worker spins with the x86 ``pause`` hint for ``SPIN_S`` (back-to-back jobs),
then sleeps on a Linux futex on ``C_WORD`` (``FUTEX_TIMEOUT_NS`` at a time) that :func:`post`
wakes. The worker stores ``C_SLEEP`` before it checks ``C_SEQ`` a last time and the poster
stores ``C_SEQ`` before it checks ``C_SLEEP``, so one of them always sees the other: no lost
wake-up. The handing thread never sleeps: after ``SPIN_S`` it yields its core between checks
(a descheduled worker then gets it). It does not yield sooner: a yielding thread gives the
core away for a whole time slice, which on a loaded machine costs more than the spin.

Used by :mod:`.native_rows` (the plant's batch driver). :func:`available` is False off Linux
x86-64 (syscall numbers, the ``pause`` hint), and with ``SPACEPLANE_NATIVE_ROWS=0``; the plant
then uses :mod:`.threads` (``threading.Event``). :mod:`.threads` itself keeps the Event: its
workers must take the GIL to start each job, so these waits would save little of a hand-over
(docs/history.md), while a spinning worker would take a core from the Python code between env
steps (a policy's forward pass).
"""

from __future__ import annotations

import ctypes
import os
import platform
import sys
import time

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

#: Seconds a worker spins after its last job before it sleeps, and that the handing thread
#: spins before it starts yielding its core.
SPIN_S = 2e-4
FUTEX_TIMEOUT_NS = 50_000_000

# control row slots; C_JOB0 <= slot < C_TS is free for the job's own data
C_SEQ, C_DONE, C_SLEEP, C_WORD, C_ERR = 0, 1, 2, 3, 4
C_JOB0 = 5
C_TS = 24  # struct timespec of the futex wait: seconds, nanoseconds
C_SPIN = 26  # SPIN_S in cycle-counter ticks
C_JOB1 = 27  # 27 <= slot < N_CTRL: free for the job too
N_CTRL = 32
SEQ_EXIT = -1

SYS_FUTEX = 202  # x86-64 Linux
SYS_SCHED_YIELD = 24
FUTEX_WAIT_PRIVATE = 128
FUTEX_WAKE_PRIVATE = 129


def available() -> bool:
    """Whether the GIL-free signalling runs here (Linux x86-64, not switched off by
    ``SPACEPLANE_NATIVE_ROWS=0``)."""
    return (
        sys.platform.startswith("linux")
        and platform.machine() in ("x86_64", "AMD64")
        and os.environ.get("SPACEPLANE_NATIVE_ROWS", "1") != "0"
    )


if sys.platform.startswith("linux") and platform.machine() in ("x86_64", "AMD64"):
    syscall = ctypes.CDLL(None, use_errno=True).syscall
    syscall.restype = ctypes.c_long
    # every argument as a long: futex(addr, op, val, timeout, addr2, val3), sched_yield()
    syscall.argtypes = [ctypes.c_long] * 7
else:  # pragma: no cover - other platforms use threading.Event
    syscall = None


@intrinsic
def aload(typingctx, arr, i):
    """Sequentially consistent load of ``arr[i]`` (int64)."""

    def codegen(context, builder, sig, args):
        ary = context.make_array(sig.args[0])(context, builder, args[0])
        idx = context.cast(builder, args[1], sig.args[1], types.intp)
        return builder.load_atomic(builder.gep(ary.data, [idx]), "seq_cst", 8)

    return types.int64(arr, i), codegen


@intrinsic
def astore(typingctx, arr, i, v):
    """Sequentially consistent store ``arr[i] = v`` (int64)."""

    def codegen(context, builder, sig, args):
        ary = context.make_array(sig.args[0])(context, builder, args[0])
        idx = context.cast(builder, args[1], sig.args[1], types.intp)
        val = context.cast(builder, args[2], sig.args[2], types.int64)
        builder.store_atomic(val, builder.gep(ary.data, [idx]), "seq_cst", 8)
        return context.get_dummy_value()

    return types.void(arr, i, v), codegen


@intrinsic
def pause(typingctx):
    """The x86 spin-wait hint (numba's JIT has no inline-assembly parser: the LLVM intrinsic)."""

    def codegen(context, builder, sig, args):
        fn = cgutils.get_or_insert_function(
            builder.module, ir.FunctionType(ir.VoidType(), []), "llvm.x86.sse2.pause"
        )
        builder.call(fn, [])
        return context.get_dummy_value()

    return types.void(), codegen


@intrinsic
def ticks(typingctx):
    """The CPU's cycle counter (rdtsc: constant rate)."""

    def codegen(context, builder, sig, args):
        fn = cgutils.get_or_insert_function(
            builder.module, ir.FunctionType(ir.IntType(64), []), "llvm.readcyclecounter"
        )
        return builder.call(fn, [])

    return types.int64(), codegen


@njit(cache=True, nogil=True)
def wait_new(C, last, sysc):
    """Worker side: wait until ``C[C_SEQ] != last``; the new job number. ``sysc``: libc's
    ``syscall``."""
    word = C.ctypes.data + 8 * C_WORD
    ts = C.ctypes.data + 8 * C_TS
    t0 = ticks()
    while True:
        s = aload(C, C_SEQ)
        if s != last:
            return s
        if ticks() - t0 < C[C_SPIN]:
            pause()
        else:
            w = aload(C, C_WORD)
            astore(C, C_SLEEP, 1)
            if aload(C, C_SEQ) == last:
                sysc(SYS_FUTEX, word, FUTEX_WAIT_PRIVATE, w, ts, 0, 0)
            astore(C, C_SLEEP, 0)
            t0 = ticks()


@njit(cache=True, nogil=True)
def post(C, seq, sysc):
    """Hand job ``seq`` (its data already in ``C``) to the worker of row ``C``; wake it if it
    sleeps."""
    astore(C, C_SEQ, seq)
    if aload(C, C_SLEEP) != 0:
        astore(C, C_WORD, (aload(C, C_WORD) + 1) & 0x3FFFFFFF)
        sysc(SYS_FUTEX, C.ctypes.data + 8 * C_WORD, FUTEX_WAKE_PRIVATE, 1, 0, 0, 0)


@njit(cache=True, nogil=True)
def post_all(CC, seq, sysc):
    """:func:`post` of job ``seq`` to every row of ``CC``."""
    for i in range(CC.shape[0]):
        post(CC[i], seq, sysc)


@njit(cache=True, nogil=True)
def post_done(C, seq):
    """Worker side: job ``seq`` is done (its outputs written before this store)."""
    astore(C, C_DONE, seq)


@njit(cache=True, nogil=True)
def wait_done(C, seq, sysc):
    """Wait until the worker of row ``C`` has done job ``seq``; its ``C[C_ERR]``."""
    t0 = ticks()
    while aload(C, C_DONE) != seq:
        if ticks() - t0 < C[C_SPIN]:
            pause()
        else:
            sysc(SYS_SCHED_YIELD, 0, 0, 0, 0, 0, 0)
    return C[C_ERR]


@njit(cache=True, nogil=True)
def wait_all(CC, seq, sysc):
    """:func:`wait_done` for every row of ``CC`` (always all: the workers write into the
    caller's arrays); whether any row's ``C_ERR`` is set."""
    bad = False
    for i in range(CC.shape[0]):
        if wait_done(CC[i], seq, sysc) != 0:
            bad = True
    return bad


@njit(cache=True)
def _read_ticks():
    return ticks()


_TPS: list[float] = []


def ticks_per_second() -> float:
    """The cycle counter's rate (measured once per process, over 10 ms)."""
    if not _TPS:
        t0, c0 = time.perf_counter(), _read_ticks()
        time.sleep(0.01)
        _TPS.append((_read_ticks() - c0) / (time.perf_counter() - t0))
    return _TPS[0]


def control_rows(n: int) -> np.ndarray:
    """``n`` zeroed control rows (n, N_CTRL), 64-byte aligned, with the wait budgets set."""
    buf = np.zeros((n + 1) * N_CTRL, np.int64)
    off = (-buf.ctypes.data % 64) // 8
    CC = buf[off : off + n * N_CTRL].reshape(n, N_CTRL)  # a view: keeps buf alive
    tps = ticks_per_second()
    CC[:, C_TS + 1] = FUTEX_TIMEOUT_NS
    CC[:, C_SPIN] = int(SPIN_S * tps)
    return CC
