"""The equations of motion of the FSSC-12 upper stage (compiled right-hand side).

All functions are numba ``@njit(cache=True)`` and touch only flat float64 arrays whose layouts are
named in :mod:`spaceplane_env.dynamics.layout`. The per-vehicle inputs are

- ``x``  state (n_x,), ``u`` control (7,),
- ``P``  parameter row (N_PARAM,),
- ``AT`` aero table (n_alpha_max, AT_COLS): alpha knots, values and slopes of a cubic Hermite
  (PCHIP) interpolant of each coefficient at the vehicle's design Mach number,
- ``MT`` mass-model table row (flat): ``[n_params, n_table, mass params, mass table, slosh
  block]`` (see :func:`update_mass_properties` and :func:`slosh_workspace`),
- ``H`` the held quantities (``H_*``: mass properties, engine directions and forces), ``D``
  the diagnostics of an evaluation (``D_*``).

Equations (thesis numbering):

- Euler equations with the full inertia tensor (5.14, 5.17): omega_dot = J^-1 (M - omega x J omega).
- Single-point kinematics of the aerodynamic angles (5.22): the trajectory frame (velocity
  vector) does not rotate at a fixed design point, so the angle rates follow from the body rates
  alone; singular at beta = +-90 deg (the integrator flags it).
- Aerodynamic moment about the current COM (5.2-5.7): body-axis moment coefficients about the
  moment reference point plus (r_mrp - r_com) x F_aero (the physical lever arm from the COM to the
  point where the force acts).
- Thrust of each engine along its gimbal direction with exact trigonometry (5.8):
  F = T (cos psi cos eps, sin psi cos eps, -sin eps); moment (r_engine - r_com) x F (5.12-5.13).
- Roll thrusters: a torque about X_B, saturated at the RCS limit. Gravity acts at the COM: no
  moment.
- Slosh on (``P[P_SLOSH_ON]``): the coupled rigid-body + spring-mass equations of
  :mod:`.slosh` replace the Euler equations; the slosh states follow the 15 rigid-body entries.
- Actuators (:func:`actuator_update`): first-order lag, rate limit, saturation and a stuck
  gimbal, advanced once per substep by the integrator.

The integrator (:mod:`.integrator`) and the lockstep lanes (:mod:`.lanes`) call :func:`rhs`;
the Python API evaluates it through :func:`evaluate`.
"""

import math

import numpy as np
from numba import njit

from spaceplane_env.aero.kernel import kernel_coefficients
from spaceplane_env.mass.tables import vehicle_mass_properties

from .layout import (
    E_EPS0,
    E_EPS_MAX,
    E_FLUCT_AMP,
    E_FLUCT_OMEGA,
    E_FLUCT_PHASE,
    E_MDOT,
    E_POS,
    E_PSI0,
    E_SCALE,
    E_STUCK,
    E_STUCK_EPS,
    E_THRUST,
    ENG_STRIDE,
    N_ENGINES,
    N_RIGID,
    P_AERO_ON,
    P_BREF,
    P_COM,
    P_CREF,
    P_DT,
    P_ENG,
    P_INCL_MODE,
    P_J,
    P_LAG_GAIN,
    P_MASS_FULL,
    P_MASS_MODE,
    P_MASS_UPDATE,
    P_MDIST,
    P_MRP,
    P_N_ALPHA,
    P_OF,
    P_QBAR,
    P_RATE_LIMIT,
    P_RCS_MAX,
    P_SLOSH_ON,
    P_SREF,
    P_USED_FUEL_MAX,
    P_USED_OX_MAX,
    U_RCS_X,
    X_ALPHA,
    X_BETA,
    X_GIMBAL,
    X_P,
    X_Q,
    X_R,
    X_SIGMA,
    X_SLOSH,
    X_TIME,
    X_USED_FUEL,
    X_USED_OX,
)
from .slosh import (
    slosh_rhs_flat,
)
from .vec3 import put3, sym_adjugate

