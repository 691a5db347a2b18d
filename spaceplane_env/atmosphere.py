"""US Standard Atmosphere 1976 (0-100 km geometric altitude) and gravity (thesis eq. 4.3).

Below 86 km the 1976 standard is a set of geopotential layers with linear molecular-scale
temperature ``T_M`` and constant sea-level molecular weight ``M0``; pressure follows from the
closed-form integration of the hydrostatic equation in each layer. Between 80 and 86 km the
kinetic temperature is ``T = T_M * M/M0`` with the tabulated ratio ``M/M0`` of the standard's
Table 8 (it falls to 0.999579 at 86 km), so ``T`` is continuous with the layer above.

Above 86 km the standard changes form: the mean molecular weight varies with altitude
(dissociation and diffusive separation of O2/O) and the kinetic temperature is given in
geometric altitude: isothermal at 186.8673 K from 86 to 91 km, then an elliptical segment
``T = Tc + A sqrt(1 - ((Z - 91 km)/a)^2)`` up to 110 km. The pressure and density above 86 km
come from the standard's own hydrostatic/diffusion integration, which we do not repeat: they
are carried over as the 1976 tabulation at 0.5 km steps (``_UPPER_TABLE``) and interpolated
with a monotone cubic (PCHIP) in ``ln p`` and ``ln rho``. Carrying the table, rather than
extending the constant-``M0`` formula, is what keeps the M20 design point (about 86-87 km)
right: the naive extension of the 84.852 km' layer is off by several per cent at 100 km.

Speed of sound: ``a = sqrt(gamma R* T_M / M0)`` below 86 km (the standard's definition) and
``a = sqrt(gamma p / rho)`` above, with gamma = 1.4 as in thesis section 4.2; the two agree
at 86 km to the table's digits.

Units: altitude [m, geometric], temperature [K], pressure [Pa], density [kg/m^3],
speed of sound [m/s], gravity [m/s^2].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import PchipInterpolator

# --- US76 constants (NOAA/NASA/USAF 1976, section 1.2) -----------------------------------
G0_MPS2 = 9.80665
R_STAR = 8.31432e3  # universal gas constant [J / (kmol K)] as the 1976 standard defines it
M0_KGPKMOL = 28.9644  # sea-level mean molecular weight [kg/kmol]
R_EARTH_US76_M = 6.356766e6  # effective earth radius for geopotential altitude [m]
GAMMA_AIR = 1.4
H_MIN_M = 0.0
H_MAX_M = 100_000.0

# Geopotential layer bases [m'] and molecular-scale temperature gradients [K/m'].
_HB = np.array([0.0, 11_000.0, 20_000.0, 32_000.0, 47_000.0, 51_000.0, 71_000.0, 84_852.0])
_LB = np.array([-6.5e-3, 0.0, 1.0e-3, 2.8e-3, 0.0, -2.8e-3, -2.0e-3])


def _layer_bases() -> tuple[np.ndarray, np.ndarray]:
    t = [288.15]
    p = [101_325.0]
    for i, lam in enumerate(_LB):
        dh = _HB[i + 1] - _HB[i]
        t_top = t[i] + lam * dh
        if lam == 0.0:
            p_top = p[i] * np.exp(-G0_MPS2 * M0_KGPKMOL * dh / (R_STAR * t[i]))
        else:
            p_top = p[i] * (t[i] / t_top) ** (G0_MPS2 * M0_KGPKMOL / (R_STAR * lam))
        t.append(t_top)
        p.append(p_top)
    return np.array(t), np.array(p)


_TB, _PB = _layer_bases()

# M/M0 between 80 and 86 km geometric (US76 Table 8), 0.5 km steps.
_MRATIO_Z_M = np.arange(80_000.0, 86_000.1, 500.0)
_MRATIO = np.array(
    [
        1.000000,
        0.999996,
        0.999989,
        0.999971,
        0.999941,
        0.999909,
        0.999870,
        0.999829,
        0.999786,
        0.999741,
        0.999694,
        0.999641,
        0.999579,
    ]
)

# US76 tabulation above 86 km (geometric): Z [m], p [Pa], rho [kg/m^3].
# Source: U.S. Standard Atmosphere, 1976 (NOAA-S/T 76-1562), Table I, 0.5 km steps.
_UPPER_TABLE = np.array(
    [
        [86_000.0, 3.7338e-01, 6.9580e-06],
        [86_500.0, 3.4163e-01, 6.3660e-06],
        [87_000.0, 3.1259e-01, 5.8240e-06],
        [87_500.0, 2.8602e-01, 5.3280e-06],
        [88_000.0, 2.6173e-01, 4.8750e-06],
        [88_500.0, 2.3951e-01, 4.4600e-06],
        [89_000.0, 2.1919e-01, 4.0810e-06],
        [89_500.0, 2.0060e-01, 3.7340e-06],
        [90_000.0, 1.8359e-01, 3.4160e-06],
        [90_500.0, 1.6804e-01, 3.1260e-06],
        [91_000.0, 1.5381e-01, 2.8600e-06],
        [91_500.0, 1.4078e-01, 2.6160e-06],
        [92_000.0, 1.2887e-01, 2.3930e-06],
        [92_500.0, 1.1798e-01, 2.1880e-06],
        [93_000.0, 1.0801e-01, 2.0000e-06],
        [93_500.0, 9.8896e-02, 1.8280e-06],
        [94_000.0, 9.0560e-02, 1.6700e-06],
        [94_500.0, 8.2937e-02, 1.5260e-06],
        [95_000.0, 7.5966e-02, 1.3930e-06],
        [95_500.0, 6.9592e-02, 1.2730e-06],
        [96_000.0, 6.3765e-02, 1.1620e-06],
        [96_500.0, 5.8439e-02, 1.0610e-06],
        [97_000.0, 5.3571e-02, 9.6850e-07],
        [97_500.0, 4.9122e-02, 8.8420e-07],
        [98_000.0, 4.5057e-02, 8.0710e-07],
        [98_500.0, 4.1342e-02, 7.3670e-07],
        [99_000.0, 3.7948e-02, 6.7250e-07],
        [99_500.0, 3.4846e-02, 6.1390e-07],
        [100_000.0, 3.2011e-02, 5.6040e-07],
    ]
)
_Z86_M = 86_000.0
_T86_K = 186.8673  # isothermal 86-91 km (US76 eq. 30 region)
_Z91_M = 91_000.0
_TC_K = 263.1905
_A_ELLIPSE_K = -76.3232
_a_ELLIPSE_M = -19_942.9

_LNP_UPPER = PchipInterpolator(_UPPER_TABLE[:, 0], np.log(_UPPER_TABLE[:, 1]))
_LNRHO_UPPER = PchipInterpolator(_UPPER_TABLE[:, 0], np.log(_UPPER_TABLE[:, 2]))


@dataclass(frozen=True)
class Atmosphere:
    """Atmospheric state at a geometric altitude (floats for scalar input, else arrays).

    temperature [K] (kinetic), pressure [Pa], density [kg/m^3], speed_of_sound [m/s].
    """

    temperature: float | np.ndarray
    pressure: float | np.ndarray
    density: float | np.ndarray
    speed_of_sound: float | np.ndarray


def _check_altitude(h_m, name: str = "h_m") -> np.ndarray:
    """``h_m`` as a float array, or ValueError naming ``name`` and the model range."""
    h = np.asarray(h_m, dtype=np.float64)
    ok = np.isfinite(h) & (h >= H_MIN_M) & (h <= H_MAX_M)
    if not np.all(ok):
        bad = float(h[~ok].ravel()[0])
        raise ValueError(
            f"{name} must be in [{H_MIN_M:.0f}, {H_MAX_M:.0f}] m (geometric altitude, the "
            f"model range), got {bad!r}"
        )
    return h


def geopotential_altitude(z_m) -> np.ndarray:
    """Geopotential altitude [m'] for geometric altitude ``z_m`` [m] (US76 eq. 18), for
    0 <= z_m <= 100 km (ValueError naming ``z_m`` otherwise, as :func:`us76`)."""
    z = _check_altitude(z_m, "z_m")
    return R_EARTH_US76_M * z / (R_EARTH_US76_M + z)


def us76(h_m) -> Atmosphere:
    """US Standard Atmosphere 1976 at geometric altitude ``h_m`` [m], 0 <= h_m <= 100 km.

    Accepts scalars or arrays (any shape); returns floats for scalar input.
    Raises ValueError naming ``h_m`` outside [0, 100000] m or for non-finite input.
    """
    scalar = np.ndim(h_m) == 0
    z = _check_altitude(h_m)
    temperature = np.empty_like(z)
    pressure = np.empty_like(z)
    density = np.empty_like(z)
    sound = np.empty_like(z)

    low = z <= _Z86_M
    if np.any(low):
        zl = z[low]
        hg = geopotential_altitude(zl)
        i = np.clip(np.searchsorted(_HB, hg, side="right") - 1, 0, len(_LB) - 1)
        lam = _LB[i]
        dh = hg - _HB[i]
        t_m = _TB[i] + lam * dh
        iso = lam == 0.0
        p = np.empty_like(zl)
        p[iso] = _PB[i[iso]] * np.exp(-G0_MPS2 * M0_KGPKMOL * dh[iso] / (R_STAR * _TB[i[iso]]))
        grad = ~iso
        p[grad] = _PB[i[grad]] * (_TB[i[grad]] / t_m[grad]) ** (
            G0_MPS2 * M0_KGPKMOL / (R_STAR * lam[grad])
        )
        ratio = np.interp(zl, _MRATIO_Z_M, _MRATIO, left=1.0, right=_MRATIO[-1])
        temperature[low] = t_m * ratio
        pressure[low] = p
        density[low] = p * M0_KGPKMOL / (R_STAR * t_m)
        sound[low] = np.sqrt(GAMMA_AIR * R_STAR * t_m / M0_KGPKMOL)

    high = ~low
    if np.any(high):
        zh = z[high]
        t = np.full_like(zh, _T86_K)
        ell = zh > _Z91_M
        xi = (zh[ell] - _Z91_M) / _a_ELLIPSE_M
        t[ell] = _TC_K + _A_ELLIPSE_K * np.sqrt(1.0 - xi * xi)
        p = np.exp(_LNP_UPPER(zh))
        rho = np.exp(_LNRHO_UPPER(zh))
        temperature[high] = t
        pressure[high] = p
        density[high] = rho
        sound[high] = np.sqrt(GAMMA_AIR * p / rho)

    if scalar:
        return Atmosphere(float(temperature), float(pressure), float(density), float(sound))
    return Atmosphere(temperature, pressure, density, sound)


# --- Gravity, thesis eq. 4.3 ------------------------------------------------------------
R0_GRAVITY_M = 6.378137e6  # radius at which g = g0 (thesis section 4.1)


def gravity(h_m) -> float | np.ndarray:
    """Gravitational acceleration [m/s^2] at altitude ``h_m`` [m]: g0 R0^2 / (R0 + h)^2.

    Thesis eq. 4.3 with g0 = 9.80665 m/s^2 and R0 = 6378.137 km. Valid range as the
    atmosphere: 0 <= h_m <= 100 km (ValueError naming ``h_m`` otherwise).
    """
    scalar = np.ndim(h_m) == 0
    h = _check_altitude(h_m)
    g = G0_MPS2 * R0_GRAVITY_M**2 / (R0_GRAVITY_M + h) ** 2
    return float(g) if scalar else g
