"""``spaceplane replay``: run one episode with a policy and write it to a Rerun recording.

Examples::

    spaceplane replay --controller indi --mach 15 --fault stuck:1:4:4 --rrd out.rrd
    spaceplane replay --model runs/sac/model.zip --mach 12 --task beta=1 --rrd sac.rrd --png sac.png
    spaceplane replay --controller indi --fault out:2@1.5 --duration 30 --json

Faults (``--fault``, repeatable) in the one grammar of :mod:`spaceplane_env.faults`, as every
command takes them (angles in deg, times in s; ``@T`` sets the onset; engines 1 upper, 2, 3
lower):

    out:E                   engine E delivers no thrust
    stuck:E:EPS:PSI         engine E's nozzle stuck at (EPS, PSI)
    thrust:SCALE[:E]        thrust multiplied by SCALE (all engines, or engine E)
    fluct:AMP:PERIOD[:E]    thrust fluctuation, amplitude (fraction) and period [s]
    gimbal:RATE_DPS:LAG_S   gimbal rate limit [deg/s] and first-order lag [s]
    noise:SIGNAL:STD        sensor noise (SIGNAL: rates | angular_acceleration)
    bias:SIGNAL:BX,BY,BZ    sensor bias
    delay:SIGNAL:DELAY_S    sensor delay

or a JSON fault spec.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from spaceplane_env.cli.episode import add_episode_arguments, fly, json_safe


def run(args: argparse.Namespace) -> int:
    ep = fly(args, progress=True)
    trace, info, total, n, name = ep.trace, ep.info, ep.total_reward, ep.n_steps, ep.name
    trace.metadata.update(
        {
            "controller": name,
            "seed": args.seed,
            "faults": ep.faults,
            "task": args.task or "default",
            "name": f"{name} M{args.mach:g}" + (" " + " ".join(args.fault) if args.fault else ""),
        }
    )
    summary: dict[str, Any] = {
        "controller": name,
        "mach": args.mach,
        "seed": args.seed,
        "faults": ep.faults,
        "steps": n,
        "duration_s": float(trace.t_s[-1]) if len(trace) else 0.0,
        "return": total,
        "terminated": bool(info.get("lost_control", False)),
        "metrics": json_safe(info.get("metrics")),
    }
    if args.rrd:
        from spaceplane_env.viz.rerun_adapter import write_rrd

        summary["rrd"] = str(write_rrd(trace, args.rrd, slosh_exaggeration=args.slosh_exaggeration))
    if args.png:
        from spaceplane_env.viz.plots import plot_step_response

        png = Path(args.png)
        if png.suffix.lower() != ".png":
            # matplotlib would append .png itself; report the file that is written
            png = png.with_name(png.name + ".png")
        args.png = str(png)
        plot_step_response(
            trace,
            labels=[f"{name} M{args.mach:g}"],
            path=args.png,
            title=summary.get("name") or trace.metadata["name"],
        )
        summary["png"] = str(args.png)
    if args.json:
        print(json.dumps(json_safe(summary), indent=2))
    else:
        print(
            f"{name} at Mach {args.mach:g}: {n} steps ({summary['duration_s']:.2f} s), "
            f"return {total:.3f}" + (" - lost control" if summary["terminated"] else "")
        )
        if summary["metrics"]:
            print(json.dumps(summary["metrics"], indent=2))
        for key in ("rrd", "png"):
            if key in summary:
                print(f"wrote {summary[key]}")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "replay",
        help="run one episode with a policy and record it (Rerun .rrd, PNG plot)",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_episode_arguments(p, task_default=None)
    p.add_argument("--rrd", help="write the Rerun recording here")
    p.add_argument("--png", help="write a step-response plot here")
    p.add_argument(
        "--slosh-exaggeration",
        type=float,
        default=1.0,
        help="scale slosh displacements in the 3D view (1)",
    )
    p.set_defaults(func=run)
