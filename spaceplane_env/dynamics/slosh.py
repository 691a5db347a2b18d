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

import numpy as np
from numba import njit

# The fast-math flags of dynamics/equations.py (which imports this module, so the set is repeated
# here): no nnan / ninf, so NaN and inf propagate through the arithmetic; math.isfinite is
# nevertheless unreliable under them (it returned True for NaN), so the kernels do not use it.
_FAST = {"contract", "arcp", "nsz", "reassoc", "afn"}

__all__ = [
    "pack_modes",
    "rigid_part",
    "slosh_angular_momentum",
    "slosh_coupled_rhs",
    "slosh_energy",
    "slosh_rhs_flat",
    "system_com",
]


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
def system_com(rigid_mass, rigid_com_b, mode_mass, mode_pos_b, mode_dir_b, q, out_com):
    """System COM (3,) [m] into ``out_com``; returns the total mass [kg]."""
    total = rigid_mass
    for a in range(3):
        out_com[a] = rigid_mass * rigid_com_b[a]
    for n in range(mode_mass.size):
        total += mode_mass[n]
        for a in range(3):
            s = mode_pos_b[n, a] + q[n, 0] * mode_dir_b[n, 0, a] + q[n, 1] * mode_dir_b[n, 1, a]
            out_com[a] += mode_mass[n] * s
    for a in range(3):
        out_com[a] /= total
    return total


@njit(cache=True)
def _kinematics(
    rigid_mass,
    rigid_com_b,
    rigid_inertia_b,
    mode_mass,
    mode_pos_b,
    mode_dir_b,
    q,
    qdot,
    r,
    v,
    sig,
    sigdot,
    j_sys,
    rr,
):
    """Fills r (n,3) rel. COM, v (n,3) body-rel. velocities, sigma, sigma_dot, J_sys; returns M.

    ``rr`` (3,) is scratch."""
    n_modes = mode_mass.size
    total = system_com(rigid_mass, rigid_com_b, mode_mass, mode_pos_b, mode_dir_b, q, sig)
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
            j_sys[a, b] = rigid_inertia_b[a, b]
    for a in range(3):
        rr[a] = rigid_com_b[a] - sig[a]
    _add_point_inertia(j_sys, rigid_mass, rr)
    for n in range(n_modes):
        _add_point_inertia(j_sys, mode_mass[n], r[n])
    return total