# Fast-math flags that keep IEEE NaN / inf semantics (the status checks rely on them).
_FAST = {"contract", "arcp", "nsz", "reassoc", "afn"}

# Held quantities (workspace row H): mass properties and engine thrust directions.
H_COM = 0  # 3
H_JINV = 3  # 9, row-major
H_J = 12  # 9, row-major
H_INCL = 21
H_DIR = 22  # 3 per engine: unit thrust direction, body frame
H_MOUT = H_DIR + 3 * N_ENGINES  # 10: scratch output of the mass-model evaluator
H_FT = H_MOUT + 10  # 3: total thrust force, body frame [N]
H_MT0 = H_FT + 3  # 3: sum of r_engine x F_engine about the body origin [N m]
H_MDOT = H_MT0 + 3  # total mass flow [kg/s]
H_FLUCT = H_MDOT + 1  # 1.0 when some engine's thrust fluctuates (recompute at every stage)
H_RIGID_MASS = H_FLUCT + 1  # slosh on: mass of the vehicle without the slosh masses [kg]
H_TRIG = H_RIGID_MASS + 1  # 6: alpha0, sin, cos, beta0, sin, cos at the substep's start
# 6: slosh on, deferred (the lockstep path): moment about the COM and force [N m, N, body]
H_LOADS = H_TRIG + 6
N_HELD = H_LOADS + 6

# Diagnostics row D written by every RHS evaluation.
D_FSPEC = 0  # 3 specific force [m/s^2]
D_MOMENT = 3  # 3 total moment about the COM [N m]
D_MASS = 6
D_OOR = 7
D_F_AERO = 8  # 3 aero force, body frame [N]
D_M_AERO = 11  # 3 aero moment about the COM [N m]
D_F_THRUST = 14  # 3 total thrust force [N]
D_M_THRUST = 17  # 3 thrust moment about the COM [N m]
D_M_RCS = 20  # roll-thruster torque about X_B [N m]
N_DIAG = 21


# Angle-addition sine and cosine near a base angle whose sine and cosine are known. Within a
# 0.01 s substep alpha and beta move by |d| << 0.05 rad, where the Taylor series below (to d^9)
# is exact to far below one ulp; the result differs from libm by ~1 ulp. It replaces 20 of the
# 24 sincos calls per control step (a fifth of the rigid kernel's time); larger |d|, and a base
# that is not finite, fall back to libm.
TRIG_MAX_D = 0.05


@njit(cache=True, fastmath=_FAST, inline="always")
def _sincos_near(a, a0, s0, c0):
    if abs(a - a0) < TRIG_MAX_D:
        return _taylor_near(a, a0, s0, c0)
    return math.sin(a), math.cos(a)


@njit(cache=True, inline="always")
def _taylor_near(a, a0, s0, c0):
    """The series branch of :func:`_sincos_near` (the lane passes select libm's values where
    |a - a0| >= TRIG_MAX_D themselves); inlined, it takes its caller's fast-math flags."""
    d = a - a0
    d2 = d * d
    sd = d * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0 * (1.0 - d2 / 42.0 * (1.0 - d2 / 72.0))))
    cd = 1.0 - d2 / 2.0 * (1.0 - d2 / 12.0 * (1.0 - d2 / 30.0 * (1.0 - d2 / 56.0)))
    return s0 * cd + c0 * sd, c0 * cd - s0 * sd


@njit(cache=True, inline="always")
def _aero_body_force(f1, f2, f3, sa, ca, sb, cb):
    """F_B = C_A,B^T F_A (eqs. 5.5, B.1) of the aerodynamic-frame force (f1, f2, f3)."""
    return (
        cb * ca * f1 - sb * ca * f2 - sa * f3,
        sb * f1 + cb * f2,
        cb * sa * f1 - sb * sa * f2 + ca * f3,
    )


