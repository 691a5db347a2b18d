"""Rotational dynamics of a rigid vehicle carrying spring-mass slosh modes (numba kernels).

Formulation (derivation in docs/slosh.md). The vehicle is a rigid part (dry structure, fixed
liquid masses m_0 with inertias I_0, any unmodelled liquid) plus point masses m_n, each sliding on
two orthonormal body-fixed directions e_n1, e_n2 through its attachment point a_n:
s_n = a_n + q_n1 e_n1 + q_n2 e_n2 (body frame B: X fwd, Y right, Z down, origin at the nose).
The external non-gravitational force F (thrust + aero, acting on the rigid part) sets the
acceleration of the system centre of mass c exactly: M c'' = F + M g. The plant does not integrate
translation, so the equations are written in the non-rotating frame translating with c, where
every particle feels the uniform field -f, f = F / M (the specific force). That field exerts no
moment about c and does no net work, so it enters only the slosh equations. Unknowns
z = (omega_dot_b, q_ddot) solve the symmetric positive-definite system

    [ J_sys  B   ] [omega_dot]   [ M_c - omega x J_sys omega - 2 sum m_n r_n x (omega x v_n) ]
    [ B^T    M_q ] [ q_ddot  ] = [ -K q - C q_dot - m_n e^T (f + 2 omega x r_n' + w x w x r_n) ]

with sigma the current system COM, r_n = s_n - sigma, r_n' = v_n - sigma_dot, v_n = E_n q_dot_n,
J_sys the whole system's inertia about sigma, B columns m_n r_n x e_nj, M_q = m_n delta - m_n m_k
e_nj . e_kl / M (the rigid part's reaction: the COM stays put), and M_c the external moment about
sigma. Angular momentum about the COM, H = J_sys omega + sum m_n r_n x v_n, obeys dH/dt = M_c.

Array conventions (float64, C-contiguous; flat parameter vectors can be reshaped at no cost):
    omega_b (3,) [rad/s]; moment_ext_b (3,) [N m] about ``sigma0``, the system COM with every
    slosh mass at its attachment point (q = 0), i.e. the vehicle COM of the mass model;
    force_ext_b (3,) [N] total external non-gravitational force on the vehicle;
    rigid_mass [kg]; rigid_com_b (3,) [m]; rigid_inertia_b (3, 3) symmetric, about rigid_com_b
    [kg m^2]; mode_mass (n,) [kg]; mode_pos_b (n, 3) attachment points [m]; mode_dir_b (n, 2, 3)
    unit directions; mode_k (n, 2) [N/m]; mode_c (n, 2) [N s/m]; q, qdot (n, 2) [m, m/s].
With n = 0 (slosh off) the kernels reduce to Euler's equations of the rigid part.

Energy (``slosh_energy``): kinetic energy about the COM + spring energy - F . (r_F - sigma), which
is conserved when damping and pure moments are zero and F is fixed in inertial space and applied at
the body point r_F (then F_b rotates: dF_b/dt = -omega x F_b). Body-fixed thrust is a follower
force and exchanges energy through the moment (sigma0 - sigma) x F that slosh-induced COM shifts
create; that is physics, not an error.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from .vec3 import add_sym, cross3, sub_outer, sym_adjugate

# The fast-math flags of dynamics/equations.py (which imports this module, so the set is repeated
# here): no nnan / ninf, so NaN and inf propagate through the arithmetic; math.isfinite is
# nevertheless unreliable under them (it returned True for NaN), so the kernels do not use it.
_FAST = {"contract", "arcp", "nsz", "reassoc", "afn"}

__all__ = [
    "ModeArrays",
    "RigidPart",
    "pack_modes",
    "rigid_part",
    "slosh_angular_momentum",
    "slosh_coupled_rhs",
    "slosh_energy",
    "slosh_rhs_flat",
    "system_com",
]


class RigidPart(NamedTuple):
    """The rigid part of the vehicle (slosh masses removed; :func:`rigid_part`)."""

    mass: float  #: [kg]
    com_b: np.ndarray  #: (3,) its centre of mass, body frame [m]
    inertia_b: np.ndarray  #: (3, 3) its inertia about ``com_b`` [kg m^2]


class ModeArrays(NamedTuple):
    """The slosh modes of a vehicle as the kernels' arrays (:func:`pack_modes`; body frame, SI)."""

    mass: np.ndarray  #: (n,) [kg]
    pos_b: np.ndarray  #: (n, 3) attachment points [m]
    dir_b: np.ndarray  #: (n, 2, 3) unit directions
    k: np.ndarray  #: (n, 2) spring stiffness [N/m]
    c: np.ndarray  #: (n, 2) damping [N s/m]


