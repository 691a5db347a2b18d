"""Lockstep batches with slosh on: up to ``LANES`` vehicles advance their DOPRI stages together.

The coupled slosh solve is most of a slosh vehicle's step. :func:`run_lanes` therefore groups
the vehicles of a batch (up to 32 per group) and :func:`_advance_lanes` keeps their whole state
in a lane layout (one row per quantity, one column per vehicle) through the step: the stage
sums and the DOPRI update, most of the right-hand side (forces, moments) and the coupled solve
(:func:`.slosh_lanes.slosh_rhs_lanes`) run vectorized across the vehicles; what branches per
vehicle (actuators, engine forces, mass properties, the aero table's interval) runs lane by
lane in between, through the same functions as :mod:`.integrator`.

A vehicle's result does not depend on its lane, its companions, the group size (two or more),
the order of the rows or the thread count; it equals the one-vehicle path to round-off
(tests/test_plant_slosh_lanes.py).
"""

import math

import numpy as np
from numba import carray, njit

from spaceplane_env.aero.kernel import hermite_basis, knot_interval

from . import layout as L
from .equations import (
    _FAST,
    H_COM,
    H_FLUCT,
    H_FT,
    H_INCL,
    H_LOADS,
    H_MDOT,
    H_MT0,
    H_RIGID_MASS,
    H_TRIG,
    N_DIAG,
    N_HELD,
    TRIG_MAX_D,
    _aero_body_force,
    _angle_rates,
    _slosh_rigid_part,
    _taylor_near,
    _trig_base,
    engine_directions,
    engine_forces,
    rhs,
    slosh_load,
    slosh_n_modes,
    update_mass_properties,
)
from .integrator import (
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
    _advance_one,
    _state_status,
    gyro_fill,
    gyro_sample,
    keep_alive,
    substep_actuators,
    write_aux,
    ws_size,
)
from .slosh_lanes import (
    _FAST_LANES,
    LANES,
    LANES_VECTOR_MIN,
    LR_BADA,
    LR_BADC,
    LR_FX,
    LR_FY,
    LR_FZ,
    LR_J00,
    LR_J11,
    LR_J22,
    LR_MR,
    LR_MX,
    LR_MY,
    LR_MZ,
    LR_OX,
    LR_OY,
    LR_OZ,
    LR_RCX,
    LR_WX,
    LR_WY,
    LR_WZ,
    N_LANE_ROWS,
    _ix,
    lane3,
    lane_put3,
    lane_scratch_size,
    lane_shared_sums,
    modes_share_plane,
    slosh_rhs_lanes,
)
from .views import (
    at_ptr,
    row1,
    row2,
    row_ptr,
)


@njit(cache=True, inline="always")
def _lane_views(WS, lane, wsz, n):
    """:func:`ws_views` of lane ``lane``'s slice ``WS[lane * wsz : (lane + 1) * wsz]``."""
    o = lane * wsz
    K = carray(at_ptr(WS, o), (7, n))
    o += 7 * n
    H = carray(at_ptr(WS, o), N_HELD)
    o += N_HELD
    D = carray(at_ptr(WS, o), N_DIAG)
    o += N_DIAG
    W = carray(at_ptr(WS, o), (lane + 1) * wsz - o)
    return K, H, D, W


@njit(cache=True, fastmath=_FAST, inline="always")
def _lane_load(x, u, P, AT, MT, H, upd, K, kr, D, diag, W, nm, lane, LA):
    """:func:`rhs` of vehicle ``x`` with the slosh deferred (``K[kr]`` but the angular
    acceleration, ``D`` when ``diag``), and the lane kernel's inputs of lane ``lane`` into
    ``LA`` (the slosh states are already in the lane layout)."""
    rhs(x, u, P, AT, MT, H, upd, K, kr, D, W, diag, True)
    lane_put3(LA, LR_WX, lane, (x[L.X_P], x[L.X_Q], x[L.X_R]))
    lane_put3(LA, LR_MX, lane, (H[H_LOADS], H[H_LOADS + 1], H[H_LOADS + 2]))
    lane_put3(LA, LR_FX, lane, (H[H_LOADS + 3], H[H_LOADS + 4], H[H_LOADS + 5]))
    # rigid part (slosh masses removed), written into W by the last mass update
    _lane_rigid_part(H, W, nm, lane, LA)


@njit(cache=True, fastmath=_FAST, inline="always")
def _lane_store(K, kr, lane, LA):
    """The lane kernel's angular acceleration of lane ``lane`` into ``K[kr]``."""
    if LA[_ix(LR_BADC, lane)] != 0.0:
        raise ValueError("slosh mass matrix is singular (check rigid_mass and mode_mass)")
    if LA[_ix(LR_BADA, lane)] != 0.0:
        raise ValueError("slosh mass matrix is singular (check masses and inertia)")
    K[kr, L.X_P] = LA[_ix(LR_OX, lane)]
    K[kr, L.X_Q] = LA[_ix(LR_OY, lane)]
    K[kr, L.X_R] = LA[_ix(LR_OZ, lane)]


# Lane arrays (flat, LANES columns; see slosh_lanes.slosh_rhs_lanes): the modes LM, the stage's
# slosh state LS (q then qdot, 4 n rows) which the kernel reads, the substep's starting slosh state
# XS, the six stages' slosh derivatives KS (6 x 4 n rows: dq/dt = qdot, then q_ddot, which the
# kernel writes in place), the kernel's other inputs and outputs LA and the lanes' substep
# lengths HL. The slosh states live in this layout for the whole step,
# so their stage sums and DOPRI update run vectorized across the vehicles.
_LS_LM, _LS_LS, _LS_XS, _LS_KS, _LS_LA, _LS_HL, _LS_T, _LS_LB = 0, 1, 2, 3, 4, 5, 6, 7
# The element-wise lane loops below run without "reassoc" (slosh_lanes._FAST_LANES): with it, the
# compiler hoists products such as h * a_21 out of whichever loop is inner, so a vehicle's bits
# would depend on the loop order, i.e. on how many lanes its group has; and without "contract"
# (fused multiply-adds differ between a loop's vector body and its scalar remainder). numba's
# cache of this module does not see a change of those flags in slosh.py: clear it.


