"""Theoretical rocket performance: infinite-area combustor, shifting equilibrium.

Thesis section 3.2 (after NASA RP-1311 chapter 6):

* chamber: HP equilibrium at the chamber pressure and the reactant enthalpy (eq. 3.13);
* throat: SP equilibrium at the chamber entropy, the pressure found by the Mach-1 iteration
  (start eq. 3.18 with the chamber gamma_s, test eq. 3.19, update eq. 3.20 in the form
  p_t <- p_t (1 + gamma_s M^2) / (1 + gamma_s), then secant steps on (u^2 - a^2)/u^2);
* exit: SP equilibrium at the assigned area ratio (start from the ideal-gas estimate eqs.
  3.21-3.22 with the throat gamma_s; the pressure is then corrected with RP-1311's Newton
  step d ln(pc/p) / d ln(A/At) = gamma_s u^2 / (u^2 - a^2), which converges faster than the
  fixed-point form eq. 3.24 and has the same solution, the area ratio of eq. 3.23).

Velocity from the energy equation (eq. 3.17), mass flux from continuity (eq. 3.25);
c* = pc At / mdot, Isp_vac = u_e + p_e A_e / mdot, Isp(pa) = Isp_vac - pa A_e / mdot,
thrust coefficient C_T = u_e / c* (Table 3.1).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from functools import cache

import numpy as np
from numba import njit

from .equilibrium import (
    DEFAULT_TOL_SCALE,
    MAX_ITERATIONS,
    MODE_HP,
    MODE_SP,
    PROPERTY_NAMES,
    T_FIT_MIN_K,
    T_MAX_K,
    T_MIN_K,
    equilibrium,
    initial_state,
    properties,
)
from .thermo import (
    P_REF_PA,
    R_UNIVERSAL,
    ProductSet,
    Reactant,
    load_products,
    load_reactants,
)

#: Product species of each propellant pair: LOX/LH2 the 8 H/O species of thesis eq. 3.12,
#: LOX/CH4 and LOX/RP-1 the 13 of thesis Table 7.3.
HO_SPECIES = ("H2O", "O2", "H2", "OH", "O", "H", "HO2", "H2O2")
CHO_SPECIES = HO_SPECIES + ("CO", "CO2", "COOH", "HCO", "CH4")

#: Public fuel name -> (CEA reactant name, product species).
FUELS = {
    "LH2": ("H2(L)", HO_SPECIES),
    "CH4": ("CH4(L)", CHO_SPECIES),
    "RP-1": ("RP-1", CHO_SPECIES),
}
OXIDIZERS = {"LOX": "O2(L)"}

#: Accepted input ranges (inclusive) of rocket_performance. O/F per fuel, well beyond any
#: engine (RP-1 below O/F 0.59 has no gaseous equilibrium: its carbon needs more oxygen than
#: CO offers when no condensed carbon is allowed); pc from 0.1 bar to 1000 bar; area ratio
#: above 1 (supersonic exit) to 2000.
OF_RANGES = {"LH2": (0.5, 40.0), "CH4": (0.5, 20.0), "RP-1": (1.0, 20.0)}
PC_RANGE_PA = (1.0e4, 1.0e8)
AREA_RATIO_RANGE = (1.0, 2000.0)

# Station indices of the per-station arrays.
CHAMBER, THROAT, EXIT = 0, 1, 2
STATION_NAMES = ("chamber", "throat", "exit")
# Per-station quantities: the equilibrium properties, then velocity, Mach, area ratio.
N_PROPS = len(PROPERTY_NAMES)
I_VELOCITY = N_PROPS
I_MACH = N_PROPS + 1
I_AREA_RATIO = N_PROPS + 2
N_STATION = N_PROPS + 3

# Status codes of the compiled rocket kernel.
STATUS_OK = 0
STATUS_CHAMBER = 1
STATUS_THROAT_EQ = 2
STATUS_THROAT_ITER = 3
STATUS_EXIT_EQ = 4
STATUS_EXIT_ITER = 5
STATUS_T_RANGE = 6
STATUS_TEXT = {
    STATUS_CHAMBER: "chamber HP equilibrium did not converge",
    STATUS_THROAT_EQ: "throat SP equilibrium did not converge",
    STATUS_THROAT_ITER: "throat Mach-1 pressure iteration did not converge (eq. 3.19)",
    STATUS_EXIT_EQ: "exit SP equilibrium did not converge",
    STATUS_EXIT_ITER: "exit area-ratio pressure iteration did not converge (eq. 3.23)",
    STATUS_T_RANGE: f"a station temperature left [{T_MIN_K:g}, {T_MAX_K:g}] K",
}

# Tolerances of the nozzle iterations (RP-1311 uses 0.4e-4 for both; tighter here so the
# results are converged to well below CEA's printed digits).
THROAT_TOL = 1.0e-9
EXIT_TOL = 1.0e-10
MAX_NOZZLE_ITERATIONS = 40


class ConvergenceError(RuntimeError):
    """An equilibrium or nozzle iteration did not converge; the message names the condition."""


@njit(cache=True)
def _supersonic_mach(eps, g):
    """Ideal-gas supersonic Mach number at area ratio eps (thesis eq. 3.21), Newton in M."""
    gp = (g + 1.0) / (2.0 * (g - 1.0))
    m = 1.0 + 1.2 * math.sqrt(math.log(eps)) + 0.3 * math.log(eps)
    for _ in range(50):
        q = (2.0 + (g - 1.0) * m * m) / (g + 1.0)
        f = -math.log(m) + gp * math.log(q) - math.log(eps)
        df = -1.0 / m + gp * 2.0 * (g - 1.0) * m / (g + 1.0) / q
        step = f / df
        m_new = m - step
        if m_new <= 1.0:
            m_new = 0.5 * (m + 1.0)
        m = m_new
        if abs(step) < 1.0e-12 * m:
            break
    return m


@njit(cache=True)
def _rocket_case(b0, h0_r, pc_pa, eps, a, coef, tb, tol_scale, out, x):
    """One rocket case; fills ``out`` (3, N_STATION) and ``x`` (3, ns); returns a status code."""
    ns = a.shape[1]
    lnnj = np.empty(ns)
    state = np.empty(2)
    initial_state(ns, lnnj, state)
    lnpc = math.log(pc_pa / P_REF_PA)
    # Chamber (HP).
    it = equilibrium(MODE_HP, lnpc, h0_r, b0, a, coef, tb, lnnj, state, tol_scale, MAX_ITERATIONS)
    if it < 0 or not properties(lnpc, b0, a, coef, tb, lnnj, state, out[0]):
        out[0, 0] = math.exp(state[1])
        return STATUS_CHAMBER
    out[0, I_VELOCITY] = 0.0
    out[0, I_MACH] = 0.0
    out[0, I_AREA_RATIO] = 0.0
    _fractions(lnnj, x[0])
    s0_r = out[0, 4] / R_UNIVERSAL
    h0 = out[0, 3]
    gs = out[0, 8]
    # Throat (SP), Mach-1 iteration.
    ln_ratio = gs / (gs - 1.0) * math.log((gs + 1.0) / 2.0)  # ln(pc/pt), eq. 3.18
    prev_ln = 0.0
    prev_f = 0.0
    ok = False
    for k in range(MAX_NOZZLE_ITERATIONS):
        lnp = lnpc - ln_ratio
        it = equilibrium(
            MODE_SP, lnp, s0_r, b0, a, coef, tb, lnnj, state, tol_scale, MAX_ITERATIONS
        )
        if it < 0 or not properties(lnp, b0, a, coef, tb, lnnj, state, out[1]):
            out[1, 0] = math.exp(state[1])
            return STATUS_THROAT_EQ
        u2 = 2.0 * (h0 - out[1, 3])
        a2 = out[1, 9] * out[1, 9]
        if u2 <= 0.0:
            prev_ln = ln_ratio
            ln_ratio = ln_ratio * 1.5 + 0.05
            continue
        f = (u2 - a2) / u2
        if abs(f) <= THROAT_TOL:
            ok = True
            break
        gst = out[1, 8]
        if k == 0 or f == prev_f:
            new = ln_ratio - math.log((1.0 + gst * u2 / a2) / (1.0 + gst))  # eq. 3.20
        else:
            new = ln_ratio - f * (ln_ratio - prev_ln) / (f - prev_f)
        prev_ln = ln_ratio
        prev_f = f
        ln_ratio = new
    if not ok:
        return STATUS_THROAT_ITER
    ut = math.sqrt(2.0 * (h0 - out[1, 3]))
    out[1, I_VELOCITY] = ut
    out[1, I_MACH] = ut / out[1, 9]
    out[1, I_AREA_RATIO] = 1.0
    _fractions(lnnj, x[1])
    flux_t = out[1, 2] * ut
    ln_ratio_t = ln_ratio
    # Exit (SP) at the assigned area ratio.
    gst = out[1, 8]
    me = _supersonic_mach(eps, gst)
    ln_ratio = gst / (gst - 1.0) * math.log(1.0 + 0.5 * (gst - 1.0) * me * me)  # eq. 3.22
    if ln_ratio <= ln_ratio_t:
        ln_ratio = ln_ratio_t + 0.1
    ln_eps = math.log(eps)
    ok = False
    for _k in range(MAX_NOZZLE_ITERATIONS):
        lnp = lnpc - ln_ratio
        it = equilibrium(
            MODE_SP, lnp, s0_r, b0, a, coef, tb, lnnj, state, tol_scale, MAX_ITERATIONS
        )
        if it < 0 or not properties(lnp, b0, a, coef, tb, lnnj, state, out[2]):
            out[2, 0] = math.exp(state[1])
            return STATUS_EXIT_EQ
        u2 = 2.0 * (h0 - out[2, 3])
        a2 = out[2, 9] * out[2, 9]
        u = math.sqrt(u2)
        ln_eps_k = math.log(flux_t / (out[2, 2] * u))  # eq. 3.23
        d = ln_eps - ln_eps_k
        if abs(d) <= EXIT_TOL:
            ok = True
            break
        if u2 <= a2:
            # Still subsonic: move well downstream of the throat.
            ln_ratio = ln_ratio + 0.5
            continue
        step = out[2, 8] * u2 / (u2 - a2) * d
        if step > 1.5:
            step = 1.5
        elif step < -1.5:
            step = -1.5
        new = ln_ratio + step
        if new <= ln_ratio_t:
            new = 0.5 * (ln_ratio + ln_ratio_t)
        ln_ratio = new
    if not ok:
        return STATUS_EXIT_ITER
    ue = math.sqrt(2.0 * (h0 - out[2, 3]))
    out[2, I_VELOCITY] = ue
    out[2, I_MACH] = ue / out[2, 9]
    out[2, I_AREA_RATIO] = flux_t / (out[2, 2] * ue)
    _fractions(lnnj, x[2])
    for st in range(3):
        if out[st, 0] < T_MIN_K or out[st, 0] > T_MAX_K:
            return STATUS_T_RANGE
    return STATUS_OK


@njit(cache=True)
def _fractions(lnnj, xo):
    ns = lnnj.shape[0]
    sumn = 0.0
    for j in range(ns):
        xo[j] = math.exp(lnnj[j])
        sumn += xo[j]
    for j in range(ns):
        xo[j] /= sumn


@njit(cache=True)
def rocket_batch(b0, h0_r, pc_pa, eps, a, coef, tb, tol_scale, out, x):
    """Solve a batch of rocket cases. Shapes: b0 (B, nel), h0_r/pc_pa/eps (B,),
    out (B, 3, N_STATION), x (B, 3, ns). Returns the (B,) status codes."""
    nb = pc_pa.shape[0]
    status = np.zeros(nb, dtype=np.int64)
    for c in range(nb):
        status[c] = _rocket_case(
            b0[c], h0_r[c], pc_pa[c], eps[c], a, coef, tb, tol_scale, out[c], x[c]
        )
    return status


@dataclass(frozen=True)
class Propellant:
    """A propellant pair with its product set and reactant data."""

    fuel: str
    oxidizer: str
    fuel_reactant: Reactant
    oxidizer_reactant: Reactant
    products: ProductSet

    def reactant_state(self, of: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Element kmol per kg, (B, nel), and enthalpy h0 [J/kg], (B,), at mixture ratio ``of``
        (thesis eq. 3.13 generalised: mass-weighted per-kg sums of the reactants)."""
        of = np.asarray(of, dtype=float)
        wf = 1.0 / (1.0 + of)
        wo = of / (1.0 + of)
        f, o = self.fuel_reactant, self.oxidizer_reactant
        b0 = np.stack(
            [
                wf * f.composition.get(el, 0.0) / f.molar_mass
                + wo * o.composition.get(el, 0.0) / o.molar_mass
                for el in self.products.elements
            ],
            axis=-1,
        )
        # J/mol -> J/kmol (x1000), divided by kg/kmol.
        h0 = 1000.0 * (
            wf * f.enthalpy_j_per_mol / f.molar_mass + wo * o.enthalpy_j_per_mol / o.molar_mass
        )
        return b0, h0


