"""``spaceplane evaluate``: one step-command episode of a classic controller (or a trained
model), its metrics.

Example::

    spaceplane evaluate --controller indi --mach 15 --command alpha=1 --fault out:2 --json

The episode is the registered env's (``spaceplane_env/TVCAttitude-v0``), flown by the one
runner ``spaceplane replay`` uses too: the same options give the same episode and the same
metrics (:mod:`spaceplane_env.cli.episode`). Commands are in degrees on ``alpha``, ``beta`` or
``sigma`` (bank), a step at t = 0. Faults in the grammar of :mod:`spaceplane_env.faults`
(``out:E``, ``stuck:E:EPS:PSI``, ``thrust:SCALE[:E]``, ``fluct:AMP:PERIOD[:E]``, ``gimbal:...``,
``noise:...``, ``bias:...``, ``delay:...``, ``@T`` for the onset) with engines 1 (upper), 2 and
3 (lower). The controller is built from the nominal vehicle and the allocator assumes it,
unless ``--fdi oracle`` (``--fault-aware``) tells the allocator which engines are out or stuck
as they strike, or ``--fdi onboard`` lets the controller find them itself from
TVCAttitude-v1's sensors (``baselines.fdi``; the JSON lists its ``detections`` and the engines
it cut, ``cutoffs``); ``--controller indi-ft`` is INDI so with the roll-capable assignment.
Fault-aware, a stuck engine whose moment the healthy actuators cannot hold with a margin is
shut down (thesis 9.3.2; ``configs/env_default.yaml`` ``accommodation``) unless
``--no-shutdown``; the JSON lists the engines shut down under ``shutdown``.
"""

from __future__ import annotations

import argparse
import json
import math

from spaceplane_env.cli.episode import Episode, add_episode_arguments, fly, json_safe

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
    model: str | None = None,
    slosh: bool = False,
    fdi: str | None = None,
    env_version: int | None = None,
) -> dict:
    """Fly the episode and return its metrics (JSON-friendly: inf and nan become None)."""
    args = argparse.Namespace(
        controller=None if model else controller,
        model=model,
        algo="auto",
        mach=float(mach),
        task=command,
        fault=list(faults),
        allocation=allocation,
        fault_aware=bool(fault_aware),
        no_shutdown=not shutdown,
        noise=float(noise_degps2),
        duration=float(duration_s),
        seed=int(seed),
        slosh=bool(slosh),
        fdi=fdi,
        env_version=env_version,
    )
    return summarize(args, fly(args))


def summarize(args: argparse.Namespace, ep: Episode) -> dict:
    """The JSON of ``spaceplane evaluate``: the episode's options, then its metrics."""
    axis, deg = parse_command(args.task)
    metrics = ep.info.get("metrics")
    if metrics is None:  # pragma: no cover - a step task always ends with its metrics
        raise ValueError("the episode ended without metrics")
    out = {
        "controller": ep.name,
        "mach": float(args.mach),
        "command": {"axis": axis, "deg": deg},
        "faults": list(args.fault or []),
        "allocation": ep.allocation,
        "fault_aware": ep.fdi == "oracle",
        "fdi": ep.fdi,
        "env_version": ep.version,
        "shutdown": list(ep.info.get("shutdown", [])),
        "cutoffs": list(ep.info.get("cutoffs", [])),
        "duration_s": args.duration,
        "seed": args.seed,
    }
    if ep.detections is not None:
        out["detections"] = ep.detections
    out.update(metrics)
    return json_safe(out)


def run(args: argparse.Namespace) -> int:
    parse_command(args.task)  # a step command: the metrics are a step response's
    out = summarize(args, fly(args))
    if args.json:
        print(json.dumps(out))
    else:
        for k, v in out.items():
            print(f"{k:24s} {v}")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "evaluate",
        help="one step-command episode of a classic controller or a trained model, its metrics",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_episode_arguments(p, task_default="alpha=1")
    p.set_defaults(func=run)
