"""GIL-free batch workers (spaceplane_env.dynamics.native_rows): the serial driver's results bit
for bit, errors raised in the caller with their message, sleeping workers woken, a forked child
with its own workers, a clean interpreter exit."""

from __future__ import annotations

import multiprocessing as mp
import os
import subprocess
import sys
import time

import numpy as np
import pytest

from spaceplane_env.dynamics import Plant, _sync, batch
from spaceplane_env.dynamics import drivers as D
from spaceplane_env.dynamics import native_rows as NR
from spaceplane_env.dynamics.layout import N_AUX

pytestmark = pytest.mark.skipif(not NR.available(), reason="GIL-free workers: Linux x86-64 only")


def _batch(n, slosh=False, seed=0):
    p = Plant.from_config(15.0, slosh=slosh)
    rng = np.random.default_rng(seed)
    X = np.tile(p.initial_state(), (n, 1))
    X[:, 0] += rng.normal(0.0, 0.01, n)
    if slosh:
        X[:, 15:33] += rng.normal(0.0, 0.01, (n, 18))
    U = np.tile(p.trim().u, (n, 1))
    U[:, :6] += rng.normal(0.0, 0.005, (n, 6))
    P = p.batch_params(n)
    AT, MT = p._tables(n)
    return X, U, P, AT, MT, np.zeros(n, dtype=np.int64)


def _serial(X, U, P, AT, MT, idx, steps=3):
    X = X.copy()
    XO, AUX = np.empty_like(X), np.empty((X.shape[0], N_AUX))
    for _ in range(steps):
        batch.step_batch_indexed_serial(X, U, P, AT, MT, idx, XO, AUX)
        X[:] = XO
    return X, AUX


@pytest.mark.parametrize(
    "n, slosh, k, indexed",
    [(2, False, 2, True), (37, False, 2, False), (256, False, 3, True), (3, True, 2, True),
     (70, True, 2, True), (70, True, 3, False)],
)  # fmt: skip
def test_native_workers_equal_the_serial_driver_bit_for_bit(n, slosh, k, indexed):
    X, U, P, AT, MT, idx = _batch(n, slosh)
    if not indexed:  # one mass-table row per vehicle
        MT = np.repeat(MT, n, axis=0)
    ref, aux_ref = _serial(X, U, P, AT, MT, idx if indexed else None)
    Xn = X.copy()
    XO, AUX = np.empty_like(X), np.empty((n, N_AUX))
    for _ in range(3):
        NR.step_batch_native(Xn, U, P, AT, MT, idx if indexed else None, XO, AUX, k)
        Xn[:] = XO
    assert np.array_equal(Xn, ref) and np.array_equal(AUX, aux_ref)


def test_step_batch_threads_takes_the_native_workers():
    X, U, P, AT, MT, idx = _batch(40)
    XO, AUX = np.empty_like(X), np.empty((40, N_AUX))
    D.step_batch_threads(X, U, P, AT, MT, idx, XO, AUX)
    assert D.native_driver() is NR
    ref, aux_ref = _serial(X, U, P, AT, MT, idx, steps=1)
    assert np.array_equal(XO, ref) and np.array_equal(AUX, aux_ref)


def test_errors_reach_the_caller_with_their_message():
    r = NR.NativeRows()
    out = np.full(11, -1.0)
    r.run_test(out, -1, 2)
    assert np.array_equal(out, np.arange(11.0))
    with pytest.raises(ValueError, match="bad row"):
        r.run_test(out, 10, 2)  # in the worker's range
    with pytest.raises(ValueError, match="bad row"):
        r.run_test(out, 0, 3)  # the calling thread's range (and a new pool of two workers)
    out[:] = -1.0
    r.run_test(out, -1, 3)  # still usable afterwards
    assert np.array_equal(out, np.arange(11.0))
    threads = list(r._threads)
    out[:] = -1.0
    r.run_test(out, -1, 2)  # fewer threads: one of the two workers, no restart
    assert np.array_equal(out, np.arange(11.0)) and r._threads == threads
    r._stop()
    assert r.n_workers == 0