@njit(cache=True)
def _cross(a, b, out):
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@njit(cache=True)
def _add_point_inertia(j, m, r):
    rr = r[0] * r[0] + r[1] * r[1] + r[2] * r[2]
    for a in range(3):
        for b in range(3):
            j[a, b] += m * ((rr if a == b else 0.0) - r[a] * r[b])


@njit(cache=True)
def system_com(rigid, modes, q, out_com):
    """System COM (3,) [m] of the :class:`RigidPart` and the :class:`ModeArrays` at
    displacements ``q`` (n, 2) into ``out_com``; returns the total mass [kg]."""
    total = rigid.mass
    for a in range(3):
        out_com[a] = rigid.mass * rigid.com_b[a]
    mm, pos, dirs = modes.mass, modes.pos_b, modes.dir_b
    for n in range(mm.size):
        total += mm[n]
        for a in range(3):
            s = pos[n, a] + q[n, 0] * dirs[n, 0, a] + q[n, 1] * dirs[n, 1, a]
            out_com[a] += mm[n] * s
    for a in range(3):
        out_com[a] /= total
    return total


@njit(cache=True)
def _kinematics(rigid, modes, q, qdot):
    """Levers r (n, 3) of the modes about the system COM, their body-relative velocities v
    (n, 3), sigma, sigma_dot, J_sys (3, 3) and the total mass M (for the invariants)."""
    mode_mass, mode_pos_b, mode_dir_b = modes.mass, modes.pos_b, modes.dir_b
    n_modes = mode_mass.size
    r = np.empty((n_modes, 3))
    v = np.empty((n_modes, 3))
    sig = np.empty(3)
    sigdot = np.empty(3)
    j_sys = np.empty((3, 3))
    rr = np.empty(3)
    total = system_com(rigid, modes, q, sig)
    for a in range(3):
        sigdot[a] = 0.0
    for n in range(n_modes):
        for a in range(3):
            v[n, a] = qdot[n, 0] * mode_dir_b[n, 0, a] + qdot[n, 1] * mode_dir_b[n, 1, a]
            s = mode_pos_b[n, a] + q[n, 0] * mode_dir_b[n, 0, a] + q[n, 1] * mode_dir_b[n, 1, a]
            r[n, a] = s - sig[a]
            sigdot[a] += mode_mass[n] * v[n, a] / total
    for a in range(3):
        for b in range(3):
            j_sys[a, b] = rigid.inertia_b[a, b]
    for a in range(3):
        rr[a] = rigid.com_b[a] - sig[a]
    _add_point_inertia(j_sys, rigid.mass, rr)
    for n in range(n_modes):
        _add_point_inertia(j_sys, mode_mass[n], r[n])
    return r, v, sig, sigdot, j_sys, total


@njit(cache=True, fastmath=_FAST)
def slosh_coupled_rhs(
    omega_b, moment_ext_b, force_ext_b, rigid, modes, q, qdot, omega_dot_out, qddot_out
):
    """Angular acceleration (3,) [rad/s^2] and slosh accelerations (n, 2) [m/s^2] into the outs.

    ``rigid``: the :class:`RigidPart`; ``modes``: the :class:`ModeArrays`; the other arguments
    as in the module docstring; ``moment_ext_b`` is about sigma0 (q = 0 COM).
    The (3 + 2n) system is solved in O(n) without forming it: eliminating q_ddot leaves a
    6x6 system in (omega_dot, sigma_ddot) whose blocks are sums of per-mode rank-1 terms
    (I - E_n E_n^T = u_n u_n^T, u_n the mode's normal); its Schur complement onto omega_dot is
    a 3x3 symmetric positive-definite solve (see :func:`_coupled_core`). No allocation; the
    plant's hot loop calls :func:`slosh_rhs_flat` (same arithmetic, flat arrays).
    """
    n = modes.mass.size
    # .flat indexes a C-contiguous array directly (and works for any layout); a reshape view
    # per argument would go through numba's reshape helper on every call.
    _coupled_core(
        n,
        modes.mass,
        0,
        modes.pos_b.flat,
        0,
        modes.dir_b.flat,
        0,
        modes.k.flat,
        0,
        modes.c.flat,
        0,
        rigid.mass,
        rigid.com_b,
        0,
        rigid.inertia_b.flat,
        0,
        (omega_b[0], omega_b[1], omega_b[2]),
        (moment_ext_b[0], moment_ext_b[1], moment_ext_b[2]),
        (force_ext_b[0], force_ext_b[1], force_ext_b[2]),
        q.flat,
        0,
        qdot.flat,
        0,
        omega_dot_out,
        0,
        qddot_out.flat,
        0,
    )


