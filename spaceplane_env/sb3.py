"""A stable-baselines3 ``VecEnv`` over the batched vector env: training at the kernel's speed.

::

    from spaceplane_env.sb3 import make_vec_env
    venv = make_vec_env(64, seed=0, mach=[5.0, 20.0], faults="training")
    model = PPO("MlpPolicy", venv)

SB3's ``make_vec_env`` builds a ``DummyVecEnv``: one Python env per sub-env, stepped in a loop.
:class:`BatchedVecEnv` instead drives one Gymnasium ``VectorEnv`` whose sub-envs share one
compiled step (:class:`~spaceplane_env.envs.TVCAttitudeVectorEnv`), and gives SB3 what a
``DummyVecEnv`` of ``Monitor``-wrapped envs gives: for the same seeds and actions the same
observations, rewards (float32) and dones, the reset done in the same step
(``infos[i]["terminal_observation"]`` holds the last observation), ``"TimeLimit.truncated"``
and, with ``monitor=True``, ``infos[i]["episode"]`` = ``{"r", "l", "t"}`` as ``Monitor``
writes it (so SB3's logger shows ``ep_rew_mean`` / ``ep_len_mean``). It works under
``VecNormalize``, ``VecFrameStack`` and ``VecMonitor`` (use ``monitor=False`` below a
``VecMonitor``, which keeps its own statistics).

stable-baselines3 is an optional dependency (the ``rl`` extra): importing this module without
it raises an ImportError that names the extra.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np

from spaceplane_env.extras import require

require("stable_baselines3", "spaceplane_env.sb3 (the SB3 VecEnv adapter)")

from stable_baselines3.common.monitor import Monitor  # noqa: E402
from stable_baselines3.common.vec_env.base_vec_env import (  # noqa: E402
    VecEnv,
    VecEnvIndices,
    VecEnvStepReturn,
)

from spaceplane_env.envs import ENV_ID  # noqa: E402

__all__ = ["BatchedVecEnv", "make_vec_env"]


class BatchedVecEnv(VecEnv):
    """SB3's ``VecEnv`` interface over a Gymnasium ``VectorEnv`` (see the module docstring).

    Args:
        venv: the vector env; it must take ``reset(options={"reset_mask": mask})`` (Gymnasium
            1.x's partial reset) so that ended sub-envs restart in the step that ends them.
        monitor: keep ``Monitor``'s episode statistics in ``infos[i]["episode"]``.

    The sub-envs of a batched env are rows of one object, not objects of their own:
    :meth:`get_attr` returns the vector env's attribute once per index, :meth:`set_attr`
    and :meth:`env_method` act on the vector env (for every sub-env, so ``indices`` must be
    all of them), and :meth:`env_is_wrapped` answers for ``Monitor`` whether this adapter
    keeps its statistics.
    """

    def __init__(self, venv: gym.vector.VectorEnv, monitor: bool = True):
        if not isinstance(venv, gym.vector.VectorEnv):
            raise TypeError(f"venv must be a gymnasium.vector.VectorEnv, got {type(venv)!r}")
        self.venv = venv
        self.monitor = bool(monitor)
        n = int(venv.num_envs)
        super().__init__(n, venv.single_observation_space, venv.single_action_space)
        self._actions: np.ndarray | None = None
        self._obs_dtype = venv.single_observation_space.dtype
        self._ep_return = np.zeros(n)
        self._ep_len = np.zeros(n, dtype=np.int64)
        self._t_start = np.full(n, time.time())
        self.episode_returns: list[float] = []
        self.episode_lengths: list[int] = []

    # ------------------------------------------------------------------ stepping
    def reset(self):
        seeds = self._seeds
        opts = self._options
        if any(opts) and any(o != opts[0] for o in opts):
            raise ValueError("BatchedVecEnv: set_options must give every sub-env the same options")
        obs, _ = self.venv.reset(
            seed=None if all(s is None for s in seeds) else list(seeds),
            options=dict(opts[0]) if opts[0] else None,
        )
        self._reset_seeds()
        self._reset_options()
        self.reset_infos = [{} for _ in range(self.num_envs)]
        self._ep_return[:] = 0.0
        self._ep_len[:] = 0
        self._t_start[:] = time.time()
        return np.asarray(obs, dtype=self._obs_dtype)

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self) -> VecEnvStepReturn:
        if self._actions is None:
            raise RuntimeError("step_wait() called without step_async()")
        actions, self._actions = self._actions, None
        obs, reward, terminated, truncated, _ = self.venv.step(actions)
        obs = np.asarray(obs, dtype=self._obs_dtype)
        reward = np.asarray(reward, dtype=np.float64)
        terminated = np.asarray(terminated, dtype=bool)
        truncated = np.asarray(truncated, dtype=bool)
        dones = terminated | truncated
        # one dict per sub-env, as DummyVecEnv's (a list of literals: the cheapest build)
        infos: list[dict[str, Any]] = [
            {"TimeLimit.truncated": c} for c in (truncated & ~terminated).tolist()
        ]
        if self.monitor:
            # Monitor sums the float rewards in episode order; so does this, row by row
            self._ep_return += reward
            self._ep_len += 1
        if dones.any():
            rows = np.flatnonzero(dones)
            now = time.time()
            for k in rows.tolist():
                info = infos[k]
                info["terminal_observation"] = obs[k].copy()
                self.reset_infos[k] = {}
                if self.monitor:
                    ep_r = float(self._ep_return[k])
                    ep_l = int(self._ep_len[k])
                    info["episode"] = {
                        "r": round(ep_r, 6),
                        "l": ep_l,
                        "t": round(now - self._t_start[k], 6),
                    }
                    self.episode_returns.append(ep_r)
                    self.episode_lengths.append(ep_l)
            new_obs, _ = self.venv.reset(options={"reset_mask": dones})
            obs[rows] = np.asarray(new_obs, dtype=self._obs_dtype)[rows]
            self._ep_return[rows] = 0.0
            self._ep_len[rows] = 0
            self._t_start[rows] = now
        return obs, reward.astype(np.float32), dones, infos

    def close(self) -> None:
        self.venv.close()

    # ------------------------------------------------------------------ attributes
    def _all(self, indices: VecEnvIndices, what: str) -> list[int]:
        idx = list(self._get_indices(indices))
        if sorted(idx) != list(range(self.num_envs)):
            raise ValueError(
                f"BatchedVecEnv.{what}: the sub-envs are rows of one batched env; indices must "
                f"be all {self.num_envs} of them (None), got {indices!r}"
            )
        return idx

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        value = getattr(self.venv, attr_name)
        return [value for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        self._all(indices, "set_attr")
        setattr(self.venv, attr_name, value)

    def env_method(
        self, method_name: str, *method_args, indices: VecEnvIndices = None, **method_kwargs
    ) -> list[Any]:
        idx = self._all(indices, "env_method")
        result = getattr(self.venv, method_name)(*method_args, **method_kwargs)
        return [result for _ in idx]

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        wrapped = self.monitor and issubclass(wrapper_class, Monitor)
        return [wrapped for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None for _ in range(self.num_envs)]

    def render(self, mode: str | None = None) -> np.ndarray | None:
        if mode is not None and mode != self.render_mode:
            raise ValueError(f"render mode {mode!r} is not {self.render_mode!r} of this env")
        return None

    def _get_indices(self, indices: VecEnvIndices) -> Iterable[int]:
        out = list(super()._get_indices(indices))
        for i in out:
            if not (-self.num_envs <= int(i) < self.num_envs):
                raise IndexError(f"sub-env index {i} outside [0, {self.num_envs})")
        return out


def make_vec_env(
    num_envs: int,
    seed: int | None = None,
    env_id: str = ENV_ID,
    monitor: bool = True,
    **env_kwargs,
) -> BatchedVecEnv:
    """An SB3 ``VecEnv`` of ``num_envs`` sub-envs of ``env_id``, stepped in one batch.

    ``env_kwargs`` go to the env id's vector entry point (``gymnasium.make_vec(env_id,
    num_envs, vectorization_mode="vector_entry_point", **env_kwargs)``: for
    ``spaceplane_env/TVCAttitude-v0`` every option of
    :class:`~spaceplane_env.envs.TVCAttitudeVectorEnv`: ``mach`` (ranges, per-sub-env design
    points), ``faults`` (a suite drawn per episode, or scenarios), ``action_mode``,
    ``allocation``, ``slosh``, ``max_episode_steps``, ...). ``seed``: sub-env ``i`` is seeded
    ``seed + i`` at the first reset, as SB3's ``make_vec_env`` seeds its envs.
    """
    if not isinstance(num_envs, (int, np.integer)) or isinstance(num_envs, bool) or num_envs < 1:
        raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
    if seed is not None and (not isinstance(seed, (int, np.integer)) or isinstance(seed, bool)):
        raise ValueError(f"seed must be an integer or None, got {seed!r}")
    spec = gym.spec(env_id)
    if spec.vector_entry_point is None:
        raise ValueError(f"env {env_id!r} has no batched vector entry point")
    venv = gym.make_vec(
        env_id, num_envs=int(num_envs), vectorization_mode="vector_entry_point", **env_kwargs
    )
    out = BatchedVecEnv(venv, monitor=monitor)
    if seed is not None:
        out.seed(int(seed))
    return out