@njit(cache=True, inline="always")
def _angle_rates(sa, ca, sb, cb, p, q, r):
    """alpha_dot, beta_dot, sigma_dot of the single-point kinematics (5.22)."""
    cpr = ca * p + sa * r
    return q - sb / cb * cpr, sa * p - ca * r, -cpr / cb


@njit(cache=True, inline="always")
def _trig_base(x, H):
    """Base angles of :func:`_sincos_near` at state ``x`` into ``H[H_TRIG:]``."""
    a = x[X_ALPHA]
    b = x[X_BETA]
    H[H_TRIG] = a
    H[H_TRIG + 1] = math.sin(a)
    H[H_TRIG + 2] = math.cos(a)
    H[H_TRIG + 3] = b
    H[H_TRIG + 4] = math.sin(b)
    H[H_TRIG + 5] = math.cos(b)


@njit(cache=True)
def invert_inertia(J, Jinv):
    """Inverse of the symmetric 3x3 inertia tensor ``J`` (row-major, 9) into ``Jinv`` (5.18)."""
    (c00, c01, c02, c11, c12, c22), det = sym_adjugate((J[0], J[1], J[2], J[4], J[5], J[8]))
    inv = 1.0 / det
    Jinv[0] = c00 * inv
    Jinv[1] = c01 * inv
    Jinv[2] = c02 * inv
    Jinv[3] = c01 * inv
    Jinv[4] = c11 * inv
    Jinv[5] = c12 * inv
    Jinv[6] = c02 * inv
    Jinv[7] = c12 * inv
    Jinv[8] = c22 * inv


@njit(cache=True)
def update_mass_properties(x, P, MT, fx, fy, fz, H):
    """COM, inertia tensor and its inverse for the current propellant state into ``H``.

    Mass mode 0: constant COM and inertia from the parameter row (tests, simple studies).
    Mass mode 1: the mass model's compiled table evaluator; ``MT`` is
    ``[n_params, n_table, params..., table..., slosh block]`` (:class:`~spaceplane_env.mass.
    MassTables` arrays; the slosh block is described at :func:`slosh_workspace`).
    The liquid's free-surface inclination comes from the specific force (fx, fy, fz) [m/s^2]
    (``atan2(f_x, -f_z)``, clipped to +-pi/2; kept from the last evaluation when the X-Z
    component vanishes) or, in inclination mode 1, equals alpha (thesis 5.6).
    """
    if P[P_INCL_MODE] == 1.0:
        incl = x[X_ALPHA]
    elif fx * fx + fz * fz > 1.0e-24:
        incl = math.atan2(fx, -fz)
    else:
        incl = H[H_INCL]
    half_pi = 0.5 * math.pi
    if incl > half_pi:
        incl = half_pi
    elif incl < -half_pi:
        incl = -half_pi
    H[H_INCL] = incl
    if P[P_MASS_MODE] == 1.0:
        npar = int(MT[0])
        ntab = int(MT[1])
        out = H[H_MOUT : H_MOUT + 10]
        vehicle_mass_properties(
            x[X_USED_OX],
            x[X_USED_FUEL],
            incl,
            MT[2 : 2 + npar],
            MT[2 + npar : 2 + npar + ntab],
            out,
        )
        H[H_COM] = out[1]
        H[H_COM + 1] = out[2]
        H[H_COM + 2] = out[3]
        jxx = out[4]
        jyy = out[5]
        jzz = out[6]
        jxy = out[7]
        jxz = out[8]
        jyz = out[9]
    else:
        H[H_COM] = P[P_COM]
        H[H_COM + 1] = P[P_COM + 1]
        H[H_COM + 2] = P[P_COM + 2]
        jxx = P[P_J]
        jyy = P[P_J + 1]
        jzz = P[P_J + 2]
        jxy = P[P_J + 3]
        jxz = P[P_J + 4]
        jyz = P[P_J + 5]
    H[H_J + 0] = jxx
    H[H_J + 1] = jxy
    H[H_J + 2] = jxz
    H[H_J + 3] = jxy
    H[H_J + 4] = jyy
    H[H_J + 5] = jyz
    H[H_J + 6] = jxz
    H[H_J + 7] = jyz
    H[H_J + 8] = jzz
    invert_inertia(H[H_J : H_J + 9], H[H_JINV : H_JINV + 9])