@njit(cache=True, inline="always")
def mode_terms(m, q, qd, e1, e2, r, u, omega, sd, ff, kq, cq):
    """Mode n's share of the coupled system (pass 2 of :func:`_coupled_core`, and of the lane
    kernel): mass m [kg], displacements q and rates qd (2-tuples), directions e1, e2, lever r
    [m], normal u = e1 x e2, body rates omega [rad/s], sigma_dot sd [m/s], specific force ff
    [m/s^2], stiffness kq [N/m] and damping cq [N s/m] (2-tuples).

    Returns w = r x u (A gains m w w^T, B loses m w u^T), m r x (omega x r) (J_sys omega's share),
    the generalized forces b2 = (f1, f2) [N], the force E b2 (r2's share) and the moment
    r x (E b2 + 2 m omega x v) (r1 loses it). The acceleration of the mass in the COM frame is
    the field f plus the Coriolis term with the velocity relative to the COM and the
    centripetal term: f / M + omega x (2 (v - sigma_dot) + omega x r)."""
    q1, q2 = q
    u1, u2 = qd
    v = (u1 * e1[0] + u2 * e2[0], u1 * e1[1] + u2 * e2[1], u1 * e1[2] + u2 * e2[2])
    w = cross3(r, u)
    p = cross3(omega, r)
    rp = cross3(r, p)
    t = (
        2.0 * (v[0] - sd[0]) + p[0],
        2.0 * (v[1] - sd[1]) + p[1],
        2.0 * (v[2] - sd[2]) + p[2],
    )
    wt = cross3(omega, t)
    a = (ff[0] + wt[0], ff[1] + wt[1], ff[2] + wt[2])
    f1 = -kq[0] * q1 - cq[0] * u1 - m * (e1[0] * a[0] + e1[1] * a[1] + e1[2] * a[2])
    f2 = -kq[1] * q2 - cq[1] * u2 - m * (e2[0] * a[0] + e2[1] * a[1] + e2[2] * a[2])
    eb = (f1 * e1[0] + f2 * e2[0], f1 * e1[1] + f2 * e2[1], f1 * e1[2] + f2 * e2[2])
    wv = cross3(omega, v)
    m2 = 2.0 * m
    ec = (eb[0] + m2 * wv[0], eb[1] + m2 * wv[1], eb[2] + m2 * wv[2])
    return w, (m * rp[0], m * rp[1], m * rp[2]), (f1, f2), eb, cross3(r, ec)


@njit(cache=True, inline="always")
def mode_qddot(b2, m, e1, e2, r, omega_dot, sigma_ddot):
    """Mode n's accelerations q_ddot = b2 / m + e . (sigma_ddot - omega_dot x r) (2-tuple
    [m/s^2]) from its generalized forces b2 [N], mass m, directions, lever r, and the solved
    omega_dot and sigma_ddot."""
    p = cross3(omega_dot, r)
    a = (sigma_ddot[0] - p[0], sigma_ddot[1] - p[1], sigma_ddot[2] - p[2])
    inv = 1.0 / m
    return (
        b2[0] * inv + (e1[0] * a[0] + e1[1] * a[1] + e1[2] * a[2]),
        b2[1] * inv + (e2[0] * a[0] + e2[1] * a[1] + e2[2] * a[2]),
    )


