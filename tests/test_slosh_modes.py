"""Slosh equivalent mechanical model: closed forms, published values, equivalence, API."""

import math
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.special import jnp_zeros

from spaceplane_env.mass.slosh import (
    J1_PRIME_ZEROS,
    axial_mode_params,
    canal_inertia_factor,
    canal_mode_params,
    slosh_damping_ratio,
    slosh_modes,
)


@dataclass(frozen=True)
class Tank:
    length: float
    radius: float
    density: float
    position: tuple


# Thesis Table 3.3 (one FSSC-12 LO2 tank); position as configs/vehicle_fssc12.yaml's LO2-front.
LO2 = Tank(5.2, 2.0, 1080.0, (-23.14, 0.0, 1.31))
FULL = LO2.density * math.pi * LO2.radius**2 * LO2.length
G0 = 9.80665


def test_lo2_tank_liquid_mass_matches_table_3_3():
    # Table 3.3: 70,573 kg (volume 65.35 m^3 rounded).
    assert FULL == pytest.approx(70573.0, rel=1e-4)
    modes = slosh_modes(LO2, 0.0, (16.0, 0.0, 0.0))
    assert modes.liquid_mass == pytest.approx(FULL, rel=1e-14)


def test_rectangular_tank_reference_values():
    # ../shared/data/reference_values.md: h/L = 0.5 -> omega_1^2 L/g = 2.88132,
    # m_1/m_F = 0.47327, h_1 = -0.335 h (quoted to 6, 5 and 3 significant digits).
    length, h, m_f = 3.0, 1.5, 1000.0
    out = np.empty((3, 4))
    canal_mode_params(length, h, m_f, G0, 3, out)
    assert out[0, 2] ** 2 * length / G0 == pytest.approx(2.88132, abs=6e-6)
    assert out[0, 0] / m_f == pytest.approx(0.47327, abs=6e-6)
    assert out[0, 1] / h == pytest.approx(-0.335, abs=6e-4)


def test_canal_spring_constant_is_m_omega_squared_and_eq_3_43e_for_mode_1():
    length, h, m_f, f = 5.2, 1.7, 3.0e4, 12.0
    out = np.empty((3, 4))
    canal_mode_params(length, h, m_f, f, 3, out)
    np.testing.assert_allclose(out[:, 3], out[:, 0] * out[:, 2] ** 2, rtol=1e-14)
    # Eq. 3.43e (mode 1, where its printed (2n-1) and the consistent (2n-1)^2 agree).
    k1 = 8.0 * math.tanh(math.pi * h / length) ** 2 / math.pi**2 * m_f * f / h
    assert out[0, 3] == pytest.approx(k1, rel=1e-13)
    # Eq. 3.43b for all three modes.
    for n in range(3):
        x = (2 * n + 1) * math.pi * h / (2 * length)
        assert out[n, 1] / h == pytest.approx(0.5 - math.tanh(x) / x, rel=1e-13)


def test_j1_prime_zeros():
    np.testing.assert_allclose(J1_PRIME_ZEROS, jnp_zeros(1, J1_PRIME_ZEROS.size), rtol=1e-14)
    np.testing.assert_allclose(J1_PRIME_ZEROS[:3], [1.8412, 5.3314, 8.5363], atol=6e-5)


@pytest.mark.parametrize("fill", [0.1, 0.5, 0.9])
def test_upright_cylinder_matches_sp106_closed_forms(fill):
    # Specific force along the tank axis: liquid is an upright cylinder of height fill * L.
    f = np.array([14.0, 0.0, 0.0])
    modes = slosh_modes(LO2, (1.0 - fill) * FULL, f, n_modes=3)
    assert modes.case == "axial"
    r, h, m_f, g = LO2.radius, fill * LO2.length, fill * FULL, 14.0
    assert modes.liquid_height == pytest.approx(h, rel=1e-13)
    xi = jnp_zeros(1, 3)
    th = np.tanh(xi * h / r)
    np.testing.assert_allclose(modes.omega[:, 0], np.sqrt(g / r * xi * th), rtol=1e-13)
    np.testing.assert_allclose(modes.omega[:, 1], modes.omega[:, 0], rtol=0)
    np.testing.assert_allclose(
        modes.mass, m_f * 2.0 * r * th / (xi * (xi**2 - 1.0) * h), rtol=1e-13
    )
    np.testing.assert_allclose(
        modes.height, h / 2.0 - 2.0 * r / xi * np.tanh(xi * h / (2.0 * r)), rtol=1e-12
    )
    np.testing.assert_allclose(modes.spring_k[:, 0], modes.mass * modes.omega[:, 0] ** 2)
    # Liquid sits on the aft cap (f forward); COM h/2 ahead of it; attachments along +X.
    aft = LO2.position[0] - LO2.length / 2.0
    assert modes.liquid_com_b[0] == pytest.approx(aft + h / 2.0, rel=1e-13)
    np.testing.assert_allclose(modes.position_b[:, 0], modes.liquid_com_b[0] + modes.height)
    np.testing.assert_allclose(modes.up_b, [1.0, 0.0, 0.0])


