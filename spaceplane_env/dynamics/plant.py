"""The FSSC-12 rotational plant: Python API over the compiled kernel.

Build one with :meth:`Plant.from_config` (a design Mach number and the configuration files) or,
for tests and studies with explicit numbers, :meth:`Plant.from_parts`. Then

- ``plant.step(x, u)`` advances one 0.04 s control step (4 DOPRI5 substeps of 0.01 s, ``u`` held);
  ``plant.last_aux`` holds the end-of-step outputs (specific force, angular acceleration, ...);
- ``plant.step_batch(X, U, P=None)`` advances a batch (one row per vehicle; per-row parameter rows
  ``P`` let sub-envs fly different faults); ``plant.rollout(x0, U)`` runs an open-loop sequence;
- model functions for controllers and tests (all at the state ``x``, body frame, SI):
  ``mass(x)``, ``com_b(x)``, ``inertia_b(x)``, ``aero_force_b(x)``, ``aero_moment_b(x)``,
  ``thrust_force_b(x, u)``, ``thrust_moment_b(x, u, thrust_scale)``, ``specific_force_b(x, u)``,
  ``derivative(x, u)``, ``linearize(x, u)``, ``control_effectiveness(x, u)``, ``trim()``.

State, control, parameter-row and aux layouts: :mod:`spaceplane_env.dynamics.layout`; fault
hooks: :mod:`spaceplane_env.dynamics.params`; ``docs/plant.md`` describes all of it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import batch, drivers, equations, integrator
from .build import build_from_config
from .layout import (
    AT_COLS,
    E_EPS0,
    E_EPS_MAX,
    E_MDOT,
    E_POS,
    E_PSI0,
    E_PSI_MAX,
    E_SCALE,
    E_STUCK,
    E_THRUST,
    ENG_STRIDE,
    N_AUX,
    N_CONTROL,
    N_ENGINES,
    N_PARAM,
    N_RIGID,
    P_BETA_LIMIT,
    P_DT,
    P_ENG,
    P_LAG_GAIN,
    P_NSUB,
    P_RATE_LIMIT,
    P_RCS_MAX,
    P_USED_FUEL_MAX,
    P_USED_OX_MAX,
    STATUS_OK,
    U_RCS_X,
    X_BETA,
    X_GIMBAL,
    X_USED_FUEL,
    X_USED_OX,
)
from .row import (
    BETA_LIMIT_RAD,
    AeroSpec,
    ConstantMass,
    EngineSpec,
    aero_table,
    build_param_row,
)
from .trim import TrimResult, trim


@dataclass(frozen=True)
class ControlEffectiveness:
    """Moment sensitivity to the controls at one state (body frame, about the current COM).

    Attributes:
        jacobian: dM/du (3, 7) [N m/rad for gimbal columns, 1 for the RCS column]; zero columns
            for stuck engines (their commands do nothing).
        moment_b: total control moment at ``u`` (thrust + RCS) [N m] (3,).
        moment_max_b, moment_min_b: per axis, the largest / smallest moment the engines reach over
            their gimbal box (each axis on its own) plus the RCS torque limit on X [N m] (3,).
        moment_limit_b: (max - min) / 2 per axis: the moment-fraction scale of eq. E.11 [N m].
        rcs_roll_max_nm: roll-thruster torque limit [N m] (the thesis's roll actuator).
    """

    jacobian: np.ndarray
    moment_b: np.ndarray
    moment_max_b: np.ndarray
    moment_min_b: np.ndarray
    moment_limit_b: np.ndarray
    rcs_roll_max_nm: float


_STATE_NAMES = (
    "alpha", "beta", "sigma", "p", "q", "r", "used_ox", "used_fuel",
    "eps_1", "psi_1", "eps_2", "psi_2", "eps_3", "psi_3", "t",
)  # fmt: skip
_CONTROL_NAMES = ("eps_1", "psi_1", "eps_2", "psi_2", "eps_3", "psi_3", "m_rcs_x")


def _first_bad(a) -> int:
    """Index of the first non-finite entry of ``a`` (-1: all finite; that common case is one
    pass over ``a``)."""
    if np.isfinite(a).all():
        return -1
    return int(np.flatnonzero(~np.isfinite(np.ravel(a)))[0])


def _check_finite_rows(A, name: str, names=()) -> None:
    """ValueError naming the first non-finite entry ``name[row, col]`` of the 2-D ``A`` (and the
    column's name from ``names``)."""
    k = _first_bad(A)
    if k >= 0:
        r, c = divmod(k, A.shape[1])
        label = f" ({names[c]})" if c < len(names) else ""
        raise ValueError(f"{name}[{r}, {c}]{label} must be finite, got {float(A.flat[k])!r}")


def _check_vector(a, name: str, n: int, names=()) -> np.ndarray:
    """``a`` as a float64 (n,) array, or ValueError naming the shape or the non-finite entry."""
    a = np.ascontiguousarray(a, dtype=np.float64)
    if a.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},), got {a.shape}")
    k = _first_bad(a)
    if k >= 0:
        label = f" ({names[k]})" if k < len(names) else ""
        raise ValueError(f"{name}[{k}]{label} must be finite, got {float(a[k])!r}")
    return a


