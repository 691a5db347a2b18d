"""Translational equations of motion over a spherical, rotating Earth (compiled).

State (Mooij's formulation for HORUS, in Cartesian form): position ``r`` [m] in the
Earth-fixed, rotating frame E (origin at the Earth's centre, Z_E along the rotation axis),
velocity ``V`` [m/s] relative to the rotating atmosphere expressed in E, and mass ``m`` [kg]:
``y = (r, V, m)``, :data:`N_Y` entries. With the Earth's rotation ``w = (0, 0, omega)``:

    dr/dt = V
    dV/dt = g(r) + (F_aero + F_thrust) / m - 2 w x V - w x (w x r)
    dm/dt = -mdot

``g`` is central gravity, with the J2 term optionally (``Q_J2``):

    g = -mu r / |r|^3 [1 + 3/2 J2 (R/|r|)^2 (1 - 5 z^2/|r|^2)]   for x, y
        -mu z / |r|^3 [1 + 3/2 J2 (R/|r|)^2 (3 - 5 z^2/|r|^2)]   for z

The aerodynamic force comes from the vehicle's lift and drag coefficients at the current Mach
and angle of attack (a table on a regular grid, bilinear), the US76 density and speed of
sound (a table in altitude, log-linear); the lift acts perpendicular to ``V`` in the plane of
``V`` and the local vertical, banked by ``sigma`` about ``V`` (right wing down positive).
Sideslip is zero. The thrust acts along the body X axis, which lies at ``alpha`` from ``V``
towards the lift: its magnitude is the running engines' vacuum thrust less the ambient
pressure over their exit area. Attitude (alpha, sigma), thrust and mass flow are held over a
step (:func:`advance`); they come from the caller, which holds the guidance and engine model.

Integration: fixed-step Dormand-Prince 5(4), the tableau of the rotational plant
(:mod:`spaceplane_env.dynamics.integrator`), 5th-order solution.

Every array argument is float64; the parameter vector ``q`` has the slots ``Q_*``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from spaceplane_env.dynamics.integrator import (
    A21,
    A31,
    A32,
    A41,
    A42,
    A43,
    A51,
    A52,
    A53,
    A54,
    A61,
    A62,
    A63,
    A64,
    A65,
    B1,
    B3,
    B4,
    B5,
    B6,
)

__all__ = [
    "N_Q",
    "N_WS_ROWS",
    "N_Y",
    "advance",
    "advance_ws",
    "flight_state",
    "gravity",
    "rhs",
]

#: State slots: position (3), velocity relative to the rotating Earth (3), mass.
Y_R, Y_V, Y_M = 0, 3, 6
N_Y = 7

# Parameter slots of q.
Q_MU = 0  # gravitational parameter [m^3/s^2]
Q_RE = 1  # Earth radius [m] (the sphere of the altitude; J2's reference radius)
Q_OMEGA = 2  # rotation rate [rad/s]
Q_J2 = 3  # J2 (0: central gravity only)
Q_GRAVITY = 4  # 1: gravity on, 0: off (verification)
Q_AERO = 5  # 1: aerodynamic forces on, 0: off
Q_SREF = 6  # aerodynamic reference area [m^2]
Q_T_VAC = 7  # vacuum thrust of the running engines [N]
Q_EXIT_AREA = 8  # their nozzle exit area [m^2] (thrust = T_vac - p_a A_e)
Q_MDOT = 9  # their mass flow [kg/s]
Q_ALPHA = 10  # angle of attack [rad]
Q_SIGMA = 11  # bank angle [rad]
N_Q = 12

# Flight-state slots (flight_state): altitude, speed, Mach, dynamic pressure, density,
# ambient pressure, flight-path angle, heading, thrust, lift, drag.
F_H, F_V, F_MACH, F_QBAR, F_RHO, F_PA, F_GAMMA, F_CHI, F_THRUST, F_LIFT, F_DRAG = range(11)
N_F = 11


@njit(cache=True)
def gravity(r, q, out):
    """Gravitational acceleration [m/s^2] at ``r`` (E frame) into ``out`` (3,)."""
    out[0], out[1], out[2] = _gravity(r[0], r[1], r[2], q)


@njit(cache=True, inline="always")
def _gravity(x, y, z, q):
    """:func:`gravity` at (x, y, z) [m], as three numbers (no array: the stages of a step
    call it six times)."""
    rr = math.sqrt(x * x + y * y + z * z)
    mu = q[Q_MU]
    c = -mu / (rr * rr * rr)
    if q[Q_J2] != 0.0:
        k = 1.5 * q[Q_J2] * (q[Q_RE] / rr) ** 2
        s2 = (z / rr) ** 2
        return (
            c * x * (1.0 + k * (1.0 - 5.0 * s2)),
            c * y * (1.0 + k * (1.0 - 5.0 * s2)),
            c * z * (1.0 + k * (3.0 - 5.0 * s2)),
        )
    return c * x, c * y, c * z


@njit(cache=True)
def _atmosphere(h, atm):
    """(density [kg/m^3], pressure [Pa], speed of sound [m/s]) at altitude ``h`` [m] from the
    table ``atm`` (rows: h0, dh, then n rows of ln rho, ln p, a on the grid h0 + i dh);
    clamped to the table's ends."""
    h0 = atm[0, 0]
    dh = atm[0, 1]
    n = atm.shape[0] - 1
    s = (h - h0) / dh
    if s <= 0.0:
        i, f = 0, 0.0
    elif s >= n - 1:
        i, f = n - 2, 1.0
    else:
        i = int(s)
        f = s - i
    a = atm[1 + i]
    b = atm[2 + i]
    rho = math.exp(a[0] + f * (b[0] - a[0]))
    p = math.exp(a[1] + f * (b[1] - a[1]))
    sos = a[2] + f * (b[2] - a[2])
    return rho, p, sos


