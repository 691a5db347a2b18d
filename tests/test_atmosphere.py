"""US76 atmosphere and gravity: reference values, closed forms, properties, bad input."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from spaceplane_env.atmosphere import (
    G0_MPS2,
    M0_KGPKMOL,
    R_EARTH_US76_M,
    R_STAR,
    geopotential_altitude,
    gravity,
    us76,
)

# ../shared/data/reference_values.md, US Standard Atmosphere 1976 (geometric altitude).
REFERENCE = [
    (0.0, 288.15, 101325.0, 1.2250),
    (50.0, 270.65, 79.779, 1.0269e-3),
    (60.0, 247.02, 21.959, 3.0968e-4),
    (70.0, 219.59, 5.2209, 8.2829e-5),
    (80.0, 198.64, 1.0525, 1.8458e-5),
    (86.0, 186.87, 0.37338, 6.958e-6),
    (90.0, 186.87, 0.18359, 3.416e-6),
    (100.0, 195.08, 0.032011, 5.604e-7),
]


@pytest.mark.parametrize(("h_km", "t_k", "p_pa", "rho"), REFERENCE)
def test_reference_table_within_0p1_percent(h_km, t_k, p_pa, rho):
    atm = us76(h_km * 1.0e3)
    assert atm.temperature == pytest.approx(t_k, rel=1.0e-3)
    assert atm.pressure == pytest.approx(p_pa, rel=1.0e-3)
    assert atm.density == pytest.approx(rho, rel=1.0e-3)


def test_vectorised_matches_scalar():
    h = np.array([[0.0, 45_000.0], [86_400.0, 99_999.0]])
    atm = us76(h)
    assert atm.pressure.shape == (2, 2)
    for idx in np.ndindex(h.shape):
        s = us76(float(h[idx]))
        assert atm.temperature[idx] == s.temperature
        assert atm.density[idx] == s.density
        assert atm.speed_of_sound[idx] == s.speed_of_sound


def test_sea_level_speed_of_sound_closed_form():
    assert us76(0.0).speed_of_sound == pytest.approx(math.sqrt(1.4 * 287.0531 * 288.15), rel=1e-5)


def test_isothermal_layer_closed_form():
    # 11-20 km' geopotential is isothermal at 216.65 K: p = p_b exp(-g0 M0 dH / (R* T)).
    z1, z2 = 12_000.0, 19_000.0
    h1, h2 = geopotential_altitude(z1), geopotential_altitude(z2)
    expected = us76(z1).pressure * math.exp(-G0_MPS2 * M0_KGPKMOL * (h2 - h1) / (R_STAR * 216.65))
    assert us76(z2).pressure == pytest.approx(expected, rel=1e-12)
    assert us76(z2).temperature == pytest.approx(216.65, rel=1e-12)


def test_continuous_across_86_km():
    below, above = us76(86_000.0 - 1.0e-3), us76(86_000.0 + 1.0e-3)
    for name in ("temperature", "pressure", "density", "speed_of_sound"):
        assert getattr(above, name) == pytest.approx(getattr(below, name), rel=1e-4), name


def test_upper_region_is_hydrostatic():
    # dp/dz = -rho g(z) with the standard's gravity g0 (r0 / (r0 + z))^2. Above 86 km the
    # standard adds vertical O/O2 flux terms, so hydrostatics holds only to about 2 %.
    z = np.linspace(86_250.0, 99_750.0, 28)
    dz = 1.0
    dpdz = (us76(z + dz).pressure - us76(z - dz).pressure) / (2 * dz)
    g = G0_MPS2 * (R_EARTH_US76_M / (R_EARTH_US76_M + z)) ** 2
    np.testing.assert_allclose(-dpdz, us76(z).density * g, rtol=2e-2)


def test_mean_molecular_weight_above_86_km():
    # M = rho R* T / p falls from 28.9522 (M0 * 0.999579) at 86 km to 28.40 at 100 km
    # (US76 Table I); a constant-M0 extension would keep 28.9644.
    z = np.linspace(86_000.0, 100_000.0, 57)
    atm = us76(z)
    m = atm.density * R_STAR * atm.temperature / atm.pressure
    assert m[0] == pytest.approx(M0_KGPKMOL * 0.999579, rel=2e-4)
    assert m[-1] == pytest.approx(28.40, abs=0.01)
    assert us76(90_000.0).density * R_STAR * 186.8673 / 0.18359 == pytest.approx(28.91, abs=0.01)
    assert np.all(np.diff(m) < 2e-3)  # the table has 4-5 digits
    assert np.all(np.diff(m[::8]) < 0)


def test_elliptical_temperature_segment():
    # T = Tc + A sqrt(1 - ((Z - 91 km) / a)^2), US76 eq. 27, at 95 km: 188.42 K (Table I).
    assert us76(95_000.0).temperature == pytest.approx(188.42, abs=0.01)
    assert us76(91_000.0).temperature == pytest.approx(186.8673, abs=1e-4)


@settings(max_examples=60, deadline=None)
@given(st.floats(0.0, 99_000.0), st.floats(1.0, 1000.0))
def test_pressure_and_density_decrease(h, dh):
    a, b = us76(h), us76(h + dh)
    assert b.pressure < a.pressure
    assert b.density < a.density


def test_gravity_eq_4_3():
    assert gravity(0.0) == pytest.approx(9.80665, rel=1e-15)
    r0 = 6.378137e6
    assert gravity(86_400.0) == pytest.approx(9.80665 * r0**2 / (r0 + 86_400.0) ** 2, rel=1e-15)
    g = gravity(np.array([0.0, 50_000.0, 100_000.0]))
    assert np.all(np.diff(g) < 0)


@pytest.mark.parametrize("bad", [-1.0, 100_001.0, float("nan"), float("inf")])
def test_bad_altitude_raises(bad):
    with pytest.raises(ValueError, match="h_m"):
        us76(bad)
    with pytest.raises(ValueError, match="h_m"):
        gravity(bad)
    with pytest.raises(ValueError, match="h_m"):
        us76(np.array([0.0, bad]))


def test_geopotential_altitude_names_z_outside_the_model():
    from spaceplane_env.atmosphere import geopotential_altitude

    for z in (-7.0e6, -1.0, 1.0e7, float("nan")):
        with pytest.raises(ValueError, match=r"z_m must be in \[0, 100000\] m"):
            geopotential_altitude(z)
    assert geopotential_altitude(0.0) == 0.0