@njit(cache=True)
def engine_directions(x, P, H):
    """Unit thrust direction of each engine (eq. 5.8) from its gimbal zero plus gimbal angle;
    flags in ``H[H_FLUCT]`` whether any engine's thrust fluctuates (time-dependent thrust)."""
    fl = 0.0
    for i in range(N_ENGINES):
        e = P_ENG + i * ENG_STRIDE
        eps = P[e + E_EPS0] + x[X_GIMBAL + 2 * i]
        psi = P[e + E_PSI0] + x[X_GIMBAL + 2 * i + 1]
        ce = math.cos(eps)
        H[H_DIR + 3 * i] = math.cos(psi) * ce
        H[H_DIR + 3 * i + 1] = math.sin(psi) * ce
        H[H_DIR + 3 * i + 2] = -math.sin(eps)
        if P[e + E_FLUCT_OMEGA] != 0.0 and P[e + E_FLUCT_AMP] != 0.0:
            fl = 1.0
    H[H_FLUCT] = fl


@njit(cache=True)
def engine_forces(x, P, H):
    """Total thrust force F_T, its moment about the body origin sum(r_i x F_i) and the total mass
    flow at time x[X_TIME] into H (the moment about the COM is then M0 - r_com x F_T)."""
    t = x[X_TIME]
    fx = 0.0
    fy = 0.0
    fz = 0.0
    mx = 0.0
    my = 0.0
    mz = 0.0
    mdot = 0.0
    starved = x[X_USED_OX] >= P[P_USED_OX_MAX] or x[X_USED_FUEL] >= P[P_USED_FUEL_MAX]
    if not starved:
        for i in range(N_ENGINES):
            e = P_ENG + i * ENG_STRIDE
            k = P[e + E_SCALE]
            w = P[e + E_FLUCT_OMEGA]
            if w != 0.0:
                k *= 1.0 + P[e + E_FLUCT_AMP] * math.sin(w * t + P[e + E_FLUCT_PHASE])
            tn = P[e + E_THRUST] * k
            gx = tn * H[H_DIR + 3 * i]
            gy = tn * H[H_DIR + 3 * i + 1]
            gz = tn * H[H_DIR + 3 * i + 2]
            rx = P[e + E_POS]
            ry = P[e + E_POS + 1]
            rz = P[e + E_POS + 2]
            fx += gx
            fy += gy
            fz += gz
            mx += ry * gz - rz * gy
            my += rz * gx - rx * gz
            mz += rx * gy - ry * gx
            mdot += P[e + E_MDOT] * k
    put3(H, H_FT, (fx, fy, fz))
    put3(H, H_MT0, (mx, my, mz))
    H[H_MDOT] = mdot


# The slosh workspace is one flat float64 buffer W (one array through the hot loop: a tuple of
# 21 arrays passed down every RHS call cost the rigid kernel ~half its time in numba's atomic
# reference counting): the modes (14 n, the mass table's slosh block, :func:`slosh_load`), the
# rigid part's COM (3) and inertia (9) that the coupled kernel reads at 14 n, then scratch for
# the vehicle's COM (3) and inertia (9). Views of it are made only where slosh is on.
_SLOSH_EXTRA = 24


@njit(cache=True)
def slosh_n_modes(n_x):
    """Number of slosh modes of a state of ``n_x`` entries (0: slosh off)."""
    n = (n_x - N_RIGID) // 4
    return n if n > 0 else 0


@njit(cache=True)
def slosh_buffer_size(n_x):
    """Length of the flat slosh workspace for a state of ``n_x`` entries."""
    return 14 * slosh_n_modes(n_x) + _SLOSH_EXTRA


