"""The training wrappers of :mod:`train.envs` for a whole batch: SB3 ``VecEnvWrapper``\\ s.

:func:`train.envs.make_vec_env` stacks them on the batched adapter
(:class:`spaceplane_env.sb3.BatchedVecEnv`) in the order the single-env stack of
:func:`train.envs.make_env` uses: faults (the vector env's suite draw), the residual on a
classic controller (:class:`ResidualVecEnv`), the envelope shaping
(:class:`EnvelopeShapingVec`), then SB3's ``VecMonitor``. Each wrapper does for every row what
its single-env counterpart does for one env; the base controller runs for all rows in one
compiled call (:class:`baselines.policies.ClassicPolicy`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper

from spaceplane_env.envs.layout import O_ERR
from train.terms import ResidualBase, shaping_constants

__all__ = ["EnvelopeShapingVec", "ResidualVecEnv", "TrainingVecEnv"]


def _final_obs(obs: np.ndarray, dones: np.ndarray, infos: list[dict[str, Any]]) -> np.ndarray:
    """Each row's last observation of the step: the terminal one where the row reset."""
    if not dones.any():
        return obs
    out = obs.copy()
    for k in np.flatnonzero(dones).tolist():
        out[k] = infos[k]["terminal_observation"]
    return out


class ResidualVecEnv(VecEnvWrapper):
    """:class:`train.envs.ResidualAction` for every row of a batched VecEnv.

    ``target="action"``: observation: the env's, then the base controller's action; action:
    the residual, scaled and added to the base action. ``target="omega_dot_gain"``:
    observation: the env's; action: the gains at which the base controller reads the measured
    angular acceleration (:meth:`train.terms.ResidualBase.act`). Reward: the env's minus
    ``penalty * mean(a_agent^2)``. ``venv`` must be (a wrapper of)
    :class:`spaceplane_env.sb3.BatchedVecEnv`, whose vector env the base controller is built
    for.
    """

    def __init__(
        self,
        venv: VecEnv,
        base: str = "indi",
        scale: float = 0.5,
        penalty: float = 0.0,
        target: str = "action",
    ):
        from gymnasium import spaces

        inner = venv.unwrapped
        vector_env = getattr(inner, "venv", None)
        if vector_env is None or getattr(vector_env.unwrapped, "fleet", None) is None:
            raise ValueError("ResidualVecEnv needs a spaceplane_env.sb3.BatchedVecEnv below it")
        self.residual = ResidualBase(base, scale, vector_env, penalty=penalty, target=target)
        n_act = venv.action_space.shape[0]
        obs_space = venv.observation_space
        if target == "action":
            low = np.concatenate([obs_space.low, -np.ones(n_act, np.float32)])
            high = np.concatenate([obs_space.high, np.ones(n_act, np.float32)])
            super().__init__(venv, observation_space=spaces.Box(low, high, dtype=np.float32))
        else:
            act_space = spaces.Box(-1.0, 1.0, (self.residual.n_agent,), dtype=np.float32)
            super().__init__(venv, action_space=act_space)
        self._base = np.zeros((venv.num_envs, n_act), np.float32)
        self._agent = None
        self._obs = None
        self._start = np.ones(venv.num_envs, bool)

    def _augment(self, obs: np.ndarray) -> np.ndarray:
        if self.residual.target != "action":
            return obs
        return np.concatenate([obs, self._base], axis=1).astype(np.float32)

    def reset(self):
        obs = self.venv.reset()
        self.residual.policy.reset()
        starts = np.ones(self.num_envs, dtype=bool)
        self._obs, self._start = obs, starts
        if self.residual.target == "action":
            self._base = self.residual.base_action(obs, starts)
        return self._augment(obs)

    def step_async(self, actions: np.ndarray) -> None:
        self._agent = np.asarray(actions)
        if self.residual.target == "action":
            self.venv.step_async(self.residual.combine(self._base, actions))
            return
        self._base = self.residual.act(self._obs, actions, self._start)
        self.venv.step_async(self._base)

    def step_wait(self):
        obs, reward, dones, infos = self.venv.step_wait()
        for k in range(self.num_envs):
            infos[k]["base_action"] = self._base[k].copy()
        if self.residual.target == "action":
            self._next_base(obs, dones, infos)
        else:
            # the base controller meets a reset row's first observation with episode_start
            self._obs, self._start = obs, np.asarray(dones, bool).copy()
        if self.residual.penalty > 0.0:
            res = np.clip(np.asarray(self._agent, np.float64), -1.0, 1.0)
            cost = self.residual.penalty * np.mean(res * res, axis=1)
            for k in range(self.num_envs):
                infos[k]["residual_cost"] = float(cost[k])
            reward = (reward.astype(np.float64) - cost).astype(np.float32)
        return self._augment(obs), reward, dones, infos

    def _next_base(self, obs, dones, infos) -> None:
        pol = self.residual.policy
        # the base action at each row's last observation (as ResidualAction.step computes it
        # before its env resets), then a fresh start at the reset rows' first observation
        final = _final_obs(obs, dones, infos)
        base_final = np.asarray(pol.predict(final)[0], np.float32)
        if dones.any():
            rows = np.flatnonzero(dones)
            for k in rows.tolist():
                infos[k]["terminal_observation"] = np.concatenate(
                    [infos[k]["terminal_observation"], base_final[k]]
                ).astype(np.float32)
            start = np.asarray(
                pol.predict(obs[rows], episode_start=np.ones(rows.size, bool), rows=rows)[0],
                np.float32,
            )
            base_final[rows] = start
        self._base = base_final


