"""Row-range parallelism (spaceplane_env.dynamics.threads): same results as the serial driver,
worker errors reach the caller, and a forked child starts its own workers."""

from __future__ import annotations

import multiprocessing as mp

import numba
import numpy as np
import pytest
from numba import njit

from spaceplane_env.dynamics import Plant, batch
from spaceplane_env.dynamics import drivers as D
from spaceplane_env.dynamics.layout import N_AUX
from spaceplane_env.dynamics.threads import RowRunner, run_rows


def _batch(n, seed=0):
    p = Plant.from_config(15.0)
    rng = np.random.default_rng(seed)
    X = np.tile(p.initial_state(), (n, 1))
    X[:, 0] += rng.normal(0.0, 0.01, n)
    U = np.tile(p.trim().u, (n, 1))
    U[:, :6] += rng.normal(0.0, 0.005, (n, 6))
    P = p.batch_params(n)
    AT, MT = p._tables(n)
    return X, U, P, AT, MT, np.zeros(n, dtype=np.int64)


@pytest.mark.parametrize("n", [1, 2, 37])
def test_threads_equal_serial_bit_for_bit(n):
    X, U, P, AT, MT, idx = _batch(n)
    XO_s, AUX_s = np.empty_like(X), np.empty((n, N_AUX))
    XO_t, AUX_t = np.empty_like(X), np.empty((n, N_AUX))
    batch.step_batch_indexed_serial(X, U, P, AT, MT, idx, XO_s, AUX_s)
    old = numba.get_num_threads()
    try:
        numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
        D.step_batch_threads(X, U, P, AT, MT, idx, XO_t, AUX_t)
    finally:
        numba.set_num_threads(old)
    assert np.array_equal(XO_s, XO_t) and np.array_equal(AUX_s, AUX_t)


@njit(nogil=True)
def _fill(out, bad_row, b0, b1):
    for k in range(b0, b1):
        if k == bad_row:
            raise ValueError("bad row")
        out[k] = k


def test_rows_cover_the_range_and_worker_errors_reach_the_caller():
    r = RowRunner()
    out = np.full(11, -1.0)
    r(_fill, 11, out, -1)
    assert np.array_equal(out, np.arange(11.0))
    if numba.get_num_threads() >= 2:
        with pytest.raises(ValueError, match="bad row"):
            r(_fill, 11, out, 10)  # row 10 is in the last worker's range
    with pytest.raises(ValueError, match="bad row"):
        r(_fill, 11, out, 0)  # the calling thread's range
    r(_fill, 11, out, -1)  # still usable afterwards


def _child(q):
    out = np.full(9, -1.0)
    run_rows(_fill, 9, out, -1)
    q.put(out.tolist())


def test_forked_child_starts_its_own_workers():
    run_rows(_fill, 9, np.zeros(9), -1)  # the parent's workers exist
    ctx = mp.get_context("fork")
    q = ctx.Queue()
    proc = ctx.Process(target=_child, args=(q,))
    proc.start()
    res = q.get(timeout=60)
    proc.join(timeout=60)
    assert proc.exitcode == 0
    assert res == list(range(9))
