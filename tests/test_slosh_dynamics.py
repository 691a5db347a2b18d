"""Coupled rigid-body + slosh dynamics: conservation, dissipation, spectra, thesis 7.3.5 / 9.3.3."""

import math
from dataclasses import dataclass

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from spaceplane_env.dynamics.slosh import (
    ModeArrays,
    RigidPart,
    pack_modes,
    rigid_part,
    slosh_angular_momentum,
    slosh_coupled_rhs,
    slosh_energy,
    slosh_rhs_flat,
    system_com,
)
from spaceplane_env.mass.slosh import slosh_modes
from tests.slosh_reference import coupled_mass_matrix, coupled_natural_frequencies, simulate_rk4


@dataclass(frozen=True)
class Tank:
    length: float
    radius: float
    density: float
    position: tuple


# Thesis Table 3.3 LO2 tank at configs/vehicle_fssc12.yaml's LO2-front position.
LO2 = Tank(5.2, 2.0, 1080.0, (-23.14, 0.0, 1.31))
FULL = LO2.density * math.pi * LO2.radius**2 * LO2.length
G0 = 9.80665

# Thesis Eq. 2.1 dry vehicle.
DRY_MASS = 30990.0
DRY_COM = np.array([-24.23, 0.0, 1.31])
DRY_INERTIA = np.diag([2.9104e5, 3.47965e6, 3.67326e6])

# Stand-in for the rest of the propellant at a design point (ASSUMPTION until the lead wires the
# vehicle mass model): a rigid lump of the remaining mass, radii of gyration 1.4 m / 2.8 m.
OTHER_COM = np.array([-20.0, 0.0, 1.31])
OTHER_GYRATION2 = np.array([2.0, 8.0, 8.0])

# Table 2.3 dynamic pressure per design Mach, for the aero normal force of the stand-in.
QBAR = {
    5: 3269.8,
    6: 1647.5,
    7: 1119.1,
    8: 819.2,
    9: 659.6,
    10: 574.8,
    11: 475.8,
    12: 388.3,
    13: 328.0,
    14: 278.7,
    15: 250.6,
    16: 224.6,
    17: 187.7,
    18: 152.7,
    19: 114.9,
    20: 84.1,
}


def assemble(modes, vehicle_mass):
    """Rigid part = dry + other propellant lump + the fixed liquid of ``modes``."""
    other = vehicle_mass - DRY_MASS - modes.liquid_mass
    parts = [
        (DRY_MASS, DRY_COM, DRY_INERTIA),
        (other, OTHER_COM, np.diag(other * OTHER_GYRATION2)),
        (modes.fixed_mass, np.array(modes.fixed_position_b), np.array(modes.fixed_inertia)),
    ]
    m = sum(p[0] for p in parts)
    c = sum(p[0] * p[1] for p in parts) / m
    j = np.zeros((3, 3))
    for mi, pi, ji in parts:
        d = pi - c
        j += ji + mi * (d @ d * np.eye(3) - np.outer(d, d))
    return m, c, j


