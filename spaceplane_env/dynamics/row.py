"""The plant's parameter row: what one vehicle is, as the kernel reads it.

The specs (:class:`ConstantMass`, :class:`EngineSpec`, :class:`AeroSpec`) validate explicit
numbers; :func:`build_param_row` packs them into one flat row (N_PARAM,) in the layout of
:mod:`spaceplane_env.dynamics.layout`; :mod:`.params` changes a row in place (faults, actuator
dynamics); :mod:`.build` fills the specs from the configuration files.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import layout as L
from .params import set_gimbal_dynamics

#: |beta| beyond which the kinematics (eq. 5.22, 1/cos beta) are declared singular [rad].
BETA_LIMIT_RAD = math.radians(89.0)
#: When the mass properties (COM, inertia; liquid inclination) are re-evaluated: at every RHS
#: evaluation, at the start of every 0.01 s substep, or once per 0.04 s control step.
MASS_UPDATE_MODES = {"stage": 0.0, "substep": 1.0, "step": 2.0}


@dataclass(frozen=True)
class ConstantMass:
    """Mass mode 0: COM and inertia fixed, mass = ``mass_full_kg`` - used propellant.

    Attributes:
        mass_full_kg: mass with nothing used [kg].
        com_b: COM in the body frame [m] (3,).
        inertia_b: inertia tensor about the COM, body axes [kg m^2] (3, 3), symmetric positive
            definite; off-diagonal entries are tensor elements (J_xy = -int x y dm).
        used_ox_max_kg, used_fuel_max_kg: propellant capacities (the engines starve beyond).
    """

    mass_full_kg: float
    com_b: tuple[float, float, float]
    inertia_b: tuple[tuple[float, float, float], ...]
    used_ox_max_kg: float = math.inf
    used_fuel_max_kg: float = math.inf

    def __post_init__(self):
        if not math.isfinite(self.mass_full_kg) or self.mass_full_kg <= 0.0:
            raise ValueError(f"mass_full_kg must be finite and > 0 kg, got {self.mass_full_kg}")
        J = np.asarray(self.inertia_b, dtype=float)
        if J.shape != (3, 3) or not np.all(np.isfinite(J)):
            raise ValueError(f"inertia_b must be a finite (3, 3) tensor, got {self.inertia_b!r}")
        if not np.allclose(J, J.T, rtol=1e-12, atol=0.0):
            raise ValueError("inertia_b must be symmetric")
        if np.min(np.linalg.eigvalsh(J)) <= 0.0:
            raise ValueError("inertia_b must be positive definite")
        if len(self.com_b) != 3 or not all(math.isfinite(c) for c in self.com_b):
            raise ValueError(f"com_b must be a finite (3,) vector, got {self.com_b!r}")


@dataclass(frozen=True)
class EngineSpec:
    """One engine as the kernel sees it: mount, thrust and mass flow at the design point."""

    position_b: tuple[float, float, float]
    thrust_n: float
    mass_flow_kgps: float
    gimbal_zero_rad: tuple[float, float] = (0.0, 0.0)
    eps_limit_rad: float = math.radians(4.0)
    psi_limit_rad: float = math.radians(4.0)

    def __post_init__(self):
        if not math.isfinite(self.thrust_n) or self.thrust_n < 0.0:
            raise ValueError(f"thrust_n must be finite and >= 0 N, got {self.thrust_n}")
        if not math.isfinite(self.mass_flow_kgps) or self.mass_flow_kgps < 0.0:
            raise ValueError(f"mass_flow_kgps must be finite and >= 0, got {self.mass_flow_kgps}")
        for nm, v in (("eps_limit_rad", self.eps_limit_rad), ("psi_limit_rad", self.psi_limit_rad)):
            if not math.isfinite(v) or v <= 0.0:
                raise ValueError(f"{nm} (gimbal limit) must be > 0 rad, got {v}")


@dataclass(frozen=True)
class AeroSpec:
    """Aerodynamics at one Mach number: reference geometry and the alpha table.

    ``table`` (n_alpha, L.AT_COLS): alpha knots [rad] in column 0, then per coefficient (CD, CL, Cm,
    CS_beta, Cl_beta, Cn_beta, CS0, Cl0, Cn0) its value and its alpha-slope (cubic Hermite
    interpolation): the layout of ``AeroDatabase.kernel_arrays(mach).table``.
    """

    s_ref_m2: float
    b_ref_m: float
    c_ref_m: float
    r_mrp_b: tuple[float, float, float]
    table: np.ndarray
    qbar_pa: float

    def __post_init__(self):
        for nm in ("s_ref_m2", "b_ref_m", "c_ref_m"):
            v = getattr(self, nm)
            if not math.isfinite(v) or v <= 0.0:
                raise ValueError(f"{nm} must be > 0, got {v}")
        if not math.isfinite(self.qbar_pa) or self.qbar_pa < 0.0:
            raise ValueError(f"qbar_pa must be >= 0 Pa, got {self.qbar_pa}")
        t = np.asarray(self.table)
        if t.ndim != 2 or t.shape[1] != L.AT_COLS or t.shape[0] < 2:
            raise ValueError(f"aero table must be (n_alpha >= 2, {L.AT_COLS}), got {t.shape}")
        if not np.all(np.diff(t[:, 0]) > 0.0):
            raise ValueError("aero table alpha knots must be strictly increasing")


def aero_table(alpha_rad, values, slopes=None) -> np.ndarray:
    """Build an aero table from knots (n,), coefficient values (n, k) and slopes (n, k).

    Columns in layout order (CD, CL, Cm, CS_beta, Cl_beta, Cn_beta[, CS0, Cl0, Cn0]); k = 6 pads
    the zero-sideslip lateral terms with zeros.
    Without ``slopes`` they are the PCHIP slopes of the values (monotone cubic Hermite, thesis
    7.2.2); with exact slopes of a polynomial of degree <= 3 the table reproduces it exactly.
    """
    a = np.asarray(alpha_rad, dtype=float)
    v = np.asarray(values, dtype=float)
    if v.ndim != 2 or v.shape[0] != a.size or v.shape[1] not in (6, L.N_AERO_COEF):
        raise ValueError(f"values must be (n_alpha, 6 or {L.N_AERO_COEF}), got {v.shape}")
    if slopes is None:
        from scipy.interpolate import PchipInterpolator

        slopes = PchipInterpolator(a, v, axis=0).derivative()(a)
    s = np.asarray(slopes, dtype=float)
    t = np.zeros((a.size, L.AT_COLS))
    t[:, 0] = a
    k = v.shape[1]
    t[:, 1 : 1 + 2 * k : 2] = v
    t[:, 2 : 2 + 2 * k : 2] = s
    return t


def build_param_row(
    *,
    engines: tuple[EngineSpec, ...],
    aero: AeroSpec,
    mass: ConstantMass,
    of_ratio: float,
    rcs_max_nm: float,
    mach: float = 10.0,
    velocity_mps: float = 3000.0,
    pressure_pa: float = 0.0,
    dt_s: float = 0.01,
    substeps: int = 4,
    mass_update: str = "substep",
    rate_limit_rps: float = math.inf,
    lag_s: float = 0.0,
    aero_on: bool = True,
    inclination_mode: str = "specific_force",
) -> np.ndarray:
    """Assemble one parameter row (N_PARAM,) from explicit pieces, validating each."""
    if len(engines) != L.N_ENGINES:
        raise ValueError(f"engines must hold {L.N_ENGINES} EngineSpec, got {len(engines)}")
    if not math.isfinite(of_ratio) or of_ratio <= 0.0:
        raise ValueError(f"of_ratio must be > 0, got {of_ratio}")
    if not math.isfinite(rcs_max_nm) or rcs_max_nm < 0.0:
        raise ValueError(f"rcs_max_nm must be >= 0 N m, got {rcs_max_nm}")
    if mass_update not in MASS_UPDATE_MODES:
        raise ValueError(
            f"mass_update must be one of {tuple(MASS_UPDATE_MODES)}, got {mass_update!r}"
        )
    if inclination_mode not in ("specific_force", "angle_of_attack"):
        raise ValueError("inclination_mode must be 'specific_force' or 'angle_of_attack'")
    P = np.zeros(L.N_PARAM)
    P[L.P_MACH] = mach
    P[L.P_QBAR] = aero.qbar_pa
    P[L.P_VEL] = velocity_mps
    P[L.P_PA] = pressure_pa
    P[L.P_SREF] = aero.s_ref_m2
    P[L.P_BREF] = aero.b_ref_m
    P[L.P_CREF] = aero.c_ref_m
    P[L.P_MRP : L.P_MRP + 3] = aero.r_mrp_b
    P[L.P_AERO_ON] = 1.0 if aero_on else 0.0
    P[L.P_N_ALPHA] = aero.table.shape[0]
    P[L.P_OF] = of_ratio
    P[L.P_RCS_MAX] = rcs_max_nm
    P[L.P_DT] = dt_s
    P[L.P_NSUB] = substeps
    P[L.P_MASS_MODE] = 0.0
    P[L.P_MASS_UPDATE] = MASS_UPDATE_MODES[mass_update]
    P[L.P_MASS_FULL] = mass.mass_full_kg
    P[L.P_COM : L.P_COM + 3] = mass.com_b
    J = np.asarray(mass.inertia_b, dtype=float)
    P[L.P_J : L.P_J + 6] = (J[0, 0], J[1, 1], J[2, 2], J[0, 1], J[0, 2], J[1, 2])
    P[L.P_USED_OX_MAX] = min(mass.used_ox_max_kg, 1.0e300)
    P[L.P_USED_FUEL_MAX] = min(mass.used_fuel_max_kg, 1.0e300)
    P[L.P_SLOSH_ON] = 0.0
    P[L.P_INCL_MODE] = 0.0 if inclination_mode == "specific_force" else 1.0
    P[L.P_BETA_LIMIT] = BETA_LIMIT_RAD
    for i, e in enumerate(engines):
        b = L.P_ENG + i * L.ENG_STRIDE
        P[b + L.E_POS : b + L.E_POS + 3] = e.position_b
        P[b + L.E_EPS0] = e.gimbal_zero_rad[0]
        P[b + L.E_PSI0] = e.gimbal_zero_rad[1]
        P[b + L.E_THRUST] = e.thrust_n
        P[b + L.E_MDOT] = e.mass_flow_kgps
        P[b + L.E_SCALE] = 1.0
        P[b + L.E_EPS_MAX] = e.eps_limit_rad
        P[b + L.E_PSI_MAX] = e.psi_limit_rad
    set_gimbal_dynamics(P, rate_limit_rps, lag_s)
    return P