@njit(cache=True, fastmath=_FAST_LANES, inline="always")
def _lanes_stage_state(st, r, l0, l1, LS, XS, KS, HL):
    """LS = XS + h sum_j a_stj KS_j for stage st >= 1 in lanes l0 <= l < l1 (the DOPRI
    tableau) over the ``r`` state rows, one vector operation per row. The gimbal rows are held
    over the substep (zero derivative, LS = XS already): skipped."""
    for i in range(r):
        if L.X_GIMBAL <= i < L.X_TIME:
            continue
        if st == 1:
            for l in range(l0, l1):
                LS[_ix(i, l)] = XS[_ix(i, l)] + HL[l] * (A21 * KS[_ix(i, l)])
        elif st == 2:
            for l in range(l0, l1):
                acc = A31 * KS[_ix(i, l)] + A32 * KS[_ix(r + i, l)]
                LS[_ix(i, l)] = XS[_ix(i, l)] + HL[l] * acc
        elif st == 3:
            for l in range(l0, l1):
                acc = A41 * KS[_ix(i, l)] + A42 * KS[_ix(r + i, l)]
                acc += A43 * KS[_ix(2 * r + i, l)]
                LS[_ix(i, l)] = XS[_ix(i, l)] + HL[l] * acc
        elif st == 4:
            for l in range(l0, l1):
                acc = A51 * KS[_ix(i, l)] + A52 * KS[_ix(r + i, l)]
                acc += A53 * KS[_ix(2 * r + i, l)] + A54 * KS[_ix(3 * r + i, l)]
                LS[_ix(i, l)] = XS[_ix(i, l)] + HL[l] * acc
        else:
            for l in range(l0, l1):
                acc = A61 * KS[_ix(i, l)] + A62 * KS[_ix(r + i, l)]
                acc += A63 * KS[_ix(2 * r + i, l)] + A64 * KS[_ix(3 * r + i, l)]
                acc += A65 * KS[_ix(4 * r + i, l)]
                LS[_ix(i, l)] = XS[_ix(i, l)] + HL[l] * acc


@njit(cache=True, fastmath=_FAST_LANES, inline="always")
def _lanes_dopri_update(r, l0, l1, LS, XS, KS, HL):
    """LS = the 5th-order DOPRI solution of the ``r`` state rows at the substep's end (lanes
    l0 <= l < l1; the held gimbal rows skipped, as in _lanes_stage_state)."""
    for i in range(r):
        if L.X_GIMBAL <= i < L.X_TIME:
            continue
        for l in range(l0, l1):
            acc = B1 * KS[_ix(i, l)] + B3 * KS[_ix(2 * r + i, l)] + B4 * KS[_ix(3 * r + i, l)]
            acc += B5 * KS[_ix(4 * r + i, l)] + B6 * KS[_ix(5 * r + i, l)]
            LS[_ix(i, l)] = XS[_ix(i, l)] + HL[l] * acc


@njit(cache=True, fastmath=_FAST_LANES, inline="always")
def _lanes_copy(dst, d0, src, s0, rows, l0, l1):
    """Rows [s0, s0 + rows) of the lane array ``src`` into rows [d0, d0 + rows) of ``dst``."""
    for i in range(rows):
        for l in range(l0, l1):
            dst[_ix(d0 + i, l)] = src[_ix(s0 + i, l)]


# Rows of the lanes' rigid-body block LB (flat, LANES columns like the slosh lane arrays): what
# rhs reads from P, u and H, copied once per step or substep, and the values the vectorized
# stage passes hand each other. The aero table's interval around each lane's alpha is cached
# here too (alpha moves little within a step): the values and slopes at both knots of every
# coefficient, so the Hermite runs vectorized; the scalar pass re-reads the table only when
# alpha leaves the interval.
(
    LB_MFULL, LB_QS, LB_QSB, LB_QSC, LB_MRPX, LB_MRPY, LB_MRPZ, LB_RCS, LB_MDX, LB_MDY, LB_MDZ,
    LB_OF, LB_A0, LB_SA0, LB_CA0, LB_B0, LB_SB0, LB_CB0,
    LB_FTX, LB_FTY, LB_FTZ, LB_M0X, LB_M0Y, LB_M0Z, LB_MDOT, LB_COMX, LB_COMY, LB_COMZ,
    LB_FARA, LB_SA, LB_CA, LB_FARB, LB_SB, LB_CB,
    LB_FAX, LB_FAY, LB_FAZ, LB_MAX, LB_MAY, LB_MAZ, LB_MASS, LB_BMAX,
    LB_TLO, LB_THI, LB_AMIN, LB_AMAX,
) = range(46)  # fmt: skip
LB_TAB = 46  # 4 per coefficient: value and slope at the interval's lower, then upper knot
N_LB = LB_TAB + 4 * L.N_AERO_COEF


@njit(cache=True, fastmath=_FAST_LANES, inline="always")
def _lb_hermite(LB, j, l, h00, h10, h01, h11):
    """Coefficient j of the aero table on lane l's cached interval (aero.kernel._h)."""
    t = LB_TAB + 4 * j
    return (
        h00 * LB[_ix(t, l)]
        + h10 * LB[_ix(t + 1, l)]
        + h01 * LB[_ix(t + 2, l)]
        + h11 * LB[_ix(t + 3, l)]
    )


