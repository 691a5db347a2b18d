"""The whole ascent, Mach 5 to 20, as one episode: ``spaceplane_env/TVCAscent-v0``.

:class:`CoupledAscent` couples the rotational plant (:mod:`spaceplane_env.dynamics`: the
thesis's attitude model with TVC, draining tanks, slosh as an option, plant faults) to the
translational equations of :mod:`spaceplane_env.trajectory` at the 0.04 s control step, by
operator splitting (docs/ascent.md), for ``n`` vehicles at once in one compiled pass
(:mod:`spaceplane_env.envs._ascent_kernels`), per vehicle:

1. the flight condition of the translational state (Mach, dynamic pressure, speed, ambient
   pressure) goes into the plant's parameter row, with each engine's thrust at that ambient
   pressure and the faults in force; the row and the aerodynamic table are the nearest
   integer-Mach design point's (``point``);
2. the plant steps the attitude with the command from the action and burns propellant (its
   mass tables move the COM and inertia); the translational model steps with the plant's
   alpha and bank and the engines' thrust and mass flow (fault scale and fluctuation
   included);
3. the velocity vector's turn over the step changes the aerodynamic angles by as much (the
   frozen plant holds the velocity's direction fixed);
4. the sensors read the rates and the angular acceleration (through the sensor faults), and
   the guidance (:class:`~spaceplane_env.trajectory.guidance.ProfileGuidance`) commands the
   next step's angle of attack, zero sideslip and bank.

The episode ends at Mach 20 (engine cutoff), when a propellant runs out, or when control is
lost (the attitude beyond the attitude episodes' loss bounds, or an invalid state).

:class:`TVCAscentEnv` is the Gymnasium env over one vehicle, :class:`TVCAscentVectorEnv` the
batched vector env: actions and the assignment as in ``TVCAttitude-v0`` (moment fractions
through the thesis or roll-capable assignment of the current design point, or gimbal
commands), the fault wrappers through the
:class:`~spaceplane_env.envs.fault_interface.FaultInterface` (onsets anywhere in flight).
``baselines.ascent.fly_ascent`` flies the vector env of one with a classic policy.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from functools import lru_cache
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from spaceplane_env.allocation import engine_geometry
from spaceplane_env.dynamics.layout import (
    E_EPS_MAX,
    N_AUX,
    N_CONTROL,
    N_PARAM,
    X_USED_FUEL,
    X_USED_OX,
    engine_slot,
)
from spaceplane_env.dynamics.threads import run_rows
from spaceplane_env.envs import ASCENT_ENV_ID, ASCENT_MAX_EPISODE_STEPS
from spaceplane_env.envs import _ascent_kernels as AK
from spaceplane_env.envs._kernels import SensorFaultRows, actions_finite, any_delay
from spaceplane_env.envs._vehicle import allocation_constants
from spaceplane_env.envs.core import ALLOCATIONS
from spaceplane_env.envs.fault_interface import FaultInterface
from spaceplane_env.envs.layout import N_AC
from spaceplane_env.envs.vector import reset_arguments
from spaceplane_env.faults import parse_scenario
from spaceplane_env.metrics import LossOfControlBounds
from spaceplane_env.trajectory import Earth, FlightState, TranslationalModel, eom
from spaceplane_env.trajectory.ascent import (
    ascent_success,
    nominal_engine,
    propellant_load,
    start_mach_rate,
    start_state,
)
from spaceplane_env.trajectory.eom import N_F, N_Y
from spaceplane_env.trajectory.guidance import ProfileGuidance

__all__ = [
    "ASCENT_ENV_ID",
    "ASCENT_OBSERVATION_NAMES",
    "END_NAMES",
    "CoupledAscent",
    "RollTvcRows",
    "TVCAscentEnv",
    "TVCAscentVectorEnv",
    "design_point_plant",
    "nearest_point",
    "velocity_turn",
]


#: The design points the ascent schedules on (the plant's row and aerodynamic table).
POINTS = tuple(range(5, 21))


@lru_cache(maxsize=2 * len(POINTS))
def design_point_plant(point: int, slosh: bool = False):
    """The plant at integer design Mach ``point`` (built once per process), rigid or with the
    tanks' slosh modes (``slosh``: their masses, attachment points and springs at the design
    point's fill level)."""
    from spaceplane_env.dynamics.plant import Plant

    if point not in POINTS:
        raise ValueError(f"point must be an integer Mach in 5-20, got {point!r}")
    if not isinstance(slosh, bool):
        raise ValueError(f"slosh must be True or False, got {slosh!r}")
    return Plant.from_config(float(point), slosh=slosh)


def nearest_point(mach):
    """The integer-Mach design point flown at ``mach`` (a number or an array; clamped to
    5-20), as a float: the rule the compiled step switches by (``np.rint``, ties to
    even)."""
    return np.clip(np.rint(mach), float(POINTS[0]), float(POINTS[-1]))


