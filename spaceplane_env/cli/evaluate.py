"""``spaceplane evaluate``: one step-command episode of a classic controller, its metrics.

Example::

    spaceplane evaluate --controller indi --mach 15 --command alpha=1 --fault engine-out:2 --json

Commands are in degrees on ``alpha``, ``beta`` or ``sigma`` (bank). Faults:
``engine-out:N``, ``stuck:N:EPS_DEG:PSI_DEG``, ``thrust:SCALE[:N]``,
``fluctuation:AMPLITUDE:PERIOD_S[:N]`` with engines 1 (upper), 2 and 3 (lower). The controller
and its allocator are built from the nominal vehicle; the faults act on the simulated one only,
unless ``--fault-aware`` tells the allocator which engines are out or stuck. Fault-aware, a
stuck engine whose moment the healthy actuators cannot hold with a margin is shut down (thesis
9.3.2; ``configs/controllers.yaml`` ``accommodation``) unless ``--no-shutdown``; the JSON lists
the engines shut down under ``shutdown``.
"""

from __future__ import annotations

import argparse
import json
import math

AXES = ("alpha", "beta", "sigma")


def parse_command(text: str) -> tuple[str, float]:
    """``alpha=1`` -> ("alpha", 1.0) [deg]."""
    name, sep, value = text.partition("=")
    if not sep or name not in AXES:
        raise ValueError(f"command must be alpha=DEG, beta=DEG or sigma=DEG, got {text!r}")
    try:
        deg = float(value)
    except ValueError:
        raise ValueError(f"command value must be a number of degrees, got {value!r}") from None
    if not math.isfinite(deg) or deg == 0.0 or abs(deg) > 30.0:
        raise ValueError(f"command must be non-zero and within +-30 deg, got {deg}")
    return name, deg


def _json_safe(obj):
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_json_safe(v) for v in obj]
    return obj


def evaluate(
    controller: str,
    mach: float,
    command: str,
    faults=(),
    allocation: str = "thesis",
    fault_aware: bool = False,
    duration_s: float = 10.0,
    noise_degps2: float = 0.0,
    seed: int = 0,
    shutdown: bool = True,
) -> dict:
    """Run the episode and return its metrics (JSON-friendly: inf and nan become None)."""
    import numpy as np

    from baselines.model import NominalModel
    from baselines.simulate import (
        CONTROLLERS,
        SensorModel,
        accommodate,
        load_controller_config,
        make_controller,
        plant_faults,
        run_episode,
    )
    from spaceplane_env.dynamics.plant import Plant
    from spaceplane_env.metrics import SuccessEnvelope
    from spaceplane_env.mission import MACH_MAX, MACH_MIN

    if controller not in CONTROLLERS:
        raise ValueError(f"controller must be one of {CONTROLLERS}, got {controller!r}")
    if not (MACH_MIN <= mach <= MACH_MAX):
        raise ValueError(f"mach must be in [{MACH_MIN:g}, {MACH_MAX:g}], got {mach}")
    if seed < 0:
        raise ValueError(f"--seed must be an integer >= 0, got {seed}")
    if not (np.isfinite(noise_degps2) and noise_degps2 >= 0.0):
        raise ValueError(f"noise must be >= 0 deg/s^2, got {noise_degps2}")
    axis, deg = parse_command(command)
    cfg = load_controller_config()
    plant = Plant.from_config(float(mach))
    fault_objs = plant_faults(plant, list(faults))
    model = NominalModel(plant, allocation)
    ctrl = make_controller(controller, model, cfg)
    acc = accommodate(model, fault_objs, fault_aware=fault_aware, shutdown=shutdown, config=cfg)
    sensor = SensorModel(
        noise_std_radps2=float(np.deg2rad(noise_degps2)), rng=np.random.default_rng(seed)
    )
    res = run_episode(
        ctrl,
        acc.allocator,
        plant,
        axis=axis,
        command_rad=float(np.deg2rad(deg)),
        duration_s=duration_s,
        faults=fault_objs,
        sensor=sensor,
        envelope=SuccessEnvelope.from_dict(cfg["envelope"]),
        shutdown=acc.shutdown,
        shutdown_delay_s=acc.shutdown_delay_s,
    )
    out = {
        "controller": controller,
        "mach": float(mach),
        "command": {"axis": axis, "deg": deg},
        "faults": list(faults),
        "allocation": allocation,
        "fault_aware": bool(fault_aware),
        "shutdown": list(acc.shutdown),
        "duration_s": duration_s,
    }
    out.update(res.metrics)
    return _json_safe(out)


def run(args: argparse.Namespace) -> int:
    out = evaluate(
        args.controller,
        args.mach,
        args.command,
        args.fault or (),
        args.allocation,
        args.fault_aware,
        args.duration,
        args.noise,
        args.seed,
        not args.no_shutdown,
    )
    if args.json:
        print(json.dumps(out))
    else:
        for k, v in out.items():
            print(f"{k:24s} {v}")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "evaluate", help="one step-command episode of a classic controller and its metrics"
    )
    p.add_argument(
        "--controller", default="indi", choices=("indi", "ndi", "ndi-tss", "lqr", "mf-lqr")
    )
    p.add_argument("--mach", type=float, default=15.0, help="design Mach number, 5-20")
    p.add_argument("--command", default="alpha=1", help="alpha=DEG, beta=DEG or sigma=DEG")
    p.add_argument(
        "--fault",
        action="append",
        help="engine-out:N | stuck:N:EPS:PSI | thrust:SCALE[:N] | "
        "fluctuation:AMP:PERIOD[:N] (repeatable)",
    )
    p.add_argument("--allocation", default="thesis", choices=("thesis", "roll-tvc"))
    p.add_argument(
        "--fault-aware",
        action="store_true",
        help="tell the allocator which engines are out or stuck",
    )
    p.add_argument(
        "--no-shutdown",
        action="store_true",
        help="fault-aware without shutting down a stuck engine the others cannot balance",
    )
    p.add_argument("--duration", type=float, default=10.0, help="episode length [s]")
    p.add_argument(
        "--noise",
        type=float,
        default=0.0,
        help="INDI angular-acceleration noise, standard deviation [deg/s^2]",
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)