def propellant(fuel: str, oxidizer: str = "LOX") -> Propellant:
    """The ``Propellant`` for a fuel in ``FUELS`` and an oxidizer in ``OXIDIZERS``."""
    if not isinstance(fuel, str) or fuel not in FUELS:
        raise ValueError(f"fuel must be one of {sorted(FUELS)}, got {fuel!r}")
    if not isinstance(oxidizer, str) or oxidizer not in OXIDIZERS:
        raise ValueError(f"oxidizer must be one of {sorted(OXIDIZERS)}, got {oxidizer!r}")
    return _propellant(fuel, oxidizer)


@cache
def _propellant(fuel: str, oxidizer: str) -> Propellant:
    reactants = load_reactants()
    fuel_name, names = FUELS[fuel]
    return Propellant(
        fuel=fuel,
        oxidizer=oxidizer,
        fuel_reactant=reactants[fuel_name],
        oxidizer_reactant=reactants[OXIDIZERS[oxidizer]],
        products=ProductSet.build(names, load_products()),
    )


@dataclass(frozen=True, eq=False)
class Station:
    """Equilibrium state at one engine station (arrays shaped like the broadcast inputs).

    Attributes (SI): ``t`` [K], ``p`` [Pa], ``rho`` [kg/m^3], ``h`` [J/kg], ``s`` [J/(kg K)],
    ``molar_mass`` [kg/kmol], ``cp_eq``, ``cp_frozen``, ``cv_eq`` [J/(kg K)], ``gamma`` (cp/cv),
    ``gamma_s`` (isentropic exponent, eq. 3.11), ``sound_speed`` [m/s] (equilibrium),
    ``dlnv_dlnt`` and ``dlnv_dlnp`` (eq. 3.10), ``velocity`` [m/s], ``mach``, ``area_ratio``
    (A/A_t; 0 in the infinite-area chamber), ``mole_fractions`` (species -> array).
    """

    t: np.ndarray
    p: np.ndarray
    rho: np.ndarray
    h: np.ndarray
    s: np.ndarray
    molar_mass: np.ndarray
    cp_eq: np.ndarray
    cp_frozen: np.ndarray
    cv_eq: np.ndarray
    gamma: np.ndarray
    gamma_s: np.ndarray
    sound_speed: np.ndarray
    dlnv_dlnt: np.ndarray
    dlnv_dlnp: np.ndarray
    velocity: np.ndarray
    mach: np.ndarray
    area_ratio: np.ndarray
    mole_fractions: dict


