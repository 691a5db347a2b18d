"""The whole ascent, Mach 5 to 20, as one episode: ``spaceplane_env/TVCAscent-v0``.

:class:`CoupledAscent` couples the rotational plant (:mod:`spaceplane_env.dynamics`: the
thesis's attitude model with TVC, draining tanks and plant faults) to the translational
equations of :mod:`spaceplane_env.trajectory` at the 0.04 s control step, by operator
splitting (docs/ascent.md):

1. the flight condition of the translational state (Mach, dynamic pressure, speed, ambient
   pressure) goes into the plant's parameter row (:meth:`CoupledAscent.params`), with each
   engine's thrust at that ambient pressure; the row and the aerodynamic table are the
   nearest integer-Mach design point's (``point``);
2. the guidance (:class:`~spaceplane_env.trajectory.guidance.ProfileGuidance`) commands the
   angle of attack, zero sideslip and bank (:meth:`CoupledAscent.command`);
3. the plant steps the attitude with the command ``u`` and burns propellant (its mass tables
   move the COM and inertia); the translational model steps with the plant's alpha and bank
   and the engines' thrust and mass flow (fault scale and fluctuation included);
4. the velocity vector's turn over the step changes the aerodynamic angles by as much (the
   frozen plant holds the velocity's direction fixed).

The episode ends at Mach 20 (engine cutoff), when a propellant runs out, or when control is
lost (the attitude beyond the attitude episodes' loss bounds, or an invalid plant state).

:class:`TVCAscentEnv` is the Gymnasium env over it: actions and the assignment as in
``TVCAttitude-v0`` (moment fractions through the thesis or roll-capable assignment of the
current design point, or gimbal commands), the fault wrappers through its
:class:`~spaceplane_env.envs.fault_interface.FaultInterface` (plant faults, onsets anywhere
in flight). ``baselines.ascent.fly_ascent`` flies :class:`CoupledAscent` with the classic
controllers.
"""

from __future__ import annotations

import math
from functools import lru_cache

import gymnasium as gym
import numpy as np

from spaceplane_env.dynamics.layout import (
    A_OMEGA_DOT,
    A_STATUS,
    E_EPS_MAX,
    E_FLUCT_AMP,
    E_FLUCT_OMEGA,
    E_FLUCT_PHASE,
    E_MDOT,
    E_PSI_MAX,
    E_SCALE,
    E_THRUST,
    N_AUX,
    P_MACH,
    P_PA,
    P_QBAR,
    P_RCS_MAX,
    P_VEL,
    STATUS_OK,
    X_ALPHA,
    X_BETA,
    X_GIMBAL,
    X_P,
    X_SIGMA,
    X_TIME,
    X_USED_FUEL,
    X_USED_OX,
    engine_slot,
)
from spaceplane_env.envs import ASCENT_ENV_ID
from spaceplane_env.envs import _kernels as K
from spaceplane_env.envs.core import ALLOCATIONS
from spaceplane_env.envs.fault_interface import FaultInterface
from spaceplane_env.faults import PLANT_FAULT_TYPES
from spaceplane_env.metrics import LossOfControlBounds
from spaceplane_env.trajectory import Earth, TranslationalModel
from spaceplane_env.trajectory.ascent import (
    ascent_success,
    mach_crossings,
    nominal_engine,
    propellant_load,
    start_mach_rate,
    start_state,
)
from spaceplane_env.trajectory.guidance import ProfileGuidance

__all__ = [
    "ASCENT_ENV_ID",
    "ASCENT_OBSERVATION_NAMES",
    "CoupledAscent",
    "TVCAscentEnv",
    "design_point_plant",
    "nearest_point",
    "velocity_turn",
]


#: The design points the ascent schedules on (the plant's row and aerodynamic table).
POINTS = tuple(range(5, 21))


@lru_cache(maxsize=len(POINTS))
def design_point_plant(point: int):
    """The rigid plant at integer design Mach ``point`` (built once per process)."""
    from spaceplane_env.dynamics.plant import Plant

    if point not in POINTS:
        raise ValueError(f"point must be an integer Mach in 5-20, got {point!r}")
    return Plant.from_config(float(point))


def nearest_point(mach: float) -> int:
    """The integer-Mach design point flown at ``mach`` (clamped to 5-20)."""
    return int(min(max(round(mach), POINTS[0]), POINTS[-1]))


