"""Env construction for training and evaluation of learned agents.

Training envs are ``spaceplane_env/TVCAttitude-v0`` under
:class:`spaceplane_env.wrappers.RandomFault` (one scenario of a named suite per episode), under
:class:`SuccessInfo` (so SB3's ``EvalCallback`` logs a success rate) and SB3's ``Monitor``.
Evaluation envs sweep a suite deterministically: :class:`CycleFaults` schedules scenario
``k mod n`` at the k-th reset, so ``n_eval_episodes = n`` visits every scenario once.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import spaceplane_env.envs  # noqa: F401  (registers the env ids)
from spaceplane_env.envs.layout import O_ERR
from spaceplane_env.faults import load_suite, parse_scenario
from train.terms import ResidualBase, check_frame_stack, shaping_constants

ENV_ID = "spaceplane_env/TVCAttitude-v0"
NOMINAL = "nominal"


class EnvelopeShaping(gym.Wrapper):
    """Training-reward terms for the success envelope's thresholds (evaluation never sees them).

    The env's tracking reward ``tanh(sum (e / s)^2)`` is flat where the envelope decides success
    (the 2 % band of a 1 deg step is 0.02 deg). From ``after_s`` [s] into the episode, each step
    pays ``weight`` when the commanded axis is outside ``band_fraction`` of the step, and
    ``weight`` per other axis further than ``off_axis_deg`` from its command. The step and its
    axis are read from the first observation's command errors (the task steps at t = 0).
    """

    def __init__(
        self,
        env: gym.Env,
        weight: float = 0.1,
        after_s: float = 4.0,
        band_fraction: float = 0.02,
        off_axis_deg: float = 0.4,
        dt_s: float = 0.04,
    ):
        super().__init__(env)
        c = shaping_constants(weight, after_s, band_fraction, off_axis_deg, dt_s)
        self.weight, self.after_steps, self.band_fraction, self.off_axis_rad = c
        self._k = 0
        self._axis = 0
        self._band = 0.0

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        err = np.asarray(obs[O_ERR : O_ERR + 3], dtype=float)
        self._axis = int(np.argmax(np.abs(err)))
        self._band = self.band_fraction * max(abs(err[self._axis]), np.deg2rad(0.1))
        self._k = 0
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._k += 1
        if self._k >= self.after_steps and self.weight > 0.0:
            err = np.abs(np.asarray(obs[O_ERR : O_ERR + 3], dtype=float))
            n = float(err[self._axis] > self._band)
            n += float(np.sum(np.delete(err, self._axis) > self.off_axis_rad))
            if n:
                reward = float(reward) - self.weight * n
                info["envelope_cost"] = self.weight * n
        return obs, reward, terminated, truncated, info


class SuccessInfo(gym.Wrapper):
    """Copies ``info["metrics"]["success"]`` to ``info["is_success"]`` on the episode's last step.

    SB3's ``EvalCallback`` averages ``is_success`` of the final infos into ``eval/success_rate``;
    success is the envelope of :class:`spaceplane_env.metrics.SuccessEnvelope` (2 % settling
    within 5 s, overshoot <= 20 %, no loss of control, off-axis within 0.5 deg).
    """

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        metrics = info.get("metrics")
        if metrics is not None:
            info["is_success"] = bool(metrics["success"])
        return obs, reward, terminated, truncated, info


class CycleFaults(gym.Wrapper):
    """Schedules the scenarios of a fault suite in turn, one per reset (for evaluation).

    ``suite``: a suite name of ``configs/faults/`` or a YAML path; ``include_nominal`` prepends a
    fault-free scenario. ``info["fault_scenario"]`` names the scenario of the episode. Faults act
    through ``env.unwrapped.fault_interface`` exactly as :class:`~spaceplane_env.wrappers.
    RandomFault` does, so a scenario means the same thing in training and evaluation.
    """

    def __init__(self, env: gym.Env, suite: str, include_nominal: bool = False):
        super().__init__(env)
        fi = env.unwrapped.fault_interface
        loaded = load_suite(suite, float(np.rad2deg(fi.gimbal_limit_rad)))
        self.scenario_names = ((NOMINAL,) if include_nominal else ()) + loaded.scenario_names
        self.scenarios = (((),) if include_nominal else ()) + tuple(loaded.scenarios)
        self._k = -1

    @property
    def scenario_name(self) -> str:
        return self.scenario_names[self._k % len(self.scenarios)] if self._k >= 0 else ""

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self._k += 1
        fi = self.env.unwrapped.fault_interface
        fi.schedule(self.scenarios[self._k % len(self.scenarios)])
        info["fault_scenario"] = self.scenario_name
        info["faults"] = [dict(f) for f in fi.active[0]]
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        info["fault_scenario"] = self.scenario_name
        return obs, reward, terminated, truncated, info


def suite_scenarios(
    suite: str | None, include_nominal: bool = True, faults=None
) -> list[tuple[str, tuple]]:
    """``[(name, parsed faults), ...]`` of a suite (``None`` or "none": nominal only), plus one
    scenario of ``faults`` (a list in any form :func:`~spaceplane_env.faults.parse_scenario`
    takes, e.g. the text grammar's ``["out:2", "stuck:1:4:4@2"]``) when given."""
    out: list[tuple[str, tuple]] = [(NOMINAL, ())] if include_nominal else []
    if suite not in (None, "none", NOMINAL):
        loaded = load_suite(suite)
        out += list(zip(loaded.scenario_names, loaded.scenarios, strict=True))
    if faults:
        specs = parse_scenario(list(faults))
        name = " + ".join(f if isinstance(f, str) else f.type for f in faults)
        out.append((name, specs))
    if not out:
        raise ValueError(f"suite={suite!r} with include_nominal=False gives no scenarios")
    return out


class FixedFaults(gym.Wrapper):
    """Schedules one parsed fault scenario (a tuple of ``FaultSpec``) at every reset."""

    def __init__(self, env: gym.Env, faults: tuple, name: str = ""):
        super().__init__(env)
        self.faults = tuple(faults)
        self.scenario_name = name

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        fi = self.env.unwrapped.fault_interface
        fi.schedule(self.faults)
        info["fault_scenario"] = self.scenario_name
        info["faults"] = [dict(f) for f in fi.active[0]]
        return obs, info


def make_env(
    env_id: str = ENV_ID,
    env_kwargs: dict[str, Any] | None = None,
    train_faults: str | None = "training",
    eval_faults: str | None = None,
    include_nominal: bool = False,
    monitor_file: str | Path | None = None,
    residual: dict[str, Any] | None = None,
    shaping: dict[str, Any] | None = None,
) -> gym.Env:
    """One env: ``gymnasium.make(env_id, **env_kwargs)`` + faults + :class:`SuccessInfo` +
    SB3 ``Monitor``. ``train_faults`` draws a scenario per episode (``RandomFault``);
    ``eval_faults`` (takes precedence) cycles through a suite (:class:`CycleFaults`);
    ``residual`` (``{base: indi, scale: 0.5}``) makes the action a correction of a classic
    controller's (:class:`ResidualAction`)."""
    from stable_baselines3.common.monitor import Monitor

    from spaceplane_env.wrappers import RandomFault

    env = gym.make(env_id, **(env_kwargs or {}))
    if eval_faults not in (None, "none"):
        env = CycleFaults(env, eval_faults, include_nominal=include_nominal)
    elif train_faults not in (None, "none"):
        env = RandomFault(env, suite=train_faults)
    if residual:
        env = ResidualAction(env, **residual)
    if shaping:
        env = EnvelopeShaping(env, **shaping)
    env = SuccessInfo(env)
    return Monitor(env, filename=None if monitor_file is None else str(monitor_file))


VEC_ENVS = ("batched", "dummy")


def make_vec_env(
    n_envs: int,
    seed: int,
    env_id: str = ENV_ID,
    env_kwargs: dict[str, Any] | None = None,
    train_faults: str | None = "training",
    eval_faults: str | None = None,
    include_nominal: bool = False,
    monitor_dir: str | Path | None = None,
    residual: dict[str, Any] | None = None,
    shaping: dict[str, Any] | None = None,
    vec_env: str = "batched",
    frame_stack: int | None = None,
):
    """``n_envs`` training envs as an SB3 VecEnv, sub-env i seeded ``seed + i``.

    ``vec_env="batched"`` (the default): the batched adapter
    (:func:`spaceplane_env.sb3.make_vec_env`, one compiled step for every sub-env) with the
    ``train_faults`` suite drawn per episode, then :class:`train.vec.ResidualVecEnv`,
    :class:`train.vec.EnvelopeShapingVec` and SB3's ``VecMonitor``
    (``monitor_dir/train.monitor.csv``), sealed in one :class:`train.vec.TrainingVecEnv`.
    ``vec_env="dummy"``: SB3's ``DummyVecEnv`` of :func:`make_env` (one process, each env
    stepped in turn; the only form that cycles an ``eval_faults`` suite). For the same seeds
    and actions both give the same observations and dones, and rewards equal to float32
    rounding (tests/test_train_vec.py). ``frame_stack`` k: SB3's ``VecFrameStack`` of the last
    k observations on top (below ``VecMonitor`` in the batched stack)."""
    if not isinstance(n_envs, int) or isinstance(n_envs, bool) or n_envs < 1:
        raise ValueError(f"n_envs must be an integer >= 1, got {n_envs!r}")
    if vec_env not in VEC_ENVS:
        raise ValueError(f"vec_env must be one of {VEC_ENVS}, got {vec_env!r}")
    frame_stack = check_frame_stack(frame_stack)
    if vec_env == "batched":
        if eval_faults not in (None, "none"):
            raise ValueError("eval_faults (a suite cycled per reset) needs vec_env='dummy'")
        from stable_baselines3.common.vec_env import VecFrameStack, VecMonitor

        from spaceplane_env.sb3 import make_vec_env as batched_vec_env
        from train.vec import EnvelopeShapingVec, ResidualVecEnv, TrainingVecEnv

        faults = None if train_faults in (None, "none") else train_faults
        venv = batched_vec_env(
            n_envs, seed=seed, env_id=env_id, monitor=False, faults=faults, **(env_kwargs or {})
        )
        if residual:
            venv = ResidualVecEnv(venv, **residual)
        if shaping:
            venv = EnvelopeShapingVec(venv, **shaping)
        if frame_stack:
            venv = VecFrameStack(venv, frame_stack)
        filename = None
        if monitor_dir is not None:
            Path(monitor_dir).mkdir(parents=True, exist_ok=True)
            filename = str(Path(monitor_dir) / "train")  # VecMonitor adds .monitor.csv
        return TrainingVecEnv(VecMonitor(venv, filename=filename))

    from stable_baselines3.common.vec_env import DummyVecEnv, VecFrameStack

    def thunk(i: int):
        def _make():
            mon = None
            if monitor_dir is not None:
                Path(monitor_dir).mkdir(parents=True, exist_ok=True)
                mon = Path(monitor_dir) / f"env_{i}"
            return make_env(
                env_id,
                env_kwargs,
                train_faults,
                eval_faults,
                include_nominal,
                mon,
                residual,
                shaping,
            )

        return _make

    venv = DummyVecEnv([thunk(i) for i in range(n_envs)])
    venv.seed(seed)
    return VecFrameStack(venv, frame_stack) if frame_stack else venv


class ResidualAction(gym.Wrapper):
    """The agent's action corrects a classic controller's (see :class:`ResidualBase`).

    ``target="action"`` (default): observation: the env's, then the base controller's action
    (3, 7 or 10 entries in [-1, 1]); action: the residual in [-1, 1]^n, scaled by ``scale``
    and added to the base action. ``target="omega_dot_gain"``: observation: the env's; action:
    three entries ``a`` in [-1, 1], the base controller reading the measured angular
    acceleration at the gain ``1 + scale * a`` per axis; the env flies its action
    (:meth:`ResidualBase.act`).
    Reward: the env's, minus ``penalty * mean(clip(a_agent, -1, 1)^2)``.
    """

    def __init__(
        self,
        env: gym.Env,
        base: str = "indi",
        scale: float = 0.5,
        penalty: float = 0.0,
        target: str = "action",
    ):
        super().__init__(env)
        n_act = env.action_space.shape[0]
        self.residual = ResidualBase(base, scale, env, penalty=penalty, target=target)
        if target == "action":
            low = np.concatenate([env.observation_space.low, -np.ones(n_act, np.float32)])
            high = np.concatenate([env.observation_space.high, np.ones(n_act, np.float32)])
            self.observation_space = gym.spaces.Box(low, high, dtype=np.float32)
        else:
            self.action_space = gym.spaces.Box(
                -1.0, 1.0, (self.residual.n_agent,), dtype=np.float32
            )
        self._obs = None
        self._start = True
        self._base = np.zeros(n_act, np.float32)

    def _augment(self, obs, start: bool):
        self._obs = obs
        self._start = start
        if self.residual.target != "action":
            return obs
        self._base = self.residual.base_action(obs, np.array([start]))
        return np.concatenate([obs, self._base]).astype(np.float32)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self.residual.policy.reset()
        return self._augment(obs, True), info

    def step(self, action):
        if self.residual.target == "action":
            a = self.residual.combine(self._base, action)
        else:
            a = self._base = self.residual.act(self._obs, action, np.array([self._start]))
        obs, reward, terminated, truncated, info = self.env.step(a)
        info["base_action"] = self._base.copy()
        if self.residual.penalty > 0.0:
            res = np.clip(np.asarray(action, np.float64), -1.0, 1.0)
            cost = self.residual.penalty * float(np.mean(res * res))
            info["residual_cost"] = cost
            reward = float(reward) - cost
        return self._augment(obs, False), reward, terminated, truncated, info