#: Observation entries of TVCAscent-v0 (before the previous action's, one per action entry).
ASCENT_OBSERVATION_NAMES = (
    "alpha", "beta", "sigma",                 # aerodynamic angles [rad]
    "p", "q", "r",                            # body rates [rad/s] (rate gyro)
    "omega_dot_x", "omega_dot_y", "omega_dot_z",  # angular acceleration [rad/s^2] (sensor)
    "alpha_cmd", "beta_cmd", "sigma_cmd",     # the guidance's command [rad]
    "err_alpha", "err_beta", "err_sigma",     # command - angle [rad]
    "mach", "qbar_kpa",                       # flight condition
    "altitude_residual_km",                   # altitude - the design points' at this Mach
    "gamma",                                  # flight-path angle [rad]
    "eps_1", "psi_1", "eps_2", "psi_2", "eps_3", "psi_3",  # gimbal angles [rad]
)  # fmt: skip
_LOW = np.array(
    [-math.pi] * 3 + [-2.0] * 3 + [-20.0] * 3 + [-math.pi] * 6 + [0.0, 0.0, -100.0, -math.pi / 2]
    + [-0.2] * 6
)  # fmt: skip
_HIGH = np.array(
    [math.pi] * 3 + [2.0] * 3 + [20.0] * 3 + [math.pi] * 6 + [30.0, 50.0, 100.0, math.pi / 2]
    + [0.2] * 6
)  # fmt: skip
ACTION_MODES = ("moment_fractions", "gimbal")


def observation_bounds(n_action: int) -> tuple[np.ndarray, np.ndarray]:
    """float32 (low, high) of TVCAscent-v0's observation with ``n_action`` action entries."""
    low = np.concatenate([_LOW, -np.ones(n_action)]).astype(np.float32)
    high = np.concatenate([_HIGH, np.ones(n_action)]).astype(np.float32)
    return low, high


#: Reward: -(tanh(sum((err / ANGLE_SCALE)^2)) + EFFORT_WEIGHT mean(action^2)) per step, and
#: -LOSS_PENALTY on the step that loses control.
ANGLE_SCALE_RAD = math.radians(0.5)
EFFORT_WEIGHT = 0.01
LOSS_PENALTY = 100.0


def velocity_turn(y0: np.ndarray, y1: np.ndarray, sigma: float, omega: float, dt: float):
    """How far the air-relative velocity turned over a step (states ``y0`` -> ``y1``) in the
    inertial frame, towards the (banked) lift and towards the right wing [rad]: the first
    lowers alpha, the second raises beta (the compiled step's own arithmetic)."""
    y0 = np.ascontiguousarray(y0, dtype=np.float64)
    y1 = np.ascontiguousarray(y1, dtype=np.float64)
    lift, side = AK.velocity_turn(y0, y1, float(sigma), float(omega), float(dt))
    return float(lift), float(side)


#: Length of the sensor-delay ring buffer [control steps] (delays up to 2 s fit).
SENSOR_HISTORY = 64
#: How a vehicle's flight ended, by the compiled step's code: None while flying.
END_NAMES = (None, "mach", "depleted", "lost")
#: How the plant command comes from the action (:class:`CoupledAscent` ``mode``).
MODES = ("thesis", "gimbal", "external")
_MODE_CODE = {"thesis": AK.MODE_THESIS, "gimbal": AK.MODE_GIMBAL, "external": AK.MODE_EXTERNAL}
#: From this many vehicles on, :meth:`CoupledAscent.step` splits the rows between threads
#: (:func:`spaceplane_env.dynamics.threads.run_rows`; measured with
#: ``benchmarks/bench_ascent.py``'s vector table: below it a worker's hand-over costs more
#: than its half of the rows saves).
THREAD_MIN_ROWS = 32


@lru_cache(maxsize=2)
def _points(slosh: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The design points' nominal parameter rows (16, N_PARAM), aerodynamic tables (16,
    n_alpha, AT_COLS) and mass tables, Mach 5 to 20 (read-only). The rigid vehicle's mass
    table is one for all points (1, n_mt); with slosh each point has its own (16, n_mt):
    their slosh blocks hold the modes at the point's fill level."""
    plants = [design_point_plant(p, slosh) for p in POINTS]
    rows = np.array([pl.params for pl in plants], dtype=np.float64)
    tables = np.array([pl.aero_table for pl in plants], dtype=np.float64)
    if slosh:
        mass = np.array([pl.mass_table for pl in plants], dtype=np.float64)
    else:
        mass = np.ascontiguousarray(plants[0].mass_table, dtype=np.float64).reshape(1, -1)
        if any(not np.array_equal(pl.mass_table, mass[0]) for pl in plants[1:]):
            raise RuntimeError("the rigid design points' mass tables differ")
    for a in (rows, tables, mass):
        a.setflags(write=False)
    return rows, tables, mass


