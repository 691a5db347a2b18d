"""``spaceplane_env/TVCAttitude-v0``: thrust-vector attitude control of the FSSC-12 upper stage."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from spaceplane_env.dynamics import layout as L
from spaceplane_env.envs.core import Fleet, load_config, parse_mach, parse_task

OBSERVATION_NAMES = (
    "alpha",
    "beta",
    "sigma",
    "p",
    "q",
    "r",
    "p_dot",
    "q_dot",
    "r_dot",
    "alpha_cmd",
    "beta_cmd",
    "sigma_cmd",
    "alpha_err",
    "beta_err",
    "sigma_err",
    "mach",
    "qbar",
    "eps_1",
    "psi_1",
    "eps_2",
    "psi_2",
    "eps_3",
    "psi_3",
    "m_rcs_frac",
)  # followed by the previous action (3, 7 or 10 entries); in v1 then V1_OBSERVATION_NAMES

#: TVCAttitude-v1's columns after the previous action (layout ``N_OBS_V1``).
V1_OBSERVATION_NAMES = tuple(f"thrust_frac_{e}" for e in (1, 2, 3)) + tuple(
    f"engine_cut_{e}" for e in (1, 2, 3)
)


def observation_names(n_action: int, version: int = 0) -> tuple[str, ...]:
    """The observation's column names for ``n_action`` actions in TVCAttitude-v``version``."""
    names = OBSERVATION_NAMES + tuple(f"prev_action_{i}" for i in range(n_action))
    return names + V1_OBSERVATION_NAMES if version == 1 else names


