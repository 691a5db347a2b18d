"""The four hot loops in one short run: for comparing two variants of the kernel side by side.

    .venv/bin/python benchmarks/bench_hot_loops.py
    .venv/bin/python benchmarks/side_by_side.py --reference DIR hot_loops

Prints the best of 7 blocks of: the plant's batch of one (``batch.step_batch_serial``), a
serial batch of 256 (``batch.step_batch_indexed_serial``), ``env.step`` of the registered env
with the trace off, and the vector env's step at N = 256 (all at M15, zero or trim commands).
Only figures of one run (or of one ``side_by_side.py`` run) compare.
"""

from __future__ import annotations

import time

import gymnasium as gym
import numpy as np

import spaceplane_env  # noqa: F401
from spaceplane_env.dynamics import Plant, batch
from spaceplane_env.dynamics.layout import N_AUX, X_GIMBAL
from spaceplane_env.envs import ENV_ID


def best(fn, n: int, reps: int = 7) -> float:
    """Calls per second, the best of ``reps`` blocks of ``n`` calls."""
    fn()
    rates = []
    for _ in range(reps):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        rates.append(n / (time.perf_counter() - t0))
    return max(rates)


def main() -> int:
    p = Plant.from_config(15.0)
    x = p.initial_state(trimmed=True)
    u = np.zeros(7)
    u[:6] = x[X_GIMBAL : X_GIMBAL + 6]
    one = (x[None].copy(), u[None].copy(), p.params[None].copy(), p.aero_table[None].copy())
    mt = p.mass_table[None].copy()
    xo, aux = np.empty_like(one[0]), np.empty((1, N_AUX))
    n = 256
    X, U = np.tile(x, (n, 1)), np.tile(u, (n, 1))
    P, AT = np.tile(p.params, (n, 1)), np.tile(p.aero_table, (n, 1, 1))
    idx, XO, AUX = np.zeros(n, np.int64), np.empty_like(X), np.empty((n, N_AUX))
    env = gym.make(ENV_ID, mach=15.0, record_trace=False).unwrapped
    env.reset(seed=0)
    a = np.zeros(3, np.float32)
    vec = gym.make_vec(ENV_ID, num_envs=n)
    vec.reset(seed=0)
    av = np.zeros((n, 3), np.float32)
    r1 = best(lambda: batch.step_batch_serial(*one, mt, xo, aux), 3000)
    rb = best(lambda: batch.step_batch_indexed_serial(X, U, P, AT, mt, idx, XO, AUX), 20) * n
    re = best(lambda: env.step(a), 2000)
    rv = best(lambda: vec.step(av), 20) * n
    print(f"plant batch of one          {r1:12,.0f} steps/s")
    print(f"plant batch of 256, serial  {rb:12,.0f} vehicle-steps/s")
    print(f"env.step, trace off         {re:12,.0f} steps/s")
    print(f"vector env, N = 256         {rv:12,.0f} env-steps/s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
