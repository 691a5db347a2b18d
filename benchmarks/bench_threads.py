"""Cost of the row-range parallel driver per call, beside the serial call in the same run.

    .venv/bin/python benchmarks/bench_threads.py [--seconds 1]

``spaceplane_env.dynamics.threads.run_rows`` splits a batch between the calling thread and
persistent workers. Every call hands the workers their rows and waits for them; this prints
what that costs per call for a compiled ``nogil`` function of a given amount of work per row
(0 up to ~2.5 ms, on 2 rows: one for the caller, one for the worker), against the same
function on one row in the calling thread alone. The difference is the driver's overhead
(waking the worker, the GIL handovers, the dispatch of two calls): it bounds the speed-up of a
batch whose half takes about as long as that overhead.

The plant's batch step (``drivers.step_batch_threads``) runs on Linux x86-64 through the GIL-free
workers of ``spaceplane_env.dynamics.native_rows`` instead; the last lines compare both drivers
on plant batches of 2 (one vehicle per thread) and 64, against half the batch stepped serially
in the calling thread.
"""

from __future__ import annotations

import argparse
import os
import time

import numba
import numpy as np
from numba import njit

from spaceplane_env.dynamics.threads import run_rows


@njit(nogil=True, cache=True)
def _work(out, n_iter, b0, b1):
    for k in range(b0, b1):
        s = 0.0
        for i in range(n_iter):
            s += np.sqrt(i + k + 1.0)
        out[k] = s


def _per_call(fn, seconds: float) -> float:
    fn()
    best = float("inf")
    t_end = time.perf_counter() + seconds
    while time.perf_counter() < t_end:
        t0 = time.perf_counter()
        for _ in range(20):
            fn()
        best = min(best, (time.perf_counter() - t0) / 20)
    return best


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=1.0)
    args = ap.parse_args(argv)
    if numba.config.NUMBA_NUM_THREADS < 2:
        raise SystemExit("one CPU: run_rows runs everything in the calling thread")
    numba.set_num_threads(2)
    la = os.getloadavg()
    print(f"machine: {os.cpu_count()} CPUs, load average {la[0]:.2f} {la[1]:.2f} {la[2]:.2f}")
    out = np.zeros(2)
    for n_iter in (0, 10_000, 100_000, 1_000_000):
        t_par = _per_call(lambda n_iter=n_iter: run_rows(_work, 2, out, n_iter), args.seconds)
        t_one = _per_call(lambda n_iter=n_iter: _work(out, n_iter, 0, 1), args.seconds)
        print(
            f"work per row {t_one * 1e6:9.1f} us: 2 rows on 2 threads {t_par * 1e6:9.1f} us per "
            f"call, overhead {(t_par - t_one) * 1e6:6.1f} us (best block of 20 calls)"
        )
    _plant_drivers(args.seconds)


def _plant_drivers(seconds: float) -> None:
    from spaceplane_env.dynamics import Plant, batch, native_rows
    from spaceplane_env.dynamics.layout import N_AUX

    p = Plant.from_config(15.0)
    for n in (2, 64):
        X = np.tile(p.trim().x, (n, 1))
        U = np.tile(p.trim().u, (n, 1))
        AT, MT = p._tables(n)
        a = (X, U, p.batch_params(n), AT, MT, np.zeros(n, dtype=np.int64))
        a = (*a, np.empty_like(X), np.empty((n, N_AUX)))
        t_half = _per_call(lambda a=a, n=n: batch.step_rows_indexed(*a, 0, n // 2), seconds)
        t_py = _per_call(lambda a=a, n=n: run_rows(batch.step_rows_indexed, n, *a), seconds)
        line = (
            f"plant batch of {n:3d}: half serially {t_half * 1e6:7.1f} us; Python workers "
            f"{t_py * 1e6:7.1f} us (overhead {(t_py - t_half) * 1e6:5.1f} us)"
        )
        if native_rows.available():
            t_nat = _per_call(lambda a=a: native_rows.step_batch_native(*a, 2), seconds)
            line += (
                f"; GIL-free workers {t_nat * 1e6:7.1f} us "
                f"(overhead {(t_nat - t_half) * 1e6:5.1f} us)"
            )
        print(line)


if __name__ == "__main__":
    main()
