"""Short measurements run in this checkout and a reference checkout in turn, many times.

    .venv/bin/python benchmarks/alternate.py --reference DIR CASE [--rounds 4] [--threads N]

On a shared VM whose speed changes by 2x within minutes, one long run per checkout compares
the machine's minutes more than the code; many short runs in alternation (this, reference,
this, ...) let both see the same minutes, and their spread shows what can be told apart.
Each run is a fresh interpreter with the checkout first on ``PYTHONPATH`` and prints one rate;
the script prints every run's rate and each checkout's median. Cases:

- ``slosh-serial``: the compiled serial batch kernel (``step_batch_indexed_serial``) on 256
  slosh vehicles at Mach 15 [vehicle-steps/s, best of 9 blocks; wall and process CPU time];
- ``slosh-prange``: the same through the ``prange`` kernel (``step_batch_indexed_parallel``,
  numba's threading layer) [vehicle-steps/s; process CPU time counts every thread];
- ``slosh-threads``: the same through ``Plant.step_batch``'s parallel driver
  (``drivers.step_batch_threads``: the caller and persistent workers);
- ``lockstep-env``: ``TVCAttitudeVectorEnv(256, slosh=True, slosh_lockstep=True)`` steps
  [env-steps/s, best of 5 blocks];
- ``adapter``: the SB3 adapter (``spaceplane_env.sb3.make_vec_env(64)``, Mach 5-20) stepping
  random actions in [-0.3, 0.3] with its autoresets, as ``bench_train.py`` steps it
  [env-steps/s, best of 5 blocks];
- ``reset``: ``Fleet.reset_rows`` of one row of a 64-env vector env with a Mach range [us per
  call, mean of 2000].
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

from side_by_side import checkouts_of, run_in

# The slosh batch kernel on 256 vehicles at Mach 15, through the driver named DRIVER.
_SLOSH_BATCH = r"""
import time, numpy as np
try:
    from spaceplane_env.dynamics import batch as B
except ImportError:  # before the plant was split into layers
    from spaceplane_env.dynamics import kernel as B
from spaceplane_env.dynamics import Plant
try:
    from spaceplane_env.dynamics.layout import N_AUX
except ImportError:
    from spaceplane_env.dynamics.kernel import N_AUX
p = Plant.from_config(15.0, slosh=True)
n = 256
X = np.tile(p.initial_state(), (n, 1)); U = np.zeros((n, 7))
P = p.batch_params(n); AT, MT = p._tables(n); IDX = np.zeros(n, np.int64)
XO = np.empty_like(X); AUX = np.empty((n, N_AUX)); X0 = X.copy()
B.DRIVER(X, U, P, AT, MT, IDX, XO, AUX)
best = cpu = 0.0
for _ in range(9):
    t0 = time.perf_counter(); c0 = time.process_time()
    for _ in range(10):
        B.DRIVER(X, U, P, AT, MT, IDX, XO, AUX)
        X[:] = XO
    X[:] = X0
    best = max(best, 10 * n / (time.perf_counter() - t0))
    cpu = max(cpu, 10 * n / (time.process_time() - c0))
print(f"{best:.0f} {cpu:.0f}")
"""
_CASES = {
    "slosh-serial": _SLOSH_BATCH.replace("DRIVER", "step_batch_indexed_serial"),
    "slosh-prange": _SLOSH_BATCH.replace("DRIVER", "step_batch_indexed_parallel"),
    # Plant.step_batch's parallel driver (the caller and persistent workers)
    "slosh-threads": _SLOSH_BATCH.replace(
        "from spaceplane_env.dynamics import Plant",
        "from spaceplane_env.dynamics import Plant, drivers",
    ).replace("B.DRIVER", "drivers.step_batch_threads"),
    "lockstep-env": r"""
import time, numpy as np
from spaceplane_env.envs import TVCAttitudeVectorEnv
v = TVCAttitudeVectorEnv(256, mach=15.0, slosh=True, slosh_lockstep=True)
v.reset(seed=0)
a = np.zeros((256, 3), np.float32)
for _ in range(10):
    v.step(a)
best = 0.0
for _ in range(5):
    t0 = time.perf_counter()
    for _ in range(20):
        v.step(a)
    best = max(best, 20 * 256 / (time.perf_counter() - t0))
print(f"{best:.0f}")
""",
    "adapter": r"""
import time, numpy as np
from spaceplane_env.sb3 import make_vec_env
v = make_vec_env(64, seed=0, mach=[5.0, 20.0])
rng = np.random.default_rng(0)
acts = [rng.uniform(-0.3, 0.3, (64, 3)).astype(np.float32) for _ in range(16)]
v.reset()
for _ in range(40):
    for a in acts:
        v.step(a)
best = 0.0
for _ in range(5):
    t0 = time.perf_counter()
    for _ in range(20):
        for a in acts:
            v.step(a)
    best = max(best, 20 * 16 * 64 / (time.perf_counter() - t0))
print(f"{best:.0f}")
""",
    "reset": r"""
import time, numpy as np
from spaceplane_env.envs import TVCAttitudeVectorEnv
v = TVCAttitudeVectorEnv(64, mach=[5.0, 20.0]); v.reset(seed=0)
rng = np.random.default_rng(0); rows = np.array([5])
for _ in range(200):
    v.fleet.reset_rows(rows, [rng])
t0 = time.perf_counter()
for _ in range(2000):
    v.fleet.reset_rows(rows, [rng])
print(f"{(time.perf_counter() - t0) / 2000 * 1e6:.1f}")
""",
}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--reference", type=Path, required=True, help="the other checkout")
    parser.add_argument("case", choices=sorted(_CASES))
    parser.add_argument("--rounds", type=int, default=4, help="runs per checkout (4)")
    parser.add_argument("--threads", type=int, default=None, help="NUMBA_NUM_THREADS")
    args = parser.parse_args(argv)
    if args.rounds < 1:
        raise SystemExit(f"--rounds must be >= 1, got {args.rounds}")
    checkouts = checkouts_of(args.reference)
    env = {} if args.threads is None else {"NUMBA_NUM_THREADS": str(args.threads)}
    for path in checkouts.values():  # warm-up: fill each checkout's numba cache
        run_in(path, ["-c", _CASES[args.case]], f"{args.case} warm-up", **env)
    rates: dict[str, list[float]] = {k: [] for k in checkouts}
    for i in range(args.rounds):
        order = list(checkouts) if i % 2 == 0 else list(reversed(checkouts))
        for label in order:
            out = run_in(checkouts[label], ["-c", _CASES[args.case]], args.case, **env)
            value = out.split()[0]
            rates[label].append(float(value))
            print(f"round {i + 1} {label:>9}: {out.strip()}", flush=True)
    for label, vals in rates.items():
        print(
            f"{label:>9}: median {statistics.median(vals):,.1f} (min {min(vals):,.1f}, max "
            f"{max(vals):,.1f}) over {len(vals)} runs"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
