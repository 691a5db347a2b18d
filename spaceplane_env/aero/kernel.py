"""Compiled evaluation of :class:`~spaceplane_env.aero.database.AeroKernelArrays` tables.

``table`` is ``AeroKernelArrays.table`` (n_alpha, KERNEL_COLS): column 0 alpha knots [rad],
coefficient j's value in column 1 + 2 j and its d/dalpha in column 2 + 2 j, j in
KERNEL_COEFFICIENTS order (CD, CL, Cm, CS_beta, Cl_beta, Cn_beta, CS0, Cl0, Cn0). The cubic
Hermite with these slopes is the database's PCHIP in alpha; alpha outside the knots is
clamped to the end knot and flagged (never extrapolated). Beta enters linearly, as in eqs. A.1.
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True, inline="always")
def _h(table, lo, hi, j, h00, h10, h01, h11):
    col = 1 + 2 * j
    return (
        h00 * table[lo, col]
        + h10 * table[lo, col + 1]
        + h01 * table[hi, col]
        + h11 * table[hi, col + 1]
    )


@njit(cache=True, inline="always")
def hermite_basis(alpha, t_lo, t_hi):
    """The cubic Hermite basis (h00, h10, h01, h11) at ``alpha`` on the knot interval
    [t_lo, t_hi], the slope terms scaled by its length (value_lo h00 + slope_lo h10 + ...)."""
    h = t_hi - t_lo
    s = (alpha - t_lo) / h
    s2 = s * s
    s3 = s2 * s
    return (
        2.0 * s3 - 3.0 * s2 + 1.0,
        (s3 - 2.0 * s2 + s) * h,
        -2.0 * s3 + 3.0 * s2,
        (s3 - s2) * h,
    )


@njit(cache=True, inline="always")
def knot_interval(table, n_alpha, alpha):
    """(lo, hi) = the knots around ``alpha`` (clamped to the table already) by bisection:
    table[lo, 0] <= alpha < table[hi, 0], hi = lo + 1 (lo = n_alpha - 2 at the last knot)."""
    lo = 0
    hi = n_alpha - 1
    while hi - lo > 1:
        mid = (lo + hi) >> 1
        if table[mid, 0] <= alpha:
            lo = mid
        else:
            hi = mid
    return lo, hi


# inlined into the plant's RHS: a call per evaluation (argument passing of the table) cost about
# a sixth of the plant kernel's time
@njit(cache=True, inline="always")
def kernel_coefficients(alpha, beta, table, n_alpha):
    """Coefficients at (alpha, beta) [rad].

    Returns (out_of_range, CD, CS, CL, Cl, Cm, Cn): out_of_range is 1.0 when alpha was clamped.
    CD, CS, CL in the aerodynamic frame with F_A = -(D, S, L) qbar S_ref (thesis eq. 5.4);
    Cl, Cm, Cn in body axes about the moment reference point (Cl, Cn per b_ref, Cm per c_ref).
    """
    oor = 0.0
    a0 = table[0, 0]
    a1 = table[n_alpha - 1, 0]
    if alpha < a0:
        alpha = a0
        oor = 1.0
    elif alpha > a1:
        alpha = a1
        oor = 1.0
    lo, hi = knot_interval(table, n_alpha, alpha)
    h00, h10, h01, h11 = hermite_basis(alpha, table[lo, 0], table[hi, 0])
    cd = _h(table, lo, hi, 0, h00, h10, h01, h11)
    cl_lift = _h(table, lo, hi, 1, h00, h10, h01, h11)
    cm = _h(table, lo, hi, 2, h00, h10, h01, h11)
    cs = _h(table, lo, hi, 6, h00, h10, h01, h11) + _h(table, lo, hi, 3, h00, h10, h01, h11) * beta
    cl_roll = (
        _h(table, lo, hi, 7, h00, h10, h01, h11) + _h(table, lo, hi, 4, h00, h10, h01, h11) * beta
    )
    cn = _h(table, lo, hi, 8, h00, h10, h01, h11) + _h(table, lo, hi, 5, h00, h10, h01, h11) * beta
    return oor, cd, cs, cl_lift, cl_roll, cm, cn


@njit(cache=True)
def kernel_coefficients_body(alpha, beta, table, n_alpha):
    """Coefficients at (alpha, beta) [rad] with the force in body axes.

    Returns (out_of_range, CX, CY, CZ, Cl, Cm, Cn): CX, CY, CZ the aerodynamic force over
    qbar S_ref along body X (forward), Y (right), Z (down), i.e. C_B,A (-CD, -CS, -CL)
    (eqs. 5.4-5.5, B.1); Cl, Cm, Cn body-axis moments about the moment reference point.
    """
    # coefficients are clamped in alpha, the frame rotation uses the true alpha
    oor, cd, cs, cl_lift, cl_roll, cm, cn = kernel_coefficients(alpha, beta, table, n_alpha)
    ca = math.cos(alpha)
    sa = math.sin(alpha)
    cb = math.cos(beta)
    sb = math.sin(beta)
    cx = -cd * ca * cb + cs * ca * sb + cl_lift * sa
    cy = -cd * sb - cs * cb
    cz = -cd * sa * cb + cs * sa * sb - cl_lift * ca
    return oor, cx, cy, cz, cl_roll, cm, cn