@njit(cache=True, inline="always")
def close_system(rigid, sums, loads):
    """Pass 3 of the coupled solve: the blocks A, B and the moment r1 of :func:`solve_coupled`
    from the mode sums. ``rigid`` = (m_r [kg], its COM (3), inertia about it (xx, xy, xz, yy,
    yz, zz) [kg m^2], sigma (3) [m], omega (3) [rad/s]); ``sums`` = (sum m r x (omega x r),
    sum m w w^T (6), B's mode part (9), S = sum m r (3), sum m E q (3), 1 / M); ``loads`` =
    (external moment about sigma0 (3) [N m], force (3) [N], r1's mode part (3)).

    The rigid part's inertia about the current COM (parallel axes) joins A and J_sys omega, B
    gains [S]x, and r1 the external moment about the current COM (F's arm sigma0 - sigma =
    -sum m E q / M) less the gyroscopic term omega x J_sys omega."""
    mr, rc, rj, sg, omega = rigid
    h, a, b, s, dq, inv_m = sums
    moment, force, r1 = loads
    wx, wy, wz = omega
    dx = rc[0] - sg[0]
    dy = rc[1] - sg[1]
    dz = rc[2] - sg[2]
    dd = dx * dx + dy * dy + dz * dz
    j00 = rj[0] + mr * (dd - dx * dx)
    j01 = rj[1] - mr * dx * dy
    j02 = rj[2] - mr * dx * dz
    j11 = rj[3] + mr * (dd - dy * dy)
    j12 = rj[4] - mr * dy * dz
    j22 = rj[5] + mr * (dd - dz * dz)
    hx = h[0] + (j00 * wx + j01 * wy + j02 * wz)
    hy = h[1] + (j01 * wx + j11 * wy + j12 * wz)
    hz = h[2] + (j02 * wx + j12 * wy + j22 * wz)
    s0, s1, s2 = s
    shx = -dq[0] * inv_m
    shy = -dq[1] * inv_m
    shz = -dq[2] * inv_m
    mx, my, mz = moment
    fx, fy, fz = force
    return (
        (a[0] + j00, a[1] + j01, a[2] + j02, a[3] + j11, a[4] + j12, a[5] + j22),
        (b[0], b[1] - s2, b[2] + s1, b[3] + s2, b[4], b[5] - s0, b[6] - s1, b[7] + s0, b[8]),
        (
            r1[0] + (mx + (shy * fz - shz * fy) - (wy * hz - wz * hy)),
            r1[1] + (my + (shz * fx - shx * fz) - (wz * hx - wx * hz)),
            r1[2] + (mz + (shx * fy - shy * fx) - (wx * hy - wy * hx)),
        ),
    )


@njit(cache=True, inline="always")
def solve_coupled(a, b, c, r1, r2):
    """The 6x6 system [[A, B], [B^T, C]] (omega_dot, sigma_ddot) = (r1, r2) of the coupled
    kernel through the Schur complement onto omega_dot: (A - B C^-1 B^T) omega_dot =
    r1 - B C^-1 r2, then sigma_ddot = C^-1 (r2 - B^T omega_dot). ``a``, ``c``: the symmetric
    blocks as (xx, xy, xz, yy, yz, zz); ``b`` row-major; ``r1``, ``r2`` 3-tuples. Returns
    (omega_dot, sigma_ddot, det C, det of the complement); the results are NaN where a
    determinant is <= 0 (singular: the callers raise, or flag the lane)."""
    a00, a01, a02, a11, a12, a22 = a
    b00, b01, b02, b10, b11, b12, b20, b21, b22 = b
    r1x, r1y, r1z = r1
    r2x, r2y, r2z = r2
    # C^-1 (adjugate; C is symmetric positive definite)
    (i00, i01, i02, i11, i12, i22), det_c = sym_adjugate(c)
    k = 1.0 / det_c if det_c > 0.0 else math.nan
    i00 *= k
    i01 *= k
    i02 *= k
    i11 *= k
    i12 *= k
    i22 *= k
    x00 = b00 * i00 + b01 * i01 + b02 * i02
    x01 = b00 * i01 + b01 * i11 + b02 * i12
    x02 = b00 * i02 + b01 * i12 + b02 * i22
    x10 = b10 * i00 + b11 * i01 + b12 * i02
    x11 = b10 * i01 + b11 * i11 + b12 * i12
    x12 = b10 * i02 + b11 * i12 + b12 * i22
    x20 = b20 * i00 + b21 * i01 + b22 * i02
    x21 = b20 * i01 + b21 * i11 + b22 * i12
    x22 = b20 * i02 + b21 * i12 + b22 * i22
    a00 -= x00 * b00 + x01 * b01 + x02 * b02
    a01 -= x00 * b10 + x01 * b11 + x02 * b12
    a02 -= x00 * b20 + x01 * b21 + x02 * b22
    a11 -= x10 * b10 + x11 * b11 + x12 * b12
    a12 -= x10 * b20 + x11 * b21 + x12 * b22
    a22 -= x20 * b20 + x21 * b21 + x22 * b22
    g0 = r1x - (x00 * r2x + x01 * r2y + x02 * r2z)
    g1 = r1y - (x10 * r2x + x11 * r2y + x12 * r2z)
    g2 = r1z - (x20 * r2x + x21 * r2y + x22 * r2z)
    (y00, y01, y02, y11, y12, y22), det_a = sym_adjugate((a00, a01, a02, a11, a12, a22))
    k = 1.0 / det_a if det_a > 0.0 else math.nan
    ox = (y00 * g0 + y01 * g1 + y02 * g2) * k
    oy = (y01 * g0 + y11 * g1 + y12 * g2) * k
    oz = (y02 * g0 + y12 * g1 + y22 * g2) * k
    tx = r2x - (b00 * ox + b10 * oy + b20 * oz)
    ty = r2y - (b01 * ox + b11 * oy + b21 * oz)
    tz = r2z - (b02 * ox + b12 * oy + b22 * oz)
    sx = i00 * tx + i01 * ty + i02 * tz
    sy = i01 * tx + i11 * ty + i12 * tz
    sz = i02 * tx + i12 * ty + i22 * tz
    return (ox, oy, oz), (sx, sy, sz), det_c, det_a


