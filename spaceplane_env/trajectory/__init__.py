"""The ascent's translational motion: a point mass over a spherical, rotating Earth.

:class:`Earth` holds the planet (WGS 84 values), :class:`TranslationalModel` the vehicle's
side of the equations (aerodynamic tables, reference area, engines) and steps the compiled
equations of :mod:`.eom` with the attitude, thrust and mass flow held over each step.
:func:`initial_state` builds the state from altitude, speed, flight-path angle, heading,
latitude and longitude; :func:`inertial` converts it to the inertial frame of the verification
tests (energy and angular momentum). docs/ascent.md describes the model and its choices.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from spaceplane_env.trajectory import eom
from spaceplane_env.trajectory.eom import (
    F_CHI,
    F_DRAG,
    F_GAMMA,
    F_H,
    F_LIFT,
    F_MACH,
    F_PA,
    F_QBAR,
    F_RHO,
    F_THRUST,
    F_V,
    N_F,
    N_Q,
    N_Y,
)

__all__ = [
    "Earth",
    "FlightState",
    "TranslationalModel",
    "atmosphere_table",
    "aero_table",
    "inertial",
    "initial_state",
]


def _positive(name: str, value) -> float:
    v = float(value)
    if not math.isfinite(v) or v <= 0.0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return v


@dataclass(frozen=True)
class Earth:
    """A spherical, rotating Earth. WGS 84 (NIMA TR8350.2, 3rd ed., 2000): ``mu_m3ps2`` the
    gravitational parameter with the atmosphere, ``radius_m`` the semi-major axis (here the
    sphere's radius and J2's reference radius), ``omega_radps`` the rotation rate, ``j2`` from
    the normalised C20 = -4.84166774985e-4 (J2 = -sqrt(5) C20). ``use_j2``: gravity with the
    J2 term (off: central gravity only). The thesis's own gravity, ``g0 (R0 / (R0 + h))^2``
    with g0 = 9.80665 m/s^2 (:func:`spaceplane_env.atmosphere.gravity`), corresponds to a
    gravitational parameter 0.08 % above WGS 84's."""

    mu_m3ps2: float = 3.986004418e14
    radius_m: float = 6378137.0
    omega_radps: float = 7.292115e-5
    j2: float = 1.08262668e-3
    use_j2: bool = False

    def __post_init__(self):
        _positive("mu_m3ps2", self.mu_m3ps2)
        _positive("radius_m", self.radius_m)
        om = float(self.omega_radps)
        if not math.isfinite(om) or abs(om) > 1e-3:
            raise ValueError(f"omega_radps must be finite and within +-1e-3 rad/s, got {om!r}")
        j2 = float(self.j2)
        if not math.isfinite(j2) or not 0.0 <= j2 < 0.1:
            raise ValueError(f"j2 must be in [0, 0.1), got {self.j2!r}")
        if not isinstance(self.use_j2, bool):
            raise ValueError(f"use_j2 must be True or False, got {self.use_j2!r}")


@lru_cache(maxsize=4)
def atmosphere_table(h_max_m: float = 100_000.0, dh_m: float = 25.0) -> np.ndarray:
    """US76 (:func:`spaceplane_env.atmosphere.us76`) on a grid of ``dh_m`` from 0 to
    ``h_max_m`` in the layout of :func:`.eom._atmosphere`: row 0 (h0, dh, 0), then ln density,
    ln pressure and speed of sound per grid altitude. Log-linear between the rows: within
    2e-5 of US76 in density and pressure at 25 m spacing (tests/test_trajectory.py)."""
    from spaceplane_env.atmosphere import us76

    h = np.arange(0.0, h_max_m + 0.5 * dh_m, dh_m)
    a = us76(h)
    table = np.zeros((h.size + 1, 3))
    table[0, :2] = (0.0, dh_m)
    table[1:, 0] = np.log(a.density)
    table[1:, 1] = np.log(a.pressure)
    table[1:, 2] = a.speed_of_sound
    table.setflags(write=False)
    return table


