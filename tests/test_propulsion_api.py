"""rocket_performance: API conformance, broadcasting, input validation, non-convergence."""

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from spaceplane_env.propulsion import (
    AREA_RATIO_RANGE,
    OF_RANGES,
    PC_RANGE_PA,
    ConvergenceError,
    RocketPerformance,
    rocket_performance,
)


def test_scalar_inputs_give_python_floats_and_named_fields():
    r = rocket_performance("LH2", of=6.0, pc=7e6, area_ratio=40.0, pa=1e4)
    assert isinstance(r, RocketPerformance)
    for name in ("tc", "cstar", "isp_vac", "isp", "exit_mach", "pe", "exit_velocity",
                 "thrust_coefficient"):  # fmt: skip
        v = getattr(r, name)
        assert isinstance(v, float) and math.isfinite(v), name
    assert set(r.mole_fractions) == {"H2O", "O2", "H2", "OH", "O", "H", "HO2", "H2O2"}
    for station in (r.chamber, r.throat, r.exit):
        assert sum(station.mole_fractions.values()) == pytest.approx(1.0, abs=1e-12)
    # Table 3.1 relations between the fields.
    assert r.isp < r.isp_vac
    ae_per_mdot = (r.isp_vac - r.exit_velocity) / r.pe
    assert r.isp == pytest.approx(r.isp_vac - 1e4 * ae_per_mdot, rel=1e-12)
    assert r.chamber.p == pytest.approx(7e6, rel=1e-14)
    assert r.exit.p == r.pe and r.tc == r.chamber.t
    assert r.chamber.t > r.throat.t > r.exit.t
    assert 0.0 < r.exit.p < r.throat.p < r.chamber.p


def test_arrays_broadcast_and_match_scalar_solves():
    of = np.array([[5.0], [6.0]])
    eps = np.array([20.0, 60.0, 150.0])
    r = rocket_performance("CH4", of=of * 0.6, pc=5e6, area_ratio=eps)
    assert r.isp_vac.shape == (2, 3)
    assert r.mole_fractions["CO"].shape == (2, 3)
    one = rocket_performance("CH4", of=3.6, pc=5e6, area_ratio=60.0)
    assert r.isp_vac[1, 1] == pytest.approx(one.isp_vac, rel=1e-12)
    assert r.exit.t[1, 1] == pytest.approx(one.exit.t, rel=1e-12)
    # Isp_vac rises and exit pressure falls with area ratio.
    assert np.all(np.diff(r.isp_vac, axis=1) > 0)
    assert np.all(np.diff(r.pe, axis=1) < 0)


def test_shifting_equilibrium_recombines_in_the_nozzle():
    r = rocket_performance("LH2", of=6.0, pc=1e7, area_ratio=100.0)
    assert r.exit.mole_fractions["H2O"] > r.throat.mole_fractions["H2O"] > r.mole_fractions["H2O"]
    assert r.exit.mole_fractions["OH"] < r.mole_fractions["OH"]
    # Equilibrium gamma_s lies below the frozen ratio cp_f / (cp_f - R/M) in the hot chamber.
    ch = r.chamber
    gamma_frozen = ch.cp_frozen / (ch.cp_frozen - 8314.51 / ch.molar_mass)
    assert ch.gamma_s < gamma_frozen


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"fuel": "LCH4"}, r"fuel must be one of \['CH4', 'LH2', 'RP-1'\]"),
        ({"oxidizer": "N2O4"}, r"oxidizer must be one of \['LOX'\]"),
        ({"of": 0.0}, r"of must be > 0"),
        ({"of": -2.0}, r"of must be > 0 \(allowed for LH2: 0.5 <= of <= 40\)"),
        ({"of": 80.0}, r"of must satisfy 0.5 <= of <= 40"),
        ({"fuel": "RP-1", "of": 0.5}, r"of must satisfy 1 <= of <= 20"),
        ({"of": np.array([6.0, np.nan])}, r"of must be finite"),
        ({"pc": np.inf}, r"pc must be finite"),
        ({"pc": 1.0e3}, r"pc must satisfy 10000 <= pc <= 1e\+08"),
        ({"pc": 2.0e4, "pa": 3.0e4}, r"pc must be greater than pa"),
        ({"pc": 2.0e4, "pa": 2.0e4}, r"pc must be greater than pa"),
        ({"area_ratio": 1.0}, r"area_ratio must satisfy 1 < area_ratio <= 2000"),
        ({"area_ratio": 0.5}, r"area_ratio must satisfy 1 < area_ratio"),
        ({"area_ratio": float("nan")}, r"area_ratio must be finite"),
        ({"pa": -1.0}, r"pa must be finite and >= 0"),
        ({"pa": float("nan")}, r"pa must be finite and >= 0"),
        ({"of": np.ones(2), "area_ratio": np.full(3, 10.0)}, r"do not broadcast"),
    ],
)
def test_bad_input_raises_value_error_naming_parameter_and_range(kwargs, match):
    args = {"fuel": "LH2", "oxidizer": "LOX", "of": 6.0, "pc": 5e6, "area_ratio": 30.0, "pa": 0.0}
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        rocket_performance(**args)