@njit(cache=True)
def _coefficients(mach, alpha, aero):
    """(CL, CD) at ``mach``, ``alpha`` [rad] from the table ``aero`` (row 0: mach0, dmach,
    alpha0, dalpha, n_mach, n_alpha; then n_mach x n_alpha rows of CL, CD), bilinear, clamped
    to the grid."""
    m0, dm, a0, da = aero[0, 0], aero[0, 1], aero[0, 2], aero[0, 3]
    nm, na = int(aero[0, 4]), int(aero[0, 5])
    sm = min(max((mach - m0) / dm, 0.0), nm - 1.0)
    sa = min(max((alpha - a0) / da, 0.0), na - 1.0)
    i = min(int(sm), nm - 2)
    j = min(int(sa), na - 2)
    fm = sm - i
    fa = sa - j
    r00 = 1 + i * na + j
    r01 = r00 + 1
    r10 = r00 + na
    r11 = r10 + 1
    cl = (1 - fm) * ((1 - fa) * aero[r00, 0] + fa * aero[r01, 0]) + fm * (
        (1 - fa) * aero[r10, 0] + fa * aero[r11, 0]
    )
    cd = (1 - fm) * ((1 - fa) * aero[r00, 1] + fa * aero[r01, 1]) + fm * (
        (1 - fa) * aero[r10, 1] + fa * aero[r11, 1]
    )
    return cl, cd


@njit(cache=True, inline="always")
def _trig(q):
    """(cos, sin) of the held angle of attack and bank: constant over a step, so a step
    evaluates them once for its six stages."""
    return math.cos(q[Q_ALPHA]), math.sin(q[Q_ALPHA]), math.cos(q[Q_SIGMA]), math.sin(q[Q_SIGMA])