@njit(cache=True, fastmath=_FAST_LANES, error_model="numpy", inline="always")
def _lanes_forces_body(l0, l1, LS, LB, LA):
    """First part of :func:`rhs` for lanes l0 <= l < l1 at the stage state LS: sine and cosine
    of alpha and beta, the aero coefficients (kernel_coefficients on the cached interval), the
    aero force and moment about the reference point, the mass, the total force (into LA for
    the slosh kernel) and the largest |beta| of the substep's stages."""
    for l in range(l0, l1):
        alpha = LS[_ix(L.X_ALPHA, l)]
        beta = LS[_ix(L.X_BETA, l)]
        sa, ca = _taylor_near(alpha, LB[_ix(LB_A0, l)], LB[_ix(LB_SA0, l)], LB[_ix(LB_CA0, l)])
        sb, cb = _taylor_near(beta, LB[_ix(LB_B0, l)], LB[_ix(LB_SB0, l)], LB[_ix(LB_CB0, l)])
        s_far = LB[_ix(LB_SA, l)]
        c_far = LB[_ix(LB_CA, l)]
        if LB[_ix(LB_FARA, l)] != 0.0:
            sa = s_far
            ca = c_far
        s_far = LB[_ix(LB_SB, l)]
        c_far = LB[_ix(LB_CB, l)]
        if LB[_ix(LB_FARB, l)] != 0.0:
            sb = s_far
            cb = c_far
        LB[_ix(LB_SA, l)] = sa
        LB[_ix(LB_CA, l)] = ca
        LB[_ix(LB_SB, l)] = sb
        LB[_ix(LB_CB, l)] = cb
        a = alpha
        a_min = LB[_ix(LB_AMIN, l)]
        a_max = LB[_ix(LB_AMAX, l)]
        if a < a_min:
            a = a_min
        elif a > a_max:
            a = a_max
        h00, h10, h01, h11 = hermite_basis(a, LB[_ix(LB_TLO, l)], LB[_ix(LB_THI, l)])
        c_d = _lb_hermite(LB, 0, l, h00, h10, h01, h11)
        c_l = _lb_hermite(LB, 1, l, h00, h10, h01, h11)
        c_pitch = _lb_hermite(LB, 2, l, h00, h10, h01, h11)
        c_s = _lb_hermite(LB, 6, l, h00, h10, h01, h11)
        c_s += _lb_hermite(LB, 3, l, h00, h10, h01, h11) * beta
        c_roll = _lb_hermite(LB, 7, l, h00, h10, h01, h11)
        c_roll += _lb_hermite(LB, 4, l, h00, h10, h01, h11) * beta
        c_yaw = _lb_hermite(LB, 8, l, h00, h10, h01, h11)
        c_yaw += _lb_hermite(LB, 5, l, h00, h10, h01, h11) * beta
        qs = LB[_ix(LB_QS, l)]
        f1 = -qs * c_d
        f2 = -qs * c_s
        f3 = -qs * c_l
        fax, fay, faz = _aero_body_force(f1, f2, f3, sa, ca, sb, cb)
        LB[_ix(LB_FAX, l)] = fax
        LB[_ix(LB_FAY, l)] = fay
        LB[_ix(LB_FAZ, l)] = faz
        LB[_ix(LB_MAX, l)] = LB[_ix(LB_QSB, l)] * c_roll
        LB[_ix(LB_MAY, l)] = LB[_ix(LB_QSC, l)] * c_pitch
        LB[_ix(LB_MAZ, l)] = LB[_ix(LB_QSB, l)] * c_yaw
        LB[_ix(LB_MASS, l)] = (
            LB[_ix(LB_MFULL, l)] - LS[_ix(L.X_USED_OX, l)] - LS[_ix(L.X_USED_FUEL, l)]
        )
        LA[_ix(LR_FX, l)] = fax + LB[_ix(LB_FTX, l)]
        LA[_ix(LR_FY, l)] = fay + LB[_ix(LB_FTY, l)]
        LA[_ix(LR_FZ, l)] = faz + LB[_ix(LB_FTZ, l)]
        b_abs = abs(beta)
        b_max = LB[_ix(LB_BMAX, l)]
        LB[_ix(LB_BMAX, l)] = b_abs if b_abs > b_max else b_max


@njit(cache=True, fastmath=_FAST_LANES, error_model="numpy", inline="always")
def _lanes_moments_body(l0, l1, o, LS, LB, LA, KS):
    """Second part of :func:`rhs` for lanes l0 <= l < l1 (after any mass update): thrust and
    aero moments about the COM and the roll thrusters (into LA for the slosh kernel), the
    kinematics and the propellant flow into stage rows ``o`` of KS."""
    for l in range(l0, l1):
        cx, cy, cz = lane3(LB, LB_COMX, l)
        ftx, fty, ftz = lane3(LB, LB_FTX, l)
        mtx = LB[_ix(LB_M0X, l)] - (cy * ftz - cz * fty)
        mty = LB[_ix(LB_M0Y, l)] - (cz * ftx - cx * ftz)
        mtz = LB[_ix(LB_M0Z, l)] - (cx * fty - cy * ftx)
        fax, fay, faz = lane3(LB, LB_FAX, l)
        rax = LB[_ix(LB_MRPX, l)] - cx
        ray = LB[_ix(LB_MRPY, l)] - cy
        raz = LB[_ix(LB_MRPZ, l)] - cz
        max_ = LB[_ix(LB_MAX, l)] + (ray * faz - raz * fay)
        may = LB[_ix(LB_MAY, l)] + (raz * fax - rax * faz)
        maz = LB[_ix(LB_MAZ, l)] + (rax * fay - ray * fax)
        LA[_ix(LR_MX, l)] = max_ + mtx + LB[_ix(LB_RCS, l)] + LB[_ix(LB_MDX, l)]
        LA[_ix(LR_MY, l)] = may + mty + LB[_ix(LB_MDY, l)]
        LA[_ix(LR_MZ, l)] = maz + mtz + LB[_ix(LB_MDZ, l)]
        p = LS[_ix(L.X_P, l)]
        q = LS[_ix(L.X_Q, l)]
        r = LS[_ix(L.X_R, l)]
        LA[_ix(LR_WX, l)] = p
        LA[_ix(LR_WY, l)] = q
        LA[_ix(LR_WZ, l)] = r
        sa = LB[_ix(LB_SA, l)]
        ca = LB[_ix(LB_CA, l)]
        sb = LB[_ix(LB_SB, l)]
        cb = LB[_ix(LB_CB, l)]
        a_dot, b_dot, s_dot = _angle_rates(sa, ca, sb, cb, p, q, r)
        KS[_ix(o + L.X_ALPHA, l)] = a_dot
        KS[_ix(o + L.X_BETA, l)] = b_dot
        KS[_ix(o + L.X_SIGMA, l)] = s_dot
        of = LB[_ix(LB_OF, l)]
        mdot = LB[_ix(LB_MDOT, l)]
        KS[_ix(o + L.X_USED_OX, l)] = mdot * of / (1.0 + of)
        KS[_ix(o + L.X_USED_FUEL, l)] = mdot / (1.0 + of)


