"""Ascent guidance: the angle of attack that flies the design points' Mach-altitude profile.

The nominal attitude profile is Table 2.3's: ``alpha_ref(M)``, zero sideslip and bank
(:func:`spaceplane_env.mission.design_point`, PCHIP between the design points). Flown open
loop it does not climb as the design points do (docs/ascent.md: at Mach 20 the vehicle is
17 km low), so the closed-loop option adds a correction on the altitude error against the
profile ``h_ref(M)`` and on the climb-rate error:

    alpha = alpha_ref(M) + k_h (h_ref(M) - h) + k_hdot (h_ref'(M) dM/dt - dh/dt)

clipped to ``[alpha_min, alpha_max]`` and rate-limited to ``alpha_rate_dps`` (:meth:`step`):
an engine out changes dM/dt, and so the climb rate the profile asks for, at once, and an
attitude loop follows a command of a few degrees per second, not a jump.
``h_ref'(M) dM/dt`` is the climb rate that keeps the vehicle on the profile at its current
acceleration. The gains place the altitude loop's
poles near 0.07 rad/s with damping about 0.7 at the vertical acceleration per radian of
alpha that thrust and lift give (about 23-32 m/s^2/rad over the ascent).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np
from numba import njit

from spaceplane_env.mission import MACH_MAX, MACH_MIN

__all__ = ["ProfileGuidance", "command", "reference", "reference_profile"]

# slots of the guidance's constants row (ProfileGuidance.constants)
G_K_H = 0  # gain on the altitude error [rad/m]
G_K_HDOT = 1  # gain on the climb-rate error [rad/(m/s)]
G_ALPHA_MIN = 2  # the command's range [rad]
G_ALPHA_MAX = 3
G_ALPHA_RATE = 4  # the command's rate limit [rad/s]
G_CLOSED_LOOP = 5  # 1: closed loop, 0: Table 2.3's alpha only
N_G = 6


@lru_cache(maxsize=1)
def reference_profile(dmach: float = 0.01) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(Mach grid, h_ref [m], dh_ref/dM [m], alpha_ref [rad]) of the design points on a grid of
    ``dmach``."""
    from spaceplane_env.mission import design_point

    machs = np.linspace(MACH_MIN, MACH_MAX, int(round((MACH_MAX - MACH_MIN) / dmach)) + 1)
    dps = [design_point(float(m)) for m in machs]
    h = np.array([d.altitude_m for d in dps])
    alpha = np.array([d.alpha_rad for d in dps])
    dh = np.gradient(h, machs)
    for a in (machs, h, dh, alpha):
        a.setflags(write=False)
    return machs, h, dh, alpha


@lru_cache(maxsize=1)
def _profile_rows() -> np.ndarray:
    """:func:`reference_profile` as one (4, n) array, the layout :func:`reference` reads."""
    rows = np.ascontiguousarray(np.stack(reference_profile()))
    rows.setflags(write=False)
    return rows


@njit(cache=True, inline="always")
def reference(mach, prof, which):
    """Column ``which`` (0: h_ref [m], 1: dh_ref/dM [m], 2: alpha_ref [rad]) of the design
    points' profile ``prof`` (rows: Mach grid, h_ref, dh_ref/dM, alpha_ref) at ``mach``,
    clamped to the grid, linear between its points (``np.interp``)."""
    m = min(max(mach, prof[0, 0]), prof[0, prof.shape[1] - 1])
    return np.interp(m, prof[0], prof[1 + which])


@njit(cache=True, inline="always")
def command(previous, has_previous, dt, mach, altitude, climb, mach_rate, prof, g):
    """The commanded angle of attack [rad] (the module docstring's law, constants ``g`` in
    the slots G_*), moved from ``previous`` by at most the rate limit times ``dt`` [s] unless
    this is the first command (``has_previous`` False)."""
    a = reference(mach, prof, 2)
    if g[G_CLOSED_LOOP] != 0.0:
        a += g[G_K_H] * (reference(mach, prof, 0) - altitude)
        a += g[G_K_HDOT] * (reference(mach, prof, 1) * mach_rate - climb)
    a = min(max(a, g[G_ALPHA_MIN]), g[G_ALPHA_MAX])
    if not has_previous:
        return a
    d = g[G_ALPHA_RATE] * dt
    return min(max(a, previous - d), previous + d)


