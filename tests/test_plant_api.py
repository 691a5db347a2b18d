"""Plant API, moments, actuators and fault hooks (closed-form and property checks)."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from spaceplane_env.dynamics import Plant, stack_plants
from spaceplane_env.dynamics import params as fault
from spaceplane_env.dynamics.layout import (
    A_FSPEC,
    A_STATUS,
    N_AUX,
    N_RIGID,
    P_USED_OX_MAX,
    X_ALPHA,
    X_BETA,
    X_GIMBAL,
    X_P,
    X_Q,
    X_R,
    X_TIME,
    X_USED_FUEL,
    X_USED_OX,
)
from tests.plant_helpers import COM, ENGINE_POS, J_FULL, MRP, make_plant

DEG = math.pi / 180.0


@pytest.fixture(scope="module")
def plant15():
    return Plant.from_config(15.0)


@pytest.fixture(scope="module")
def parts():
    return make_plant(J_FULL, thrust_n=7.8e5, mdot=176.8, aero_on=True, mass_update="stage")


def test_from_config_design_state(plant15):
    from spaceplane_env.mission import design_point

    dp = design_point(15.0)
    x = plant15.x_design
    assert plant15.n_x == N_RIGID == x.size
    assert x[X_ALPHA] == pytest.approx(dp.alpha_rad)
    assert x[X_USED_OX] > 0.0 and x[X_USED_FUEL] > 0.0
    assert plant15.control_dt_s == pytest.approx(0.04)
    x1 = plant15.step(x, np.zeros(7))
    assert x1[X_TIME] == pytest.approx(0.04)
    # the engines' mass flow empties the tanks at the O/F ratio
    d_ox, d_fu = x1[X_USED_OX] - x[X_USED_OX], x1[X_USED_FUEL] - x[X_USED_FUEL]
    assert d_ox / d_fu == pytest.approx(7.2, rel=1e-9)
    # specific force points forward (thrust) and is reported every step
    f = plant15.last_aux[A_FSPEC : A_FSPEC + 3]
    assert f[0] > 20.0 and abs(f[1]) < 1e-9
    J = plant15.inertia_b(x)
    np.testing.assert_allclose(J, J.T)
    assert np.all(np.linalg.eigvalsh(J) > 0)


def test_batch_equals_single_steps_bitwise(parts):
    n = 20
    rng = np.random.default_rng(1)
    X = np.tile(parts.x_design, (n, 1))
    X[:, X_ALPHA] += rng.normal(0, 0.02, n)
    X[:, X_P : X_R + 1] = rng.normal(0, 0.01, (n, 3))
    U = rng.uniform(-0.08, 0.08, (n, 7))
    U[:, 6] *= 1e6
    P = parts.batch_params(n)
    fault.set_thrust_scale(P[3], 2, 0.0)
    fault.set_stuck(P[4], 1, 0.05, -0.05)
    fault.set_thrust_fluctuation(P[5], 3, 0.2, 1.0, 0.5)
    fault.set_gimbal_dynamics(P[6], rate_limit_rps=0.2, lag_s=0.1)
    Xs, As = parts.step_batch(X, U, P, parallel=False)
    Xp, Ap = parts.step_batch(X, U, P, parallel=True)
    np.testing.assert_array_equal(Xs, Xp)
    np.testing.assert_array_equal(As, Ap)
    for b in range(n):
        np.testing.assert_array_equal(parts.step(X[b], U[b], params=P[b]), Xs[b])
    # the faulted rows really differ from the nominal ones
    Xn, _ = parts.step_batch(X, U)
    assert all(np.any(Xn[b] != Xs[b]) for b in (3, 4, 5, 6))
    assert np.all(As[:, A_STATUS] == 0) and As.shape == (n, N_AUX)
    # the outputs the caller gives are written in full: a smaller one is refused, not overrun
    with pytest.raises(ValueError, match=r"aux must be a C-contiguous float64 array"):
        parts.step_batch(X, U, P, aux=np.empty((n, N_AUX - 1)))
    with pytest.raises(ValueError, match=r"out must be"):
        parts.step_batch(X, U, P, out=np.empty((n - 1, X.shape[1])))


def test_batch_of_different_design_points(plant15):
    p6 = Plant.from_config(6.0)
    P, AT, MT, index = stack_plants([p6, plant15, p6])
    assert MT.shape[0] == 1 and np.all(index == 0)  # one mass table serves every design point
    X = np.stack([p6.x_design, plant15.x_design, p6.x_design])
    U = np.zeros((3, 7))
    Xb, _ = plant15.step_batch(X, U, P, AT=AT, MT=MT, MT_index=index)
    np.testing.assert_array_equal(Xb[0], p6.step(p6.x_design, U[0]))
    np.testing.assert_array_equal(Xb[1], plant15.step(plant15.x_design, U[1]))


def _manual_thrust(x_gimbal, thrust, com, scale=(1.0, 1.0, 1.0)):
    F = np.zeros(3)
    M = np.zeros(3)
    for i in range(3):
        eps, psi = x_gimbal[2 * i], x_gimbal[2 * i + 1]
        f = (
            thrust
            * scale[i]
            * np.array(
                [math.cos(psi) * math.cos(eps), math.sin(psi) * math.cos(eps), -math.sin(eps)]
            )
        )
        F += f
        M += np.cross(np.array(ENGINE_POS[i]) - np.array(COM), f)
    return F, M


def test_thrust_moment_exact_trigonometry(parts):
    u = np.array([4.0, -3.0, -2.5, 4.0, 1.0, 3.5, 0.0]) * DEG
    x = parts.x_design
    F, M = _manual_thrust(u[:6], 7.8e5, COM)
    np.testing.assert_allclose(parts.thrust_force_b(x, u), F, rtol=1e-13)
    np.testing.assert_allclose(parts.thrust_moment_b(x, u), M, rtol=1e-12, atol=1e-6)
    # differs measurably from the small-angle form of eq. 5.10
    small = np.zeros(3)
    for i in range(3):
        r = np.array(ENGINE_POS[i]) - np.array(COM)
        e, p = u[2 * i], u[2 * i + 1]
        small += 7.8e5 * np.array([-r[1] * e - r[2] * p, r[2] + r[0] * e, r[0] * p - r[1]])
    assert np.max(np.abs(small - M)) > 1e2
    # per-engine thrust scale
    Ms = parts.thrust_moment_b(x, u, thrust_scale=(1.0, 0.0, 0.5))
    np.testing.assert_allclose(Ms, _manual_thrust(u[:6], 7.8e5, COM, (1, 0, 0.5))[1], rtol=1e-12)


def test_aero_moment_about_com(parts):
    x = parts.x_design.copy()
    x[X_BETA] = 2.0 * DEG
    a, b = x[X_ALPHA], x[X_BETA]
    qs = 250.0 * 338.3
    cd = 0.05 + 0.3 * a + 0.9 * a * a
    cl = 1.6 * a
    cm = 0.01 - 0.08 * a
    cs = (-0.6 + 0.1 * a) * b
    c_roll = (-0.05 + 0.02 * a) * b
    c_yaw = (0.04 - 0.03 * a) * b
    fa = -qs * np.array([cd, cs, cl])
    cab = np.array(
        [
            [math.cos(b) * math.cos(a), math.sin(b), math.cos(b) * math.sin(a)],
            [-math.sin(b) * math.cos(a), math.cos(b), -math.sin(b) * math.sin(a)],
            [-math.sin(a), 0.0, math.cos(a)],
        ]
    )
    fb = cab.T @ fa
    np.testing.assert_allclose(parts.aero_force_b(x), fb, rtol=1e-12)
    m_mrp = qs * np.array([19.9 * c_roll, 23.0 * cm, 19.9 * c_yaw])
    m = m_mrp + np.cross(np.array(MRP) - np.array(COM), fb)
    np.testing.assert_allclose(parts.aero_moment_b(x), m, rtol=1e-11)
    # specific force is (thrust + aero) / mass
    u = np.zeros(7)
    f = (parts.thrust_force_b(x, u) + fb) / parts.mass(x)
    np.testing.assert_allclose(parts.specific_force_b(x, u), f, rtol=1e-12)


def test_gimbal_saturation_and_stuck(parts):
    u = np.array([10.0, -10.0, 2.0, 0.0, -1.0, 0.5, 0.0]) * DEG
    x1 = parts.step(parts.x_design, u)
    np.testing.assert_allclose(x1[X_GIMBAL : X_GIMBAL + 6], np.clip(u[:6], -4 * DEG, 4 * DEG))
    P = parts.params.copy()
    fault.set_stuck(P, 2, 4 * DEG, 4 * DEG)
    x1 = parts.step(parts.x_design, u, params=P)
    np.testing.assert_allclose(x1[X_GIMBAL + 2 : X_GIMBAL + 4], [4 * DEG, 4 * DEG])
    with pytest.raises(ValueError, match="gimbal limit"):
        fault.set_stuck(P, 2, 5 * DEG, 0.0)
    with pytest.raises(ValueError, match="engine"):
        fault.set_thrust_scale(P, 4, 0.0)


def test_rate_limit_and_lag_closed_form(parts):
    u = np.zeros(7)
    u[0] = 4 * DEG
    P = parts.params.copy()
    fault.set_gimbal_dynamics(P, rate_limit_rps=0.1)
    x1 = parts.step(parts.x_design, u, params=P)
    assert x1[X_GIMBAL] == pytest.approx(4 * 0.01 * 0.1, rel=1e-12)
    P = parts.params.copy()
    fault.set_gimbal_dynamics(P, lag_s=0.2)
    x = parts.x_design
    for k in range(1, 6):
        x = parts.step(x, u, params=P)
        assert x[X_GIMBAL] == pytest.approx(4 * DEG * (1 - math.exp(-0.04 * k / 0.2)), rel=1e-12)


def test_thrust_fluctuation_and_engine_out(parts):
    P = parts.params.copy()
    fault.set_thrust_fluctuation(P, 1, 0.2, 2.0, 0.3)
    x = parts.x_design.copy()
    for t in (0.0, 0.37, 1.1):
        x[X_TIME] = t
        dx = parts.derivative(x, np.zeros(7), params=P)
        k = 1.0 + 0.2 * math.sin(2 * math.pi * t / 2.0 + 0.3)
        assert dx[X_USED_OX] + dx[X_USED_FUEL] == pytest.approx(176.8 * (2.0 + k), rel=1e-12)
    P = parts.params.copy()
    fault.set_thrust_scale(P, 3, 0.0)
    dx = parts.derivative(parts.x_design, np.zeros(7), params=P)
    assert dx[X_USED_OX] + dx[X_USED_FUEL] == pytest.approx(2 * 176.8, rel=1e-12)
    # engine 3 out: the remaining asymmetric thrust yaws and rolls the vehicle
    assert dx[X_R] != 0.0


def test_apply_fault_interface(parts):
    n = 2
    fi = SimpleNamespace(
        n=n,
        thrust_scale=np.array([[1.0, 0.0, 1.0], [0.8, 1.0, 1.0]]),
        fluct_amplitude=np.array([[0.0, 0.0, 0.0], [0.2, 0.2, 0.2]]),
        fluct_period_s=np.ones((n, 3)),
        fluct_phase_rad=np.zeros((n, 3)),
        stuck=np.array([[False, False, True], [False, False, False]]),
        stuck_rad=np.full((n, 3, 2), 0.01),
        rate_limit_rps=np.array([math.inf, 0.5]),
        lag_s=np.array([0.0, 0.05]),
    )
    P = parts.batch_params(n)
    fault.apply_fault_interface(P, fi)
    X = np.tile(parts.x_design, (n, 1))
    U = np.zeros((n, 7))
    X1, _ = parts.step_batch(X, U, P)
    np.testing.assert_allclose(X1[0, X_GIMBAL + 4 : X_GIMBAL + 6], 0.01)
    P0 = parts.params.copy()
    fault.set_thrust_scale(P0, 2, 0.0)
    fault.set_stuck(P0, 3, 0.01, 0.01)
    np.testing.assert_array_equal(X1[0], parts.step(X[0], U[0], params=P0))


def test_control_effectiveness(parts):
    x = parts.x_design
    u = np.array([1.0, -0.5, 0.3, 0.2, -0.7, 0.1, 0.0]) * DEG
    ce = parts.control_effectiveness(x, u)
    h = 1e-7
    for j in range(6):
        up, um = u.copy(), u.copy()
        up[j] += h
        um[j] -= h
        fd = (parts.thrust_moment_b(x, up) - parts.thrust_moment_b(x, um)) / (2 * h)
        np.testing.assert_allclose(ce.jacobian[:, j], fd, rtol=0, atol=1e-6 * np.max(np.abs(fd)))
    assert ce.jacobian[0, 6] == 1.0
    rng = np.random.default_rng(3)
    for _ in range(50):
        ur = rng.uniform(-4 * DEG, 4 * DEG, 7)
        ur[6] = rng.uniform(-5e4, 5e4)
        m = parts.thrust_moment_b(x, ur) + np.array([ur[6], 0, 0])
        assert np.all(m <= ce.moment_max_b + 1.0) and np.all(m >= ce.moment_min_b - 1.0)
    assert np.all(ce.moment_limit_b > 0) and ce.rcs_roll_max_nm == 5.0e4
    # pitch authority ~ 3 T |x_arm| sin(4 deg)
    arm = abs(ENGINE_POS[0][0] - COM[0])
    assert ce.moment_limit_b[1] == pytest.approx(3 * 7.8e5 * arm * math.sin(4 * DEG), rel=0.05)


def test_linearize_kinematic_entries(parts):
    A, B = parts.linearize(parts.x_design, np.zeros(7))
    assert A[X_ALPHA, X_Q] == pytest.approx(1.0, rel=1e-8)
    a = parts.x_design[X_ALPHA]
    assert A[X_BETA, X_P] == pytest.approx(math.sin(a), rel=1e-8)
    assert A[X_BETA, X_R] == pytest.approx(-math.cos(a), rel=1e-8)
    ce = parts.control_effectiveness(parts.x_design, np.zeros(7))
    Jinv = np.linalg.inv(J_FULL)
    np.testing.assert_allclose(B[X_P : X_R + 1, :6], Jinv @ ce.jacobian[:, :6], rtol=1e-5)


def test_mass_update_modes_agree(plant15):
    """Holding COM and inertia per control step changes a 10 s trimmed run only slightly."""
    tr = plant15.trim()
    U = np.tile(tr.u, (250, 1))
    U[:25, 0] += 0.5 * DEG  # a pitch pulse
    runs = {}
    for mode in ("stage", "substep", "step"):
        p = Plant.from_config(15.0, mass_update=mode)
        runs[mode], _ = p.rollout(tr.x, U)
    motion = np.max(np.abs(runs["stage"][:, :3] - tr.x[:3]))
    assert motion > 0.05
    for mode in ("substep", "step"):
        err = np.max(np.abs(runs[mode][:, :3] - runs["stage"][:, :3]))
        assert err < 1e-3 * motion, (mode, err, motion)


def test_bad_inputs_are_named_not_computed(plant15):
    """Wrong shapes, non-finite commands or parameters and propellant outside the tanks raise
    ValueError naming the entry (before the kernel reads memory it does not own, or computes a
    negative mass); a state that leaves the valid set within a step is told apart from a bad
    input."""
    p = plant15
    x, u = p.initial_state(), p.trim().u
    cap = p.params[P_USED_OX_MAX]
    cases = [
        (lambda: p.rollout(x[:5], np.zeros((2, 7))), r"x0 must have shape \(15,\)"),
        (lambda: p.rollout(x, np.zeros((2, 5))), r"U must have shape \(n_steps, 7\)"),
        (lambda: p.rollout(x, np.full((2, 7), np.nan)), r"U\[0, 0\] must be finite"),
        (lambda: p.step(np.r_[x[:6], cap + 5e4, x[7:]], u), r"x\[6\] \(used_ox\) must be in"),
        (lambda: p.step(np.r_[x[:7], -10.0, x[8:]], u), r"x\[7\] \(used_fuel\) must be in"),
        (lambda: p.step(x, np.r_[u[:6], np.nan]), r"u\[6\] \(m_rcs_x\) must be finite"),
        (lambda: p.step(x, u, params=np.full(p.params.size, np.nan)), r"params\[0\] must be"),
        (lambda: p.step(np.r_[x[:1], 1.6, x[2:]], u), r"x\[1\] \(beta\) = 91.673 deg"),
        (lambda: p.step(np.r_[x[:5], 1e4, x[6:]], u), "beyond .* within the step"),
        (lambda: p.derivative(np.r_[np.nan, x[1:]], u), r"x\[0\] \(alpha\) must be finite"),
        (lambda: p.mass(np.r_[x[:6], np.inf, x[7:]]), r"x\[6\] \(used_ox\) must be finite"),
        (lambda: p.trim(xtol=1.0), r"xtol must be in \(0, 1e-3\]"),
        (lambda: p.trim(x=x[:5]), r"x must be a finite state of shape \(15,\)"),
        (
            lambda: p.step_batch(np.tile(x, (2, 1)), np.r_[[u], [np.r_[np.nan, u[1:]]]]),
            r"U\[1, 0\] \(eps_1\) must be finite",
        ),
        (
            lambda: p.step_batch(np.tile(np.r_[x[:7], 1e6, x[8:]], (3, 1)), np.tile(u, (3, 1))),
            r"x\[7\] \(used_fuel\) must be in .* \(row 0\)",
        ),
    ]
    for call, match in cases:
        with pytest.raises(ValueError, match=match):
            call()
    # a non-finite state row in a batch is still flagged and frozen, not raised
    X = np.tile(x, (2, 1))
    X[1, X_ALPHA] = np.nan
    out, aux = p.step_batch(X, np.tile(u, (2, 1)))
    assert aux[0, A_STATUS] == 0 and aux[1, A_STATUS] == 2


def test_engines_starve_without_tripping_the_propellant_check():
    """Run to an empty oxidizer tank through Plant.step: the used mass overshoots the capacity
    by less than one substep's flow and the following steps are still accepted."""
    p = Plant.from_config(20.0)
    x, u = p.initial_state(), p.trim().u
    cap = p.params[P_USED_OX_MAX]
    x[X_USED_OX] = cap - 30.0
    for _ in range(20):
        x = p.step(x, u)
    assert cap < x[X_USED_OX] < cap + 0.02 * 600.0
