"""Actuator assignment: moment fractions eta (eq. E.11) -> controls u (gimbals, roll torque).

The controllers command moment fractions ``eta = (eta_x, eta_y, eta_z)`` in [-1, 1]; the
commanded control moment about the COM is ``M_cmd = eta * moment_max_b`` (eq. 6.13), where
``moment_max_b`` are the largest control moments the allocator can deliver about each body axis
at zero gimbal deflection (see :meth:`EngineGeometry.moment_max_b`). The control moment is the
moment of the main engines' thrust plus the roll-thruster torque, so it includes the thrust
offset moment at zero gimbal (the ``z F_T`` term of eq. 5.11).

Three assignments:

* :class:`ThesisAllocator` (thesis 5.4.2, 6.4, eq. 5.11): all working engines get the same
  elevation and azimuth from the small-angle inversion of the summed moments, each clipped at
  its limit (+-4 deg); roll comes from the roll thrusters only; the engines' roll moment is a
  disturbance for the feedback loop.
* :class:`RollTvcAllocator`: bounded least squares over all six gimbal angles and the roll
  torque (the differential-gimbal roll control the thesis recommends in 9.3.2), with the exact
  trigonometric effectiveness relinearised about the current solution (Gauss-Newton, two
  iterations, warm-started from the previous step).
* Either one is *fault-aware* when given an :class:`ActuatorFaults`: engines out are dropped,
  stuck engines are held at their stuck angles and their moment is subtracted from the request.
  Without it, the allocator assumes the nominal vehicle (what a controller built from the nominal
  configuration knows).
* :func:`plan_shutdowns` is the fault-aware accommodation of a stuck engine that thesis 9.3.2
  proposes ("the engine could be turned off if the disturbing moment is too large to overcome"):
  a stuck engine is shut down when the remaining actuators, kept inside a margin of their
  ranges, cannot hold the trim with it thrusting, but can (or come closer) without it.

Sign convention (eq. 5.8-5.9): thrust of engine i along ``T (cos psi cos eps, sin psi cos eps,
-sin eps)`` in the body frame, ``eps = eps0 + eps_cmd``, ``psi = psi0 + psi_cmd``, moment
``r_i x F_i`` with ``r_i`` the gimbal point relative to the COM.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from scipy.optimize import lsq_linear

from spaceplane_env.dynamics import layout as L

__all__ = [
    "ActuatorFaults",
    "Allocator",
    "EngineGeometry",
    "RollTvcAllocator",
    "ShutdownPlan",
    "ThesisAllocator",
    "engine_geometry",
    "make_allocator",
    "plan_shutdowns",
    "trim_miss",
]


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of (n, 3) arrays (np.cross is slow for tiny arrays)."""
    return np.stack(
        [
            a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
            a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
            a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0],
        ],
        axis=-1,
    )


