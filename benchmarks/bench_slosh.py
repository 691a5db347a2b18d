"""Cost of one evaluation of the coupled slosh equations, per entry point and mode count.

    .venv/bin/python benchmarks/bench_slosh.py [--calls 300000]

Prints the CPU time of one right-hand-side evaluation [us, best of 3] for 0 (rigid Euler), 3,
6 and 9 modes through the two one-vehicle entry points (``slosh_coupled_rhs``,
``slosh_rhs_flat``) and per vehicle through the lane kernel with 1, 8 and 32 lanes.
"""

from __future__ import annotations

import argparse

import numpy as np
from numba import njit

from spaceplane_env.dynamics.slosh import (
    ModeArrays,
    RigidPart,
    pack_modes,
    slosh_coupled_rhs,
    slosh_rhs_flat,
)
from spaceplane_env.dynamics.slosh_lanes import (
    LANES,
    LR_FX,
    LR_FY,
    LR_FZ,
    LR_J00,
    LR_J01,
    LR_J02,
    LR_J11,
    LR_J12,
    LR_J22,
    LR_MR,
    LR_MX,
    LR_MY,
    LR_MZ,
    LR_OY,
    LR_RCX,
    LR_RCY,
    LR_RCZ,
    LR_WX,
    LR_WY,
    LR_WZ,
    N_LANE_ROWS,
    _ix,
    lane_scratch_size,
    slosh_rhs_lanes,
)


@njit(cache=True)
def _bench_loop(n_calls, w, m, f, mr, cr, jr, mm, pos, dirs, k, c, q, qd, wd, qdd):
    acc = 0.0
    for i in range(n_calls):
        w[0] = 1e-3 * (i % 7)
        slosh_coupled_rhs(
            w, m, f, RigidPart(mr, cr, jr), ModeArrays(mm, pos, dirs, k, c), q, qd, wd, qdd
        )
        acc += wd[1]
    return acc


@njit(cache=True)
def _bench_loop_flat(n_calls, w, m, f, mr, cr, jr, mm, pos, dirs, k, c, q, qd, wd, qdd):
    # the plant's layout: modes (the mass table's slosh block) and the rigid part in one
    # buffer, the state and its derivative as flat vectors, slosh states after 15 entries
    n = mm.size
    o_rigid = 14 * n
    W = np.empty(o_rigid + 12)
    W[:o_rigid] = np.concatenate((mm, pos.ravel(), dirs.ravel(), k.ravel(), c.ravel()))
    W[o_rigid : o_rigid + 3] = cr
    W[o_rigid + 3 :] = jr.ravel()
    y = np.zeros(15 + 4 * n)
    y[15 : 15 + 2 * n] = q.ravel()
    y[15 + 2 * n :] = qd.ravel()
    out = np.empty_like(y)
    acc = 0.0
    for i in range(n_calls):
        # a changing state, so that nothing can be hoisted out of the loop
        y[3] = 1e-3 * (i % 7)
        slosh_rhs_flat(
            W, n, mr, o_rigid, y[3], w[1], w[2], m[0], m[1], m[2], f[0], f[1], f[2], y, 15, out, 3
        )
        acc += out[4]
    return acc


