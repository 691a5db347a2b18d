"""Actuator assignment: exact moments, limits, attainable set, saturation and faults.

The geometry here is a stated test vehicle (three engines 11.5 m aft of the COM, the upper one
2 m above it, the lower two 2.5 m out and 1.2 m below, 800 kN each, +-4 deg, 50 kN m roll
thrusters), close to the FSSC-12 layout; with ``through_com`` each engine's gimbal zero points
its thrust line through the COM. The closed forms hold for any geometry.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from spaceplane_env.allocation import (
    ActuatorFaults,
    EngineGeometry,
    RollTvcAllocator,
    ThesisAllocator,
    make_allocator,
    plan_shutdowns,
    trim_miss,
)

LIM = np.deg2rad(4.0)


R_COM_B = np.array([[-11.5, 0.0, -2.0], [-11.5, 2.5, 1.2], [-11.5, -2.5, 1.2]])


def geometry(rcs=5.0e4, eps0=0.0, through_com=False):
    eps0 = np.full(3, eps0)
    psi0 = np.zeros(3)
    if through_com:
        d = -R_COM_B / np.linalg.norm(R_COM_B, axis=1)[:, None]
        eps0 = -np.arcsin(d[:, 2])
        psi0 = np.arctan2(d[:, 1], d[:, 0])
    return EngineGeometry(
        r_com_b=R_COM_B,
        thrust_n=np.full(3, 8.0e5),
        eps0_rad=eps0,
        psi0_rad=psi0,
        eps_max_rad=np.full(3, LIM),
        psi_max_rad=np.full(3, LIM),
        rcs_max_nm=rcs,
    )


def test_moment_matches_eq_5_9_and_small_angle_eq_5_10():
    g = geometry()
    u = np.array([0.03, -0.02, 0.0, 0.0, 0.0, 0.0, 0.0])
    scale = np.array([1.0, 0.0, 0.0])
    m = g.moment_b(u, scale)
    x, y, z = g.r_com_b[0]
    f, e, p = g.thrust_n[0], u[0], u[1]
    eq59 = f * np.array(
        [
            -y * np.sin(e) - z * np.sin(p) * np.cos(e),
            z * np.cos(p) * np.cos(e) + x * np.sin(e),
            x * np.sin(p) * np.cos(e) - y * np.cos(p) * np.cos(e),
        ]
    )
    np.testing.assert_allclose(m, eq59, rtol=1e-12)
    small = np.array([1e-4, -2e-4, 0, 0, 0, 0, 0])
    eq510 = f * np.array([-y * 1e-4 - z * -2e-4, z + x * 1e-4, x * -2e-4 - y])
    np.testing.assert_allclose(g.moment_b(small, scale), eq510, rtol=1e-6, atol=1e-3)


@given(u=st.lists(st.floats(-0.07, 0.07), min_size=7, max_size=7))
@settings(max_examples=25, deadline=None)
def test_jacobian_matches_finite_differences(u):
    g = geometry(eps0=0.01)
    u = np.array(u)
    u[6] *= 1e5
    jac = g.jacobian(u)
    h = 1e-7
    for k in range(7):
        d = np.zeros(7)
        d[k] = h * (1e5 if k == 6 else 1.0)
        fd = (g.moment_b(u + d) - g.moment_b(u - d)) / (2 * d[k])
        np.testing.assert_allclose(jac[:, k], fd, rtol=1e-5, atol=1e-2)


@given(eta=st.lists(st.floats(-3.0, 3.0), min_size=3, max_size=3))
@settings(max_examples=40, deadline=None)
def test_limits_respected(eta):
    g = geometry()
    for alloc in (ThesisAllocator(g), RollTvcAllocator(g)):
        u = alloc(np.array(eta))
        assert np.all(u >= g.u_lower - 1e-12) and np.all(u <= g.u_upper + 1e-12)


@given(eta=st.lists(st.floats(-0.4, 0.4), min_size=3, max_size=3))
@settings(max_examples=30, deadline=None)
def test_roll_tvc_delivers_requests_inside_attainable_set(eta):
    g = geometry()
    alloc = RollTvcAllocator(g)
    eta = np.array(eta)
    u = alloc(eta)
    np.testing.assert_allclose(alloc.achieved_moment_b(u) / alloc.moment_max_b, eta, atol=2e-3)


@given(eta=st.lists(st.floats(-0.8, 0.8), min_size=3, max_size=3))
@settings(max_examples=30, deadline=None)
def test_thesis_assignment_pitch_yaw_exact_roll_by_thrusters(eta):
    g = geometry()
    alloc = ThesisAllocator(g)
    eta = np.array(eta)
    u = alloc(eta)
    # All engines at the same angles (eq. 5.11 applied to the summed moments).
    assert np.allclose(u[0:6:2], u[0]) and np.allclose(u[1:6:2], u[1])
    m = alloc.achieved_moment_b(u)
    m_cmd = eta * alloc.moment_max_b
    # Small-angle inversion: pitch and yaw within the cosine error of 4 deg (0.25 %).
    np.testing.assert_allclose(m[1:], m_cmd[1:], rtol=0.0, atol=3e-3 * alloc.moment_max_b[1])
    assert u[6] == pytest.approx(m_cmd[0])
    # The engines' roll moment is left over as a disturbance.
    engines_roll = m[0] - u[6]
    assert engines_roll == pytest.approx(g.moment_b(np.r_[u[:6], 0.0])[0])


def test_saturated_requests_degrade_gracefully():
    g = geometry()
    ra, ta = RollTvcAllocator(g), ThesisAllocator(g)
    w = 1.0 / ra.moment_max_b
    rng = np.random.default_rng(1)
    for _ in range(20):
        eta = rng.uniform(-1, 1, 3)
        m_cmd = eta * ra.moment_max_b
        ra.reset()
        u = ra(eta)
        res_lsq = np.linalg.norm(w * (ra.achieved_moment_b(u) - m_cmd))
        # No feasible point tried here does better: the thesis's answer, zero, random ones.
        for cand in [ta(eta), np.zeros(7)] + [rng.uniform(g.u_lower, g.u_upper) for _ in range(20)]:
            res = np.linalg.norm(w * (g.moment_b(cand) - m_cmd))
            assert res_lsq <= res + 2e-3


def test_through_com_gimbal_zero_gives_zero_moment():
    g = geometry(through_com=True)
    np.testing.assert_allclose(g.moment_b(np.zeros(7)), 0.0, atol=1e-6)


def test_engine_out_fault_aware():
    g = geometry(through_com=True)
    faults = ActuatorFaults(out=(2,))
    alloc = RollTvcAllocator(g, faults)
    eta = np.array([0.05, 0.3, -0.2])
    u = alloc(eta)
    m = g.moment_b(u, faults.thrust_scale())
    np.testing.assert_allclose(m / alloc.moment_max_b, eta, atol=2e-3)
    assert np.all(u[2:4] == 0.0)  # the dead engine is left alone
    t = ThesisAllocator(g, faults)
    ut = t(eta)
    mt = g.moment_b(ut, faults.thrust_scale())
    np.testing.assert_allclose(mt[1:] / t.moment_max_b[1:], eta[1:], atol=3e-3)


@pytest.mark.parametrize("engine", [1, 2, 3])
def test_stuck_at_4_4_roll_needs_the_engines(engine):
    """Thesis 9.3.2: a nozzle stuck at (+-4, +-4) deg makes a roll moment the thrusters cannot
    hold; the roll-capable assignment cancels most or all of it with the other engines'
    differential gimbal. Stuck at (0, 0) both assignments cancel it exactly."""
    g = geometry(rcs=2.0e4, through_com=True)
    for sign in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
        stuck = (sign[0] * LIM, sign[1] * LIM)
        faults = ActuatorFaults(stuck={engine: stuck})
        u_st = np.zeros(7)
        u_st[2 * (engine - 1) : 2 * engine] = stuck
        stuck_roll = g.moment_b(u_st, np.eye(3)[engine - 1])[0]
        assert abs(stuck_roll) > g.rcs_max_nm  # beyond the thrusters' authority
        ra, ta = RollTvcAllocator(g, faults), ThesisAllocator(g, faults)
        u, ut = ra(np.zeros(3)), ta(np.zeros(3))
        assert np.allclose(u[2 * (engine - 1) : 2 * engine], stuck)
        res = np.linalg.norm(g.moment_b(u) / ra.moment_max_b)
        res_thesis = np.linalg.norm(g.moment_b(ut) / ra.moment_max_b)
        assert res < 0.35 * res_thesis
        # The thesis's assignment leaves the roll moment beyond the thrusters uncancelled.
        assert abs(g.moment_b(ut)[0]) >= abs(stuck_roll) - g.rcs_max_nm - 0.05 * abs(stuck_roll)
    for alloc in (RollTvcAllocator, ThesisAllocator):
        a = alloc(g, ActuatorFaults(stuck={engine: (0.0, 0.0)}))
        u = a(np.array([0.0, 0.2, 0.1]))
        np.testing.assert_allclose(g.moment_b(u)[1:] / a.moment_max_b[1:], [0.2, 0.1], atol=3e-3)


def test_bad_input():
    g = geometry()
    with pytest.raises(ValueError, match="eta"):
        ThesisAllocator(g)(np.array([np.nan, 0, 0]))
    with pytest.raises(ValueError, match="engine"):
        ActuatorFaults(out=(4,))
    with pytest.raises(ValueError, match="allocation"):
        make_allocator("magic", g)
    with pytest.raises(ValueError, match="thrust_n"):
        EngineGeometry(
            g.r_com_b, -g.thrust_n, g.eps0_rad, g.psi0_rad, g.eps_max_rad, g.psi_max_rad, 1.0
        )


def test_trim_attainability_stuck_at_zero_and_unreachable_request():
    """Property: an engine stuck at its gimbal zero leaves the design trim attainable (the
    healthy engines at zero already hold it); a request beyond the healthy actuators' reach
    leaves a miss that no allocation removes, as large as the excess."""
    from types import SimpleNamespace

    from baselines.attainability import trim_miss_b

    g = geometry()
    m_zero = g.moment_b(np.zeros(7))
    model = SimpleNamespace(
        geometry=g,
        theta_nom=np.zeros(3),
        moment_max_b=g.moment_max_b(roll_tvc=True),
        trim_moment_b=lambda th: m_zero,
    )
    miss, u = trim_miss_b(model, 2, 0.0, 0.0)
    assert np.max(np.abs(miss)) < 1.0e-6 * np.max(model.moment_max_b)
    assert u[2] == 0.0 and u[3] == 0.0
    # ask for more pitch than all engines at their limits give: the miss is the excess
    far = m_zero + np.array([0.0, 3.0 * model.moment_max_b[1], 0.0])
    model.trim_moment_b = lambda th: far
    miss, u = trim_miss_b(model, 2, 0.0, 0.0)
    assert miss[1] < -model.moment_max_b[1]
    with pytest.raises(ValueError, match="engine"):
        trim_miss_b(model, 4, 0.0, 0.0)


def test_plan_shutdowns_keeps_what_can_be_held_and_shuts_what_cannot():
    """Closed forms on the test vehicle: a trim request the healthy actuators hold inside the
    margin keeps the stuck engine thrusting; one beyond their reach with it but within reach
    without it shuts it down, and the allocator is then told it is out. The miss is measured
    with the allocator's own attainable set (thesis: roll by the thrusters only)."""
    g = geometry(through_com=True)
    stuck = {1: (LIM, LIM)}
    faults = ActuatorFaults(stuck=stuck)
    u = np.zeros(7)
    u[0:2] = stuck[1]
    m_stuck = g.moment_b(u) - g.moment_b(np.zeros(7))  # the stuck engine's extra moment
    for alloc in ("roll-tvc", "thesis"):
        # the vehicle needs no control moment: zero-gimbal moment is the trim request
        m_req = g.moment_b(np.zeros(7))
        plan = plan_shutdowns(alloc, g, ActuatorFaults(stuck={1: (0.0, 0.0)}), m_req)
        assert plan.shutdown == () and plan.miss_keep[1] <= 1e-3
        assert plan.faults.stuck == {1: (0.0, 0.0)}
        # the stuck engine at (4, 4): its roll moment alone exceeds the 50 kN m thrusters
        assert abs(m_stuck[0]) > g.rcs_max_nm
        plan = plan_shutdowns(alloc, g, faults, m_req)
        if alloc == "thesis":  # roll by thrusters only: cannot be held, shut down
            assert plan.shutdown == (1,)
            assert plan.faults.out == (1,) and plan.faults.stuck == {}
            assert plan.miss_shutdown[1] < plan.miss_keep[1]
    # roll-capable: the decision follows the miss of the margin-narrowed allocator, and a wider
    # margin never makes the trim easier to hold
    m_req = g.moment_b(np.zeros(7))
    for e in (1, 2, 3):
        f = ActuatorFaults(stuck={e: (LIM, LIM)})
        last = -1.0
        for margin in (0.0, 0.1, 0.2, 0.5):
            plan = plan_shutdowns("roll-tvc", g, f, m_req, margin=margin)
            assert plan.miss_keep[e] >= last - 1e-9
            last = plan.miss_keep[e]
            assert (plan.shutdown == ()) == (plan.miss_keep[e] <= 1e-3)
            if plan.shutdown:
                assert plan.miss_shutdown[e] < plan.miss_keep[e]
    # engine 1's trim is held only near the limits: kept at margin 0, shut down at 0.1
    f1 = ActuatorFaults(stuck={1: (LIM, LIM)})
    assert plan_shutdowns("roll-tvc", g, f1, m_req, margin=0.0).shutdown == ()
    assert plan_shutdowns("roll-tvc", g, f1, m_req, margin=0.1).shutdown == (1,)
    ra = make_allocator("roll-tvc", g, f1)
    with pytest.raises(ValueError, match="margin"):
        plan_shutdowns("roll-tvc", g, faults, np.zeros(3), margin=1.0)
    with pytest.raises(ValueError, match="m_trim_b"):
        plan_shutdowns("roll-tvc", g, faults, np.array([np.nan, 0.0, 0.0]))
    with pytest.raises(ValueError, match="calls"):
        trim_miss(ra, np.zeros(3), calls=0)
