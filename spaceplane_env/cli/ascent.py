"""``spaceplane ascent``: fly the coupled ascent from Mach 5 to Mach 20 with a controller.

Examples::

    spaceplane ascent --controller indi --json
    spaceplane ascent --controller indi --allocation roll-tvc --fault out:2@95 --json
    spaceplane ascent --controller indi --png ascent.png --rrd ascent.rrd

The attitude is flown by the controller on the rotational plant, the translational motion by
:mod:`spaceplane_env.trajectory`, coupled at every 0.04 s step (:mod:`baselines.ascent`;
docs/ascent.md). Faults (``--fault``, repeatable) in the one grammar of
:mod:`spaceplane_env.faults`, with ``@T`` the onset in seconds after Mach 5: plant faults, and
sensor faults on the readings the controller gets (``--seed`` seeds their noise). Prints
``final_mach``, ``final_altitude_m``, ``max_altitude_residual_m`` (against the design points'
altitude at each integer Mach passed), ``propellant_used_kg``, ``duration_s``,
``lost_control``, ``success``.
"""

from __future__ import annotations

import argparse
import json

from spaceplane_env.faults import FAULT_FORMS, parse_fault_text

CONTROLLERS = ("indi", "ndi", "ndi-tss", "lqr", "mf-lqr", "aindi", "lqi", "mf-lqi")
ALLOCATIONS = ("thesis", "roll-tvc")


def run(args: argparse.Namespace) -> int:
    from baselines.ascent import fly_ascent

    faults = [parse_fault_text(text) for text in args.fault]
    flight = fly_ascent(
        controller=args.controller,
        allocation=args.allocation,
        faults=faults,
        seed=args.seed,
        slosh=args.slosh,
    )
    summary = flight.summary()
    if args.png:
        from spaceplane_env.viz.plots import plot_ascent

        plot_ascent(
            flight.times_s,
            flight.mach,
            flight.altitude_m,
            flight.downrange_m,
            flight.attitude[:, 0],
            flight.alpha_cmd,
            args.png,
            title=f"{args.controller} ({args.allocation}) {' '.join(args.fault)}".strip(),
        )
        summary["png"] = args.png
    if args.rrd:
        from spaceplane_env.viz.rerun_adapter import ascent_chunks, write_ascent_rrd

        title = f"{args.controller} ({args.allocation}) {' '.join(args.fault)}".strip()
        chunks = ascent_chunks(
            flight.times_s,
            flight.mach,
            flight.altitude_m,
            flight.downrange_m,
            flight.attitude,
            flight.alpha_cmd,
            title=title,
        )
        write_ascent_rrd(args.rrd, chunks, title=title)
        summary["rrd"] = args.rrd
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        faults = " " + " ".join(args.fault) if args.fault else ""
        print(
            f"{args.controller} ({args.allocation}){faults}:"
            f" {flight.end}, Mach {flight.final_mach:.3f} at {flight.final_altitude_m / 1e3:.2f} km"
            f" after {flight.duration_s:.1f} s; largest altitude residual"
            f" {flight.max_altitude_residual_m:.0f} m; propellant {flight.propellant_used_kg:.0f}"
            f" of {flight.propellant_load_kg:.0f} kg; control "
            f"{'lost' if flight.lost_control else 'kept'}; success {flight.success}"
        )
    return 0 if flight.success else 1


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "ascent",
        help="fly the coupled ascent Mach 5-20 with a classic controller",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--controller", choices=CONTROLLERS, default="indi", help="(default indi)")
    p.add_argument(
        "--allocation", choices=ALLOCATIONS, default="thesis", help="actuator assignment (thesis)"
    )
    p.add_argument(
        "--fault",
        action="append",
        default=[],
        help="fault, repeatable: " + " | ".join(FAULT_FORMS) + ", @T for the onset",
    )
    p.add_argument(
        "--seed", type=int, default=0, help="seed of the sensor faults' noise (default 0)"
    )
    p.add_argument("--slosh", action="store_true", help="the plant with the tanks' slosh modes")
    p.add_argument("--png", help="write the trajectory and attitude plot here")
    p.add_argument(
        "--rrd", help="write a Rerun recording here (trajectory, profile, attitude series)"
    )
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=run)