@dataclass(frozen=True)
class EngineGeometry:
    """What the allocator knows of the actuators (the nominal vehicle at one design point).

    r_com_b: (3, 3) gimbal points of engines 1, 2, 3 relative to the vehicle COM, body frame [m];
    thrust_n: (3,) thrust per engine [N]; eps0_rad, psi0_rad: (3,) gimbal zero per engine [rad];
    eps_max_rad, psi_max_rad: (3,) symmetric gimbal limits about the zero [rad];
    rcs_max_nm: roll-thruster torque limit [N m].
    """

    r_com_b: np.ndarray
    thrust_n: np.ndarray
    eps0_rad: np.ndarray
    psi0_rad: np.ndarray
    eps_max_rad: np.ndarray
    psi_max_rad: np.ndarray
    rcs_max_nm: float

    def __post_init__(self) -> None:
        for name, shape in (
            ("r_com_b", (3, 3)),
            ("thrust_n", (3,)),
            ("eps0_rad", (3,)),
            ("psi0_rad", (3,)),
            ("eps_max_rad", (3,)),
            ("psi_max_rad", (3,)),
        ):
            arr = np.array(getattr(self, name), dtype=float)
            if arr.shape != shape or not np.all(np.isfinite(arr)):
                raise ValueError(f"{name} must be a finite array of shape {shape}")
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        if np.any(self.thrust_n < 0.0):
            raise ValueError("thrust_n must be >= 0")
        if np.any(self.eps_max_rad <= 0.0) or np.any(self.psi_max_rad <= 0.0):
            raise ValueError("eps_max_rad and psi_max_rad must be > 0")
        if not (self.rcs_max_nm >= 0.0 and np.isfinite(self.rcs_max_nm)):
            raise ValueError(f"rcs_max_nm must be finite and >= 0, got {self.rcs_max_nm}")

    @property
    def u_lower(self) -> np.ndarray:
        """(7,) lower bounds of u [rad, rad, ..., N m]."""
        lo = np.empty(7)
        lo[0:6:2] = -self.eps_max_rad
        lo[1:6:2] = -self.psi_max_rad
        lo[6] = -self.rcs_max_nm
        return lo

    @property
    def u_upper(self) -> np.ndarray:
        return -self.u_lower

    def _angles_thrust(self, u, thrust_scale):
        """Each engine's gimbal angles (eps, psi) [rad] and thrust [N] at command ``u``."""
        u = np.asarray(u, dtype=float)
        scale = np.ones(3) if thrust_scale is None else np.asarray(thrust_scale, dtype=float)
        return self.eps0_rad + u[0:6:2], self.psi0_rad + u[1:6:2], self.thrust_n * scale

    def moment_b(self, u: np.ndarray, thrust_scale: np.ndarray | None = None) -> np.ndarray:
        """Exact control moment about the COM, body frame [N m] (eq. 5.9 summed, plus RCS)."""
        eps, psi, t = self._angles_thrust(u, thrust_scale)
        f = np.stack(
            [t * np.cos(psi) * np.cos(eps), t * np.sin(psi) * np.cos(eps), -t * np.sin(eps)],
            axis=1,
        )
        m = _cross(self.r_com_b, f).sum(axis=0)
        m[0] += float(u[6])
        return m

    def jacobian(self, u: np.ndarray, thrust_scale: np.ndarray | None = None) -> np.ndarray:
        """(3, 7) d moment_b / d u at u (exact trigonometry)."""
        eps, psi, t = self._angles_thrust(u, thrust_scale)
        se, ce, sp, cp = np.sin(eps), np.cos(eps), np.sin(psi), np.cos(psi)
        df_de = t[:, None] * np.stack([-cp * se, -sp * se, -ce], axis=1)
        df_dp = t[:, None] * np.stack([-sp * ce, cp * ce, np.zeros(3)], axis=1)
        jac = np.zeros((3, 7))
        jac[:, 0:6:2] = _cross(self.r_com_b, df_de).T
        jac[:, 1:6:2] = _cross(self.r_com_b, df_dp).T
        jac[0, 6] = 1.0
        return jac

    def moment_max_b(self, roll_tvc: bool = False) -> np.ndarray:
        """(3,) largest control moment about each axis [N m] (the eta = 1 moments of eq. 6.13).

        Pitch and yaw: the moment change of all engines gimballed to their limit from zero,
        ``sum_i T_i |x_i| sin(limit_i)``. Roll: the roll-thruster limit, plus (``roll_tvc``) the
        differential-gimbal roll authority ``sum_i T_i (|y_i| sin eps_max + |z_i| sin psi_max)``.
        """
        x = np.abs(self.r_com_b[:, 0])
        m_y = float(np.sum(self.thrust_n * x * np.sin(self.eps_max_rad)))
        m_z = float(np.sum(self.thrust_n * x * np.sin(self.psi_max_rad)))
        m_x = self.rcs_max_nm
        if roll_tvc:
            m_x += float(
                np.sum(
                    self.thrust_n
                    * (
                        np.abs(self.r_com_b[:, 1]) * np.sin(self.eps_max_rad)
                        + np.abs(self.r_com_b[:, 2]) * np.sin(self.psi_max_rad)
                    )
                )
            )
        if m_x <= 0.0 or m_y <= 0.0 or m_z <= 0.0:
            raise ValueError("the actuators give no control moment about some axis")
        return np.array([m_x, m_y, m_z])


def engine_geometry(plant, x: np.ndarray) -> EngineGeometry:
    """The actuator geometry of ``plant`` (a :class:`~spaceplane_env.dynamics.Plant`, from its
    own parameter row) about the COM at state ``x``: gimbal points, thrust (times its scale),
    gimbal zeros and limits, roll-thruster limit."""
    P = plant.params
    com = plant.com_b(x)
    r = np.zeros((3, 3))
    thrust = np.zeros(3)
    eps0, psi0, emax, pmax = (np.zeros(3) for _ in range(4))
    for i in range(L.N_ENGINES):
        b = L.P_ENG + i * L.ENG_STRIDE
        r[i] = P[b + L.E_POS : b + L.E_POS + 3] - com
        thrust[i] = P[b + L.E_THRUST] * P[b + L.E_SCALE]
        eps0[i], psi0[i] = P[b + L.E_EPS0], P[b + L.E_PSI0]
        emax[i], pmax[i] = P[b + L.E_EPS_MAX], P[b + L.E_PSI_MAX]
    return EngineGeometry(
        r_com_b=r,
        thrust_n=thrust,
        eps0_rad=eps0,
        psi0_rad=psi0,
        eps_max_rad=emax,
        psi_max_rad=pmax,
        rcs_max_nm=float(P[L.P_RCS_MAX]),
    )