@lru_cache(maxsize=2)
def aero_table(dmach: float = 0.25, dalpha_deg: float = 0.5) -> np.ndarray:
    """The clean vehicle's CL and CD (surfaces at zero, zero sideslip) from the aerodynamic
    database on a regular grid over its range (Mach 1.2-20, alpha 0-45 deg) in the layout of
    :func:`.eom._coefficients` (bilinear between the knots): row 0 (mach0, dmach, alpha0
    [rad], dalpha [rad], n_mach, n_alpha), then (CL, CD) per knot, alpha fastest. The
    database's own interpolation (PCHIP in Mach and alpha, its kernel arrays) gives the
    knots."""
    from spaceplane_env.aero.database import K_CD, K_CL, AeroDatabase, hermite

    db = AeroDatabase.load()
    lo_m, hi_m = db.tables["CD0"].ranges["mach"]
    lo_a, hi_a = db.tables["CD0"].ranges["alpha_deg"]
    n_m = int(round((hi_m - lo_m) / dmach)) + 1
    n_a = int(round((hi_a - lo_a) / dalpha_deg)) + 1
    dm = (hi_m - lo_m) / (n_m - 1)
    da = math.radians((hi_a - lo_a) / (n_a - 1))
    alphas = math.radians(lo_a) + da * np.arange(n_a)
    out = np.zeros((1 + n_m * n_a, 6))
    out[0] = (lo_m, dm, math.radians(lo_a), da, n_m, n_a)
    for i in range(n_m):
        ka = db.kernel_arrays(lo_m + dm * i)
        rows = slice(1 + i * n_a, 1 + (i + 1) * n_a)
        for col, k in ((0, K_CL), (1, K_CD)):
            y, d = ka.table[:, 1 + 2 * k], ka.table[:, 2 + 2 * k]
            out[rows, col] = hermite(ka.alpha_rad, y, d, alphas)
    out.setflags(write=False)
    return out


@dataclass(frozen=True)
class FlightState:
    """Altitude [m] above the sphere, speed relative to the atmosphere [m/s], Mach, dynamic
    pressure [Pa], density [kg/m^3], ambient pressure [Pa], flight-path angle and heading
    [rad], thrust, lift and drag [N]."""

    altitude_m: float
    speed_mps: float
    mach: float
    qbar_pa: float
    density_kgpm3: float
    pressure_pa: float
    gamma_rad: float
    heading_rad: float
    thrust_n: float
    lift_n: float
    drag_n: float


@dataclass
class TranslationalModel:
    """The vehicle's translational equations (:mod:`.eom`) with its parameters.

    Args:
        earth: the planet.
        s_ref_m2: aerodynamic reference area [m^2] (FSSC-12: 338.3, configs/aero_fssc12.yaml).
        gravity, aero: switch gravity and the aerodynamic forces (verification).
        n_sub: DOPRI5 substeps per :meth:`step`.
    """

    earth: Earth = field(default_factory=Earth)
    s_ref_m2: float = 338.3
    gravity: bool = True
    aero: bool = True
    n_sub: int = 1

    def __post_init__(self):
        _positive("s_ref_m2", self.s_ref_m2)
        if not isinstance(self.n_sub, int) or not 1 <= self.n_sub <= 1000:
            raise ValueError(f"n_sub must be an int in [1, 1000], got {self.n_sub!r}")
        e = self.earth
        self.q = np.zeros(N_Q)
        self.q[eom.Q_MU] = e.mu_m3ps2
        self.q[eom.Q_RE] = e.radius_m
        self.q[eom.Q_OMEGA] = e.omega_radps
        self.q[eom.Q_J2] = e.j2 if e.use_j2 else 0.0
        self.q[eom.Q_GRAVITY] = 1.0 if self.gravity else 0.0
        self.q[eom.Q_AERO] = 1.0 if self.aero else 0.0
        self.q[eom.Q_SREF] = self.s_ref_m2
        self.atm = atmosphere_table()
        self.aero_tab = aero_table() if self.aero else np.zeros((2, 6))
        self._out = np.zeros(N_Y)
        self._fs = np.zeros(N_F)

    def set_inputs(
        self,
        alpha_rad: float,
        sigma_rad: float = 0.0,
        thrust_vac_n: float = 0.0,
        exit_area_m2: float = 0.0,
        mdot_kgps: float = 0.0,
    ) -> None:
        """The attitude and engines held over the next steps: angle of attack and bank [rad],
        vacuum thrust [N], nozzle exit area [m^2] and mass flow [kg/s] of the running
        engines."""
        for name, v in (("alpha_rad", alpha_rad), ("sigma_rad", sigma_rad)):
            if not math.isfinite(float(v)) or abs(float(v)) > math.pi:
                raise ValueError(f"{name} must be finite and within +-pi, got {v!r}")
        for name, v in (
            ("thrust_vac_n", thrust_vac_n),
            ("exit_area_m2", exit_area_m2),
            ("mdot_kgps", mdot_kgps),
        ):
            if not math.isfinite(float(v)) or float(v) < 0.0:
                raise ValueError(f"{name} must be finite and >= 0, got {v!r}")
        q = self.q
        q[eom.Q_ALPHA] = alpha_rad
        q[eom.Q_SIGMA] = sigma_rad
        q[eom.Q_T_VAC] = thrust_vac_n
        q[eom.Q_EXIT_AREA] = exit_area_m2
        q[eom.Q_MDOT] = mdot_kgps

    def step(self, y: np.ndarray, dt_s: float, check: bool = True) -> np.ndarray:
        """The state ``dt_s`` seconds (0 < dt_s <= 10) after ``y`` (a new array), the inputs
        held. ``check=False`` skips the input checks (a caller stepping its own states)."""
        dt = float(dt_s)
        if check:
            y = _state(y)
            if not (math.isfinite(dt) and 0.0 < dt <= 10.0):
                raise ValueError(f"dt_s must be in (0, 10] s, got {dt_s!r}")
        out = np.empty(N_Y)
        eom.advance(y, self.q, self.atm, self.aero_tab, dt, self.n_sub, out)
        return out

    def flight_state(self, y: np.ndarray, check: bool = True) -> FlightState:
        """The flight state of ``y`` (see :class:`FlightState`; ``check`` as for
        :meth:`step`)."""
        eom.flight_state(_state(y) if check else y, self.q, self.atm, self.aero_tab, self._fs)
        f = self._fs
        return FlightState(
            float(f[F_H]),
            float(f[F_V]),
            float(f[F_MACH]),
            float(f[F_QBAR]),
            float(f[F_RHO]),
            float(f[F_PA]),
            float(f[F_GAMMA]),
            float(f[F_CHI]),
            float(f[F_THRUST]),
            float(f[F_LIFT]),
            float(f[F_DRAG]),
        )