# the parameter-row slots of engines 1-3 that the coupling reads and writes
_SCALE = np.array([engine_slot(e, E_SCALE) for e in (1, 2, 3)])
_THRUST = np.array([engine_slot(e, E_THRUST) for e in (1, 2, 3)])
_MDOT = np.array([engine_slot(e, E_MDOT) for e in (1, 2, 3)])
_FLUCT = tuple(
    (engine_slot(e, E_FLUCT_AMP), engine_slot(e, E_FLUCT_OMEGA), engine_slot(e, E_FLUCT_PHASE))
    for e in (1, 2, 3)
)


def _thrust_factors(params: np.ndarray, t_s: float) -> float:
    """The engines' summed thrust and mass-flow factor at time ``t_s`` [s] as the plant
    applies it: each engine's fault scale times its sine fluctuation."""
    total = 0.0
    for scale, (amp, om, ph) in zip(_SCALE.tolist(), _FLUCT, strict=True):
        total += params[scale] * (1.0 + params[amp] * math.sin(params[om] * t_s + params[ph]))
    return float(total)


def velocity_turn(y0: np.ndarray, y1: np.ndarray, sigma: float, omega: float, dt: float):
    """How far the air-relative velocity turned over a step (states ``y0`` -> ``y1``) in the
    inertial frame, towards the (banked) lift and towards the right wing [rad]: the first
    lowers alpha, the second raises beta. (Scalar arithmetic: numpy's per-call cost on
    3-vectors was a third of the ascent's step.)"""
    c, s = math.cos(omega * dt), math.sin(omega * dt)
    w0, w1, w2 = float(y1[3]), float(y1[4]), float(y1[5])
    v1x, v1y, v1z = c * w0 - s * w1, s * w0 + c * w1, w2
    n1 = math.sqrt(v1x * v1x + v1y * v1y + v1z * v1z)
    a0, a1, a2 = float(y0[3]), float(y0[4]), float(y0[5])
    n0 = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
    ux, uy, uz = a0 / n0, a1 / n0, a2 / n0
    dx, dy, dz = v1x / n1 - ux, v1y / n1 - uy, v1z / n1 - uz
    r0, r1, r2 = float(y0[0]), float(y0[1]), float(y0[2])
    nr = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
    wx, wy, wz = r0 / nr, r1 / nr, r2 / nr
    d = wx * ux + wy * uy + wz * uz
    lx, ly, lz = wx - d * ux, wy - d * uy, wz - d * uz
    nl = math.sqrt(lx * lx + ly * ly + lz * lz)
    lx, ly, lz = lx / nl, ly / nl, lz / nl
    # right wing = V x up
    sx, sy, sz = uy * lz - uz * ly, uz * lx - ux * lz, ux * ly - uy * lx
    sg, cg = math.sin(sigma), math.cos(sigma)
    lift = (cg * lx + sg * sx) * dx + (cg * ly + sg * sy) * dy + (cg * lz + sg * sz) * dz
    side = (cg * sx - sg * lx) * dx + (cg * sy - sg * ly) * dy + (cg * sz - sg * lz) * dz
    return lift, side


_PLANT_ONLY = (
    "the ascent takes plant faults only (engine out, stuck nozzle, thrust, fluctuation, "
    "gimbal dynamics): its sensors are exact"
)


