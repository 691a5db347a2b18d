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
    X_USED_FUEL,
    X_USED_OX,
    engine_slot,
)
from spaceplane_env.faults import PLANT_FAULT_TYPES, apply_to_row, parse_scenario
from spaceplane_env.metrics import LossOfControlBounds
from spaceplane_env.trajectory import Earth, TranslationalModel, initial_state
from spaceplane_env.trajectory.ascent import SEPARATION_MASS_KG, initial_flight_path_angle
from spaceplane_env.trajectory.guidance import ProfileGuidance

__all__ = ["AscentFlight", "fly_ascent"]

ALLOCATIONS = ("thesis", "roll-tvc")


@dataclass(frozen=True)
class AscentFlight:
    """One coupled ascent. Per step (``times_s``): ``states`` the translational state (r, V,
    m), ``attitude`` (alpha, beta, sigma) [rad], ``alpha_cmd`` [rad], ``gimbal`` (6,) [rad],
    ``mach``, ``altitude_m`` and ``downrange_m`` (along the surface from the start).
    ``records``: (Mach, time [s], altitude [m], the design points' altitude [m]) at each
    integer Mach passed. ``end``: ``"mach"``, ``"depleted"``, ``"lost"`` or ``"time"``."""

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
        Mach and within the tanks' load."""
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