@njit(cache=True, fastmath=_FAST_LANES, error_model="numpy", inline="always")
def _lanes_slosh_out_body(l0, l1, o, nm, LS, LA, KS):
    """The slosh kernel's angular acceleration and dq/dt = qdot into stage rows ``o`` of KS."""
    for l in range(l0, l1):
        KS[_ix(o + L.X_P, l)] = LA[_ix(LR_OX, l)]
        KS[_ix(o + L.X_Q, l)] = LA[_ix(LR_OY, l)]
        KS[_ix(o + L.X_R, l)] = LA[_ix(LR_OZ, l)]
    for i in range(2 * nm):
        for l in range(l0, l1):
            KS[_ix(o + L.N_RIGID + i, l)] = LS[_ix(L.N_RIGID + 2 * nm + i, l)]


# The element-wise lane passes, run through one driver compiled apart with _FAST_LANES (inlined
# into a caller they would take its flags); groups smaller than LANES_VECTOR_MIN run lane by
# lane, where the one-lane loops disappear (see slosh_lanes.slosh_rhs_lanes).
PASS_STAGE, PASS_FORCES, PASS_MOMENTS, PASS_SLOSH_OUT, PASS_UPDATE = range(5)


@njit(cache=True, fastmath=_FAST_LANES, error_model="numpy", inline="always")
def _lanes_pass_range(kind, l0, l1, st, o, r, nm, LS, XS, KS, HL, LB, LA):
    if kind == PASS_STAGE:
        _lanes_stage_state(st, r, l0, l1, LS, XS, KS, HL)
    elif kind == PASS_FORCES:
        _lanes_forces_body(l0, l1, LS, LB, LA)
    elif kind == PASS_MOMENTS:
        _lanes_moments_body(l0, l1, o, LS, LB, LA, KS)
    elif kind == PASS_SLOSH_OUT:
        _lanes_slosh_out_body(l0, l1, o, nm, LS, LA, KS)
    else:
        _lanes_dopri_update(r, l0, l1, LS, XS, KS, HL)


@njit(cache=True, fastmath=_FAST_LANES, error_model="numpy")
def _lanes_pass(kind, nl, st, o, r, nm, LS, XS, KS, HL, LB, LA):
    """Pass ``kind`` (``PASS_*``) over lanes 0 <= l < nl: ``st`` the DOPRI stage, ``o`` its
    first row in KS, ``r`` the state rows, ``nm`` the slosh modes."""
    if nl >= LANES_VECTOR_MIN:
        _lanes_pass_range(kind, 0, nl, st, o, r, nm, LS, XS, KS, HL, LB, LA)
    else:
        for l in range(nl):
            _lanes_pass_range(kind, l, l + 1, st, o, r, nm, LS, XS, KS, HL, LB, LA)


@njit(cache=True)
def _lb_thrust(H, LB, l):
    """The held thrust force, its moment about the body origin and the mass flow of lane l."""
    LB[_ix(LB_FTX, l)] = H[H_FT]
    LB[_ix(LB_FTY, l)] = H[H_FT + 1]
    LB[_ix(LB_FTZ, l)] = H[H_FT + 2]
    LB[_ix(LB_M0X, l)] = H[H_MT0]
    LB[_ix(LB_M0Y, l)] = H[H_MT0 + 1]
    LB[_ix(LB_M0Z, l)] = H[H_MT0 + 2]
    LB[_ix(LB_MDOT, l)] = H[H_MDOT]


@njit(cache=True)
def _lb_interval(T, na, a, LB, l):
    """The aero table's interval holding alpha ``a`` (already clamped; kernel_coefficients'
    bisection) into lane l's cache."""
    lo, hi = knot_interval(T, na, a)
    LB[_ix(LB_TLO, l)] = T[lo, 0]
    LB[_ix(LB_THI, l)] = T[hi, 0]
    for j in range(L.N_AERO_COEF):
        col = 1 + 2 * j
        t = LB_TAB + 4 * j
        LB[_ix(t, l)] = T[lo, col]
        LB[_ix(t + 1, l)] = T[lo, col + 1]
        LB[_ix(t + 2, l)] = T[hi, col]
        LB[_ix(t + 3, l)] = T[hi, col + 1]


