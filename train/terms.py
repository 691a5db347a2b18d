"""What the training env stacks add to the env, shared by the single-env wrappers of
:mod:`train.envs` and the batched ones of :mod:`train.vec`: the classic controller a learned
residual corrects (:class:`ResidualBase`) and the envelope-shaping constants
(:func:`shaping_constants`)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from spaceplane_env.envs.layout import O_OMEGA_DOT

__all__ = [
    "RESIDUAL_TARGETS",
    "ObsHistory",
    "ResidualBase",
    "check_frame_stack",
    "shaping_constants",
]

#: What a learned residual corrects: the base controller's action, or the gain at which the
#: base controller reads its measured angular acceleration (the ``omega_dot`` columns).
RESIDUAL_TARGETS = ("action", "omega_dot_gain")

#: The longest observation history an agent may be given (``frame_stack``).
MAX_FRAME_STACK = 32


def check_frame_stack(frame_stack) -> int | None:
    """``frame_stack`` (None, or an integer in [2, MAX_FRAME_STACK]) checked; None for none."""
    if frame_stack is None:
        return None
    if isinstance(frame_stack, bool) or not isinstance(frame_stack, int):
        raise ValueError(
            f"frame_stack must be None or an integer in [2, {MAX_FRAME_STACK}], got {frame_stack!r}"
        )
    if not (2 <= frame_stack <= MAX_FRAME_STACK):
        raise ValueError(f"frame_stack must be in [2, {MAX_FRAME_STACK}], got {frame_stack}")
    return frame_stack


class ObsHistory:
    """The last ``k`` observations of each of ``n`` rows side by side, oldest first, as SB3's
    ``VecFrameStack`` gives them to the agent in training: a row's history is zeros at its
    episode start, then fills from the right. Used where the agent flies outside a VecEnv
    (:class:`train.evaluate.LearnedPolicy`, :class:`train.callbacks.GridEvaluator`);
    tests/test_train_vec.py checks it against ``VecFrameStack`` step by step."""

    def __init__(self, k: int, n_obs: int, n_rows: int = 1):
        self.k = check_frame_stack(k)
        self.n_obs = int(n_obs)
        self.stack = np.zeros((int(n_rows), self.k * self.n_obs), np.float32)

    def push(self, obs: np.ndarray, episode_start: np.ndarray | None = None) -> np.ndarray:
        """Append ``obs`` (n_rows, n_obs) after clearing the rows that start an episode;
        returns the stacked (n_rows, k * n_obs) observations (a copy)."""
        obs = np.asarray(obs, np.float32).reshape(self.stack.shape[0], self.n_obs)
        if episode_start is not None:
            self.stack[np.asarray(episode_start, bool).reshape(-1)] = 0.0
        self.stack = np.roll(self.stack, -self.n_obs, axis=1)
        self.stack[:, -self.n_obs :] = obs
        return self.stack.copy()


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


def _residual_scale(scale) -> float | np.ndarray:
    """A residual's scale: one number, or one per action entry (a list), each in (0, 2]."""
    values = np.asarray(scale, dtype=np.float64)
    if values.ndim > 1 or values.size == 0 or not np.all((values > 0.0) & (values <= 2.0)):
        raise ValueError(
            f"residual scale must be a number or a list of numbers, each in (0, 2], got {scale!r}"
        )
    return float(values) if values.ndim == 0 else values.astype(np.float32)


