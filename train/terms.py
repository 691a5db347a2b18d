"""What the training env stacks add to the env, shared by the single-env wrappers of
:mod:`train.envs` and the batched ones of :mod:`train.vec`: the classic controller a learned
residual corrects (:class:`ResidualBase`) and the envelope-shaping constants
(:func:`shaping_constants`)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

__all__ = ["ResidualBase", "shaping_constants"]


def shaping_constants(
    weight: float = 0.1,
    after_s: float = 4.0,
    band_fraction: float = 0.02,
    off_axis_deg: float = 0.4,
    dt_s: float = 0.04,
) -> tuple[float, int, float, float]:
    """The checked constants of :class:`EnvelopeShaping` (and of its batched form
    :class:`train.vec.EnvelopeShapingVec`): weight, the step it starts at, the band fraction
    and the off-axis limit [rad]."""
    for name, v, lo, hi in (
        ("weight", weight, 0.0, 10.0),
        ("after_s", after_s, 0.0, 600.0),
        ("band_fraction", band_fraction, 1e-4, 1.0),
        ("off_axis_deg", off_axis_deg, 1e-3, 10.0),
        ("dt_s", dt_s, 1e-3, 1.0),
    ):
        if not (lo <= float(v) <= hi):
            raise ValueError(f"shaping {name} must be in [{lo}, {hi}], got {v}")
    return (
        float(weight),
        int(round(float(after_s) / float(dt_s))),
        float(band_fraction),
        float(np.deg2rad(off_axis_deg)),
    )


class ResidualBase:
    """A classic controller whose action a learned residual corrects: ``a = clip(a_base +
    scale * a_agent, -1, 1)`` in the env's action space (moment fractions, or normalised gimbal
    commands with ``action_mode="gimbal"``). The agent sees the observation followed by
    ``a_base``. Used by :class:`ResidualAction` in training and by
    :class:`train.evaluate.LearnedPolicy` at evaluation, so both combine actions identically.
    ``penalty`` (in [0, 1], default 0) is the training reward's cost of the residual itself,
    ``-penalty * mean(a_agent^2)`` per step (:class:`ResidualAction`): the agent then departs
    from the base only where that pays in tracking; evaluation never sees it.
    """

    def __init__(
        self,
        base: str = "indi",
        scale: float = 0.5,
        env: gym.Env | None = None,
        action_mode: str = "moment_fractions",
        allocation: str = "thesis",
        penalty: float = 0.0,
    ):
        from baselines.policies import POLICIES

        if base not in POLICIES:
            raise ValueError(f"residual base must be one of {sorted(POLICIES)}, got {base!r}")
        scale = float(scale)
        if not (0.0 < scale <= 2.0):
            raise ValueError(f"residual scale must be in (0, 2], got {scale}")
        penalty = float(penalty)
        if not (0.0 <= penalty <= 1.0):
            raise ValueError(f"residual penalty must be in [0, 1], got {penalty}")
        self.base_name = base
        self.scale = scale
        self.penalty = penalty
        cls = POLICIES[base]
        if env is not None:
            self.policy = cls.from_env(env)
        else:
            self.policy = cls(action_mode=action_mode, allocation=allocation)

    def base_action(self, obs: np.ndarray, episode_start: np.ndarray) -> np.ndarray:
        return np.asarray(self.policy.predict(obs, episode_start=episode_start)[0], np.float32)

    def combine(self, base: np.ndarray, agent: np.ndarray) -> np.ndarray:
        return np.clip(base + self.scale * np.asarray(agent, np.float32), -1.0, 1.0).astype(
            np.float32
        )
