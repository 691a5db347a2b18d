"""FSSC-12 ascent design points (thesis Table 2.3) and their interpolation in Mach.

Which columns drive the model
-----------------------------
Table 2.3 lists M, h, qbar, V and alpha, digitised separately from different graphs; with
US76 they disagree by up to 19 % in qbar (M5, if h and M are taken as given) and 10 % in V
(M20). The model takes **Mach, dynamic pressure and angle of attack as exact** and derives
the rest:

- Mach is the index of the design points and the argument of the aerodynamic database.
- qbar scales every aerodynamic force and moment, the disturbance that the TVC must
  balance; it is the column the controllability results depend on most.
- alpha is the trim condition the controllers hold.
- Altitude is solved from ``qbar = 0.5 gamma p(h) M^2`` with US76 (within 1.7 km of the table,
  0.8 km at M20: it enters only through the ambient pressure of the engines, where
  ``p_a A_e`` is below 0.1 % of the thrust, and through gravity). ``V = M a(h)``.
- The velocity column is the least trustworthy (4.93, 4.91, 4.97 km/s from M18 to M20 cannot
  be reconciled with any atmosphere); it is reported, not used.

``residuals()`` returns the table-minus-model differences of the non-driving columns;
``python -m spaceplane_env.mission`` prints them. The table itself, with its source, is in
``configs/mission_fssc12.yaml``.

Between the 16 points, altitude and alpha are interpolated in Mach with a monotone cubic
Hermite (PCHIP, thesis section 7.2.2); the atmosphere is then evaluated at that altitude, so
every :class:`DesignPoint` is self-consistent with US76.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
import yaml
from scipy.interpolate import PchipInterpolator
from scipy.optimize import brentq

from spaceplane_env.atmosphere import GAMMA_AIR, H_MAX_M, H_MIN_M, gravity, us76
from spaceplane_env.resources import config_path, resolve

#: The design range of Table 2.3: every Mach number the models and envs accept.
MACH_MIN = 5.0
MACH_MAX = 20.0
DESIGN_MACHS = tuple(range(5, 21))
DRIVING_COLUMNS = ("mach", "qbar_pa", "alpha_deg")
_COLUMNS = (
    "mach",
    "altitude_km",
    "qbar_pa",
    "velocity_kmps",
    "alpha_deg",
    "beta_deg",
    "sigma_deg",
)


@dataclass(frozen=True)
class DesignPoint:
    """Trajectory point. SI units, angles in rad; atmosphere from US76 at ``altitude_m``."""

    mach: float
    altitude_m: float
    velocity_mps: float
    qbar_pa: float
    alpha_rad: float
    beta_rad: float
    sigma_rad: float
    pressure_pa: float
    density_kgpm3: float
    temperature_k: float
    gravity_mps2: float
    speed_of_sound_mps: float


@dataclass(frozen=True)
class MissionTable:
    """Table 2.3 as read from the config: one array per column (table units)."""

    source: str
    mach: np.ndarray
    altitude_km: np.ndarray
    qbar_pa: np.ndarray
    velocity_kmps: np.ndarray
    alpha_deg: np.ndarray
    beta_deg: np.ndarray
    sigma_deg: np.ndarray


def load_table(path: str | Path | None = None) -> MissionTable:
    """Read the design-point table from YAML (default ``configs/mission_fssc12.yaml``)."""
    path = resolve(path) if path is not None else config_path("mission_fssc12.yaml")
    with open(path) as f:
        cfg = yaml.safe_load(f)
    if tuple(cfg.get("columns", ())) != _COLUMNS:
        raise ValueError(f"columns in {path} must be {list(_COLUMNS)}")
    rows = np.asarray(cfg["points"], dtype=np.float64)
    if rows.ndim != 2 or rows.shape[1] != len(_COLUMNS):
        raise ValueError(f"points in {path} must be rows of {len(_COLUMNS)} numbers")
    if np.any(np.diff(rows[:, 0]) <= 0.0):
        raise ValueError("points: mach must be strictly increasing")
    if np.any(rows[:, 2] <= 0.0):
        raise ValueError("points: qbar_pa must be > 0")
    cols = {name: rows[:, i].copy() for i, name in enumerate(_COLUMNS)}
    return MissionTable(source=str(cfg.get("source", "")), **cols)


def altitude_for_qbar(mach: float, qbar_pa: float) -> float:
    """Geometric altitude [m] where US76 gives ``qbar = 0.5 gamma p M^2`` at this Mach."""
    target = math.log(qbar_pa / (0.5 * GAMMA_AIR * mach * mach))

    def f(h):
        return math.log(us76(h).pressure) - target

    if f(H_MIN_M) < 0.0 or f(H_MAX_M) > 0.0:
        raise ValueError(
            f"qbar_pa = {qbar_pa} at mach = {mach} needs an altitude outside "
            f"[{H_MIN_M:.0f}, {H_MAX_M:.0f}] m"
        )
    return brentq(f, H_MIN_M, H_MAX_M, xtol=1.0e-6, rtol=1.0e-14)


@lru_cache(maxsize=4)
def _model(path: str | None = None):
    table = load_table(path)
    alt_m = np.array(
        [altitude_for_qbar(m, q) for m, q in zip(table.mach, table.qbar_pa, strict=True)]
    )
    return (
        table,
        alt_m,
        PchipInterpolator(table.mach, alt_m),
        PchipInterpolator(table.mach, table.alpha_deg),
        PchipInterpolator(table.mach, table.beta_deg),
        PchipInterpolator(table.mach, table.sigma_deg),
    )


def _point(mach: float, altitude_m: float, alpha_deg: float, beta_deg: float, sigma_deg: float):
    atm = us76(altitude_m)
    v = mach * atm.speed_of_sound
    return DesignPoint(
        mach=float(mach),
        altitude_m=float(altitude_m),
        velocity_mps=float(v),
        qbar_pa=float(0.5 * atm.density * v * v),
        alpha_rad=math.radians(alpha_deg),
        beta_rad=math.radians(beta_deg),
        sigma_rad=math.radians(sigma_deg),
        pressure_pa=atm.pressure,
        density_kgpm3=atm.density,
        temperature_k=atm.temperature,
        gravity_mps2=gravity(altitude_m),
        speed_of_sound_mps=atm.speed_of_sound,
    )


def design_point(mach: float, config: str | Path | None = None) -> DesignPoint:
    """Design point at any Mach in [5, 20] (PCHIP between the 16 points of Table 2.3).

    Raises ValueError naming ``mach`` and the range for values outside [5, 20] or non-finite.
    """
    try:
        m = float(mach)
    except (TypeError, ValueError):
        raise ValueError(f"mach must be a number in [{MACH_MIN}, {MACH_MAX}]") from None
    if not (MACH_MIN <= m <= MACH_MAX):
        raise ValueError(f"mach = {mach} is outside the design range [{MACH_MIN}, {MACH_MAX}]")
    _, _, h_i, a_i, b_i, s_i = _model(None if config is None else str(config))
    return _point(m, float(h_i(m)), float(a_i(m)), float(b_i(m)), float(s_i(m)))


def design_points(config: str | Path | None = None) -> tuple[DesignPoint, ...]:
    """The 16 design points (M = 5, 6, ..., 20)."""
    return tuple(design_point(m, config) for m in DESIGN_MACHS)


@dataclass(frozen=True)
class Residual:
    """Table 2.3 value minus model value for the non-driving columns at one design point."""

    mach: float
    altitude_table_m: float
    altitude_model_m: float
    velocity_table_mps: float
    velocity_model_mps: float
    qbar_table_pa: float
    qbar_model_pa: float

    @property
    def altitude_error_m(self) -> float:
        return self.altitude_table_m - self.altitude_model_m

    @property
    def velocity_error_rel(self) -> float:
        return self.velocity_table_mps / self.velocity_model_mps - 1.0

    @property
    def qbar_error_rel(self) -> float:
        """Driving column: zero to solver precision."""
        return self.qbar_table_pa / self.qbar_model_pa - 1.0


def residuals(config: str | Path | None = None) -> tuple[Residual, ...]:
    """Residuals of Table 2.3 against the model at the 16 design points."""
    table = _model(None if config is None else str(config))[0]
    out = []
    for i, m in enumerate(table.mach):
        dp = design_point(m, config)
        out.append(
            Residual(
                mach=float(m),
                altitude_table_m=float(table.altitude_km[i] * 1.0e3),
                altitude_model_m=dp.altitude_m,
                velocity_table_mps=float(table.velocity_kmps[i] * 1.0e3),
                velocity_model_mps=dp.velocity_mps,
                qbar_table_pa=float(table.qbar_pa[i]),
                qbar_model_pa=dp.qbar_pa,
            )
        )
    return tuple(out)


def residual_report(config: str | Path | None = None) -> str:
    """Human-readable residual table (what ``python -m spaceplane_env.mission`` prints)."""
    lines = [
        "Design points: driving columns mach, qbar, alpha (exact); h from US76 p(h), V = M a(h)",
        f"{'M':>4} {'h_tab km':>9} {'h_mod km':>9} {'dh km':>7} {'V_tab':>7} {'V_mod':>7} "
        f"{'dV %':>6} {'q_tab Pa':>9} {'dq %':>8}",
    ]
    for r in residuals(config):
        lines.append(
            f"{r.mach:4.0f} {r.altitude_table_m / 1e3:9.2f} {r.altitude_model_m / 1e3:9.3f} "
            f"{r.altitude_error_m / 1e3:+7.2f} {r.velocity_table_mps:7.0f} "
            f"{r.velocity_model_mps:7.0f} {100 * r.velocity_error_rel:+6.1f} "
            f"{r.qbar_table_pa:9.1f} {100 * r.qbar_error_rel:+8.1e}"
        )
    return "\n".join(lines)


if __name__ == "__main__":
    print(residual_report())
