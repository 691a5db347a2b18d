"""Classic controllers on the real plant: LQR verification, stability, settling, faults.

Plants come from ``Plant.from_config`` (the nominal configuration files); the controllers are
built from a nominal plant and fly a separate, possibly faulted, parameter row.
"""

import numpy as np
import pytest

from baselines.controllers import Measurement
from baselines.gains import cascade_gains, lqr_gains, ndi_gains, riccati_residual
from baselines.kinematics import attitude_matrix, attitude_matrix_inverse
from baselines.model import NominalModel
from baselines.simulate import (
    CONTROLLERS,
    SensorModel,
    accommodate,
    actuator_faults,
    make_controller,
    run_episode,
)
from spaceplane_env.dynamics.layout import E_SCALE, engine_slot
from spaceplane_env.dynamics.plant import Plant
from spaceplane_env.faults import apply_to_row, parse_fault

DEG = np.pi / 180.0
_PLANTS: dict = {}


def plant(mach):
    if mach not in _PLANTS:
        _PLANTS[mach] = Plant.from_config(float(mach))
    return _PLANTS[mach]


def fly(
    name,
    mach,
    axis="alpha",
    deg=1.0,
    faults=(),
    allocation="thesis",
    aware=False,
    sensor=None,
    duration_s=10.0,
):
    p = plant(mach)
    model = NominalModel(p, allocation)
    ctrl = make_controller(name, model)
    alloc = model.make_allocator(actuator_faults(faults) if aware else None)
    return run_episode(
        ctrl,
        alloc,
        p,
        axis=axis,
        command_rad=deg * DEG,
        faults=faults,
        sensor=sensor,
        duration_s=duration_s,
    )


def stable(res, step_deg=1.0):
    """Under control and at rest by the end: no loss of control, rates below 0.02 deg/s over
    the last 2 s and the commanded angle within 20 % of the step (the NDIs and LQRs have no
    integral action, so a model mismatch such as the propellant burnt during the run leaves a
    steady-state error)."""
    m = res.metrics
    tail = res.t_s >= res.t_s[-1] - 2.0
    rates_ok = np.all(np.abs(res.omega_radps[tail]) < 0.02 * DEG)
    err_ok = abs(m["steady_state_error"]) < 0.2 * abs(step_deg) * DEG
    return (not m["lost_control"]) and bool(rates_ok) and err_ok


def test_kinematics_match_the_plant():
    p = plant(15)
    x = p.initial_state()
    rng = np.random.default_rng(3)
    for _ in range(5):
        x[0:3] = x[0:3] + rng.uniform(-0.1, 0.1, 3)
        x[3:6] = rng.uniform(-0.05, 0.05, 3)
        dx = p.derivative(x, np.zeros(7))
        np.testing.assert_allclose(
            attitude_matrix(x[0:3]) @ x[3:6], dx[0:3], rtol=1e-12, atol=1e-15
        )
        np.testing.assert_allclose(attitude_matrix_inverse(x[0:3]) @ dx[0:3], x[3:6], atol=1e-14)


def test_pole_placement_closed_forms():
    g = ndi_gains(3.0, 1.0)
    # Critically damped: 2 % settling at w_n t = 5.8339 (root of (1 + s) e^-s = 0.02).
    wn = 5.833909 / 3.0
    np.testing.assert_allclose(g.kp, wn**2, rtol=1e-4)
    np.testing.assert_allclose(g.kd, 2 * wn, rtol=1e-4)
    c = cascade_gains(3.0, 4.0)
    # Cascade e'' + Kd e' + Kd Kp e = 0 with Kd = 4 Kp is the same critically damped loop.
    np.testing.assert_allclose(c.kd * c.kp, wn**2, rtol=1e-4)
    np.testing.assert_allclose(c.kd, 2 * wn, rtol=1e-4)
    with pytest.raises(ValueError, match="settling_time_s"):
        ndi_gains(-1.0)
    with pytest.raises(ValueError, match="time_scale_ratio"):
        cascade_gains(3.0, 0.5)


