"""Generate the estimated (non-public) data files of the aero database.

``generate_tables(out_dir)`` writes the 18 Newtonian files (Cm0, the sideslip derivatives,
the elevon, rudder and body-flap increments) and the two public files (CL0, CD0 from the
HORUS-2B table) into ``out_dir``. Run through ``tools/aero_newtonian/build_tables.py``;
the shipped files in ``spaceplane_env/aero/data`` are its output.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import yaml

from spaceplane_env.aero import newtonian as nt
from spaceplane_env.resources import config_path

PUBLIC_CSV = (
    Path(__file__).resolve().parents[2] / "tools" / "aero_newtonian" / "horus2b_clean_cl_cd.csv"
)  # verbatim copy of ../shared/data/horus2b_clean_cl_cd.csv (Mooij 1995)
PUBLIC_SOURCE = (
    "E. Mooij, The HORUS-2B reference vehicle, TU Delft Memorandum M-692 (1995), Tables 5.3 "
    "(CD) and 5.6 (CL); clean, untrimmed, zero deflection. Blank cells held at the last "
    "published value as in Mooij, Re-entry Systems (Springer 2024), App. B: CD(M1.2, alpha "
    "35/40/45) = 1.08; CD(M1.5, 45) = 1.32; CL(M1.2, 25..45) = 1.17; CL(M1.5, 40/45) = 1.38. "
    "HORUS-2B reference area 110 m^2; the thesis applies the same coefficients to FSSC-12 "
    "with 338.3 m^2."
)

DESCRIPTIONS = {
    "Cm0": "pitching moment, clean, zero sideslip",
    "CS_beta": "side-force derivative dCS/dbeta (CS positive toward -Y_A, eq. 5.4)",
    "Cl_beta": "rolling-moment derivative dCl/dbeta",
    "Cn_beta": "yawing-moment derivative dCn/dbeta",
    "dCD_el": "drag increment of the left elevon",
    "dCS_el": "side-force increment of the left elevon",
    "dCL_el": "lift increment of the left elevon",
    "dCl_el": "rolling-moment increment of the left elevon",
    "dCm_el": "pitching-moment increment of the left elevon",
    "dCn_el": "yawing-moment increment of the left elevon",
    "dCSbeta_el": "side-force derivative increment of the left elevon",
    "dCD_rl": "drag increment of the left rudder",
    "dCS_rl": "side-force increment of the left rudder",
    "dCn_rl": "yawing-moment increment of the left rudder",
    "dCnbeta_rl": "yawing-moment derivative increment of the left rudder",
    "dCD_b": "drag increment of the body flap",
    "dCL_b": "lift increment of the body flap",
    "dCm_b": "pitching-moment increment of the body flap",
}
SURFACE_OF = {"el": "elevon_l", "rl": "rudder_l", "b": "body_flap"}
DEFLECTION_NOTE = {
    "el": "delta = left elevon deflection, trailing edge down positive",
    "rl": "delta = left rudder deflection, outward (trailing edge to -Y) positive",
    "b": "delta = body-flap deflection, trailing edge down positive",
}


def load_settings(config: str | Path | None = None) -> dict:
    path = Path(config) if config is not None else config_path("aero_fssc12.yaml")
    with open(path) as fh:
        raw = yaml.safe_load(fh)
    est = raw["newtonian_estimate"]
    return {"reference": raw["reference"], "estimate": est, "path": str(path)}


def estimate_setup(config: str | Path | None = None):
    """(panels, reference kwargs for newtonian.coefficients, settings) of the estimate."""
    s = load_settings(config)
    est = s["estimate"]
    k = float(est["length_scale"])
    geom = replace(nt.Geometry(), **(est.get("geometry") or {}))
    panels = nt.build_panels(geom, scale=k)
    mrp = np.asarray(s["reference"]["r_mrp_b_m"], dtype=float) * k
    ref = dict(
        s_ref=float(est["s_ref_m2"]),
        b_ref=float(est["b_ref_m"]),
        c_ref=float(est["c_ref_m"]),
        r_mrp_b=mrp,
    )
    return panels, ref, s


def _write(path: Path, header_lines, columns, rows):
    with open(path, "w") as fh:
        for h in header_lines:
            fh.write(f"# {h}\n")
        fh.write(",".join(columns) + "\n")
        for r in rows:
            fh.write(",".join(_fmt(v) for v in r) + "\n")


def _fmt(v: float) -> str:
    if float(v).is_integer() and abs(v) < 1e6:
        return f"{v:.1f}"
    return f"{v:.6e}"


def _public_tables(out_dir: Path, public_csv: Path):
    raw = np.genfromtxt(public_csv, delimiter=",", comments="#", dtype=str)
    header, body = raw[0], raw[1:]
    machs = header[2:]
    completions = {
        ("CD", "M1.2", 35.0): 1.08,
        ("CD", "M1.2", 40.0): 1.08,
        ("CD", "M1.2", 45.0): 1.08,
        ("CD", "M1.5", 45.0): 1.32,
        ("CL", "M1.5", 40.0): 1.38,
        ("CL", "M1.5", 45.0): 1.38,
    }
    for a in (25.0, 30.0, 35.0, 40.0, 45.0):
        completions[("CL", "M1.2", a)] = 1.17
    for coef in ("CD", "CL"):
        rows = []
        for r in body[body[:, 0] == coef]:
            alpha = float(r[1])
            vals = []
            for m, cell in zip(machs, r[2:], strict=True):
                v = float(cell)
                if math.isnan(v):
                    v = completions[(coef, m, alpha)]
                vals.append(v)
            rows.append([alpha, *vals])
        _write(
            out_dir / f"{coef}0.csv",
            [
                f"coefficient: {coef}0",
                f"definition: clean {'drag' if coef == 'CD' else 'lift'} coefficient "
                "f(alpha, M), aerodynamic frame (Table A.1)",
                "unit: 1",
                f"source: {PUBLIC_SOURCE}",
                "copied from tools/aero_newtonian/horus2b_clean_cl_cd.csv (= ../shared/data/) by "
                "tools/aero_newtonian/build_tables.py",
            ],
            ["alpha_deg", *machs],
            rows,
        )


def newtonian_grid(panels, ref, est):
    """Coefficient arrays of the estimate: dict name -> (deltas_deg or None, values)."""
    machs = [float(m) for m in est["mach"]]
    alphas = [float(a) for a in est["alpha_deg"]]
    db = math.radians(float(est["beta_step_deg"]))

    def c(panels_, m, a, b=0.0):
        return nt.coefficients(panels_, m, math.radians(a), b, **ref)

    out = {}
    base = np.array([[c(panels, m, a) for m in machs] for a in alphas], dtype=object)
    plus = np.array([[c(panels, m, a, db) for m in machs] for a in alphas], dtype=object)
    minus = np.array([[c(panels, m, a, -db) for m in machs] for a in alphas], dtype=object)

    def grid(arr, key):
        return np.array([[d[key] for d in row] for row in arr])

    out["Cm0"] = (None, grid(base, "Cm"))
    for key, name in (("CS", "CS_beta"), ("Cl", "Cl_beta"), ("Cn", "Cn_beta")):
        out[name] = (None, (grid(plus, key) - grid(minus, key)) / (2.0 * db))

    surfaces = {
        "el": (est["elevon_deg"], ("CD", "CS", "CL", "Cl", "Cm", "Cn"), ("CS",)),
        "rl": (est["rudder_deg"], ("CD", "CS", "Cn"), ("Cn",)),
        "b": (est["body_flap_deg"], ("CD", "CL", "Cm"), ()),
    }
    for tag, (deltas, keys, deriv_keys) in surfaces.items():
        deltas = [float(d) for d in deltas]
        vals = {k: np.zeros((len(deltas), len(alphas), len(machs))) for k in keys}
        dvals = {k: np.zeros((len(deltas), len(alphas), len(machs))) for k in deriv_keys}
        for i, d in enumerate(deltas):
            p = nt.deflect(panels, {SURFACE_OF[tag]: math.radians(d)})
            for j, a in enumerate(alphas):
                for k_m, m in enumerate(machs):
                    cd = c(p, m, a)
                    for k in keys:
                        vals[k][i, j, k_m] = cd[k] - base[j, k_m][k]
                    for k in deriv_keys:
                        dp = c(p, m, a, db)[k] - plus[j, k_m][k]
                        dm = c(p, m, a, -db)[k] - minus[j, k_m][k]
                        dvals[k][i, j, k_m] = (dp - dm) / (2.0 * db)
        for k in keys:
            out[f"d{k}_{tag}"] = (deltas, vals[k])
        for k in deriv_keys:
            out[f"d{k}beta_{tag}"] = (deltas, dvals[k])
    return out


def generate_tables(
    out_dir: str | Path, config: str | Path | None = None, public_csv: str | Path | None = None
) -> list[Path]:
    """Write all 20 data files into ``out_dir``; returns their paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    panels, ref, s = estimate_setup(config)
    est = s["estimate"]
    public_csv = Path(public_csv) if public_csv is not None else PUBLIC_CSV
    _public_tables(out_dir, public_csv)
    machs = [float(m) for m in est["mach"]]
    alphas = [float(a) for a in est["alpha_deg"]]
    mach_cols = [f"M{m:g}" for m in machs]
    mrp = s["reference"]["r_mrp_b_m"]
    src = (
        "modified Newtonian estimate (Cp = Cp_max sin^2 theta, Cp_max from the normal-shock "
        "stagnation pressure at each Mach, leeward panels Cp = 0) on the HORUS-like panel "
        "geometry of spaceplane_env/aero/newtonian.py at HORUS-2B size (length scale "
        f"{est['length_scale']}), reference S {est['s_ref_m2']} m^2, c {est['c_ref_m']} m, "
        f"b {est['b_ref_m']} m; generated by tools/aero_newtonian/build_tables.py from "
        "configs/aero_fssc12.yaml. Not Mooij's data: replace with a transcription of Mooij "
        "(1995) Tables 5.1-5.8 when available (same format)."
    )
    grids = newtonian_grid(panels, ref, est)
    for name, (deltas, vals) in grids.items():
        unit = "1/rad" if "beta" in name else "1"
        header = [
            f"coefficient: {name}",
            f"definition: {DESCRIPTIONS[name]}; forces in aerodynamic axes, moments in body "
            "axes (Cl, Cn per b_ref, Cm per c_ref)",
            f"unit: {unit}",
            f"moment reference point (FSSC-12 body frame, m): {mrp}",
            f"source: {src}",
        ]
        if deltas is None:
            rows = [[a, *vals[j]] for j, a in enumerate(alphas)]
            cols = ["alpha_deg", *mach_cols]
        else:
            tag = name.rsplit("_", 1)[1]
            header.insert(2, DEFLECTION_NOTE[tag])
            rows = [[a, d, *vals[i, j]] for i, d in enumerate(deltas) for j, a in enumerate(alphas)]
            cols = ["alpha_deg", "delta_deg", *mach_cols]
        _write(out_dir / f"{name}.csv", header, cols, rows)
    return sorted(out_dir.glob("*.csv"))


def validation(config: str | Path | None = None, public_csv: str | Path | None = None):
    """Newtonian CL, CD against the public HORUS-2B table at M10, M20, alpha 10-40 deg.

    Returns a list of (mach, alpha_deg, CL_newt, CL_pub, CD_newt, CD_pub).
    """
    panels, ref, _ = estimate_setup(config)
    public_csv = Path(public_csv) if public_csv is not None else PUBLIC_CSV
    raw = np.genfromtxt(public_csv, delimiter=",", comments="#", dtype=str)
    header, body = list(raw[0]), raw[1:]
    out = []
    for m in (10.0, 20.0):
        col = header.index(f"M{m:g}")
        for a in range(10, 45, 5):
            pub = {
                coef: float(body[(body[:, 0] == coef) & (body[:, 1].astype(float) == a)][0, col])
                for coef in ("CL", "CD")
            }
            c = nt.coefficients(panels, m, math.radians(a), 0.0, **ref)
            out.append((m, float(a), c["CL"], pub["CL"], c["CD"], pub["CD"]))
    return out