@dataclass(frozen=True, eq=False)
class RocketPerformance:
    """Rocket performance of ``rocket_performance`` (arrays shaped like the broadcast inputs;
    Python floats for all-scalar inputs).

    Attributes:
        fuel, oxidizer: propellant names.
        of: mixture ratio (oxidizer/fuel mass).
        pc: chamber pressure [Pa].
        area_ratio: A_e/A_t.
        pa: ambient pressure [Pa].
        tc: chamber temperature [K].
        cstar: characteristic velocity pc A_t / mdot [m/s].
        isp_vac: vacuum specific impulse u_e + p_e A_e/mdot [m/s].
        isp: specific impulse at ``pa``, isp_vac - pa A_e/mdot [m/s].
        exit_mach: exit Mach number (equilibrium sound speed).
        pe: exit pressure [Pa].
        exit_velocity: u_e [m/s].
        thrust_coefficient: C_T = u_e / c* (thesis Table 3.1; CEA prints it as CF).
        mass_flux_throat: rho_t u_t = mdot / A_t [kg/(s m^2)].
        mole_fractions: chamber mole fractions, species -> value.
        chamber, throat, exit: ``Station`` details.
        species: product species names in solver order.
    """

    fuel: str
    oxidizer: str
    of: np.ndarray
    pc: np.ndarray
    area_ratio: np.ndarray
    pa: np.ndarray
    tc: np.ndarray
    cstar: np.ndarray
    isp_vac: np.ndarray
    isp: np.ndarray
    exit_mach: np.ndarray
    pe: np.ndarray
    exit_velocity: np.ndarray
    thrust_coefficient: np.ndarray
    mass_flux_throat: np.ndarray
    mole_fractions: dict
    chamber: Station
    throat: Station
    exit: Station
    species: tuple

    def to_dict(self) -> dict:
        """Scalar fields and chamber mole fractions as a JSON-friendly dict."""

        def conv(v):
            v = np.asarray(v)
            return v.item() if v.ndim == 0 else v.tolist()

        out = {"fuel": self.fuel, "oxidizer": self.oxidizer}
        for name in (
            "of",
            "pc",
            "area_ratio",
            "pa",
            "tc",
            "cstar",
            "isp_vac",
            "isp",
            "exit_mach",
            "pe",
            "exit_velocity",
            "thrust_coefficient",
        ):
            out[name] = conv(getattr(self, name))
        out["mole_fractions"] = {k: conv(v) for k, v in self.mole_fractions.items()}
        for st_name in ("throat", "exit"):
            st = getattr(self, st_name)
            out[st_name] = {
                k: conv(getattr(st, k))
                for k in ("t", "p", "rho", "velocity", "mach", "gamma_s", "sound_speed")
            }
            out[st_name]["mole_fractions"] = {k: conv(v) for k, v in st.mole_fractions.items()}
        return out