class CoupledAscent:
    """``n`` vehicles flying the ascent side by side, each one the rotational plant and the
    translational model stepped together (module docstring), by one compiled pass per step
    (:mod:`spaceplane_env.envs._ascent_kernels`); the rows are independent, so a vehicle's
    flight does not depend on ``n`` or on its row.

    Per step :meth:`step` with the rows' actions (``mode="thesis"``: moment fractions through
    the thesis's assignment of the design point flown, built at the vehicle's state when it
    enters that point; ``"gimbal"``: gimbal and roll-thruster fractions; ``"external"``: the
    plant command written into :attr:`u` by the caller). The guidance's command for the next
    step is in :attr:`cmd` after each step and after :meth:`reset`. Faults act through
    :attr:`fault_interface` (what the fault wrappers use; :meth:`schedule_faults` for parsed
    specs), plant and sensor faults, each from the first step that starts at or after its
    onset (the sensor noise from the row's generator in :attr:`rngs`).

    State per row (arrays, first axis the vehicle): ``x`` the plant's, ``y`` the translational
    (r, V, m), ``t`` [s] since Mach 5, ``fsv`` the flight state (slots of
    :mod:`spaceplane_env.trajectory.eom`; :meth:`flight_state`), ``point`` the design point
    flown, ``cmd`` the attitude command (alpha, beta, sigma) [rad], ``omega_dot`` the plant's
    angular acceleration [rad/s^2], ``end`` the compiled end code (:meth:`end_name`: None
    while flying, else ``"mach"``, ``"depleted"`` or ``"lost"``), ``switched`` whether the
    last step entered a new design point; :meth:`records` the (Mach, time [s], altitude [m],
    the design points' altitude [m]) at each integer Mach passed.
    """

    def __init__(
        self,
        n: int = 1,
        earth: Earth | None = None,
        guidance: ProfileGuidance | None = None,
        mach_end: float = 20.0,
        mode: str = "external",
        n_action: int = 3,
        slosh: bool = False,
    ):
        if not isinstance(n, (int, np.integer)) or isinstance(n, bool) or n < 1:
            raise ValueError(f"n must be an integer >= 1, got {n!r}")
        if not (math.isfinite(mach_end) and 5.0 < mach_end <= 20.0):
            raise ValueError(f"mach_end must be in (5, 20], got {mach_end!r}")
        if mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
        need = 7 if mode == "gimbal" else 3
        if n_action != need:
            raise ValueError(
                f"n_action must be {need} in mode {mode!r} (moment fractions: 3; gimbal "
                f"and roll-thruster fractions: 7), got {n_action!r}"
            )
        if guidance is not None and type(guidance) is not ProfileGuidance:
            raise ValueError(
                "guidance must be a ProfileGuidance (the compiled step reads its parameters, "
                f"not its methods), got {type(guidance).__name__}"
            )
        if not isinstance(slosh, bool):
            raise ValueError(f"slosh must be True or False, got {slosh!r}")
        n = int(n)
        self.n = n
        self.mode = mode
        self.slosh = slosh
        self.earth = earth or Earth()
        self.guidance = g = guidance or ProfileGuidance()
        self.mach_end = float(mach_end)
        self.trans = TranslationalModel(earth=self.earth)
        self.engine = eng = nominal_engine()
        self.load, _ = propellant_load()
        self.loss = LossOfControlBounds()
        p5 = design_point_plant(5, slosh)
        self.dt = dt = float(p5.control_dt_s)
        lim = float(min(p5.params[engine_slot(e, E_EPS_MAX)] for e in (1, 2, 3)))
        self.fault_interface = FaultInterface(n, lim, dt)
        self.fault_interface.clock = lambda index: float(self.t[index])
        points_p, points_at, points_mt = _points(slosh)
        nx = p5.n_x
        self.x = np.zeros((n, nx))
        self.u = np.zeros((n, N_CONTROL))
        self.p = np.zeros((n, N_PARAM))
        self._at = np.ascontiguousarray(np.repeat(points_at[:1], n, axis=0))
        self._mt = points_mt
        self._mt_index = np.zeros(n, dtype=np.int64)
        self._xo = np.zeros((n, nx))
        self.aux = np.zeros((n, N_AUX))
        self.y = np.zeros((n, N_Y))
        self._q = np.tile(self.trans.q, (n, 1))
        self.fsv = np.zeros((n, N_F))
        self.t = np.zeros(n)
        self.cmd = np.zeros((n, 3))
        self.omega_dot = np.zeros((n, 3))
        self._mach_rate = np.zeros(n)
        self._next_mach = np.zeros(n, dtype=np.int64)
        self.point = np.full(n, POINTS[0], dtype=np.int64)
        self.end = np.zeros(n, dtype=np.int64)
        self.switched = np.zeros(n, dtype=bool)
        self._rec = np.zeros((n, AK.MAX_RECORDS, AK.N_REC_COLS))
        self._n_rec = np.zeros(n, dtype=np.int64)
        self.steps = np.zeros(n, dtype=np.int64)
        self.ac = np.zeros((n, N_AC))
        self.action = np.zeros((n, int(n_action)))
        self.eta = np.zeros((n, 3))
        self.reward = np.zeros(n)
        self.obs = np.zeros((n, len(ASCENT_OBSERVATION_NAMES) + int(n_action)), np.float32)
        self.obs_low, self.obs_high = observation_bounds(int(n_action))
        self._guide = (g.profile, g.constants)
        cst = np.zeros(AK.N_CST)
        cst[AK.C_DT] = dt
        cst[AK.C_T_VAC] = eng.thrust_vac_n
        cst[AK.C_MDOT] = eng.mdot_kgps
        cst[AK.C_EXIT_AREA] = eng.exit_area_m2
        cst[AK.C_OMEGA] = self.earth.omega_radps
        cst[AK.C_MACH_END] = self.mach_end
        cst[AK.C_OX_KG] = self.load.oxidizer_kg
        cst[AK.C_FUEL_KG] = self.load.fuel_kg
        cst[AK.C_LOSS_ANGLE] = self.loss.angle_error_rad
        cst[AK.C_LOSS_RATE] = self.loss.rate_radps
        cst[AK.C_ANGLE_SCALE] = ANGLE_SCALE_RAD
        cst[AK.C_EFFORT_WEIGHT] = EFFORT_WEIGHT
        cst[AK.C_LOSS_PENALTY] = LOSS_PENALTY
        self._cst = cst
        # the start, the same for every episode: trimmed at Mach 5, the first command
        x0 = np.asarray(p5.trim().x, dtype=np.float64).copy()
        y0 = start_state(self.earth)
        fs0 = np.zeros(N_F)
        eom.flight_state(y0, self.trans.q, self.trans.atm, self.trans.aero_tab, fs0)
        mach_rate0 = start_mach_rate(g, self.trans.flight_state(y0))
        climb0 = fs0[eom.F_V] * math.sin(fs0[eom.F_GAMMA])
        alpha0 = g.step(None, dt, fs0[eom.F_MACH], fs0[eom.F_H], climb0, mach_rate0)
        self._start = (x0, y0, fs0, float(mach_rate0), float(alpha0))
        self._ac0 = allocation_constants(engine_geometry(p5, x0))
        self._plant = (
            self.x, self.u, self.p, self._at, self._mt, self._mt_index, self._xo, self.aux,
        )  # fmt: skip
        self._points_b = (points_p, points_at)
        self._trans = (self.y, self._q, self.fsv, self.trans.atm, self.trans.aero_tab)
        self._flight = (
            self.t, self.cmd, self.omega_dot, self._mach_rate, self._next_mach, self.point,
            self.end, self.switched, self._rec, self._n_rec, self.steps,
        )  # fmt: skip
        fi = self.fault_interface
        self._faults = (
            fi.thrust_scale, fi.fluct_amplitude, fi.fluct_period_s, fi.fluct_phase_rad,
            fi.stuck, fi.stuck_rad, fi.rate_limit_rps, fi.lag_s, np.ones((n, 3)),
        )  # fmt: skip
        self._act = (_MODE_CODE[mode], self.ac, self.action, self.eta)
        self._out = (self.obs, self.reward, self.obs_low, self.obs_high)
        #: the rate gyro's [rad/s] and the angular acceleration sensor's [rad/s^2] readings
        self.rates_meas = np.zeros((n, 3))
        self.acc_meas = np.zeros((n, 3))
        self._readings = (
            self.rates_meas, self.acc_meas, self.fsv, self.obs, self.reward,
            np.zeros(n, dtype=bool),
        )  # fmt: skip
        #: each row's generator of sensor noise (the envs set them from their seeds)
        self.rngs = [np.random.default_rng() for _ in range(n)]
        # the sensors' readings of the last SENSOR_HISTORY steps, written every step (a
        # delay that starts in flight reads the flight's past readings)
        self._history = np.zeros((n, SENSOR_HISTORY, 2, 3))
        self._noise_z = np.zeros((n, 2, 3))
        self._no_sensor_faults = tuple(
            SensorFaultRows(
                False, self._history, fi.delay_steps, fi.bias, fi.noise_std, self._noise_z,
                False,
            )
        )  # fmt: skip
        #: every row (the ``active`` mask of a step of all)
        self.all_rows = np.ones(n, dtype=bool)
        self.reset()

    # -- episodes ------------------------------------------------------------------------------
    def reset(self, rows=None) -> None:
        """Vehicles ``rows`` (all when None) back to the Mach 5 design point, trimmed, without
        faults, with the guidance's first command."""
        rows = self._rows(rows)
        self._history[rows] = 0.0
        self.fault_interface.clear(rows)
        self.fault_interface.clear_dirty()
        AK.reset_rows(rows, self._plant, self._trans, self._flight, self._start, self._points_b[1])
        self.ac[rows] = self._ac0
        self.action[rows] = 0.0
        self.eta[rows] = 0.0
        self.reward[rows] = 0.0
        AK.observe_rows(
            rows, self._plant, self._trans, self._flight, self._guide, self._act, self._out,
            self._readings,
        )  # fmt: skip

    def _rows(self, rows) -> np.ndarray:
        """``rows`` (None: all; a bool mask of shape (n,); or row indices) as indices."""
        if rows is None:
            return np.arange(self.n)
        r = np.asarray(rows)
        if r.dtype == bool:
            if r.shape != (self.n,):
                raise ValueError(f"rows as a mask must have shape ({self.n},), got {r.shape}")
            return np.flatnonzero(r)
        if r.size and (not np.issubdtype(r.dtype, np.integer) or r.min() < 0 or r.max() >= self.n):
            raise ValueError(f"rows must be vehicle indices in [0, {self.n - 1}], got {rows!r}")
        return r.astype(np.int64).ravel()

    def schedule_faults(self, specs, index: int = 0) -> None:
        """Apply parsed faults to vehicle ``index`` now if their onset has come, else from the
        first step at or after it (:meth:`FaultInterface.schedule`)."""
        self.fault_interface.schedule(specs, index)

    # -- stepping ------------------------------------------------------------------------------
    def step(self, actions=None, active=None, checked: bool = False) -> None:
        """One control step of the flying vehicles (``active``: a bool mask of the rows to
        step, all when None; every stepped row must be flying). ``actions`` (n, n_action):
        finite, clipped to [-1, 1]; ignored (may be None) in mode ``"external"``, where the
        caller wrote :attr:`u`. ``checked``: the caller (an env) has checked ``actions`` and
        ``active`` already."""
        if active is None:
            act = self.all_rows
        elif checked:
            act = active
        else:
            act = active
            if not (isinstance(act, np.ndarray) and act.dtype == bool and act.shape == (self.n,)):
                raise ValueError(f"active must be a bool array of shape ({self.n},) or None")
        if actions is not None and not checked:
            a = actions
            shape = (self.n, self.action.shape[1])
            if not (
                isinstance(a, np.ndarray) and a.dtype == np.float64 and a.flags.c_contiguous
                and a.shape == shape
            ):  # fmt: skip
                raise ValueError(f"actions must be a C-contiguous float64 array of shape {shape}")
            if not actions_finite(a, act):
                raise ValueError("actions must be finite")
        elif actions is None and self.mode != "external":
            raise ValueError(f"mode {self.mode!r} steps with actions; got None")
        if self.end.any() and (ended := np.flatnonzero(act & (self.end != AK.END_FLYING))).size:
            k = int(ended[0])
            raise RuntimeError(
                f"vehicle {k}'s ascent has ended ({self.end_name(k)}); reset() it first"
            )
        fi = self.fault_interface
        if fi.pending_any:
            for k in np.flatnonzero((fi.next_onset_s <= self.t + 1e-9) & act).tolist():
                fi.apply_due(k)
        a = self.action if actions is None else actions
        args = (
            a, act, self._plant, self._points_b, self._trans, self._flight, self._faults,
            self._guide, self._cst, self._act, self._out, self._readings,
            self._sensor_faults(act) if fi.sensor_corrupt else self._no_sensor_faults,
            True if self.slosh else None,
        )  # fmt: skip
        if self.n >= THREAD_MIN_ROWS:
            run_rows(AK.step_rows, self.n, *args)
        else:
            AK.step_rows(*args, 0, self.n)
        if self.mode != "external" and self.switched.any():
            # the assignment's constants (and the gimbal limits) of the point entered
            for k in np.flatnonzero(self.switched).tolist():
                geometry = engine_geometry(self.plant_of(k), self.x[k])
                self.ac[k] = allocation_constants(geometry)

    def _sensor_faults(self, act: np.ndarray) -> tuple:
        """This step's sensor-fault bundle: the noise of each noisy stepped row drawn from
        its generator, in row order (as the attitude env's v0 draws it), and the readings'
        ring buffer for the delays."""
        fi = self.fault_interface
        for k in np.flatnonzero(fi.noise_std.reshape(self.n, 6).any(axis=1) & act).tolist():
            self._noise_z[k] = self.rngs[k].standard_normal(6).reshape(2, 3)
        return tuple(
            SensorFaultRows(
                True, self._history, fi.delay_steps, fi.bias, fi.noise_std, self._noise_z,
                bool(any_delay(fi.delay_steps)),
            )
        )  # fmt: skip

    # -- per-vehicle views ---------------------------------------------------------------------
    def end_name(self, k: int = 0) -> str | None:
        """How vehicle ``k``'s flight ended: None while flying, ``"mach"``, ``"depleted"`` or
        ``"lost"``."""
        return END_NAMES[int(self.end[k])]

    def plant_of(self, k: int = 0):
        """The :class:`~spaceplane_env.dynamics.plant.Plant` of the design point vehicle ``k``
        flies."""
        return design_point_plant(int(self.point[k]), self.slosh)

    def flight_state(self, k: int = 0) -> FlightState:
        """Vehicle ``k``'s flight state."""
        f = self.fsv[k]
        return FlightState(*(float(f[i]) for i in range(N_F)))

    def records(self, k: int = 0) -> list[tuple[float, float, float, float]]:
        """(Mach, time [s], altitude [m], the design points' altitude [m]) at each integer
        Mach vehicle ``k`` passed."""
        return [tuple(float(v) for v in r) for r in self._rec[k, : self._n_rec[k]]]

    def propellant_used_kg(self, k: int = 0) -> float:
        return float(self.x[k, X_USED_OX] + self.x[k, X_USED_FUEL])

    def max_altitude_residual_m(self, k: int = 0) -> float:
        r = self._rec[k, : self._n_rec[k]]
        return float(np.max(np.abs(r[:, AK.R_ALT] - r[:, AK.R_REF_ALT]), initial=0.0))

    def success(self, k: int = 0) -> bool:
        """:func:`~spaceplane_env.trajectory.ascent.ascent_success` of vehicle ``k``'s flight
        so far."""
        return ascent_success(
            self.end_name(k),
            self.max_altitude_residual_m(k),
            self.propellant_used_kg(k),
            self.load.usable_kg,
        )