class System:
    def __init__(self, modes, vehicle_mass=150000.0, rigid=None):
        self.modes = modes
        self.arrs = pack_modes([modes])
        self.n = self.arrs[0].size
        if rigid is None:
            rigid = assemble(modes, vehicle_mass)
        self.m_r, self.c_r, self.j_r = rigid
        self.rigid = RigidPart(self.m_r, self.c_r, self.j_r)
        self.total = self.m_r + float(self.arrs[0].sum())
        self.sig0 = np.empty(3)
        system_com(
            self.rigid,
            self.arrs,
            np.zeros((self.n, 2)),
            self.sig0,
        )

    def split(self, y):
        n = self.n
        return (
            y[:3],
            y[3 : 3 + 2 * n].reshape(n, 2).copy(),
            y[3 + 2 * n : 3 + 4 * n].reshape(n, 2).copy(),
            y[3 + 4 * n : 6 + 4 * n],
        )

    def ode(self, inertial_force, r_force=None):
        mm, pos, dirs, k, c = self.arrs
        wd = np.empty(3)
        qdd = np.empty((self.n, 2))
        arm = np.zeros(3) if r_force is None else np.asarray(r_force) - self.sig0

        def f(t, y):
            w, q, qd, fb = self.split(y)
            moment = np.cross(arm, fb)
            slosh_coupled_rhs(w, moment, fb, self.rigid, self.arrs, q, qd, wd, qdd)
            dfb = -np.cross(w, fb) if inertial_force else np.zeros(3)
            return np.concatenate([wd, qd.ravel(), qdd.ravel(), dfb])

        return f

    def energy(self, y, r_force=None):
        mm, pos, dirs, k, _ = self.arrs
        w, q, qd, fb = self.split(y)
        r_force = self.sig0 if r_force is None else np.asarray(r_force, dtype=float)
        return slosh_energy(w, fb, r_force, self.rigid, self.arrs, q, qd, np.empty(3))

    def momentum(self, y):
        mm, pos, dirs, _, _ = self.arrs
        w, q, qd, _ = self.split(y)
        h = np.empty(3)
        slosh_angular_momentum(w, self.rigid, self.arrs, q, qd, h)
        return h

    def y0(self, force_b, omega=(0.004, 0.01, -0.003), amp=0.05):
        q0 = amp * np.array([[1.0, 0.5], [0.3, -0.2], [0.1, 0.1]])[: self.n]
        return np.concatenate([omega, q0.ravel(), np.zeros(2 * self.n), force_b])

    def rk4(
        self,
        t_end,
        force_b,
        inertial,
        pulse=None,
        t1=0.0,
        sine=None,
        sine_w=0.0,
        y0=None,
        dt=0.01,
        r_force=None,
    ):
        mm, pos, dirs, k, c = self.arrs
        pulse = np.zeros(3) if pulse is None else pulse
        r_force = self.sig0 if r_force is None else np.asarray(r_force, dtype=float)
        sine = np.zeros(3) if sine is None else sine
        if y0 is None:
            w0, q0, qd0 = np.zeros(3), np.zeros((self.n, 2)), np.zeros((self.n, 2))
        else:
            w0, q0, qd0, _ = self.split(y0)
        return simulate_rk4(
            t_end,
            dt,
            np.array(w0),
            q0,
            qd0,
            np.asarray(force_b, float),
            inertial,
            r_force,
            np.zeros(3),
            np.asarray(pulse, float),
            0.0,
            t1,
            np.asarray(sine, float),
            sine_w,
            self.m_r,
            self.c_r,
            self.j_r,
            mm,
            pos,
            dirs,
            k,
            c,
        )


FIELDS = {
    "axial": np.array([15.0, 0.0, -1.5]),  # thrust-dominated ascent, slightly tilted by lift
    "transverse": np.array([0.0, 0.0, -G0]),  # the thesis's longitudinal-slosh case
}


