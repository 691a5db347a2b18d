"""Reference simulators of the slosh equations that only the tests use.

A fixed-step RK4 of the free coupled rigid body + spring-mass system under prescribed loads
(:func:`simulate_rk4`), its mass matrix and natural frequencies: the tests compare the plant's
slosh kernel against these, and check conservation laws with them.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from spaceplane_env.dynamics.slosh import (
    ModeArrays,
    RigidPart,
    _cross,
    slosh_coupled_rhs,
    slosh_energy,
    system_com,
)


@njit(cache=True)
def _sim_deriv(
    t,
    w,
    q,
    qd,
    fb,
    moment_ext_b,
    arm_b,
    inertial,
    pulse_force_b,
    pulse_t0,
    pulse_t1,
    sine_force_b,
    sine_omega,
    rigid,
    modes,
    dw,
    dq,
    dqd,
    dfb,
):
    force = np.empty(3)
    on = 1.0 if (t >= pulse_t0 and t < pulse_t1) else 0.0
    s = np.sin(sine_omega * t)
    for a in range(3):
        force[a] = fb[a] + on * pulse_force_b[a] + s * sine_force_b[a]
    moment = np.empty(3)
    _cross(arm_b, fb, moment)
    for a in range(3):
        moment[a] += moment_ext_b[a]
    slosh_coupled_rhs(w, moment, force, rigid, modes, q, qd, dw, dqd)
    for n in range(modes.mass.size):
        dq[n, 0] = qd[n, 0]
        dq[n, 1] = qd[n, 1]
    if inertial:
        _cross(w, fb, dfb)
        for a in range(3):
            dfb[a] = -dfb[a]
    else:
        for a in range(3):
            dfb[a] = 0.0


@njit(cache=True)
def simulate_rk4(
    t_end,
    dt,
    omega0_b,
    q0,
    qdot0,
    background_force_b,
    background_inertial,
    r_force_b,
    moment_ext_b,
    pulse_force_b,
    pulse_t0,
    pulse_t1,
    sine_force_b,
    sine_omega,
    rigid_mass,
    rigid_com_b,
    rigid_inertia_b,
    mode_mass,
    mode_pos_b,
    mode_dir_b,
    mode_k,
    mode_c,
):
    """Reference fixed-step RK4 integration of the coupled system (tests, benchmarks).

    External force = background (body frame at t = 0; rotated as an inertially fixed vector when
    ``background_inertial``, else body-fixed) applied at body point ``r_force_b`` + a body-fixed
    pulse on [pulse_t0, pulse_t1) + ``sine_force_b`` sin(sine_omega t), the last two through
    sigma0 (no moment about it); plus the constant pure moment ``moment_ext_b``.

    Returns:
        (t (N+1,), omega_b (N+1, 3), q (N+1, n, 2), qdot (N+1, n, 2), energy (N+1,)) with the
        energy of ``slosh_energy`` for the background force applied at ``r_force_b``.
    """
    n_steps = int(round(t_end / dt))
    n_modes = mode_mass.size
    t_hist = np.empty(n_steps + 1)
    w_hist = np.empty((n_steps + 1, 3))
    q_hist = np.empty((n_steps + 1, n_modes, 2))
    qd_hist = np.empty((n_steps + 1, n_modes, 2))
    e_hist = np.empty(n_steps + 1)
    rigid = RigidPart(rigid_mass, rigid_com_b, rigid_inertia_b)
    modes = ModeArrays(mode_mass, mode_pos_b, mode_dir_b, mode_k, mode_c)
    sig0 = np.empty(3)
    system_com(rigid, modes, np.zeros((n_modes, 2)), sig0)
    w = omega0_b.copy()
    q = q0.copy()
    qd = qdot0.copy()
    fb = background_force_b.copy()
    arm = np.empty(3)
    for a in range(3):
        arm[a] = r_force_b[a] - sig0[a]
    kw = np.empty((4, 3))
    kq = np.empty((4, n_modes, 2))
    kqd = np.empty((4, n_modes, 2))
    kf = np.empty((4, 3))
    wt = np.empty(3)
    qt = np.empty((n_modes, 2))
    qdt = np.empty((n_modes, 2))
    ft = np.empty(3)
    parts = np.empty(3)
    c_stage = np.array([0.0, 0.5, 0.5, 1.0])
    b_stage = np.array([1.0, 2.0, 2.0, 1.0]) / 6.0
    for i in range(n_steps + 1):
        t = i * dt
        t_hist[i] = t
        w_hist[i] = w
        q_hist[i] = q
        qd_hist[i] = qd
        e_hist[i] = slosh_energy(w, fb, r_force_b, rigid, modes, q, qd, parts)
        if i == n_steps:
            break
        for st in range(4):
            if st == 0:
                wt[:] = w
                qt[:, :] = q
                qdt[:, :] = qd
                ft[:] = fb
            else:
                h = c_stage[st] * dt
                wt[:] = w + h * kw[st - 1]
                qt[:, :] = q + h * kq[st - 1]
                qdt[:, :] = qd + h * kqd[st - 1]
                ft[:] = fb + h * kf[st - 1]
            _sim_deriv(
                t + c_stage[st] * dt,
                wt,
                qt,
                qdt,
                ft,
                moment_ext_b,
                arm,
                background_inertial,
                pulse_force_b,
                pulse_t0,
                pulse_t1,
                sine_force_b,
                sine_omega,
                rigid,
                modes,
                kw[st],
                kq[st],
                kqd[st],
                kf[st],
            )
        for st in range(4):
            w += dt * b_stage[st] * kw[st]
            q += dt * b_stage[st] * kq[st]
            qd += dt * b_stage[st] * kqd[st]
            fb += dt * b_stage[st] * kf[st]
    return t_hist, w_hist, q_hist, qd_hist, e_hist


def coupled_mass_matrix(
    rigid_mass, rigid_com_b, rigid_inertia_b, mode_mass, mode_pos_b, mode_dir_b, q=None
):
    """Mass matrix (3 + 2n, 3 + 2n) of (omega_dot, q_ddot) at displacement q (default 0)."""
    mode_mass = np.asarray(mode_mass, dtype=np.float64)
    n = mode_mass.size
    dirs = np.asarray(mode_dir_b, dtype=np.float64)
    q = np.zeros((n, 2)) if q is None else np.asarray(q, dtype=np.float64)
    pos = np.asarray(mode_pos_b, dtype=np.float64) + np.einsum("nj,nja->na", q, dirs)
    total = rigid_mass + float(mode_mass.sum())
    sig = (rigid_mass * np.asarray(rigid_com_b) + mode_mass @ pos) / total
    j = np.array(rigid_inertia_b, dtype=np.float64)
    d = np.asarray(rigid_com_b) - sig
    j += rigid_mass * (d @ d * np.eye(3) - np.outer(d, d))
    a = np.zeros((3 + 2 * n, 3 + 2 * n))
    e = dirs.reshape(2 * n, 3)
    m2 = np.repeat(mode_mass, 2)
    for i in range(n):
        r = pos[i] - sig
        j += mode_mass[i] * (r @ r * np.eye(3) - np.outer(r, r))
        for jd in range(2):
            col = mode_mass[i] * np.cross(r, e[2 * i + jd])
            a[:3, 3 + 2 * i + jd] = col
            a[3 + 2 * i + jd, :3] = col
    a[:3, :3] = j
    a[3:, 3:] = np.diag(m2) - np.outer(m2, m2) / total * (e @ e.T)
    return a


def coupled_natural_frequencies(
    rigid_mass, rigid_com_b, rigid_inertia_b, mode_mass, mode_pos_b, mode_dir_b, mode_k
):
    """Undamped natural frequencies (2n,) [rad/s], ascending, of the force-free coupled system.

    Linearised about omega = 0, q = 0; the three rigid-rotation modes (zero frequency) are
    dropped. With a very heavy vehicle they tend to the tank-fixed ``SloshModes.omega``.
    """
    from scipy.linalg import eigh

    a = coupled_mass_matrix(
        rigid_mass, rigid_com_b, rigid_inertia_b, mode_mass, mode_pos_b, mode_dir_b
    )
    k = np.zeros_like(a)
    k[3:, 3:] = np.diag(np.asarray(mode_k, dtype=np.float64).ravel())
    w2 = eigh(k, a, eigvals_only=True)
    return np.sqrt(np.clip(np.sort(w2)[3:], 0.0, None))