class TVCAscentEnv(gym.Env):
    """The whole ascent from Mach 5 to 20 as one episode (:class:`CoupledAscent`).

    Action (Box in [-1, 1]): ``action_mode="moment_fractions"`` (3: the moment fractions
    eta, through the ``allocation`` assignment of the design point flown, ``"thesis"`` or
    ``"roll-tvc"``) or ``"gimbal"`` (7: each engine's elevation and azimuth as a fraction of
    its gimbal limit, then the roll thrusters' torque as a fraction of theirs).

    Observation (float32, :data:`ASCENT_OBSERVATION_NAMES` then the previous action): the
    attitude, the rate gyro's and the angular acceleration sensor's readings (exact, as
    TVCAttitude-v0's, unless a sensor fault acts), the guidance's command and the error, Mach,
    dynamic pressure, the altitude against the design points' at this Mach, the flight-path
    angle and the gimbal angles.

    Reward: ``-(tanh(sum((err / 0.5 deg)^2)) + 0.01 mean(action^2))`` per step, -100 on the
    step that loses control. Terminated at Mach 20 (``info["end"] == "mach"``), when a
    propellant runs out (``"depleted"``) or when control is lost (``"lost"``); truncated by
    the registration's ``TimeLimit`` (15,000 steps, 600 s). ``info["success"]`` at the end:
    Mach 20 within 5 km of the design points at every integer Mach, within the usable load.

    Options: ``guidance`` (:class:`~spaceplane_env.trajectory.guidance.ProfileGuidance`;
    default the closed-loop profile), ``earth`` (:class:`~spaceplane_env.trajectory.Earth`;
    default WGS 84 without J2), ``mach_end`` (the engine cutoff's Mach, in (5, 20]),
    ``slosh`` (the tanks' slosh modes in the plant, those of the design point flown: their
    parameters change at each design-point switch; the modes' states carry over).

    Faults: the fault wrappers of :mod:`spaceplane_env.wrappers` act through
    :attr:`fault_interface`, onsets in seconds after Mach 5: the plant faults (engine out,
    stuck nozzle, thrust scale, fluctuation, gimbal dynamics) on the plant and the
    translational motion, the sensor faults (noise, bias, delay of the rates or the angular
    acceleration) on the observation's readings, as in TVCAttitude-v0 (the noise drawn from
    the env's ``np_random``).
    """

    metadata = {"render_modes": []}

    def __init__(
        self,
        action_mode: str = "moment_fractions",
        allocation: str = "thesis",
        guidance: ProfileGuidance | None = None,
        earth: Earth | None = None,
        mach_end: float = 20.0,
        slosh: bool = False,
    ):
        mode = _check_modes(action_mode, allocation)
        self.action_mode = action_mode
        self.allocation = allocation
        self.n_action = 3 if action_mode == "moment_fractions" else 7
        self.coupled = c = CoupledAscent(
            1, earth, guidance, mach_end, mode=mode, n_action=self.n_action, slosh=slosh
        )
        self.fault_interface = c.fault_interface
        self._roll = RollTvcRows(c) if mode == "external" else None
        self.action_space = gym.spaces.Box(-1.0, 1.0, (self.n_action,), np.float32)
        self.observation_space = gym.spaces.Box(c.obs_low, c.obs_high, dtype=np.float32)
        self._a = np.zeros((1, self.n_action))
        self._rows = np.zeros(1, dtype=np.int64)

    @property
    def time_s(self) -> float:
        """Time since Mach 5 [s]."""
        return float(self.coupled.t[0])

    def _info(self) -> dict:
        c = self.coupled
        info = {
            "mach": float(c.fsv[0, eom.F_MACH]),
            "altitude_m": float(c.fsv[0, eom.F_H]),
            "time_s": float(c.t[0]),
            "point": int(c.point[0]),
            "faults": [dict(f) for f in self.fault_interface.active[0]],
        }
        end = c.end_name(0)
        if end is not None:
            info.update(
                end=end,
                success=c.success(0),
                max_altitude_residual_m=c.max_altitude_residual_m(0),
                propellant_used_kg=c.propellant_used_kg(0),
            )
        return info

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.coupled.rngs[0] = self.np_random  # the sensor noise's draws
        self.coupled.reset()
        if self._roll is not None:
            self._roll.reset(self._rows)
        return self.coupled.obs[0].copy(), self._info()

    def step(self, action):
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        if a.shape != (self.n_action,):
            raise ValueError(f"action must have shape ({self.n_action},), got {np.shape(action)}")
        if not np.all(np.isfinite(a)):
            raise ValueError("action must be finite")
        c = self.coupled
        self._a[0] = a
        if self._roll is not None:
            if c.end[0] == 0:
                self._roll.write_u(self._a, self._rows)
        c.step(self._a, checked=True)
        end = c.end_name(0)
        return c.obs[0].copy(), float(c.reward[0]), end is not None, False, self._info()