@njit(cache=True)
def _lb_init(p, u, H, T, LB, l):
    """Lane l's per-step constants from its parameter row ``p``, command ``u``, held ``H``
    (trig base) and aero table ``T``; LB is zero."""
    qs = p[L.P_QBAR] * p[L.P_SREF]
    LB[_ix(LB_MFULL, l)] = p[L.P_MASS_FULL]
    for k in range(3):
        LB[_ix(LB_MRPX + k, l)] = p[L.P_MRP + k]
        LB[_ix(LB_MDX + k, l)] = p[L.P_MDIST + k]
    m_rcs = u[L.U_RCS_X]
    lim = p[L.P_RCS_MAX]
    if m_rcs > lim:
        m_rcs = lim
    elif m_rcs < -lim:
        m_rcs = -lim
    LB[_ix(LB_RCS, l)] = m_rcs
    LB[_ix(LB_OF, l)] = p[L.P_OF]
    for k in range(6):
        LB[_ix(LB_A0 + k, l)] = H[H_TRIG + k]
    LB[_ix(LB_BMAX, l)] = 0.0
    if p[L.P_AERO_ON] != 0.0:
        LB[_ix(LB_QS, l)] = qs
        LB[_ix(LB_QSB, l)] = qs * p[L.P_BREF]
        LB[_ix(LB_QSC, l)] = qs * p[L.P_CREF]
        na = int(p[L.P_N_ALPHA])
        LB[_ix(LB_AMIN, l)] = T[0, 0]
        LB[_ix(LB_AMAX, l)] = T[na - 1, 0]
        # no interval yet: the first stage's check fails and bisects
        LB[_ix(LB_TLO, l)] = np.nan
        LB[_ix(LB_THI, l)] = np.nan
    else:
        # aero off: zero coefficients on a finite dummy interval (the table may be empty)
        LB[_ix(LB_QS, l)] = 0.0
        LB[_ix(LB_QSB, l)] = 0.0
        LB[_ix(LB_QSC, l)] = 0.0
        LB[_ix(LB_AMIN, l)] = -1.0
        LB[_ix(LB_AMAX, l)] = 1.0
        LB[_ix(LB_TLO, l)] = -1.0
        LB[_ix(LB_THI, l)] = 1.0
        for i in range(4 * L.N_AERO_COEF):
            LB[_ix(LB_TAB + i, l)] = 0.0


@njit(cache=True, inline="always")
def _lb_far_trig(LB, l, angle, r_base, r_far, r_sin, r_cos):
    """Lane l's libm sine and cosine of ``angle`` into rows r_sin, r_cos of LB where the angle
    is too far from the step's base (row r_base) for the series; row r_far flags it."""
    if abs(angle - LB[_ix(r_base, l)]) < TRIG_MAX_D:
        LB[_ix(r_far, l)] = 0.0
    else:
        LB[_ix(r_far, l)] = 1.0
        LB[_ix(r_sin, l)] = math.sin(angle)
        LB[_ix(r_cos, l)] = math.cos(angle)


@njit(cache=True)
def _lanes_pre(P, AT, rows, nl, act, LS, LB, WS, wsz, n):
    """The scalar part of a stage's rhs, lane by lane: libm's sine and cosine where the stage
    angle is too far from the step's base for the series, the aero table interval where alpha
    left the cached one, and a fluctuating thrust at the stage time."""
    for l in range(nl):
        if act[l] == 0:
            continue
        b = rows[l]
        alpha = LS[_ix(L.X_ALPHA, l)]
        beta = LS[_ix(L.X_BETA, l)]
        _lb_far_trig(LB, l, alpha, LB_A0, LB_FARA, LB_SA, LB_CA)
        _lb_far_trig(LB, l, beta, LB_B0, LB_FARB, LB_SB, LB_CB)
        if P[b, L.P_AERO_ON] != 0.0:
            a = alpha
            if a < LB[_ix(LB_AMIN, l)]:
                a = LB[_ix(LB_AMIN, l)]
            elif a > LB[_ix(LB_AMAX, l)]:
                a = LB[_ix(LB_AMAX, l)]
            if not (LB[_ix(LB_TLO, l)] <= a < LB[_ix(LB_THI, l)]):
                _lb_interval(row2(AT, b), int(P[b, L.P_N_ALPHA]), a, LB, l)
        K, H, D, W = _lane_views(WS, l, wsz, n)
        if H[H_FLUCT] != 0.0:
            xt = K[6]
            xt[L.X_TIME] = LS[_ix(L.X_TIME, l)]
            xt[L.X_USED_OX] = LS[_ix(L.X_USED_OX, l)]
            xt[L.X_USED_FUEL] = LS[_ix(L.X_USED_FUEL, l)]
            engine_forces(xt, row1(P, b), H)
            _lb_thrust(H, LB, l)


@njit(cache=True)
def _lanes_mass(P, MT, rows, mrow, nl, act, upd, LS, LB, LA, WS, wsz, n, nm):
    """Mass properties of the lanes with ``upd`` from the stage's specific force (rhs's mass
    update), their COM into LB and the rigid part into LA."""
    for l in range(nl):
        if act[l] == 0 or upd[l] == 0:
            continue
        K, H, D, W = _lane_views(WS, l, wsz, n)
        xt = K[6]
        xt[L.X_ALPHA] = LS[_ix(L.X_ALPHA, l)]
        xt[L.X_USED_OX] = LS[_ix(L.X_USED_OX, l)]
        xt[L.X_USED_FUEL] = LS[_ix(L.X_USED_FUEL, l)]
        mass = LB[_ix(LB_MASS, l)]
        fx = LA[_ix(LR_FX, l)] / mass
        fy = LA[_ix(LR_FY, l)] / mass
        fz = LA[_ix(LR_FZ, l)] / mass
        update_mass_properties(xt, row1(P, rows[l]), row1(MT, mrow[l]), fx, fy, fz, H)
        _slosh_rigid_part(mass, H, W, nm)
        LB[_ix(LB_COMX, l)] = H[H_COM]
        LB[_ix(LB_COMY, l)] = H[H_COM + 1]
        LB[_ix(LB_COMZ, l)] = H[H_COM + 2]
        _lane_rigid_part(H, W, nm, l, LA)