class CoupledAscent:
    """The rotational plant and the translational model stepped together (module docstring).

    Per step: :meth:`params` (the design point's row with the flight condition and the faults
    due), :meth:`command` (the guidance's attitude command), then :meth:`step` with the plant
    command ``u`` (7,). Faults go through :attr:`fault_interface` (what the fault wrappers
    use; :meth:`schedule_faults` for parsed specs), plant faults only. State: ``x`` the
    plant's, ``y`` the translational (r, V, m), ``t`` [s], ``fs`` the flight state,
    ``point`` the design point flown, ``records`` (Mach, time [s], altitude [m], the design
    points' altitude [m]) per integer Mach passed, ``end`` None while flying, else
    ``"mach"``, ``"depleted"`` or ``"lost"``.
    """

    def __init__(
        self,
        earth: Earth | None = None,
        guidance: ProfileGuidance | None = None,
        mach_end: float = 20.0,
    ):
        if not (math.isfinite(mach_end) and 5.0 < mach_end <= 20.0):
            raise ValueError(f"mach_end must be in (5, 20], got {mach_end!r}")
        self.earth = earth or Earth()
        self.guidance = guidance or ProfileGuidance()
        self.mach_end = float(mach_end)
        self.trans = TranslationalModel(earth=self.earth)
        self.engine = nominal_engine()
        self.load, _ = propellant_load()
        self.loss = LossOfControlBounds()
        p5 = design_point_plant(5)
        self.dt = float(p5.control_dt_s)
        lim = float(min(p5.params[engine_slot(e, E_EPS_MAX)] for e in (1, 2, 3)))
        self.fault_interface = FaultInterface(1, lim, self.dt)
        self.fault_interface.clock = lambda index: self.t
        self.reset()

    def reset(self) -> None:
        """Back to the Mach 5 design point, trimmed, without faults."""
        self.fault_interface.clear()
        self.point = 5
        self.plant = design_point_plant(5)
        self.x = np.asarray(self.plant.trim().x, dtype=float).copy()
        self.y = start_state(self.earth)
        self.t = 0.0
        self.fs = self.trans.flight_state(self.y)
        self.mach_rate = start_mach_rate(self.guidance, self.fs)
        self.prev_mach = self.fs.mach
        self.next_mach = math.floor(self.fs.mach) + 1
        self.records: list[tuple[float, float, float, float]] = []
        self.alpha_cmd: float | None = None
        self.theta_ref = np.zeros(3)
        self.omega_dot = np.zeros(3)
        self.aux = np.zeros(N_AUX)
        self.end: str | None = None

    def schedule_faults(self, specs) -> None:
        """Apply parsed faults now if their onset has come, else from the first step at or
        after it (:meth:`FaultInterface.schedule`); a sensor fault is refused at once."""
        bad = [f.type for f in specs if f.type not in PLANT_FAULT_TYPES]
        if bad:
            raise ValueError(f"{_PLANT_ONLY}, got {bad}")
        self.fault_interface.schedule(specs)

    def params(self) -> np.ndarray:
        """This step's plant parameter row (a new array): the design point's, with the flight
        condition, each engine's thrust at the ambient pressure, and the faults whose onset
        has come (the fault interface's state, as the attitude env syncs it)."""
        fs, eng, fi = self.fs, self.engine, self.fault_interface
        fi.apply_due(0)
        if fi.sensor_corrupt:  # a wrapper scheduled one on the interface directly
            raise ValueError(_PLANT_ONLY)
        nominal = self.plant.params.copy()
        nominal[P_MACH] = fs.mach
        nominal[P_QBAR] = fs.qbar_pa
        nominal[P_VEL] = fs.speed_mps
        nominal[P_PA] = fs.pressure_pa
        nominal[_THRUST] = eng.thrust_vac_n - fs.pressure_pa * eng.exit_area_m2
        nominal[_MDOT] = eng.mdot_kgps
        if not fi.active[0]:
            return nominal
        out = nominal[None].copy()
        K.sync_params(
            np.zeros(1, np.int64), out, nominal[None], fi.thrust_scale, np.ones((1, 3)),
            fi.fluct_amplitude, fi.fluct_period_s, fi.fluct_phase_rad, fi.stuck, fi.stuck_rad,
            fi.rate_limit_rps, fi.lag_s,
        )  # fmt: skip
        return out[0]

    def command(self) -> np.ndarray:
        """This step's attitude command (alpha, beta, sigma) [rad] from the guidance."""
        fs = self.fs
        climb = fs.speed_mps * math.sin(fs.gamma_rad)
        self.alpha_cmd = self.guidance.step(
            self.alpha_cmd, self.dt, fs.mach, fs.altitude_m, climb, self.mach_rate
        )
        self.theta_ref = np.array([self.alpha_cmd, 0.0, 0.0])
        return self.theta_ref

    def step(self, u: np.ndarray, params: np.ndarray) -> str | None:
        """One control step with plant command ``u`` (7,) and parameter row ``params``;
        returns :attr:`end`."""
        if self.end is not None:
            raise RuntimeError(f"the ascent has ended ({self.end}); reset() first")
        dt, eng = self.dt, self.engine
        factors = _thrust_factors(params, float(self.x[X_TIME]) + 0.5 * dt)
        x = self.plant.step(self.x, u, params, check=False)
        self.aux = self.plant.last_aux.copy()
        self.x = x
        if self._lost():
            self.end = "lost"
            self.t += dt
            return self.end
        self.omega_dot = self.aux[A_OMEGA_DOT : A_OMEGA_DOT + 3].copy()
        self.trans.set_inputs(
            alpha_rad=float(x[X_ALPHA]),
            sigma_rad=float(x[X_SIGMA]),
            thrust_vac_n=factors * eng.thrust_vac_n,
            exit_area_m2=float(params[_SCALE].sum()) * eng.exit_area_m2,
            mdot_kgps=factors * eng.mdot_kgps,
        )
        y, y_new = self.y, self.trans.step(self.y, dt, check=False)
        d_lift, d_side = velocity_turn(y, y_new, float(x[X_SIGMA]), self.earth.omega_radps, dt)
        x[X_ALPHA] -= d_lift
        x[X_BETA] += d_side
        fs, fs_new = self.fs, self.trans.flight_state(y_new, check=False)
        for m_int, f in mach_crossings(fs.mach, fs_new.mach, self.next_mach, self.mach_end):
            h = fs.altitude_m + f * (fs_new.altitude_m - fs.altitude_m)
            self.records.append(
                (float(m_int), self.t + f * dt, h, self.guidance.reference(m_int)[0])
            )
            self.next_mach = m_int + 1
        self.mach_rate = (fs_new.mach - self.prev_mach) / dt
        self.prev_mach = fs_new.mach
        self.y, self.fs, self.t = y_new, fs_new, self.t + dt
        if fs_new.mach >= self.mach_end:
            self.end = "mach"
        elif self.load.depleted(float(x[X_USED_OX]), float(x[X_USED_FUEL])):
            self.end = "depleted"
        p = nearest_point(fs_new.mach)
        if p != self.point:
            self.point, self.plant = p, design_point_plant(p)
        return self.end

    def _lost(self) -> bool:
        x = self.x
        if self.aux[A_STATUS] != STATUS_OK:
            return True
        ang, rate, ref = self.loss.angle_error_rad, self.loss.rate_radps, self.theta_ref
        for i in range(3):
            # written so that NaN fails both tests
            if not (abs(float(x[X_ALPHA + i]) - float(ref[i])) <= ang):
                return True
            if not (abs(float(x[X_P + i])) <= rate):
                return True
        return False

    @property
    def propellant_used_kg(self) -> float:
        return float(self.x[X_USED_OX] + self.x[X_USED_FUEL])

    @property
    def max_altitude_residual_m(self) -> float:
        return max((abs(r[2] - r[3]) for r in self.records), default=0.0)

    @property
    def success(self) -> bool:
        """:func:`~spaceplane_env.trajectory.ascent.ascent_success` of the flight so far."""
        return ascent_success(
            self.end, self.max_altitude_residual_m, self.propellant_used_kg, self.load.usable_kg
        )