@njit(cache=True)
def slosh_buffer(n_x):
    """Zeroed flat slosh workspace W for a state of ``n_x`` entries (fill with
    :func:`slosh_load`); reused across vehicles and steps."""
    return np.zeros(slosh_buffer_size(n_x))


@njit(cache=True)
def slosh_views(W, n):
    """Views of buffer ``W`` for ``n`` modes: mode mass (n,), position (n, 3), directions
    (n, 2, 3), stiffness (n, 2), damping (n, 2) (body frame, SI), the rigid part's COM (3,) and
    inertia (3, 3), and the vehicle COM (3,) and inertia (3, 3) scratch."""
    mm = W[0:n]
    mp = W[n : 4 * n].reshape((n, 3))
    md = W[4 * n : 10 * n].reshape((n, 2, 3))
    mk = W[10 * n : 12 * n].reshape((n, 2))
    mc = W[12 * n : 14 * n].reshape((n, 2))
    o = 14 * n
    rc = W[o : o + 3]
    rj = W[o + 3 : o + 12].reshape((3, 3))
    com = W[o + 12 : o + 15]
    jt = W[o + 15 : o + 24].reshape((3, 3))
    return (mm, mp, md, mk, mc, rc, rj, com, jt)


@njit(cache=True)
def slosh_load(MT, W, n):
    """Copies the slosh block of the mass-table row ``MT`` into the mode part of buffer ``W``.

    The slosh block (after the mass tables) is ``[n, mode_mass (n), mode_pos_b (n, 3),
    mode_dir_b (n, 2, 3), mode_k (n, 2), mode_c (n, 2)]`` (``slosh.pack_modes`` arrays,
    C order), the layout of the first 14 n entries of :func:`slosh_views`.
    """
    if n > 0:
        o = 2 + int(MT[0]) + int(MT[1]) + 1
        for i in range(14 * n):
            W[i] = MT[o + i]


@njit(cache=True)
def slosh_workspace(MT, n_x):
    """Slosh arrays of one vehicle, unpacked from the end of its mass-table row ``MT``.

    The state holds ``q.ravel()`` then ``qdot.ravel()`` after index N_RIGID, so
    n = (n_x - N_RIGID) / 4 modes (layout of the block at :func:`slosh_load`). Returns the
    :func:`slosh_views` tuple (n = 0: slosh off): mode mass, position, directions, stiffness,
    damping, then the rigid-part and scratch arrays.
    """
    n = slosh_n_modes(n_x)
    W = slosh_buffer(n_x)
    slosh_load(MT, W, n)
    return slosh_views(W, n)


@njit(cache=True, inline="always")
def _add_point_inertia_flat(J, o, m, r0, r1, r2):
    """slosh._add_point_inertia on ``J[o : o + 9]`` (row-major) with the lever (r0, r1, r2)."""
    r = (r0, r1, r2)
    rr = r0 * r0 + r1 * r1 + r2 * r2
    for a in range(3):
        for b in range(3):
            J[o + 3 * a + b] += m * ((rr if a == b else 0.0) - r[a] * r[b])


@njit(cache=True, fastmath=False)
def _slosh_rigid_part(mass, H, W, n):
    """Rigid part (vehicle without the slosh masses at their attachment points) into W, H:
    :func:`~spaceplane_env.dynamics.slosh.rigid_part`'s arithmetic, statement for statement,
    on the flat buffer (no views, no allocation: once per mass update of every vehicle).
    ``fastmath=False`` explicitly: a callee without it inherits its first caller's fast-math
    flags (numba), and its bits would then depend on which caller compiled it first."""
    o = 14 * n
    m_r = mass
    for k in range(n):
        m_r -= W[k]
    if m_r <= 0.0:
        raise ValueError("rigid_part: slosh masses must be smaller than total_mass")
    for a in range(3):
        s = mass * H[H_COM + a]
        for k in range(n):
            s -= W[k] * W[n + 3 * k + a]
        W[o + a] = s / m_r
    for i in range(9):
        W[o + 3 + i] = H[H_J + i]
    for k in range(n):
        p = n + 3 * k
        _add_point_inertia_flat(
            W, o + 3, -W[k], W[p] - H[H_COM], W[p + 1] - H[H_COM + 1], W[p + 2] - H[H_COM + 2]
        )
    _add_point_inertia_flat(
        W, o + 3, -m_r, W[o] - H[H_COM], W[o + 1] - H[H_COM + 1], W[o + 2] - H[H_COM + 2]
    )
    H[H_RIGID_MASS] = m_r


