"""The env's step written out in plain numpy: what :class:`TVCAttitudeEnv` computes, to read.

The env itself runs one compiled call per step (:mod:`spaceplane_env.envs._kernels`, batched,
bit-identical between the single and the vector env); this module is the same step as a
newcomer reads Gymnasium's classic-control envs, and the oracle the tests compare the compiled
step against (``tests/test_env_reference.py``). It covers a step-command task at a fixed design
point, either action mode, the thesis assignment, plant faults and exact sensors; the compiled
env adds the vector env, random tasks, the roll-capable assignment, sensor faults and the trace.

    ref = ReferenceTVCAttitude(mach=15.0, task="alpha=1", faults=["out:2"])
    obs, info = ref.reset()
    obs, reward, terminated, truncated, info = ref.step(action)
"""

from __future__ import annotations

import math

import numpy as np

from spaceplane_env.allocation import ThesisAllocator, engine_geometry
from spaceplane_env.dynamics import Plant
from spaceplane_env.dynamics import layout as L
from spaceplane_env.envs import layout as O
from spaceplane_env.envs._kernels import observation_bounds
from spaceplane_env.envs.core import load_config, parse_task
from spaceplane_env.faults import apply_to_row, parse_scenario


def _wrap_pi(a: float) -> float:
    """Angle wrapped to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


class ReferenceTVCAttitude:
    """``TVCAttitude-v0`` at one design point in numpy (see the module docstring).

    Args:
        mach: the design Mach number; task: a step command (``"alpha=1"``, ``"sigma=-2"``, a
        step dict, or None for the config's); action_mode: "moment_fractions" or "gimbal";
        faults: plant faults from t = 0 (text grammar, dicts or FaultSpecs); config: as the env.
    """

    def __init__(
        self, mach=15.0, task=None, action_mode="moment_fractions", faults=(), config=None
    ):
        self.cfg = load_config(config)
        self.task = parse_task(task, self.cfg)
        if self.task.type != "step" or self.task.time_s > 0.0:
            raise ValueError("the reference step covers step commands at t = 0 only")
        if action_mode not in ("moment_fractions", "gimbal"):
            raise ValueError(f"action_mode must be moment_fractions or gimbal, got {action_mode!r}")
        self.action_mode = action_mode
        self.plant = Plant.from_config(float(mach), self.cfg["plant_config"])
        self.x0 = self.plant.initial_state(trimmed=True)
        self.geometry = engine_geometry(self.plant, self.x0)
        self.allocator = ThesisAllocator(self.geometry)
        # the truth: the nominal row with the faults applied (the controller never sees it)
        self.params = self.plant.params.copy()
        for spec in parse_scenario(list(faults), math.degrees(self.geometry.eps_max_rad.min())):
            apply_to_row(self.params, spec)
        self.n_action = 3 if action_mode == "moment_fractions" else 7
        rw, tm = self.cfg["reward"], self.cfg["termination"]
        self.angle_scale = math.radians(rw["angle_scale_deg"])
        self.w_track, self.w_effort = float(rw["w_track"]), float(rw["w_effort"])
        self.penalty = float(rw["termination_penalty"])
        self.err_max = math.radians(tm["angle_error_deg"])
        self.rate_max = math.radians(tm["rate_dps"])
        self.limits = np.empty(7)  # each u entry's limit: gimbal angles [rad], roll torque [N m]
        self.limits[0:6:2] = self.geometry.eps_max_rad
        self.limits[1:6:2] = self.geometry.psi_max_rad
        self.limits[6] = self.geometry.rcs_max_nm
        lim = float(max(self.geometry.eps_max_rad.max(), self.geometry.psi_max_rad.max()))
        self.obs_low, self.obs_high = observation_bounds(self.n_action, lim)

    def reset(self):
        """Trimmed at the design point; the command steps at t = 0."""
        self.x = self.x0.copy()
        self.t_s = 0.0
        self.command = np.array([self.x0[L.X_ALPHA], 0.0, 0.0])
        self.command[self.task.axis] += math.radians(self.task.magnitude_deg)
        self.u = np.zeros(L.N_CONTROL)
        self.u[:6] = self.x0[L.X_GIMBAL : L.X_GIMBAL + 6]
        obs, _, _ = self._observe(np.zeros(3), np.zeros(self.n_action), status_ok=True)
        return obs, {"t_s": 0.0}

    def step(self, action):
        # 1. the action, clipped to [-1, 1], commands the actuators
        a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        if self.action_mode == "moment_fractions":
            self.u = self.allocator.allocate_moment(a * self.allocator.moment_max_b)
        else:
            self.u = a * self.limits
        # 2. the plant advances one 0.04 s control step (4 DOPRI5 substeps, u held)
        self.x = self.plant.step(self.x, self.u, self.params, check=False)
        aux = self.plant.last_aux
        self.t_s += self.plant.control_dt_s
        # 3. the sensors: exact rates, the angular acceleration at the step's end
        omega_dot = aux[L.A_OMEGA_DOT : L.A_OMEGA_DOT + 3]
        obs, reward, lost = self._observe(omega_dot, a, aux[L.A_STATUS] == L.STATUS_OK)
        return obs, reward, lost, False, {"t_s": self.t_s, "lost_control": lost}

    def _observe(self, omega_dot, a, status_ok):
        """Observation, reward and loss of control at the current state."""
        x = self.x
        err = self.command - x[L.X_ALPHA : L.X_ALPHA + 3]
        err[2] = _wrap_pi(err[2])
        rates = x[L.X_P : L.X_P + 3]
        lost = (
            not status_ok
            or not np.all(np.isfinite(err))
            or np.any(np.abs(err) > self.err_max)
            or not np.all(np.abs(rates) <= self.rate_max)
        )
        err = np.where(np.isfinite(err), err, 0.0)
        tracking = math.tanh(float(np.sum((err / self.angle_scale) ** 2)))
        effort = float(np.mean(a * a))
        reward = -(self.w_track * tracking + self.w_effort * effort) - (self.penalty if lost else 0)
        obs = np.zeros(O.N_OBS_BASE + self.n_action)
        obs[O.O_ANGLES : O.O_ANGLES + 3] = (x[0], x[1], _wrap_pi(x[2]))
        obs[O.O_RATES : O.O_RATES + 3] = rates
        obs[O.O_OMEGA_DOT : O.O_OMEGA_DOT + 3] = omega_dot
        obs[O.O_CMD : O.O_CMD + 3] = self.command
        obs[O.O_ERR : O.O_ERR + 3] = err
        obs[O.O_MACH] = self.params[L.P_MACH]
        obs[O.O_QBAR] = self.params[L.P_QBAR]
        obs[O.O_GIMBAL : O.O_GIMBAL + 6] = x[L.X_GIMBAL : L.X_GIMBAL + 6]
        obs[O.O_RCS] = self.u[L.U_RCS_X] / self.geometry.rcs_max_nm
        obs[O.O_PREV :] = a
        obs = np.clip(np.nan_to_num(obs, nan=-np.inf), self.obs_low, self.obs_high)
        return obs.astype(np.float32), float(reward), bool(lost)