def _check_array(name: str, value, lo: float, hi: float, lo_open: bool) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    below = arr <= lo if lo_open else arr < lo
    if np.any(below) or np.any(arr > hi):
        bad = arr[below | (arr > hi)].flat[0]
        op = "<" if lo_open else "<="
        raise ValueError(f"{name} must satisfy {lo:g} {op} {name} <= {hi:g}, got {bad:g}")
    return arr


def validate_inputs(fuel, oxidizer, of, pc, area_ratio, pa):
    """Check and broadcast the inputs of ``rocket_performance``; raises ValueError."""
    propellant(fuel, oxidizer)  # validates the names
    of_a = np.asarray(of, dtype=float)
    if np.any(np.isfinite(of_a) & (of_a <= 0.0)):
        lo, hi = OF_RANGES[fuel]
        raise ValueError(f"of must be > 0 (allowed for {fuel}: {lo:g} <= of <= {hi:g})")
    of_a = _check_array("of", of, *OF_RANGES[fuel], lo_open=False)
    pc_a = _check_array("pc", pc, PC_RANGE_PA[0], PC_RANGE_PA[1], lo_open=False)
    eps_a = _check_array("area_ratio", area_ratio, AREA_RATIO_RANGE[0], AREA_RATIO_RANGE[1], True)
    pa_a = np.asarray(pa, dtype=float)
    if not np.all(np.isfinite(pa_a)) or np.any(pa_a < 0.0):
        raise ValueError(f"pa must be finite and >= 0 Pa, got {pa!r}")
    try:
        of_b, pc_b, eps_b, pa_b = np.broadcast_arrays(of_a, pc_a, eps_a, pa_a)
    except ValueError as exc:
        raise ValueError(f"of, pc, area_ratio and pa do not broadcast: {exc}") from exc
    if np.any(pc_b <= pa_b):
        i = np.flatnonzero((pc_b <= pa_b).ravel())[0]
        raise ValueError(
            f"pc must be greater than pa (pc > pa), got pc = {pc_b.flat[i]:g} Pa, "
            f"pa = {pa_b.flat[i]:g} Pa"
        )
    return of_b, pc_b, eps_b, pa_b