class TVCAttitudeEnv(gym.Env):
    """Attitude control of the FSSC-12 winged upper stage by thrust vectoring, Mach 5-20.

    ## Description
    The vehicle flies one point of its hypersonic ascent (thesis Table 2.3): translational
    motion frozen, rotational motion about the centre of mass simulated by the shared compiled
    plant (full inertia tensor, aerodynamic and thrust moments with exact trigonometry, three
    gimballed main engines, roll thrusters, DOPRI5 at 0.01 s, commands held over the 0.04 s
    control step). The task is to follow commanded aerodynamic angles (alpha, beta, bank
    sigma): a step on one axis (the thesis's test, ch. 9.2) or a random piecewise-constant
    schedule. Faults (engine out, stuck nozzle, thrust deviation and fluctuation, gimbal rate
    limit and lag, sensor noise, bias and delay) are wrappers in :mod:`spaceplane_env.wrappers`
    acting through :attr:`fault_interface`.

    ## Action Space
    ``action_mode="moment_fractions"`` (default): ``Box(-1, 1, (3,), float32)``

    | index | action | unit | meaning |
    |---|---|---|---|
    | 0 | eta_x | - | roll moment fraction: M_x = eta_x * M_x,max (eq. 6.13) |
    | 1 | eta_y | - | pitch moment fraction |
    | 2 | eta_z | - | yaw moment fraction |

    allocated to the actuators by the thesis's assignment (eq. 5.11: pitch and yaw by equal
    deflection of all engines, clipped at +-4 deg; roll by the roll thrusters), or by the
    roll-capable least-squares assignment with ``allocation="roll-tvc"``. The allocator is that
    of the nominal vehicle: it is not told about faults.

    ``action_mode="gimbal"``: ``Box(-1, 1, (7,), float32)``: gimbal elevation and azimuth of
    engines 1 (upper), 2, 3 (lower) as fractions of the gimbal limit (4 deg), then the
    roll-thruster torque as a fraction of its limit: ``u = action * limits``.

    Actions outside [-1, 1] are clipped (documented; no error); a NaN or infinite action raises
    ``ValueError``.

    ## Observation Space
    ``Box(low, high, (24 + n_action,), float32)``; every entry is clipped to its bounds.

    | index | observation | unit | bounds |
    |---|---|---|---|
    | 0-2 | alpha, beta, sigma (bank, wrapped) | rad | +-pi, +-pi/2, +-pi |
    | 3-5 | p, q, r as the rate sensor reports | rad/s | +-2 |
    | 6-8 | angular acceleration as the INDI sensor reports | rad/s^2 | +-50 |
    | 9-11 | commanded alpha, beta, sigma | rad | +-pi, +-pi/2, +-pi |
    | 12-14 | command - angle (bank error wrapped) | rad | +-2 pi |
    | 15 | design Mach number | - | 5-20 |
    | 16 | dynamic pressure | Pa | 0-5000 |
    | 17-22 | actual gimbal angles eps_1, psi_1, eps_2, psi_2, eps_3, psi_3 | rad | +-limit |
    | 23 | roll-thruster torque command / limit | - | +-1 |
    | 24- | previous (clipped) action | - | +-1 |

    Sensors are exact unless a sensor wrapper corrupts them; the angular acceleration is the
    plant's omega_dot at the end of the step (the thesis's perfect INDI sensor, 6.3).

    ## Rewards
    Per step ``r = -(w_track tanh(sum_k (e_k / s)^2) + w_effort mean(action^2))`` with ``e``
    the angle errors, ``s = 2 deg``, ``w_track = 0.9``, ``w_effort = 0.1`` (so r in [-1, 0]);
    the step that loses control adds ``-250`` (the episode length), so ending early never pays.
    All four numbers are in ``configs/env_default.yaml`` (``reward``).

    ## Starting State
    Trim at the design point: alpha = alpha_ref of Table 2.3, beta = sigma = 0, zero rates,
    gimbals at the trim deflection, propellant state of the design point. A Mach range is
    sampled per episode from ``np_random`` (snapped to a 0.25 grid); the random task's schedule
    is drawn from ``np_random`` too.

    ## Episode End
    ``terminated`` on loss of control: any |angle - command| > 10 deg, any |p|, |q|, |r| >
    20 deg/s (the bounds of :class:`spaceplane_env.metrics.LossOfControlBounds`), a non-finite
    state or |beta| at the kinematic singularity. ``truncated`` only by ``TimeLimit``
    (``max_episode_steps=250``, 10 s).

    ## Info
    ``t_s``, ``mach``, ``state`` (true plant state, names in :attr:`state_names`),
    ``command_rad``, ``faults`` (list of the active faults with their onset), ``lost_control``;
    on the last step of an episode of a step task (the step that terminates, or step
    ``horizon_steps``, by default the registered TimeLimit of 250 steps), ``metrics``: the
    response metrics of :func:`spaceplane_env.metrics.episode_metrics` (also available any
    time from :meth:`episode_metrics`).

    ## Arguments
    ``gymnasium.make("spaceplane_env/TVCAttitude-v0", mach=15.0, task=None,
    action_mode="moment_fractions", allocation="thesis", slosh=False, config=None,
    render_mode=None, record_trace=True, horizon_steps=250, fault_aware=False,
    fault_shutdown=True)``

    - ``mach``: design point, a Mach number in [5, 20] (or "M15"), or ``[low, high]``.
    - ``task``: ``None`` (config default: 1 deg alpha step at t = 0), ``"alpha=1"``,
      ``"beta=-2"``, ``"sigma=5"``, ``"random"``, or a dict ``{"type": "step", "axis":
      "alpha", "magnitude_deg": 1.0, "time_s": 0.0}`` / ``{"type": "random", "max_deg":
      [4, 2, 4], "hold_s": [2, 5]}``.
    - ``action_mode``: "moment_fractions" or "gimbal"; ``allocation``: "thesis" or "roll-tvc".
    - ``slosh``: propellant slosh states on or off.
    - ``config``: a YAML path or dict overriding ``configs/env_default.yaml``.
    - ``render_mode``: None or "rgb_array" (a matplotlib plot of the episode so far).
    - ``record_trace``: keep the :class:`~spaceplane_env.trace.EpisodeTrace` (``env.unwrapped
      .trace``), needed for ``info["metrics"]`` and rendering.
    - ``horizon_steps``: the step whose ``info`` carries the metrics; the env cannot see the
      ``TimeLimit`` around it, so pass the same number when you change ``max_episode_steps``.
    - ``fault_aware``: the allocator is told the engines out and stuck as they strike (an
      oracle: the fault-aware assignment of thesis 9.3.2, with ``action_mode=
      "moment_fractions"``); ``fault_shutdown``: it also shuts down a stuck engine the others
      cannot hold (``config["accommodation"]``), listed in ``info["shutdown"]``.

    ## Version History
    - v0: initial version.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 25}
    #: the env version (the Fleet's sensors, action modes and observation columns follow it)
    version = 0

    def __init__(
        self,
        mach: Any = 15.0,
        task: Any = None,
        action_mode: str = "moment_fractions",
        allocation: str = "thesis",
        slosh: bool = False,
        config: Any = None,
        render_mode: str | None = None,
        record_trace: bool = True,
        horizon_steps: int = 250,
        fault_aware: bool = False,
        fault_shutdown: bool = True,
    ):
        if not isinstance(horizon_steps, (int, np.integer)) or horizon_steps < 1:
            raise ValueError(f"horizon_steps must be an integer >= 1, got {horizon_steps!r}")
        self.horizon_steps = int(horizon_steps)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if render_mode is not None and not record_trace:
            # the renderer draws the episode trace
            raise ValueError("render_mode='rgb_array' needs record_trace=True")
        self.render_mode = render_mode
        self.cfg = load_config(config)
        self._mach_range = parse_mach(mach)
        self.task = parse_task(task, self.cfg)
        self.fleet = Fleet(
            1,
            [self._mach_range],
            self.task,
            action_mode,
            allocation,
            slosh,  # the Fleet checks the flags
            self.cfg,
            record_trace=record_trace,
            fault_aware=fault_aware,
            fault_shutdown=fault_shutdown,
            version=self.version,
        )
        self.action_mode = action_mode
        n_act = self.fleet.n_action
        self.action_space = spaces.Box(-1.0, 1.0, (n_act,), dtype=np.float32)
        self.observation_space = spaces.Box(
            self.fleet.obs_low, self.fleet.obs_high, dtype=np.float32
        )
        self.observation_names = observation_names(n_act, self.version)
        self.state_names = L.STATE_NAMES + tuple(
            f"slosh_{i}" for i in range(self.fleet.nx - len(L.STATE_NAMES))
        )
        self._action_buf = np.zeros((1, n_act))
        self._has_reset = False

    # ---------------------------------------------------------------- the narrow fault interface
    @property
    def fault_interface(self):
        """The :class:`~spaceplane_env.envs.fault_interface.FaultInterface` faults act through."""
        return self.fleet.fi

    @property
    def time_s(self) -> float:
        """Time since reset [s]."""
        return self.fleet.time_s(0)

    @property
    def trace(self):
        """The current episode's :class:`~spaceplane_env.trace.EpisodeTrace` (or None)."""
        return self.fleet.trace(0)

    @property
    def state(self) -> np.ndarray:
        """Copy of the true plant state (names in :attr:`state_names`)."""
        return self.fleet.X[0].copy()

    @property
    def mach(self) -> float:
        return float(self.fleet.mach[0])

    @property
    def design(self):
        """The nominal vehicle of the current episode (flat rows, geometry, trim)."""
        return self.fleet.vehicle(self.fleet.mach[0])

    # ---------------------------------------------------------------- Gymnasium API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.fleet.rngs = [self.np_random]
        self.fleet.reset_row(0, self.np_random)
        self._has_reset = True
        if self.render_mode is not None and not self.fleet.record_trace:
            raise ValueError("render_mode='rgb_array' needs record_trace=True")
        return self.fleet.obs[0].copy(), self._info(end=False)

    def step(self, action):
        if not self._has_reset:
            raise gym.error.ResetNeeded("call reset() before step()")
        a = action if isinstance(action, np.ndarray) else np.asarray(action)
        if a.dtype != np.float32 and a.dtype != np.float64:
            a = a.astype(np.float64)
        n_act = self._action_buf.shape[1]
        if a.size != n_act:
            raise ValueError(
                f"action must have {n_act} entries for action_mode={self.action_mode!r}, "
                f"got shape {a.shape}"
            )
        fl = self.fleet
        fl.step(np.ascontiguousarray(a).reshape(1, n_act))
        terminated = bool(fl.lost[0])
        end = terminated or fl.steps[0] == self.horizon_steps
        return fl.obs[0].copy(), float(fl.reward[0]), terminated, False, self._info(end)

    def _info(self, end: bool) -> dict:
        fl = self.fleet
        info = {
            "t_s": fl.time_s(0),
            "mach": float(fl.mach[0]),
            "state": fl.X[0].copy(),
            "command_rad": fl.cmd[0].copy(),
            "faults": [dict(f) for f in fl.fi.active[0]],
            "lost_control": bool(fl.lost[0]),
        }
        if fl.fault_aware:
            info["shutdown"] = list(fl.shut_down[0])
        if end and self.task.type == "step" and self.fleet.record_trace:
            info["metrics"] = self.episode_metrics()
        return info

    def episode_metrics(self) -> dict:
        """Response metrics of the episode so far (needs ``record_trace=True``)."""
        return self.fleet.episode_metrics(0)

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called with render_mode=None; pass render_mode='rgb_array'")
            return None
        from spaceplane_env.envs.render import render_trace

        return render_trace(self.trace, title=f"M{self.mach:g} {self.task.type}")

    def close(self):
        pass


