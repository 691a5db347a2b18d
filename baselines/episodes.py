"""One-call episodes of the registered env with a classic policy (for the CLI and scripts).

    from baselines.episodes import run_policy_episode
    metrics, trace = run_policy_episode("indi", mach=15.0, task="alpha=1",
                                        faults=[{"type": "engine_out", "engine": 2}])

The policy is built from the nominal configuration (:mod:`baselines.policies`); the faults act
through :class:`spaceplane_env.wrappers.FaultScenario`; the trace is the env's
:class:`~spaceplane_env.trace.EpisodeTrace` (plots, Rerun recordings).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from spaceplane_env.envs import ENV_ID, MAX_EPISODE_STEPS


def run_policy_episode(
    controller: str = "indi",
    *,
    mach: Any = 15.0,
    task: Any = "alpha=1",
    faults: list[dict] | None = None,
    seed: int = 0,
    action_mode: str = "moment_fractions",
    allocation: str = "thesis",
    slosh: bool = False,
    max_episode_steps: int = MAX_EPISODE_STEPS,
    **env_kwargs,
):
    """Run one episode; returns ``(metrics, trace)``.

    ``metrics`` is ``info["metrics"]`` of the last step (:func:`spaceplane_env.metrics.
    episode_metrics`, plus ``return`` and ``steps``); ``trace`` the episode's EpisodeTrace.
    """
    from baselines.policies import make_policy
    from spaceplane_env.envs.episodes import run_episode
    from spaceplane_env.wrappers import FaultScenario

    env = gym.make(
        ENV_ID,
        mach=mach,
        task=task,
        action_mode=action_mode,
        allocation=allocation,
        slosh=slosh,
        max_episode_steps=max_episode_steps,
        horizon_steps=max_episode_steps,
        **env_kwargs,
    )
    if faults:
        env = FaultScenario(env, list(faults))
    policy = make_policy(controller, env)
    trace, info, total, steps = run_episode(env, policy, seed=seed)
    metrics = dict(info.get("metrics") or env.unwrapped.episode_metrics())
    metrics["return"] = total
    metrics["steps"] = steps
    metrics["faults"] = info.get("faults", [])
    return metrics, trace