def test_non_float64_or_strided_arrays_are_refused():
    X, U, P, AT, MT, idx = _batch(4)
    XO, AUX = np.empty_like(X), np.empty((4, N_AUX))
    with pytest.raises(TypeError, match="C-contiguous float64"):
        NR.step_batch_native(X.astype(np.float32), U, P, AT, MT, idx, XO, AUX, 2)
    with pytest.raises(TypeError, match="C-contiguous float64"):
        NR.step_batch_native(X, U, P, AT, MT, idx, np.empty((4, 2 * X.shape[1]))[:, ::2], AUX, 2)
    with pytest.raises(TypeError, match="MT_index"):
        NR.step_batch_native(X, U, P, AT, MT, idx.astype(np.int32), XO, AUX, 2)


def test_sleeping_workers_are_woken():
    r = NR.NativeRows()
    out = np.zeros(8)
    r.run_test(out, -1, 2)
    t_all = 0.0
    for _ in range(10):
        time.sleep(20 * _sync.SPIN_S)  # past the spin budget: the worker sleeps on its futex
        deadline = time.perf_counter() + 2.0
        while r.CC[0, _sync.C_SLEEP] != 1 and time.perf_counter() < deadline:
            time.sleep(_sync.SPIN_S)
        assert r.CC[0, _sync.C_SLEEP] == 1
        out[:] = 0.0
        t0 = time.perf_counter()
        r.run_test(out, -1, 2)
        t_all += time.perf_counter() - t0
        assert np.array_equal(out, np.arange(8.0))
    # a lost wake-up would wait for the futex timeout (50 ms) every time: 0.5 s in all
    assert t_all < 10 * _sync.FUTEX_TIMEOUT_NS * 1e-9 / 2
    r._stop()


def _child(q):
    X, U, P, AT, MT, idx = _batch(9)
    XO, AUX = np.empty_like(X), np.empty((9, N_AUX))
    NR.step_batch_native(X, U, P, AT, MT, idx, XO, AUX, 2)
    q.put((XO.tolist(), NR._RUNNER.n_workers))


def test_forked_child_starts_its_own_workers():
    X, U, P, AT, MT, idx = _batch(9)
    XO, AUX = np.empty_like(X), np.empty((9, N_AUX))
    NR.step_batch_native(X, U, P, AT, MT, idx, XO, AUX, 2)  # the parent's worker exists
    ctx = mp.get_context("fork")
    q = ctx.Queue()
    proc = ctx.Process(target=_child, args=(q,))
    proc.start()
    res, n_workers = q.get(timeout=120)
    proc.join(timeout=60)
    assert proc.exitcode == 0 and n_workers == 1
    assert np.array_equal(np.array(res), XO)


_EXIT_SCRIPT = """
import numpy as np
from spaceplane_env.dynamics import Plant, batch, drivers as D
from spaceplane_env.dynamics.layout import N_AUX
p = Plant.from_config(15.0)
n = 16
X = np.tile(p.initial_state(), (n, 1)); U = np.tile(p.trim().u, (n, 1))
P = p.batch_params(n); AT, MT = p._tables(n); idx = np.zeros(n, np.int64)
XO = np.empty_like(X); AUX = np.empty((n, N_AUX))
D.step_batch_threads(X, U, P, AT, MT, idx, XO, AUX)
print("native" if D.native_driver() is not None else "python", flush=True)
"""


@pytest.mark.parametrize("native", ["1", "0"])
def test_interpreter_exits_cleanly_and_the_switch_selects_the_driver(native):
    env = dict(os.environ, SPACEPLANE_NATIVE_ROWS=native, NUMBA_NUM_THREADS="2")
    res = subprocess.run(
        [sys.executable, "-c", _EXIT_SCRIPT], env=env, capture_output=True, text=True, timeout=300
    )
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == ("native" if native == "1" else "python")