@njit(cache=True)
def _slosh_accel(x, mx, my, mz, fx, fy, fz, H, W, n, K, kr):
    """omega_dot and the slosh state derivatives from the coupled kernel into ``K[kr]``.

    The flat entry point reads the modes from ``W[0 : 14 n]`` (:func:`slosh_load`) and the rigid
    part from ``W[14 n : 14 n + 12]`` (rc, rj of :func:`slosh_views`, written by
    :func:`_slosh_rigid_part`), q and qdot from the state: no views, no copies."""
    slosh_rhs_flat(
        W,
        n,
        H[H_RIGID_MASS],
        14 * n,
        x[X_P],
        x[X_Q],
        x[X_R],
        mx,
        my,
        mz,
        fx,
        fy,
        fz,
        x,
        X_SLOSH,
        K[kr],
        X_P,
    )


@njit(cache=True, fastmath=_FAST, inline="always")
def rhs(x, u, P, AT, MT, H, update_mass, K, kr, D, W, diag, defer):
    """State derivative ``K[kr]`` at ``x`` with the engines' directions held in ``H``.

    ``defer`` (slosh on, the lockstep path): the angular and slosh accelerations are left to the
    caller, who evaluates the coupled slosh kernel for many vehicles at once; the moment about
    the COM and the force it needs go into ``H[H_LOADS : H_LOADS + 6]`` instead, and every
    other entry of ``K[kr]`` (and ``D``) is written as usual.

    ``update_mass`` recomputes the mass properties in ``H`` from this evaluation's specific force
    (always done in mass-update mode 0, "stage"). The thrust is recomputed here only when it
    fluctuates in time; otherwise the values that ``engine_forces`` put in ``H`` at the start of
    the substep hold (they depend on the gimbal angles and the scale only). Writes diagnostics
    into ``D`` when ``diag`` (the stage loop needs none of them).
    """
    alpha = x[X_ALPHA]
    beta = x[X_BETA]
    p = x[X_P]
    q = x[X_Q]
    r = x[X_R]
    mass = P[P_MASS_FULL] - x[X_USED_OX] - x[X_USED_FUEL]
    sa, ca = _sincos_near(alpha, H[H_TRIG], H[H_TRIG + 1], H[H_TRIG + 2])
    sb, cb = _sincos_near(beta, H[H_TRIG + 3], H[H_TRIG + 4], H[H_TRIG + 5])

    # aerodynamic force (body frame) and moment about the moment reference point
    fax = 0.0
    fay = 0.0
    faz = 0.0
    max_ = 0.0
    may = 0.0
    maz = 0.0
    oor = 0.0
    if P[P_AERO_ON] != 0.0:
        # the aero package's evaluator (alpha clamped to the table and flagged, never
        # extrapolated); forces in the aerodynamic frame, F_A = -(D, S, L) (eq. 5.4)
        oor, c_d, c_s, c_l, c_roll, c_pitch, c_yaw = kernel_coefficients(
            alpha, beta, AT, int(P[P_N_ALPHA])
        )
        qs = P[P_QBAR] * P[P_SREF]
        f1 = -qs * c_d
        f2 = -qs * c_s
        f3 = -qs * c_l
        # body frame, F_B = C_A,B^T F_A (eqs. 5.5, B.1)
        fax, fay, faz = _aero_body_force(f1, f2, f3, sa, ca, sb, cb)
        max_ = qs * P[P_BREF] * c_roll
        may = qs * P[P_CREF] * c_pitch
        maz = qs * P[P_BREF] * c_yaw

    if H[H_FLUCT] != 0.0:
        engine_forces(x, P, H)
    ftx = H[H_FT]
    fty = H[H_FT + 1]
    ftz = H[H_FT + 2]
    if update_mass or P[P_MASS_UPDATE] == 0.0:
        # the thrust force does not depend on the COM, so the specific force comes first
        update_mass_properties(
            x, P, MT, (fax + ftx) / mass, (fay + fty) / mass, (faz + ftz) / mass, H
        )
        if W is not None and P[P_SLOSH_ON] != 0.0:
            _slosh_rigid_part(mass, H, W, slosh_n_modes(x.shape[0]))
    cx = H[H_COM]
    cy = H[H_COM + 1]
    cz = H[H_COM + 2]
    # thrust moment about the COM (eqs. 5.12-5.13): sum r_i x F_i - r_com x F_T
    mtx = H[H_MT0] - (cy * ftz - cz * fty)
    mty = H[H_MT0 + 1] - (cz * ftx - cx * ftz)
    mtz = H[H_MT0 + 2] - (cx * fty - cy * ftx)

    # aero moment transferred from the moment reference point to the COM (eqs. 5.6-5.7)
    rax = P[P_MRP] - cx
    ray = P[P_MRP + 1] - cy
    raz = P[P_MRP + 2] - cz
    max_ += ray * faz - raz * fay
    may += raz * fax - rax * faz
    maz += rax * fay - ray * fax

    m_rcs = u[U_RCS_X]
    lim = P[P_RCS_MAX]
    if m_rcs > lim:
        m_rcs = lim
    elif m_rcs < -lim:
        m_rcs = -lim

    mx = max_ + mtx + m_rcs + P[P_MDIST]
    my = may + mty + P[P_MDIST + 1]
    mz = maz + mtz + P[P_MDIST + 2]

    if W is not None and P[P_SLOSH_ON] != 0.0 and defer:
        H[H_LOADS] = mx
        H[H_LOADS + 1] = my
        H[H_LOADS + 2] = mz
        H[H_LOADS + 3] = fax + ftx
        H[H_LOADS + 4] = fay + fty
        H[H_LOADS + 5] = faz + ftz
    elif W is not None and P[P_SLOSH_ON] != 0.0:
        # coupled rigid body + slosh masses (the slosh package's kernel) replaces Euler's
        # equation; the moment is about the q = 0 COM (the mass model's COM)
        _slosh_accel(
            x, mx, my, mz, fax + ftx, fay + fty, faz + ftz, H, W, slosh_n_modes(x.shape[0]), K, kr
        )
    else:
        # Euler equations (5.14) with the full tensor
        hx = H[H_J] * p + H[H_J + 1] * q + H[H_J + 2] * r
        hy = H[H_J + 3] * p + H[H_J + 4] * q + H[H_J + 5] * r
        hz = H[H_J + 6] * p + H[H_J + 7] * q + H[H_J + 8] * r
        gx = mx - (q * hz - r * hy)
        gy = my - (r * hx - p * hz)
        gz = mz - (p * hy - q * hx)
        K[kr, X_P] = H[H_JINV] * gx + H[H_JINV + 1] * gy + H[H_JINV + 2] * gz
        K[kr, X_Q] = H[H_JINV + 3] * gx + H[H_JINV + 4] * gy + H[H_JINV + 5] * gz
        K[kr, X_R] = H[H_JINV + 6] * gx + H[H_JINV + 7] * gy + H[H_JINV + 8] * gz

    # single-point kinematics (5.22)
    K[kr, X_ALPHA], K[kr, X_BETA], K[kr, X_SIGMA] = _angle_rates(sa, ca, sb, cb, p, q, r)

    of = P[P_OF]
    mdot = H[H_MDOT]
    K[kr, X_USED_OX] = mdot * of / (1.0 + of)
    K[kr, X_USED_FUEL] = mdot / (1.0 + of)
    for i in range(X_GIMBAL, X_TIME):
        K[kr, i] = 0.0
    K[kr, X_TIME] = 1.0

    if not diag:
        return
    put3(D, D_FSPEC, ((fax + ftx) / mass, (fay + fty) / mass, (faz + ftz) / mass))
    put3(D, D_MOMENT, (mx, my, mz))
    D[D_MASS] = mass
    D[D_OOR] = oor
    put3(D, D_F_AERO, (fax, fay, faz))
    put3(D, D_M_AERO, (max_, may, maz))
    put3(D, D_F_THRUST, (ftx, fty, ftz))
    put3(D, D_M_THRUST, (mtx, mty, mtz))
    D[D_M_RCS] = m_rcs