class ResidualBase:
    """A classic controller whose action a learned residual corrects: ``a = clip(a_base +
    scale * a_agent, -1, 1)`` in the env's action space (moment fractions, or normalised gimbal
    commands with ``action_mode="gimbal"``). The agent sees the observation followed by
    ``a_base``; ``scale`` is one number or one per action entry (a list: a residual that owns
    the cutoff channels of ``gimbal_cutoff`` and corrects the gimbals). Used by
    :class:`ResidualAction` in training and by :class:`train.evaluate.LearnedPolicy` at
    evaluation, so both combine actions identically.
    ``penalty`` (in [0, 1], default 0) is the training reward's cost of the residual itself,
    ``-penalty * mean(a_agent^2)`` per step (:class:`ResidualAction`): the agent then departs
    from the base only where that pays in tracking; evaluation never sees it.

    ``target="omega_dot_gain"``: the agent corrects what the base controller *reads* instead
    of what it commands. Its three actions set the gain ``1 + scale * a`` (per body axis, ``a``
    clipped to [-1, 1]) at which the base controller reads the measured angular acceleration
    (observation columns ``O_OMEGA_DOT``) before it computes the env's action (:meth:`act`);
    the agent sees the env's observation alone. An INDI base keeps its structure (increment,
    allocation, fault detection) and the agent learns how far to trust the sensor: INDI feeds
    the measured angular acceleration back at unit gain, so gyro noise goes straight into the
    gimbal commands. A gain, not an offset, so that no action biases a vehicle at rest.
    """

    def __init__(
        self,
        base: str = "indi",
        scale: float = 0.5,
        env: gym.Env | None = None,
        action_mode: str = "moment_fractions",
        allocation: str = "thesis",
        penalty: float = 0.0,
        target: str = "action",
    ):
        from baselines.policies import POLICIES

        if target not in RESIDUAL_TARGETS:
            raise ValueError(f"residual target must be one of {RESIDUAL_TARGETS}, got {target!r}")
        if base not in POLICIES:
            raise ValueError(f"residual base must be one of {sorted(POLICIES)}, got {base!r}")
        scale = _residual_scale(scale)
        penalty = float(penalty)
        if not (0.0 <= penalty <= 1.0):
            raise ValueError(f"residual penalty must be in [0, 1], got {penalty}")
        self.base_name = base
        self.scale = scale
        self.penalty = penalty
        self.target = target
        if target == "omega_dot_gain":
            if np.ndim(scale) and scale.size != 3:
                raise ValueError(
                    f"residual scale on omega_dot_gain has one entry per axis (3), got {scale.size}"
                )
            if np.any(np.asarray(scale) > 1.0):
                raise ValueError(
                    "residual scale on omega_dot_gain must be in (0, 1], so that the gain "
                    f"1 + scale * a keeps its sign; got {scale!r}"
                )
        cls = POLICIES[base]
        if env is not None:
            self.policy = cls.from_env(env)
        else:
            self.policy = cls(action_mode=action_mode, allocation=allocation)
        if target == "action" and np.ndim(scale) and scale.size != self.policy.n_action:
            raise ValueError(
                f"residual scale has {scale.size} entries; the action has {self.policy.n_action}"
            )

    def base_action(self, obs: np.ndarray, episode_start: np.ndarray) -> np.ndarray:
        return np.asarray(self.policy.predict(obs, episode_start=episode_start)[0], np.float32)

    @property
    def n_agent(self) -> int:
        """The agent's number of actions: the env's for a residual on the action, one gain per
        body axis for ``omega_dot_gain``."""
        return self.policy.n_action if self.target == "action" else 3

    def action(self, obs: np.ndarray, episode_start: np.ndarray, agent) -> np.ndarray:
        """The env's action for ``obs`` (one row or a batch) where the agent acts at once on
        what it sees: ``agent`` maps the agent's observation (``obs``, followed by the base
        action for ``target="action"``) to its action. Evaluation's form
        (:class:`train.evaluate.LearnedPolicy`, :class:`train.callbacks.GridEvaluator`); the
        training wrappers show the agent the base action one step ahead instead."""
        if self.target == "action":
            base = self.base_action(obs, episode_start)
            return self.combine(base, agent(np.concatenate([obs, base], axis=-1)))
        return self.act(obs, agent(obs), episode_start)

    def act(self, obs: np.ndarray, agent: np.ndarray, episode_start: np.ndarray) -> np.ndarray:
        """``target="omega_dot_gain"``: the base controller's action for ``obs`` whose measured
        angular acceleration is read at the gain ``1 + scale * clip(agent, -1, 1)``."""
        if self.target != "omega_dot_gain":
            raise ValueError("act() is the omega_dot_gain residual's; an action residual combines")
        o = np.array(obs, dtype=np.float64, copy=True)
        gain = 1.0 + self.scale * np.clip(np.asarray(agent, np.float64), -1.0, 1.0)
        o[..., O_OMEGA_DOT : O_OMEGA_DOT + 3] *= gain
        return self.base_action(o, episode_start)

    def combine(self, base: np.ndarray, agent: np.ndarray) -> np.ndarray:
        return np.clip(base + self.scale * np.asarray(agent, np.float32), -1.0, 1.0).astype(
            np.float32
        )
