"""Wall time of the ascents: the point-mass one and the coupled one with a classic controller.

    .venv/bin/python benchmarks/bench_ascent.py [--controller indi] [--rounds 3]

Prints, in one process: the first coupled flight (it builds the 16 design points' plants,
nominal models and controllers), then the best of ``--rounds`` flights with them built, and
the best of ``--rounds`` point-mass ascents (the attitude flown exactly), each with its step
count and microseconds per 0.04 s step. Numba's cache must be warm (``spaceplane warm-up``);
machines differ in speed by 3x or more: compare only figures of one run.
"""

from __future__ import annotations

import argparse
import time


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--controller", default="indi")
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args(argv)
    if args.rounds < 1:
        raise SystemExit(f"--rounds must be >= 1, got {args.rounds}")
    from baselines.ascent import fly_ascent
    from spaceplane_env.trajectory.ascent import fly_point_mass_ascent

    def timed(fn):
        t0 = time.perf_counter()
        out = fn()
        return time.perf_counter() - t0, out

    first, flight = timed(lambda: fly_ascent(args.controller))
    n = len(flight.times_s) - 1
    warm = min(timed(lambda: fly_ascent(args.controller))[0] for _ in range(args.rounds))
    point = [timed(fly_point_mass_ascent) for _ in range(args.rounds)]
    pm = min(p[0] for p in point)
    n_pm = round(point[0][1].duration_s / 0.04)
    print(f"{'case':>44} {'wall [s]':>9} {'steps':>6} {'us/step':>8}")
    print(f"{'coupled, ' + args.controller + ', first flight (builds)':>44} {first:9.2f} {n:6d}")
    print(f"{'coupled, ' + args.controller + ', design points built':>44} {warm:9.2f} {n:6d} "
          f"{warm / n * 1e6:8.0f}")  # fmt: skip
    print(f"{'point mass, attitude flown exactly':>44} {pm:9.2f} {n_pm:6d} {pm / n_pm * 1e6:8.0f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