@njit(cache=True, inline="always")
def _lane_rigid_part(H, W, nm, lane, LA):
    """The rigid part (slosh masses removed) of the last mass update, from H and W, into
    lane ``lane`` of LA."""
    o = 14 * nm
    LA[_ix(LR_MR, lane)] = H[H_RIGID_MASS]
    lane_put3(LA, LR_RCX, lane, (W[o], W[o + 1], W[o + 2]))
    # the inertia's upper triangle (xx xy xz, then yy yz, zz) of W's row-major 3x3
    lane_put3(LA, LR_J00, lane, (W[o + 3], W[o + 4], W[o + 5]))
    lane_put3(LA, LR_J11, lane, (W[o + 7], W[o + 8], W[o + 11]))


@njit(cache=True)
def _lanes_check(LA, act, nl):
    """The singular-mass-matrix flags of the slosh kernel, raised for active lanes."""
    for l in range(nl):
        if act[l] == 0:
            continue
        if LA[_ix(LR_BADC, l)] != 0.0:
            raise ValueError("slosh mass matrix is singular (check rigid_mass and mode_mass)")
        if LA[_ix(LR_BADA, l)] != 0.0:
            raise ValueError("slosh mass matrix is singular (check masses and inertia)")


@njit(cache=True)
def _lane_status(LS, n, l, limit):
    """:func:`_state_status` of lane l's end-of-substep state in LS (rigid entries and the beta
    limit first, then the slosh entries); no fast-math (see _state_status)."""
    for i in range(L.N_RIGID):
        if not math.isfinite(LS[_ix(i, l)]):
            return L.STATUS_NONFINITE
    if abs(LS[_ix(L.X_BETA, l)]) > limit:
        return L.STATUS_BETA_SINGULAR
    for i in range(L.N_RIGID, n):
        if not math.isfinite(LS[_ix(i, l)]):
            return L.STATUS_NONFINITE
    return L.STATUS_OK


@njit(cache=True, fastmath=_FAST, inline="always")
def _lanes_rhs_final(X, U, P, AT, MT, XO, rows, mrow, nl, act, upd, WS, wsz, ls, shared):
    """The end-of-step RHS evaluation of lanes 0 <= l < nl at ``XO[rows[l]]`` (whose slosh
    states LS holds): :func:`rhs` lane by lane with the diagnostics into D, the coupled kernel
    for all lanes; only ``K[0]``'s angular acceleration, D and H are read after it. ``ls``:
    the lane arrays (``_LS_*``)."""
    LM, LS, LA = ls[_LS_LM], ls[_LS_LS], ls[_LS_LA]
    n = X.shape[1]
    nm = slosh_n_modes(n)
    r = 4 * nm
    for l in range(nl):
        if act[l] == 0:
            continue
        K, H, D, W = _lane_views(WS, l, wsz, n)
        b = rows[l]
        x = row1(XO, b)
        _lane_load(
            x, row1(U, b), row1(P, b), row2(AT, b), row1(MT, mrow[l]), H, upd[l] != 0,
            K, 0, D, True, W, nm, l, LA,
        )  # fmt: skip
    S = carray(at_ptr(LS, L.N_RIGID * LANES), r * LANES)
    Q = carray(at_ptr(ls[_LS_KS], (L.N_RIGID + 2 * nm) * LANES), 2 * nm * LANES)
    slosh_rhs_lanes(nm, nl, LM, S, Q, LA, ls[_LS_T], shared)
    for l in range(nl):
        if act[l] == 0:
            continue
        K, H, D, W = _lane_views(WS, l, wsz, n)
        _lane_store(K, 0, l, LA)