@njit(cache=True)
def _bench_loop_lanes(n_calls, n_lanes, w, m, f, mr, cr, jr, mm, pos, dirs, k, c, q, qd, wd, qdd):
    # every lane the same vehicle, in the lane layout; n_calls evaluations of n_lanes lanes
    n = mm.size
    flat = np.concatenate((mm, pos.ravel(), dirs.ravel(), k.ravel(), c.ravel()))
    M = np.empty(14 * n * LANES)
    S = np.empty(4 * n * LANES)
    Q = np.empty(2 * n * LANES)
    A = np.zeros(N_LANE_ROWS * LANES)
    T = np.empty(lane_scratch_size(n))
    rows_in = (LR_WX, LR_WY, LR_WZ, LR_MX, LR_MY, LR_MZ, LR_FX, LR_FY, LR_FZ)
    vals_in = (w[0], w[1], w[2], m[0], m[1], m[2], f[0], f[1], f[2])
    for lane in range(LANES):
        for i in range(14 * n):
            M[_ix(i, lane)] = flat[i]
        for i in range(2 * n):
            S[_ix(i, lane)] = q.flat[i]
            S[_ix(2 * n + i, lane)] = qd.flat[i]
        for r in range(9):
            A[_ix(rows_in[r], lane)] = vals_in[r]
        A[_ix(LR_MR, lane)] = mr
        A[_ix(LR_RCX, lane)] = cr[0]
        A[_ix(LR_RCY, lane)] = cr[1]
        A[_ix(LR_RCZ, lane)] = cr[2]
        A[_ix(LR_J00, lane)] = jr[0, 0]
        A[_ix(LR_J01, lane)] = jr[0, 1]
        A[_ix(LR_J02, lane)] = jr[0, 2]
        A[_ix(LR_J11, lane)] = jr[1, 1]
        A[_ix(LR_J12, lane)] = jr[1, 2]
        A[_ix(LR_J22, lane)] = jr[2, 2]
    acc = 0.0
    for i in range(n_calls):
        # a changing state, so that nothing can be hoisted out of the loop
        A[_ix(LR_WX, i % n_lanes)] = 1e-3 * (i % 7)
        slosh_rhs_lanes(n, n_lanes, M, S, Q, A, T, False)
        acc += A[_ix(LR_OY, 0)]
    return acc


def benchmark(n_calls: int = 300_000) -> None:
    """Prints the cost of one rhs evaluation [us, CPU time, best of 3] for 0 (rigid Euler), 3,
    6 and 9 modes through the two one-vehicle entry points, and per vehicle through the lane
    kernel with 1, 8 and 32 lanes."""
    import os
    import time
    from types import SimpleNamespace

    from spaceplane_env.mass.slosh import slosh_modes

    print(f"load average {os.getloadavg()[0]:.2f}, {os.cpu_count()} CPUs")
    tank = SimpleNamespace(length=5.2, radius=2.0, density=1080.0, position=(-23.14, 0.0, 1.31))
    used = 0.3 * 1080.0 * np.pi * 4.0 * 5.2
    loops = (
        ("slosh_coupled_rhs", _bench_loop),
        ("slosh_rhs_flat", _bench_loop_flat),
    )
    for n_tanks in (0, 1, 2, 3):
        arrs = pack_modes([slosh_modes(tank, used, (15.0, 0.0, -1.0))] * n_tanks)
        n = arrs[0].size
        args = (
            np.array([0.01, 0.02, 0.0]),
            np.zeros(3),
            np.array([2.3e6, 0.0, -1.0e5]),
            1.2e5,
            np.array([-24.0, 0.0, 1.3]),
            np.diag([4.0e5, 5.0e6, 5.0e6]),
            *arrs,
            np.full((n, 2), 1e-3),
            np.full((n, 2), 1e-3),
            np.empty(3),
            np.empty((n, 2)),
        )
        line = []
        for name, loop in loops:
            loop(10, *args)
            best = np.inf
            for _ in range(3):
                t0 = time.process_time()
                loop(n_calls, *args)
                best = min(best, (time.process_time() - t0) / n_calls * 1e6)
            line.append(f"{name} {best:6.3f}")
        for nl in (1, 8, LANES):
            calls = max(n_calls // nl, 1)
            _bench_loop_lanes(10, nl, *args)
            best = np.inf
            for _ in range(3):
                t0 = time.process_time()
                _bench_loop_lanes(calls, nl, *args)
                best = min(best, (time.process_time() - t0) / (calls * nl) * 1e6)
            line.append(f"lanes x{nl} {best:6.3f}")
        print(f"slosh modes {n:2d}: " + ", ".join(line) + " us per rhs evaluation (per vehicle)")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--calls", type=int, default=300_000)
    benchmark(ap.parse_args().calls)
