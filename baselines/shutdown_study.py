"""Closed-loop check of the stuck-engine shutdown: hold the engine or shut it down, per Mach.

``python -m baselines.shutdown_study [--delay 0.2] [--mach 5 ... 20] [--engines 1 3]
[--angle 4 4]`` flies INDI with the fault-aware roll-capable assignment, one engine stuck at
``--angle`` (eps, psi) [deg], 1 deg steps in alpha, beta and bank, once holding the stuck engine
and once with it shut down ``--delay`` seconds after the fault, and prints per Mach number and
engine the outcome of the three steps (``S`` inside the success envelope, ``x`` under control but
outside it, ``L`` lost) beside the :func:`spaceplane_env.allocation.plan_shutdowns` decision at the
configured margin. docs/controllers.md ("Stuck engine shutdown") quotes its output.
"""

from __future__ import annotations

import argparse

from baselines.model import NominalModel
from baselines.simulate import (
    accommodate,
    actuator_faults,
    load_controller_config,
    make_controller,
    run_episode,
)
from spaceplane_env.allocation import ActuatorFaults
from spaceplane_env.metrics import SuccessEnvelope

__all__ = ["outcomes"]


def _code(m: dict) -> str:
    return "S" if m["success"] else ("L" if m["lost_control"] else "x")


def outcomes(mach: float, engine: int, eps_deg: float, psi_deg: float, delay_s: float) -> dict:
    """{"hold": "SSx", "shutdown": "SSS", "planned": bool} for one design point and engine."""
    from spaceplane_env.dynamics.plant import Plant

    cfg = load_controller_config()
    env = SuccessEnvelope.from_dict(cfg["envelope"])
    plant = Plant.from_config(float(mach))
    model = NominalModel(plant, "roll-tvc")
    ctrl = make_controller("indi", model, cfg)
    f = {"type": "stuck_nozzle", "engine": engine, "eps_deg": eps_deg, "psi_deg": psi_deg}
    out = {"planned": bool(accommodate(model, [f], fault_aware=True, config=cfg).shutdown)}
    for mode, known, shut in (
        ("hold", actuator_faults([f]), ()),
        ("shutdown", ActuatorFaults(out=(engine,)), (engine,)),
    ):
        codes = ""
        for ax in ("alpha", "beta", "sigma"):
            r = run_episode(
                ctrl,
                model.make_allocator(known),
                plant,
                axis=ax,
                faults=[f],
                envelope=env,
                shutdown=shut,
                shutdown_delay_s=delay_s,
            )
            codes += _code(r.metrics)
        out[mode] = codes
    return out


def main(argv=None) -> None:  # pragma: no cover - prints the documented table
    ap = argparse.ArgumentParser(prog="python -m baselines.shutdown_study", description=__doc__)
    ap.add_argument("--delay", type=float, default=0.2, help="shutdown delay after onset [s]")
    ap.add_argument("--mach", type=float, nargs="+", default=list(range(5, 21)))
    ap.add_argument("--engines", type=int, nargs="+", default=[1, 3])
    ap.add_argument("--angle", type=float, nargs=2, default=[4.0, 4.0], metavar=("EPS", "PSI"))
    a = ap.parse_args(argv)
    print(f"stuck at ({a.angle[0]:g}, {a.angle[1]:g}) deg, shutdown {a.delay:g} s after onset;")
    print("alpha / beta / bank steps: S inside the envelope, x outside, L lost control")
    for mach in a.mach:
        cells = []
        for e in a.engines:
            o = outcomes(mach, e, a.angle[0], a.angle[1], a.delay)
            plan = "shut down" if o["planned"] else "hold"
            cells.append(f"engine {e}: hold {o['hold']} shutdown {o['shutdown']} (plan: {plan})")
        print(f"M{mach:g}  " + " | ".join(cells), flush=True)


if __name__ == "__main__":  # pragma: no cover
    main()