@njit(cache=True, fastmath=_FAST)
def slosh_coupled_rhs(
    omega_b,
    moment_ext_b,
    force_ext_b,
    rigid_mass,
    rigid_com_b,
    rigid_inertia_b,
    mode_mass,
    mode_pos_b,
    mode_dir_b,
    mode_k,
    mode_c,
    q,
    qdot,
    omega_dot_out,
    qddot_out,
):
    """Angular acceleration (3,) [rad/s^2] and slosh accelerations (n, 2) [m/s^2] into the outs.

    See the module docstring for the arguments; ``moment_ext_b`` is about sigma0 (q = 0 COM).
    The (3 + 2n) system is solved in O(n) without forming it: eliminating q_ddot leaves a
    6x6 system in (omega_dot, sigma_ddot) whose blocks are sums of per-mode rank-1 terms
    (I - E_n E_n^T = u_n u_n^T, u_n the mode's normal); its Schur complement onto omega_dot is
    a 3x3 symmetric positive-definite solve (see :func:`_coupled_core`). No allocation; the
    plant's hot loop calls :func:`slosh_rhs_flat` (same arithmetic, flat arrays).
    """
    n = mode_mass.size
    # .flat indexes a C-contiguous array directly (and works for any layout); a reshape view
    # per argument would go through numba's reshape helper on every call.
    _coupled_core(
        n,
        mode_mass,
        0,
        mode_pos_b.flat,
        0,
        mode_dir_b.flat,
        0,
        mode_k.flat,
        0,
        mode_c.flat,
        0,
        rigid_mass,
        rigid_com_b,
        0,
        rigid_inertia_b.flat,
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
    sax = 0.0
    say = 0.0
    saz = 0.0
    dqx = 0.0
    dqy = 0.0
    dqz = 0.0
    dvx = 0.0
    dvy = 0.0
    dvz = 0.0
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
    # Pass 2, per mode: lever r = s - sigma and the mode's normal u = e_1 x e_2. Eliminating
    # q_ddot (E^T E = I) leaves a 6x6 system in (omega_dot, sigma_ddot) whose blocks, with
    # I - E E^T = u u^T, are A = J_rigid(sigma) + sum m w w^T (w = r x u), B = [S]x - sum m w u^T
    # (S = sum m r) and C = m_r I + sum m u u^T; the right-hand sides are r1 (moments) and
    # r2 = sum E b2 (forces).
    a00 = 0.0
    a01 = 0.0
    a02 = 0.0
    a11 = 0.0
    a12 = 0.0
    a22 = 0.0
    b00 = 0.0
    b01 = 0.0
    b02 = 0.0
    b10 = 0.0
    b11 = 0.0
    b12 = 0.0
    b20 = 0.0
    b21 = 0.0
    b22 = 0.0
    c00 = rigid_mass
    c01 = 0.0
    c02 = 0.0
    c11 = rigid_mass
    c12 = 0.0
    c22 = rigid_mass
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    hx = 0.0
    hy = 0.0
    hz = 0.0
    r1x = 0.0
    r1y = 0.0
    r1z = 0.0
    r2x = 0.0
    r2y = 0.0
    r2z = 0.0
    for n in range(n_modes):
        m = mm[om + n]
        p = op + 3 * n
        d = od + 6 * n
        j = oq + 2 * n
        jd = oqd + 2 * n
        q1 = qa[j]
        q2 = qa[j + 1]
        u1 = qda[jd]
        u2 = qda[jd + 1]
        e1x = md[d]
        e1y = md[d + 1]
        e1z = md[d + 2]
        e2x = md[d + 3]
        e2y = md[d + 4]
        e2z = md[d + 5]
        rx = mp[p] + q1 * e1x + q2 * e2x - sgx
        ry = mp[p + 1] + q1 * e1y + q2 * e2y - sgy
        rz = mp[p + 2] + q1 * e1z + q2 * e2z - sgz
        vx = u1 * e1x + u2 * e2x
        vy = u1 * e1y + u2 * e2y
        vz = u1 * e1z + u2 * e2z
        nx = e1y * e2z - e1z * e2y
        ny = e1z * e2x - e1x * e2z
        nz = e1x * e2y - e1y * e2x
        wvx = ry * nz - rz * ny
        wvy = rz * nx - rx * nz
        wvz = rx * ny - ry * nx
        gx = m * wvx
        gy = m * wvy
        gz = m * wvz
        a00 += gx * wvx
        a01 += gx * wvy
        a02 += gx * wvz
        a11 += gy * wvy
        a12 += gy * wvz
        a22 += gz * wvz
        b00 -= gx * nx
        b01 -= gx * ny
        b02 -= gx * nz
        b10 -= gy * nx
        b11 -= gy * ny
        b12 -= gy * nz
        b20 -= gz * nx
        b21 -= gz * ny
        b22 -= gz * nz
        mnx = m * nx
        mny = m * ny
        mnz = m * nz
        c00 += mnx * nx
        c01 += mnx * ny
        c02 += mnx * nz
        c11 += mny * ny
        c12 += mny * nz
        c22 += mnz * nz
        s0 += m * rx
        s1 += m * ry
        s2 += m * rz
        # p = omega x r; J_sys omega gains m r x p
        px = wy * rz - wz * ry
        py = wz * rx - wx * rz
        pz = wx * ry - wy * rx
        hx += m * (ry * pz - rz * py)
        hy += m * (rz * px - rx * pz)
        hz += m * (rx * py - ry * px)
        # acceleration of mass n in the COM frame: field f, Coriolis with the velocity relative
        # to the COM and centripetal, f / M + omega x (2 (v - sigma_dot) + p)
        tx = 2.0 * (vx - sdx) + px
        ty = 2.0 * (vy - sdy) + py
        tz = 2.0 * (vz - sdz) + pz
        ax = ffx + (wy * tz - wz * ty)
        ay = ffy + (wz * tx - wx * tz)
        az = ffz + (wx * ty - wy * tx)
        k = ok + 2 * n
        c = oc + 2 * n
        f1 = -mk[k] * q1 - mc[c] * u1 - m * (e1x * ax + e1y * ay + e1z * az)
        f2 = -mk[k + 1] * q2 - mc[c + 1] * u2 - m * (e2x * ax + e2y * ay + e2z * az)
        qdd_out[oqdd + 2 * n] = f1
        qdd_out[oqdd + 2 * n + 1] = f2
        ex = f1 * e1x + f2 * e2x
        ey = f1 * e1y + f2 * e2y
        ez = f1 * e1z + f2 * e2z
        r2x += ex
        r2y += ey
        r2z += ez
        # moment of the generalized forces and the Coriolis moment, r x (E b2 + 2 m omega x v)
        m2 = 2.0 * m
        ex += m2 * (wy * vz - wz * vy)
        ey += m2 * (wz * vx - wx * vz)
        ez += m2 * (wx * vy - wy * vx)
        r1x -= ry * ez - rz * ey
        r1y -= rz * ex - rx * ez
        r1z -= rx * ey - ry * ex
    # rigid part's inertia about the current COM
    dx = rc[orc] - sgx
    dy = rc[orc + 1] - sgy
    dz = rc[orc + 2] - sgz
    dd = dx * dx + dy * dy + dz * dz
    j00 = rj[orj] + rigid_mass * (dd - dx * dx)
    j01 = rj[orj + 1] - rigid_mass * dx * dy
    j02 = rj[orj + 2] - rigid_mass * dx * dz
    j11 = rj[orj + 4] + rigid_mass * (dd - dy * dy)
    j12 = rj[orj + 5] - rigid_mass * dy * dz
    j22 = rj[orj + 8] + rigid_mass * (dd - dz * dz)
    hx += j00 * wx + j01 * wy + j02 * wz
    hy += j01 * wx + j11 * wy + j12 * wz
    hz += j02 * wx + j12 * wy + j22 * wz
    a00 += j00
    a01 += j01
    a02 += j02
    a11 += j11
    a12 += j12
    a22 += j22
    b01 -= s2
    b02 += s1
    b10 += s2
    b12 -= s0
    b20 -= s1
    b21 += s0
    # external moment about the current COM (F's arm sigma0 - sigma = -sum m E q / M), less
    # the gyroscopic term omega x J_sys omega
    shx = -dqx * inv_m
    shy = -dqy * inv_m
    shz = -dqz * inv_m
    r1x += mx + (shy * fz - shz * fy) - (wy * hz - wz * hy)
    r1y += my + (shz * fx - shx * fz) - (wz * hx - wx * hz)
    r1z += mz + (shx * fy - shy * fx) - (wx * hy - wy * hx)
    # C^-1 (adjugate; C is symmetric positive definite)
    i00 = c11 * c22 - c12 * c12
    i01 = c02 * c12 - c01 * c22
    i02 = c01 * c12 - c02 * c11
    i11 = c00 * c22 - c02 * c02
    i12 = c01 * c02 - c00 * c12
    i22 = c00 * c11 - c01 * c01
    det_c = c00 * i00 + c01 * i01 + c02 * i02
    # '<=' lets a NaN state through to NaN derivatives (the plant flags and freezes such a
    # vehicle); math.isfinite is not reliable under these fast-math flags.
    if det_c <= 0.0:
        raise ValueError("slosh mass matrix is singular (check rigid_mass and mode_mass)")
    k = 1.0 / det_c
    i00 *= k
    i01 *= k
    i02 *= k
    i11 *= k
    i12 *= k
    i22 *= k
    # Schur complement onto omega_dot: (A - B C^-1 B^T) omega_dot = r1 - B C^-1 r2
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
    y00 = a11 * a22 - a12 * a12
    y01 = a02 * a12 - a01 * a22
    y02 = a01 * a12 - a02 * a11
    y11 = a00 * a22 - a02 * a02
    y12 = a01 * a02 - a00 * a12
    y22 = a00 * a11 - a01 * a01
    det_a = a00 * y00 + a01 * y01 + a02 * y02
    if det_a <= 0.0:
        raise ValueError("slosh mass matrix is singular (check masses and inertia)")
    k = 1.0 / det_a
    ox = (y00 * g0 + y01 * g1 + y02 * g2) * k
    oy = (y01 * g0 + y11 * g1 + y12 * g2) * k
    oz = (y02 * g0 + y12 * g1 + y22 * g2) * k
    wd_out[owd] = ox
    wd_out[owd + 1] = oy
    wd_out[owd + 2] = oz
    # sigma_ddot = C^-1 (r2 - B^T omega_dot); q_ddot = b2 / m + e . (sigma_ddot - omega_dot x r)
    tx = r2x - (b00 * ox + b10 * oy + b20 * oz)
    ty = r2y - (b01 * ox + b11 * oy + b21 * oz)
    tz = r2z - (b02 * ox + b12 * oy + b22 * oz)
    sx = i00 * tx + i01 * ty + i02 * tz
    sy = i01 * tx + i11 * ty + i12 * tz
    sz = i02 * tx + i12 * ty + i22 * tz
    for n in range(n_modes):
        p = op + 3 * n
        d = od + 6 * n
        j = oq + 2 * n
        q1 = qa[j]
        q2 = qa[j + 1]
        e1x = md[d]
        e1y = md[d + 1]
        e1z = md[d + 2]
        e2x = md[d + 3]
        e2y = md[d + 4]
        e2z = md[d + 5]
        rx = mp[p] + q1 * e1x + q2 * e2x - sgx
        ry = mp[p + 1] + q1 * e1y + q2 * e2y - sgy
        rz = mp[p + 2] + q1 * e1z + q2 * e2z - sgz
        px = sx - (oy * rz - oz * ry)
        py = sy - (oz * rx - ox * rz)
        pz = sz - (ox * ry - oy * rx)
        inv = 1.0 / mm[om + n]
        o = oqdd + 2 * n
        qdd_out[o] = qdd_out[o] * inv + (e1x * px + e1y * py + e1z * pz)
        qdd_out[o + 1] = qdd_out[o + 1] * inv + (e2x * px + e2y * py + e2z * pz)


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
def slosh_energy(
    omega_b,
    force_ext_b,
    r_force_b,
    rigid_mass,
    rigid_com_b,
    rigid_inertia_b,
    mode_mass,
    mode_pos_b,
    mode_dir_b,
    mode_k,
    q,
    qdot,
    parts_out,
):
    """Total energy [J]: kinetic about the COM + springs - F . (r_F - sigma).

    ``parts_out`` (3,) receives [kinetic, spring, field]. The field term is the potential of an
    inertially fixed force ``force_ext_b`` [N] applied at body point ``r_force_b`` [m]; pass a zero
    force for the purely mechanical energy.
    """
    n_modes = mode_mass.size
    r = np.empty((n_modes, 3))
    v = np.empty((n_modes, 3))
    sig = np.empty(3)
    sigdot = np.empty(3)
    j_sys = np.empty((3, 3))
    total = _kinematics(
        rigid_mass,
        rigid_com_b,
        rigid_inertia_b,
        mode_mass,
        mode_pos_b,
        mode_dir_b,
        q,
        qdot,
        r,
        v,
        sig,
        sigdot,
        j_sys,
        np.empty(3),
    )
    kin = 0.0
    for a in range(3):
        for b in range(3):
            kin += 0.5 * omega_b[a] * j_sys[a, b] * omega_b[b]
    tmp = np.empty(3)
    spring = 0.0
    for n in range(n_modes):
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
def slosh_angular_momentum(
    omega_b,
    rigid_mass,
    rigid_com_b,
    rigid_inertia_b,
    mode_mass,
    mode_pos_b,
    mode_dir_b,
    q,
    qdot,
    out_h,
):
    """Angular momentum about the system COM (3,) body frame [kg m^2/s] into ``out_h``."""
    n_modes = mode_mass.size
    r = np.empty((n_modes, 3))
    v = np.empty((n_modes, 3))
    sig = np.empty(3)
    sigdot = np.empty(3)
    j_sys = np.empty((3, 3))
    _kinematics(
        rigid_mass,
        rigid_com_b,
        rigid_inertia_b,
        mode_mass,
        mode_pos_b,
        mode_dir_b,
        q,
        qdot,
        r,
        v,
        sig,
        sigdot,
        j_sys,
        np.empty(3),
    )
    tmp = np.empty(3)
    for a in range(3):
        out_h[a] = j_sys[a, 0] * omega_b[0] + j_sys[a, 1] * omega_b[1] + j_sys[a, 2] * omega_b[2]
    for n in range(n_modes):
        _cross(r[n], v[n], tmp)
        for a in range(3):
            out_h[a] += mode_mass[n] * tmp[a]


@njit(cache=True)
def rigid_part(
    total_mass, total_com_b, total_inertia_b, mode_mass, mode_pos_b, out_com, out_inertia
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
        (mode_mass (n,), mode_pos_b (n, 3), mode_dir_b (n, 2, 3), mode_k (n, 2), mode_c (n, 2)),
        float64, C-contiguous; empty arrays when ``modes_list`` is empty.
    """
    if not modes_list:
        return (
            np.zeros(0),
            np.zeros((0, 3)),
            np.zeros((0, 2, 3)),
            np.zeros((0, 2)),
            np.zeros((0, 2)),
        )
    mass = np.ascontiguousarray(np.concatenate([m.mass for m in modes_list]))
    pos = np.ascontiguousarray(np.concatenate([m.position_b for m in modes_list]))
    dirs = np.ascontiguousarray(
        np.concatenate([np.repeat(m.directions_b[None], m.n_modes, axis=0) for m in modes_list])
    )
    k = np.ascontiguousarray(np.concatenate([m.spring_k for m in modes_list]))
    c = np.ascontiguousarray(np.concatenate([m.damping_c for m in modes_list]))
    return mass, pos, dirs, k, c