@njit(cache=True, inline="always")
def mode_lever(s, e1, e2, q1, q2, sg):
    """Mode n's lever r = s_n - sigma = a_n + q_1 e_1 + q_2 e_2 - sigma (3-tuples; q [m])."""
    return (
        s[0] + q1 * e1[0] + q2 * e2[0] - sg[0],
        s[1] + q1 * e1[1] + q2 * e2[1] - sg[1],
        s[2] + q1 * e1[2] + q2 * e2[2] - sg[2],
    )


@njit(cache=True, inline="always")
def _mode_at(mp, p, md, d, qa, j, sg):
    """Mode n of the flat arrays of :func:`_coupled_core` (position at mp[p], directions at
    md[d], displacements at qa[j]): (q_1, q_2), e_1, e_2 and its lever (:func:`mode_lever`)."""
    q = (qa[j], qa[j + 1])
    e1 = (md[d], md[d + 1], md[d + 2])
    e2 = (md[d + 3], md[d + 4], md[d + 5])
    return q, e1, e2, mode_lever((mp[p], mp[p + 1], mp[p + 2]), e1, e2, q[0], q[1], sg)


@njit(cache=True, fastmath=_FAST, inline="always")
def _coupled_core(
    n_modes,
    mm,
    om,
    mp,
    op,
    md,
    od,
    mk,
    ok,
    mc,
    oc,
    rigid_mass,
    rc,
    orc,
    rj,
    orj,
    omega,
    moment,
    force,
    qa,
    oq,
    qda,
    oqd,
    wd_out,
    owd,
    qdd_out,
    oqdd,
):
    """The coupled solve on flat arrays with offsets (inlined into both entry points, so they
    share one arithmetic path): mode n's mass mm[om + n], position mp[op + 3n + a], direction j
    md[od + 6n + 3j + a], stiffness mk[ok + 2n + j], damping mc[oc + 2n + j]; rigid COM
    rc[orc + a], inertia rj[orj + 3a + b] (row-major); q_nj qa[oq + 2n + j], qdot_nj
    qda[oqd + 2n + j]. Writes omega_dot to wd_out[owd + a] and q_ddot to qdd_out[oqdd + 2n + j]
    (which holds the generalized forces b2 between the passes). ``omega``, ``moment`` and
    ``force`` are 3-tuples of floats: CPython passes 30 or more arguments as one built tuple,
    which numba's inliner does not take."""
    wx, wy, wz = omega
    mx, my, mz = moment
    fx, fy, fz = force
    # Pass 1: total mass, sum m a, sum m E q and sum m E qdot give sigma and sigma_dot.
    total = rigid_mass
    sax = say = saz = 0.0
    dqx = dqy = dqz = 0.0
    dvx = dvy = dvz = 0.0
    for n in range(n_modes):
        m = mm[om + n]
        total += m
        p = op + 3 * n
        d = od + 6 * n
        j = oq + 2 * n
        jd = oqd + 2 * n
        q1 = m * qa[j]
        q2 = m * qa[j + 1]
        v1 = m * qda[jd]
        v2 = m * qda[jd + 1]
        sax += m * mp[p]
        say += m * mp[p + 1]
        saz += m * mp[p + 2]
        dqx += q1 * md[d] + q2 * md[d + 3]
        dqy += q1 * md[d + 1] + q2 * md[d + 4]
        dqz += q1 * md[d + 2] + q2 * md[d + 5]
        dvx += v1 * md[d] + v2 * md[d + 3]
        dvy += v1 * md[d + 1] + v2 * md[d + 4]
        dvz += v1 * md[d + 2] + v2 * md[d + 5]
    inv_m = 1.0 / total
    sgx = (rigid_mass * rc[orc] + sax + dqx) * inv_m
    sgy = (rigid_mass * rc[orc + 1] + say + dqy) * inv_m
    sgz = (rigid_mass * rc[orc + 2] + saz + dqz) * inv_m
    sdx = dvx * inv_m
    sdy = dvy * inv_m
    sdz = dvz * inv_m
    ffx = fx * inv_m
    ffy = fy * inv_m
    ffz = fz * inv_m
    omega = (wx, wy, wz)
    sg = (sgx, sgy, sgz)
    sd = (sdx, sdy, sdz)
    ff = (ffx, ffy, ffz)
    # Pass 2, per mode: lever r = s - sigma and the mode's normal u = e_1 x e_2. Eliminating
    # q_ddot (E^T E = I) leaves a 6x6 system in (omega_dot, sigma_ddot) whose blocks, with
    # I - E E^T = u u^T, are A = J_rigid(sigma) + sum m w w^T (w = r x u), B = [S]x - sum m w u^T
    # (S = sum m r) and C = m_r I + sum m u u^T; the right-hand sides are r1 (moments) and
    # r2 = sum E b2 (forces).
    asum = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    bsum = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    csum = (rigid_mass, 0.0, 0.0, rigid_mass, 0.0, rigid_mass)
    s0 = s1 = s2 = 0.0
    hx = hy = hz = 0.0
    r1x = r1y = r1z = 0.0
    r2x = r2y = r2z = 0.0
    for n in range(n_modes):
        m = mm[om + n]
        p = op + 3 * n
        d = od + 6 * n
        j = oq + 2 * n
        jd = oqd + 2 * n
        q, e1, e2, r = _mode_at(mp, p, md, d, qa, j, sg)
        u = cross3(e1, e2)
        k = ok + 2 * n
        c = oc + 2 * n
        kq, cq = (mk[k], mk[k + 1]), (mc[c], mc[c + 1])
        w, dh, b2, eb, mr1 = mode_terms(
            m, q, (qda[jd], qda[jd + 1]), e1, e2, r, u, omega, sd, ff, kq, cq
        )
        g = (m * w[0], m * w[1], m * w[2])
        asum = add_sym(asum, g, w)
        bsum = sub_outer(bsum, g, u)
        csum = add_sym(csum, (m * u[0], m * u[1], m * u[2]), u)
        s0 += m * r[0]
        s1 += m * r[1]
        s2 += m * r[2]
        hx += dh[0]
        hy += dh[1]
        hz += dh[2]
        qdd_out[oqdd + 2 * n] = b2[0]
        qdd_out[oqdd + 2 * n + 1] = b2[1]
        r2x += eb[0]
        r2y += eb[1]
        r2z += eb[2]
        r1x -= mr1[0]
        r1y -= mr1[1]
        r1z -= mr1[2]
    rc_t = (rc[orc], rc[orc + 1], rc[orc + 2])
    rj_t = (rj[orj], rj[orj + 1], rj[orj + 2], rj[orj + 4], rj[orj + 5], rj[orj + 8])
    a, b, r1 = close_system(
        (rigid_mass, rc_t, rj_t, sg, omega),
        ((hx, hy, hz), asum, bsum, (s0, s1, s2), (dqx, dqy, dqz), inv_m),
        ((mx, my, mz), (fx, fy, fz), (r1x, r1y, r1z)),
    )
    (ox, oy, oz), (sx, sy, sz), det_c, det_a = solve_coupled(a, b, csum, r1, (r2x, r2y, r2z))
    # '<=' lets a NaN state through to NaN derivatives (the plant flags and freezes such a
    # vehicle); math.isfinite is not reliable under these fast-math flags.
    if det_c <= 0.0:
        raise ValueError("slosh mass matrix is singular (check rigid_mass and mode_mass)")
    if det_a <= 0.0:
        raise ValueError("slosh mass matrix is singular (check masses and inertia)")
    wd_out[owd] = ox
    wd_out[owd + 1] = oy
    wd_out[owd + 2] = oz
    for n in range(n_modes):
        p = op + 3 * n
        d = od + 6 * n
        j = oq + 2 * n
        _, e1, e2, r = _mode_at(mp, p, md, d, qa, j, sg)
        o = oqdd + 2 * n
        qdd_out[o], qdd_out[o + 1] = mode_qddot(
            (qdd_out[o], qdd_out[o + 1]), mm[om + n], e1, e2, r, (ox, oy, oz), (sx, sy, sz)
        )


