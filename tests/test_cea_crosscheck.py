"""Cross-check against NASA's own CEA (the ``cea`` package, Apache-2.0, a test dependency).

60 (O/F, pc, area ratio) cases per propellant pair, drawn with a fixed seed over wide ranges, and
150 more per pair over wider ones (fuel-rich to lean O/F, 1-400 bar, area ratios 1.05-1000);
CEA solves the same problem (same reactants, same gaseous product list, infinite-area
combustor, shifting equilibrium). Tolerances are those of issue 2 "Done when" 1:
LOX/LH2 Tc 0.5 K, c* and Isp_vac 0.05 %, exit Mach 0.1 %, pe 0.5 %; LOX/CH4 and LOX/RP-1
Tc 3 K, c* and Isp_vac 0.3 % (their exit Mach and pe at the LOX/LH2 tolerances too); chamber
mole fractions within 2e-4.
"""

import numpy as np
import pytest

from spaceplane_env.propulsion import rocket_performance
from spaceplane_env.propulsion.cea_reference import CeaRocketSolver

N_CASES = 60
OF_RANGES = {"LH2": (3.0, 9.0), "CH4": (2.0, 4.5), "RP-1": (1.8, 3.5)}
TOLERANCES = {
    "LH2": {"tc": 0.5, "cstar": 5e-4, "isp_vac": 5e-4, "exit_mach": 1e-3, "pe": 5e-3},
    "CH4": {"tc": 3.0, "cstar": 3e-3, "isp_vac": 3e-3, "exit_mach": 1e-3, "pe": 5e-3},
    "RP-1": {"tc": 3.0, "cstar": 3e-3, "isp_vac": 3e-3, "exit_mach": 1e-3, "pe": 5e-3},
}


# Wider draws (fuel-rich to lean, 1 bar to 400 bar, area ratios 1.05 to 1000), another seed.
WIDE_OF_RANGES = {"LH2": (1.0, 16.0), "CH4": (1.2, 7.0), "RP-1": (1.0, 5.5)}


def _cases(fuel, wide=False):
    n = 150 if wide else N_CASES
    seed = 99 if wide else {"LH2": 11, "CH4": 12, "RP-1": 13}[fuel]
    rng = np.random.default_rng(seed)
    lo, hi = (WIDE_OF_RANGES if wide else OF_RANGES)[fuel]
    of = rng.uniform(lo, hi, n)
    p_lo, p_hi = (1e5, 4e7) if wide else (5e5, 3e7)
    pc = np.exp(rng.uniform(np.log(p_lo), np.log(p_hi), n))
    e_lo, e_hi = (1.05, 1000.0) if wide else (1.5, 400.0)
    eps = np.exp(rng.uniform(np.log(e_lo), np.log(e_hi), n))
    pa = rng.uniform(0.0, 0.5, n) * np.minimum(pc / 50.0, 1e5)
    return of, pc, eps, pa


# Deeply overexpanded draws (large area ratio, high ambient) have a negative ambient Isp; CEA
# computes the same, so they are compared, and the package's warning about them is expected.
@pytest.mark.filterwarnings("ignore:.*gives no thrust:RuntimeWarning")
@pytest.mark.parametrize("wide", [False, True], ids=["issue-ranges", "wide-ranges"])
@pytest.mark.parametrize("fuel", ["LH2", "CH4", "RP-1"])
def test_matches_nasa_cea_over_many_cases(fuel, wide):
    of, pc, eps, pa = _cases(fuel, wide)
    mine = rocket_performance(fuel, of=of, pc=pc, area_ratio=eps, pa=pa)
    solver = CeaRocketSolver(fuel)
    ref = [solver.solve(o, p, e, a) for o, p, e, a in zip(of, pc, eps, pa, strict=True)]
    tol = TOLERANCES[fuel]
    for name, t in tol.items():
        r = np.array([getattr(c, name) for c in ref])
        m = getattr(mine, name)
        err = np.abs(m - r) if name == "tc" else np.abs(m / r - 1.0)
        worst = int(np.argmax(err))
        assert err[worst] <= t, (
            f"{fuel} {name}: error {err[worst]:.3g} > {t:g} at of={of[worst]:.4g}, "
            f"pc={pc[worst]:.4g} Pa, area_ratio={eps[worst]:.4g}"
        )
    # The ambient-pressure Isp and the thrust coefficient follow from the same states.
    r_isp = np.array([c.isp for c in ref])
    np.testing.assert_allclose(mine.isp, r_isp, rtol=tol["isp_vac"])
    r_ct = np.array([c.thrust_coefficient for c in ref])
    np.testing.assert_allclose(mine.thrust_coefficient, r_ct, rtol=tol["isp_vac"])
    for k, c in enumerate(ref):
        for species, x in c.mole_fractions.items():
            assert abs(mine.mole_fractions[species][k] - x) <= 2e-4, (species, k)


@pytest.mark.parametrize("fuel", ["LH2", "CH4", "RP-1"])
def test_agrees_with_cea_to_its_convergence_level(fuel):
    # With the same thermo data the two solvers differ only by CEA's looser convergence
    # (RP-1311 tolerances, e.g. 4e-5 on the exit area ratio): far inside the limits.
    of, pc, eps, _ = _cases(fuel)
    mine = rocket_performance(fuel, of=of, pc=pc, area_ratio=eps)
    solver = CeaRocketSolver(fuel)
    ref = [solver.solve(o, p, e) for o, p, e in zip(of, pc, eps, strict=True)]
    strict = {"tc": 0.01, "cstar": 1e-5, "isp_vac": 5e-5, "exit_mach": 2e-4, "pe": 5e-4}
    for name, t in strict.items():
        r = np.array([getattr(c, name) for c in ref])
        m = getattr(mine, name)
        err = np.abs(m - r) if name == "tc" else np.abs(m / r - 1.0)
        assert err.max() <= t, (fuel, name, err.max())
    # CEA's own exit state is within its area-ratio tolerance of the assigned one.
    np.testing.assert_allclose([c.area_ratio for c in ref], eps, rtol=1e-4)


@pytest.mark.parametrize("fuel", ["LH2", "CH4", "RP-1"])
def test_station_states_and_derivatives_match_cea(fuel):
    # Thermodynamic derivatives (thesis eqs. 3.8-3.11) at chamber, throat and exit.
    of, pc, eps, _ = _cases(fuel)
    of, pc, eps = of[:20], pc[:20], eps[:20]
    mine = rocket_performance(fuel, of=of, pc=pc, area_ratio=eps)
    solver = CeaRocketSolver(fuel)
    ref = [solver.solve(o, p, e) for o, p, e in zip(of, pc, eps, strict=True)]
    for k, c in enumerate(ref):
        for i, station in enumerate((mine.chamber, mine.throat, mine.exit)):
            tol = (
                1e-6 if i == 0 else 2e-4
            )  # nozzle states sit where CEA's looser iteration put them
            for name in ("t", "p", "rho", "gamma_s", "cp_eq", "sound_speed"):
                assert getattr(station, name)[k] == pytest.approx(c.stations[name][i], rel=tol), (
                    fuel,
                    k,
                    i,
                    name,
                )