def _propellant_slack(P) -> np.ndarray:
    """How far beyond a tank's capacity the used mass may legitimately be [kg]: the engines
    starve when a substep starts at or beyond it, so a substep's flow (at up to twice the
    nominal thrust scale) can overshoot it once."""
    P = np.atleast_2d(P)
    flow = sum(P[:, P_ENG + i * ENG_STRIDE + E_MDOT] for i in range(N_ENGINES))
    return 2.0 * P[:, P_DT] * flow + 1e-6


def _check_propellant(x, P) -> None:
    """Used oxidizer and fuel (x (n_x,) or (n, n_x), P its row or rows) must lie in [0,
    capacity] (up to a substep's overshoot, :func:`_propellant_slack`): the mass is computed
    from them, so a value beyond the tanks gives a vehicle lighter than it can be, or a
    negative mass."""
    if np.ndim(x) == 1:
        ox, fu = float(x[X_USED_OX]), float(x[X_USED_FUEL])
        # the cheap test first: this runs before every Plant.step
        if 0.0 <= ox <= float(P[P_USED_OX_MAX]) and 0.0 <= fu <= float(P[P_USED_FUEL_MAX]):
            return
        x, P = np.asarray(x)[None, :], np.asarray(P)[None, :]
    slack = _propellant_slack(P)
    for i, slot, what in (
        (X_USED_OX, P_USED_OX_MAX, "used_ox"),
        (X_USED_FUEL, P_USED_FUEL_MAX, "used_fuel"),
    ):
        v, cap = x[:, i], P[:, slot]
        bad = np.flatnonzero((v < -1e-6) | (v > cap + slack))
        if bad.size:
            k = int(bad[0])
            row = f" (row {k})" if x.shape[0] > 1 else ""
            raise ValueError(
                f"x[{i}] ({what}) must be in [0, {cap[k]:.6g}] kg (the tanks' capacity){row}, "
                f"got {float(v[k])!r}"
            )


def ideal_actuator(P) -> bool:
    """Whether parameter row ``P`` has the ideal actuator (no lag, no rate limit): the gimbal
    angles that act are then the saturated (or stuck) targets of the command."""
    return bool(P[P_LAG_GAIN] == 1.0 and P[P_RATE_LIMIT] <= 0.0)


def _diag(plant, x, u, P=None):
    x = _check_vector(x, "x", plant.n_x, _STATE_NAMES)
    u = _check_vector(np.zeros(N_CONTROL) if u is None else u, "u", N_CONTROL, _CONTROL_NAMES)
    P = plant.params if P is None else _check_vector(P, "params", N_PARAM)
    dx = np.empty(plant.n_x)
    D = np.empty(equations.N_DIAG)
    H = np.empty(equations.N_HELD)
    ideal = ideal_actuator(P)
    slosh = None if x.shape[0] == N_RIGID else True
    equations.evaluate(x, u, P, plant.aero_table, plant.mass_table, ideal, dx, D, H, slosh)
    return dx, D, H