@njit(cache=True, fastmath=_FAST)
def slosh_rhs_flat(
    W, n, rigid_mass, o_rigid, wx, wy, wz, mx, my, mz, fx, fy, fz, y, o_q, out, o_omega
):
    """The coupled kernel on flat arrays, for the plant's hot loop (no views, no scratch).

    Args:
        W: float64 (>= 14 n); ``W[0 : 14 n]`` holds the modes as :func:`pack_modes` arrays
            raveled one after the other (mode_mass (n), mode_pos_b (n, 3), mode_dir_b (n, 2, 3),
            mode_k (n, 2), mode_c (n, 2)), the layout of the mass table's slosh block;
            ``W[o_rigid : o_rigid + 3]`` the rigid part's COM [m] and ``W[o_rigid + 3 :
            o_rigid + 12]`` its inertia about that COM, row-major [kg m^2] (body frame).
        n: number of modes; rigid_mass [kg].
        wx, wy, wz: omega_b [rad/s]; mx, my, mz: external moment about sigma0 [N m];
            fx, fy, fz: total external non-gravitational force [N] (body frame).
        y: state vector with q (n, 2) raveled at ``y[o_q : o_q + 2 n]`` [m] and qdot right
            after it [m/s] (the plant's slosh states).
        out: derivative vector: omega_dot [rad/s^2] goes to ``out[o_omega : o_omega + 3]``,
            d(q)/dt = qdot to ``out[o_q : o_q + 2 n]`` and q_ddot [m/s^2] to
            ``out[o_q + 2 n : o_q + 4 n]``.
    """
    oqd = o_q + 2 * n
    for i in range(2 * n):
        out[o_q + i] = y[oqd + i]
    _coupled_core(
        n,
        W,
        0,
        W,
        n,
        W,
        4 * n,
        W,
        10 * n,
        W,
        12 * n,
        rigid_mass,
        W,
        o_rigid,
        W,
        o_rigid + 3,
        (wx, wy, wz),
        (mx, my, mz),
        (fx, fy, fz),
        y,
        o_q,
        y,
        oqd,
        out,
        o_omega,
        out,
        oqd,
    )