@njit(cache=True, inline="always")
def _force_terms(y, q, atm, aero, trig):
    """Aerodynamic plus thrust force [N] (E frame) and (thrust [N], lift [N], drag [N], Mach,
    qbar [Pa], density, ambient pressure), as numbers: (fx, fy, fz, thrust, ...); ``trig``
    is :func:`_trig` of ``q``."""
    rx, ry, rz = y[0], y[1], y[2]
    vx, vy, vz = y[3], y[4], y[5]
    rr = math.sqrt(rx * rx + ry * ry + rz * rz)
    v = math.sqrt(vx * vx + vy * vy + vz * vz)
    need_atm = q[Q_AERO] != 0.0 or q[Q_EXIT_AREA] != 0.0
    rho = pa = 0.0
    sos = 1.0
    if need_atm:
        rho, pa, sos = _atmosphere(rr - q[Q_RE], atm)
    thrust = q[Q_T_VAC] - pa * q[Q_EXIT_AREA]
    if thrust < 0.0:
        thrust = 0.0
    if v == 0.0:
        return 0.0, 0.0, 0.0, thrust, 0.0, 0.0, 0.0, 0.0, rho, pa
    ux, uy, uz = vx / v, vy / v, vz / v
    # the lift direction at zero bank: the local vertical without its component along V
    wx, wy, wz = rx / rr, ry / rr, rz / rr
    d = wx * ux + wy * uy + wz * uz
    lx, ly, lz = wx - d * ux, wy - d * uy, wz - d * uz
    ln = math.sqrt(lx * lx + ly * ly + lz * lz)
    if ln < 1e-12:  # vertical flight: no lift plane; lift taken as zero
        lx = ly = lz = 0.0
    else:
        lx, ly, lz = lx / ln, ly / ln, lz / ln
    # banked by sigma about V towards the right wing (right = V x up)
    sx, sy, sz = uy * lz - uz * ly, uz * lx - ux * lz, ux * ly - uy * lx
    ca, sa, cs, sn = trig
    lx, ly, lz = cs * lx + sn * sx, cs * ly + sn * sy, cs * lz + sn * sz
    mach = v / sos
    qbar = 0.5 * rho * v * v
    lift = drag = 0.0
    if q[Q_AERO] != 0.0:
        cl, cd = _coefficients(mach, q[Q_ALPHA], aero)
        lift = qbar * q[Q_SREF] * cl
        drag = qbar * q[Q_SREF] * cd
    fl = lift + thrust * sa
    fd = thrust * ca - drag
    return (fd * ux + fl * lx, fd * uy + fl * ly, fd * uz + fl * lz, thrust, lift, drag, mach,
            qbar, rho, pa)  # fmt: skip


@njit(cache=True, inline="always")
def rhs(y, q, atm, aero, dy):
    """dy/dt of the state ``y`` (see the module docstring) into ``dy`` (N_Y,)."""
    _rhs(y, q, atm, aero, dy, _trig(q))


@njit(cache=True, inline="always")
def _rhs(y, q, atm, aero, dy, trig):
    """:func:`rhs` with the step's :func:`_trig`."""
    gx = gy = gz = 0.0
    if q[Q_GRAVITY] != 0.0:
        gx, gy, gz = _gravity(y[0], y[1], y[2], q)
    fx, fy, fz, _, _, _, _, _, _, _ = _force_terms(y, q, atm, aero, trig)
    om = q[Q_OMEGA]
    rx, ry = y[0], y[1]
    vx, vy = y[3], y[4]
    m = y[Y_M]
    # -2 w x V - w x (w x r), w = (0, 0, om)
    dy[0] = y[3]
    dy[1] = y[4]
    dy[2] = y[5]
    dy[3] = gx + fx / m + 2.0 * om * vy + om * om * rx
    dy[4] = gy + fy / m - 2.0 * om * vx + om * om * ry
    dy[5] = gz + fz / m
    dy[6] = -q[Q_MDOT]


#: rows of the workspace of :func:`advance_ws`: the six stages, the state, a stage's input
N_WS_ROWS = 8


