"""The batch of vehicles behind both the single env (a batch of one) and the vector env.

:class:`Fleet` owns the flat arrays the compiled plant kernel steps (state, control, parameter
rows, aero and mass tables), the command schedules, the fault state (a
:class:`~spaceplane_env.envs.fault_interface.FaultInterface`), the sensor corruption and the
per-vehicle episode traces. The single env and the vector env differ only in who owns the
random generators and when rows are reset, so a vector env of N equals N single envs.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numba
import numpy as np
import yaml

from spaceplane_env.allocation import ActuatorFaults, make_allocator, plan_shutdowns
from spaceplane_env.dynamics import batch
from spaceplane_env.dynamics import layout as L
from spaceplane_env.dynamics.threads import run_rows
from spaceplane_env.envs import _kernels as K
from spaceplane_env.envs import _sensors as S
from spaceplane_env.envs import layout as EL
from spaceplane_env.envs._vehicle import (
    PATH_PLANT,
    PATH_ROWS,
    PATH_SERIAL,
    STEP_PATHS,
    VehicleRows,
    build_vehicle,
    plant_path_runs,
    step_function,
    step_path,
)
from spaceplane_env.envs.fault_interface import FaultInterface
from spaceplane_env.faults import FaultSpec, check_engine, parse_fault
from spaceplane_env.mission import MACH_MAX, MACH_MIN
from spaceplane_env.resources import config_path
from spaceplane_env.signals import lowpass_coefficients

MACH_RANGE = (MACH_MIN, MACH_MAX)
AXES = ("alpha", "beta", "sigma")
_AXIS_ALIASES = {"alpha": 0, "beta": 1, "sigma": 2, "bank": 2}
ACTION_MODES = ("moment_fractions", "gimbal")
#: TVCAttitude-v1 adds the six gimbal angles, the roll torque and one cutoff channel per engine.
V1_ACTION_MODES = (*ACTION_MODES, "gimbal_cutoff")
N_ACTION = {"moment_fractions": 3, "gimbal": 7, "gimbal_cutoff": 10}
ENV_VERSIONS = (0, 1)
ALLOCATIONS = ("thesis", "roll-tvc")
MAX_SEGMENTS = 64  # command segments precomputed per episode (random task)
HISTORY = 64  # sensor-delay ring buffer length [control steps]


def load_config(config: str | Path | Mapping | None) -> dict:
    """The default env configuration, updated (one level deep) by ``config``."""
    base = yaml.safe_load(config_path("env_default.yaml").read_text())
    if config is None:
        return base
    if isinstance(config, Mapping):
        extra = dict(config)
    elif isinstance(config, (str, Path)):
        path = Path(config)
        if not path.is_file():
            raise ValueError(f"config file {config!r} does not exist")
        try:
            extra = yaml.safe_load(path.read_text()) or {}
        except yaml.YAMLError as exc:
            raise ValueError(f"config file {config!r} is not valid YAML: {exc}") from None
        if not isinstance(extra, Mapping):
            raise ValueError(f"config file {config!r} must hold a mapping at the top level")
    else:
        raise ValueError(f"config must be a mapping, a file path or None, got {config!r}")
    for key, value in extra.items():
        if key not in base:
            raise ValueError(f"unknown config key {key!r}; known: {sorted(base)}")
        if isinstance(base[key], dict) and isinstance(value, Mapping):
            unknown = set(value) - set(base[key])
            if unknown:
                raise ValueError(f"unknown keys {sorted(unknown)} in config[{key!r}]")
            base[key] = {**base[key], **value}
        else:
            base[key] = value
    _check_config(base)
    return base


def _config_number(where: str, value, lo: float, hi: float, lo_open: bool = False) -> float:
    """``value`` as a finite float in [lo, hi] (or (lo, hi]), else ValueError naming ``where``."""
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    v = float(value) if ok else math.nan
    if not (math.isfinite(v) and (v > lo if lo_open else v >= lo) and v <= hi):
        rng = f"({lo:g}, {hi:g}]" if lo_open else f"[{lo:g}, {hi:g}]"
        raise ValueError(f"{where} must be a number in {rng}, got {value!r}")
    return v


def _check_config(cfg: dict) -> None:
    """Types and ranges of the env configuration, each entry named as config[...]."""
    pc = cfg.get("plant_config")
    if pc is not None and not isinstance(pc, (str, Path)):
        raise ValueError(f"config['plant_config'] must be a file path or null, got {pc!r}")
    _config_number("config['mach_grid_step']", cfg["mach_grid_step"], 0.0, 15.0, lo_open=True)
    for key in ("task", "random_task", "reward", "termination", "accommodation"):
        if not isinstance(cfg[key], Mapping):
            raise ValueError(f"config[{key!r}] must be a mapping, got {cfg[key]!r}")
    rt = cfg["random_task"]
    md, hs = rt["max_deg"], rt["hold_s"]
    if not (
        isinstance(md, Sequence) and len(md) == 3 and isinstance(hs, Sequence) and len(hs) == 2
    ):
        raise ValueError("config['random_task']: max_deg needs 3 numbers and hold_s 2 numbers")
    for i, v in enumerate(md):
        _config_number(f"config['random_task']['max_deg'][{i}]", v, 0.0, 30.0)
    h0 = _config_number("config['random_task']['hold_s'][0]", hs[0], 0.0, 600.0, lo_open=True)
    _config_number("config['random_task']['hold_s'][1]", hs[1], h0, 600.0)
    rw = cfg["reward"]
    _config_number("config['reward']['angle_scale_deg']", rw["angle_scale_deg"], 0.0, 90.0, True)
    for k in ("w_track", "w_effort", "termination_penalty"):
        _config_number(f"config['reward'][{k!r}]", rw[k], 0.0, 1e6)
    tm = cfg["termination"]
    _config_number(
        "config['termination']['angle_error_deg']", tm["angle_error_deg"], 0.0, 180.0, True
    )
    _config_number("config['termination']['rate_dps']", tm["rate_dps"], 0.0, 1e4, True)
    acc = cfg["accommodation"]
    _config_number("config['accommodation']['margin']", acc["margin"], 0.0, 0.99)
    _config_number("config['accommodation']['shutdown_delay_s']", acc["shutdown_delay_s"], 0, 60)
    for key in ("sensors", "engine_cutoff"):
        if not isinstance(cfg[key], Mapping):
            raise ValueError(f"config[{key!r}] must be a mapping, got {cfg[key]!r}")
    _config_number(
        "config['sensors']['gyro_filter_hz']", cfg["sensors"]["gyro_filter_hz"], 0.0, 1e4, True
    )
    ec = cfg["engine_cutoff"]
    _config_number("config['engine_cutoff']['tail_off_tau_s']", ec["tail_off_tau_s"], 0, 10, True)
    _config_number("config['engine_cutoff']['off_below']", ec["off_below"], 0.0, 1.0, True)


def _task_number(key: str, value) -> float:
    """A task entry as a float, or ValueError naming ``task[key]``."""
    if isinstance(value, bool):
        raise ValueError(f"task {key} must be a number, got {value!r}")
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ValueError(f"task {key} must be a number, got {value!r}") from None


def _task_list(key: str, spec, defaults) -> list:
    value = spec.get(key, defaults[key])
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence):
        raise ValueError(f"task {key} must be a list of numbers, got {value!r}")
    return list(value)


def parse_mach(mach: Any) -> tuple[float, float]:
    """A design point: a Mach number in [5, 20], or a [low, high] range sampled per episode."""
    lo_ok, hi_ok = MACH_RANGE
    if isinstance(mach, str):
        s = mach.strip().upper().lstrip("M")
        try:
            mach = float(s)
        except ValueError:
            raise ValueError(
                f"unknown design point {mach!r}: give a Mach number in [5, 20] or a [low, high] "
                "range"
            ) from None
    if isinstance(mach, (int, float, np.integer, np.floating)) and not isinstance(mach, bool):
        lo = hi = float(mach)
    elif isinstance(mach, Sequence) and len(mach) == 2:
        lo, hi = (float(m) for m in mach)
    else:
        raise ValueError(f"mach must be a number in [5, 20] or a [low, high] range, got {mach!r}")
    if not (math.isfinite(lo) and math.isfinite(hi) and lo_ok <= lo <= hi <= hi_ok):
        raise ValueError(
            f"unknown design point mach={mach!r}: the FSSC-12 design points span Mach "
            f"{lo_ok:g} to {hi_ok:g} (a range must have low <= high)"
        )
    return lo, hi


@dataclass(frozen=True)
class Task:
    """The commanded manoeuvre (degrees and seconds, as given)."""

    type: str  # "step" or "random"
    axis: int = 0
    magnitude_deg: float = 1.0
    time_s: float = 0.0
    max_deg: tuple[float, float, float] = (4.0, 2.0, 4.0)
    hold_s: tuple[float, float] = (2.0, 5.0)

    @property
    def axis_name(self) -> str:
        return AXES[self.axis]


def parse_task(task: Any, cfg: dict) -> Task:
    """``task``: None (config default), a dict, or a string like ``"alpha=1"`` / ``"random"``."""
    rnd = cfg["random_task"]
    defaults = dict(cfg["task"])
    if task is None:
        spec = defaults
    elif isinstance(task, str):
        if task == "random":
            spec = {"type": "random"}
        elif "=" in task:
            axis, _, mag = task.partition("=")
            try:
                spec = {"type": "step", "axis": axis.strip(), "magnitude_deg": float(mag)}
            except ValueError:
                raise ValueError(
                    f"task {task!r}: the magnitude must be a number of degrees"
                ) from None
        else:
            raise ValueError(f"task must be 'random', 'AXIS=DEG' or a dict, got {task!r}")
    elif isinstance(task, Mapping):
        spec = dict(task)
    else:
        raise ValueError(f"task must be None, a string or a dict, got {task!r}")
    ttype = spec.get("type", "step")
    if ttype == "step":
        allowed = {"type", "axis", "magnitude_deg", "time_s"}
        unknown = set(spec) - allowed
        if unknown:
            raise ValueError(f"unknown task keys {sorted(unknown)}; allowed {sorted(allowed)}")
        axis = spec.get("axis", defaults["axis"])
        if axis not in _AXIS_ALIASES:
            raise ValueError(f"task axis must be one of {sorted(_AXIS_ALIASES)}, got {axis!r}")
        mag = _task_number("magnitude_deg", spec.get("magnitude_deg", defaults["magnitude_deg"]))
        t0 = _task_number("time_s", spec.get("time_s", defaults["time_s"]))
        if not (math.isfinite(mag) and abs(mag) <= 10.0):
            raise ValueError(f"task magnitude_deg must be in [-10, 10], got {mag!r}")
        if not (math.isfinite(t0) and t0 >= 0.0):
            raise ValueError(f"task time_s must be >= 0, got {t0!r}")
        return Task("step", _AXIS_ALIASES[axis], mag, t0)
    if ttype == "random":
        allowed = {"type", "max_deg", "hold_s"}
        unknown = set(spec) - allowed
        if unknown:
            raise ValueError(f"unknown task keys {sorted(unknown)}; allowed {sorted(allowed)}")
        mx = tuple(_task_number("max_deg", v) for v in _task_list("max_deg", spec, rnd))
        hold = tuple(_task_number("hold_s", v) for v in _task_list("hold_s", spec, rnd))
        if len(mx) != 3 or not all(0.0 <= v <= 10.0 for v in mx):
            raise ValueError(f"task max_deg must be 3 values in [0, 10], got {mx!r}")
        if len(hold) != 2 or not (0.04 <= hold[0] <= hold[1]):
            raise ValueError(
                f"task hold_s must be [low, high] with 0.04 <= low <= high, got {hold}"
            )
        return Task("random", max_deg=mx, hold_s=hold)
    raise ValueError(f"task type must be 'step' or 'random', got {ttype!r}")


class Fleet:
    """``n`` vehicles stepped together by one call of the compiled plant kernel.

    Args:
        n: number of vehicles.
        mach: per vehicle, a (low, high) Mach range (equal ends = fixed design point).
        task: the commanded manoeuvre.
        action_mode: "moment_fractions" or "gimbal".
        allocation: "thesis" (compiled, eq. 5.11) or "roll-tvc" (baselines' least squares).
        slosh: slosh states on or off.
        cfg: the resolved configuration dict.
        record_trace: keep an EpisodeTrace per vehicle.
        slosh_lockstep: with slosh on, step the plant of all rows in the plant's lockstep
            groups (``_kernels.step_rows``'s ``lockstep``): faster, equal to the single env
            to round-off instead of bit for bit.
        fault_aware: the allocator is *told* the engines out and stuck as they strike (an
            oracle: the fault-aware assignment of thesis 9.3.2; off by default). With
            ``fault_shutdown`` a stuck engine whose moment the healthy actuators cannot hold
            within ``cfg["accommodation"]["margin"]`` of their ranges is shut down
            ``shutdown_delay_s`` after its onset (:func:`spaceplane_env.allocation.
            plan_shutdowns`); :attr:`shut_down` lists them per vehicle.
        version: 0 (TVCAttitude-v0: exact angular acceleration) or 1 (TVCAttitude-v1: the
            gyro-derived angular acceleration, thrust sensors and cut states of
            :mod:`._sensors`, and the ``gimbal_cutoff`` action mode).
    """

    def __init__(
        self,
        n: int,
        mach: Sequence[tuple[float, float]],
        task: Task,
        action_mode: str,
        allocation: str,
        slosh: bool,
        cfg: dict,
        record_trace: bool = False,
        slosh_lockstep: bool = False,
        fault_aware: bool = False,
        fault_shutdown: bool = True,
        version: int = 0,
    ):
        if version not in ENV_VERSIONS or isinstance(version, bool):
            raise ValueError(f"version must be one of {ENV_VERSIONS}, got {version!r}")
        modes = V1_ACTION_MODES if version == 1 else ACTION_MODES
        if action_mode not in modes:
            raise ValueError(
                f"action_mode must be one of {modes} in TVCAttitude-v{version}, got {action_mode!r}"
            )
        if allocation not in ALLOCATIONS:
            raise ValueError(f"allocation must be one of {ALLOCATIONS}, got {allocation!r}")
        for name, flag in (
            ("slosh", slosh),
            ("record_trace", record_trace),
            ("slosh_lockstep", slosh_lockstep),
            ("fault_aware", fault_aware),
            ("fault_shutdown", fault_shutdown),
        ):
            if not isinstance(flag, (bool, np.bool_)):
                raise ValueError(f"{name} must be True or False, got {flag!r}")
        self.n = int(n)
        self.mach_ranges = [tuple(m) for m in mach]
        self.task = task
        self.action_mode = action_mode
        self.allocation = allocation
        self.slosh = bool(slosh)
        self.cfg = cfg
        self.record_trace = bool(record_trace)
        self.fault_aware = bool(fault_aware)
        self.fault_shutdown = bool(fault_shutdown)
        if self.fault_aware and action_mode != "moment_fractions":
            raise ValueError(
                f"fault_aware tells the env's allocator of the faults; action_mode="
                f"{action_mode!r} bypasses it (use action_mode='moment_fractions')"
            )
        self.version = int(version)
        self.grid_step = float(cfg["mach_grid_step"])
        self._cache: dict[float, VehicleRows] = {}
        first = self.vehicle(self.mach_ranges[0][0])
        self.nx = first.x0.size
        self.dt_s = first.control_dt_s
        self.gimbal_limit_rad = first.gimbal_limit_rad
        self.n_action = N_ACTION[action_mode]
        n, nx = self.n, self.nx
        self.X = np.zeros((n, nx))
        self.XO = np.zeros((n, nx))
        self.U = np.zeros((n, L.N_CONTROL))
        self.AUX = np.zeros((n, L.N_AUX))
        self.P_nom = np.zeros((n, L.N_PARAM))
        self.P = np.zeros((n, L.N_PARAM))
        self.AT = np.zeros((n, *first.aero_table.shape))
        # The mass-model table depends on the propellant state only, not on the design point:
        # all rows share one copy (a per-row copy would take ~2 MB per vehicle).
        # Each distinct table is stored once (rows of MT); MT_index says which one a vehicle uses.
        self.MT = np.ascontiguousarray(first.mass_table)[None].copy()
        self.MT_index = np.zeros(n, dtype=np.int64)
        self._mt_rows: dict[int, int] = {id(first.mass_table): 0}
        self.AC = np.zeros((n, EL.N_AC))
        self.flight = np.zeros((n, 2))
        self.mach = np.zeros(n)
        self._vehicle_set = np.zeros(n, dtype=bool)
        self.alpha_ref = np.zeros(n)
        self.u_trim = np.zeros((n, L.N_CONTROL))
        self.X0 = np.zeros((n, nx))
        self.action = np.zeros((n, self.n_action))
        self.eta = np.zeros((n, 3))  # moment fractions commanded (0 in gimbal mode)
        self.cmd = np.zeros((n, 3))
        self.cmd_times = np.full((n, MAX_SEGMENTS), np.inf)
        self.cmd_vals = np.zeros((n, MAX_SEGMENTS, 3))
        self.steps = np.zeros(n, dtype=np.int64)
        # an upper bound of steps.max() (a step adds at most 1, resets only lower it): the
        # trace buffer's size check reads it instead of reducing steps every step
        self._steps_bound = 0
        self.rates_meas = np.zeros((n, 3))
        self.acc_meas = np.zeros((n, 3))
        n_extra = EL.N_OBS_V1 if self.version == 1 else 0
        self.obs = np.zeros((n, EL.N_OBS_BASE + self.n_action + n_extra), dtype=np.float32)
        self.reward = np.zeros(n)
        self.lost = np.zeros(n, dtype=np.bool_)
        self.obs_low, self.obs_high = K.observation_bounds(
            self.n_action, self.gimbal_limit_rad, n_extra
        )
        rw, tm = cfg["reward"], cfg["termination"]
        self.RC = np.zeros(EL.N_RC)
        self.RC[EL.RC_ANGLE_SCALE] = math.radians(float(rw["angle_scale_deg"]))
        self.RC[EL.RC_W_TRACK] = float(rw["w_track"])
        self.RC[EL.RC_W_EFFORT] = float(rw["w_effort"])
        self.RC[EL.RC_PENALTY] = float(rw["termination_penalty"])
        self.RC[EL.RC_ERR_MAX] = math.radians(float(tm["angle_error_deg"]))
        self.RC[EL.RC_RATE_MAX] = math.radians(float(tm["rate_dps"]))
        # the cutoff channels are commands to cut, not control effort
        self.RC[EL.RC_N_EFFORT] = 7 if action_mode == "gimbal_cutoff" else self.n_action
        if not np.all(np.isfinite(self.RC)) or self.RC[EL.RC_ANGLE_SCALE] <= 0:
            raise ValueError("reward.angle_scale_deg must be > 0 and all reward entries finite")
        self.fi = FaultInterface(n, self.gimbal_limit_rad, self.dt_s)
        self.fi.clock = self.time_s
        self.fi.on_apply = self._on_fault
        # rows whose nominal parameters changed since the last _sync_params
        self._pnom_dirty = np.ones(n, dtype=bool)
        self._pnom_any = True
        self.history = None  # sensor-delay ring buffer, allocated on first use
        self._bundle_cache = None  # the compiled step's bundles (_bundles)
        # Trace rows are written by the compiled step into tbuf; EpisodeTrace objects are built
        # from it only when asked for (self.trace(k)), so recording costs almost nothing.
        self.n_slosh_q = (nx - L.N_RIGID) // 2  # slosh displacement entries per vehicle
        self.tbuf = np.zeros((n, 256 if record_trace else 1, K.N_T + self.n_slosh_q))
        self.events: list[list] = [[] for _ in range(n)]
        self._trace_cache: dict[int, tuple] = {}
        self.episode = np.zeros(n, dtype=np.int64)
        self._all = np.ones(n, dtype=bool)
        # per vehicle: the allocator of the external assignment (roll-tvc, or any fault-aware
        # one), what it was told, the engines shut down
        self._alloc: list = [None] * n
        self._told: list = [None] * n
        self.shut_down: list[list[int]] = [[] for _ in range(n)]
        # the plant's batch driver for this batch size (the env step itself runs K.step_rows)
        self.lockstep = bool(slosh_lockstep) and nx > L.N_RIGID
        # the compiled step's switches, None or True (numba prunes a None branch: K.step_rows)
        self._switches = (True if self.lockstep else None, None if nx == L.N_RIGID else True)
        self.step_fn = step_function(n, nx, self.lockstep)
        # larger batches step on threads (_vehicle.step_path)
        self.use_step_path(step_path(n, nx, self.lockstep))
        self._noise_z = np.zeros((n, 2, 3))
        self._no_history = np.zeros((1, 1, 2, 3))
        # the sensor-fault bundle of a step without sensor faults, built once (the compiled step
        # reads none of it then)
        fi = self.fi
        self._no_sensor_faults = tuple(
            K.SensorFaultRows(
                False, self._no_history, fi.delay_steps, fi.bias, fi.noise_std, self._noise_z, False
            )
        )
        self.mode = (
            K.MODE_GIMBAL
            if action_mode in ("gimbal", "gimbal_cutoff")
            else K.MODE_THESIS
            if allocation == "thesis" and not self.fault_aware
            else K.MODE_EXTERNAL
        )
        self.task_static = task.type == "step" and task.time_s <= 0.0
        # engine cutoff (v1's gimbal_cutoff and its oracle's shutdown; v0 never cuts): the step
        # of each engine's cut (-1: commanded on), this step's thrust factor of its tail-off
        self.cut_step = np.full((n, L.N_ENGINES), -1, dtype=np.int64)
        self.tail = np.ones((n, L.N_ENGINES))
        self._any_cut = False
        self._cut_now = False  # a cut commanded within _sync_params (the oracle's shutdown)
        self.thrust_frac = None  # v1: the thrust sensors (_v1_sensors)
        self._sensors = self._v1_sensors() if self.version == 1 else None
        for k in range(n):
            self.set_vehicle(k, self.mach_ranges[k][0])

    def _v1_sensors(self) -> tuple:
        """TVCAttitude-v1's sensor bundle (:class:`._sensors.SensorRows` as a plain tuple) and the
        engine-cutoff state; the arrays live as long as the fleet."""
        n = self.n
        p0 = self.vehicle(self.mach_ranges[0][0]).params
        h = float(p0[L.P_DT])
        self.n_sub = int(p0[L.P_NSUB])
        if not 1 <= self.n_sub <= L.N_GYRO_SAMPLES:
            raise ValueError(
                f"TVCAttitude-v1's gyro samples every integration substep: the plant config's "
                f"integrator: substeps must be in [1, {L.N_GYRO_SAMPLES}], got {self.n_sub}"
            )
        try:
            coef = lowpass_coefficients(float(self.cfg["sensors"]["gyro_filter_hz"]), h)
        except ValueError as exc:
            raise ValueError(f"config['sensors']['gyro_filter_hz']: {exc}") from None
        ec = self.cfg["engine_cutoff"]
        tau, dt = float(ec["tail_off_tau_s"]), self.dt_s
        # the mean thrust over the first control step after the cut, then its decay per step
        self._tail_first = tau / dt * -math.expm1(-dt / tau)
        self._tail_decay = math.exp(-dt / tau)
        self._tail_off_below = float(ec["off_below"])
        self._gyro_z = np.zeros((n, L.N_GYRO_SAMPLES, 3))
        #: (n, 3) each engine's thrust over nominal as its chamber-pressure sensor reports it
        #: after the last step
        self.thrust_frac = np.ones((n, L.N_ENGINES))
        fi = self.fi
        return tuple(
            S.SensorRows(
                self._gyro_z,
                fi.noise_std,
                fi.bias,
                np.zeros((n, 3, S.N_FILTER)),
                coef,
                self.thrust_frac,
                self.cut_step,
                EL.N_OBS_BASE + self.n_action,
            )
        )

    @property
    def engine_cut(self) -> np.ndarray | None:
        """(n, 3) 1.0 for each engine the vehicle has commanded off (v1; None in v0)."""
        return None if self._sensors is None else (self.cut_step >= 0).astype(np.float64)

    def cut_engines(self, k: int, engines) -> list[int]:
        """Command vehicle ``k``'s ``engines`` (1-3) off from this step on (TVCAttitude-v1): the
        thrust tails off (``config['engine_cutoff']``); a cut engine stays off until reset.
        Returns the engines newly cut."""
        if self._sensors is None:
            raise ValueError("engine cutoff is part of TVCAttitude-v1 (version=1)")
        t = self.time_s(k)
        new = []
        for e in engines:
            i = check_engine(e)  # 0-based
            if self.cut_step[k, i] >= 0:
                continue
            self.cut_step[k, i] = self.steps[k]
            self.events[k].append((t, "engine_cutoff", {"engine": i + 1}))
            self._any_cut = True
            new.append(i + 1)
        return new

    def _update_tail(self) -> None:
        """This step's thrust factor of every cut engine (the mean of the exponential tail-off
        over the step; zero once below ``off_below``), into the rows' parameters."""
        cut = self.cut_step >= 0
        rows = np.flatnonzero((cut & (self.tail > 0.0)).any(axis=1))
        if rows.size == 0:
            return
        j = self.steps[rows, None] - self.cut_step[rows]
        f = self._tail_first * self._tail_decay ** j.astype(np.float64)
        f[f < self._tail_off_below] = 0.0
        self.tail[rows] = np.where(cut[rows], f, 1.0)
        self._pnom_dirty[rows] = True
        self._pnom_any = True

    # ------------------------------------------------------------------ vehicles
    def vehicle(self, mach: float) -> VehicleRows:
        """The (cached) flat rows of the nominal vehicle at ``mach``."""
        key = round(float(mach), 9)
        rows = self._cache.get(key)
        if rows is None:
            rows = build_vehicle(key, slosh=self.slosh, plant_config=self.cfg["plant_config"])
            self._cache[key] = rows
        return rows

    def _fit_tables(self, rows: VehicleRows) -> None:
        na = rows.aero_table.shape[0]
        if na > self.AT.shape[1]:
            grown = np.zeros((self.n, na, self.AT.shape[2]))
            grown[:, : self.AT.shape[1]] = self.AT
            grown[:, self.AT.shape[1] :] = self.AT[:, -1:]
            self.AT = grown
            self._bundle_cache = None

    def _mass_table_row(self, rows: VehicleRows) -> int:
        j = self._mt_rows.get(id(rows.mass_table))
        if j is not None:
            return j
        mt = rows.mass_table
        for j in range(self.MT.shape[0]):
            if mt.size <= self.MT.shape[1] and np.array_equal(mt, self.MT[j, : mt.size]):
                self._mt_rows[id(mt)] = j
                return j
        width = max(self.MT.shape[1], mt.size)
        grown = np.zeros((self.MT.shape[0] + 1, width))
        grown[:-1, : self.MT.shape[1]] = self.MT
        grown[-1, : mt.size] = mt
        self.MT = grown
        self._bundle_cache = None
        j = self.MT.shape[0] - 1
        self._mt_rows[id(mt)] = j
        return j

    def sample_mach(self, k: int, rng: np.random.Generator) -> float:
        lo, hi = self.mach_ranges[k]
        if hi == lo:
            return lo
        m = rng.uniform(lo, hi)
        snapped = lo + round((m - lo) / self.grid_step) * self.grid_step
        return float(min(hi, max(lo, snapped)))

    def set_vehicle(self, k: int, mach: float) -> None:
        if self._vehicle_set[k] and self.mach[k] == mach:
            return  # same design point: its rows are in place (faults live in P, not P_nom)
        rows = self.vehicle(mach)
        if rows.x0.size != self.nx:
            raise ValueError(
                f"the plant at Mach {mach:g} has {rows.x0.size} states, not {self.nx}: with "
                "slosh on, every design point of one env must have the same number of modes"
            )
        self.P_nom[k] = rows.params
        self._fit_tables(rows)
        self.MT_index[k] = self._mass_table_row(rows)
        na = rows.aero_table.shape[0]
        self.AT[k, :na] = rows.aero_table
        # Rows past the table's own knots repeat its last knot (the kernel reads P_N_ALPHA).
        self.AT[k, na:] = rows.aero_table[-1]
        self.AC[k] = rows.alloc_consts
        self.flight[k] = (rows.mach, rows.qbar_pa)
        self.mach[k] = rows.mach
        self.alpha_ref[k] = rows.alpha_ref_rad
        self.u_trim[k] = rows.u_trim
        self.X0[k] = rows.x0
        if self.mode == K.MODE_EXTERNAL:
            self._alloc[k] = make_allocator(self.allocation, rows.geometry)
            self._told[k] = ActuatorFaults()
        self._vehicle_set[k] = True
        self._pnom_dirty[k] = True
        self._pnom_any = True

    # ------------------------------------------------------------------ reset
    def reset_row(self, k: int, rng: np.random.Generator) -> None:
        """Start a new episode for vehicle ``k``, all randomness from ``rng``."""
        self.reset_rows(np.array([k]), [rng])

    def reset_rows(self, rows: np.ndarray, rngs) -> None:
        """Start new episodes for the vehicles ``rows`` (int array), vehicle ``rows[i]``'s
        randomness from ``rngs[i]`` (design point, then command schedule). The per-row Python
        work is only what draws from a generator; the rest is done for all rows at once (a
        vector env resets many rows in one step)."""
        for k, rng in zip(rows.tolist(), rngs, strict=True):
            self.set_vehicle(k, self.sample_mach(k, rng))
            self._schedule(k, rng)
            if self._alloc[k] is not None:
                self._alloc[k].reset()
            self.events[k] = []
            self.shut_down[k] = []
        K.reset_state_rows(
            rows,
            self.X0,
            self.X,
            self.XO,
            self.u_trim,
            self.U,
            self.AUX,
            self.steps,
            self.action,
            self.eta,
            self.episode,
            self.cut_step,
            self.tail,
        )
        self.fi.clear(rows)
        if self.history is not None:
            self.history[rows] = 0.0
        if self._sensors is not None:
            S.reset_rows(rows, self.X, self._sensors)
        self._observe_reset(rows)

    def _schedule(self, k: int, rng: np.random.Generator) -> None:
        ref = np.array([self.alpha_ref[k], 0.0, 0.0])
        t = self.task
        self.cmd_times[k] = np.inf
        self.cmd_times[k, 0] = 0.0
        self.cmd_vals[k] = ref
        if t.type == "step":
            step = ref.copy()
            step[t.axis] += math.radians(t.magnitude_deg)
            if t.time_s <= 0.0:
                self.cmd_vals[k, 0] = step
            else:
                self.cmd_times[k, 1] = t.time_s
                self.cmd_vals[k, 1] = step
        else:
            mx = np.radians(np.asarray(t.max_deg))
            time = 0.0
            for j in range(MAX_SEGMENTS):
                self.cmd_times[k, j] = time
                self.cmd_vals[k, j] = ref + rng.uniform(-mx, mx)
                time += rng.uniform(*t.hold_s)
        self.cmd[k] = self.cmd_vals[k, 0]

    def _observe_reset(self, rows) -> None:
        """Observations of freshly reset vehicles ``rows`` (an int array: exact sensors, zero
        angular acceleration, no reward); the trace's first row when recording."""
        if self._sensors is not None:
            # the v1 columns first: the observation's clipping below covers them
            S.observe_reset_rows(rows, self.obs, self._sensors)
        K.observe_reset_rows(rows, *self._bundles())
        if self.record_trace:
            for k in rows.tolist():
                K.record_row(
                    k,
                    0,
                    self.X,
                    self.cmd,
                    self.acc_meas,
                    self.eta,
                    self.U,
                    self.P_nom,
                    self.reward,
                    self.tbuf,
                )

    # ------------------------------------------------------------------ faults
    def time_s(self, k: int) -> float:
        return float(self.steps[k]) * self.dt_s

    def schedule_faults(self, k: int, specs: Sequence[FaultSpec]) -> None:
        """Apply each fault now if its onset has come, else keep it for its onset."""
        self.fi.schedule(specs, index=k)

    def _on_fault(self, k: int, spec: FaultSpec, t: float) -> None:
        d = spec.to_dict()
        d.pop("type")
        d.pop("onset_s")
        self.events[k].append((t, spec.type, d))

    def apply_due(self, active: np.ndarray | None = None) -> None:
        """Apply the pending faults whose onset has come (vehicles in index order)."""
        due = self.fi.next_onset_s <= self.steps * self.dt_s + 1e-9
        if active is not None:
            due &= active
        for k in np.flatnonzero(due).tolist():
            self.fi.apply_due(k)

    def _sync_params(self) -> None:
        """Plant parameter rows = nominal rows + the fault interface's state, for the rows whose
        nominal row or faults changed."""
        fi = self.fi
        rows = np.flatnonzero(fi.dirty | self._pnom_dirty)
        fi.clear_dirty()
        self._pnom_dirty[:] = False
        self._pnom_any = False
        if rows.size == 0:
            return
        K.sync_params(
            rows,
            self.P,
            self.P_nom,
            fi.thrust_scale,
            self.tail,
            fi.fluct_amplitude,
            fi.fluct_period_s,
            fi.fluct_phase_rad,
            fi.stuck,
            fi.stuck_rad,
            fi.rate_limit_rps,
            fi.lag_s,
        )
        if self.fault_aware:
            for k in rows.tolist():
                self._tell(k)
            if self._cut_now:  # v1: a cut commanded now acts in this step
                self._cut_now = False
                self._update_tail()
            if fi.any_dirty or self._pnom_any:  # a shutdown due at once: before this step
                self._sync_params()

    def _tell(self, k: int) -> None:
        """Tell vehicle ``k``'s fault-aware allocator what its fault interface holds (engines
        out, engines stuck); with ``fault_shutdown`` plan the shutdown of stuck engines the
        others cannot hold and schedule their cut ``shutdown_delay_s`` from now."""
        fi = self.fi
        cut = self.cut_step[k] >= 0
        out = tuple(e + 1 for e in range(L.N_ENGINES) if fi.thrust_scale[k, e] == 0.0 or cut[e])
        stuck = {
            e + 1: (float(fi.stuck_rad[k, e, 0]), float(fi.stuck_rad[k, e, 1]))
            for e in range(L.N_ENGINES)
            if fi.stuck[k, e] and e + 1 not in out
        }
        known = ActuatorFaults(out=out, stuck=stuck)
        if known == self._told[k]:
            return
        rows = self.vehicle(self.mach[k])
        if self.fault_shutdown and stuck:
            acc = self.cfg["accommodation"]
            plan = plan_shutdowns(
                self.allocation, rows.geometry, known, rows.trim_moment_b, margin=acc["margin"]
            )
            self.shut_down[k].extend(plan.shutdown)
            known = plan.faults
            if plan.shutdown and self._sensors is not None:
                # v1: the vehicle's own cutoff, from this step on, with its tail-off
                if self.cut_engines(k, plan.shutdown):
                    self._cut_now = True
            elif plan.shutdown:
                # v0: the cut as one step change shutdown_delay_s from now (latency and
                # tail-off in one)
                at = self.time_s(k) + float(acc["shutdown_delay_s"])
                fi.schedule(
                    [
                        parse_fault({"type": "engine_out", "engine": e, "onset_s": at})
                        for e in plan.shutdown
                    ],
                    index=k,
                )
        self._told[k] = known
        self._alloc[k] = make_allocator(self.allocation, rows.geometry, known)

    # ------------------------------------------------------------------ step
    def check_actions(self, a: np.ndarray, active: np.ndarray | None = None) -> None:
        """ValueError unless every ``active`` row of ``a`` (n, n_action) is finite, naming the
        first bad row of a batch (one compiled pass in the common case)."""
        act = self._all if active is None else active
        if K.actions_finite(a, act):
            return
        if self.n == 1:
            raise _nan_error("action")
        bad = ~np.isfinite(a).all(axis=1) & act
        raise _nan_error(f"actions of row {int(np.flatnonzero(bad)[0])}")

    def step(
        self, actions: np.ndarray, active: np.ndarray | None = None, checked: bool = False
    ) -> None:
        """Advance every vehicle by one control step with ``actions`` (n, n_action).

        ``active`` (n,) bool: rows that are False (just reset by the vector env's autoreset)
        keep their state and observation; their action is ignored and no randomness is drawn
        for them. Actions outside [-1, 1] are clipped; a non-finite action raises ValueError
        (``checked``: the caller ran :meth:`check_actions` on these actions already).

        The single env and the vector env run this same sequence of compiled calls, so a
        vector env of N equals N single envs bit for bit.
        """
        a = actions if actions.ndim == 2 else actions.reshape(self.n, self.n_action)
        if a.shape != (self.n, self.n_action):
            raise ValueError(f"actions must have shape ({self.n}, {self.n_action}), got {a.shape}")
        act = self._all if active is None else active
        # checked first: a rejected step changes nothing
        if not checked:
            self.check_actions(a, act)
        if self.fi.pending_any:
            self.apply_due(active)
        if self.action_mode == "gimbal_cutoff":
            # a cutoff channel > 0 cuts its engine (irreversible; NaN was rejected above)
            cut = (a[:, 7:10] > 0.0) & act[:, None] & (self.cut_step < 0)
            for k in np.flatnonzero(cut.any(axis=1)).tolist():
                self.cut_engines(k, (np.flatnonzero(cut[k]) + 1).tolist())
        if self._any_cut:
            self._update_tail()
        if self._pnom_any or self.fi.any_dirty:
            self._sync_params()
        if self.record_trace and self._steps_bound + 1 >= self.tbuf.shape[1]:
            self._steps_bound = int(self.steps.max())
            if self._steps_bound + 1 >= self.tbuf.shape[1]:
                grown = np.zeros((self.n, 2 * self.tbuf.shape[1], self.tbuf.shape[2]))
                grown[:, : self.tbuf.shape[1]] = self.tbuf
                self.tbuf = grown
        self._steps_bound += 1
        if self.mode == K.MODE_EXTERNAL:
            K.clip_actions(a, act, self.action)
            for k in np.flatnonzero(act):
                self.U[k] = self._alloc[k](self.action[k])
                self.eta[k] = self.action[k]
        self._step_rows(a, act)
        if active is not None:
            idle = ~active
            self.reward[idle] = 0.0
            self.lost[idle] = False

    def use_step_path(self, path: str) -> None:
        """Step the rows by ``path`` from now on: ``"serial"``, ``"rows"`` or ``"plant"``
        (``envs._vehicle.step_path`` chooses one by the batch size; all give the same numbers,
        so benchmarks may compare them at any size)."""
        if path not in STEP_PATHS:
            raise ValueError(f"path must be one of {STEP_PATHS}, got {path!r}")
        if path == PATH_PLANT:
            if not plant_path_runs(self.nx, self.lockstep):
                raise ValueError(
                    "path 'plant' needs the plant's GIL-free workers (Linux x86-64) and rigid "
                    "vehicles or slosh_lockstep"
                )
            # imported only where those workers run
            from spaceplane_env.envs import _threads

            self._threads = _threads
        self.step_path = path
        self.parallel = path != PATH_SERIAL

    def _step_rows(self, a: np.ndarray, act: np.ndarray) -> None:
        # one compiled pass over the rows (K.step_rows), split between threads in large batches
        fi = self.fi
        corrupt = fi.sensor_corrupt
        if corrupt:
            if fi.delay_steps.any() and self.history is None:
                self.history = np.zeros((self.n, HISTORY, 2, 3))
            # this step's noise, drawn from each noisy active row's generator in row order
            # before the compiled pass (the plant step draws nothing)
            noisy = np.flatnonzero(fi.noise_std.reshape(self.n, 6).any(axis=1) & act)
            if self._sensors is None:
                for k in noisy:
                    self._noise_z[k] = self.rngs[k].standard_normal(6).reshape(2, 3)
            else:
                # v1: the gyro's noise on each substep sample (the reported rate is the last
                # sample), then the derived angular acceleration's own noise
                ns = self.n_sub
                for k in noisy:
                    z = self.rngs[k].standard_normal(3 * ns + 3)
                    self._gyro_z[k, :ns] = z[: 3 * ns].reshape(ns, 3)
                    self._noise_z[k, 0] = self._gyro_z[k, ns - 1]
                    self._noise_z[k, 1] = z[3 * ns :]
            history = self.history if self.history is not None else self._no_history
            use_delay = bool(K.any_delay(fi.delay_steps))
            faults = tuple(
                K.SensorFaultRows(
                    True, history, fi.delay_steps, fi.bias, fi.noise_std, self._noise_z, use_delay
                )
            )
        else:
            faults = self._no_sensor_faults
        bundles = self._bundles()
        trace = (self.record_trace, self.tbuf)
        if self.step_path == PATH_PLANT:
            k = min(numba.get_num_threads(), self.n)
            if k >= 2:
                # the plant's GIL-free workers step part of the plant (envs/_threads.py)
                if self._threads.step_on_workers(k, a, act, bundles, trace, faults, self._sensors):
                    # a range raised, and the batch is part stepped: the serial plant step
                    # raises the plant's error with its message; else it was the env's pass
                    batch.step_batch_indexed_serial(*bundles[0])
                    raise RuntimeError(
                        "the env step on the plant's threads failed in the env's own pass; "
                        "the batch is part stepped and must be reset"
                    )
                return
        args = (a, act, *bundles, trace, faults, *self._switches, self._sensors)
        if self.step_path == PATH_ROWS:
            run_rows(K.step_rows, self.n, *args)
        else:
            K.step_rows(*args, 0, self.n)

    def _bundles(self) -> tuple:
        """The compiled step's bundles (:class:`~spaceplane_env.envs._kernels.PlantRows`,
        ``ActionRows``, ``ClockRows``, ``Readings``, ``RewardConfig``) as plain tuples, built
        once and again after an array in them is replaced (the tables grow)."""
        if self._bundle_cache is None:
            self._bundle_cache = (
                tuple(
                    K.PlantRows(
                        self.X, self.U, self.P, self.AT, self.MT, self.MT_index, self.XO, self.AUX
                    )
                ),
                tuple(K.ActionRows(self.mode, self.AC, self.action, self.eta)),
                tuple(
                    K.ClockRows(
                        self.steps,
                        self.task_static,
                        self.cmd_times,
                        self.cmd_vals,
                        self.dt_s,
                        self.cmd,
                    )
                ),
                tuple(
                    K.Readings(
                        self.rates_meas,
                        self.acc_meas,
                        self.flight,
                        self.obs,
                        self.reward,
                        self.lost,
                    )
                ),
                tuple(K.RewardConfig(self.RC, self.obs_low, self.obs_high)),
            )
        return self._bundle_cache

    # ------------------------------------------------------------------ traces
    def trace_columns(self, k: int) -> np.ndarray:
        """Vehicle ``k``'s trace buffer rows of the current episode (view; layout K.T_*)."""
        return self.tbuf[k, : int(self.steps[k]) + 1]

    def episode_metrics(self, k: int) -> dict:
        """Response metrics (:func:`spaceplane_env.metrics.episode_metrics`) of vehicle ``k``'s
        step-command episode so far, from its trace buffer (needs ``record_trace=True``); in v1 a
        fault after the step is judged by the recovery criterion (``metrics.RecoveryCriterion``)."""
        if not self.record_trace:
            raise ValueError("episode_metrics needs record_trace=True")
        from spaceplane_env.metrics import episode_metrics

        b = self.trace_columns(k)
        u = np.concatenate([b[:, K.T_GIMBAL : K.T_GIMBAL + 6], b[:, K.T_RCS : K.T_RCS + 1]], 1)
        ang = b[:, K.T_ANG : K.T_ANG + 3]
        return episode_metrics(
            b[:, K.T_T],
            ang,
            b[:, K.T_CMD : K.T_CMD + 3],
            b[:, K.T_OMEGA : K.T_OMEGA + 3],
            b[:, K.T_ETA : K.T_ETA + 3],
            u,
            axis=self.task.axis,
            theta_0_rad=float(ang[0, self.task.axis]),
            gimbal_limit_rad=self.gimbal_limit_rad,
            t_step_s=self.task.time_s,
            fault_onset_s=self.late_fault_onset(k) if self.version == 1 else None,
        )

    def late_fault_onset(self, k: int) -> float | None:
        """The first onset [s] of vehicle ``k``'s faults that struck after the command step
        (None: none did); TVCAttitude-v1 judges such episodes by the recovery criterion."""
        late = [
            f["applied_at_s"] for f in self.fi.active[k] if f["applied_at_s"] > self.task.time_s
        ]
        return min(late) if late else None

    def trace(self, k: int):
        """The :class:`~spaceplane_env.trace.EpisodeTrace` of vehicle ``k``'s episode so far
        (built from the compiled step's buffer when asked for; cached until the next step)."""
        if not self.record_trace:
            return None
        key = (int(self.episode[k]), int(self.steps[k]), len(self.events[k]))
        hit = self._trace_cache.get(k)
        if hit is not None and hit[0] == key:
            return hit[1]
        from spaceplane_env.trace import EpisodeTrace

        b = self.trace_columns(k)
        n = b.shape[0]
        rows = self.vehicle(self.mach[k])
        nm = rows.slosh_mass_kg.size if 2 * rows.slosh_mass_kg.size <= self.n_slosh_q else 0
        cols = {
            "t_s": b[:, K.T_T],
            "angles_rad": b[:, K.T_ANG : K.T_ANG + 3],
            "angles_cmd_rad": b[:, K.T_CMD : K.T_CMD + 3],
            "omega_b_radps": b[:, K.T_OMEGA : K.T_OMEGA + 3],
            "omega_dot_b_radps2": b[:, K.T_OMEGA_DOT : K.T_OMEGA_DOT + 3],
            "eta": b[:, K.T_ETA : K.T_ETA + 3],
            "gimbal_rad": b[:, K.T_GIMBAL : K.T_GIMBAL + 6].reshape(n, 3, 2),
            "thrust_n": b[:, K.T_THRUST : K.T_THRUST + 3],
            "m_rcs_x_nm": b[:, K.T_RCS],
            "quat_bt_xyzw": np.zeros((n, 4)),
            "reward": b[:, K.T_REWARD],
            "slosh_disp_m": b[:, K.N_T : K.N_T + 2 * nm].reshape(n, nm, 2),
            "quat_given": np.zeros(n, dtype=bool),
        }
        tr = EpisodeTrace.from_dict(
            {
                "dt_s": self.dt_s,
                "mach": float(self.mach[k]),
                "engine_positions_b": rows.engine_positions_b,
                "n_slosh_modes": nm,
                "slosh_rest_b": rows.slosh_pos_b[:nm],
                # The trace holds one pair of axes for all modes: that of the first mode (all
                # modes share the specific-force geometry of one design point).
                "slosh_axes_b": rows.slosh_dirs_b[0] if nm else None,
                "slosh_mass_kg": rows.slosh_mass_kg[:nm],
                "gimbal_limit_rad": self.gimbal_limit_rad,
                "com_b": rows.com_b,
                "metadata": {
                    "task": self.task.type,
                    "axis": self.task.axis_name,
                    "action_mode": self.action_mode,
                    "allocation": self.allocation,
                    "faults": [dict(f) for f in self.fi.active[k]],
                },
                "events": [{"t_s": t, "name": nm, "details": d} for t, nm, d in self.events[k]],
                "columns": cols,
            }
        )
        self._trace_cache[k] = (key, tr)
        return tr

    @property
    def traces(self) -> list:
        return [self.trace(k) for k in range(self.n)]


def _nan_error(what: str) -> ValueError:
    return ValueError(
        f"{what} must be finite (NaN or inf given); actions outside [-1, 1] are clipped, "
        "non-finite ones are rejected"
    )