@njit(cache=True)
def slosh_energy(omega_b, force_ext_b, r_force_b, rigid, modes, q, qdot, parts_out):
    """Total energy [J]: kinetic about the COM + springs - F . (r_F - sigma) of the
    :class:`RigidPart` ``rigid`` and the :class:`ModeArrays` ``modes``.

    ``parts_out`` (3,) receives [kinetic, spring, field]. The field term is the potential of an
    inertially fixed force ``force_ext_b`` [N] applied at body point ``r_force_b`` [m]; pass a zero
    force for the purely mechanical energy.
    """
    r, v, sig, sigdot, j_sys, total = _kinematics(rigid, modes, q, qdot)
    mode_mass, mode_k = modes.mass, modes.k
    kin = 0.0
    for a in range(3):
        for b in range(3):
            kin += 0.5 * omega_b[a] * j_sys[a, b] * omega_b[b]
    tmp = np.empty(3)
    spring = 0.0
    for n in range(mode_mass.size):
        _cross(r[n], v[n], tmp)
        for a in range(3):
            kin += mode_mass[n] * (omega_b[a] * tmp[a] + 0.5 * v[n, a] * v[n, a])
        spring += 0.5 * (mode_k[n, 0] * q[n, 0] ** 2 + mode_k[n, 1] * q[n, 1] ** 2)
    for a in range(3):
        kin -= 0.5 * total * sigdot[a] * sigdot[a]
    field = 0.0
    for a in range(3):
        field -= force_ext_b[a] * (r_force_b[a] - sig[a])
    parts_out[0] = kin
    parts_out[1] = spring
    parts_out[2] = field
    return kin + spring + field