class TVCAttitudeV1Env(TVCAttitudeEnv):
    """Attitude control of the FSSC-12 upper stage by thrust vectoring, with the information a
    vehicle has: its own sensors, and the means to cut an engine.

    ## Description
    The vehicle, plant, task, reward and episode end of ``TVCAttitude-v0`` (see
    :class:`TVCAttitudeEnv`), with three changes that pose fault tolerance without an oracle:

    1. The angular acceleration is not the plant's exact value: it is derived from the rate
       gyro, sampled at every integration substep (0.01 s), through a second-order Butterworth
       low-pass (``config["sensors"]["gyro_filter_hz"]``, 15 Hz) and a backward difference
       (:mod:`spaceplane_env.envs._sensors`; about 20 ms of delay). Gyro noise and bias (the
       ``rates`` signal of the sensor-fault wrappers) act on every sample and so reach the
       derived acceleration; the ``angular_acceleration`` signal's noise, bias and delay act
       on the derived value on top.
    2. Each engine's thrust as its chamber-pressure sensor reports it (``thrust_frac_1..3``,
       thrust over nominal: an engine out reads 0, a -20 % deviation 0.8) and whether the
       vehicle has commanded it off (``engine_cut_1..3``).
    3. The action mode ``"gimbal_cutoff"``: the seven gimbal-mode actions and one cutoff channel
       per engine.

    ## Action Space
    ``"moment_fractions"`` (3) and ``"gimbal"`` (7) as in v0. ``"gimbal_cutoff"``:
    ``Box(-1, 1, (10,), float32)``: indices 0-6 as ``"gimbal"``, then ``cut_1``, ``cut_2``,
    ``cut_3``: a value > 0 cuts that engine for the rest of the episode. Its thrust then tails
    off as ``exp(-t / tau)`` from the start of the step that commands it (``tau`` =
    ``config["engine_cutoff"]["tail_off_tau_s"]``, 0.1 s; each control step holds the mean over
    the step) and is zero from the first step whose mean is below ``off_below`` (1 %) of
    nominal, 0.48 s after the command by default. Cutting is irreversible, as on the vehicle.
    The cutoff channels are commands, not control effort: the reward's effort term averages
    the first seven actions only.

    ## Observation Space
    ``Box(low, high, (24 + n_action + 6,), float32)``: v0's columns (angular acceleration as
    above; p, q, r the gyro's last sample; the gimbal angles as the gimbal position sensors
    report them), the previous action, then

    | index | observation | unit | bounds |
    |---|---|---|---|
    | 24 + n_action + 0-2 | thrust_frac_1..3: thrust / nominal thrust | - | 0-2 |
    | 24 + n_action + 3-5 | engine_cut_1..3: 1 once commanded off, else 0 | - | 0-1 |

    Names in :attr:`observation_names`. An engine that fails by itself is not "cut": it shows
    in its thrust only, which is what onboard fault detection has to work from.

    ## Rewards, Starting State, Episode End
    As v0. Faults that strike after the command step are judged by the recovery criterion of
    :class:`spaceplane_env.metrics.RecoveryCriterion` (``episode_metrics(fault_onset_s=...)``).

    ## Info
    As v0, plus ``thrust_frac`` and ``engine_cut`` (3 entries each) and, once any engine is
    cut, ``cutoffs``: the engines cut (1-3) in order.

    ## Arguments
    As v0; ``action_mode`` also takes ``"gimbal_cutoff"``.

    ## Version History
    - v1: gyro-derived angular acceleration, thrust sensors and cut states in the observation,
      the ``gimbal_cutoff`` action mode (engine cutoff with tail-off).
    - v0: initial version (exact angular acceleration, no cutoff), kept unchanged.
    """

    version = 1

    def _info(self, end: bool) -> dict:
        info = super()._info(end)
        fl = self.fleet
        info["thrust_frac"] = fl.thrust_frac[0].copy()
        cut = fl.cut_step[0] >= 0
        info["engine_cut"] = cut.astype(np.float64)
        if cut.any():  # the order of the cuts is the events'
            info["cutoffs"] = [d["engine"] for _, n, d in fl.events[0] if n == "engine_cutoff"]
        return info
