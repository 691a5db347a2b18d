"""Plant speed: 0.04 s control steps per second, single vehicle and batch, vs Acrobot-v1.

Run: ``.venv/bin/python benchmarks/bench_plant.py [--batch 256] [--seconds 2] [--threads N]``

Prints plant steps per second for
- the single vehicle through the compiled batch-of-one kernel with preallocated arrays
  (``batch.step_batch_serial``, what an env's hot loop calls),
- the single vehicle through ``Plant.step`` (Python API: copies and checks included),
- a batch of N vehicles through the parallel driver that ``Plant.step_batch`` uses (the
  calling thread plus persistent workers, ``drivers.step_batch_threads``; on Linux
  x86-64 workers that never take the GIL, ``dynamics/native_rows.py``), beside
  numba's ``prange`` driver and the serial one (vehicle-steps per second),
each beside Gymnasium's Acrobot-v1 ``env.step`` rate measured in the same run (every rate,
Acrobot's included, is the best ~0.2 s block of ``--seconds``; the median block is printed
too). Each line also gives the rate per CPU-second of this process (all its threads), which
other load on a shared machine does not distort; on an idle machine with 2 cores the batch
line's wall rate approaches 2x the serial per-CPU-second rate.
Targets (plant issue, Done-when 5): single >= 50,000 steps/s, batch >= 500,000 vehicle-steps/s
on 2 cores, slosh off and on (slosh issue, Done-when 5). With slosh on, batches of two or more
run their vehicles in lockstep groups of up to 32 with the coupled slosh kernel vectorized
across them (``lanes._advance_lanes``, ``slosh_lanes.slosh_rhs_lanes``); a batch of one takes the
one-vehicle path. The parallel kernel uses numba's
workqueue threading layer unless NUMBA_THREADING_LAYER says otherwise (see dynamics/batch.py).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

_CPU = {}


def _rate(fn, seconds: float, per_call: int = 1) -> float:
    """Calls per wall-clock second (times per_call): the best of blocks of ~0.2 s over
    ``seconds`` (a shared virtual machine's other load and CPU steal come in bursts; the median
    block is kept in _CPU["median"]). The rate per CPU-second of the whole run (all threads of
    this process, robust to other load) is left in _CPU["last"]."""
    fn()
    rates = []
    n_all = 0
    t_start = time.perf_counter()
    c0 = time.process_time()
    while True:
        n = 0
        t0 = time.perf_counter()
        while True:
            for _ in range(10):
                fn()
            n += 10
            dt = time.perf_counter() - t0
            if dt >= 0.2:
                break
        rates.append(n * per_call / dt)
        n_all += n
        if time.perf_counter() - t_start >= seconds:
            _CPU["last"] = n_all * per_call / max(time.process_time() - c0, 1e-9)
            _CPU["median"] = float(np.median(rates))
            return max(rates)


def _cpu() -> str:
    return f"[median block {_CPU['median']:,.0f}; {_CPU['last']:,.0f} per CPU-second]"


def acrobot_rate(seconds: float) -> float:
    import gymnasium as gym

    env = gym.make("Acrobot-v1")
    env.reset(seed=0)
    env.action_space.seed(0)
    a = 1

    def fn():
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()

    return _rate(fn, seconds)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mach", type=float, default=15.0)
    ap.add_argument("--batch", type=int, default=256)
    ap.add_argument("--seconds", type=float, default=2.0)
    ap.add_argument("--threads", type=int, default=None, help="numba threads (default: all)")
    args = ap.parse_args(argv)
    if args.batch < 1:
        ap.error(f"--batch must be >= 1, got {args.batch}")
    if not args.seconds > 0:
        ap.error(f"--seconds must be > 0, got {args.seconds}")
    if args.threads is not None and args.threads < 1:
        ap.error(f"--threads must be >= 1, got {args.threads}")

    import numba

    from spaceplane_env.dynamics import Plant, batch
    from spaceplane_env.dynamics import drivers as D
    from spaceplane_env.dynamics.layout import N_AUX

    if args.threads:
        numba.set_num_threads(args.threads)
    plant = Plant.from_config(args.mach)
    tr = plant.trim()
    x0 = tr.x.copy()
    u = tr.u.copy()
    rng = np.random.default_rng(0)

    import os

    la = os.getloadavg()
    print(
        f"machine: {os.cpu_count()} CPUs, load average {la[0]:.2f} {la[1]:.2f} {la[2]:.2f} "
        f"(wall rates are only comparable at a load below the CPU count)"
    )
    acro = acrobot_rate(args.seconds)
    print(f"Gymnasium Acrobot-v1 env.step: {acro:,.0f} steps/s {_cpu()}")

    U1 = u[None, :].copy()
    AUX = np.empty((1, N_AUX))

    # every loop restarts from the trimmed state each 250 steps (10 s): an open-loop vehicle
    # drifts away, and a frozen (flagged) one would be cheaper to "step"
    cnt = [0]

    def restart(X, X0):
        cnt[0] += 1
        if cnt[0] % 250 == 0:
            X[:] = X0

    def single_rate(p, x):
        """Batch-of-one kernel steps per second of plant ``p`` from state ``x``."""
        X1 = x[None, :].copy()
        X10 = X1.copy()
        XO1 = np.empty_like(X1)
        P1 = p.params[None, :]
        AT1, MT1 = p._tables(1)  # MT1: the one shared mass-table row (~2 MB)

        def single_kernel():
            batch.step_batch_serial(X1, U1, P1, AT1, MT1, XO1, AUX)
            X1[:] = XO1
            restart(X1, X10)

        return _rate(single_kernel, args.seconds)

    r = single_rate(plant, x0)
    print(
        f"single vehicle, compiled kernel (batch of one): {r:,.0f} plant steps/s "
        f"({1e6 / r:.1f} us/step; x{r / acro:.1f} Acrobot-v1; target 50,000) {_cpu()}"
    )

    state = {"x": x0.copy()}

    def single_api():
        state["x"] = plant.step(state["x"], u)
        cnt[0] += 1
        if cnt[0] % 250 == 0:
            state["x"] = x0.copy()

    r = _rate(single_api, args.seconds)
    print(
        f"single vehicle, Plant.step (Python API): {r:,.0f} plant steps/s (x{r / acro:.1f}) "
        f"{_cpu()}"
    )

    n = args.batch
    U = np.tile(u, (n, 1))
    IDXn = np.zeros(n, dtype=np.int64)
    AUXn = np.empty((n, N_AUX))

    def batch_rates(p, X, what):
        """Parallel and serial batch kernels on ``p``'s vehicles, one shared mass-table row."""
        P = p.batch_params(n)
        ATn, MTn = p._tables(n)  # per-row aero tables, one shared mass-table row
        XOn = np.empty_like(X)
        X0n = X.copy()
        batch.step_batch_indexed_parallel(X.copy(), U, P, ATn, MTn, IDXn, XOn, AUXn)  # layer up
        for fn, how in (
            (
                D.step_batch_threads,
                f"parallel ({numba.get_num_threads()} threads: caller + workers, Plant.step_batch)",
            ),
            (
                batch.step_batch_indexed_parallel,
                f"numba prange ({numba.get_num_threads()} threads, {numba.threading_layer()})",
            ),
            (batch.step_batch_indexed_serial, "serial kernel (1 thread)"),
        ):

            def step_all(fn=fn):
                fn(X, U, P, ATn, MTn, IDXn, XOn, AUXn)
                X[:] = XOn
                restart(X, X0n)

            r = _rate(step_all, args.seconds, per_call=n)
            target = "; target 500,000 on 2 cores" if fn is D.step_batch_threads else ""
            print(
                f"batch of {n}{what}, {how}: {r:,.0f} vehicle-steps/s "
                f"(x{r / acro:.1f} Acrobot-v1{target}) {_cpu()}"
            )

    X = np.tile(x0, (n, 1))
    X[:, 0] += rng.normal(0.0, 0.01, n)
    batch_rates(plant, X, "")
    # slosh on: 9 modes (3 tanks x 3), 36 more states, the slosh package's coupled kernel
    sp = Plant.from_config(args.mach, slosh=True)
    xs = sp.initial_state()
    r = single_rate(sp, xs)
    print(
        f"single vehicle, slosh on ({sp.n_x} states), compiled kernel: {r:,.0f} plant steps/s "
        f"(x{r / acro:.1f} Acrobot-v1) {_cpu()}"
    )
    batch_rates(sp, np.tile(xs, (n, 1)), ", slosh on")
    print(f"vehicles flagged invalid in the last batch: {int(np.sum(AUXn[:, 0] != 0))}")


if __name__ == "__main__":
    main()