def test_axial_kernel_matches_python_api():
    out = np.empty((3, 4))
    m0, h0 = axial_mode_params(2.0, 2.3, 4.0e4, 15.0, 3, out)
    assert m0 == pytest.approx(4.0e4 - out[:, 0].sum(), rel=1e-14)
    assert m0 * h0 + out[:, 0] @ out[:, 1] == pytest.approx(0.0, abs=1e-9)
    with pytest.raises(ValueError):
        axial_mode_params(2.0, 2.3, 4.0e4, 0.0, 3, out)


def test_restoring_acceleration_is_the_specific_force_not_g():
    a = slosh_modes(LO2, 0.4 * FULL, (4.0, 0.0, 0.0))
    b = slosh_modes(LO2, 0.4 * FULL, (16.0, 0.0, 0.0))
    np.testing.assert_allclose(b.omega, 2.0 * a.omega, rtol=1e-13)
    np.testing.assert_allclose(b.mass, a.mass, rtol=1e-13)
    c = slosh_modes(LO2, 0.4 * FULL, (0.0, 0.0, -4.0))
    d = slosh_modes(LO2, 0.4 * FULL, (0.0, 0.0, -16.0))
    np.testing.assert_allclose(d.omega, 2.0 * c.omega, rtol=1e-13)


def test_transverse_field_uses_rectangular_canal_along_tank_axis():
    f = np.array([0.0, 0.0, -G0])  # lift-like: "up" is -Z, liquid on the +Z (belly) side
    modes = slosh_modes(LO2, 0.5 * FULL, f)
    assert modes.case == "transverse"
    # Half-full horizontal cylinder: depth = R; the canal has l = L.
    assert modes.liquid_height == pytest.approx(LO2.radius, rel=1e-10)
    ref = np.empty((3, 4))
    canal_mode_params(LO2.length, LO2.radius, 0.5 * FULL, G0, 3, ref)
    np.testing.assert_allclose(modes.mass, ref[:, 0], rtol=1e-10)
    np.testing.assert_allclose(modes.omega[:, 0], ref[:, 2], rtol=1e-10)
    np.testing.assert_allclose(modes.directions_b[0], [1.0, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(modes.up_b, [0.0, 0.0, -1.0])
    # Semicircle centroid 4R/(3 pi) below the axis (towards +Z).
    assert modes.liquid_com_b[2] - LO2.position[2] == pytest.approx(
        4.0 * LO2.radius / (3.0 * math.pi), rel=1e-12
    )


def test_canal_inertia_factor_limits():
    # Deep canal behaves as a solid in pitch; eq. 3.43f -> 1 as h/l -> infinity.
    assert canal_inertia_factor(50.0) == pytest.approx(1.0, abs=2e-3)
    vals = [canal_inertia_factor(r) for r in (0.2, 0.5, 1.0, 2.0)]
    assert all(0.0 < v < 1.0 for v in vals)


@settings(max_examples=60, deadline=None)
@given(
    fill=st.floats(0.03, 0.97),
    theta=st.floats(-math.pi, math.pi),
    f_mag=st.floats(0.5, 40.0),
    n_modes=st.integers(1, 6),
)
def test_equivalence_conditions_hold_to_1e_10(fill, theta, f_mag, n_modes):
    # Eqs. 3.38 (mass), 3.40 (COM) and 3.39 (inertia, as a tensor about the liquid COM).
    f = f_mag * np.array([math.cos(theta), 0.3 * math.sin(theta), math.sin(theta)])
    modes = slosh_modes(LO2, (1.0 - fill) * FULL, f, n_modes=n_modes)
    res = modes.equivalence_residuals()
    m_f = modes.liquid_mass
    assert res["mass"] <= 1e-10 * m_f
    assert res["com"] <= 1e-10 * m_f * LO2.length
    assert res["height"] <= 1e-10 * m_f * LO2.length
    assert res["inertia"] <= 1e-10 * float(np.max(np.abs(modes.liquid_inertia)))
    e = modes.directions_b
    np.testing.assert_allclose(e @ e.T, np.eye(2), atol=1e-12)
    np.testing.assert_allclose(e @ modes.up_b, 0.0, atol=1e-12)
    assert np.all(modes.mass > 0.0) and modes.fixed_mass > 0.0


def test_thesis_3_39_scalar_form_in_pitch():
    modes = slosh_modes(LO2, 0.3 * FULL, (15.0, 0.0, 0.0))
    i_f = modes.liquid_inertia[1, 1]
    i_0 = modes.fixed_inertia[1, 1]
    rhs = i_0 + modes.fixed_mass * modes.fixed_height**2 + float(modes.mass @ modes.height**2)
    assert rhs == pytest.approx(i_f, rel=1e-12)


def test_damping_eq_3_41_and_override():
    f = np.array([0.0, 0.0, -G0])
    modes = slosh_modes(LO2, 0.5 * FULL, f, kinematic_viscosity=1.0e-6)
    zeta1 = math.sqrt(1.0e-6 / (LO2.length**1.5 * math.sqrt(G0)))
    assert modes.damping_ratio[0, 0] == pytest.approx(zeta1, rel=1e-13)
    assert slosh_damping_ratio(1.0e-6, LO2.length, G0) == pytest.approx(zeta1, rel=1e-14)
    assert modes.damping_in_range  # depth / length = 2 / 5.2 <= 1
    np.testing.assert_allclose(
        modes.damping_c, 2.0 * modes.mass[:, None] * modes.omega * modes.damping_ratio
    )
    axial = slosh_modes(LO2, 0.5 * FULL, (15.0, 0.0, 0.0))
    assert not axial.damping_in_range  # eq. 3.41 is stated for rectangular containers
    assert np.all(axial.damping_ratio > 0.0)
    fixed = slosh_modes(LO2, 0.5 * FULL, (15.0, 0.0, 0.0), damping=0.02)
    np.testing.assert_allclose(fixed.damping_ratio, 0.02)
    none = slosh_modes(LO2, 0.5 * FULL, (15.0, 0.0, 0.0), damping=0.0)
    assert np.all(none.damping_c == 0.0)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"mass_used": -1.0},
        {"mass_used": FULL},
        {"specific_force_b": (0.0, 0.0, 0.0)},
        {"specific_force_b": (np.nan, 0.0, 1.0)},
        {"n_modes": 0},
        {"n_modes": 13},
        {"damping": -0.1},
        {"damping": "viscous"},
        {"kinematic_viscosity": 0.0},
    ],
)
def test_bad_input_raises_value_error(kwargs):
    args = {"mass_used": 0.2 * FULL, "specific_force_b": (15.0, 0.0, 0.0)}
    args.update(kwargs)
    with pytest.raises(ValueError):
        slosh_modes(LO2, **args)