@pytest.mark.parametrize("case", ["axial", "transverse"])
def test_energy_conserved_without_damping_100s(case):
    # Inertially fixed external force M f applied 2 m ahead of sigma0 along f, no pure moment,
    # no damping: slosh_energy (kinetic + springs + potential of the force) is a constant.
    modes = slosh_modes(LO2, 0.45 * FULL, FIELDS[case], damping=0.0)
    assert modes.case == case
    sys_ = System(modes)
    force = sys_.total * FIELDS[case]
    r_force = sys_.sig0 + 2.0 * modes.up_b
    y0 = sys_.y0(force)
    # The plant's kind of integrator: fixed step 0.01 s (RK4 here), 100 s.
    _, _, q, _, e = sys_.rk4(100.0, force, True, y0=y0, r_force=r_force)
    assert np.max(np.abs(e - e[0])) / abs(e[0]) < 1e-6
    # The slosh moved and exchanged energy with the rotation, and the motion stayed small.
    assert np.ptp(q[:, 0, 0]) > 0.05
    assert np.max(np.abs(q)) < 0.5
    # An independent adaptive integrator agrees (first 20 s).
    sol = solve_ivp(
        sys_.ode(True, r_force),
        (0.0, 20.0),
        y0,
        method="DOP853",
        rtol=1e-11,
        atol=1e-13,
        t_eval=np.linspace(0.0, 20.0, 201),
    )
    e_ivp = np.array([sys_.energy(y, r_force) for y in sol.y.T])
    assert np.max(np.abs(e_ivp - e[0])) / abs(e[0]) < 1e-6
    np.testing.assert_allclose(sol.y[3, -1], q[2000, 0, 0], atol=1e-6)


def test_force_through_nominal_com_is_a_saddle_yet_conservative():
    # Inertially fixed force through sigma0 (the thesis's eqs. 3.45-3.46 setting: a field fixed in
    # space, coupling -m g theta, no attitude stiffness): the slosh-shifted COM gives the force a
    # destabilising arm. Energy is still conserved; the motion diverges (cf. thesis 9.3.3).
    modes = slosh_modes(LO2, 0.45 * FULL, FIELDS["transverse"], damping=0.0)
    sys_ = System(modes)
    force = sys_.total * FIELDS["transverse"]
    f = sys_.ode(True)
    y_eq = np.concatenate([np.zeros(3 + 4 * sys_.n), force])
    size = y_eq.size
    jac = np.empty((size, size))
    for i in range(size):
        dy = np.zeros(size)
        dy[i] = 1e-6
        jac[:, i] = (f(0.0, y_eq + dy) - f(0.0, y_eq - dy)) / 2e-6
    assert np.max(np.linalg.eigvals(jac).real) > 0.05
    _, w, _, _, e = sys_.rk4(40.0, force, True, y0=sys_.y0(force, amp=0.001))
    assert np.ptp(e) / abs(e[0]) < 1e-6
    assert np.max(np.abs(w[-100:])) > 10.0 * np.max(np.abs(w[:100]))


def test_force_free_conserves_energy_and_angular_momentum():
    modes = slosh_modes(LO2, 0.3 * FULL, FIELDS["axial"], damping=0.0)
    sys_ = System(modes)
    y0 = sys_.y0(np.zeros(3), omega=(0.02, 0.03, -0.01))
    _, w, q, qd, e = sys_.rk4(60.0, np.zeros(3), False, y0=y0, dt=0.005)
    mm, pos, dirs = sys_.arrs[:3]
    h = np.empty((w.shape[0], 3))
    for i in range(w.shape[0]):
        slosh_angular_momentum(w[i], sys_.rigid, sys_.arrs, q[i], qd[i], h[i])
    h = np.linalg.norm(h, axis=1)
    assert np.ptp(e) / e[0] < 1e-8
    assert np.ptp(h) / h[0] < 1e-8


@pytest.mark.parametrize("case", ["axial", "transverse"])
@pytest.mark.parametrize("damping", [0.05, "eq3.41"])
def test_energy_never_increases_with_damping(case, damping):
    modes = slosh_modes(LO2, 0.45 * FULL, FIELDS[case], damping=damping)
    sys_ = System(modes)
    force = sys_.total * FIELDS[case]
    r_force = sys_.sig0 + 2.0 * modes.up_b
    _, _, _, _, e = sys_.rk4(40.0, force, True, y0=sys_.y0(force), r_force=r_force)
    assert np.all(np.diff(e) <= 1e-10 * abs(e[0]))
    assert e[-1] < e[0]
    if damping == 0.05:
        assert e[-1] < 0.5 * e[0]