def solve_rocket_arrays(prop: Propellant, of, pc, area_ratio, tol_scale=DEFAULT_TOL_SCALE):
    """Run the compiled kernel on flat arrays. Returns (out (B,3,N_STATION), x (B,3,ns), status)."""
    of = np.ascontiguousarray(of, dtype=float).reshape(-1)
    pc = np.ascontiguousarray(pc, dtype=float).reshape(-1)
    eps = np.ascontiguousarray(area_ratio, dtype=float).reshape(-1)
    b0, h0 = prop.reactant_state(of)
    b0 = np.ascontiguousarray(b0)
    h0_r = np.ascontiguousarray(h0 / R_UNIVERSAL)
    nb = of.shape[0]
    ps = prop.products
    out = np.zeros((nb, 3, N_STATION))
    x = np.zeros((nb, 3, len(ps.names)))
    status = rocket_batch(b0, h0_r, pc, eps, ps.a, ps.coef, ps.t_bounds, tol_scale, out, x)
    return out, x, status


def rocket_performance(
    fuel: str,
    oxidizer: str = "LOX",
    of=None,
    pc=None,
    area_ratio=None,
    pa=0.0,
    *,
    tol_scale: float = DEFAULT_TOL_SCALE,
) -> RocketPerformance:
    """Shifting-equilibrium rocket performance, infinite-area combustor (thesis 3.2).

    Args:
        fuel: ``"LH2"``, ``"CH4"`` or ``"RP-1"`` (liquid, reactant data as NASA CEA assigns).
        oxidizer: ``"LOX"`` (O2(L) at 90.17 K).
        of: oxidizer-to-fuel mass ratio, in ``OF_RANGES[fuel]``.
        pc: chamber pressure [Pa], in ``PC_RANGE_PA``.
        area_ratio: nozzle exit-to-throat area ratio A_e/A_t, > 1 (``AREA_RATIO_RANGE``).
        pa: ambient pressure [Pa], >= 0 and < pc.
        tol_scale: multiplies the RP-1311 convergence tolerances (default tighter than CEA).

    ``of``, ``pc``, ``area_ratio`` and ``pa`` may be scalars or arrays that broadcast; all
    cases are solved in one compiled batch.

    Returns:
        ``RocketPerformance``.

    Raises:
        ValueError: an input is out of range (the message names it and the allowed range).
        ConvergenceError: an iteration did not converge (the message names the case and the
            condition that failed).
    """
    if of is None or pc is None or area_ratio is None:
        missing = [n for n, v in (("of", of), ("pc", pc), ("area_ratio", area_ratio)) if v is None]
        raise ValueError(f"rocket_performance needs {', '.join(missing)}")
    of_b, pc_b, eps_b, pa_b = validate_inputs(fuel, oxidizer, of, pc, area_ratio, pa)
    ts = float(tol_scale) if np.ndim(tol_scale) == 0 else float("nan")
    if not (math.isfinite(ts) and 0.0 < ts <= 1e2):
        raise ValueError(f"tol_scale must be a number in (0, 100], got {tol_scale!r}")
    prop = propellant(fuel, oxidizer)
    shape = of_b.shape
    out, x, status = solve_rocket_arrays(prop, of_b, pc_b, eps_b, tol_scale)
    bad = np.flatnonzero(status)
    if bad.size:
        c = int(bad[0])
        code = int(status[c])
        why = STATUS_TEXT[code]
        station = {STATUS_CHAMBER: CHAMBER, STATUS_THROAT_EQ: THROAT, STATUS_EXIT_EQ: EXIT}.get(
            code
        )
        if station is not None:
            t_last = out[c, station, 0]
            why += f" (last temperature iterate {t_last:.1f} K"
            if t_last < T_FIT_MIN_K:
                why += f", below the {T_FIT_MIN_K:g} K limit of the thermo data"
            why += ")"
        raise ConvergenceError(
            f"{fuel}/{oxidizer} at of = {of_b.ravel()[c]:g}, pc = {pc_b.ravel()[c]:g} Pa, "
            f"area_ratio = {eps_b.ravel()[c]:g}: {why}"
            + (f" ({bad.size} of {status.size} cases failed)" if bad.size > 1 else "")
        )
    cold = out[:, EXIT, 0] < T_FIT_MIN_K
    if np.any(cold):
        c = int(np.flatnonzero(cold)[0])
        warnings.warn(
            f"{fuel}/{oxidizer}: exit temperature {out[c, EXIT, 0]:.1f} K is below the "
            f"{T_FIT_MIN_K:g} K lower limit of the thermo data fits (extrapolated, as NASA CEA "
            f"does) at of = {of_b.ravel()[c]:g}, pc = {pc_b.ravel()[c]:g} Pa, "
            f"area_ratio = {eps_b.ravel()[c]:g} ({int(cold.sum())} of {cold.size} cases)",
            RuntimeWarning,
            stacklevel=2,
        )
    res = _assemble(prop, out, x, shape, of_b, pc_b, eps_b, pa_b)
    _warn_separation(fuel, oxidizer, np.ravel(res.isp), np.ravel(res.pe), pa_b.reshape(-1))
    return res