def test_result_is_frozen():
    modes = slosh_modes(LO2, 0.2 * FULL, (15.0, 0.0, 0.0))
    with pytest.raises(AttributeError):
        modes.fixed_mass = 1.0
    with pytest.raises(ValueError):
        modes.mass[0] = 1.0


def test_accepts_the_mass_models_tank():
    from spaceplane_env.mass import CylindricalTank

    tank = CylindricalTank(length=5.2, radius=2.0, density=1080.0, position=(-23.14, 0.0, 1.31))
    a = slosh_modes(tank, 0.2 * FULL, (15.0, 0.0, 0.0))
    b = slosh_modes(LO2, 0.2 * FULL, (15.0, 0.0, 0.0))
    np.testing.assert_allclose(a.position_b, b.position_b)
    np.testing.assert_allclose(a.liquid_com_b, b.liquid_com_b)


@pytest.mark.parametrize("fill", [0.1, 0.5, 0.9])
@pytest.mark.parametrize("f", [(15.0, 0.0, 0.0), (0.0, 0.0, -G0)])
def test_liquid_geometry_agrees_with_the_mass_model(fill, f):
    # Same settled liquid as CylindricalTank.liquid_properties (slice integration): mass and COM;
    # the axial case's I_F is the frozen liquid, as in the mass model.
    from spaceplane_env.mass import CylindricalTank, inclination_from_specific_force

    tank = CylindricalTank(length=5.2, radius=2.0, density=1080.0, position=LO2.position)
    used = (1.0 - fill) * tank.capacity
    state = tank.liquid_properties(used, inclination_from_specific_force(np.array(f)))
    modes = slosh_modes(tank, used, f)
    assert modes.liquid_mass == pytest.approx(state.mass, rel=1e-12)
    np.testing.assert_allclose(modes.liquid_com_b, state.com, atol=1e-6)
    if modes.case == "axial":
        # the mass model integrates 1000 slices: ~3e-6 relative
        np.testing.assert_allclose(modes.liquid_inertia, state.inertia, rtol=1e-5, atol=1e-3)


def test_slosh_modes_rejects_an_overflowing_force_and_a_bool_mode_count():
    tank = Tank(5.2, 2.0, 1080.0, (-23.14, 0.0, 1.31))
    with pytest.raises(ValueError, match=r"specific_force_b must be finite with magnitude in"):
        slosh_modes(tank, 1e4, [1e200, 0.0, 0.0])
    with pytest.raises(ValueError, match="n_modes must be an integer"):
        slosh_modes(tank, 1e4, [30.0, 0.0, 0.0], n_modes=True)