class Plant:
    """Rotational plant of one vehicle configuration at one design point.

    Attributes:
        params: nominal parameter row (N_PARAM,) float64 (copy it before changing it).
        aero_table: (n_alpha, AT_COLS) aero table at the design Mach.
        mass_table: flat mass-model table (unused in mass mode 0).
        n_x: state length (15 rigid-body + actuator + time entries, plus slosh states).
        dt_s, control_dt_s: substep and control step [s].
        design_point: the mission's DesignPoint (None when built from parts).
        x_design: state at the design point with zero rates and gimbal angles.
    """

    def __init__(
        self,
        params,
        aero_table,
        mass_table=None,
        n_x: int = N_RIGID,
        design_point=None,
        x_design=None,
        config=None,
    ):
        self.params = np.ascontiguousarray(params, dtype=np.float64)
        if self.params.shape != (N_PARAM,):
            raise ValueError(f"params must have shape ({N_PARAM},), got {self.params.shape}")
        self.aero_table = np.ascontiguousarray(aero_table, dtype=np.float64)
        self.mass_table = np.ascontiguousarray(
            np.zeros(1) if mass_table is None else mass_table, dtype=np.float64
        )
        self.n_x = int(n_x)
        self.dt_s = float(self.params[P_DT])
        self.control_dt_s = self.dt_s * int(self.params[P_NSUB])
        self.design_point = design_point
        self.config = config
        if x_design is None:
            x_design = np.zeros(self.n_x)
        self.x_design = np.asarray(x_design, dtype=float).copy()
        # preallocated single-vehicle buffers (batch of one)
        self._X1 = np.zeros((1, self.n_x))
        self._U1 = np.zeros((1, N_CONTROL))
        self._XO1 = np.zeros((1, self.n_x))
        self.last_aux = np.zeros(N_AUX)
        self._AUX1 = self.last_aux.reshape(1, N_AUX)
        self._P1 = self.params.reshape(1, N_PARAM)
        self._AT1 = self.aero_table.reshape((1,) + self.aero_table.shape)
        self._MT1 = self.mass_table.reshape(1, -1)
        self._IDX1 = np.zeros(1, dtype=np.int64)
        self._tiled: dict[int, tuple[np.ndarray, np.ndarray]] = {}

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_parts(
        cls,
        *,
        engines,
        aero: AeroSpec,
        mass: ConstantMass,
        of_ratio: float = 7.2,
        rcs_max_nm: float = 5.0e4,
        x_design=None,
        **row_kwargs,
    ) -> Plant:
        """Plant from explicit pieces (mass mode 0). ``row_kwargs`` go to build_param_row."""
        P = build_param_row(
            engines=tuple(engines),
            aero=aero,
            mass=mass,
            of_ratio=of_ratio,
            rcs_max_nm=rcs_max_nm,
            **row_kwargs,
        )
        return cls(P, aero.table, None, N_RIGID, None, x_design)

    @classmethod
    def from_config(
        cls,
        mach: float,
        config: str | Path | None = None,
        *,
        slosh: bool | None = None,
        mass_update: str | None = None,
        **overrides,
    ) -> Plant:
        """Plant at design Mach ``mach`` in [5, 20] from the configuration files.

        ``config`` is the actuator YAML (default ``configs/vehicle_fssc12_actuators.yaml``) or a
        :class:`~spaceplane_env.vehicle.VehicleConfig`; it names the engine, mass and mission
        files. ``overrides`` replace VehicleConfig fields.
        """
        return build_from_config(
            cls, mach, config, slosh=slosh, mass_update=mass_update, **overrides
        )

    # ------------------------------------------------------------------ stepping
    def batch_params(self, n: int) -> np.ndarray:
        """A fresh (n, N_PARAM) batch of the nominal parameter row (each row editable)."""
        return np.tile(self.params, (int(n), 1))

    def _tables(self, n: int):
        """(AT (n, n_alpha, AT_COLS), MT (1, n_mass)): the aero table per row; the mass-table
        row (~2 MB) is shared by every vehicle through an index (see step_batch)."""
        t = self._tiled.get(n)
        if t is None:
            t = (
                # a writable copy: numba compiles a second specialization for a read-only one
                np.array(np.broadcast_to(self.aero_table, (n,) + self.aero_table.shape), order="C"),
                self._MT1,
            )
            self._tiled[n] = t
        return t

    def step(self, x, u, params=None, out=None, check: bool = True) -> np.ndarray:
        """Advance state ``x`` (n_x,) one control step with command ``u`` (7,) held.

        ``params`` replaces the nominal row (e.g. a faulted copy). The end-of-step outputs are in
        ``self.last_aux`` (layout A_*). With ``check`` an invalid state (|beta| beyond 89 deg, a
        non-finite value) raises ValueError; without it, check ``last_aux[A_STATUS]``.
        """
        self._X1[0] = x
        self._U1[0] = u
        if params is None:
            P = self._P1
        else:
            P = np.ascontiguousarray(params, dtype=np.float64)
            if P.size != N_PARAM:
                raise ValueError(f"params must have shape ({N_PARAM},), got {P.shape}")
            P = P.reshape(1, N_PARAM)
            if check:
                _check_vector(P[0], "params", N_PARAM)
        if check:
            _check_propellant(self._X1[0], P[0])
        batch.step_each_serial(
            self._X1, self._U1, P, self._AT1, self._MT1, self._IDX1, self._XO1, self._AUX1
        )
        if check and self.last_aux[0] != STATUS_OK:
            # the cause, named: a bad input, or the state leaving the valid set within the step
            _check_vector(self._X1[0], "x", self.n_x, _STATE_NAMES)
            _check_vector(self._U1[0], "u", N_CONTROL, _CONTROL_NAMES)
            beta = float(self._X1[0, X_BETA])
            if abs(beta) > float(P[0, P_BETA_LIMIT]):
                raise ValueError(
                    f"x[1] (beta) = {math.degrees(beta):.3f} deg is beyond "
                    f"+-{math.degrees(float(P[0, P_BETA_LIMIT])):.6g} deg: the aerodynamic-angle "
                    "kinematics (eq. 5.22) are singular at beta = +-90 deg"
                )
            _raise_status(int(self.last_aux[0]), self._XO1[0])
        if out is None:
            return self._XO1[0].copy()
        out[:] = self._XO1[0]
        return out

    def step_batch(
        self,
        X,
        U,
        P=None,
        out=None,
        aux=None,
        parallel: bool | None = None,
        AT=None,
        MT=None,
        MT_index=None,
    ):
        """Advance a batch: ``X`` (n, n_x), ``U`` (n, 7), ``P`` (n, N_PARAM) or None (nominal).

        ``AT`` (n, n_alpha, AT_COLS) gives per-row aero tables and ``MT`` (m, n_mass) the distinct
        mass-table rows with ``MT_index`` (n,) picking each vehicle's (default: one shared row, or
        row b for vehicle b when m = n); see :func:`stack_plants`. None uses this plant's.
        Returns (X_new, AUX) with AUX (n, N_AUX); a vehicle whose state became invalid is frozen
        and flagged in AUX[:, A_STATUS] (no exception in batch mode).
        """
        X = np.ascontiguousarray(X, dtype=np.float64)
        U = np.ascontiguousarray(U, dtype=np.float64)
        n = X.shape[0]
        if X.shape != (n, self.n_x) or U.shape != (n, N_CONTROL):
            raise ValueError(
                f"X must be (n, {self.n_x}) and U (n, {N_CONTROL}), got {X.shape}, {U.shape}"
            )
        # a non-finite command would be written into the gimbal states before the step
        _check_finite_rows(U, "U", _CONTROL_NAMES)
        if P is None:
            P = self._tiled_params(n)
        else:
            P = np.ascontiguousarray(P, dtype=np.float64)
            if P.shape != (n, N_PARAM):
                raise ValueError(f"P must be (n, {N_PARAM}), got {P.shape}")
            _check_finite_rows(P, "P")
        # out-of-range propellant is an input error (non-finite rows are flagged by the kernel);
        # the common case costs four reductions, the row-by-row check runs only beyond them
        ox, fu = X[:, X_USED_OX], X[:, X_USED_FUEL]
        if not (
            ox.min() >= 0.0
            and fu.min() >= 0.0
            and ox.max() <= P[:, P_USED_OX_MAX].min()
            and fu.max() <= P[:, P_USED_FUEL_MAX].min()
        ):
            fin = np.isfinite(ox) & np.isfinite(fu)
            _check_propellant(X[fin], P[fin])
        at, mt = self._tables(n)
        AT = at if AT is None else np.ascontiguousarray(AT, dtype=np.float64)
        MT = mt if MT is None else np.ascontiguousarray(MT, dtype=np.float64)
        if AT.shape[0] != n or AT.ndim != 3 or MT.ndim != 2 or MT.shape[0] not in (1, n):
            raise ValueError(
                f"AT must be (n, n_alpha, {AT_COLS}) and MT (n or 1, n_mass) with n={n}"
            )
        if MT_index is None:
            MT_index = np.zeros(n, dtype=np.int64) if MT.shape[0] == 1 else np.arange(n)
        MT_index = np.ascontiguousarray(MT_index, dtype=np.int64)
        if out is None:
            out = np.empty_like(X)
        if aux is None:
            aux = np.empty((n, N_AUX))
        # the compiled step writes every row of both in full: a smaller array would be
        # written past its end
        for name, arr, shape in (("out", out, X.shape), ("aux", aux, (n, N_AUX))):
            if (
                not isinstance(arr, np.ndarray)
                or arr.shape != shape
                or arr.dtype != np.float64
                or not arr.flags.c_contiguous
            ):
                raise ValueError(f"{name} must be a C-contiguous float64 array of shape {shape}")
        if parallel is None:
            native = drivers.native_driver() is not None
            parallel = n >= drivers.parallel_min_batch(X.shape[1], lockstep=True, native=native)
        fn = drivers.step_batch_threads if parallel else batch.serial_driver(X.shape[1], n)
        fn(X, U, P, AT, MT, MT_index, out, aux)
        return out, aux

    def _tiled_params(self, n):
        key = -n
        t = self._tiled.get(key)
        if t is None or not np.array_equal(t[0][0], self.params):
            t = (self.batch_params(n), None)
            self._tiled[key] = t
        return t[0]

    def rollout(self, x0, U, params=None):
        """Open-loop run from ``x0`` with commands ``U`` (n_steps, 7): (XS (n+1, n_x), AUX)."""
        x0 = _check_vector(x0, "x0", self.n_x, _STATE_NAMES)
        U = np.ascontiguousarray(U, dtype=np.float64)
        if U.ndim != 2 or U.shape[1] != N_CONTROL:
            raise ValueError(f"U must have shape (n_steps, {N_CONTROL}), got {U.shape}")
        _check_finite_rows(U, "U")
        P = self.params if params is None else _check_vector(params, "params", N_PARAM)
        _check_propellant(x0, P)
        XS = np.empty((U.shape[0] + 1, self.n_x))
        AUX = np.empty((U.shape[0], N_AUX))
        integrator.rollout(
            x0,
            U,
            P,
            self.aero_table,
            self.mass_table,
            XS,
            AUX,
        )
        return XS, AUX

    # ------------------------------------------------------------------ model functions
    def derivative(self, x, u=None, params=None) -> np.ndarray:
        """dx/dt at ``x`` with command ``u``. With the ideal actuator the gimbal angles that act
        are the saturated (or stuck) commands; with lag / rate limit, the state's own angles."""
        return _diag(self, x, u, params)[0]

    # The COM, and so every moment about it, depends on ``u`` too: the thrust direction tilts the
    # specific force that sets the liquid's inclination in the tanks (mass mode 1).
    def mass(self, x) -> float:
        """Vehicle mass [kg]."""
        return float(_diag(self, x, None)[1][equations.D_MASS])

    def com_b(self, x, u=None) -> np.ndarray:
        """COM in the body frame [m] (3,)."""
        return _diag(self, x, u)[2][equations.H_COM : equations.H_COM + 3].copy()

    def inertia_b(self, x, u=None) -> np.ndarray:
        """Inertia tensor about the COM, body axes [kg m^2] (3, 3)."""
        return _diag(self, x, u)[2][equations.H_J : equations.H_J + 9].reshape(3, 3).copy()

    def aero_force_b(self, x) -> np.ndarray:
        """Aerodynamic force, body frame [N] (3,)."""
        return _diag(self, x, None)[1][equations.D_F_AERO : equations.D_F_AERO + 3].copy()

    def aero_moment_b(self, x, u=None) -> np.ndarray:
        """Aerodynamic moment about the current COM, body frame [N m] (3,) (eqs. 5.2-5.7)."""
        return _diag(self, x, u)[1][equations.D_M_AERO : equations.D_M_AERO + 3].copy()

    def _with_scale(self, thrust_scale):
        if thrust_scale is None:
            return self.params
        s = np.broadcast_to(np.asarray(thrust_scale, dtype=float), (N_ENGINES,))
        P = self.params.copy()
        for i in range(N_ENGINES):
            P[P_ENG + i * ENG_STRIDE + E_SCALE] = s[i]
        return P

    def thrust_force_b(self, x, u=None, thrust_scale=None) -> np.ndarray:
        """Total thrust force, body frame [N] (3,) (eq. 5.8)."""
        D = _diag(self, x, u, self._with_scale(thrust_scale))[1]
        return D[equations.D_F_THRUST : equations.D_F_THRUST + 3].copy()

    def thrust_moment_b(self, x, u=None, thrust_scale=None) -> np.ndarray:
        """Thrust moment of all engines about the current COM [N m] (3,) (eqs. 5.12-5.13).

        ``thrust_scale`` (scalar or (3,)) replaces the row's per-engine scales.
        """
        D = _diag(self, x, u, self._with_scale(thrust_scale))[1]
        return D[equations.D_M_THRUST : equations.D_M_THRUST + 3].copy()

    def specific_force_b(self, x, u=None) -> np.ndarray:
        """(thrust + aerodynamic force) / mass, body frame [m/s^2] (3,)."""
        return _diag(self, x, u)[1][equations.D_FSPEC : equations.D_FSPEC + 3].copy()

    def applied_gimbal(self, x, u) -> np.ndarray:
        """Gimbal angles (6,) [rad] that act at ``x`` under command ``u`` (see derivative)."""
        P = self.params
        ideal = ideal_actuator(P)
        g = np.asarray(x, dtype=float)[X_GIMBAL : X_GIMBAL + 6].copy()
        if ideal:
            u = np.ascontiguousarray(u, dtype=np.float64)
            for i in range(N_ENGINES):
                for k in range(2):
                    g[2 * i + k] = equations.gimbal_target(u, P, i, k)
        else:
            for i in range(N_ENGINES):
                b = P_ENG + i * ENG_STRIDE
                if P[b + E_STUCK] != 0.0:
                    g[2 * i : 2 * i + 2] = P[b + E_STUCK + 1 : b + E_STUCK + 3]
        return g

    def linearize(self, x, u=None, eps: float = 1.0e-6):
        """Jacobians A = df/dx (n_x, n_x), B = df/du (n_x, 7) by central differences."""
        x = np.asarray(x, dtype=float)
        u = np.zeros(N_CONTROL) if u is None else np.asarray(u, dtype=float)
        A = _central_differences(lambda xv: self.derivative(xv, u), x, eps)
        B = _central_differences(lambda uv: self.derivative(x, uv), u, eps)
        return A, B

    def control_effectiveness(self, x, u=None, grid: int = 81) -> ControlEffectiveness:
        """dM/du and the per-axis moment range of the engines and roll thrusters at ``x``.

        Exact trigonometry (eq. 5.8); the engines' moment range per axis is the sum over engines
        of each engine's extreme over its gimbal box (the box of all engines is a product, so the
        extremes of the sum separate), found on a ``grid`` x ``grid`` mesh plus its edges.
        """
        P = self.params
        x = np.asarray(x, dtype=float)
        u = np.zeros(N_CONTROL) if u is None else np.asarray(u, dtype=float)
        com = self.com_b(x, u)
        g = self.applied_gimbal(x, u)
        jac = np.zeros((3, N_CONTROL))
        mmax = np.zeros(3)
        mmin = np.zeros(3)
        m_at = np.zeros(3)
        for i in range(N_ENGINES):
            b = P_ENG + i * ENG_STRIDE
            r = P[b + E_POS : b + E_POS + 3] - com
            T = P[b + E_THRUST] * P[b + E_SCALE]
            e0, p0 = P[b + E_EPS0], P[b + E_PSI0]
            eps, psi = e0 + g[2 * i], p0 + g[2 * i + 1]
            d = np.array(
                [math.cos(psi) * math.cos(eps), math.sin(psi) * math.cos(eps), -math.sin(eps)]
            )
            de = np.array(
                [-math.cos(psi) * math.sin(eps), -math.sin(psi) * math.sin(eps), -math.cos(eps)]
            )
            dp = np.array([-math.sin(psi) * math.cos(eps), math.cos(psi) * math.cos(eps), 0.0])
            m_at += np.cross(r, T * d)
            if P[b + E_STUCK] == 0.0:
                jac[:, 2 * i] = np.cross(r, T * de)
                jac[:, 2 * i + 1] = np.cross(r, T * dp)
                le, lp = P[b + E_EPS_MAX], P[b + E_PSI_MAX]
                ee, pp = np.meshgrid(
                    np.linspace(-le, le, grid) + e0, np.linspace(-lp, lp, grid) + p0
                )
                dd = np.stack([np.cos(pp) * np.cos(ee), np.sin(pp) * np.cos(ee), -np.sin(ee)], -1)
                mm = np.cross(r, T * dd.reshape(-1, 3))
                mmax += mm.max(axis=0)
                mmin += mm.min(axis=0)
            else:
                mmax += np.cross(r, T * d)
                mmin += np.cross(r, T * d)
        rcs = P[P_RCS_MAX]
        m_rcs = float(np.clip(u[U_RCS_X], -rcs, rcs))
        jac[0, U_RCS_X] = 1.0 if abs(u[U_RCS_X]) < rcs else 0.0
        m_at[0] += m_rcs
        mmax[0] += rcs
        mmin[0] -= rcs
        return ControlEffectiveness(jac, m_at, mmax, mmin, 0.5 * (mmax - mmin), float(rcs))

    def trim(self, **kwargs):
        """Common elevation deflection of all engines that zeroes q-dot at the design state
        (see :func:`spaceplane_env.dynamics.trim.trim`). The design-state trim of the nominal
        row is computed once and cached."""
        if kwargs:
            return trim(self, **kwargs)
        key = self.params.tobytes()
        cached = getattr(self, "_trim_cache", None)
        if cached is None or cached[0] != key:
            cached = (key, trim(self))
            self._trim_cache = cached
        from dataclasses import replace

        return replace(cached[1], u=cached[1].u.copy(), x=cached[1].x.copy())

    def initial_state(self, trimmed: bool = True) -> np.ndarray:
        """Design-point state (alpha_ref, beta = sigma = 0, zero rates, design propellant state),
        with the gimbal at its trim deflection when ``trimmed``."""
        x = self.x_design.copy()
        if trimmed:
            x[X_GIMBAL : X_GIMBAL + 6] = self.trim().u[:6]
        return x