def _check_modes(action_mode: str, allocation: str) -> str:
    """The :class:`CoupledAscent` mode of an env's ``action_mode`` and ``allocation``."""
    if action_mode not in ACTION_MODES:
        raise ValueError(f"action_mode must be one of {ACTION_MODES}, got {action_mode!r}")
    if allocation not in ALLOCATIONS:
        names = " or ".join(repr(a) for a in ALLOCATIONS)
        raise ValueError(f"allocation must be {names}, got {allocation!r}")
    if action_mode == "gimbal":
        return "gimbal"
    return "thesis" if allocation == "thesis" else "external"


class RollTvcRows:
    """The roll-capable assignment of each vehicle of a :class:`CoupledAscent` (a bounded
    least squares, in Python): built on the vehicle's geometry when it enters a design point,
    warm-started from the last point's command, as the thesis assignment's constants are
    rebuilt in the compiled step's mode ``"thesis"``."""

    def __init__(self, coupled: CoupledAscent):
        self.coupled = coupled
        self._alloc: list = [None] * coupled.n
        self._point = np.zeros(coupled.n, dtype=np.int64)

    def reset(self, rows) -> None:
        for k in np.asarray(rows).tolist():
            self._alloc[k] = None

    def write_u(self, actions: np.ndarray, rows) -> None:
        """The plant commands of vehicles ``rows`` for their moment fractions ``actions``
        (n, 3) into the coupled ascent's ``u``."""
        from spaceplane_env.allocation import make_allocator

        c = self.coupled
        for k in np.asarray(rows).tolist():
            old = self._alloc[k]
            if old is None or self._point[k] != c.point[k]:
                new = make_allocator("roll-tvc", engine_geometry(c.plant_of(k), c.x[k]))
                if old is not None:
                    new.continue_from(old)
                self._alloc[k], self._point[k] = new, c.point[k]
            c.u[k] = self._alloc[k](np.clip(actions[k], -1.0, 1.0))


