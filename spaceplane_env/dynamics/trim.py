"""Trim: the gimbal deflection that holds the reference angle of attack at a design point.

At the design state (alpha = alpha_ref, beta = sigma = 0, zero rates, the design propellant
state) all three engines take the same elevation deflection eps_trim (azimuth zero) such that the
pitch acceleration q-dot vanishes (zero pitch moment for a vehicle symmetric in y). With the
FSSC-12 layout (engine 1 on the symmetry plane, engines 2 and 3 mirrored) a common deflection
adds no roll or yaw moment; any residual in p-dot and r-dot is reported.

``python -m spaceplane_env.dynamics`` prints the table of all 16 design points.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from .layout import E_EPS_MAX, ENG_STRIDE, N_CONTROL, N_ENGINES, P_ENG, X_GIMBAL, X_P, X_Q, X_R


@dataclass(frozen=True)
class TrimResult:
    """Trim at one design point.

    Attributes:
        mach: design Mach number.
        alpha_rad: reference angle of attack [rad].
        eps_rad: common elevation deflection of the engines [rad] (relative to gimbal zero).
        u: the trim command (7,).
        x: the trimmed state (gimbal entries set).
        qdot_residual: q-dot at the trim [rad/s^2].
        pdot, rdot: roll and yaw accelerations at the trim [rad/s^2].
        aero_moment_y_nm, thrust_moment_y_nm: pitch moments about the COM at the trim [N m].
        inside_limits: the trim lies within the gimbal limits (a root was found there).
    """

    mach: float
    alpha_rad: float
    eps_rad: float
    u: np.ndarray
    x: np.ndarray
    qdot_residual: float
    pdot: float
    rdot: float
    aero_moment_y_nm: float
    thrust_moment_y_nm: float
    inside_limits: bool


def _u_common(eps: float) -> np.ndarray:
    u = np.zeros(N_CONTROL)
    u[0 : 2 * N_ENGINES : 2] = eps
    return u


def trim(plant, x=None, xtol: float = 1.0e-12) -> TrimResult:
    """Trim ``plant`` at state ``x`` (default: its design state); see the module docstring."""
    if not (np.isfinite(xtol) and 0.0 < xtol <= 1.0e-3):
        raise ValueError(f"xtol must be in (0, 1e-3] rad, got {xtol!r}")
    x = np.array(plant.x_design if x is None else x, dtype=float)
    if x.shape != (plant.n_x,) or not np.all(np.isfinite(x)):
        raise ValueError(f"x must be a finite state of shape ({plant.n_x},), got {x!r}")
    x[X_P] = x[X_Q] = x[X_R] = 0.0
    lim = min(plant.params[P_ENG + i * ENG_STRIDE + E_EPS_MAX] for i in range(N_ENGINES))

    def qdot(eps):
        xs = x.copy()
        u = _u_common(eps)
        xs[X_GIMBAL : X_GIMBAL + 6] = u[:6]
        return plant.derivative(xs, u)[X_Q]

    lo, hi = qdot(-lim), qdot(lim)
    if lo * hi <= 0.0:
        eps = brentq(qdot, -lim, lim, xtol=xtol, rtol=4 * np.finfo(float).eps)
        inside = True
    else:
        # no root inside the limits: report the saturated deflection closest to trim
        eps = -lim if abs(lo) < abs(hi) else lim
        inside = False
    u = _u_common(eps)
    xs = x.copy()
    xs[X_GIMBAL : X_GIMBAL + 6] = u[:6]
    dx = plant.derivative(xs, u)
    return TrimResult(
        mach=float(plant.params[0]),
        alpha_rad=float(x[0]),
        eps_rad=float(eps),
        u=u,
        x=xs,
        qdot_residual=float(dx[X_Q]),
        pdot=float(dx[X_P]),
        rdot=float(dx[X_R]),
        aero_moment_y_nm=float(plant.aero_moment_b(xs, u)[1]),
        thrust_moment_y_nm=float(plant.thrust_moment_b(xs, u)[1]),
        inside_limits=inside,
    )


def format_trim_table(rows) -> str:
    """Markdown table of trim results (degrees and kN m at the edge)."""
    lines = [
        "| Mach | alpha_ref [deg] | eps_trim [deg] | aero M_y [kN m] | thrust M_y at trim [kN m] "
        "| q-dot residual [rad/s^2] | inside +-4 deg |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        lines.append(
            f"| {r.mach:.0f} | {math.degrees(r.alpha_rad):.2f} | {math.degrees(r.eps_rad):+.3f} "
            f"| {r.aero_moment_y_nm / 1e3:+.1f} | {r.thrust_moment_y_nm / 1e3:+.1f} "
            f"| {r.qdot_residual:.1e} | {'yes' if r.inside_limits else 'NO'} |"
        )
    return "\n".join(lines)