def _state(y) -> np.ndarray:
    """``y`` as the compiled equations read it, checked: (r, V, m), finite, the position off
    the Earth's centre, the speed and the mass above zero."""
    a = np.ascontiguousarray(y, dtype=np.float64)
    if a.shape != (N_Y,) or not np.all(np.isfinite(a)):
        raise ValueError(f"y must be a finite state (r, V, m) of shape ({N_Y},), got {y!r}")
    if not (np.any(a[:3] != 0.0) and np.any(a[3:6] != 0.0) and a[6] > 0.0):
        raise ValueError(
            "y must have a position off the Earth's centre, a speed above 0 (the aerodynamic "
            f"and thrust directions follow the velocity) and a mass above 0, got {y!r}"
        )
    return a


def initial_state(
    earth: Earth,
    altitude_m: float,
    speed_mps: float,
    gamma_rad: float,
    heading_rad: float = math.pi / 2,
    latitude_rad: float = 0.0,
    longitude_rad: float = 0.0,
    mass_kg: float = 1.0,
) -> np.ndarray:
    """The state (r, V, m) in the Earth-fixed frame: position at ``altitude_m`` above the
    sphere at the given latitude and longitude, velocity relative to the rotating Earth of
    ``speed_mps`` at flight-path angle ``gamma_rad`` above the local horizontal and heading
    ``heading_rad`` from north towards east (default due east)."""
    _positive("mass_kg", mass_kg)
    _positive("speed_mps", speed_mps)
    for name, v in (
        ("gamma_rad", gamma_rad),
        ("heading_rad", heading_rad),
        ("latitude_rad", latitude_rad),
        ("longitude_rad", longitude_rad),
    ):
        if not math.isfinite(float(v)) or abs(float(v)) > 2.0 * math.pi:
            raise ValueError(f"{name} must be finite and within +-2 pi, got {v!r}")
    if abs(gamma_rad) > math.pi / 2 or abs(latitude_rad) > math.pi / 2:
        raise ValueError(
            f"gamma_rad and latitude_rad must be within +-pi/2, got {gamma_rad!r}, {latitude_rad!r}"
        )
    if not math.isfinite(altitude_m) or altitude_m < -earth.radius_m / 2:
        raise ValueError(
            f"altitude_m must be finite and above the Earth's centre, got {altitude_m!r}"
        )
    rr = earth.radius_m + altitude_m
    cl, sl = math.cos(latitude_rad), math.sin(latitude_rad)
    co, so = math.cos(longitude_rad), math.sin(longitude_rad)
    up = np.array([cl * co, cl * so, sl])
    east = np.array([-so, co, 0.0])
    north = np.array([-sl * co, -sl * so, cl])
    hor = math.cos(gamma_rad) * (math.cos(heading_rad) * north + math.sin(heading_rad) * east)
    v = speed_mps * (hor + math.sin(gamma_rad) * up)
    return np.concatenate([rr * up, v, [mass_kg]])


def inertial(y: np.ndarray, t_s: float, earth: Earth) -> tuple[np.ndarray, np.ndarray]:
    """Position and velocity of state ``y`` at time ``t_s`` [s] in the inertial frame that
    coincides with the Earth-fixed one at t = 0 (Z along the rotation axis)."""
    om = earth.omega_radps
    c, s = math.cos(om * t_s), math.sin(om * t_s)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    r = np.asarray(y[:3], dtype=float)
    v = np.asarray(y[3:6], dtype=float) + np.cross([0.0, 0.0, om], r)
    return rot @ r, rot @ v