#: Observation entries of TVCAscent-v0 (before the previous action's, one per action entry).
ASCENT_OBSERVATION_NAMES = (
    "alpha", "beta", "sigma",                 # aerodynamic angles [rad]
    "p", "q", "r",                            # body rates [rad/s]
    "omega_dot_x", "omega_dot_y", "omega_dot_z",  # angular acceleration [rad/s^2] (exact)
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
#: Reward: -(tanh(sum((err / ANGLE_SCALE)^2)) + EFFORT_WEIGHT mean(action^2)) per step, and
#: -LOSS_PENALTY on the step that loses control.
ANGLE_SCALE_RAD = math.radians(0.5)
EFFORT_WEIGHT = 0.01
LOSS_PENALTY = 100.0


class TVCAscentEnv(gym.Env):
    """The whole ascent from Mach 5 to 20 as one episode (:class:`CoupledAscent`).

    Action (Box in [-1, 1]): ``action_mode="moment_fractions"`` (3: the moment fractions
    eta, through the ``allocation`` assignment of the design point flown, ``"thesis"`` or
    ``"roll-tvc"``) or ``"gimbal"`` (7: each engine's elevation and azimuth as a fraction of
    its gimbal limit, then the roll thrusters' torque as a fraction of theirs).

    Observation (float32, :data:`ASCENT_OBSERVATION_NAMES` then the previous action): the
    attitude, rates, exact angular acceleration, the guidance's command and the error, Mach,
    dynamic pressure, the altitude against the design points' at this Mach, the flight-path
    angle and the gimbal angles.

    Reward: ``-(tanh(sum((err / 0.5 deg)^2)) + 0.01 mean(action^2))`` per step, -100 on the
    step that loses control. Terminated at Mach 20 (``info["end"] == "mach"``), when a
    propellant runs out (``"depleted"``) or when control is lost (``"lost"``); truncated by
    the registration's ``TimeLimit`` (15,000 steps, 600 s). ``info["success"]`` at the end:
    Mach 20 within 5 km of the design points at every integer Mach, within the usable load.

    Faults: the fault wrappers of :mod:`spaceplane_env.wrappers` act through
    :attr:`fault_interface` (plant faults: engine out, stuck nozzle, thrust scale,
    fluctuation, gimbal dynamics; onsets in seconds after Mach 5). Sensor faults are refused
    (ValueError): the ascent's sensors are exact.
    """

    metadata = {"render_modes": []}

    def __init__(self, action_mode: str = "moment_fractions", allocation: str = "thesis"):
        if action_mode not in ACTION_MODES:
            raise ValueError(f"action_mode must be one of {ACTION_MODES}, got {action_mode!r}")
        if allocation not in ALLOCATIONS:
            names = " or ".join(repr(a) for a in ALLOCATIONS)
            raise ValueError(f"allocation must be {names}, got {allocation!r}")
        self.action_mode = action_mode
        self.allocation = allocation
        self.n_action = 3 if action_mode == "moment_fractions" else 7
        self.coupled = CoupledAscent()
        self.fault_interface = self.coupled.fault_interface
        self.action_space = gym.spaces.Box(-1.0, 1.0, (self.n_action,), np.float32)
        low = np.concatenate([_LOW, -np.ones(self.n_action)]).astype(np.float32)
        high = np.concatenate([_HIGH, np.ones(self.n_action)]).astype(np.float32)
        self.observation_space = gym.spaces.Box(low, high, dtype=np.float32)
        self._prev = np.zeros(self.n_action)
        self._alloc = None
        self._alloc_point = None

    @property
    def time_s(self) -> float:
        """Time since Mach 5 [s]."""
        return self.coupled.t

    def _allocator(self):
        from spaceplane_env.allocation import engine_geometry, make_allocator

        c = self.coupled
        if self._alloc_point != c.point:
            new = make_allocator(self.allocation, engine_geometry(c.plant, c.x))
            if self._alloc is not None:
                new.continue_from(self._alloc)
            self._alloc, self._alloc_point = new, c.point
        return self._alloc

    def _limits(self, params: np.ndarray) -> np.ndarray:
        lim = np.empty(7)
        for e in (1, 2, 3):
            lim[2 * e - 2] = params[engine_slot(e, E_EPS_MAX)]
            lim[2 * e - 1] = params[engine_slot(e, E_PSI_MAX)]
        lim[6] = params[P_RCS_MAX]
        return lim

    def _observation(self) -> np.ndarray:
        c = self.coupled
        x, fs = c.x, c.fs
        h_ref = c.guidance.reference(fs.mach)[0]
        obs = np.concatenate(
            [
                x[X_ALPHA : X_ALPHA + 3],
                x[X_P : X_P + 3],
                c.omega_dot,
                c.theta_ref,
                c.theta_ref - x[X_ALPHA : X_ALPHA + 3],
                [fs.mach, fs.qbar_pa / 1e3, (fs.altitude_m - h_ref) / 1e3, fs.gamma_rad],
                x[X_GIMBAL : X_GIMBAL + 6],
                self._prev,
            ]
        )
        obs = np.where(np.isfinite(obs), obs, 0.0)
        return np.clip(obs, self.observation_space.low, self.observation_space.high).astype(
            np.float32
        )

    def _info(self) -> dict:
        c = self.coupled
        info = {
            "mach": c.fs.mach,
            "altitude_m": c.fs.altitude_m,
            "time_s": c.t,
            "point": c.point,
            "faults": [dict(f) for f in self.fault_interface.active[0]],
        }
        if c.end is not None:
            info.update(
                end=c.end,
                success=c.success,
                max_altitude_residual_m=c.max_altitude_residual_m,
                propellant_used_kg=c.propellant_used_kg,
            )
        return info

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.coupled.reset()
        self._prev = np.zeros(self.n_action)
        self._alloc, self._alloc_point = None, None
        self.coupled.command()
        return self._observation(), self._info()

    def step(self, action):
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        if a.shape != (self.n_action,):
            raise ValueError(f"action must have shape ({self.n_action},), got {np.shape(action)}")
        if not np.all(np.isfinite(a)):
            raise ValueError("action must be finite")
        a = np.clip(a, -1.0, 1.0)
        c = self.coupled
        params = c.params()
        if self.action_mode == "moment_fractions":
            u = self._allocator()(a)
        else:
            u = a * self._limits(params)
        end = c.step(u, params)
        self._prev = a
        err = c.theta_ref - c.x[X_ALPHA : X_ALPHA + 3]
        if end == "lost":
            reward = -LOSS_PENALTY
        else:
            reward = -(
                math.tanh(float(np.sum((err / ANGLE_SCALE_RAD) ** 2)))
                + EFFORT_WEIGHT * float(np.mean(a * a))
            )
        if end is None:
            c.command()
        return self._observation(), float(reward), end is not None, False, self._info()