@njit(cache=True)
def _command(previous, has_previous, dt, mach, altitude, climb, mach_rate, prof, g):
    return command(previous, has_previous, dt, mach, altitude, climb, mach_rate, prof, g)


@njit(cache=True)
def _references(mach, prof):
    return reference(mach, prof, 0), reference(mach, prof, 1), reference(mach, prof, 2)


@dataclass(frozen=True)
class ProfileGuidance:
    """The commanded angle of attack [rad] along the ascent (see the module docstring).

    Args:
        closed_loop: correct on the altitude and climb-rate errors (False: Table 2.3's
            alpha only).
        k_h_radpm: gain on the altitude error [rad/m].
        k_hdot_radpmps: gain on the climb-rate error [rad/(m/s)].
        alpha_min_deg, alpha_max_deg: the command's range [deg] (the aerodynamic database
            covers 0-45 deg).
        alpha_rate_dps: the command's rate limit [deg/s] (:meth:`step`).
    """

    closed_loop: bool = True
    k_h_radpm: float = 2.0e-4
    k_hdot_radpmps: float = 4.0e-3
    alpha_min_deg: float = 0.0
    alpha_max_deg: float = 30.0
    alpha_rate_dps: float = 2.0

    def __post_init__(self):
        if not isinstance(self.closed_loop, bool):
            raise ValueError(f"closed_loop must be True or False, got {self.closed_loop!r}")
        for name in ("k_h_radpm", "k_hdot_radpmps"):
            v = float(getattr(self, name))
            if not math.isfinite(v) or v < 0.0:
                raise ValueError(f"{name} must be finite and >= 0, got {v!r}")
        rate = float(self.alpha_rate_dps)
        if not math.isfinite(rate) or rate <= 0.0:
            raise ValueError(f"alpha_rate_dps must be finite and > 0, got {self.alpha_rate_dps!r}")
        lo, hi = float(self.alpha_min_deg), float(self.alpha_max_deg)
        if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo < hi <= 45.0):
            raise ValueError(
                "alpha_min_deg and alpha_max_deg must satisfy 0 <= alpha_min_deg < "
                f"alpha_max_deg <= 45 (the aerodynamic database's range), got {lo!r}, {hi!r}"
            )

    @cached_property
    def constants(self) -> np.ndarray:
        """The law's constants in the slots G_* (what the compiled :func:`command` reads)."""
        g = np.zeros(N_G)
        g[G_K_H] = self.k_h_radpm
        g[G_K_HDOT] = self.k_hdot_radpmps
        g[G_ALPHA_MIN] = math.radians(self.alpha_min_deg)
        g[G_ALPHA_MAX] = math.radians(self.alpha_max_deg)
        g[G_ALPHA_RATE] = math.radians(self.alpha_rate_dps)
        g[G_CLOSED_LOOP] = 1.0 if self.closed_loop else 0.0
        g.setflags(write=False)
        return g

    @property
    def profile(self) -> np.ndarray:
        """The design points' profile (4, n): Mach grid, h_ref, dh_ref/dM, alpha_ref."""
        return _profile_rows()

    def reference(self, mach: float) -> tuple[float, float, float]:
        """(h_ref [m], dh_ref/dM [m], alpha_ref [rad]) at ``mach`` (clamped to Mach 5-20)."""
        h, dh, a = _references(float(mach), _profile_rows())
        return float(h), float(dh), float(a)

    def alpha(self, mach: float, altitude_m: float, climb_mps: float, mach_rate: float) -> float:
        """The commanded angle of attack [rad] at ``mach``, ``altitude_m`` [m], climb rate
        ``climb_mps`` [m/s] and ``mach_rate`` dM/dt [1/s]."""
        return self.step(None, 0.0, mach, altitude_m, climb_mps, mach_rate)

    def step(
        self,
        previous_rad: float | None,
        dt_s: float,
        mach: float,
        altitude_m: float,
        climb_mps: float,
        mach_rate: float,
    ) -> float:
        """The next command [rad]: :meth:`alpha`, moved from ``previous_rad`` (None: the
        first command, not limited) by at most ``alpha_rate_dps * dt_s``."""
        first = previous_rad is None
        return float(
            _command(
                0.0 if first else float(previous_rad), not first, float(dt_s), float(mach),
                float(altitude_m), float(climb_mps), float(mach_rate), _profile_rows(),
                self.constants,
            )
        )  # fmt: skip