@pytest.mark.parametrize("name", ["lqr", "mf-lqr"])
def test_lqr_riccati_and_closed_loop_eigenvalues(name):
    model = NominalModel(plant(15))
    g = make_controller(name, model).gains
    assert riccati_residual(g.a, g.b, g.q, g.r, g.p) < 1e-8
    np.testing.assert_allclose(g.k, np.linalg.solve(g.r, g.b.T @ g.p), rtol=1e-10, atol=1e-12)
    eig = g.closed_loop_eigenvalues
    assert np.all(eig.real < 0.0)
    # Lyapunov: the optimal cost from x0 is x0' P x0; integrate the linear closed loop.
    acl = g.a - g.b @ g.k
    x0 = np.array([0.0, 0.0, 0.0, 1.0, 0.5, -0.5]) * DEG
    dt = 1e-3
    from scipy.linalg import expm

    phi = expm(acl * dt)
    x, cost = x0.copy(), 0.0
    for _ in range(int(60.0 / dt)):
        u = -g.k @ x
        c0 = x @ g.q @ x + u @ g.r @ u
        x = phi @ x
        u = -g.k @ x
        cost += 0.5 * dt * (c0 + x @ g.q @ x + u @ g.r @ u)
    assert cost == pytest.approx(x0 @ g.p @ x0, rel=1e-4)


@pytest.mark.parametrize("name", ["lqr", "mf-lqr"])
def test_lqr_on_the_plant_follows_its_linear_closed_loop(name):
    """A small alpha step on the real plant follows the sampled-data linear closed loop, whose
    eigenvalues are exp(lambda dt) of the continuous design's (up to the 0.04 s hold)."""
    from scipy.linalg import expm

    p = plant(15)
    model = NominalModel(p)
    ctrl = make_controller(name, model)
    g, dt = ctrl.gains, p.control_dt_s
    n = 6
    aug = np.zeros((n + 3, n + 3))
    aug[:n, :n], aug[:n, n:] = g.a, g.b
    e = expm(aug * dt)
    phi, gam = e[:n, :n], e[:n, n:]
    eig_d = np.linalg.eigvals(phi - gam @ g.k)
    eig_c = np.exp(g.closed_loop_eigenvalues * dt)
    assert np.max(np.abs(np.sort_complex(eig_d) - np.sort_complex(eig_c))) < 0.01
    step = 1.0 * DEG
    res = run_episode(
        ctrl, model.make_allocator(), p, axis="alpha", command_rad=step, duration_s=6.0
    )
    dx = np.zeros(n)
    dx[3] = -step
    pred = []
    for _ in range(res.t_s.size):
        pred.append(dx[3] + step)
        dx = (phi - gam @ g.k) @ dx
    y = res.theta_rad[:, 0] - res.theta_rad[0, 0]
    assert np.max(np.abs(y - np.array(pred))) < 0.05 * step


@pytest.mark.parametrize("name", CONTROLLERS)
@pytest.mark.parametrize("mach", [5, 12, 20])
def test_controllers_stable_alpha_and_bank(name, mach):
    for axis in ("alpha", "sigma"):
        r = fly(name, mach, axis)
        assert stable(r), (name, mach, axis, r.metrics)


def test_indi_settles_within_5_s_at_every_design_point():
    ts = []
    for mach in range(5, 21):
        m = fly("indi", mach).metrics
        assert m["success"], (mach, m)
        ts.append(m["settling_time"])
    assert max(ts) <= 5.0


@pytest.mark.slow
@pytest.mark.parametrize("name", CONTROLLERS)
def test_every_controller_stable_at_every_design_point(name):
    for mach in range(5, 21):
        for axis in ("alpha", "beta", "sigma"):
            r = fly(name, mach, axis)
            assert stable(r), (name, mach, axis, r.metrics)


def trim_attainable(mach, faults):
    """Can the faulted vehicle's remaining actuators hold the design trim at all?"""
    model = NominalModel(plant(mach), "roll-tvc")
    alloc = model.make_allocator(actuator_faults(faults))
    m_req = model.trim_moment_b(model.theta_nom)
    u = alloc.allocate_moment(m_req)
    got = alloc.achieved_moment_b(u)
    return bool(np.all(np.abs(got - m_req) < 1e-3 * model.moment_max_b)), got - m_req


@pytest.mark.parametrize("engine", [1, 2, 3])
def test_engine_out_and_stuck_at_zero_stay_under_control(engine):
    for fault in (parse_fault(f"stuck:{engine}:0:0"), parse_fault(f"out:{engine}")):
        ok, miss = trim_attainable(15, (fault,))
        if not ok:
            pytest.xfail(
                f"{fault.type} {engine}: the remaining engines cannot hold the trim within their "
                f"gimbal limits (moment short by {np.round(miss)} N m): engine layout of "
                "configs/vehicle_fssc12_actuators.yaml"
            )
        for axis in ("alpha", "beta", "sigma"):
            r = fly("indi", 15, axis, faults=(fault,))
            assert stable(r), (fault, axis, r.metrics)


