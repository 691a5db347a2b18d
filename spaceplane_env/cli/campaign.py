"""``spaceplane campaign NAME``: a campaign of step-command episodes, CSV and PNG figures.

Example::

    spaceplane campaign thrust-mc --runs 1000 --workers 2 --out results/

    spaceplane campaign tank-mc --runs 1000 --backend ray --address auto --out results/

Names: nominal, controllers, thrust-mc, fluctuation, engine-out, stuck, noise, slosh, tank-mc,
sequence (see :mod:`baselines.campaign`). Runs go to local worker processes by default; with
``--backend ray`` to a Ray cluster (``--address auto``, ``HOST:PORT`` or ``ray://HOST:PORT``) or,
with ``--address local`` or none, to a local Ray instance of ``--workers`` CPUs.

``--fdi oracle`` tells every run's allocator of the faults (``--fault-aware`` elsewhere);
``--fdi onboard`` lets the controller find them from TVCAttitude-v1's sensors, each run then
flying v1's env; ``--controller indi-ft`` is INDI so with the roll-capable assignment.
"""

from __future__ import annotations

import argparse
import time


def run(args: argparse.Namespace) -> int:
    from baselines.campaign import campaign_specs, run_campaign, write_outputs

    if args.workers is not None and args.workers < 1:
        raise ValueError(f"workers must be >= 1, got {args.workers}")
    from baselines.fdi import resolve_policy

    # indi-ft: INDI with onboard detection and cutoff, roll-capable unless --allocation says
    controller, allocation, fdi = resolve_policy(
        args.controller, args.allocation, None if args.fdi == "none" else args.fdi
    )
    specs = campaign_specs(args.name, controller, args.runs, args.seed, allocation or "thesis")
    for spec in specs:
        if fdi == "oracle":
            spec["fault_aware"] = True
        elif fdi == "onboard":
            # the controller's own detections, on TVCAttitude-v1 (baselines.fdi)
            spec["fault_aware"] = False
            spec["fdi"] = "onboard"
    if args.fault:
        from spaceplane_env.faults import parse_fault_text

        for f in args.fault:
            parse_fault_text(f)  # a misspelling fails here; each run checks its own ranges
        for spec in specs:
            spec["faults"] = list(spec["faults"]) + list(args.fault)
    t0 = time.perf_counter()
    rows = run_campaign(
        specs, args.workers, progress=not args.quiet, backend=args.backend, address=args.address
    )
    wall = time.perf_counter() - t0
    paths = write_outputs(args.name, rows, args.out)
    lost = sum(bool(r["lost_control"]) for r in rows)
    ok = sum(bool(r["success"]) for r in rows)
    print(f"{args.name}: {len(rows)} runs in {wall:.1f} s; success {ok}, lost control {lost}")
    for p in paths:
        print(p)
    return 0


def register(subparsers) -> None:
    from baselines.campaign import CAMPAIGNS

    p = subparsers.add_parser("campaign", help="run a campaign of episodes (CSV + PNG)")
    p.add_argument("name", choices=CAMPAIGNS)
    p.add_argument(
        "--fault",
        action="append",
        metavar="SPEC",
        help="a fault added to every run (repeatable; the grammar of spaceplane evaluate)",
    )
    from baselines.simulate import CONTROLLERS

    p.add_argument("--controller", default="indi", choices=(*CONTROLLERS, "indi-ft"))
    p.add_argument(
        "--fdi",
        default="none",
        choices=("none", "oracle", "onboard"),
        help="fault information: none (default), oracle (the allocator is told, with the "
        "stuck-engine shutdown) or onboard (the controller's own detections: each run flies "
        "TVCAttitude-v1's env with its sensors and the engine cutoff)",
    )
    p.add_argument(
        "--allocation",
        default=None,
        choices=("thesis", "roll-tvc"),
        help="actuator assignment (default thesis; roll-tvc for indi-ft; the stuck campaign "
        "flies both)",
    )
    p.add_argument("--runs", type=int, default=1000, help="Monte Carlo runs (thrust-mc)")
    p.add_argument("--workers", type=int, default=None, help="local processes or Ray CPUs")
    p.add_argument(
        "--backend",
        default="local",
        choices=("local", "ray"),
        help="local worker processes (default) or Ray tasks",
    )
    p.add_argument(
        "--address",
        default=None,
        help="Ray address: auto, HOST:PORT, ray://HOST:PORT, or local (a local instance)",
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="results", help="output directory")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)