def test_rigid_body_limit_is_euler():
    # n = 0 (slosh off): omega_dot = J^-1 (M - omega x J omega).
    j = np.array([[3.0e5, 0.0, -1.0e4], [0.0, 3.5e6, 0.0], [-1.0e4, 0.0, 3.7e6]])
    w = np.array([0.1, -0.2, 0.05])
    m = np.array([1.0e4, -2.0e4, 5.0e3])
    wd = np.empty(3)
    slosh_coupled_rhs(
        w,
        m,
        np.array([1.0e6, 0.0, 0.0]),
        RigidPart(1.0e5, DRY_COM, j),
        pack_modes([]),
        np.zeros((0, 2)),
        np.zeros((0, 2)),
        wd,
        np.zeros((0, 2)),
    )
    np.testing.assert_allclose(wd, np.linalg.solve(j, m - np.cross(w, j @ w)), rtol=1e-12)


def test_rhs_solves_the_dense_mass_matrix():
    # At rest with displaced springs and a pure moment, A(q) z = (M, -K q) exactly.
    modes = slosh_modes(LO2, 0.35 * FULL, FIELDS["axial"], n_modes=4)
    sys_ = System(modes)
    mm, pos, dirs, k, c = sys_.arrs
    rng = np.random.default_rng(5)
    q = 0.2 * rng.standard_normal((sys_.n, 2))
    moment = np.array([2.0e4, -5.0e4, 3.0e4])
    wd, qdd = np.empty(3), np.empty((sys_.n, 2))
    slosh_coupled_rhs(
        np.zeros(3),
        moment,
        np.zeros(3),
        sys_.rigid,
        sys_.arrs,
        q,
        np.zeros((sys_.n, 2)),
        wd,
        qdd,
    )
    a = coupled_mass_matrix(sys_.m_r, sys_.c_r, sys_.j_r, mm, pos, dirs, q)
    z = np.linalg.solve(a, np.concatenate([moment, -(k * q).ravel()]))
    np.testing.assert_allclose(wd, z[:3], rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(qdd.ravel(), z[3:], rtol=1e-10, atol=1e-12)
    assert np.all(np.linalg.eigvalsh(a) > 0.0)


def _reference_rhs(omega, moment, force, m_r, c_r, j_r, mm, pos, dirs, k, c, q, qd):
    """The equations of docs/slosh.md section 2 written out densely: the (3 + 2n) mass matrix
    of coupled_mass_matrix and the right-hand side term by term, solved with numpy."""
    n = mm.size
    a = coupled_mass_matrix(m_r, c_r, j_r, mm, pos, dirs, q)
    total = m_r + mm.sum()
    s = pos + np.einsum("nj,nja->na", q, dirs)
    sig = (m_r * c_r + mm @ s) / total
    sig0 = (m_r * c_r + mm @ pos) / total
    v = np.einsum("nj,nja->na", qd, dirs)
    sigdot = mm @ v / total
    r = s - sig
    j_sys = a[:3, :3]
    rhs_w = moment + np.cross(sig0 - sig, force) - np.cross(omega, j_sys @ omega)
    rhs_q = np.empty((n, 2))
    for i in range(n):
        rhs_w -= 2.0 * mm[i] * np.cross(r[i], np.cross(omega, v[i]))
        acc = (
            force / total
            + 2.0 * np.cross(omega, v[i] - sigdot)
            + np.cross(omega, np.cross(omega, r[i]))
        )
        rhs_q[i] = -k[i] * q[i] - c[i] * qd[i] - mm[i] * dirs[i] @ acc
    z = np.linalg.solve(a, np.concatenate([rhs_w, rhs_q.ravel()]))
    return z[:3], z[3:].reshape(n, 2)


def _random_case(rng):
    """Random tanks (1-3, 1-4 modes, any fill and field direction), rigid part and state."""
    tanks = []
    for _ in range(int(rng.integers(1, 4))):
        tank = Tank(
            rng.uniform(3.0, 8.0),
            rng.uniform(1.0, 2.5),
            1080.0,
            tuple(rng.uniform(-30.0, 0.0, 3) * [1.0, 0.1, 0.1]),
        )
        full = tank.density * math.pi * tank.radius**2 * tank.length
        tanks.append(
            slosh_modes(tank, rng.uniform(0.05, 0.95) * full, 10.0 * rng.normal(size=3), n_modes=4)
        )
    arrs = pack_modes(tanks)
    n = arrs[0].size
    m_r = rng.uniform(3.0e4, 2.0e5)
    c_r = rng.normal(size=3) * [5.0, 0.5, 0.5] - [20.0, 0.0, 0.0]
    g = rng.normal(size=(3, 3))
    j_r = np.diag([3.0e5, 4.0e6, 4.0e6]) * rng.uniform(0.5, 2.0) + 1.0e4 * (g @ g.T)
    state = (
        0.3 * rng.normal(size=3),
        1.0e5 * rng.normal(size=3),
        1.0e6 * rng.normal(size=3),
        0.2 * rng.normal(size=(n, 2)),
        0.5 * rng.normal(size=(n, 2)),
    )
    return (m_r, c_r, j_r, *arrs), state


def _rel_err(a, b):
    return np.max(np.abs(a - b)) / np.max(np.abs(b))


def test_rhs_matches_dense_reference_in_motion():
    # Rotating, sloshing, damped, forced: every term of the right-hand side and the structured
    # solve against the dense formulation, to round-off.
    rng = np.random.default_rng(11)
    for _ in range(40):
        (m_r, c_r, j_r, mm, pos, dirs, k, c), (w, m, f, q, qd) = _random_case(rng)
        wd_ref, qdd_ref = _reference_rhs(w, m, f, m_r, c_r, j_r, mm, pos, dirs, k, c, q, qd)
        wd, qdd = np.empty(3), np.empty_like(q)
        slosh_coupled_rhs(
            w, m, f, RigidPart(m_r, c_r, j_r), ModeArrays(mm, pos, dirs, k, c), q, qd, wd, qdd
        )
        assert _rel_err(wd, wd_ref) < 1e-12
        assert _rel_err(qdd, qdd_ref) < 1e-12


def test_flat_kernel_layout_and_agreement():
    # slosh_rhs_flat reads the modes from the mass table's slosh-block layout and the state
    # vector, writes only its slots, and gives the same numbers as slosh_coupled_rhs.
    rng = np.random.default_rng(12)
    for _ in range(20):
        (m_r, c_r, j_r, mm, pos, dirs, k, c), (w, m, f, q, qd) = _random_case(rng)
        n = mm.size
        wd, qdd = np.empty(3), np.empty_like(q)
        slosh_coupled_rhs(
            w, m, f, RigidPart(m_r, c_r, j_r), ModeArrays(mm, pos, dirs, k, c), q, qd, wd, qdd
        )
        o_rigid = 14 * n + 2
        W = np.full(o_rigid + 12 + 3, np.nan)
        W[: 14 * n] = np.concatenate([a.ravel() for a in (mm, pos, dirs, k, c)])
        W[o_rigid : o_rigid + 3] = c_r
        W[o_rigid + 3 : o_rigid + 12] = j_r.ravel()
        o_q = 7
        y = np.full(o_q + 4 * n + 2, np.nan)
        y[o_q : o_q + 2 * n] = q.ravel()
        y[o_q + 2 * n : o_q + 4 * n] = qd.ravel()
        out = np.full(y.size, -7.0)
        slosh_rhs_flat(W, n, m_r, o_rigid, *w, *m, *f, y, o_q, out, 1)
        np.testing.assert_allclose(out[1:4], wd, rtol=1e-14, atol=1e-14 * np.abs(wd).max())
        np.testing.assert_array_equal(out[o_q : o_q + 2 * n], qd.ravel())
        np.testing.assert_allclose(
            out[o_q + 2 * n : o_q + 4 * n],
            qdd.ravel(),
            rtol=1e-14,
            atol=1e-14 * np.abs(qdd).max(),
        )
        untouched = np.ones(out.size, bool)
        untouched[1:4] = False
        untouched[o_q : o_q + 4 * n] = False
        assert np.all(out[untouched] == -7.0)


def test_rhs_singular_mass_matrix_raises_and_nan_propagates():
    modes = slosh_modes(LO2, 0.35 * FULL, FIELDS["axial"])
    sys_ = System(modes)
    mm, pos, dirs, k, c = sys_.arrs
    n = sys_.n
    wd, qdd = np.empty(3), np.empty((n, 2))
    args = (np.zeros(3), np.zeros(3), np.zeros(3))
    # no rigid part and one tank: every mode has the same normal, the COM block is singular
    with pytest.raises(ValueError, match="singular"):
        slosh_coupled_rhs(
            *args,
            RigidPart(0.0, sys_.c_r, sys_.j_r),
            sys_.arrs,
            np.zeros((n, 2)),
            np.zeros((n, 2)),
            wd,
            qdd,
        )
    # a non-finite state gives non-finite derivatives (the plant flags and freezes the vehicle)
    q = np.zeros((n, 2))
    q[0, 0] = np.nan
    slosh_coupled_rhs(*args, sys_.rigid, sys_.arrs, q, np.zeros((n, 2)), wd, qdd)
    assert np.all(np.isnan(wd)) and np.all(np.isnan(qdd))


def test_rigid_part_round_trip():
    modes = slosh_modes(LO2, 0.2 * FULL, FIELDS["axial"])
    sys_ = System(modes)
    mm, pos = sys_.arrs[0], sys_.arrs[1]
    # Whole vehicle (q = 0) about sigma0 from the rigid part plus the point masses ...
    j_tot = coupled_mass_matrix(sys_.m_r, sys_.c_r, sys_.j_r, mm, pos, sys_.arrs[2])[:3, :3]
    com = np.empty(3)
    j_r = np.empty((3, 3))
    m_r = rigid_part(sys_.total, sys_.sig0, j_tot, mm, pos, com, j_r)
    # ... and back.
    assert m_r == pytest.approx(sys_.m_r, rel=1e-14)
    np.testing.assert_allclose(com, sys_.c_r, rtol=1e-13)
    np.testing.assert_allclose(j_r, sys_.j_r, rtol=1e-10, atol=1e-6)


def test_single_mode_coupled_frequency_closed_form():
    # One mass m on spring k along Z at arm d along X from the COM of a free body: eliminating
    # the pitch acceleration gives omega^2 = k / (m (1 - m/M) - (m d)^2 / J_yy).
    m, k, m_r = 2.0e4, 3.0e5, 1.3e5
    pos = np.array([[4.0, 0.0, 0.0]])
    rigid_com = np.array([-1.5, 0.0, 0.0])
    j_r = np.diag([3.0e5, 3.5e6, 3.6e6])
    dirs = np.array([[[0.0, 0.0, 1.0], [0.0, 1.0, 0.0]]])
    w = coupled_natural_frequencies(
        m_r, rigid_com, j_r, np.array([m]), pos, dirs, np.array([[k, k]])
    )
    total = m + m_r
    sig = (m_r * rigid_com + m * pos[0]) / total
    d = pos[0, 0] - sig[0]
    j_sys = j_r + m_r * np.diag([0.0, 1.0, 1.0]) * (rigid_com[0] - sig[0]) ** 2
    j_sys = j_sys + m * np.diag([0.0, 1.0, 1.0]) * d**2
    expect_z = math.sqrt(k / (m * (1.0 - m / total) - (m * d) ** 2 / j_sys[1, 1]))
    expect_y = math.sqrt(k / (m * (1.0 - m / total) - (m * d) ** 2 / j_sys[2, 2]))
    np.testing.assert_allclose(np.sort(w), np.sort([expect_z, expect_y]), rtol=1e-10)


def _spectral_peak(signal, dt, w_guess, window=0.06):
    """Peak angular frequency [rad/s] near w_guess of a Hann-windowed, zero-padded FFT."""
    x = (signal - signal.mean()) * np.hanning(signal.size)
    n_fft = 1 << 21
    spec = np.abs(np.fft.rfft(x, n_fft))
    w = 2.0 * np.pi * np.fft.rfftfreq(n_fft, dt)
    band = np.nonzero(np.abs(w - w_guess) < window * w_guess)[0]
    i = band[np.argmax(spec[band])]
    a, b, c = np.log(spec[i - 1 : i + 2])
    return w[i] + 0.5 * (a - c) / (a - 2 * b + c) * (w[1] - w[0])


@pytest.mark.parametrize("case", ["axial", "transverse"])
def test_free_response_spectrum_matches_natural_frequencies(case):
    modes = slosh_modes(LO2, 0.45 * FULL, FIELDS[case], damping=0.0)
    # (a) heavy vehicle: the tank barely moves, the spectrum shows SloshModes.omega.
    heavy = System(modes, rigid=(1.0e9, DRY_COM, np.diag([1.0e12, 1.0e12, 1.0e12])))
    y0 = heavy.y0(np.zeros(3), omega=(0.0, 0.0, 0.0), amp=0.01)
    t, _, q, _, _ = heavy.rk4(200.0, np.zeros(3), False, y0=y0)
    for n in range(3):
        for jd in range(2):
            peak = _spectral_peak(q[:, n, jd], 0.01, modes.omega[n, jd])
            assert peak == pytest.approx(modes.omega[n, jd], rel=0.01)
    # (b) the FSSC-12 stand-in: frequencies of the coupled, linearised system.
    real = System(modes)
    w_c = coupled_natural_frequencies(real.m_r, real.c_r, real.j_r, *real.arrs[:3], real.arrs[3])
    y0 = real.y0(np.zeros(3), omega=(0.0, 0.0, 0.0), amp=0.01)
    t, _, q, _, _ = real.rk4(200.0, np.zeros(3), False, y0=y0)
    signal = q[:, :, 0].sum(axis=1) + q[:, :, 1].sum(axis=1)
    lowest = _spectral_peak(signal, 0.01, w_c[0], window=0.03)
    assert lowest == pytest.approx(w_c[0], rel=0.01)
    # coupling with the rigid rotation shifts the first frequency visibly from the tank-fixed one
    assert abs(w_c[0] / modes.omega[0].min() - 1.0) > 0.01


def test_positive_axial_impulse_tank_forward_slosh_backward():
    # Thesis 7.3.5: for F_x > 0 the tank moves forward and the slosh masses backward relative
    # to it. Transverse (lift/gravity-like) field: the canal modes slosh along X.
    modes = slosh_modes(LO2, 0.45 * FULL, FIELDS["transverse"], damping=0.0)
    sys_ = System(modes)
    background = sys_.total * FIELDS["transverse"]
    t, _, q, _, _ = sys_.rk4(1.0, background, True, pulse=np.array([1000.0, 0.0, 0.0]), t1=0.1)
    mm, pos, dirs = sys_.arrs[:3]
    i = int(round(0.08 / 0.01))
    sig = np.empty(3)
    system_com(sys_.rigid, sys_.arrs, q[i], sig)
    x_com = 0.5 * 1000.0 / sys_.total * t[i] ** 2
    tank_dx = x_com - (sig[0] - sys_.sig0[0])
    assert tank_dx > 0.0
    assert np.all(q[1 : i + 1, :, 0] < 0.0)
    # in this field an axial push has no lateral component
    assert np.max(np.abs(q[:, :, 1])) < 1e-12


def test_axial_impulse_does_not_excite_axisymmetric_modes():
    modes = slosh_modes(LO2, 0.45 * FULL, np.array([15.0, 0.0, 0.0]), damping=0.0)
    sys_ = System(modes)
    force = sys_.total * np.array([15.0, 0.0, 0.0])
    _, w, q, _, _ = sys_.rk4(5.0, force, False, pulse=np.array([1000.0, 0.0, 0.0]), t1=0.01)
    assert np.max(np.abs(q)) < 1e-14 and np.max(np.abs(w)) < 1e-14


def design_point(mach):
    """FSSC-12 stand-in at a design Mach (ASSUMPTIONS: LO2 used in proportion to the tank
    volumes, linear from full at M5 to 102.9 t of LO2 used at M20 as in the mass config's
    design points, thrust 3 x 776.3 kN along X, normal aero force qbar S_ref 0.5 along -Z)."""
    used_ox = 102925.3 * (mach - 5) / 15.0
    used_front = used_ox * 65.35 / 121.5
    mass = 193000.0 - used_ox * (1.0 + 1.0 / 7.2)
    force = np.array([3 * 776.3e3, 0.0, -QBAR[mach] * 338.3 * 0.5])
    modes = slosh_modes(LO2, used_front, force / mass)
    return System(modes, vehicle_mass=mass), force


def _jacobian_eigs(sys_, force):
    mm, pos, dirs, k, c = sys_.arrs
    n = sys_.n
    size = 3 + 4 * n
    wd = np.empty(3)
    qdd = np.empty((n, 2))

    def f(x):
        w, q, qd = x[:3], x[3 : 3 + 2 * n].reshape(n, 2).copy(), x[3 + 2 * n :].reshape(n, 2)
        slosh_coupled_rhs(
            w.copy(),
            np.zeros(3),
            force,
            sys_.rigid,
            sys_.arrs,
            q,
            qd.copy(),
            wd,
            qdd,
        )
        return np.concatenate([wd, qd.ravel(), qdd.ravel()])

    jac = np.empty((size, size))
    for i in range(size):
        dx = np.zeros(size)
        dx[i] = 1e-7
        jac[:, i] = (f(dx) - f(-dx)) / 2e-7
    return np.linalg.eigvals(jac)


@pytest.mark.parametrize("mach", list(range(5, 21)))
def test_thesis_impulse_and_sine_stay_bounded(mach):
    # Thesis 9.3.3: 1000 N impulse and 10 N sine in x (here also in z, which excites the
    # axisymmetric modes directly), front LO2 tank, body-fixed thrust (a follower force), no
    # control, damping per eq. 3.41. The thesis's runs diverged; these must stay bounded.
    sys_, force = design_point(mach)
    eig = _jacobian_eigs(sys_, force)
    assert np.max(eig.real) <= 1e-6 * np.max(np.abs(eig))
    w1 = coupled_natural_frequencies(sys_.m_r, sys_.c_r, sys_.j_r, *sys_.arrs[:3], sys_.arrs[3])[0]
    for direction in (np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0])):
        _, w, q, _, _ = sys_.rk4(100.0, force, False, pulse=1000.0 * direction, t1=0.01)
        a = np.max(np.abs(q), axis=(1, 2))
        assert np.all(np.isfinite(a)) and a.max() < 1e-3
        assert a[-2000:].max() <= 1.01 * a[:2000].max()
        assert np.max(np.abs(w)) < 1e-5
        # resonant 10 N sine: at most linear growth (no instability)
        _, w, q, _, _ = sys_.rk4(100.0, force, False, sine=10.0 * direction, sine_w=w1)
        a = np.max(np.abs(q), axis=(1, 2))
        assert np.all(np.isfinite(a)) and a.max() < 1e-2
        assert a[5000:].max() <= 2.2 * a[:5000].max()
