"""The coupled ascent: a classic controller flies the attitude while the vehicle climbs.

:func:`fly_ascent` couples the rotational plant (:mod:`spaceplane_env.dynamics`, the thesis's
attitude model with draining tanks, TVC and faults) to the translational equations of
:mod:`spaceplane_env.trajectory` at the 0.04 s control step, by operator splitting:

1. the flight condition of the translational state (Mach, dynamic pressure, speed, ambient
   pressure) goes into the plant's parameter row, with each running engine's thrust at that
   ambient pressure; the plant's aerodynamic table and the controller's design point are the
   nearest integer-Mach design point's (gain scheduling on the measured Mach: the controller's
   model, gains and authority switch there, its memory carries over);
2. the guidance (:class:`~spaceplane_env.trajectory.guidance.ProfileGuidance`) commands the
   angle of attack, zero sideslip and bank;
3. the controller and the actuator assignment command the gimbals, the plant steps the
   attitude and the propellant it burns (its mass tables move the COM and inertia);
4. the translational model steps with the plant's alpha and bank, the running engines'
   thrust and mass flow;
5. the rotation of the velocity vector over the step changes the aerodynamic angles by as
   much (the frozen plant treats the velocity's direction as fixed): alpha falls by the
   rotation towards the lift, beta rises by the rotation towards the right wing.

Faults (one grammar, :mod:`spaceplane_env.faults`; ``out:2@95`` for engine 2 out at 95 s)
act on the plant's row from their onset; an engine out or scaled thrusts less and burns less
in the translational model too. Control is lost when the attitude leaves the loss bounds of
:class:`~spaceplane_env.metrics.SuccessEnvelope` (10 deg from the command, 20 deg/s) or the
plant's state becomes invalid. docs/ascent.md describes the model and its results.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from baselines.controllers import Measurement
from baselines.model import NominalModel
from baselines.simulate import CONTROLLERS, load_controller_config, make_controller
from spaceplane_env.dynamics.layout import (
    A_OMEGA_DOT,
    A_STATUS,
    E_FLUCT_AMP,
    E_FLUCT_OMEGA,
    E_FLUCT_PHASE,
    E_MDOT,
    E_SCALE,
    E_THRUST,
    P_MACH,
    P_PA,
    P_QBAR,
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
from spaceplane_env.envs.core import ALLOCATIONS
from spaceplane_env.faults import PLANT_FAULT_TYPES, apply_to_row, parse_scenario
from spaceplane_env.metrics import LossOfControlBounds
from spaceplane_env.trajectory import Earth, TranslationalModel
from spaceplane_env.trajectory.ascent import (
    mach_crossings,
    nominal_engine,
    propellant_load,
    start_mach_rate,
    start_state,
)
from spaceplane_env.trajectory.guidance import ProfileGuidance

__all__ = ["AscentFlight", "fly_ascent"]


@dataclass(frozen=True)
class AscentFlight:
    """One coupled ascent. Per step (``times_s``): ``states`` the translational state (r, V,
    m), ``attitude`` (alpha, beta, sigma) [rad], ``alpha_cmd`` [rad], ``gimbal`` (6,) [rad],
    ``mach``, ``altitude_m`` and ``downrange_m`` (along the surface from the start).
    ``records``: (Mach, time [s], altitude [m], the design points' altitude [m]) at each
    integer Mach passed. ``end``: ``"mach"``, ``"depleted"``, ``"lost"`` or ``"time"``;
    ``propellant_load_kg`` the usable load."""

    controller: str
    allocation: str
    faults: tuple
    end: str
    final_mach: float
    final_altitude_m: float
    duration_s: float
    propellant_used_kg: float
    propellant_load_kg: float
    lost_control: bool
    records: tuple
    times_s: np.ndarray = field(repr=False)
    states: np.ndarray = field(repr=False)
    attitude: np.ndarray = field(repr=False)
    alpha_cmd: np.ndarray = field(repr=False)
    gimbal: np.ndarray = field(repr=False)
    mach: np.ndarray = field(repr=False)
    altitude_m: np.ndarray = field(repr=False)
    downrange_m: np.ndarray = field(repr=False)

    @property
    def max_altitude_residual_m(self) -> float:
        return max((abs(r[2] - r[3]) for r in self.records), default=0.0)

    @property
    def max_alpha_error_rad(self) -> float:
        return float(np.max(np.abs(self.attitude[:, 0] - self.alpha_cmd), initial=0.0))

    @property
    def success(self) -> bool:
        """Mach 20 reached, control kept, within 5 km of the design points at every integer
        Mach and within the tanks' usable load
        (:class:`~spaceplane_env.trajectory.ascent.PropellantLoad`)."""
        return (
            self.end == "mach"
            and not self.lost_control
            and self.max_altitude_residual_m <= 5000.0
            and self.propellant_used_kg <= self.propellant_load_kg
        )

    def summary(self) -> dict:
        """The ``spaceplane ascent --json`` fields."""
        return {
            "controller": self.controller,
            "allocation": self.allocation,
            "faults": list(self.faults),
            "end": self.end,
            "final_mach": self.final_mach,
            "final_altitude_m": self.final_altitude_m,
            "max_altitude_residual_m": self.max_altitude_residual_m,
            "max_alpha_error_deg": math.degrees(self.max_alpha_error_rad),
            "propellant_used_kg": self.propellant_used_kg,
            "propellant_load_kg": self.propellant_load_kg,
            "duration_s": self.duration_s,
            "lost_control": self.lost_control,
            "success": self.success,
        }


def _nearest_point(mach: float) -> int:
    """The integer-Mach design point the schedule flies at ``mach`` (5-20)."""
    return int(min(max(round(mach), 5), 20))


class _Schedule:
    """The design points of integer Mach: plant (its parameter row and aerodynamic table),
    nominal model and controller (the flight builds its own allocators), built on first
    use."""

    def __init__(self, controller: str, allocation: str, config: dict):
        from spaceplane_env.dynamics.plant import Plant

        self._plant_cls = Plant
        self.controller = controller
        self.allocation = allocation
        self.config = config
        self._points: dict[int, tuple] = {}

    def point(self, mach: float) -> tuple:
        m = _nearest_point(mach)
        p = self._points.get(m)
        if p is None:
            plant = self._plant_cls.from_config(float(m))
            model = NominalModel(plant, allocation=self.allocation)
            ctrl = make_controller(self.controller, model, self.config)
            p = (m, plant, model, ctrl, None)
            self._points[m] = p
        return p


#: Schedules of the default controller configuration, by (controller, allocation): their
#: plants, models and gains depend on nothing else, and building the 16 design points costs
#: seconds.
_SCHEDULES: dict[tuple[str, str], _Schedule] = {}


def _schedule(controller: str, allocation: str, config: dict | None) -> _Schedule:
    if config is not None:
        return _Schedule(controller, allocation, config)
    key = (controller, allocation)
    if key not in _SCHEDULES:
        _SCHEDULES[key] = _Schedule(controller, allocation, load_controller_config())
    return _SCHEDULES[key]


def _adopt(ctrl, other) -> None:
    """Switch ``ctrl`` to ``other``'s design point (model, gains, authority) keeping its own
    memory (INDI's last moment, an integrator): the schedule's bumpless transfer."""
    ctrl.model = other.model
    ctrl.gains = other.gains
    ctrl.moment_max_b = other.moment_max_b


def _thrust_factors(params: np.ndarray, t_s: float) -> np.ndarray:
    """Each engine's thrust and mass-flow factor at time ``t_s`` [s] as the plant applies it:
    the fault's scale times the sine fluctuation."""
    f = np.empty(3)
    for e in (1, 2, 3):
        amp = params[engine_slot(e, E_FLUCT_AMP)]
        om = params[engine_slot(e, E_FLUCT_OMEGA)]
        ph = params[engine_slot(e, E_FLUCT_PHASE)]
        f[e - 1] = params[engine_slot(e, E_SCALE)] * (1.0 + amp * math.sin(om * t_s + ph))
    return f


def _lost(aux: np.ndarray, x: np.ndarray, theta_ref: np.ndarray, loss) -> bool:
    """Control lost: the plant's state invalid, or the attitude beyond the loss bounds."""
    if aux[A_STATUS] != STATUS_OK or not np.all(np.isfinite(x)):
        return True
    err = x[X_ALPHA : X_ALPHA + 3] - theta_ref
    return bool(
        np.any(np.abs(err) > loss.angle_error_rad)
        or np.any(np.abs(x[X_P : X_P + 3]) > loss.rate_radps)
    )


def _velocity_turn(y0: np.ndarray, y1: np.ndarray, sigma: float, omega: float, dt: float):
    """How far the air-relative velocity turned over a step (states ``y0`` -> ``y1``) in the
    inertial frame, towards the lift and towards the right wing [rad]: the first lowers alpha,
    the second raises beta (the frozen plant holds the velocity's direction fixed)."""
    c, s = math.cos(omega * dt), math.sin(omega * dt)
    v1 = y1[3:6]
    v1 = np.array([c * v1[0] - s * v1[1], s * v1[0] + c * v1[1], v1[2]])
    v0 = y0[3:6] / np.linalg.norm(y0[3:6])
    du = v1 / np.linalg.norm(v1) - v0
    up = y0[:3] / np.linalg.norm(y0[:3])
    l0 = up - (up @ v0) * v0
    l0 /= np.linalg.norm(l0)
    right = np.cross(v0, l0)
    sg, cg = math.sin(sigma), math.cos(sigma)
    return float(du @ (cg * l0 + sg * right)), float(du @ (cg * right - sg * l0))


def fly_ascent(
    controller: str = "indi",
    allocation: str = "thesis",
    faults=(),
    guidance: ProfileGuidance | None = None,
    earth: Earth | None = None,
    mach_end: float = 20.0,
    max_duration_s: float = 600.0,
    controller_config: dict | None = None,
) -> AscentFlight:
    """Fly the coupled ascent from the Mach 5 design point (see the module docstring)."""
    if controller not in CONTROLLERS:
        raise ValueError(f"controller must be one of {CONTROLLERS}, got {controller!r}")
    if allocation not in ALLOCATIONS:
        raise ValueError(f"allocation must be one of {ALLOCATIONS}, got {allocation!r}")
    if not (math.isfinite(mach_end) and 5.0 < mach_end <= 20.0):
        raise ValueError(f"mach_end must be in (5, 20], got {mach_end!r}")
    if not (math.isfinite(max_duration_s) and 0.0 < max_duration_s <= 1200.0):
        raise ValueError(f"max_duration_s must be in (0, 1200] s, got {max_duration_s!r}")
    guidance = guidance or ProfileGuidance()
    earth = earth or Earth()
    specs = parse_scenario(faults)
    if any(f.type not in PLANT_FAULT_TYPES for f in specs):
        raise ValueError(
            "the ascent takes plant faults only (engine out, stuck nozzle, thrust, fluctuation, "
            f"gimbal dynamics); sensor faults need the env, got {[f.type for f in specs]}"
        )
    pending = sorted(specs, key=lambda f: f.onset_s)
    applied: list = []
    sched = _schedule(controller, allocation, controller_config)
    eng = nominal_engine()
    load, _ = propellant_load()
    loss = LossOfControlBounds()
    trans = TranslationalModel(earth=earth)

    m_now, plant, model, _, _ = sched.point(5.0)
    ctrl = make_controller(controller, model, sched.config)  # the flying instance
    alloc = model.make_allocator()  # the flight's own (its warm start is the flight's)
    x = np.asarray(plant.trim().x, dtype=float).copy()
    y = start_state(earth)
    dt = float(plant.control_dt_s)
    fs = trans.flight_state(y)
    omega_dot = np.zeros(3)
    prev_mach = fs.mach
    mach_rate = start_mach_rate(guidance, fs)
    t = 0.0
    next_mach = math.floor(fs.mach) + 1
    records = []
    log: dict[str, list] = {k: [] for k in ("t", "y", "att", "cmd", "g", "mach", "h")}
    end = "time"
    alpha_cmd = None

    def record(alpha_cmd: float) -> None:
        log["t"].append(t)
        log["y"].append(y.copy())
        log["att"].append(x[X_ALPHA : X_ALPHA + 3].copy())
        log["cmd"].append(alpha_cmd)
        log["g"].append(x[X_GIMBAL : X_GIMBAL + 6].copy())
        log["mach"].append(fs.mach)
        log["h"].append(fs.altitude_m)

    while t < max_duration_s - 1e-9:
        # 1. the flight condition into the plant's row (the design point of the nearest Mach)
        if _nearest_point(fs.mach) != m_now:
            m_now, plant, model, point_ctrl, _ = sched.point(fs.mach)
            _adopt(ctrl, point_ctrl)
            new_alloc = model.make_allocator()
            new_alloc.continue_from(alloc)
            alloc = new_alloc
        params = plant.params.copy()
        while pending and pending[0].onset_s <= t + 1e-9:
            applied.append(pending.pop(0))
        for f in applied:
            apply_to_row(params, f)
        params[P_MACH] = fs.mach
        params[P_QBAR] = fs.qbar_pa
        params[P_VEL] = fs.speed_mps
        params[P_PA] = fs.pressure_pa
        for e in (1, 2, 3):
            params[engine_slot(e, E_THRUST)] = eng.thrust_vac_n - fs.pressure_pa * eng.exit_area_m2
            params[engine_slot(e, E_MDOT)] = eng.mdot_kgps
        # 2. guidance
        climb = fs.speed_mps * math.sin(fs.gamma_rad)
        alpha_cmd = guidance.step(alpha_cmd, dt, fs.mach, fs.altitude_m, climb, mach_rate)
        theta_ref = np.array([alpha_cmd, 0.0, 0.0])
        record(alpha_cmd)
        # 3. controller, assignment, plant
        meas = Measurement(x[X_ALPHA : X_ALPHA + 3].copy(), x[X_P : X_P + 3].copy(), omega_dot)
        u = alloc(ctrl.command(meas, theta_ref))
        factors = _thrust_factors(params, float(x[X_TIME]) + 0.5 * dt)
        x = plant.step(x, u, params, check=False)
        aux = plant.last_aux
        if _lost(aux, x, theta_ref, loss):
            end = "lost"
            t += dt
            break
        omega_dot = aux[A_OMEGA_DOT : A_OMEGA_DOT + 3].copy()
        # 4. the translational step with the plant's attitude and the running engines
        trans.set_inputs(
            alpha_rad=float(x[X_ALPHA]),
            sigma_rad=float(x[X_SIGMA]),
            thrust_vac_n=float(np.sum(factors)) * eng.thrust_vac_n,
            exit_area_m2=float(np.sum(params[[engine_slot(e, E_SCALE) for e in (1, 2, 3)]]))
            * eng.exit_area_m2,
            mdot_kgps=float(np.sum(factors)) * eng.mdot_kgps,
        )
        y_new = trans.step(y, dt)
        # 5. the velocity's turn over the step into the aerodynamic angles
        d_lift, d_side = _velocity_turn(y, y_new, float(x[X_SIGMA]), earth.omega_radps, dt)
        x[X_ALPHA] -= d_lift
        x[X_BETA] += d_side
        fs_new = trans.flight_state(y_new)
        for m_int, f in mach_crossings(fs.mach, fs_new.mach, next_mach, mach_end):
            h = fs.altitude_m + f * (fs_new.altitude_m - fs.altitude_m)
            records.append((float(m_int), t + f * dt, h, guidance.reference(m_int)[0]))
            next_mach = m_int + 1
        mach_rate = (fs_new.mach - prev_mach) / dt
        prev_mach = fs_new.mach
        y, fs, t = y_new, fs_new, t + dt
        if fs.mach >= mach_end:
            end = "mach"
            break
        if load.depleted(float(x[X_USED_OX]), float(x[X_USED_FUEL])):
            end = "depleted"
            break
    record(alpha_cmd if alpha_cmd is not None else 0.0)
    states = np.array(log["y"])
    r0, r1 = states[0, :3], states[:, :3]
    cosang = np.clip(r1 @ r0 / (np.linalg.norm(r1, axis=1) * np.linalg.norm(r0)), -1.0, 1.0)
    return AscentFlight(
        controller=controller,
        allocation=allocation,
        faults=tuple(f.to_dict() for f in specs),
        end=end,
        final_mach=fs.mach,
        final_altitude_m=fs.altitude_m,
        duration_s=t,
        propellant_used_kg=float(x[X_USED_OX] + x[X_USED_FUEL]),
        propellant_load_kg=load.usable_kg,
        lost_control=end == "lost",
        records=tuple(records),
        times_s=np.array(log["t"]),
        states=states,
        attitude=np.array(log["att"]),
        alpha_cmd=np.array(log["cmd"]),
        gimbal=np.array(log["g"]),
        mach=np.array(log["mach"]),
        altitude_m=np.array(log["h"]),
        downrange_m=earth.radius_m * np.arccos(cosang),
    )