@njit(cache=True)
def slosh_angular_momentum(omega_b, rigid, modes, q, qdot, out_h):
    """Angular momentum about the system COM (3,) body frame [kg m^2/s] into ``out_h``
    (``rigid``: the :class:`RigidPart`; ``modes``: the :class:`ModeArrays`)."""
    r, v, _, _, j_sys, _ = _kinematics(rigid, modes, q, qdot)
    mode_mass = modes.mass
    tmp = np.empty(3)
    for a in range(3):
        out_h[a] = j_sys[a, 0] * omega_b[0] + j_sys[a, 1] * omega_b[1] + j_sys[a, 2] * omega_b[2]
    for n in range(mode_mass.size):
        _cross(r[n], v[n], tmp)
        for a in range(3):
            out_h[a] += mode_mass[n] * tmp[a]


@njit(cache=True)
def rigid_part(
    total_mass,
    total_com_b,
    total_inertia_b,
    mode_mass,
    mode_pos_b,
    out_com,
    out_inertia,
):
    """Removes the slosh point masses (at q = 0) from a vehicle's mass properties.

    Args:
        total_mass [kg], total_com_b (3,) [m], total_inertia_b (3, 3) about total_com_b
            [kg m^2]: the vehicle with every tank's liquid represented by its equivalent model
            (fixed masses + slosh masses at their attachment points; by eqs. 3.38-3.40 the same
            mass and COM as the liquid, and the inertia ``SloshModes.liquid_inertia``).
        mode_mass (n,), mode_pos_b (n, 3): slosh masses and attachment points.
        out_com (3,), out_inertia (3, 3): rigid-part COM and inertia about it.

    Returns:
        rigid mass [kg].
    """
    m_r = total_mass
    for n in range(mode_mass.size):
        m_r -= mode_mass[n]
    if m_r <= 0.0:
        raise ValueError("rigid_part: slosh masses must be smaller than total_mass")
    for a in range(3):
        s = total_mass * total_com_b[a]
        for n in range(mode_mass.size):
            s -= mode_mass[n] * mode_pos_b[n, a]
        out_com[a] = s / m_r
    for a in range(3):
        for b in range(3):
            out_inertia[a, b] = total_inertia_b[a, b]
    d = np.empty(3)
    for n in range(mode_mass.size):
        for a in range(3):
            d[a] = mode_pos_b[n, a] - total_com_b[a]
        _add_point_inertia(out_inertia, -mode_mass[n], d)
    for a in range(3):
        d[a] = out_com[a] - total_com_b[a]
    _add_point_inertia(out_inertia, -m_r, d)
    return m_r


def pack_modes(modes_list):
    """Concatenates ``SloshModes`` of several tanks into the kernels' arrays.

    Returns:
        :class:`ModeArrays` (mass (n,), pos_b (n, 3), dir_b (n, 2, 3), k (n, 2), c (n, 2)),
        float64, C-contiguous; empty arrays when ``modes_list`` is empty.
    """
    if not modes_list:
        return ModeArrays(
            np.zeros(0), np.zeros((0, 3)), np.zeros((0, 2, 3)), np.zeros((0, 2)), np.zeros((0, 2))
        )
    mass = np.ascontiguousarray(np.concatenate([m.mass for m in modes_list]))
    pos = np.ascontiguousarray(np.concatenate([m.position_b for m in modes_list]))
    dirs = np.ascontiguousarray(
        np.concatenate([np.repeat(m.directions_b[None], m.n_modes, axis=0) for m in modes_list])
    )
    k = np.ascontiguousarray(np.concatenate([m.spring_k for m in modes_list]))
    c = np.ascontiguousarray(np.concatenate([m.damping_c for m in modes_list]))
    return ModeArrays(mass, pos, dirs, k, c)