def trim_table(machs=None, config=None) -> list[TrimResult]:
    """Trim at every design point (default the 16 of Table 2.3)."""
    if machs is None:
        machs = range(5, 21)
    return [Plant.from_config(float(m), config).trim() for m in machs]


def stack_plants(plants):
    """Parameter rows and tables of several plants (e.g. different design points) for one
    batch: (P (n, N_PARAM), AT (n, n_alpha_max, AT_COLS), MT (m, n_mass_max), MT_index (n,)),
    with each distinct mass table stored once. Each row keeps its own knot count in
    ``P[:, P_N_ALPHA]``; padding is never read."""
    plants = list(plants)
    n = len(plants)
    na = max(p.aero_table.shape[0] for p in plants)
    P = np.stack([p.params for p in plants])
    AT = np.zeros((n, na, AT_COLS))
    tables: list[np.ndarray] = []
    index = np.zeros(n, dtype=np.int64)
    for i, p in enumerate(plants):
        if p.n_x != plants[0].n_x:
            raise ValueError("plants in one batch must have the same state length n_x")
        AT[i, : p.aero_table.shape[0]] = p.aero_table
        for j, t in enumerate(tables):
            if t.size == p.mass_table.size and np.array_equal(t, p.mass_table):
                index[i] = j
                break
        else:
            index[i] = len(tables)
            tables.append(p.mass_table)
    MT = np.zeros((len(tables), max(t.size for t in tables)))
    for j, t in enumerate(tables):
        MT[j, : t.size] = t
    return P, AT, MT, index


def _raise_status(status: int, x) -> None:
    if status == 1:
        raise ValueError(
            f"|beta| went beyond +-{math.degrees(BETA_LIMIT_RAD)} deg within the step (the state "
            f"is frozen at beta = {math.degrees(x[X_BETA]):.3f} deg, its last valid value): the "
            "aerodynamic-angle kinematics (eq. 5.22) are singular at beta = +-90 deg"
        )
    raise ValueError(f"plant state became non-finite within the step (last valid state: {x!r})")


__all__ = [
    "AeroSpec",
    "ConstantMass",
    "ControlEffectiveness",
    "EngineSpec",
    "Plant",
    "aero_table",
    "build_param_row",
    "ideal_actuator",
    "stack_plants",
]


def _central_differences(f, v: np.ndarray, eps: float) -> np.ndarray:
    """df/dv (len f, len v) by central differences with the step eps max(1, |v_j|)."""
    cols = []
    for j in range(v.size):
        h = eps * max(1.0, abs(v[j]))
        vp = v.copy()
        vm = v.copy()
        vp[j] += h
        vm[j] -= h
        cols.append((f(vp) - f(vm)) / (2 * h))
    return np.stack(cols, axis=1)
