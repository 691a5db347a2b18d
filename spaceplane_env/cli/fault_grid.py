"""``spaceplane fault-grid GRID``: a random grid of fault cases on TVCAttitude-v1, flown in
batches on the vector env (see :mod:`baselines.fault_grid`).

Example::

    spaceplane fault-grid stuck --cases 1000 --policy indi-ft --out results/

Prints the summary (kept control, success with the recovery criterion, cuts, detection delays
per fault kind: median and maximum) and writes ``fault_grid_GRID_POLICY.csv`` (one row per
case) and ``.json`` (the summary) under ``--out``.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path


def run(args: argparse.Namespace) -> int:
    from baselines.fault_grid import draw_cases, run_grid, summarize, write_rows

    if args.batch < 1:
        raise ValueError(f"--batch must be >= 1, got {args.batch}")
    cases = draw_cases(args.grid, args.cases, args.seed)
    t0 = time.perf_counter()
    rows = run_grid(cases, args.policy, batch=args.batch, seed=args.seed)
    wall = time.perf_counter() - t0
    summary = summarize(rows)
    summary.update(grid=args.grid, policy=args.policy, seed=args.seed, wall_s=round(wall, 1))
    out = Path(args.out)
    stem = f"fault_grid_{args.grid}_{args.policy}"
    write_rows(rows, out / f"{stem}.csv")
    (out / f"{stem}.json").write_text(json.dumps(summary, indent=2) + "\n")
    print(json.dumps(summary, indent=2))
    print(out / f"{stem}.csv")
    return 0


def register(subparsers) -> None:
    from baselines.fault_grid import GRIDS
    from baselines.policies import POLICIES

    p = subparsers.add_parser("fault-grid", help="a random grid of fault cases on TVCAttitude-v1")
    p.add_argument("grid", choices=GRIDS)
    p.add_argument("--cases", type=int, default=1000, help="number of cases (1000)")
    p.add_argument("--policy", default="indi-ft", choices=sorted(POLICIES))
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--batch", type=int, default=500, help="sub-envs per vector env (500)")
    p.add_argument("--out", default="results", help="output directory")
    p.set_defaults(func=run)