class TVCAscentVectorEnv(VectorEnv):
    """``num_envs`` copies of :class:`TVCAscentEnv` in one batch: one compiled pass per step
    over all sub-envs (:class:`CoupledAscent`, split between threads from
    :data:`THREAD_MIN_ROWS` sub-envs on).

    Sub-env ``i`` equals a single env stepped side by side (observations, rewards, flags and
    trajectories bit for bit). Autoreset is ``NEXT_STEP``: the step after a sub-env ends
    resets it (its action is ignored) and returns its first observation with reward 0.
    Truncation after ``max_episode_steps`` replaces the single env's ``TimeLimit``.

    Args:
        num_envs: number of sub-envs.
        action_mode, allocation: as for the single env.
        faults: None; one scenario (a list of fault specs in the one grammar of
            :mod:`spaceplane_env.faults`, e.g. ``["out:2@95"]``) for every sub-env; or a list
            of ``num_envs`` scenarios (None for none). Each episode of a sub-env flies its
            scenario, onsets in seconds after Mach 5.
        max_episode_steps: episode length in control steps (0.04 s each).
        guidance, earth, mach_end, slosh: as for the single env.

    ``infos`` is empty except on steps where a sub-env's flight ends: then ``"end"`` (the
    end's name, ``"mach"``, ``"depleted"`` or ``"lost"``), ``"success"`` and
    ``"max_altitude_residual_m"``, each with its Gymnasium mask (``"_end"``, ...) of the
    sub-envs that ended (``"time"`` for a truncation). The fault state is in
    :attr:`fault_interface`.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        num_envs: int = 1,
        action_mode: str = "moment_fractions",
        allocation: str = "thesis",
        faults: Any = None,
        max_episode_steps: int = ASCENT_MAX_EPISODE_STEPS,
        render_mode: str | None = None,
        guidance: ProfileGuidance | None = None,
        earth: Earth | None = None,
        mach_end: float = 20.0,
        slosh: bool = False,
    ):
        if (
            not isinstance(num_envs, (int, np.integer))
            or isinstance(num_envs, bool)
            or (num_envs < 1)
        ):
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        if render_mode is not None:
            raise ValueError("the vector env does not render")
        if not isinstance(max_episode_steps, (int, np.integer)) or max_episode_steps < 1:
            raise ValueError(
                f"max_episode_steps must be an integer >= 1, got {max_episode_steps!r}"
            )
        mode = _check_modes(action_mode, allocation)
        n = int(num_envs)
        self.num_envs = n
        self.action_mode, self.allocation = action_mode, allocation
        self.max_episode_steps = int(max_episode_steps)
        self.render_mode = None
        self.n_action = 3 if action_mode == "moment_fractions" else 7
        self.coupled = c = CoupledAscent(
            n, earth, guidance, mach_end, mode=mode, n_action=self.n_action, slosh=slosh
        )
        self._roll = RollTvcRows(c) if mode == "external" else None
        lim_deg = math.degrees(c.fault_interface.gimbal_limit_rad)
        self._scenarios: list | None = None
        if faults is not None:
            fl = list(faults)
            if len(fl) == n and all(
                f is None or (isinstance(f, Sequence) and not isinstance(f, (str, Mapping)))
                for f in fl
            ):
                self._scenarios = [parse_scenario(f or [], lim_deg) for f in fl]
            else:
                self._scenarios = [parse_scenario(fl, lim_deg)] * n
        self.single_action_space = spaces.Box(-1.0, 1.0, (self.n_action,), np.float32)
        self.single_observation_space = spaces.Box(c.obs_low, c.obs_high, dtype=np.float32)
        self.action_space = batch_space(self.single_action_space, n)
        self.observation_space = batch_space(self.single_observation_space, n)
        self._autoreset = np.zeros(n, dtype=bool)
        self._has_reset = False

    @property
    def fault_interface(self) -> FaultInterface:
        """The batch's :class:`~spaceplane_env.envs.fault_interface.FaultInterface`."""
        return self.coupled.fault_interface

    def _reset_rows(self, rows: np.ndarray) -> None:
        c = self.coupled
        c.reset(rows)
        if self._roll is not None:
            self._roll.reset(rows)
        if self._scenarios is not None:
            for k in rows.tolist():
                c.schedule_faults(self._scenarios[k], k)

    def reset(self, *, seed: int | Sequence[int] | None = None, options: dict | None = None):
        """All sub-envs (or ``options["reset_mask"]``'s) back to Mach 5. ``seed`` seeds the
        sub-envs' generators (the sensor noise's draws): an int ``s`` gives sub-env ``i``
        ``s + i``, as Gymnasium's ``SyncVectorEnv``; a list gives each its own (None: left
        as it is, fresh at the first reset)."""
        seeds, mask = reset_arguments(seed, options, self.num_envs)
        rngs = self.coupled.rngs
        for k in np.flatnonzero(mask).tolist():
            if seeds[k] is not None or not self._has_reset:
                rngs[k] = seeding.np_random(seeds[k])[0]
        self._reset_rows(np.flatnonzero(mask))
        self._autoreset[mask] = False
        self._has_reset = True
        return self.coupled.obs.copy(), {}

    def step(self, actions):
        if not self._has_reset:
            raise RuntimeError("call reset() before step()")
        c, ar = self.coupled, self._autoreset
        n = self.num_envs
        a = actions
        if not (isinstance(a, np.ndarray) and a.dtype == np.float64 and a.flags.c_contiguous):
            a = np.ascontiguousarray(a, dtype=np.float64)
        if a.shape != (n, self.n_action):
            raise ValueError(f"actions must have shape {(n, self.n_action)}, got {a.shape}")
        resets = ar.any()
        active = ~ar if resets else None
        if not actions_finite(a, c.all_rows if active is None else active):
            raise ValueError("actions must be finite")
        if resets:
            self._reset_rows(np.flatnonzero(ar))
        if self._roll is not None:
            self._roll.write_u(a, np.flatnonzero(~ar))
        c.step(a, active, checked=True)
        terminated = c.end != 0
        truncated = c.steps >= self.max_episode_steps
        if resets:
            terminated &= active
            truncated &= active
        ended = terminated | truncated
        infos = self._end_infos(ended) if ended.any() else {}
        self._autoreset = ended
        return c.obs.copy(), c.reward.copy(), terminated, truncated, infos

    def _end_infos(self, ended: np.ndarray) -> dict:
        c = self.coupled
        rows = np.flatnonzero(ended).tolist()
        end = np.full(self.num_envs, None, dtype=object)
        success = np.zeros(self.num_envs, dtype=bool)
        resid = np.zeros(self.num_envs)
        for k in rows:
            end[k] = c.end_name(k) or "time"
            success[k] = c.success(k)
            resid[k] = c.max_altitude_residual_m(k)
        return {
            "end": end, "_end": ended.copy(), "success": success, "_success": ended.copy(),
            "max_altitude_residual_m": resid, "_max_altitude_residual_m": ended.copy(),
        }  # fmt: skip

    def close_extras(self, **kwargs):
        pass