class _Schedule:
    """The design points of integer Mach: plant (its parameter row and aerodynamic table),
    nominal model, controller and allocator, built on first use."""

    def __init__(self, controller: str, allocation: str, config: dict):
        from spaceplane_env.dynamics.plant import Plant

        self._plant_cls = Plant
        self.controller = controller
        self.allocation = allocation
        self.config = config
        self._points: dict[int, tuple] = {}

    def point(self, mach: float) -> tuple:
        m = int(min(max(round(mach), 5), 20))
        p = self._points.get(m)
        if p is None:
            plant = self._plant_cls.from_config(float(m))
            model = NominalModel(plant, allocation=self.allocation)
            ctrl = make_controller(self.controller, model, self.config)
            p = (m, plant, model, ctrl, model.make_allocator())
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
    from spaceplane_env.mass.vehicle import VehicleMassModel
    from spaceplane_env.mission import design_point
    from spaceplane_env.propulsion.engine import Engine
    from spaceplane_env.resources import config_path

    guidance = guidance or ProfileGuidance()
    earth = earth or Earth()
    specs = parse_scenario(faults)
    plant_specs = [f for f in specs if f.type in PLANT_FAULT_TYPES]
    if len(plant_specs) != len(specs):
        raise ValueError(
            "the ascent takes plant faults only (engine out, stuck nozzle, thrust, fluctuation, "
            f"gimbal dynamics); sensor faults need the env, got {[f.type for f in specs]}"
        )
    pending = sorted(plant_specs, key=lambda f: f.onset_s)
    applied: list = []
    sched = _schedule(controller, allocation, controller_config)
    config = sched.config
    engine = Engine.from_yaml(config_path("engine_fssc12.yaml"))
    t_vac, mdot, a_exit = float(engine.vacuum_thrust()), float(engine.mass_flow()), engine.exit_area
    load = float(np.sum(VehicleMassModel.from_yaml(config_path("vehicle_fssc12.yaml")).capacities))
    loss = LossOfControlBounds()
    trans = TranslationalModel(earth=earth)

    m_now, plant, model, _, alloc = sched.point(5.0)
    ctrl = make_controller(controller, model, config)  # the flying instance
    ctrl.reset()
    alloc.reset()
    x = np.asarray(plant.trim().x, dtype=float).copy()
    d5 = design_point(5.0)
    y = initial_state(
        earth, d5.altitude_m, d5.velocity_mps, initial_flight_path_angle(), math.pi / 2,
        mass_kg=SEPARATION_MASS_KG,
    )  # fmt: skip
    dt = float(plant.control_dt_s)
    fs = trans.flight_state(y)
    omega_dot = np.zeros(3)
    # the Mach rate at which the start's climb is the profile's (the guidance's first step)
    prev_mach = fs.mach
    mach_rate = fs.speed_mps * math.sin(fs.gamma_rad) / guidance.reference(fs.mach)[1]
    t = 0.0
    next_mach = math.floor(fs.mach) + 1
    records = []
    log_t, log_y, log_att, log_cmd, log_g, log_m, log_h = [], [], [], [], [], [], []
    end = "time"
    lost = False
    scale = np.ones(3)
    alpha_cmd = 0.0
    while t < max_duration_s - 1e-9:
        # 1. the flight condition into the plant's row (the design point of the nearest Mach)
        m_sched = int(min(max(round(fs.mach), 5), 20))
        if m_sched != m_now:
            m_now, plant, _, point_ctrl, alloc_new = sched.point(fs.mach)
            _adopt(ctrl, point_ctrl)
            alloc = alloc_new
            alloc.reset()  # the schedule's allocators are shared between flights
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
            params[engine_slot(e, E_THRUST)] = t_vac - fs.pressure_pa * a_exit
            params[engine_slot(e, E_MDOT)] = mdot
            scale[e - 1] = params[engine_slot(e, E_SCALE)]
        # 2. guidance
        climb = fs.speed_mps * math.sin(fs.gamma_rad)
        alpha_cmd = guidance.step(
            alpha_cmd if log_cmd else None, dt, fs.mach, fs.altitude_m, climb, mach_rate
        )
        theta_ref = np.array([alpha_cmd, 0.0, 0.0])
        # 3. controller, assignment, plant
        meas = Measurement(x[X_ALPHA : X_ALPHA + 3].copy(), x[X_P : X_P + 3].copy(), omega_dot)
        u = alloc(ctrl.command(meas, theta_ref))
        log_t.append(t)
        log_y.append(y.copy())
        log_att.append(x[X_ALPHA : X_ALPHA + 3].copy())
        log_cmd.append(alpha_cmd)
        log_g.append(x[X_GIMBAL : X_GIMBAL + 6].copy())
        log_m.append(fs.mach)
        log_h.append(fs.altitude_m)
        x = plant.step(x, u, params, check=False)
        aux = plant.last_aux
        omega_dot = aux[A_OMEGA_DOT : A_OMEGA_DOT + 3].copy()
        # 4. the translational step with the plant's attitude and the running engines
        trans.set_inputs(
            alpha_rad=float(x[X_ALPHA]),
            sigma_rad=float(x[X_SIGMA]),
            thrust_vac_n=float(np.sum(scale * t_vac)),
            exit_area_m2=float(np.sum(scale * a_exit)),
            mdot_kgps=float(np.sum(scale * mdot)),
        )
        y_new = trans.step(y, dt)
        # 5. the velocity's rotation over the step, in the inertial frame, into the angles
        # (the air-relative velocity's direction at the end of the step, in the inertial
        # frame that coincides with E at its start: rotated by the Earth's turn in the step)
        c, s = math.cos(earth.omega_radps * dt), math.sin(earth.omega_radps * dt)
        v1 = y_new[3:6]
        v1 = np.array([c * v1[0] - s * v1[1], s * v1[0] + c * v1[1], v1[2]])
        v0 = y[3:6] / np.linalg.norm(y[3:6])
        du = v1 / np.linalg.norm(v1) - v0
        up = y[:3] / np.linalg.norm(y[:3])
        l0 = up - (up @ v0) * v0
        l0 /= np.linalg.norm(l0)
        right = np.cross(v0, l0)
        sg, cg = math.sin(float(x[X_SIGMA])), math.cos(float(x[X_SIGMA]))
        lift = cg * l0 + sg * right
        side = cg * right - sg * l0
        x[X_ALPHA] -= float(du @ lift)
        x[X_BETA] += float(du @ side)
        fs_new = trans.flight_state(y_new)
        while next_mach <= min(fs_new.mach, mach_end) + 1e-12:
            f = (next_mach - fs.mach) / (fs_new.mach - fs.mach)
            h = fs.altitude_m + f * (fs_new.altitude_m - fs.altitude_m)
            records.append((float(next_mach), t + f * dt, h, guidance.reference(next_mach)[0]))
            next_mach += 1
        mach_rate = (fs_new.mach - prev_mach) / dt
        prev_mach = fs_new.mach
        y, fs, t = y_new, fs_new, t + dt
        err = x[X_ALPHA : X_ALPHA + 3] - theta_ref
        if (
            aux[A_STATUS] != STATUS_OK
            or not np.all(np.abs(err) <= loss.angle_error_rad)
            or not np.all(np.abs(x[X_P : X_P + 3]) <= loss.rate_radps)
        ):
            end, lost = "lost", True
            break
        if fs.mach >= mach_end:
            end = "mach"
            break
        if x[X_USED_OX] + x[X_USED_FUEL] >= load:
            end = "depleted"
            break
    log_t.append(t)
    log_y.append(y.copy())
    log_att.append(x[X_ALPHA : X_ALPHA + 3].copy())
    log_cmd.append(log_cmd[-1] if log_cmd else 0.0)
    log_g.append(x[X_GIMBAL : X_GIMBAL + 6].copy())
    log_m.append(fs.mach)
    log_h.append(fs.altitude_m)
    r0, r1 = log_y[0][:3], np.array(log_y)[:, :3]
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
        propellant_load_kg=load,
        lost_control=lost,
        records=tuple(records),
        times_s=np.array(log_t),
        states=np.array(log_y),
        attitude=np.array(log_att),
        alpha_cmd=np.array(log_cmd),
        gimbal=np.array(log_g),
        mach=np.array(log_m),
        altitude_m=np.array(log_h),
        downrange_m=earth.radius_m * np.arccos(cosang),
    )
