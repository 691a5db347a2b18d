"""Equivalent mechanical (spring-mass-dashpot) model of propellant slosh in one tank.

Thesis section 3.4 (eqs. 3.38-3.43), Abramson (1966, NASA SP-106), Dodge (2000).

The liquid settles in the specific-force field ``f`` (non-gravitational acceleration, body frame,
m/s^2): "up" is along ``+f`` and the restoring acceleration of the free surface is ``|f|`` (not g).
Two shapes of settled liquid are modelled, chosen by the angle between ``f`` and the tank axis
(body X for the horizontal FSSC-12 tanks):

* ``"axial"`` (angle < 45 deg, powered ascent): the liquid is an upright circular cylinder of
  radius R and height h = V / (pi R^2) sitting on the end cap opposite to ``f``. Closed forms
  (SP-106 ch. 6, Dodge 2000 ch. 3), xi_n the roots of J1'(xi) = 0::

      omega_n^2 = (|f| / R) xi_n tanh(xi_n h / R)
      m_n / m_F = 2 R tanh(xi_n h / R) / (xi_n (xi_n^2 - 1) h)
      h_n       = h / 2 - (2 R / xi_n) tanh(xi_n h / (2 R))      (along +f, from the liquid COM)

  Both transverse directions share the parameters (axisymmetry).
* ``"transverse"`` (angle >= 45 deg): the thesis's rectangular-canal approximation (eqs. 3.43a-f):
  a rectangle of length l = tank length, the true fill depth h of the horizontal cylinder and the
  width that keeps the liquid volume. With k_n = (2n - 1) pi / l::

      omega_n^2 = |f| k_n tanh(k_n h),   m_n / m_F = 8 tanh(k_n h) / ((2n-1)^3 pi^3 h / l)
      h_n       = h / 2 - (2 / k_n) tanh(k_n h / 2)

  (Eq. 3.43e prints the spring constant with (2n-1) pi^2 in the denominator; k_n = m_n omega_n^2
  gives (2n-1)^2 pi^2. The two agree for n = 1 only; the code uses k_n = m_n omega_n^2.)
  The slosh masses move along the tank axis (direction 1, the thesis's longitudinal slosh). The
  thesis does not model lateral slosh; here direction 2 (across the tank) keeps the same masses
  and heights and takes the natural frequency of the lateral canal: a rectangle as long as the
  free-surface chord, with depth A / chord (A the wetted cross-section area).

Equivalence conditions (thesis eqs. 3.38-3.40, hold to rounding by construction):

* 3.38  m_F = m_0 + sum m_n
* 3.40  m_0 h_0 + sum m_n h_n = 0  (heights along +f from the liquid COM)
* 3.39  I_F = I_0 + m_0 h_0^2 + sum m_n h_n^2 about axes through the liquid COM transverse to
  ``f``; the code states it as a tensor about the liquid COM:
  ``liquid_inertia = fixed_inertia + m_0 P(d_0) + sum m_n P(d_n)``, P(d) = |d|^2 I - d d^T.
  ``liquid_inertia`` (I_F) is: transverse case, eq. 3.43f's effective pitch inertia about the axis
  transverse to both ``f`` and the slosh direction, the frozen liquid's inertia about the other
  axes; axial case, the frozen liquid's inertia (assumption: SP-106 gives only a one-mode fit for
  the effective pitch inertia of an upright cylinder; using the frozen value keeps the vehicle
  inertia of the mass model unchanged and I_0 > 0). In a nearly empty canal (h / l < ~0.1) eq.
  3.43f can leave I_0 slightly indefinite (the thesis notes the model degrades for h / l < 0.5);
  the vehicle inertia that contains it stays positive definite.

Damping (thesis eqs. 3.41, c_n = 2 m_n omega_n zeta_n): zeta = C (nu / (d^1.5 sqrt(|f|)))^0.5 with
C = 1, d the tank dimension along the slosh direction (tank length for direction 1 of the transverse
case, free-surface chord for its direction 2, diameter 2R for the axial case). The thesis states
it for rectangular containers with h / d <= 1. Outside that range (axial case; deep canal) the same
expression is used as a documented extrapolation (it does not depend on h, so it is continuous
at the boundary) and ``damping_in_range`` is False. ``damping`` may instead be a number (zeta for
every mode, e.g. a baffled tank).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

__all__ = [
    "J1_PRIME_ZEROS",
    "LO2_KINEMATIC_VISCOSITY",
    "SloshModes",
    "axial_mode_params",
    "canal_mode_params",
    "slosh_modes",
    "slosh_damping_ratio",
]

#: Roots of J1'(xi) = 0 (scipy.special.jnp_zeros(1, 12)).
J1_PRIME_ZEROS = np.array(
    [
        1.8411837813406595,
        5.3314427735250325,
        8.536316366346286,
        11.706004902592063,
        14.863588633909034,
        18.015527862681804,
        21.164369859188792,
        24.311326857210776,
        27.457050571059245,
        30.601922972669094,
        33.746182898667385,
        36.88998740923681,
    ]
)

#: Kinematic viscosity of saturated liquid oxygen near 90 K [m^2/s] (mu ~ 1.9e-4 Pa s,
#: rho ~ 1140 kg/m^3; order-of-magnitude value, the damping it gives is ~1e-4).
LO2_KINEMATIC_VISCOSITY = 1.7e-7

_MAX_MODES = J1_PRIME_ZEROS.size
_AXIAL_CONE_RAD = math.pi / 4.0


@njit(cache=True)
def axial_mode_params(radius, liquid_height, liquid_mass, f_axial, n_modes, out):
    """Upright circular cylinder slosh modes (SP-106 / Dodge closed forms), numba-callable.

    Args:
        radius: tank radius R [m], > 0.
        liquid_height: liquid height h along the specific force [m], > 0.
        liquid_mass: liquid mass m_F [kg], > 0.
        f_axial: restoring specific force |f| [m/s^2], > 0.
        n_modes: number of modes, 1..12.
        out: float64 array (n_modes, 4) filled with [m_n kg, h_n m, omega_n rad/s, k_n N/m];
            h_n is along +f from the liquid COM.

    Returns:
        (m_0, h_0): fixed mass [kg] and its height along +f from the liquid COM [m].
    """
    if radius <= 0.0 or liquid_height <= 0.0 or liquid_mass <= 0.0 or f_axial <= 0.0:
        raise ValueError(
            "axial_mode_params: radius, liquid_height, liquid_mass, f_axial must be > 0"
        )
    if n_modes < 1 or n_modes > 12:
        raise ValueError("axial_mode_params: n_modes must be in [1, 12]")
    sum_m = 0.0
    sum_mh = 0.0
    for n in range(n_modes):
        xi = J1_PRIME_ZEROS[n]
        th = math.tanh(xi * liquid_height / radius)
        m_n = liquid_mass * 2.0 * radius * th / (xi * (xi * xi - 1.0) * liquid_height)
        h_n = 0.5 * liquid_height - 2.0 * radius / xi * math.tanh(0.5 * xi * liquid_height / radius)
        w2 = f_axial / radius * xi * th
        out[n, 0] = m_n
        out[n, 1] = h_n
        out[n, 2] = math.sqrt(w2)
        out[n, 3] = m_n * w2
        sum_m += m_n
        sum_mh += m_n * h_n
    m0 = liquid_mass - sum_m
    return m0, -sum_mh / m0


@njit(cache=True)
def canal_mode_params(length, liquid_height, liquid_mass, f_transverse, n_modes, out):
    """Rectangular canal slosh modes (thesis eqs. 3.43a-c,e), numba-callable.

    Args:
        length: canal length l along the slosh direction [m], > 0.
        liquid_height: fill depth h [m], > 0.
        liquid_mass: liquid mass m_F [kg], > 0.
        f_transverse: restoring specific force |f| [m/s^2], > 0.
        n_modes: number of modes, >= 1.
        out: float64 array (n_modes, 4) filled with [m_n kg, h_n m, omega_n rad/s, k_n N/m].

    Returns:
        (m_0, h_0): fixed mass [kg] and its height along +f from the liquid COM [m].
    """
    if length <= 0.0 or liquid_height <= 0.0 or liquid_mass <= 0.0 or f_transverse <= 0.0:
        raise ValueError("canal_mode_params: length, liquid_height, liquid_mass, f must be > 0")
    if n_modes < 1:
        raise ValueError("canal_mode_params: n_modes must be >= 1")
    sum_m = 0.0
    sum_mh = 0.0
    for n in range(n_modes):
        odd = 2.0 * n + 1.0
        kn = odd * math.pi / length
        th = math.tanh(kn * liquid_height)
        m_n = liquid_mass * 8.0 * th / (odd**3 * math.pi**3 * liquid_height / length)
        h_n = 0.5 * liquid_height - 2.0 / kn * math.tanh(0.5 * kn * liquid_height)
        w2 = f_transverse * kn * th
        out[n, 0] = m_n
        out[n, 1] = h_n
        out[n, 2] = math.sqrt(w2)
        out[n, 3] = m_n * w2
        sum_m += m_n
        sum_mh += m_n * h_n
    m0 = liquid_mass - sum_m
    return m0, -sum_mh / m0


def canal_inertia_factor(h_over_l: float, n_terms: int = 200) -> float:
    """Eq. 3.43f's ratio of effective to frozen pitch inertia of liquid in a rectangular canal.

    I_eff / I_rigid = 1 - 4 / (1 + r^2) + 768 / (pi^5 r (1 + r^2)) sum tanh((2n-1) pi r / 2) /
    (2n-1)^5, r = h / l, I_rigid = m_F (h^2 + l^2) / 12.
    """
    r = h_over_l
    odd = 2.0 * np.arange(n_terms) + 1.0
    s = float(np.sum(np.tanh(odd * math.pi * r / 2.0) / odd**5))
    return 1.0 - 4.0 / (1.0 + r * r) + 768.0 / (math.pi**5 * r * (1.0 + r * r)) * s


def slosh_damping_ratio(kinematic_viscosity: float, dimension: float, f_mag: float) -> float:
    """Eq. 3.41 with C = 1, exponent 0.5: zeta = (nu / (d^1.5 sqrt(|f|)))^0.5 [-]."""
    return math.sqrt(kinematic_viscosity / (dimension**1.5 * math.sqrt(f_mag)))


def _segment_integrals(radius: float, depth: float) -> tuple[float, float, float, float]:
    """Area and moments of a circular segment of fill depth ``depth`` (Gauss-Legendre in phi).

    With z measured from the circle centre towards the liquid (the segment is z in [R - depth, R])
    and y across: returns (A, int z dA, int z^2 dA, int y^2 dA) [m^2, m^3, m^4, m^4].
    """
    phi0 = math.acos(max(-1.0, min(1.0, (radius - depth) / radius)))
    x, w = np.polynomial.legendre.leggauss(48)
    phi = 0.5 * phi0 * (x + 1.0)
    w = 0.5 * phi0 * w
    s, c = np.sin(phi), np.cos(phi)
    r2, r3, r4 = radius**2, radius**3, radius**4
    area = float(np.sum(w * 2.0 * r2 * s * s))
    mz = float(np.sum(w * 2.0 * r3 * c * s * s))
    izz = float(np.sum(w * 2.0 * r4 * c * c * s * s))
    iyy = float(np.sum(w * (2.0 / 3.0) * r4 * s**4))
    return area, mz, izz, iyy


def _segment_depth(radius: float, area: float) -> float:
    """Fill depth of a horizontal circular cylinder whose wetted cross-section is ``area``."""
    full = math.pi * radius**2
    lo, hi = 0.0, 2.0 * radius
    target = min(max(area, 0.0), full)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        phi = math.acos((radius - mid) / radius)
        a = radius**2 * (phi - math.sin(phi) * math.cos(phi))
        if a < target:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-15 * radius:
            break
    return 0.5 * (lo + hi)


def _parallel(d: np.ndarray) -> np.ndarray:
    return float(d @ d) * np.eye(3) - np.outer(d, d)


def _ro(a) -> np.ndarray:
    arr = np.array(a, dtype=np.float64)
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True)
class SloshModes:
    """Equivalent mechanical slosh model of one tank (body frame B: X fwd, Y right, Z down).

    Per-mode arrays have ``n`` rows; per-direction arrays have a second axis of 2 (the two
    directions ``directions_b`` transverse to the specific force).

    Attributes:
        case: "axial" (upright cylinder) or "transverse" (rectangular canal).
        up_b: unit vector along the specific force (liquid "up") [-].
        directions_b: (2, 3) unit slosh directions, orthonormal, transverse to ``up_b``.
        liquid_mass: m_F [kg]; liquid_com_b: liquid COM (3,) [m]; liquid_height: h [m].
        liquid_inertia: I_F (3, 3) effective liquid inertia about the liquid COM [kg m^2].
        mass: m_n (n,) [kg]; height: h_n (n,) along ``up_b`` from the liquid COM [m];
        position_b: attachment points (n, 3) [m].
        omega: natural frequencies (n, 2) [rad/s]; spring_k: k_n (n, 2) [N/m];
        damping_ratio: zeta_n (n, 2) [-]; damping_c: c_n = 2 m_n omega_n zeta_n (n, 2) [N s/m].
        fixed_mass: m_0 [kg]; fixed_height: h_0 [m]; fixed_position_b: (3,) [m];
        fixed_inertia: I_0 (3, 3) about ``fixed_position_b`` [kg m^2].
        damping_in_range: whether eq. 3.41 was used inside its stated validity range.
        specific_force: |f| [m/s^2].
    """

    case: str
    up_b: np.ndarray
    directions_b: np.ndarray
    liquid_mass: float
    liquid_com_b: np.ndarray
    liquid_height: float
    liquid_inertia: np.ndarray
    mass: np.ndarray
    height: np.ndarray
    position_b: np.ndarray
    omega: np.ndarray
    spring_k: np.ndarray
    damping_ratio: np.ndarray
    damping_c: np.ndarray
    fixed_mass: float
    fixed_height: float
    fixed_position_b: np.ndarray
    fixed_inertia: np.ndarray
    damping_in_range: bool
    specific_force: float

    @property
    def n_modes(self) -> int:
        return int(self.mass.size)

    def equivalence_residuals(self) -> dict[str, float]:
        """Residuals of eqs. 3.38 [kg], 3.40 [kg m] and 3.39 (tensor, max abs) [kg m^2]."""
        mass_res = self.liquid_mass - self.fixed_mass - float(np.sum(self.mass))
        com = self.fixed_mass * self.fixed_position_b + self.mass @ self.position_b
        com_res = com - (self.fixed_mass + float(np.sum(self.mass))) * self.liquid_com_b
        height_res = self.fixed_mass * self.fixed_height + float(self.mass @ self.height)
        inertia = self.fixed_inertia + self.fixed_mass * _parallel(
            self.fixed_position_b - self.liquid_com_b
        )
        for m, p in zip(self.mass, self.position_b, strict=True):
            inertia = inertia + m * _parallel(p - self.liquid_com_b)
        return {
            "mass": abs(mass_res),
            "com": float(np.max(np.abs(com_res))),
            "height": abs(height_res),
            "inertia": float(np.max(np.abs(inertia - self.liquid_inertia))),
        }


def _tank_axis(tank) -> np.ndarray:
    axis = np.asarray(getattr(tank, "axis_b", (1.0, 0.0, 0.0)), dtype=np.float64)
    return axis / np.linalg.norm(axis)


def slosh_modes(
    tank,
    mass_used: float,
    specific_force_b,
    n_modes: int = 3,
    damping: str | float = "eq3.41",
    kinematic_viscosity: float = LO2_KINEMATIC_VISCOSITY,
) -> SloshModes:
    """Slosh modes of the liquid left in ``tank`` settled in the specific-force field.

    Args:
        tank: object with ``length``, ``radius`` [m], ``density`` [kg/m^3], ``position`` (3,) body
            frame centre of the tank [m] and optionally ``axis_b`` (default body X), e.g.
            ``spaceplane_env.mass.CylindricalTank``.
        mass_used: liquid already expelled from this tank [kg], in [0, full mass).
        specific_force_b: non-gravitational acceleration of the vehicle (3,) body frame [m/s^2];
            its magnitude must be > 0 (the model needs settled liquid).
        n_modes: number of modes, 1..12.
        damping: "eq3.41" (thesis eq. 3.41) or a damping ratio zeta >= 0 for all modes.
        kinematic_viscosity: nu [m^2/s] for eq. 3.41, > 0.

    Returns:
        SloshModes (see its docstring); equivalence conditions 3.38-3.40 hold to rounding.
    """
    length, radius, density = float(tank.length), float(tank.radius), float(tank.density)
    if not (length > 0.0 and radius > 0.0 and density > 0.0):
        raise ValueError("tank: length, radius and density must be > 0")
    full_mass = density * math.pi * radius**2 * length
    mass_used = float(mass_used)
    if not (0.0 <= mass_used < full_mass):
        raise ValueError(f"mass_used must be in [0, {full_mass:.6g}) kg, got {mass_used!r}")
    if isinstance(n_modes, bool) or not (
        isinstance(n_modes, int | np.integer) and 1 <= n_modes <= _MAX_MODES
    ):
        raise ValueError(f"n_modes must be an integer in [1, {_MAX_MODES}], got {n_modes!r}")
    f_b = np.asarray(specific_force_b, dtype=np.float64).reshape(3)
    with np.errstate(over="ignore"):
        f_mag = float(np.linalg.norm(f_b))
    # 1e6 m/s^2 (1e5 g) bounds any vehicle's specific force; beyond, the norm may overflow
    if not (np.all(np.isfinite(f_b)) and 1e-9 < f_mag <= 1e6):
        raise ValueError(
            f"specific_force_b must be finite with magnitude in (1e-9, 1e6] m/s^2, got {f_mag:.6g}"
        )
    if isinstance(damping, str):
        if damping != "eq3.41":
            raise ValueError(f"damping must be 'eq3.41' or a number >= 0, got {damping!r}")
        if not kinematic_viscosity > 0.0:
            raise ValueError("kinematic_viscosity must be > 0 m^2/s")
        zeta_fixed = None
    else:
        zeta_fixed = float(damping)
        if not (zeta_fixed >= 0.0 and math.isfinite(zeta_fixed)):
            raise ValueError(f"damping ratio must be a finite number >= 0, got {damping!r}")

    axis = _tank_axis(tank)
    centre = np.asarray(tank.position, dtype=np.float64).reshape(3)
    up = f_b / f_mag
    m_f = full_mass - mass_used
    volume = m_f / density
    cos_axis = float(up @ axis)
    params = np.empty((n_modes, 4))
    omega = np.empty((n_modes, 2))

    if abs(cos_axis) >= math.cos(_AXIAL_CONE_RAD):
        case = "axial"
        h = volume / (math.pi * radius**2)
        side = math.copysign(1.0, cos_axis)
        # Liquid sits on the end cap opposite to f; geometry along the tank axis.
        com = centre + side * axis * (-0.5 * length + 0.5 * h)
        m0, h0 = axial_mode_params(radius, h, m_f, f_mag, n_modes, params)
        omega[:, 0] = omega[:, 1] = params[:, 2]
        k = np.repeat(params[:, 3:4], 2, axis=1)
        e1 = np.array([0.0, 0.0, 1.0]) - up[2] * up
        if np.linalg.norm(e1) < 1e-6:
            e1 = np.array([1.0, 0.0, 0.0]) - up[0] * up
        e1 /= np.linalg.norm(e1)
        dims = (2.0 * radius, 2.0 * radius)
        in_range = False
        i_axis = 0.5 * m_f * radius**2
        i_trans = m_f * (radius**2 / 4.0 + h**2 / 12.0)
        liquid_inertia = i_trans * (np.eye(3) - np.outer(axis, axis)) + i_axis * np.outer(
            axis, axis
        )
    else:
        case = "transverse"
        area = volume / length
        depth = _segment_depth(radius, area)
        a_seg, mz, izz, iyy = _segment_integrals(radius, depth)
        zc = mz / a_seg
        down = -(up - cos_axis * axis)
        down /= np.linalg.norm(down)
        com = centre + zc * down
        m0, h0 = canal_mode_params(length, depth, m_f, f_mag, n_modes, params)
        k = np.empty((n_modes, 2))
        omega[:, 0] = params[:, 2]
        k[:, 0] = params[:, 3]
        # A brim-full tank has no free-surface chord; the floor keeps the lateral canal finite.
        chord = max(2.0 * math.sqrt(max(radius**2 - (radius - depth) ** 2, 0.0)), 0.2 * radius)
        lat = np.empty((n_modes, 4))
        canal_mode_params(chord, area / chord, m_f, f_mag, n_modes, lat)
        omega[:, 1] = lat[:, 2]
        k[:, 1] = params[:, 0] * lat[:, 2] ** 2
        e1 = axis - cos_axis * up
        e1 /= np.linalg.norm(e1)
        dims = (length, chord)
        in_range = depth / length <= 1.0
        lateral = np.cross(e1, up)
        rho_l = density * length
        i_polar = rho_l * (izz + iyy - a_seg * zc**2)
        i_up = rho_l * iyy + m_f * length**2 / 12.0
        # Eq. 3.43f replaces the pitch inertia (axis across the canal) by the effective one.
        i_lat = m_f * (depth**2 + length**2) / 12.0 * canal_inertia_factor(depth / length)
        liquid_inertia = (
            i_polar * np.outer(axis, axis)
            + i_lat * np.outer(lateral, lateral)
            + i_up * np.outer(down, down)
        )
        h = depth
    e2 = np.cross(e1, up)
    directions = np.vstack([e1, e2])

    if zeta_fixed is None:
        zeta = np.array(
            [slosh_damping_ratio(kinematic_viscosity, d, f_mag) for d in dims], dtype=np.float64
        )
        zeta = np.tile(zeta, (n_modes, 1))
    else:
        zeta = np.full((n_modes, 2), zeta_fixed)
        in_range = True
    m_n = params[:, 0].copy()
    h_n = params[:, 1].copy()
    pos = com[None, :] + h_n[:, None] * up[None, :]
    fixed_pos = com + h0 * up
    fixed_inertia = liquid_inertia - m0 * _parallel(fixed_pos - com)
    for mass_i, p in zip(m_n, pos, strict=True):
        fixed_inertia = fixed_inertia - mass_i * _parallel(p - com)
    c = 2.0 * m_n[:, None] * omega * zeta
    return SloshModes(
        case=case,
        up_b=_ro(up),
        directions_b=_ro(directions),
        liquid_mass=m_f,
        liquid_com_b=_ro(com),
        liquid_height=h,
        liquid_inertia=_ro(liquid_inertia),
        mass=_ro(m_n),
        height=_ro(h_n),
        position_b=_ro(pos),
        omega=_ro(omega),
        spring_k=_ro(k),
        damping_ratio=_ro(zeta),
        damping_c=_ro(c),
        fixed_mass=float(m0),
        fixed_height=float(h0),
        fixed_position_b=_ro(fixed_pos),
        fixed_inertia=_ro(0.5 * (fixed_inertia + fixed_inertia.T)),
        damping_in_range=bool(in_range),
        specific_force=f_mag,
    )
