"""One episode of an env with a policy: the rollout loops every env-based runner shares.

    from spaceplane_env.envs.episodes import run_episode, run_vector_episodes
    trace, info, total_reward, n_steps = run_episode(env, policy, seed=0)
    rows, returns = run_vector_episodes(vec, act, seed=[...], on_end=row_of)

``policy`` is anything with stable-baselines3's ``predict(obs, state, episode_start,
deterministic)``: a classic policy of :mod:`baselines.policies`, a trained SB3 model, a
learned policy of :mod:`train.evaluate`.
"""

from __future__ import annotations

import sys

import numpy as np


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


def run_vector_episodes(vec, act, seed=None, on_end=None, max_steps: int | None = None):
    """One episode of every sub-env of a batched vector env at once; returns ``(rows,
    returns)``.

    ``act(obs, start) -> actions`` gives the batch's actions, ``start`` (n,) bool marking the
    sub-envs' first step. ``on_end(k, total_reward)`` is called on the step sub-env ``k``'s
    episode ends, while its trace is still the fleet's (``vec.fleet.episode_metrics(k)``); its
    return is ``rows[k]``. A sub-env that has ended is fed its first observation until all
    have (its own next one is its autoreset, or a non-finite state at a loss of control), so
    the batch a policy sees stays finite. ``max_steps``: the vector env's episode length by
    default; RuntimeError if an episode has not ended by then.
    """
    n = vec.num_envs
    obs, _ = vec.reset(seed=seed)
    obs0 = obs.copy()
    done = np.zeros(n, dtype=bool)
    start = np.ones(n, dtype=bool)
    ret = np.zeros(n)
    rows: list = [None] * n
    for _ in range(int(max_steps or vec.max_episode_steps)):
        obs = np.where(done[:, None], obs0, obs)
        actions = act(obs, start)
        start[:] = False
        obs, reward, terminated, truncated, _ = vec.step(actions)
        ret[~done] += reward[~done]
        ended = (terminated | truncated) & ~done
        for k in np.flatnonzero(ended).tolist():
            rows[k] = on_end(k, float(ret[k])) if on_end is not None else None
        done |= ended
        if done.all():
            return rows, ret
    raise RuntimeError("the vector env's episodes did not end within max_steps")
