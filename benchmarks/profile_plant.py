"""Where a batch plant step spends its time: Linux ``perf`` samples per compiled function.

    .venv/bin/python benchmarks/profile_plant.py [--slosh] [--batch 256] [--seconds 6]
        [--driver serial|threads] [--top 20]

numba's compiled code has no symbols that ``perf report`` can resolve, so this script compiles
the batch kernel afresh into a temporary cache (``NUMBA_CACHE_DIR``, set before numba is
imported: a kernel loaded from the on-disk cache keeps no function table), reads the address of
every function of the kernel's library, runs the batch step in a loop while ``perf record -p``
samples the process, and gives each sample to the function whose code holds it. A function that
LLVM inlined into its caller counts as the caller (``_advance_lanes`` holds the per-vehicle
right-hand side, aero and kinematics included). Prints the share of samples per function and
the batch rate of the run (lower than ``bench_plant.py``'s: the profiler costs a little).

Needs ``perf`` on the PATH and permission to attach to a process of the same user
(``kernel.perf_event_paranoid`` <= 2). The first run compiles the kernel (1-2 minutes).
"""

from __future__ import annotations

import argparse
import bisect
import collections
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time


def _demangle(name: str) -> str:
    """``spaceplane_env.dynamics.lanes._advance_lanes`` from numba's mangled symbol."""
    m = re.match(r"_ZN(.*?)B\d", name)
    if not m:
        return name
    body, parts = m.group(1), []
    while body:
        k = re.match(r"(\d+)", body)
        if not k:
            break
        n = int(k.group(1))
        start = len(k.group(1))
        parts.append(body[start : start + n])
        body = body[start + n :]
    return ".".join(parts) if parts else name


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--slosh", action="store_true", help="slosh on (9 modes, lockstep groups)")
    ap.add_argument("--batch", type=int, default=256)
    ap.add_argument("--seconds", type=float, default=6.0)
    ap.add_argument("--driver", choices=("serial", "threads"), default="serial")
    ap.add_argument("--mach", type=float, default=15.0)
    ap.add_argument("--top", type=int, default=20)
    args = ap.parse_args(argv)
    if args.batch < 1:
        raise SystemExit(f"--batch must be >= 1, got {args.batch}")
    if args.seconds <= 0:
        raise SystemExit(f"--seconds must be > 0, got {args.seconds}")
    if shutil.which("perf") is None:
        raise SystemExit("profile_plant.py needs Linux perf on the PATH (linux-tools / perf)")

    tmp = tempfile.mkdtemp(prefix="spaceplane_profile_")
    os.environ["NUMBA_CACHE_DIR"] = os.path.join(tmp, "numba")  # before numba is imported
    import numpy as np

    from spaceplane_env.dynamics import Plant, batch
    from spaceplane_env.dynamics import drivers as D
    from spaceplane_env.dynamics.layout import N_AUX

    n = args.batch
    plant = Plant.from_config(args.mach, slosh=args.slosh)
    x0 = plant.initial_state() if args.slosh else plant.trim().x
    X = np.tile(x0, (n, 1))
    X0 = X.copy()
    U = np.tile(plant.trim().u, (n, 1))
    P = plant.batch_params(n)
    AT, MT = plant._tables(n)
    IDX = np.zeros(n, dtype=np.int64)
    XO = np.empty_like(X)
    AUX = np.empty((n, N_AUX))
    fn = batch.step_batch_indexed_serial if args.driver == "serial" else D.step_batch_threads
    print(f"compiling the kernel into {tmp} ...", flush=True)
    fn(X, U, P, AT, MT, IDX, XO, AUX)
    compiled = batch.step_rows_indexed if args.driver == "threads" else fn
    lib = next(iter(compiled.overloads.values())).library
    syms = []
    for f in lib._final_module.functions:
        if f.is_declaration:
            continue
        addr = lib.get_pointer_to_function(f.name)
        if addr:
            syms.append((addr, f.name))
    syms.sort()
    if not syms:
        raise SystemExit("no function addresses (was the kernel loaded from a cache?)")
    starts = [a for a, _ in syms]

    data = os.path.join(tmp, "perf.data")
    rec = subprocess.Popen(
        ["perf", "record", "-q", "-p", str(os.getpid()), "-o", data],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    time.sleep(0.5)
    t0 = time.perf_counter()
    c = 0
    while time.perf_counter() - t0 < args.seconds:
        fn(X, U, P, AT, MT, IDX, XO, AUX)
        X[:] = XO
        c += 1
        if c % 250 == 0:  # an open-loop vehicle drifts away: restart every 10 s of flight
            X[:] = X0
    rate = c * n / (time.perf_counter() - t0)
    rec.send_signal(2)
    _, err = rec.communicate(timeout=60)
    if rec.returncode not in (0, -2, 130) or not os.path.exists(data):
        raise SystemExit(f"perf record failed: {err.decode(errors='replace').strip()}")
    out = subprocess.run(
        ["perf", "script", "-i", data, "-F", "ip"], capture_output=True, text=True, check=True
    ).stdout
    counts = collections.Counter()
    total = 0
    for line in out.split():
        ip = int(line, 16)
        total += 1
        i = bisect.bisect_right(starts, ip) - 1
        # past the last function's start by more than any kernel function is long: not ours
        if i < 0 or ip - starts[i] > 1 << 20:
            counts["(outside the kernel: Python, numpy, libm, the OS)"] += 1
        else:
            counts[_demangle(syms[i][1])] += 1
    what = f"slosh on ({plant.n_x} states)" if args.slosh else "rigid"
    per = f", {1e6 / rate:.2f} us per vehicle-step" if args.driver == "serial" else ""
    print(
        f"batch of {n}, {what}, {args.driver} driver: {rate:,.0f} vehicle-steps/s under the "
        f"profiler{per}; {total} samples"
    )
    for name, k in counts.most_common(args.top):
        print(f"{100.0 * k / max(total, 1):6.1f} %  {name}")
    shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
