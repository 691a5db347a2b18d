"""Compiled kernels of the batched classic policies (:class:`baselines.policies.ClassicPolicy`).

One call evaluates a controller (and the allocator of ``action_mode="gimbal"``) for every row
of a batch of observations: row k flies design point ``design[k]``, whose parameters are row
``design[k]`` of ``PR`` and of the nominal plant's arrays (:class:`DesignRows`), and keeps its
memory in row k of ``MEM``. The nominal inertia (and on a row's first step the nominal
aerodynamic moment) comes from the nominal plant's own model evaluation at the measured
attitude and rates (:func:`spaceplane_env.dynamics.equations.evaluate`), as the per-row
controllers' :class:`~baselines.model.NominalModel` queries it. The arithmetic is that of
:mod:`baselines.controllers` and :mod:`spaceplane_env.allocation` (the per-row objects are the
reference: tests/test_policies_batched.py); it differs from them by round-off only (summation
order, the box-constrained least squares solved through its normal equations).

Parameter row (``PR_*``), per design point: the NDI-family gains kp, kd (3 each) or the LQR
gain K (3 x 6, row-major), the
moment-fraction scale ``moment_max_b`` [N m], the engine geometry of
:class:`~spaceplane_env.allocation.EngineGeometry` (gimbal points (3x3) [m], thrust [N], gimbal
zeros and limits [rad], roll-thruster limit [N m]) and the thesis allocator's constants (moment
at zero command [N m], summed sensitivities [N m/rad]). Memory row (``MEM_*``): INDI's previous
moment [N m] and the allocator's previous command u.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from spaceplane_env.dynamics import equations as EQ
from spaceplane_env.dynamics.layout import X_ALPHA, X_P

(
    PR_KP, PR_KD, PR_MMAX, PR_R, PR_THRUST, PR_EPS0, PR_PSI0, PR_EPS_MAX, PR_PSI_MAX,
    PR_RCS_MAX, PR_M0, PR_DE, PR_DP, PR_K, N_PR,
) = (0, 3, 6, 9, 18, 21, 24, 27, 30, 33, 34, 37, 38, 39, 57)  # fmt: skip
MEM_M_PREV, MEM_U_PREV, N_MEM = 0, 3, 10


class DesignRows(NamedTuple):
    """The nominal plants of the design points, one row each (the controllers' model)."""

    P: np.ndarray  #: (d, N_PARAM) parameter rows
    AT: np.ndarray  #: (d, n_alpha, cols) aero tables (the last knot repeated past each end)
    MT: np.ndarray  #: (d, width) mass tables
    x: np.ndarray  #: (d, n_x) trimmed design states
    u: np.ndarray  #: (d, 7) trim commands
    ideal: np.ndarray  #: (d,) bool: the ideal actuator (applied angles = saturated targets)


@njit(cache=True)
def _nominal_moments(dr, d, th, w, u, slosh, H, D, dx, x):
    """The nominal plant of design point d at the measured angles and rates and command u:
    inertia about the COM into H (``H_J``), aerodynamic moment into D (``D_M_AERO``), as
    NominalModel asks (``inertia_b`` at the trim command, ``aero_moment_b`` at zero). ``x``:
    scratch for the state."""
    x[:] = dr.x[d]
    for a in range(3):
        x[X_ALPHA + a] = th[a]
        x[X_P + a] = w[a]
    EQ.evaluate(x, u, dr.P[d], dr.AT[d], dr.MT[d], dr.ideal[d], dx, D, H, slosh)


@njit(cache=True)
def _n_inverse_times(th, v):
    """N(theta)^-1 v (eq. 5.21)."""
    sa, ca = math.sin(th[0]), math.cos(th[0])
    sb, cb = math.sin(th[1]), math.cos(th[1])
    return (sa * v[1] - cb * ca * v[2], v[0] - sb * v[2], -ca * v[1] - cb * sa * v[2])


@njit(cache=True)
def _omega_ref(th, ref, kp):
    """The outer loop of eq. 6.8: N(theta)^-1 Kp (theta_ref - theta) [rad/s]."""
    e = (kp[0] * (ref[0] - th[0]), kp[1] * (ref[1] - th[1]), kp[2] * (ref[2] - th[2]))
    return _n_inverse_times(th, e)


@njit(cache=True)
def _engine_moment_jacobian(p, u, want_jac, jac):
    """The control moment about the COM of command ``u`` (7,) on the geometry of row ``p``
    (exact trigonometry, :meth:`EngineGeometry.moment_b`), and with ``want_jac`` its (3, 7)
    derivative into ``jac``."""
    m = np.zeros(3)
    for i in range(3):
        eps = p[PR_EPS0 + i] + u[2 * i]
        psi = p[PR_PSI0 + i] + u[2 * i + 1]
        t = p[PR_THRUST + i]
        se, ce, sp, cp = math.sin(eps), math.cos(eps), math.sin(psi), math.cos(psi)
        rx, ry, rz = p[PR_R + 3 * i], p[PR_R + 3 * i + 1], p[PR_R + 3 * i + 2]
        fx, fy, fz = t * cp * ce, t * sp * ce, -t * se
        m[0] += ry * fz - rz * fy
        m[1] += rz * fx - rx * fz
        m[2] += rx * fy - ry * fx
        if want_jac:
            # d f / d eps and d f / d psi, crossed with the gimbal point
            ax, ay, az = -t * cp * se, -t * sp * se, -t * ce
            bx, by = -t * sp * ce, t * cp * ce
            jac[0, 2 * i] = ry * az - rz * ay
            jac[1, 2 * i] = rz * ax - rx * az
            jac[2, 2 * i] = rx * ay - ry * ax
            jac[0, 2 * i + 1] = -rz * by
            jac[1, 2 * i + 1] = rz * bx
            jac[2, 2 * i + 1] = rx * by - ry * bx
    m[0] += u[6]
    if want_jac:
        jac[0, 6] = 1.0
        jac[1, 6] = 0.0
        jac[2, 6] = 0.0
    return m


@njit(cache=True)
def box_least_squares(h, g, lo, hi, v):
    """min 1/2 v' H v - g' v subject to lo <= v <= hi, H symmetric positive definite: the
    primal active-set method (Nocedal & Wright, Numerical Optimization, 2nd ed., 16.3) from
    the feasible start ``v`` (updated in place). Its minimiser is unique, so it equals a
    bounded-variable least-squares solver's (scipy's ``bvls``) to round-off."""
    n = v.size
    # 0 free, -1 at its lower bound, +1 at its upper bound
    state = np.zeros(n, np.int64)
    for i in range(n):
        if v[i] <= lo[i]:
            v[i] = lo[i]
            state[i] = -1
        elif v[i] >= hi[i]:
            v[i] = hi[i]
            state[i] = 1
    idx = np.empty(n, np.int64)
    target = np.empty(n)
    for _ in range(4 * n + 8):
        # the minimiser over the free variables with the others fixed
        nf = 0
        for i in range(n):
            if state[i] == 0:
                idx[nf] = i
                nf += 1
        if nf > 0:
            a = np.empty((nf, nf))
            b = np.empty(nf)
            for r in range(nf):
                i = idx[r]
                b[r] = g[i]
                for j in range(n):
                    if state[j] != 0:
                        b[r] -= h[i, j] * v[j]
                for c in range(nf):
                    a[r, c] = h[i, idx[c]]
            x = np.linalg.solve(a, b)
            for r in range(nf):
                target[idx[r]] = x[r]
        # step towards it as far as the bounds allow
        alpha = 1.0
        block = -1
        for r in range(nf):
            i = idx[r]
            d = target[i] - v[i]
            if d < 0.0 and target[i] < lo[i]:
                s = (lo[i] - v[i]) / d
                if s < alpha:
                    alpha, block = s, i
            elif d > 0.0 and target[i] > hi[i]:
                s = (hi[i] - v[i]) / d
                if s < alpha:
                    alpha, block = s, i
        for r in range(nf):
            i = idx[r]
            v[i] += alpha * (target[i] - v[i])
        if block >= 0:
            d = target[block] - v[block]
            v[block] = lo[block] if target[block] < lo[block] else hi[block]
            state[block] = -1 if target[block] < lo[block] else 1
            continue
        # at the minimiser of the free set: release the bound whose multiplier is wrong
        worst, release = 0.0, -1
        for i in range(n):
            if state[i] == 0:
                continue
            grad = -g[i]
            for j in range(n):
                grad += h[i, j] * v[j]
            # at the lower bound the gradient must point inwards (>= 0), at the upper <= 0
            viol = -grad if state[i] < 0 else grad
            if viol > worst:
                worst, release = viol, i
        if release < 0:
            return
        state[release] = 0


@njit(cache=True)
def _roll_tvc_allocate(p, wgt, m_cmd, u_prev, iterations, reg, u):
    """:class:`~spaceplane_env.allocation.RollTvcAllocator` on the nominal vehicle (every
    engine working): Gauss-Newton iterations of the regularised bounded least squares."""
    n_free = 7 if p[PR_RCS_MAX] > 0.0 else 6
    lo = np.empty(n_free)
    hi = np.empty(n_free)
    s2 = np.empty(n_free)
    for i in range(3):
        lo[2 * i], hi[2 * i] = -p[PR_EPS_MAX + i], p[PR_EPS_MAX + i]
        lo[2 * i + 1], hi[2 * i + 1] = -p[PR_PSI_MAX + i], p[PR_PSI_MAX + i]
    if n_free == 7:
        lo[6], hi[6] = -p[PR_RCS_MAX], p[PR_RCS_MAX]
    for k in range(n_free):
        s2[k] = reg / (hi[k] * hi[k])
    for k in range(7):
        u[k] = 0.0
    for k in range(n_free):
        u[k] = min(max(u_prev[k], lo[k]), hi[k])
    jac = np.zeros((3, 7))
    h = np.empty((n_free, n_free))
    g = np.empty(n_free)
    v = np.empty(n_free)
    for _ in range(iterations):
        m0 = _engine_moment_jacobian(p, u, True, jac)
        rhs = np.empty(3)
        for a in range(3):
            rhs[a] = m_cmd[a] - m0[a]
            for k in range(n_free):
                rhs[a] += jac[a, k] * u[k]
        for k in range(n_free):
            g[k] = 0.0
            for a in range(3):
                g[k] += jac[a, k] * wgt[a] * wgt[a] * rhs[a]
            for c in range(n_free):
                acc = 0.0
                for a in range(3):
                    acc += jac[a, k] * wgt[a] * wgt[a] * jac[a, c]
                h[k, c] = acc
            h[k, k] += s2[k]
            v[k] = u[k]
        box_least_squares(h, g, lo, hi, v)
        for k in range(n_free):
            u[k] = min(max(v[k], lo[k]), hi[k])


@njit(cache=True)
def _thesis_allocate(p, m_cmd, u):
    """:class:`~spaceplane_env.allocation.ThesisAllocator` on the nominal vehicle."""
    rcs = p[PR_RCS_MAX]
    u[6] = min(max(m_cmd[0], -rcs), rcs)
    d_eps = (m_cmd[1] - p[PR_M0 + 1]) / p[PR_DE]
    d_psi = (m_cmd[2] - p[PR_M0 + 2]) / p[PR_DP]
    for i in range(3):
        e, s = p[PR_EPS_MAX + i], p[PR_PSI_MAX + i]
        u[2 * i] = min(max(d_eps, -e), e)
        u[2 * i + 1] = min(max(d_psi, -s), s)


@njit(cache=True)
def _mat_vec(H, o, v):
    """The 3x3 row-major block of H at offset o times the 3-tuple v."""
    return (
        H[o] * v[0] + H[o + 1] * v[1] + H[o + 2] * v[2],
        H[o + 3] * v[0] + H[o + 4] * v[1] + H[o + 5] * v[2],
        H[o + 6] * v[0] + H[o + 7] * v[1] + H[o + 8] * v[2],
    )


@njit(cache=True)
def _gyro_less_aero(H, w, m_aero):
    """w x (I w) - M_aero [N m]: what the NDI family adds to I times its virtual control."""
    jx, jy, jz = _mat_vec(H, EQ.H_J, w)
    return (
        w[1] * jz - w[2] * jy - m_aero[0],
        w[2] * jx - w[0] * jz - m_aero[1],
        w[0] * jy - w[1] * jx - m_aero[2],
    )


@njit(cache=True)
def _attitude_matrix(th):
    """N(theta) of eq. 5.22 (theta_dot = N omega), row-major 9-tuple
    (:func:`baselines.kinematics.attitude_matrix`)."""
    ca, sa, cb, sb = math.cos(th[0]), math.sin(th[0]), math.cos(th[1]), math.sin(th[1])
    if abs(cb) < 1e-6:
        raise ValueError("beta must stay away from +-90 deg")
    return (
        -ca * sb / cb, 1.0, -sa * sb / cb,
        sa * cb / cb, 0.0, -ca * cb / cb,
        -ca / cb, 0.0, -sa / cb,
    )  # fmt: skip


@njit(cache=True)
def _n_times(th, w):
    n = _attitude_matrix(th)
    return (
        n[0] * w[0] + n[1] * w[1] + n[2] * w[2],
        n[3] * w[0] + n[4] * w[1] + n[5] * w[2],
        n[6] * w[0] + n[7] * w[1] + n[8] * w[2],
    )


@njit(cache=True)
def _ndi_moment(p, H, th, w, ref, m_aero):
    """:class:`~baselines.controllers.NdiController` (6.1): the control moment [N m]."""
    th_dot = _n_times(th, w)
    v = (
        p[PR_KP] * (ref[0] - th[0]) - p[PR_KD] * th_dot[0],
        p[PR_KP + 1] * (ref[1] - th[1]) - p[PR_KD + 1] * th_dot[1],
        p[PR_KP + 2] * (ref[2] - th[2]) - p[PR_KD + 2] * th_dot[2],
    )
    # d(N w)/d theta by central differences (baselines.kinematics.theta_dot_jacobian)
    h = 1e-6
    drift = [0.0, 0.0, 0.0]
    for c in range(3):
        d = (h if c == 0 else 0.0, h if c == 1 else 0.0, h if c == 2 else 0.0)
        fp = _n_times((th[0] + d[0], th[1] + d[1], th[2] + d[2]), w)
        fm = _n_times((th[0] - d[0], th[1] - d[1], th[2] - d[2]), w)
        for a in range(3):
            drift[a] += (fp[a] - fm[a]) / (2.0 * h) * th_dot[c]
    w_dot = _n_inverse_times(th, (v[0] - drift[0], v[1] - drift[1], v[2] - drift[2]))
    iw = _mat_vec(H, EQ.H_J, w_dot)
    g = _gyro_less_aero(H, w, m_aero)
    return (iw[0] + g[0], iw[1] + g[1], iw[2] + g[2])


@njit(cache=True)
def _tss_moment(p, H, th, w, ref, m_aero):
    """:class:`~baselines.controllers.NdiTssController` (6.2): the control moment [N m]."""
    w_ref = _omega_ref(th, ref, p[PR_KP : PR_KP + 3])
    v_w = (
        p[PR_KD] * (w_ref[0] - w[0]),
        p[PR_KD + 1] * (w_ref[1] - w[1]),
        p[PR_KD + 2] * (w_ref[2] - w[2]),
    )
    iv = _mat_vec(H, EQ.H_J, v_w)
    g = _gyro_less_aero(H, w, m_aero)
    return (iv[0] + g[0], iv[1] + g[1], iv[2] + g[2])


@njit(cache=True)
def _lqr_moment(p, th, w, ref, m_trim, fractions):
    """:class:`~baselines.controllers.LqrController` (App. D.3) or, ``fractions``, the
    moment-fraction :class:`~baselines.controllers.MfLqrController` (App. D.4): trim at the
    reference plus -K dx [N m], dx = (p, q, r, alpha, beta, sigma) - reference."""
    dx = (w[0], w[1], w[2], th[0] - ref[0], th[1] - ref[1], th[2] - ref[2])
    m = [0.0, 0.0, 0.0]
    for a in range(3):
        du = 0.0
        for j in range(6):
            du -= p[PR_K + 6 * a + j] * dx[j]
        m[a] = m_trim[a] + (du * p[PR_MMAX + a] if fractions else du)
    return (m[0], m[1], m[2])


@njit(cache=True)
def _row_inputs(o, o_angles, o_cmd):
    """The measured angles, rates and angular accelerations and the command of one
    observation row (3-tuples, SI)."""
    th = (o[o_angles], o[o_angles + 1], o[o_angles + 2])
    w = (o[o_angles + 3], o[o_angles + 4], o[o_angles + 5])
    wd = (o[o_angles + 6], o[o_angles + 7], o[o_angles + 8])
    ref = (o[o_cmd], o[o_cmd + 1], o[o_cmd + 2])
    return th, w, wd, ref


@njit(cache=True)
def _start_row(fresh, r, mem):
    """Whether sub-env r starts afresh this step; if so its allocator memory is cleared and the
    flag taken down (the controller's own memory is the caller's)."""
    start = fresh[r]
    if start:
        for j in range(7):
            mem[MEM_U_PREV + j] = 0.0
        fresh[r] = False
    return start


# The controllers' passes write each row's control moment [N m] into M (n, 3); one of the
# allocation passes below turns M into actions. Separate passes, so that a policy compiles
# only its own controller and allocator on a cold start.


@njit(cache=True)
def _scratch(dr):
    """Work arrays of the nominal model's evaluations: held values, diagnostics, a derivative,
    a state, and a zero command."""
    nx = dr.x.shape[1]
    return np.empty(EQ.N_HELD), np.empty(EQ.N_DIAG), np.empty(nx), np.empty(nx), np.zeros(7)


@njit(cache=True)
def indi_moments(obs, rows, o_angles, o_cmd, design, fresh, PR, dr, MEM, slosh, M):
    """INDI (thesis 6.3, :class:`~baselines.controllers.IndiController`) for every row of
    ``obs`` (n, n_obs): observation k is sub-env ``r = rows[k]`` on design point ``design[r]``
    (``PR`` and the :class:`DesignRows` ``dr``) with memory ``MEM[r]``; a sub-env with
    ``fresh[r]`` starts its increment from the nominal trim moment of the measured attitude
    (and its allocator from a zero command). ``slosh``: None for rigid nominal plants, True
    with slosh states. The moments go to ``M``."""
    H, D, dx, x, u_zero = _scratch(dr)
    for k in range(obs.shape[0]):
        r = rows[k]
        d = design[r]
        p = PR[d]
        mem = MEM[r]
        th, w, wd, ref = _row_inputs(obs[k], o_angles, o_cmd)
        start = _start_row(fresh, r, mem)
        if start:
            # the nominal model's aerodynamic moment at zero command
            _nominal_moments(dr, d, th, w, u_zero, slosh, H, D, dx, x)
            m_aero = (D[EQ.D_M_AERO], D[EQ.D_M_AERO + 1], D[EQ.D_M_AERO + 2])
        # the nominal inertia at the trim command
        _nominal_moments(dr, d, th, w, dr.u[d], slosh, H, D, dx, x)
        if start:
            m0 = _gyro_less_aero(H, w, m_aero)
            for a in range(3):
                mem[MEM_M_PREV + a] = m0[a]
        # M_c = M_c,prev + I (Kd (w_ref - w) - w_dot_measured), clipped to the authority
        w_ref = _omega_ref(th, ref, p[PR_KP : PR_KP + 3])
        inc = _mat_vec(
            H,
            EQ.H_J,
            (
                p[PR_KD] * (w_ref[0] - w[0]) - wd[0],
                p[PR_KD + 1] * (w_ref[1] - w[1]) - wd[1],
                p[PR_KD + 2] * (w_ref[2] - w[2]) - wd[2],
            ),
        )
        for a in range(3):
            mmax = p[PR_MMAX + a]
            m = min(max(mem[MEM_M_PREV + a] + inc[a], -mmax), mmax)
            mem[MEM_M_PREV + a] = m
            M[k, a] = m


@njit(cache=True)
def ndi_moments(tss, obs, rows, o_angles, o_cmd, design, fresh, PR, dr, MEM, slosh, M):
    """NDI (6.1) or, ``tss`` True, NDI with time-scale separation (6.2) for every row (the
    arguments as :func:`indi_moments`; ``tss`` None or True, a compile-time switch)."""
    H, D, dx, x, u_zero = _scratch(dr)
    for k in range(obs.shape[0]):
        r = rows[k]
        d = design[r]
        p = PR[d]
        th, w, _, ref = _row_inputs(obs[k], o_angles, o_cmd)
        _start_row(fresh, r, MEM[r])
        _nominal_moments(dr, d, th, w, u_zero, slosh, H, D, dx, x)
        m_aero = (D[EQ.D_M_AERO], D[EQ.D_M_AERO + 1], D[EQ.D_M_AERO + 2])
        _nominal_moments(dr, d, th, w, dr.u[d], slosh, H, D, dx, x)
        if tss is None:
            m = _ndi_moment(p, H, th, w, ref, m_aero)
        else:
            m = _tss_moment(p, H, th, w, ref, m_aero)
        for a in range(3):
            M[k, a] = m[a]


@njit(cache=True)
def lqr_moments(fractions, obs, rows, o_angles, o_cmd, design, fresh, PR, dr, MEM, slosh, M):
    """The LQR (App. D.3) or, ``fractions`` True, the moment-fraction LQR (App. D.4) for every
    row (the arguments as :func:`indi_moments`; ``fractions`` None or True)."""
    H, D, dx, x, u_zero = _scratch(dr)
    for k in range(obs.shape[0]):
        r = rows[k]
        d = design[r]
        th, w, _, ref = _row_inputs(obs[k], o_angles, o_cmd)
        _start_row(fresh, r, MEM[r])
        # the trim at the reference: minus the nominal aerodynamic moment there, at rest
        _nominal_moments(dr, d, ref, (0.0, 0.0, 0.0), u_zero, slosh, H, D, dx, x)
        m_trim = (-D[EQ.D_M_AERO], -D[EQ.D_M_AERO + 1], -D[EQ.D_M_AERO + 2])
        m = _lqr_moment(PR[d], th, w, ref, m_trim, fractions is not None)
        for a in range(3):
            M[k, a] = m[a]


@njit(cache=True)
def moment_fractions(M, rows, design, PR, out):
    """eta = clip(M / moment_max_b, -1, 1), the actions of ``action_mode="moment_fractions"``."""
    for k in range(M.shape[0]):
        p = PR[design[rows[k]]]
        for a in range(3):
            out[k, a] = min(max(M[k, a] / p[PR_MMAX + a], -1.0), 1.0)


@njit(cache=True)
def _gimbal_actions(p, u, out, k):
    for i in range(3):
        out[k, 2 * i] = min(max(u[2 * i] / p[PR_EPS_MAX + i], -1.0), 1.0)
        out[k, 2 * i + 1] = min(max(u[2 * i + 1] / p[PR_PSI_MAX + i], -1.0), 1.0)
    out[k, 6] = min(max(u[6] / p[PR_RCS_MAX], -1.0), 1.0)


@njit(cache=True)
def _commanded(p, M, k, m_cmd):
    """The allocator's input clip(eta) * moment_max_b into ``m_cmd``, as Allocator.__call__
    forms it."""
    for a in range(3):
        eta = min(max(M[k, a] / p[PR_MMAX + a], -1.0), 1.0)
        m_cmd[a] = eta * p[PR_MMAX + a]
    return m_cmd


@njit(cache=True)
def thesis_allocation(M, rows, design, PR, MEM, out):
    """The thesis assignment of every row's moment (gimbal actions as fractions of the
    limits into ``out``; the command kept in MEM)."""
    u = np.empty(7)
    m_cmd = np.empty(3)
    for k in range(M.shape[0]):
        r = rows[k]
        p = PR[design[r]]
        _thesis_allocate(p, _commanded(p, M, k, m_cmd), u)
        for j in range(7):
            MEM[r, MEM_U_PREV + j] = u[j]
        _gimbal_actions(p, u, out, k)


@njit(cache=True)
def roll_tvc_allocation(M, rows, design, PR, MEM, iterations, reg, out):
    """The roll-capable assignment of every row's moment, from the row's previous command."""
    u = np.empty(7)
    wgt = np.empty(3)
    m_cmd = np.empty(3)
    for k in range(M.shape[0]):
        r = rows[k]
        p = PR[design[r]]
        for a in range(3):
            wgt[a] = 1.0 / p[PR_MMAX + a]
        u_prev = MEM[r, MEM_U_PREV : MEM_U_PREV + 7]
        _roll_tvc_allocate(p, wgt, _commanded(p, M, k, m_cmd), u_prev, iterations, reg, u)
        for j in range(7):
            MEM[r, MEM_U_PREV + j] = u[j]
        _gimbal_actions(p, u, out, k)