@njit(cache=True)
def advance(y, q, atm, aero, dt, nsub, out):
    """``nsub`` DOPRI5 substeps of ``dt / nsub`` from ``y`` into ``out`` (N_Y,), the
    parameters ``q`` held."""
    advance_ws(y, q, atm, aero, dt, nsub, out, np.empty((N_WS_ROWS, N_Y)))


@njit(cache=True, inline="always")
def advance_ws(y, q, atm, aero, dt, nsub, out, ws):
    """:func:`advance` with the caller's workspace ``ws`` (N_WS_ROWS, N_Y) (a batch's step
    allocates it once for all its rows)."""
    h = dt / nsub
    trig = _trig(q)
    k = ws[:6]
    x = ws[6]
    tmp = ws[7]
    for i in range(N_Y):
        x[i] = y[i]
    for _ in range(nsub):
        _rhs(x, q, atm, aero, k[0], trig)
        for i in range(N_Y):
            tmp[i] = x[i] + h * A21 * k[0, i]
        _rhs(tmp, q, atm, aero, k[1], trig)
        for i in range(N_Y):
            tmp[i] = x[i] + h * (A31 * k[0, i] + A32 * k[1, i])
        _rhs(tmp, q, atm, aero, k[2], trig)
        for i in range(N_Y):
            tmp[i] = x[i] + h * (A41 * k[0, i] + A42 * k[1, i] + A43 * k[2, i])
        _rhs(tmp, q, atm, aero, k[3], trig)
        for i in range(N_Y):
            tmp[i] = x[i] + h * (A51 * k[0, i] + A52 * k[1, i] + A53 * k[2, i] + A54 * k[3, i])
        _rhs(tmp, q, atm, aero, k[4], trig)
        for i in range(N_Y):
            tmp[i] = x[i] + h * (
                A61 * k[0, i] + A62 * k[1, i] + A63 * k[2, i] + A64 * k[3, i] + A65 * k[4, i]
            )
        _rhs(tmp, q, atm, aero, k[5], trig)
        for i in range(N_Y):
            x[i] = x[i] + h * (
                B1 * k[0, i] + B3 * k[2, i] + B4 * k[3, i] + B5 * k[4, i] + B6 * k[5, i]
            )
    for i in range(N_Y):
        out[i] = x[i]


@njit(cache=True, inline="always")
def flight_state(y, q, atm, aero, out):
    """The flight state of ``y`` into ``out`` (N_F,): altitude [m] above the sphere, speed
    relative to the atmosphere [m/s], Mach, qbar [Pa], density, ambient pressure [Pa],
    flight-path angle and heading [rad] (heading from local north towards east), thrust,
    lift and drag [N]."""
    _, _, _, thrust, lift, drag, mach, qbar, rho, pa = _force_terms(y, q, atm, aero, _trig(q))
    rx, ry, rz = y[0], y[1], y[2]
    vx, vy, vz = y[3], y[4], y[5]
    rr = math.sqrt(rx * rx + ry * ry + rz * rz)
    v = math.sqrt(vx * vx + vy * vy + vz * vz)
    # local east and north of the spherical Earth
    rxy = math.sqrt(rx * rx + ry * ry)
    if rxy > 0.0:
        ex, ey = -ry / rxy, rx / rxy
    else:
        ex, ey = 0.0, 1.0
    nx, ny, nz = -rz / rr * rx / max(rxy, 1e-300), -rz / rr * ry / max(rxy, 1e-300), rxy / rr
    up = (rx * vx + ry * vy + rz * vz) / rr
    out[F_H] = rr - q[Q_RE]
    out[F_V] = v
    out[F_MACH] = mach
    out[F_QBAR] = qbar
    out[F_RHO] = rho
    out[F_PA] = pa
    out[F_GAMMA] = math.asin(min(1.0, max(-1.0, up / v))) if v > 0.0 else 0.0
    out[F_CHI] = math.atan2(ex * vx + ey * vy, nx * vx + ny * vy + nz * vz)
    out[F_THRUST] = thrust
    out[F_LIFT] = lift
    out[F_DRAG] = drag
