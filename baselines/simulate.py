"""A small closed-loop simulation over ``Plant.step`` for the controllers' own tests and campaigns.

One episode: the vehicle starts trimmed at its design point; at t = 0 the reference of one
aerodynamic angle steps by ``command_rad``; every 0.04 s the controller reads the sensors and
commands moment fractions, the allocator turns them into gimbal angles and roll torque, and the
plant (with its own, possibly faulted, parameter row) advances one control step.

Sensors (:class:`SensorModel`): angles and rates exact; the angular acceleration INDI needs is
the plant's ``omega_dot`` at the end of the previous step, exact by default, optionally with
Gaussian white noise (standard deviation per sample), a constant bias and a delay of whole
control steps.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field, replace

import numpy as np

from baselines.controllers import (
    AdaptiveIndiController,
    Controller,
    IndiController,
    LqiController,
    LqrController,
    Measurement,
    MfLqiController,
    MfLqrController,
    NdiController,
    NdiTssController,
)
from baselines.gains import cascade_gains, lqi_gains, lqr_gains, ndi_gains
from baselines.model import NominalModel
from spaceplane_env.allocation import ActuatorFaults
from spaceplane_env.dynamics.layout import (
    A_OMEGA_DOT,
    A_STATUS,
    E_EPS_MAX,
    E_PSI_MAX,
    STATUS_OK,
    X_ALPHA,
    X_P,
    engine_slot,
)
from spaceplane_env.dynamics.params import set_thrust_scale
from spaceplane_env.faults import PLANT_FAULT_TYPES, FaultSpec, apply_to_row, parse_scenario
from spaceplane_env.metrics import SuccessEnvelope, episode_metrics
from spaceplane_env.resources import config_path, resolve

__all__ = [
    "CONTROLLERS",
    "Accommodation",
    "EpisodeResult",
    "SensorModel",
    "accommodate",
    "actuator_faults",
    "load_controller_config",
    "make_controller",
    "plant_faults",
    "run_episode",
]

CONTROLLERS = ("indi", "ndi", "ndi-tss", "lqr", "mf-lqr", "aindi", "lqi", "mf-lqi")
AXES = ("alpha", "beta", "sigma")


def load_controller_config(path=None) -> dict:
    """``configs/controllers.yaml`` (or ``path``) as a dict."""

    import yaml

    p = resolve(path) if path else config_path("controllers.yaml")
    with open(p) as fh:
        return yaml.safe_load(fh)


def make_controller(name: str, model: NominalModel, config: dict | None = None) -> Controller:
    """Controller ``name`` (one of CONTROLLERS) with gains designed for ``model``."""
    cfg = load_controller_config() if config is None else config
    if name not in CONTROLLERS:
        raise ValueError(f"controller must be one of {CONTROLLERS}, got {name!r}")
    c = cfg[{"aindi": "indi", "lqi": "lqr", "mf-lqi": "mf_lqr"}.get(name, name).replace("-", "_")]
    if name == "aindi":
        g = cascade_gains(c["settling_time_s"], c["time_scale_ratio"])
        return AdaptiveIndiController(model, g, cfg.get("aindi"))
    if name == "ndi":
        return NdiController(model, ndi_gains(c["settling_time_s"], c["damping"]))
    if name in ("ndi-tss", "indi"):
        g = cascade_gains(c["settling_time_s"], c["time_scale_ratio"])
        cls = IndiController if name == "indi" else NdiTssController
        return cls(model, g)
    a, b_moment = model.linear_model()
    bry = c["bryson"]
    dx_max = np.deg2rad(np.array([bry["rate_max_degps"]] * 3 + [bry["angle_max_deg"]] * 3))
    if name in ("lqr", "lqi"):
        inertia = model.plant.inertia_b(model.x_nom, model.u_trim)
        b = np.zeros((6, 3))
        b[:3] = np.diag(1.0 / np.diag(inertia))  # App. D.3: diagonal inertia
        g = lqr_gains(a, b, dx_max, model.moment_max_b, c.get("settling_time_s"), decoupled=True)
        if name == "lqi":
            return LqiController(model, _lqi(g, bry, cfg), _lqi_band(cfg))
        return LqrController(model, g)
    b = b_moment * model.moment_max_b[None, :]
    g = lqr_gains(a, b, dx_max, np.ones(3), c.get("settling_time_s"), decoupled=False)
    if name == "mf-lqi":
        return MfLqiController(model, _lqi(g, bry, cfg), _lqi_band(cfg))
    return MfLqrController(model, g)


def _lqi_band(cfg: dict) -> float:
    return float(np.deg2rad((cfg.get("lqi") or {}).get("integrate_within_deg", 0.4)))


def _lqi(g, bryson: dict, cfg: dict):
    """The LQI design on top of LQR gains ``g`` (``configs/controllers.yaml``, ``lqi``)."""
    t_i = float((cfg.get("lqi") or {}).get("integral_time_s", 0.8))
    return lqi_gains(g, float(np.deg2rad(bryson["angle_max_deg"])), t_i)


@dataclass
class SensorModel:
    """Angular-acceleration sensor: noise_std (one value or per axis), bias [rad/s^2], delay in
    control steps."""

    noise_std_radps2: float = 0.0
    bias_radps2: np.ndarray = field(default_factory=lambda: np.zeros(3))
    delay_steps: int = 0
    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(0))

    def __post_init__(self) -> None:
        std = np.asarray(self.noise_std_radps2, dtype=float)
        if std.shape not in ((), (3,)) or not (np.all(np.isfinite(std)) and np.all(std >= 0.0)):
            raise ValueError(f"noise_std_radps2 must be >= 0, got {self.noise_std_radps2}")
        if self.delay_steps < 0:
            raise ValueError(f"delay_steps must be >= 0, got {self.delay_steps}")
        self.bias_radps2 = np.broadcast_to(np.asarray(self.bias_radps2, float), (3,)).copy()
        self._buf: deque = deque()

    def reset(self) -> None:
        self._buf = deque()

    def with_fault(self, spec: FaultSpec, control_dt_s: float) -> SensorModel:
        """This sensor with one more sensor fault of the angular acceleration (noise adds in
        variance, biases add, the longer delay wins, rounded to whole control steps of
        ``control_dt_s``); ValueError for other signals or onsets."""
        if spec.get("signal") != "angular_acceleration":
            raise ValueError(
                f"{spec.type} of {spec.get('signal')!r}: the plant-level runner measures angles "
                "and rates exactly; fly rate-sensor faults through the env (spaceplane evaluate)"
            )
        if spec.onset_s > 0.0:
            raise ValueError(f"{spec.type}: sensor faults act from t = 0 here, got an onset")
        if spec.type == "sensor_noise":
            std = np.sqrt(np.asarray(self.noise_std_radps2) ** 2 + np.radians(spec.get("std")) ** 2)
            return replace(self, noise_std_radps2=std)
        if spec.type == "sensor_bias":
            return replace(self, bias_radps2=self.bias_radps2 + np.radians(spec.get("bias")))
        steps = int(round(spec.get("delay_s") / control_dt_s))
        return replace(self, delay_steps=max(self.delay_steps, steps))

    def measure(self, omega_dot_true: np.ndarray) -> np.ndarray:
        self._buf.append(np.array(omega_dot_true, dtype=float))
        while len(self._buf) > self.delay_steps + 1:
            self._buf.popleft()
        value = self._buf[0] + self.bias_radps2
        if np.any(self.noise_std_radps2 > 0.0):
            value = value + self.rng.normal(0.0, self.noise_std_radps2, 3)
        return value


def plant_faults(plant, faults) -> tuple:
    """``faults`` (any form :func:`~spaceplane_env.faults.parse_scenario` takes) validated for
    ``plant``: stuck angles within its own gimbal limits."""
    limits = [plant.params[engine_slot(e, k)] for e in (1, 2, 3) for k in (E_EPS_MAX, E_PSI_MAX)]
    return parse_scenario(faults, math.degrees(float(min(limits))))


def actuator_faults(faults) -> ActuatorFaults:
    """What a fault-aware allocator is told about ``faults`` (any form
    :func:`~spaceplane_env.faults.parse_scenario` takes): engines out and stuck [rad]."""
    specs = parse_scenario(faults)
    out = tuple(f.get("engine") for f in specs if f.type == "engine_out")
    stuck = {
        f.get("engine"): (math.radians(f.get("eps_deg")), math.radians(f.get("psi_deg")))
        for f in specs
        if f.type == "stuck_nozzle"
    }
    return ActuatorFaults(out=out, stuck=stuck)


@dataclass(frozen=True)
class Accommodation:
    """How the vehicle flies a set of faults: the allocator, and the engines it shuts down.

    allocator: built from the nominal model (told of the faults when fault-aware); shutdown:
    engines (1-3) cut ``shutdown_delay_s`` [s] after the faults' onset (pass both to
    :func:`run_episode`); plan: the :class:`~spaceplane_env.allocation.ShutdownPlan` (None when no
    plan was made).
    """

    allocator: object
    shutdown: tuple[int, ...] = ()
    shutdown_delay_s: float = 0.0
    plan: object = None


def accommodate(
    model: NominalModel,
    faults=(),
    *,
    fault_aware: bool = False,
    shutdown: bool = True,
    config: dict | None = None,
) -> Accommodation:
    """The allocator for ``faults`` and, when fault-aware with ``shutdown``, the stuck engines
    to shut down (:func:`accommodation_config`: margin and delay).

    Not fault-aware: the nominal allocator, nothing shut down (the vehicle does not know).
    Fault-aware: the allocator is told of the engines out and stuck; with ``shutdown`` a stuck
    engine whose moment the healthy actuators cannot hold within the margin is shut down and
    the allocator treats it as out (:meth:`NominalModel.plan_shutdowns`).
    """
    if not fault_aware:
        return Accommodation(model.make_allocator(None))
    known = actuator_faults(faults)
    if not (shutdown and known.stuck):
        return Accommodation(model.make_allocator(known))
    cfg = accommodation_config(config)
    plan = model.plan_shutdowns(known, margin=float(cfg["margin"]))
    return Accommodation(
        model.make_allocator(plan.faults),
        plan.shutdown,
        float(cfg["shutdown_delay_s"]),
        plan,
    )


def accommodation_config(config: dict | None = None) -> dict:
    """Margin and shutdown delay of the fault-aware accommodation: ``config["accommodation"]``
    where given, else the env's (``configs/env_default.yaml``), which the env's own
    ``fault_aware`` assignment uses too."""
    if config is not None and "accommodation" in config:
        return dict(config["accommodation"])
    from spaceplane_env.envs.core import load_config

    return dict(load_config(None)["accommodation"])


@dataclass
class EpisodeResult:
    """Trace (one row per control step, t = 0 the step's onset) and the episode's metrics."""

    t_s: np.ndarray
    theta_rad: np.ndarray
    theta_cmd_rad: np.ndarray
    omega_radps: np.ndarray
    eta: np.ndarray
    u: np.ndarray
    metrics: dict


def run_episode(
    controller: Controller,
    allocator,
    plant,
    *,
    axis: int | str = "alpha",
    command_rad: float = float(np.deg2rad(1.0)),
    duration_s: float = 10.0,
    faults=(),
    sensor: SensorModel | None = None,
    envelope: SuccessEnvelope | None = None,
    shutdown=(),
    shutdown_delay_s: float = 0.0,
) -> EpisodeResult:
    """Fly one step-command episode on ``plant`` (the truth, faults applied to a copy of its
    row) with ``controller`` and ``allocator`` (built from the nominal model).

    faults: any form :func:`~spaceplane_env.faults.parse_scenario` takes (text such as
    ``"stuck:1:4:4@2"``, dicts, FaultSpecs). Plant faults act from the start of the first
    control step at or after their onset; faults of the angular-acceleration sensor join
    ``sensor`` (:meth:`SensorModel.with_fault`) from t = 0. This runner measures the angles and
    rates exactly: rate-sensor faults need the env (``spaceplane evaluate``).

    shutdown: engines (1-3) the fault accommodation shuts down (see
    :func:`spaceplane_env.allocation.plan_shutdowns`); their thrust is cut ``shutdown_delay_s``
    [s, >= 0] after the faults' onset at t = 0 (the command's latency and the thrust tail-off,
    lumped into one step change like the engine-out fault's).
    """
    ax = AXES.index(axis) if isinstance(axis, str) else int(axis)
    if ax not in (0, 1, 2):
        raise ValueError(f"axis must be alpha, beta or sigma, got {axis!r}")
    if not (np.isfinite(command_rad) and 0.0 < abs(command_rad) <= np.deg2rad(30.0)):
        raise ValueError(f"command must be non-zero and within +-30 deg, got {command_rad} rad")
    if not (0.04 <= duration_s <= 600.0):
        raise ValueError(f"duration_s must be in [0.04, 600] s, got {duration_s}")
    shutdown = tuple(int(e) for e in shutdown)
    for e in shutdown:
        if e not in (1, 2, 3):
            raise ValueError(f"shutdown engines must be 1, 2 or 3, got {e}")
    if not (np.isfinite(shutdown_delay_s) and 0.0 <= shutdown_delay_s <= duration_s):
        raise ValueError(f"shutdown_delay_s must be in [0, duration_s], got {shutdown_delay_s}")
    specs = plant_faults(plant, faults)
    sensor = SensorModel() if sensor is None else sensor
    for f in specs:
        if f.type not in PLANT_FAULT_TYPES:
            sensor = sensor.with_fault(f, plant.control_dt_s)
    dt = plant.control_dt_s
    # plant faults: at t = 0, or at the start of the first control step at or after the onset
    # (as the env applies them)
    timed = [(int(np.ceil(f.onset_s / dt - 1e-9)), f) for f in specs if f.type in PLANT_FAULT_TYPES]
    params = plant.params.copy()
    for k_on, f in timed:
        if k_on == 0:
            apply_to_row(params, f)
    later = sorted((kf for kf in timed if kf[0] > 0), key=lambda kf: kf[0])
    # control step at whose start the shut-down engines stop thrusting
    k_shut = int(np.ceil(shutdown_delay_s / dt - 1e-9)) if shutdown else -1
    env = SuccessEnvelope() if envelope is None else envelope
    sensor.reset()
    controller.reset()
    allocator.reset()
    tr = plant.trim()
    x = np.asarray(tr.x, dtype=float).copy()
    u = np.asarray(tr.u, dtype=float).copy()
    theta_ref = x[X_ALPHA : X_ALPHA + 3].copy()
    theta_ref[ax] += command_rad
    n = int(round(duration_s / plant.control_dt_s)) + 1
    t = np.arange(n) * plant.control_dt_s
    th = np.empty((n, 3))
    om = np.empty((n, 3))
    eta_log = np.zeros((n, 3))
    u_log = np.zeros((n, 7))
    omega_dot = plant.derivative(x, u, params)[X_P : X_P + 3]
    alive = n
    for k in range(n):
        th[k] = x[X_ALPHA : X_ALPHA + 3]
        om[k] = x[X_P : X_P + 3]
        meas = Measurement(th[k].copy(), om[k].copy(), sensor.measure(omega_dot))
        eta = controller.command(meas, theta_ref)
        u = allocator(eta)
        eta_log[k], u_log[k] = eta, u
        if k == n - 1:
            break
        while later and later[0][0] == k:
            apply_to_row(params, later.pop(0)[1])
        if k == k_shut:
            for e in shutdown:
                set_thrust_scale(params, e, 0.0)
        x = plant.step(x, u, params, check=False)
        # Inline form of metrics.lost_control (NaN fails both comparisons).
        in_bounds = (
            np.max(np.abs(x[X_ALPHA : X_ALPHA + 3] - theta_ref)) <= env.loss.angle_error_rad
            and np.max(np.abs(x[X_P : X_P + 3])) <= env.loss.rate_radps
        )
        if plant.last_aux[A_STATUS] != STATUS_OK or not in_bounds:
            # Record the first sample beyond the bounds, then stop: the episode is over.
            if k + 1 < n:
                th[k + 1] = x[X_ALPHA : X_ALPHA + 3]
                om[k + 1] = x[X_P : X_P + 3]
                eta_log[k + 1], u_log[k + 1] = eta, u
            alive = k + 2
            break
        omega_dot = plant.last_aux[A_OMEGA_DOT : A_OMEGA_DOT + 3].copy()
    if alive < n:
        # Control was lost (or the state left the valid range): nothing after it is recorded.
        th[alive:] = np.nan
        om[alive:] = np.nan
    tc = np.tile(theta_ref, (n, 1))
    metrics = episode_metrics(
        t,
        th,
        tc,
        om,
        eta_log,
        u_log,
        axis=ax,
        theta_0_rad=float(tr.x[X_ALPHA + ax]),
        envelope=env,
    )
    return EpisodeResult(t, th, tc, om, eta_log, u_log, metrics)
