"""One episode of an env with a policy: the rollout loop every env-based runner shares.

    from spaceplane_env.envs.episodes import run_episode
    trace, info, total_reward, n_steps = run_episode(env, policy, seed=0)

``policy`` is anything with stable-baselines3's ``predict(obs, state, episode_start,
deterministic)``: a classic policy of :mod:`baselines.policies`, a trained SB3 model, a
learned policy of :mod:`train.evaluate`.
"""

from __future__ import annotations

import sys


def run_episode(env, policy, seed: int | None = 0, progress: bool = False):
    """Roll one episode out; returns ``(trace, final_info, total_reward, n_steps)``.

    ``trace`` is ``env.unwrapped.trace`` at the end (an EpisodeTrace). ``policy.predict`` is
    called with ``deterministic=True`` and ``episode_start`` on the first step.
    """
    obs, info = env.reset(seed=seed)
    state = None
    start = True
    total = 0.0
    n = 0
    bar = None
    if progress:
        from tqdm import tqdm

        limit = getattr(env.spec, "max_episode_steps", None) if env.spec else None
        bar = tqdm(total=limit, unit="step", leave=False, disable=not sys.stderr.isatty())
    try:
        while True:
            action, state = policy.predict(
                obs, state=state, episode_start=[start], deterministic=True
            )
            start = False
            obs, reward, terminated, truncated, info = env.step(action)
            total += float(reward)
            n += 1
            if bar is not None:
                bar.update(1)
            if terminated or truncated:
                break
    finally:
        if bar is not None:
            bar.close()
    return env.unwrapped.trace, info, total, n