def test_stuck_at_4_4_roll_capable_assignment():
    """Thesis 9.3.2: stuck at (4, 4) deg is lost with the thesis's assignment (roll by thrusters
    only). Holding the stuck engine, the fault-aware roll-capable assignment keeps every case
    whose trim the remaining engines can hold within their limits, and no assignment saves one
    they cannot (engine 3 at M15). With the shutdown the thesis proposes for such cases ("the
    engine could be turned off if the disturbing moment is too large to overcome"), every
    engine's case stays under control and meets the envelope in alpha, beta and bank."""
    p = plant(15)
    model = NominalModel(p, "roll-tvc")
    shut_any = False
    for engine in (1, 2, 3):
        fault = parse_fault(f"stuck:{engine}:4:4")
        _, miss = trim_attainable(15, (fault,))
        short = float(np.max(np.abs(miss) / model.moment_max_b))  # in moment fractions
        m = fly("indi", 15, "sigma", faults=(fault,), allocation="roll-tvc", aware=True).metrics
        if short < 5e-4:
            assert m["success"], (engine, short, m)
        elif short > 1e-2:
            assert m["lost_control"], (engine, short, m)
        thesis = fly("indi", 15, "sigma", faults=(fault,)).metrics
        assert not thesis["success"], (engine, thesis)
        acc = accommodate(model, (fault,), fault_aware=True)
        assert acc.shutdown in ((), (engine,))
        shut_any |= bool(acc.shutdown)
        if short > 1e-2:  # what cannot be held at all is shut down
            assert acc.shutdown == (engine,)
        ctrl = make_controller("indi", model)
        for axis in ("alpha", "beta", "sigma"):
            r = run_episode(
                ctrl,
                acc.allocator,
                p,
                axis=axis,
                faults=(fault,),
                shutdown=acc.shutdown,
                shutdown_delay_s=acc.shutdown_delay_s,
            )
            assert r.metrics["success"], (engine, axis, acc.shutdown, r.metrics)
    assert shut_any


def test_shutdown_cuts_the_engine_after_the_delay():
    """The commanded shutdown changes nothing before its time and then flies as an engine
    out; bad shutdown arguments are refused by name."""
    p = plant(15)
    model = NominalModel(p, "roll-tvc")
    ctrl = make_controller("indi", model)
    fault = parse_fault("stuck:3:4:4")
    kw = dict(axis="alpha", faults=(fault,), duration_s=2.0)
    held = run_episode(ctrl, model.make_allocator(actuator_faults([fault])), p, **kw)
    acc = accommodate(model, (fault,), fault_aware=True)
    assert acc.shutdown == (3,) and acc.plan.faults.out == (3,)
    shut = run_episode(ctrl, acc.allocator, p, shutdown=(3,), shutdown_delay_s=0.2, **kw)
    # the allocators differ from the first step, so compare the faulted rows' effect: with
    # the shutdown the engine-3 moment is gone after 0.2 s and the rates stay small
    assert np.nanmax(np.abs(shut.omega_radps)) < np.nanmax(np.abs(held.omega_radps))
    alloc_same = model.make_allocator(actuator_faults([fault]))
    late = run_episode(ctrl, alloc_same, p, shutdown=(3,), shutdown_delay_s=1.0, **kw)
    alloc_same.reset()
    k = int(round(1.0 / p.control_dt_s))
    np.testing.assert_array_equal(late.theta_rad[: k + 1], held.theta_rad[: k + 1])
    assert not np.array_equal(late.theta_rad[k + 2 : k + 10], held.theta_rad[k + 2 : k + 10])
    with pytest.raises(ValueError, match="shutdown engines"):
        run_episode(ctrl, alloc_same, p, shutdown=(4,), **kw)
    with pytest.raises(ValueError, match="shutdown_delay_s"):
        run_episode(ctrl, alloc_same, p, shutdown=(3,), shutdown_delay_s=-1.0, **kw)


@pytest.mark.parametrize("scale", [0.8, 1.2])
def test_thrust_deviation_20_percent(scale):
    m = fly("indi", 15, faults=(parse_fault(f"thrust:{scale}"),)).metrics
    assert m["success"], m


def test_thrust_fluctuation():
    for period in (0.1, 1.0, 10.0, 50.0):
        r = fly("indi", 15, faults=(parse_fault(f"fluct:0.2:{period}"),))
        assert not r.metrics["lost_control"] and r.metrics["settling_time"] < 10.0, period


def test_controller_never_sees_the_faulted_row():
    p = plant(15)
    before = p.params.copy()
    r = fly("ndi", 15, faults=(parse_fault("thrust:0.8"),))
    np.testing.assert_array_equal(p.params, before)
    assert not r.metrics["lost_control"]