@dataclass(frozen=True)
class ActuatorFaults:
    """What a fault-aware allocator is told: engines out and engines stuck (1-based numbers).

    out: engines out, kept sorted (two reports of the same faults compare equal); stuck:
    mapping engine -> (eps_rad, psi_rad) relative to the gimbal zero.
    """

    out: tuple[int, ...] = ()
    stuck: dict[int, tuple[float, float]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for e in tuple(self.out) + tuple(self.stuck):
            if e not in (1, 2, 3):
                raise ValueError(f"engine must be 1, 2 or 3, got {e}")
        object.__setattr__(self, "out", tuple(sorted(self.out)))

    def thrust_scale(self) -> np.ndarray:
        s = np.ones(3)
        for e in self.out:
            s[e - 1] = 0.0
        return s


class Allocator:
    """Base: maps moment fractions to u (7,). Subclasses implement :meth:`allocate_moment`."""

    roll_tvc = False

    def __init__(self, geometry: EngineGeometry, faults: ActuatorFaults | None = None):
        self.geometry = geometry
        self.faults = ActuatorFaults() if faults is None else faults
        self.moment_max_b = geometry.moment_max_b(roll_tvc=self.roll_tvc)
        self.reset()

    def reset(self) -> None:
        self._u_prev = np.zeros(7)

    def continue_from(self, other: Allocator) -> None:
        """Start from ``other``'s last command (a gain schedule's switch between design points:
        the roll-capable assignment's iterations warm-start from it)."""
        self._u_prev = np.array(other._u_prev, dtype=float, copy=True)

    def _working(self) -> np.ndarray:
        """Boolean (3,) engines that can be gimballed (thrusting and not stuck)."""
        w = self.faults.thrust_scale() > 0.0
        for e in self.faults.stuck:
            w[e - 1] = False
        return w

    def _stuck_u(self) -> np.ndarray:
        u = np.zeros(7)
        for e, (eps, psi) in self.faults.stuck.items():
            u[2 * (e - 1)] = eps
            u[2 * (e - 1) + 1] = psi
        return u

    def __call__(self, eta: np.ndarray) -> np.ndarray:
        """u (7,) for moment fractions eta (3,) in [-1, 1] (values outside are clipped)."""
        eta = np.asarray(eta, dtype=float)
        if eta.shape != (3,) or not np.all(np.isfinite(eta)):
            raise ValueError(f"eta must be a finite array of shape (3,), got {eta!r}")
        m_cmd = np.clip(eta, -1.0, 1.0) * self.moment_max_b
        u = self.allocate_moment(m_cmd)
        self._u_prev = u
        return u

    def allocate_moment(self, m_cmd_b: np.ndarray) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError

    def achieved_moment_b(self, u: np.ndarray) -> np.ndarray:
        """The moment u gives on the vehicle the allocator believes in [N m]."""
        u_eff = u.copy()
        stuck = self._stuck_u()
        for e in self.faults.stuck:
            u_eff[2 * (e - 1) : 2 * e] = stuck[2 * (e - 1) : 2 * e]
        return self.geometry.moment_b(u_eff, self.faults.thrust_scale())


class ThesisAllocator(Allocator):
    """Eq. 5.11 with the engines summed (eq. 5.13): pitch/yaw by TVC, roll by the thrusters.

    All working engines get the same gimbal increments about their gimbal zero,
    ``d_eps = (M_y - M_y0) / sum_i dM_y/d eps_i`` and ``d_psi = (M_z - M_z0) / sum_i dM_z/d psi_i``
    (``M_0`` the working engines' moment at zero command plus the stuck engines' moment), each
    clipped at the limit. With the thrust along X_B (zero gimbal zero) this is eq. 5.11 exactly:
    ``M_y0 = sum z F``, ``dM_y/d eps = x F``, ``M_z0 = -sum y F``, ``dM_z/d psi = x F``.
    """

    roll_tvc = False

    def reset(self) -> None:
        super().reset()
        g = self.geometry
        w = self._working()
        scale = self.faults.thrust_scale()
        u0 = self._stuck_u()
        # Constant over the run: the moment at zero command of the working engines plus the
        # stuck engines' moment, and the summed sensitivities of eq. 5.11.
        self._m0 = g.moment_b(u0, scale)
        jac = g.jacobian(np.zeros(7), scale * w)
        self._de = float(np.sum(jac[1, 0:6:2]))
        self._dp = float(np.sum(jac[2, 1:6:2]))

    @property
    def zero_moment_b(self) -> np.ndarray:
        """The moment at zero command (working engines) plus the stuck engines' [N m] (3,)."""
        return self._m0.copy()

    @property
    def sensitivities(self) -> tuple[float, float]:
        """The summed sensitivities of eq. 5.11: sum_i dM_y / d eps_i, sum_i dM_z / d psi_i
        [N m/rad] of the working engines at zero command."""
        return self._de, self._dp

    def allocate_moment(self, m_cmd_b: np.ndarray) -> np.ndarray:
        g = self.geometry
        w = self._working()
        u = self._stuck_u()
        u[6] = min(max(float(m_cmd_b[0]), -g.rcs_max_nm), g.rcs_max_nm)
        if not np.any(w):
            return u
        d_eps = (m_cmd_b[1] - self._m0[1]) / self._de
        d_psi = (m_cmd_b[2] - self._m0[2]) / self._dp
        for i in np.flatnonzero(w):
            u[2 * i] = min(max(d_eps, -g.eps_max_rad[i]), g.eps_max_rad[i])
            u[2 * i + 1] = min(max(d_psi, -g.psi_max_rad[i]), g.psi_max_rad[i])
        return u


class RollTvcAllocator(Allocator):
    """Bounded least squares over six gimbal angles and the roll torque (exact trig).

    Minimises ``|W (M(u) - M_cmd)|^2 + reg |S u|^2`` subject to the gimbal and roll-torque
    limits, W = diag(1 / moment_max_b) (each axis in moment-fraction units), S scales each
    variable by its limit, reg small (1.0e-4): among the exact solutions it picks the one with the
    smallest deflections. M(u) is relinearised about the latest iterate (Gauss-Newton).
    """

    roll_tvc = True

    def __init__(
        self,
        geometry: EngineGeometry,
        faults: ActuatorFaults | None = None,
        *,
        iterations: int = 2,
        regularisation: float = 1.0e-4,
    ):
        if iterations < 1:
            raise ValueError(f"iterations must be >= 1, got {iterations}")
        if not regularisation >= 0.0:
            raise ValueError(f"regularisation must be >= 0, got {regularisation}")
        self.iterations = int(iterations)
        self.regularisation = float(regularisation)
        super().__init__(geometry, faults)

    def allocate_moment(self, m_cmd_b: np.ndarray) -> np.ndarray:
        g = self.geometry
        scale = self.faults.thrust_scale()
        w = self._working()
        free = np.zeros(7, dtype=bool)
        for i in np.flatnonzero(w):
            free[2 * i : 2 * i + 2] = True
        free[6] = g.rcs_max_nm > 0.0
        u = self._stuck_u()
        u[free] = np.clip(self._u_prev[free], g.u_lower[free], g.u_upper[free])
        if not np.any(free):
            return u
        wgt = 1.0 / self.moment_max_b
        lim = g.u_upper[free]
        s = np.sqrt(self.regularisation) / lim
        lo, hi = g.u_lower[free], g.u_upper[free]
        for _ in range(self.iterations):
            m0 = g.moment_b(u, scale)
            jac = g.jacobian(u, scale)[:, free]
            # Solve for the new free variables v: M(u) + J (v - u_free) ~ M_cmd.
            rhs = m_cmd_b - m0 + jac @ u[free]
            a = np.vstack([wgt[:, None] * jac, np.diag(s)])
            b = np.concatenate([wgt * rhs, np.zeros(int(free.sum()))])
            sol = lsq_linear(a, b, bounds=(lo, hi), method="bvls")
            u[free] = np.clip(sol.x, lo, hi)
        return u


def trim_miss(allocator: Allocator, m_req_b: np.ndarray, calls: int = 4) -> np.ndarray:
    """Moment [N m] (3,) by which ``allocator`` misses a steady request ``m_req_b`` [N m, body].

    The allocator is called ``calls`` times on the same request (the roll-capable one is
    warm-started from its previous solution, so repeated calls converge like more Gauss-Newton
    iterations) and the moment its final ``u`` gives on the vehicle it believes in is compared
    with the request: zero when the request is attainable with this allocator.
    """
    if calls < 1:
        raise ValueError(f"calls must be >= 1, got {calls}")
    allocator.reset()
    u = None
    for _ in range(calls):
        u = allocator.allocate_moment(np.asarray(m_req_b, dtype=float))
        allocator._u_prev = u
    return allocator.achieved_moment_b(u) - m_req_b


@dataclass(frozen=True)
class ShutdownPlan:
    """Result of :func:`plan_shutdowns`.

    faults: what the allocator is told after the accommodation (shut-down engines moved from
    ``stuck`` to ``out``); shutdown: engines (1-based) to shut down; miss_keep, miss_shutdown:
    per stuck engine, the trim miss in moment fractions (max over axes of ``|miss| /
    moment_max_b``, with the margin-reduced ranges) keeping it thrusting and shutting it down.
    """

    faults: ActuatorFaults
    shutdown: tuple[int, ...]
    miss_keep: dict[int, float]
    miss_shutdown: dict[int, float]


def plan_shutdowns(
    allocation: str,
    geometry: EngineGeometry,
    faults: ActuatorFaults,
    m_trim_b: np.ndarray,
    *,
    margin: float = 0.2,
    tolerance: float = 1.0e-3,
) -> ShutdownPlan:
    """Which stuck engines to shut down so that the vehicle can still be trimmed.

    allocation: the allocator kind (``"thesis"`` or ``"roll-tvc"``), whose own attainable set
    is used; geometry: the nominal actuators; faults: what is known (out and stuck engines);
    m_trim_b: control moment that holds the commanded attitude [N m, body frame] (the nominal
    model's trim moment); margin: fraction of every healthy gimbal range and of the roll-thruster
    limit kept free for manoeuvring and disturbances, in [0, 1); tolerance: largest trim miss
    that counts as holding the trim [moment fractions].

    For each stuck engine in turn: if the trim is held with it thrusting (ranges reduced by the
    margin), it stays on; otherwise it is shut down when that holds the trim or misses it by
    less. A trim held only with an actuator at its limit leaves nothing to fly with: thesis
    9.3.2 finds such stuck cases uncontrollable and names the shutdown as the way out.
    """
    if not (0.0 <= margin < 1.0):
        raise ValueError(f"margin must be in [0, 1), got {margin}")
    if not (tolerance > 0.0):
        raise ValueError(f"tolerance must be > 0, got {tolerance}")
    m_trim_b = np.asarray(m_trim_b, dtype=float)
    if m_trim_b.shape != (3,) or not np.all(np.isfinite(m_trim_b)):
        raise ValueError(f"m_trim_b must be a finite array of shape (3,), got {m_trim_b!r}")
    keep = 1.0 - margin
    narrow = replace(
        geometry,
        eps_max_rad=geometry.eps_max_rad * keep,
        psi_max_rad=geometry.psi_max_rad * keep,
        rcs_max_nm=geometry.rcs_max_nm * keep,
    )
    scale = geometry.moment_max_b(roll_tvc=allocation != "thesis")

    def miss(f: ActuatorFaults) -> float:
        alloc = make_allocator(allocation, narrow, f)
        return float(np.max(np.abs(trim_miss(alloc, m_trim_b)) / scale))

    out = tuple(faults.out)
    stuck = dict(faults.stuck)
    shutdown: list[int] = []
    m_keep: dict[int, float] = {}
    m_shut: dict[int, float] = {}
    for e in sorted(faults.stuck):
        m_keep[e] = miss(ActuatorFaults(out=out, stuck=stuck))
        if m_keep[e] <= tolerance:
            continue
        rest = {k: v for k, v in stuck.items() if k != e}
        m_shut[e] = miss(ActuatorFaults(out=out + (e,), stuck=rest))
        if m_shut[e] < m_keep[e]:
            shutdown.append(e)
            out = out + (e,)
            stuck = rest
    return ShutdownPlan(ActuatorFaults(out=out, stuck=stuck), tuple(shutdown), m_keep, m_shut)


def make_allocator(
    name: str,
    geometry: EngineGeometry,
    faults: ActuatorFaults | None = None,
    **kwargs,
) -> Allocator:
    """``"thesis"`` -> :class:`ThesisAllocator`, ``"roll-tvc"`` -> :class:`RollTvcAllocator`."""
    if name == "thesis":
        return ThesisAllocator(geometry, faults)
    if name in ("roll-tvc", "roll_tvc"):
        return RollTvcAllocator(geometry, faults, **kwargs)
    raise ValueError(f"allocation must be 'thesis' or 'roll-tvc', got {name!r}")