@njit(cache=True, fastmath=_FAST)
def _advance_lanes(X, U, P, AT, MT, XO, AUX, rows, mrow, nl, WS, wsz, ls, ints, shared):
    """:func:`advance` of the vehicles ``rows[:nl]`` (mass-table rows ``mrow``) in lockstep:
    the whole state (rigid and slosh) lives in the lane layout through the step, so the DOPRI
    stage sums and update, most of the right-hand side (:func:`_lanes_forces`,
    :func:`_lanes_moments`) and the coupled slosh kernel run vectorized across the vehicles;
    what branches per vehicle (actuators, engine forces, mass properties, the aero table's
    interval, libm's trigonometry far from the step's base) runs lane by lane in between.
    ``ints`` (4, LANES) int64 scratch (status, substeps, active, mass update); ``shared``: every
    lane's slosh modes share one plane (the coupled kernel's shared-plane variant)."""
    LM, LS, XS, KS, LA, HL, LB = (
        ls[_LS_LM], ls[_LS_LS], ls[_LS_XS], ls[_LS_KS], ls[_LS_LA], ls[_LS_HL], ls[_LS_LB],
    )  # fmt: skip
    n = X.shape[1]
    nm = slosh_n_modes(n)
    status = ints[0]
    nsub = ints[1]
    act = ints[2]
    upd = ints[3]
    ns_max = 0
    S = carray(at_ptr(LS, L.N_RIGID * LANES), 4 * nm * LANES)
    # The pass kinds and zero offsets as run-time int64: numba types a constant argument as a
    # literal and compiles the callee once per value (five compiles of _lanes_pass, each with
    # every pass inlined twice, were half of this step's cold compile).
    zero = np.int64(0)
    k_stage, k_forces, k_moments = (
        np.int64(PASS_STAGE),
        np.int64(PASS_FORCES),
        np.int64(PASS_MOMENTS),
    )
    k_slosh_out, k_update = np.int64(PASS_SLOSH_OUT), np.int64(PASS_UPDATE)
    # Copies into the lane layout run row by row across the lanes (contiguous stores): lane
    # by lane, the compiler vectorizes them with scatters, which cost more than the stage
    # arithmetic. The gimbal angles are held over a substep and time runs at 1: their
    # derivatives are the same in every stage.
    LA[:] = 0.0
    LB[:] = 0.0
    for st in range(6):
        for i in range(L.X_GIMBAL, L.X_TIME + 1):
            v = 1.0 if i == L.X_TIME else 0.0
            for l in range(LANES):
                KS[_ix(st * n + i, l)] = v
    for i in range(n):
        for l in range(nl):
            v = X[rows[l], i]
            XS[_ix(i, l)] = v
            LS[_ix(i, l)] = v
    wo = 7 * n + N_HELD + N_DIAG  # W's offset in a lane's workspace (_lane_views)
    for l in range(nl):
        K, H, D, W = _lane_views(WS, l, wsz, n)
        b = rows[l]
        x = row1(X, b)
        xo = row1(XO, b)
        p = row1(P, b)
        for i in range(n):
            xo[i] = x[i]
        slosh_load(row1(MT, mrow[l]), W, nm)
        # a lane that never runs a stage still enters the lane kernel: finite inputs
        LA[_ix(LR_MR, l)] = 1.0
        LA[_ix(LR_J00, l)] = 1.0
        LA[_ix(LR_J11, l)] = 1.0
        LA[_ix(LR_J22, l)] = 1.0
        HL[l] = p[L.P_DT]
        status[l] = _state_status(xo, p)
        H[H_INCL] = 0.0
        _trig_base(xo, H)
        _lb_init(p, row1(U, b), H, row2(AT, b), LB, l)
        nsub[l] = int(p[L.P_NSUB])
        if status[l] == L.STATUS_OK and nsub[l] > ns_max:
            ns_max = nsub[l]
        if status[l] != L.STATUS_OK:
            gyro_fill(row1(AUX, b), 0, xo)
    for i in range(14 * nm):
        for l in range(nl):
            LM[_ix(i, l)] = WS[l * wsz + wo + i]
    if shared:
        lane_shared_sums(nm, nl, LM, LA)
    for s in range(ns_max):
        for l in range(nl):
            act[l] = 1 if (status[l] == L.STATUS_OK and s < nsub[l]) else 0
            if act[l] == 0:
                continue
            K, H, D, W = _lane_views(WS, l, wsz, n)
            b = rows[l]
            xo = row1(XO, b)
            p = row1(P, b)
            xt = K[6]
            substep_actuators(xo, row1(U, b), p, H, xt, s == 0)
            _lb_thrust(H, LB, l)
            LB[_ix(LB_BMAX, l)] = 0.0
        for i in range(L.X_GIMBAL, L.X_TIME):
            for l in range(nl):
                if act[l] != 0:
                    v = XO[rows[l], i]
                    XS[_ix(i, l)] = v
                    LS[_ix(i, l)] = v
        for st in range(6):
            for l in range(nl):
                if act[l] == 0:
                    continue
                mode = P[rows[l], L.P_MASS_UPDATE]
                upd[l] = 1 if (mode == 0.0 or (st == 0 and (mode <= 1.0 or s == 0))) else 0
            if st > 0:
                _lanes_pass(k_stage, nl, st, zero, n, nm, LS, XS, KS, HL, LB, LA)
            _lanes_pre(P, AT, rows, nl, act, LS, LB, WS, wsz, n)
            _lanes_pass(k_forces, nl, st, zero, n, nm, LS, XS, KS, HL, LB, LA)
            _lanes_mass(P, MT, rows, mrow, nl, act, upd, LS, LB, LA, WS, wsz, n, nm)
            o = st * n
            _lanes_pass(k_moments, nl, st, o, n, nm, LS, XS, KS, HL, LB, LA)
            Q = carray(at_ptr(KS, (o + L.N_RIGID + 2 * nm) * LANES), 2 * nm * LANES)
            slosh_rhs_lanes(nm, nl, LM, S, Q, LA, ls[_LS_T], shared)
            _lanes_check(LA, act, nl)
            _lanes_pass(k_slosh_out, nl, st, o, n, nm, LS, XS, KS, HL, LB, LA)
        _lanes_pass(k_update, nl, zero, zero, n, nm, LS, XS, KS, HL, LB, LA)
        for l in range(nl):
            if act[l] == 0:
                continue
            b = rows[l]
            lim = P[b, L.P_BETA_LIMIT]
            sn = _lane_status(LS, n, l, lim)
            if sn == L.STATUS_OK and LB[_ix(LB_BMAX, l)] > lim:
                # an intermediate stage crossed the singular region: the step is meaningless
                sn = L.STATUS_BETA_SINGULAR
            xo = row1(XO, b)
            if sn != L.STATUS_OK:
                status[l] = sn
                gyro_fill(row1(AUX, b), s, xo)  # the last valid rates from here on
                continue
            for i in range(L.N_RIGID):
                xo[i] = LS[_ix(i, l)]
            gyro_sample(row1(AUX, b), s, xo)
        # lanes that did not run or failed keep their state: back into LS (rare), then LS is
        # the next substep's start for every lane
        for l in range(nl):
            if act[l] == 0 or status[l] != L.STATUS_OK:
                for i in range(n):
                    LS[_ix(i, l)] = XS[_ix(i, l)]
        _lanes_copy(XS, 0, LS, 0, n, 0, LANES)
    # end-of-step diagnostics, as in advance
    for l in range(nl):
        K, H, D, W = _lane_views(WS, l, wsz, n)
        xo = row1(XO, rows[l])
        p = row1(P, rows[l])
        for i in range(4 * nm):
            xo[L.X_SLOSH + i] = XS[_ix(L.N_RIGID + i, l)]
        if status[l] != L.STATUS_OK or nsub[l] == 0:
            engine_directions(xo, p, H)
        engine_forces(xo, p, H)
        act[l] = 1
        upd[l] = 1 if (p[L.P_MASS_UPDATE] <= 1.0 or status[l] != L.STATUS_OK) else 0
    _lanes_rhs_final(X, U, P, AT, MT, XO, rows, mrow, nl, act, upd, WS, wsz, ls, shared)
    for l in range(nl):
        K, H, D, W = _lane_views(WS, l, wsz, n)
        aux = row1(AUX, rows[l])
        if status[l] == L.STATUS_OK:
            gyro_fill(aux, min(nsub[l], L.N_GYRO_SAMPLES), row1(XO, rows[l]))
        write_aux(aux, status[l], K, H, D)