@njit(cache=True)
def rhs_call(x, u, P, AT, MT, H, update_mass, K, kr, D, W):
    """``rhs`` behind a call (not inlined): for the evaluations outside the stage loop."""
    rhs(x, u, P, AT, MT, H, update_mass, K, kr, D, W, True, False)


@njit(cache=True)
def gimbal_target(u, P, i, k):
    """Commanded angle k (0 elevation, 1 azimuth) of engine i after saturation or stuck override."""
    e = P_ENG + i * ENG_STRIDE
    if P[e + E_STUCK] != 0.0:
        return P[e + E_STUCK_EPS + k]
    lim = P[e + E_EPS_MAX + k]
    c = u[2 * i + k]
    if c > lim:
        return lim
    if c < -lim:
        return -lim
    return c


@njit(cache=True)
def actuator_update(x, u, P):
    """Advance the gimbal angles x[8:14] by one substep: lag, rate limit, saturation, stuck."""
    gain = P[P_LAG_GAIN]
    rate = P[P_RATE_LIMIT] * P[P_DT]
    for i in range(N_ENGINES):
        e = P_ENG + i * ENG_STRIDE
        for k in range(2):
            j = X_GIMBAL + 2 * i + k
            target = gimbal_target(u, P, i, k)
            if P[e + E_STUCK] != 0.0:
                x[j] = target
                continue
            cur = x[j]
            new = cur + gain * (target - cur)
            if rate > 0.0:
                dlt = new - cur
                if dlt > rate:
                    new = cur + rate
                elif dlt < -rate:
                    new = cur - rate
            lim = P[e + E_EPS_MAX + k]
            if new > lim:
                new = lim
            elif new < -lim:
                new = -lim
            x[j] = new


