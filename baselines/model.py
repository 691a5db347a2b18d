"""The nominal vehicle model the controllers and allocators are built from.

A :class:`NominalModel` wraps a *nominal* :class:`~spaceplane_env.dynamics.plant.Plant` (no
faults) at one design point. Controllers query it with the measured attitude and rates only;
everything else (propellant state, gimbal angles) is the design-point value, because the
controllers do not measure it. It never sees the true (possibly faulted) parameter row of the
simulation.
"""

from __future__ import annotations

import numpy as np

from spaceplane_env.allocation import (
    ActuatorFaults,
    Allocator,
    ShutdownPlan,
    engine_geometry,
    make_allocator,
    plan_shutdowns,
)
from spaceplane_env.dynamics.layout import X_ALPHA, X_P

__all__ = ["NominalModel"]

# Order of the LQR state (eq. E.6) in the plant state vector.
_RIGID_FROM_PLANT = np.array([X_P, X_P + 1, X_P + 2, X_ALPHA, X_ALPHA + 1, X_ALPHA + 2])


class NominalModel:
    """Nominal model at one design point: inertia, aerodynamic moment, trim, linearisation.

    plant: a nominal Plant (``Plant.from_config(mach)``); allocation: "thesis" or "roll-tvc",
    which fixes the moment-fraction scale ``moment_max_b`` [N m] (eq. E.11).
    """

    def __init__(self, plant, allocation: str = "thesis"):
        self.plant = plant
        self.allocation = allocation
        self.dt_s = float(plant.control_dt_s)
        tr = plant.trim()
        self.u_trim = np.asarray(tr.u, dtype=float).copy()
        self.x_nom = np.asarray(tr.x, dtype=float).copy()
        self.theta_nom = self.x_nom[X_ALPHA : X_ALPHA + 3].copy()
        self.geometry = engine_geometry(plant, self.x_nom)
        self.moment_max_b = self.geometry.moment_max_b(roll_tvc=allocation != "thesis")
        self._x = self.x_nom.copy()

    def make_allocator(self, faults: ActuatorFaults | None = None, **kwargs) -> Allocator:
        """A fresh allocator of this model's kind (fault-aware when ``faults`` is given)."""
        alloc = make_allocator(self.allocation, self.geometry, faults, **kwargs)
        alloc.moment_max_b = self.moment_max_b
        return alloc

    def plan_shutdowns(self, faults: ActuatorFaults, margin: float = 0.1) -> ShutdownPlan:
        """Stuck engines to shut down so this model's allocator can hold the design trim
        (:func:`spaceplane_env.allocation.plan_shutdowns` with the trim moment at the design
        attitude and ``margin`` of every range kept free)."""
        return plan_shutdowns(
            self.allocation,
            self.geometry,
            faults,
            self.trim_moment_b(self.theta_nom),
            margin=margin,
        )

    def state(self, theta_rad, omega_radps) -> np.ndarray:
        """The model's plant state with the measured angles and rates [rad, rad/s]."""
        x = self._x
        x[X_ALPHA : X_ALPHA + 3] = theta_rad
        x[X_P : X_P + 3] = omega_radps
        return x

    def inertia_b(self, theta_rad, omega_radps) -> np.ndarray:
        """Nominal inertia tensor about the COM [kg m^2] (3, 3)."""
        return self.plant.inertia_b(self.state(theta_rad, omega_radps), self.u_trim)

    def aero_moment_b(self, theta_rad, omega_radps) -> np.ndarray:
        """Nominal aerodynamic moment about the COM [N m] (3,)."""
        return self.plant.aero_moment_b(self.state(theta_rad, omega_radps))

    def trim_moment_b(self, theta_rad) -> np.ndarray:
        """Control moment that holds ``theta_rad`` with zero rates on the nominal vehicle [N m]."""
        return -self.aero_moment_b(theta_rad, np.zeros(3))

    def linear_model(self) -> tuple[np.ndarray, np.ndarray]:
        """A (6, 6) on (p, q, r, alpha, beta, sigma) and B (6, 3) = d x_dot / d M_control.

        A by central differences of the nominal plant about the trimmed design state; B from the
        inverse inertia (the control moment enters the Euler equations directly, eq. 5.17).
        """
        a_full, _ = self.plant.linearize(self.x_nom, self.u_trim)
        idx = _RIGID_FROM_PLANT
        a = a_full[np.ix_(idx, idx)]
        b = np.zeros((6, 3))
        b[:3, :] = np.linalg.inv(self.plant.inertia_b(self.x_nom, self.u_trim))
        return a, b