@njit(cache=True)
def _mt_shares_plane(MT, m, nm):
    """Whether the slosh modes of mass-table row ``m`` all share one plane
    (:func:`~spaceplane_env.dynamics.slosh.modes_share_plane` on its direction block)."""
    o = 2 + int(MT[m, 0]) + int(MT[m, 1]) + 1 + 4 * nm
    return modes_share_plane(nm, MT[m, o : o + 6 * nm])


@njit(cache=True, inline="always")
def _carve(buf, sizes, k):
    """View k of ``buf`` cut into consecutive pieces of ``sizes`` (a tuple of lengths)."""
    o = 0
    for i in range(k):
        o += sizes[i]
    return carray(at_ptr(buf, o), sizes[k])


@njit(cache=True)
def run_lanes(X, U, P, AT, MT, MT_index, XO, AUX, b0, b1):
    """Vehicles b0 <= b < b1 with slosh states: those with slosh on in lockstep groups of up
    to LANES (:func:`_advance_lanes`), any with slosh off one by one (:func:`_advance_one`)."""
    n = X.shape[1]
    nm = slosh_n_modes(n)
    wsz = ws_size(n)
    nl_max = max(min(LANES, b1 - b0), 1)
    # one allocation for the lane arrays and the lanes' workspaces (a small batch steps in a
    # few microseconds; a dozen allocations per call showed in its time)
    r = n * LANES
    # the lane arrays in _LS_* order, then the lanes' workspaces
    sizes = (
        14 * nm * LANES, r, r, 6 * r, N_LANE_ROWS * LANES, LANES, lane_scratch_size(nm),
        N_LB * LANES, nl_max * wsz,
    )  # fmt: skip
    n_buf = 0
    for k in sizes:
        n_buf += k
    # zeroed: rows a lane never writes (frozen lanes) must not hold denormal or NaN garbage
    # that the vector loops would then compute on
    BUF = np.zeros(n_buf)
    ls = (
        _carve(BUF, sizes, 0), _carve(BUF, sizes, 1), _carve(BUF, sizes, 2),
        _carve(BUF, sizes, 3), _carve(BUF, sizes, 4), _carve(BUF, sizes, 5),
        _carve(BUF, sizes, 6), _carve(BUF, sizes, 7),
    )  # fmt: skip
    WS = _carve(BUF, sizes, 8)
    IBUF = np.empty(8 * LANES + 2, np.int64)
    # two queues: vehicles whose slosh modes share one plane (queue 0) run the shared-plane
    # kernel, the others (queue 1) the general one; a vehicle's arithmetic depends on itself
    # only, not on its group. The calls pass run-time values for both queues: numba compiles a
    # callee once per argument types, and constant arguments are typed as literals (a compile
    # of the whole lockstep step for each).
    rows_q = carray(at_ptr(IBUF, 0), (2, LANES))
    mrow_q = carray(at_ptr(IBUF, 2 * LANES), (2, LANES))
    ints = carray(at_ptr(IBUF, 4 * LANES), (4, LANES))
    cnt = carray(at_ptr(IBUF, 8 * LANES), 2)
    cnt[0] = 0
    cnt[1] = 0
    m_last = -1
    q_last = 0
    # owner-less views of the batch arrays too: the lockstep loops pass them down at every
    # stage, and numba counts references on every array that has an owner
    Xv = carray(row_ptr(X, 0), X.shape)
    Uv = carray(row_ptr(U, 0), U.shape)
    Pv = carray(row_ptr(P, 0), P.shape)
    ATv = carray(row_ptr(AT, 0), AT.shape)
    MTv = carray(row_ptr(MT, 0), MT.shape)
    XOv = carray(row_ptr(XO, 0), XO.shape)
    AUXv = carray(row_ptr(AUX, 0), AUX.shape)
    for b in range(b0, b1):
        m = b if MT_index is None else MT_index[b]
        if P[b, L.P_SLOSH_ON] == 0.0:
            # one at a time in the first lane's workspace (free between groups)
            K, H, D, W = _lane_views(WS, 0, wsz, n)
            _advance_one(
                row1(X, b), row1(U, b), row1(P, b), row2(AT, b), row1(MT, m),
                row1(XO, b), row1(AUX, b), K, H, D, W,
            )  # fmt: skip
            continue
        if m != m_last:
            # the modes are constant per mass-table row (usually one row for the whole batch)
            m_last = m
            q_last = 0 if _mt_shares_plane(MT, m, nm) else 1
        q = q_last
        rows_q[q, cnt[q]] = b
        mrow_q[q, cnt[q]] = m
        cnt[q] += 1
        if cnt[q] == LANES:
            _advance_lanes(
                Xv, Uv, Pv, ATv, MTv, XOv, AUXv, rows_q[q], mrow_q[q], cnt[q], WS, wsz, ls,
                ints, q == 0,
            )  # fmt: skip
            cnt[q] = 0
    for q in range(2):
        if cnt[q] > 0:
            _advance_lanes(
                Xv, Uv, Pv, ATv, MTv, XOv, AUXv, rows_q[q], mrow_q[q], cnt[q], WS, wsz, ls,
                ints, q == 0,
            )  # fmt: skip
    keep_alive(IBUF)
    return keep_alive(BUF)
