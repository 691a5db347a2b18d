"""The ascent's translational equations (spaceplane_env.trajectory): closed forms (gravity,
the rocket equation), conservation (orbital energy and angular momentum with thrust and
aerodynamics off), and the tables against the models they sample (US76, the aerodynamic
database)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from spaceplane_env.atmosphere import us76
from spaceplane_env.trajectory import (
    Earth,
    TranslationalModel,
    atmosphere_table,
    eom,
    inertial,
    initial_state,
)

EARTH = Earth()


def _q(earth: Earth, j2: bool) -> np.ndarray:
    return TranslationalModel(earth=Earth(use_j2=j2), aero=False).q


@pytest.mark.parametrize("j2", [False, True])
def test_gravity_at_the_equator_and_the_pole(j2):
    """|g| = mu/R^2 (1 + 3/2 J2) on the equator and mu/R^2 (1 - 3 J2) at the pole."""
    q = _q(EARTH, j2)
    g = np.zeros(3)
    r = EARTH.radius_m
    g0 = EARTH.mu_m3ps2 / r**2
    k = EARTH.j2 if j2 else 0.0
    eom.gravity(np.array([0.0, r, 0.0]), q, g)
    np.testing.assert_allclose(g, [0.0, -g0 * (1 + 1.5 * k), 0.0], rtol=1e-14)
    eom.gravity(np.array([0.0, 0.0, r]), q, g)
    np.testing.assert_allclose(g, [0.0, 0.0, -g0 * (1 - 3.0 * k)], rtol=1e-14, atol=1e-14)


def test_velocity_gained_is_the_rocket_equations():
    """Gravity, aerodynamics and the Earth's rotation off, thrust along the velocity: the speed
    gained is c ln(m0 / m1), c = T / mdot (0.1 % asked; the integrator gives 1e-12)."""
    model = TranslationalModel(earth=Earth(omega_radps=0.0), gravity=False, aero=False)
    thrust, mdot = 2.4e6, 530.37
    model.set_inputs(alpha_rad=0.0, thrust_vac_n=thrust, mdot_kgps=mdot)
    y = initial_state(model.earth, 45e3, 1500.0, 0.1, mass_kg=193e3)
    v0 = np.linalg.norm(y[3:6])
    for _ in range(5000):  # 200 s at the env's 0.04 s step
        y = model.step(y, 0.04)
    gained = np.linalg.norm(y[3:6]) - v0
    expected = thrust / mdot * math.log(193e3 / y[6])
    assert y[6] == pytest.approx(193e3 - mdot * 200.0, rel=1e-12)
    assert gained == pytest.approx(expected, rel=1e-10)


def _energy(r, v, earth: Earth, j2: bool) -> float:
    rr = np.linalg.norm(r)
    u = -earth.mu_m3ps2 / rr
    if j2:
        s = r[2] / rr
        u += earth.mu_m3ps2 / rr * earth.j2 * (earth.radius_m / rr) ** 2 * 0.5 * (3 * s * s - 1)
    return 0.5 * float(v @ v) + u


@pytest.mark.parametrize("j2", [False, True])
def test_orbital_energy_and_angular_momentum_are_conserved(j2):
    """Thrust and aerodynamics off, the Earth rotating: over 250 s (the ascent's duration) the
    inertial energy (with the J2 potential) and angular momentum (its polar component with
    J2, whose field is symmetric about the axis) stay within 1e-9 relative."""
    earth = Earth(use_j2=j2)
    model = TranslationalModel(earth=earth, aero=False)
    y = initial_state(earth, 50e3, 3000.0, math.radians(10), math.radians(45), math.radians(30))
    r, v = inertial(y, 0.0, earth)
    e0, h0 = _energy(r, v, earth, j2), np.cross(r, v)
    worst_e = worst_h = 0.0
    for k in range(1, 6251):
        y = model.step(y, 0.04)
        if k % 250 == 0:
            r, v = inertial(y, 0.04 * k, earth)
            worst_e = max(worst_e, abs(_energy(r, v, earth, j2) / e0 - 1.0))
            h = np.cross(r, v)
            dh = abs(h[2] - h0[2]) if j2 else np.linalg.norm(h - h0)
            worst_h = max(worst_h, dh / np.linalg.norm(h0))
    assert worst_e < 1e-9 and worst_h < 1e-9
    assert np.linalg.norm(y[:3]) < np.linalg.norm(initial_state(earth, 50e3, 1.0, 0.0)[:3])  # fell


def test_a_circular_orbit_keeps_its_radius():
    """The inertial circular speed sqrt(mu / r), due east on the equator: the radius stays
    within 1e-9 over 250 s in the rotating frame's equations."""
    earth = EARTH
    model = TranslationalModel(earth=earth, aero=False)
    rr = earth.radius_m + 300e3
    v_rel = math.sqrt(earth.mu_m3ps2 / rr) - earth.omega_radps * rr
    y = initial_state(earth, 300e3, v_rel, 0.0)
    for _ in range(6250):
        y = model.step(y, 0.04)
    assert np.linalg.norm(y[:3]) == pytest.approx(rr, rel=1e-9)


def test_atmosphere_table_against_us76():
    tab = atmosphere_table()
    rng = np.random.default_rng(0)
    for h in rng.uniform(0.0, 100e3, 200):
        rho, p, a = eom._atmosphere(h, tab)
        ref = us76(h)
        assert rho == pytest.approx(ref.density, rel=2e-5)
        assert p == pytest.approx(ref.pressure, rel=2e-5)
        assert a == pytest.approx(ref.speed_of_sound, rel=1e-6)


def test_aero_table_against_the_database():
    from spaceplane_env.aero.database import AeroDatabase

    db = AeroDatabase.load()
    model = TranslationalModel()
    rng = np.random.default_rng(1)
    for mach, alpha in zip(rng.uniform(5, 20, 50), np.radians(rng.uniform(5, 25, 50)), strict=True):
        cl, cd = eom._coefficients(mach, alpha, model.aero_tab)
        c = db.coefficients(float(mach), float(alpha))
        assert cl == pytest.approx(c.CL, rel=0.01, abs=1e-3)
        assert cd == pytest.approx(c.CD, rel=0.01, abs=1e-3)


def test_flight_state_of_an_initial_state():
    model = TranslationalModel()
    y = initial_state(EARTH, 44.9e3, 1690.0, math.radians(3.0), math.radians(70), mass_kg=193e3)
    fs = model.flight_state(y)
    assert fs.altitude_m == pytest.approx(44.9e3, rel=1e-12)
    assert fs.speed_mps == pytest.approx(1690.0, rel=1e-12)
    assert fs.gamma_rad == pytest.approx(math.radians(3.0), rel=1e-12)
    assert fs.heading_rad == pytest.approx(math.radians(70), rel=1e-12)
    atm = us76(44.9e3)
    assert fs.mach == pytest.approx(1690.0 / atm.speed_of_sound, rel=1e-5)
    assert fs.qbar_pa == pytest.approx(0.5 * atm.density * 1690.0**2, rel=1e-4)


def test_bad_inputs_name_the_parameter():
    with pytest.raises(ValueError, match="radius_m must be a finite number > 0"):
        Earth(radius_m=-1.0)
    with pytest.raises(ValueError, match=r"j2 must be in \[0, 0.1\)"):
        Earth(j2=0.5)
    model = TranslationalModel()
    with pytest.raises(ValueError, match="alpha_rad must be finite"):
        model.set_inputs(alpha_rad=float("nan"))
    with pytest.raises(ValueError, match="mdot_kgps must be finite and >= 0"):
        model.set_inputs(alpha_rad=0.1, mdot_kgps=-1.0)
    with pytest.raises(ValueError, match="n_sub must be an int in"):
        TranslationalModel(n_sub=0)
    y = initial_state(EARTH, 50e3, 2000.0, 0.1, mass_kg=1e5)
    with pytest.raises(ValueError, match=r"y must be a finite state \(r, V, m\) of shape \(7,\)"):
        model.step(y[:6], 0.04)
    with pytest.raises(ValueError, match="a speed above 0"):
        model.step(np.concatenate([y[:3], [0.0, 0.0, 0.0], [1e5]]), 0.04)
    with pytest.raises(ValueError, match=r"dt_s must be in \(0, 10\] s"):
        model.step(y, float("nan"))
    with pytest.raises(ValueError, match="speed_mps must be a finite number > 0"):
        initial_state(EARTH, 50e3, float("nan"), 0.1)
    with pytest.raises(ValueError, match="gamma_rad and latitude_rad must be within"):
        initial_state(EARTH, 50e3, 2000.0, 2.0)


def test_the_guided_ascent_flies_the_design_points():
    """Closed-loop guidance from the Mach 5 design point: Mach 20 reached within 5 km of the
    design points' altitude at every integer Mach (the issue's bar), within the tanks' load,
    and the propellant used by each design point within 5 % of what the frozen design points
    assume (configs/vehicle_fssc12.yaml, derived by the energy method of mass.ascent with
    another drag table)."""
    from spaceplane_env.trajectory.ascent import fly_point_mass_ascent

    r = fly_point_mass_ascent()
    assert r.end == "mach" and r.success
    assert [rec.mach for rec in r.records] == [float(m) for m in range(6, 21)]
    assert r.max_altitude_residual_m < 5000.0
    assert r.propellant_used_kg < r.propellant_load_kg
    for rec in r.records:
        assert rec.propellant_used_kg == pytest.approx(rec.design_point_used_kg, rel=0.05)
    # the energy schedule reaches Mach 20 after 221.0 s
    assert 200.0 < r.duration_s < 240.0


def test_table_2_3_alpha_flown_open_loop_falls_below_the_profile():
    """Without the altitude correction the vehicle does not climb as the design points do:
    more than 10 km low at Mach 20 (why the guidance closes the loop, docs/ascent.md)."""
    from spaceplane_env.trajectory.ascent import fly_point_mass_ascent
    from spaceplane_env.trajectory.guidance import ProfileGuidance

    r = fly_point_mass_ascent(ProfileGuidance(closed_loop=False))
    assert r.end == "mach" and not r.success
    assert r.records[-1].altitude_m < r.records[-1].reference_altitude_m - 10e3


def test_the_ascent_starts_on_the_design_points_climb():
    from spaceplane_env.mission import design_point
    from spaceplane_env.trajectory.ascent import fly_point_mass_ascent, initial_flight_path_angle

    r = fly_point_mass_ascent(max_duration_s=0.04, keep_states=True)
    model = TranslationalModel()
    fs = model.flight_state(r.states[0])
    d5 = design_point(5.0)
    assert fs.mach == pytest.approx(5.0, rel=1e-4)
    assert fs.altitude_m == pytest.approx(d5.altitude_m, rel=1e-12)
    assert fs.gamma_rad == pytest.approx(initial_flight_path_angle(), rel=1e-9)
    assert math.degrees(fs.gamma_rad) == pytest.approx(7.9, abs=0.1)
    assert r.end == "time" and r.states.shape == (2, eom.N_Y)


def test_guidance_and_ascent_inputs_are_checked():
    from spaceplane_env.trajectory.ascent import fly_point_mass_ascent
    from spaceplane_env.trajectory.guidance import ProfileGuidance

    with pytest.raises(ValueError, match="alpha_min_deg and alpha_max_deg must satisfy"):
        ProfileGuidance(alpha_max_deg=50.0)
    with pytest.raises(ValueError, match="k_h_radpm must be finite and >= 0"):
        ProfileGuidance(k_h_radpm=-1.0)
    with pytest.raises(ValueError, match=r"mach_end must be in \(5, 20\]"):
        fly_point_mass_ascent(mach_end=25.0)
    with pytest.raises(ValueError, match=r"dt_s must be in \(0, 1\] s"):
        fly_point_mass_ascent(dt_s=0.0)