def _warn_separation(fuel, oxidizer, isp, pe, pa) -> None:
    """RuntimeWarning where the ambient Isp is not positive: the nozzle is so overexpanded
    that the full-flowing-nozzle model gives no thrust; a real nozzle's flow would have
    separated long before (Summerfield criterion, pe < 0.4 pa)."""
    bad = isp <= 0.0
    if np.any(bad):
        c = int(np.flatnonzero(bad)[0])
        warnings.warn(
            f"{fuel}/{oxidizer}: the Isp at ambient {pa[c]:.4g} Pa is {isp[c]:.4g} m/s (exit "
            f"pressure {pe[c]:.4g} Pa): a full-flowing nozzle this overexpanded gives no thrust, "
            f"and a real one's flow would separate ({int(bad.sum())} of {bad.size} cases)",
            RuntimeWarning,
            stacklevel=3,
        )


def _assemble(prop, out, x, shape, of_b, pc_b, eps_b, pa_b) -> RocketPerformance:
    scalar = shape == ()

    def shp(v):
        v = np.reshape(v, shape)
        return float(v) if scalar else v

    names = prop.products.names
    stations = []
    for st in range(3):
        vals = {PROPERTY_NAMES[k]: shp(out[:, st, k]) for k in range(N_PROPS)}
        stations.append(
            Station(
                velocity=shp(out[:, st, I_VELOCITY]),
                mach=shp(out[:, st, I_MACH]),
                area_ratio=shp(out[:, st, I_AREA_RATIO]),
                mole_fractions={n: shp(x[:, st, j]) for j, n in enumerate(names)},
                **vals,
            )
        )
    ch, th, ex = stations
    flux_t = out[:, THROAT, 2] * out[:, THROAT, I_VELOCITY]
    pc_f = pc_b.reshape(-1)
    cstar = pc_f / flux_t
    ue = out[:, EXIT, I_VELOCITY]
    pe = out[:, EXIT, 1]
    # A_e/mdot = eps / flux_t
    ae_per_mdot = eps_b.reshape(-1) / flux_t
    isp_vac = ue + pe * ae_per_mdot
    isp = isp_vac - pa_b.reshape(-1) * ae_per_mdot
    return RocketPerformance(
        fuel=prop.fuel,
        oxidizer=prop.oxidizer,
        of=shp(of_b.reshape(-1)),
        pc=shp(pc_f),
        area_ratio=shp(eps_b.reshape(-1)),
        pa=shp(pa_b.reshape(-1)),
        tc=ch.t,
        cstar=shp(cstar),
        isp_vac=shp(isp_vac),
        isp=shp(isp),
        exit_mach=ex.mach,
        pe=ex.p,
        exit_velocity=ex.velocity,
        thrust_coefficient=shp(ue / cstar),
        mass_flux_throat=shp(flux_t),
        mole_fractions=ch.mole_fractions,
        chamber=ch,
        throat=th,
        exit=ex,
        species=names,
    )
