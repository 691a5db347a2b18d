"""``spaceplane engine``: rocket performance, mass flow and thrust of one engine."""

from __future__ import annotations

import argparse
import json

import numpy as np

#: Ambient pressure of the thesis's reference altitude, 15 km (Table 8.2) [Pa].
PA_15KM = 12111.0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "engine",
        help="rocket engine performance (shifting equilibrium, NASA RP-1311 method)",
        description=(
            "Chamber, throat and exit equilibrium, performance, mass flow and thrust of one "
            "engine. Give --config, or the propellants and operating point (SI units: Pa, m^2); "
            "flags override the config."
        ),
    )
    p.add_argument("--config", help="engine YAML (e.g. configs/engine_fssc12.yaml)")
    p.add_argument("--fuel", choices=["LH2", "CH4", "RP-1"])
    p.add_argument("--oxidizer", choices=["LOX"])
    p.add_argument("--of", type=float, help="oxidizer-to-fuel mass ratio")
    p.add_argument("--pc", type=float, help="chamber pressure [Pa]")
    p.add_argument("--area-ratio", type=float, help="nozzle area ratio A_e/A_t")
    p.add_argument("--exit-area", type=float, help="nozzle exit area [m^2]")
    p.add_argument("--throat-area", type=float, help="nozzle throat area [m^2]")
    p.add_argument(
        "--pa",
        type=float,
        help=f"ambient pressure [Pa] (default: 0 with --json; 0 and {PA_15KM:g} Pa in the table)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument(
        "--write-card",
        action="store_true",
        help="write the --config engine's nominal performance card beside its YAML "
        "(NAME.performance.json: what the env reads instead of compiling the solver)",
    )
    p.set_defaults(func=run)


def _engine_kwargs(args) -> dict:
    from spaceplane_env.propulsion import Engine

    kw: dict = {}
    if args.config:
        base = Engine.from_yaml(args.config)
        kw = {
            "fuel": base.fuel,
            "oxidizer": base.oxidizer,
            "of": base.of,
            "pc": base.pc,
            "area_ratio": base.area_ratio,
            "exit_area": base.exit_area,
            "name": base.name,
        }
    for key, val in (
        ("fuel", args.fuel),
        ("oxidizer", args.oxidizer),
        ("of", args.of),
        ("pc", args.pc),
        ("area_ratio", args.area_ratio),
    ):
        if val is not None:
            kw[key] = val
    if args.exit_area is not None or args.throat_area is not None:
        kw["exit_area"] = args.exit_area
        kw["throat_area"] = args.throat_area
    missing = [k for k in ("fuel", "of", "pc", "area_ratio") if k not in kw]
    if missing:
        flags = ", ".join("--" + m.replace("_", "-") for m in missing)
        raise ValueError(f"give --config or {flags}")
    kw.setdefault("oxidizer", "LOX")
    return kw


def evaluate(args) -> list[dict]:
    """Result dicts (one per ambient pressure) for the parsed arguments."""
    from spaceplane_env.propulsion import G0, Engine, rocket_performance

    kw = _engine_kwargs(args)
    has_area = kw.get("exit_area") is not None or kw.get("throat_area") is not None
    if args.pa is not None:
        pas = [args.pa]
    else:
        pas = [0.0] if args.json else [0.0, PA_15KM]
    results = []
    for pa in pas:
        perf = rocket_performance(
            kw["fuel"], kw["oxidizer"], of=kw["of"], pc=kw["pc"], area_ratio=kw["area_ratio"], pa=pa
        )
        d = perf.to_dict()
        d["isp_s"] = d["isp"] / G0
        d["isp_vac_s"] = d["isp_vac"] / G0
        if has_area:
            eng = Engine(**kw)
            mdot = eng.throat_area * perf.mass_flux_throat
            d["mass_flow"] = mdot
            d["thrust"] = mdot * perf.isp_vac - pa * eng.exit_area
            d["exit_area"] = eng.exit_area
            d["throat_area"] = eng.throat_area
        else:
            d["mass_flow"] = None
            d["thrust"] = None
        d["name"] = kw.get("name", "engine")
        results.append(d)
    return results


def _table(results: list[dict]) -> str:
    r0 = results[0]
    lines = [
        f"{r0['name']}: {r0['fuel']}/{r0['oxidizer']}, O/F {r0['of']:g}, "
        f"pc {r0['pc'] / 1e5:g} bar, area ratio {r0['area_ratio']:g}",
        "shifting equilibrium, infinite-area combustor (NASA RP-1311 method)",
        "",
    ]
    rows = [
        ("ambient pressure", "Pa", lambda d: f"{d['pa']:.1f}"),
        ("chamber temperature", "K", lambda d: f"{d['tc']:.2f}"),
        ("throat pressure", "Pa", lambda d: f"{d['throat']['p']:.1f}"),
        ("characteristic velocity c*", "m/s", lambda d: f"{d['cstar']:.2f}"),
        ("thrust coefficient u_e/c*", "-", lambda d: f"{d['thrust_coefficient']:.4f}"),
        ("exit Mach", "-", lambda d: f"{d['exit_mach']:.4f}"),
        ("exit pressure", "Pa", lambda d: f"{d['pe']:.1f}"),
        ("exit temperature", "K", lambda d: f"{d['exit']['t']:.2f}"),
        ("exit velocity", "m/s", lambda d: f"{d['exit_velocity']:.2f}"),
        ("Isp vacuum", "s", lambda d: f"{d['isp_vac_s']:.2f}"),
        ("Isp at pa", "s", lambda d: f"{d['isp_s']:.2f}"),
    ]
    if r0["mass_flow"] is not None:
        rows += [
            ("mass flow", "kg/s", lambda d: f"{d['mass_flow']:.2f}"),
            ("thrust", "kN", lambda d: f"{d['thrust'] / 1e3:.2f}"),
        ]
    for label, unit, fmt in rows:
        cells = "".join(f"{fmt(d):>14}" for d in results)
        lines.append(f"  {label:<28}{unit:>6}{cells}")
    lines.append("")
    lines.append("  chamber mole fractions:")
    for name, x in r0["mole_fractions"].items():
        lines.append(f"    {name:<6}{x:.5f}")
    return "\n".join(lines)


def write_card(args: argparse.Namespace) -> int:
    from spaceplane_env.propulsion import Engine
    from spaceplane_env.propulsion.engine import card_path

    overrides = [
        "--" + k.replace("_", "-")
        for k in ("fuel", "oxidizer", "of", "pc", "area_ratio", "exit_area", "throat_area", "pa")
        if getattr(args, k) is not None
    ]
    if not args.config or overrides:
        raise ValueError(
            "--write-card needs --config and no other engine flags"
            + (f" (got {', '.join(overrides)})" if overrides else "")
        )
    out = card_path(args.config)
    out.write_text(json.dumps(Engine.from_yaml(args.config).card(), indent=2) + "\n")
    print(f"wrote {out}")
    return 0


def run(args: argparse.Namespace) -> int:
    if args.write_card:
        return write_card(args)
    results = evaluate(args)
    if args.json:
        print(json.dumps(results[0], default=lambda o: np.asarray(o).tolist()))
    else:
        print(_table(results))
    return 0