def test_indi_sensor_options():
    clean = fly("indi", 15).metrics
    noisy = fly(
        "indi", 15, sensor=SensorModel(noise_std_radps2=0.01 * DEG, rng=np.random.default_rng(1))
    ).metrics
    assert noisy["success"]
    assert noisy["settling_time"] == pytest.approx(clean["settling_time"], abs=0.5)
    delayed = fly("indi", 15, sensor=SensorModel(delay_steps=1)).metrics
    assert not delayed["lost_control"]
    biased = fly("indi", 15, sensor=SensorModel(bias_radps2=np.array([0, 0.01, 0]) * DEG))
    assert not biased.metrics["lost_control"]
    with pytest.raises(ValueError, match="noise_std"):
        SensorModel(noise_std_radps2=-1.0)


def test_measurement_forms_and_errors():
    a = Measurement.from_any(np.arange(9.0) * 0.01)
    d = Measurement.from_any(
        {
            "alpha": 0.0,
            "beta": 0.01,
            "sigma": 0.02,
            "p": 0.03,
            "q": 0.04,
            "r": 0.05,
            "omega_dot": [0.06, 0.07, 0.08],
        }
    )
    np.testing.assert_allclose(a.theta_rad, d.theta_rad)
    np.testing.assert_allclose(a.omega_dot_radps2, d.omega_dot_radps2)
    with pytest.raises(ValueError, match="6 or 9"):
        Measurement.from_any(np.zeros(4))
    with pytest.raises(ValueError, match="non-finite"):
        Measurement.from_any(np.full(6, np.nan))
    ctrl = make_controller("indi", NominalModel(plant(15)))
    with pytest.raises(ValueError, match="omega_dot"):
        ctrl.command(np.zeros(6), np.zeros(3))
    with pytest.raises(ValueError, match="controller"):
        make_controller("pid", NominalModel(plant(15)))
    with pytest.raises(ValueError, match="fault"):
        parse_fault("engine-out:4")
    with pytest.raises(ValueError, match="dx_max"):
        lqr_gains(np.zeros((6, 6)), np.zeros((6, 3)), np.zeros(6), np.ones(3), decoupled=True)


def test_stuck_engine_with_another_engine_out_is_shut_down_and_flown():
    """Two faults at M15: engine 2 out and engine 1 stuck at (4, 4) deg. The fault-aware
    accommodation shuts engine 1 down too (one engine left) and the vehicle stays under control
    in a bank step."""
    p = plant(15)
    model = NominalModel(p, "roll-tvc")
    faults = (parse_fault("out:2"), parse_fault("stuck:1:4:4"))
    acc = accommodate(model, faults, fault_aware=True)
    assert acc.shutdown == (1,) and set(acc.plan.faults.out) == {1, 2}
    r = run_episode(
        make_controller("indi", model),
        acc.allocator,
        p,
        axis="sigma",
        faults=faults,
        shutdown=acc.shutdown,
        shutdown_delay_s=acc.shutdown_delay_s,
    )
    assert not r.metrics["lost_control"], r.metrics
    assert stable(r), r.metrics


def test_thrust_faults_compose_like_the_env_wrappers():
    """Thrust faults multiply the engine's present scale (as the env's ThrustDeviation does):
    an engine that is out stays out whichever order the faults come in, two deviations
    multiply, and a product beyond the plant's [0, 2] is refused with the engine named."""
    p = plant(15)
    row = p.params.copy()
    for f in (parse_fault("thrust:0.9"), parse_fault("engine-out:2"), parse_fault("thrust:1.1:3")):
        apply_to_row(row, f)
    other = p.params.copy()
    for f in (parse_fault("engine-out:2"), parse_fault("thrust:1.1:3"), parse_fault("thrust:0.9")):
        apply_to_row(other, f)
    np.testing.assert_array_equal(row, other)
    scales = [row[engine_slot(e, E_SCALE)] for e in (1, 2, 3)]
    np.testing.assert_allclose(scales, [0.9, 0.0, 0.99], rtol=1e-15)
    fresh = p.params.copy()
    apply_to_row(fresh, parse_fault("thrust:1.5"))
    with pytest.raises(ValueError, match="engine 1 multiply to a scale of 2.25"):
        apply_to_row(fresh, parse_fault("thrust:1.5"))
    with pytest.raises(ValueError, match="one parameter row"):
        apply_to_row(np.tile(p.params, (2, 1)), parse_fault("thrust:0.9"))


def test_fault_strings_take_the_replay_spellings_too():
    for a, b in (
        ("out:2", "engine-out:2"),
        ("fluct:0.1:1:3", "fluctuation:0.1:1:3"),
        ("stuck_nozzle:1:2:3", "stuck:1:2:3"),
        ("thrust_deviation:0.9", "thrust:0.9"),
    ):
        assert parse_fault(a) == parse_fault(b)