def test_missing_inputs_raise():
    with pytest.raises(ValueError, match="needs of"):
        rocket_performance("LH2", pc=5e6, area_ratio=30.0)


def test_non_convergence_raises_with_the_failing_condition():
    # Tolerances below machine precision cannot be met: the solver must say so, not return.
    with pytest.raises(ConvergenceError, match=r"of = 6, pc = 5e\+06 Pa, area_ratio = 30: chamber"):
        rocket_performance("LH2", of=6.0, pc=5e6, area_ratio=30.0, tol_scale=1e-14)
    with pytest.raises(ConvergenceError, match=r"2 of 2 cases failed"):
        rocket_performance("RP-1", of=[2.0, 2.5], pc=5e6, area_ratio=30.0, tol_scale=1e-14)
    assert issubclass(ConvergenceError, RuntimeError)


def test_exit_below_thermo_fit_range_warns_not_nan():
    with pytest.warns(RuntimeWarning, match="below the 200 K lower limit"):
        r = rocket_performance("LH2", of=1.5, pc=1e7, area_ratio=100.0)
    assert math.isfinite(r.isp_vac) and r.exit.t < 200.0


@settings(max_examples=60, deadline=None)
@given(
    fuel=st.sampled_from(["LH2", "CH4", "RP-1"]),
    u_of=st.floats(0.0, 1.0),
    pc=st.floats(PC_RANGE_PA[0], PC_RANGE_PA[1]),
    eps=st.floats(1.0001, AREA_RATIO_RANGE[1]),
)
def test_converges_over_the_whole_input_domain_and_conserves_energy(fuel, u_of, pc, eps):
    lo, hi = OF_RANGES[fuel]
    of = lo * (hi / lo) ** u_of
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # exits below the 200 K fit limit
        r = rocket_performance(fuel, of=of, pc=pc, area_ratio=eps)
    # Isentropic, adiabatic nozzle: s constant, h + u^2/2 constant (thesis 3.2.1).
    for station in (r.throat, r.exit):
        assert station.s == pytest.approx(r.chamber.s, rel=1e-7, abs=1e-3)
        assert station.h + 0.5 * station.velocity**2 == pytest.approx(
            r.chamber.h, abs=1e-7 * abs(r.chamber.h) + 1.0
        )
    assert r.throat.mach == pytest.approx(1.0, abs=1e-8)
    assert r.exit.area_ratio == pytest.approx(eps, rel=1e-8)
    assert r.exit_mach > 1.0 and r.pe < r.throat.p
    assert r.isp_vac > r.exit_velocity > r.throat.velocity > 0.0


def test_tol_scale_is_checked_and_a_negative_ambient_isp_warns():
    from spaceplane_env.propulsion import rocket_performance as rp

    for bad in (0.0, -1.0, float("nan"), 1e6):
        with pytest.raises(ValueError, match=r"tol_scale must be a number in \(0, 100\]"):
            rp("LH2", of=6.0, pc=5e6, area_ratio=30.0, tol_scale=bad)
    with pytest.warns(RuntimeWarning, match="gives no thrust"):
        assert rp("LH2", of=6.0, pc=1e7, area_ratio=50.0, pa=9e6).isp < 0.0