@njit(cache=True)
def evaluate(x, u, P, AT, MT, apply_actuator, dx, D, H, slosh):
    """Model evaluation for the Python API: derivative ``dx``, diagnostics ``D``, held ``H``.

    ``apply_actuator`` replaces the gimbal angles by their saturated / stuck targets first (the
    ideal actuator's applied angles); otherwise the state's gimbal angles act. ``slosh``: None
    for a rigid vehicle (then the slosh code is not compiled), True with slosh states.
    """
    xa = x.copy()
    H[H_INCL] = 0.0
    if apply_actuator:
        for i in range(N_ENGINES):
            for k in range(2):
                xa[X_GIMBAL + 2 * i + k] = gimbal_target(u, P, i, k)
    engine_directions(xa, P, H)
    engine_forces(xa, P, H)
    n = x.shape[0]
    if slosh is None:
        if P[P_SLOSH_ON] != 0.0:
            raise ValueError("evaluate: a vehicle with slosh on needs slosh=True")
        W = None
    else:
        W = slosh_buffer(n)
        slosh_load(MT, W, slosh_n_modes(n))
    K = dx.reshape((1, n))
    _trig_base(xa, H)
    rhs_call(xa, u, P, AT, MT, H, np.bool_(True), K, np.int64(0), D, W)  # see _advance_one