class EnvelopeShapingVec(VecEnvWrapper):
    """:class:`train.envs.EnvelopeShaping` for every row: from ``after_s`` into the episode a
    step pays ``weight`` when the commanded axis is outside ``band_fraction`` of the step, and
    ``weight`` per other axis further than ``off_axis_deg`` from its command."""

    def __init__(self, venv: VecEnv, **kwargs):
        c = shaping_constants(**kwargs)
        self.weight, self.after_steps, self.band_fraction, self.off_axis_rad = c
        super().__init__(venv)
        n = venv.num_envs
        self._k = np.zeros(n, np.int64)
        self._axis = np.zeros(n, np.int64)
        self._band = np.zeros(n)

    def _start(self, obs: np.ndarray, rows) -> None:
        err = np.asarray(obs[rows, O_ERR : O_ERR + 3], dtype=float)
        self._axis[rows] = np.argmax(np.abs(err), axis=1)
        step = np.abs(err[np.arange(err.shape[0]), self._axis[rows]])
        self._band[rows] = self.band_fraction * np.maximum(step, np.deg2rad(0.1))
        self._k[rows] = 0

    def reset(self):
        obs = self.venv.reset()
        self._start(obs, slice(None))
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self.venv.step_async(actions)

    def step_wait(self):
        obs, reward, dones, infos = self.venv.step_wait()
        self._k += 1
        if self.weight > 0.0:
            final = _final_obs(obs, dones, infos)
            err = np.abs(np.asarray(final[:, O_ERR : O_ERR + 3], dtype=float))
            rows = np.arange(self.num_envs)
            n_out = (err[rows, self._axis] > self._band).astype(float)
            off = err > self.off_axis_rad
            off[rows, self._axis] = False
            n_out += off.sum(axis=1)
            pay = (self._k >= self.after_steps) & (n_out > 0)
            if pay.any():
                cost = self.weight * n_out
                reward = reward.astype(np.float64)
                reward[pay] -= cost[pay]
                reward = reward.astype(np.float32)
                for k in np.flatnonzero(pay).tolist():
                    infos[k]["envelope_cost"] = float(cost[k])
        if dones.any():
            self._start(obs, np.flatnonzero(dones))
        return obs, reward, dones, infos


class TrainingVecEnv(VecEnv):
    """The batched training stack (adapter, faults, residual, shaping, VecMonitor) as one
    VecEnv, so that wrappers above it (``VecNormalize``) see the same depth as over a
    ``DummyVecEnv``: SB3's ``sync_envs_normalization`` (``EvalCallback``) walks the training
    and evaluation chains side by side and needs them to match."""

    def __init__(self, stack: VecEnv):
        self.stack = stack
        super().__init__(stack.num_envs, stack.observation_space, stack.action_space)

    def reset(self):
        return self.stack.reset()

    def step_async(self, actions: np.ndarray) -> None:
        self.stack.step_async(actions)

    def step_wait(self):
        return self.stack.step_wait()

    def seed(self, seed: int | None = None):
        return self.stack.seed(seed)

    def set_options(self, options=None) -> None:
        self.stack.set_options(options)

    def close(self) -> None:
        self.stack.close()

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return self.stack.get_attr(attr_name, indices)

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        self.stack.set_attr(attr_name, value, indices)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs):
        return self.stack.env_method(method_name, *method_args, indices=indices, **method_kwargs)

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return self.stack.env_is_wrapped(wrapper_class, indices)

    def get_images(self):
        return self.stack.get_images()
