"""Batched vector env: all sub-envs stepped by one call of the shared compiled plant kernel."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from spaceplane_env.envs.core import Fleet, load_config, parse_mach, parse_task
from spaceplane_env.faults import FaultSuite, load_suite, parse_scenario


def reset_arguments(seed, options, n: int) -> tuple[list, np.ndarray]:
    """A batched vector env's ``reset(seed=..., options=...)`` arguments, checked: the seed
    of each of ``n`` sub-envs (an int ``s`` gives sub-env ``i`` ``s + i``, as Gymnasium's
    ``SyncVectorEnv``; a list one each; None: none) and the bool mask of the sub-envs to
    reset (``options["reset_mask"]``, all when absent)."""
    if seed is None:
        seeds = [None] * n
    elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
        seeds = [int(seed) + i for i in range(n)]
    elif isinstance(seed, (Sequence, np.ndarray)) and all(
        s is None or (isinstance(s, (int, np.integer)) and not isinstance(s, bool)) for s in seed
    ):
        seeds = [None if s is None else int(s) for s in seed]
        if len(seeds) != n:
            raise ValueError(f"seed list must have {n} entries, got {len(seeds)}")
    else:
        raise ValueError(f"seed must be an int, a list of ints (or None) or None, got {seed!r}")
    if options is not None and not isinstance(options, Mapping):
        raise ValueError(f"options must be a dict or None, got {options!r}")
    mask = None if options is None else options.get("reset_mask")
    mask = np.ones(n, dtype=bool) if mask is None else np.asarray(mask, dtype=bool)
    if mask.shape != (n,):
        raise ValueError(f"options['reset_mask'] must be a bool array of shape ({n},)")
    return seeds, mask


class TVCAttitudeVectorEnv(VectorEnv):
    """``num_envs`` copies of :class:`~spaceplane_env.envs.TVCAttitudeEnv` in one batch.

    Sub-env ``i`` equals a single env stepped side by side: same observations, rewards, flags
    and trajectories bit for bit (``reset(seed=s)`` seeds sub-env ``i`` with ``s + i``, as
    Gymnasium's ``SyncVectorEnv`` does). Autoreset is ``NEXT_STEP``: the step after a sub-env
    ends resets it (its action is ignored) and returns its first observation with reward 0.
    Truncation after ``max_episode_steps`` (default 250, 10 s) replaces the ``TimeLimit``
    wrapper of the single env.

    Args:
        num_envs: number of sub-envs.
        mach: as for the single env, or a list of ``num_envs`` such values (per-sub-env design
            points).
        faults: None; a suite name or path (``configs/faults/NAME.yaml``; one scenario drawn per
            sub-env episode from its generator, like the ``RandomFault`` wrapper); one scenario
            (a list of fault specs, for every sub-env); or a list of ``num_envs`` scenarios.
        task, action_mode, allocation, slosh, config, record_trace, fault_aware,
            fault_shutdown: as for the single env.
        max_episode_steps: episode length in control steps (0.04 s each).
        slosh_lockstep: with slosh on, step the sub-envs' plants in the plant's lockstep groups
            (the coupled slosh kernel vectorised across up to 32 vehicles; faster, figures in
            docs/env.md). Sub-env results then equal the single env's to round-off
            (``tests/test_vector.py`` bounds the difference) instead of bit for bit; they
            still do not depend on ``num_envs``, the row order or the thread count.

    With ``num_envs == 2`` a list of two numbers is one Mach range; give per-sub-env design
    points as ``[[5, 5], [10, 10]]`` then. ``infos`` is empty (for speed); the fault state is in
    :attr:`fault_interface`, traces (``record_trace=True``) in :attr:`traces`.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}
    #: the env version whose sub-envs this batches (TVCAttitude-v0)
    version = 0

    def __init__(
        self,
        num_envs: int = 1,
        mach: Any = 15.0,
        task: Any = None,
        action_mode: str = "moment_fractions",
        allocation: str = "thesis",
        slosh: bool = False,
        config: Any = None,
        faults: Any = None,
        max_episode_steps: int = 250,
        record_trace: bool = False,
        render_mode: str | None = None,
        slosh_lockstep: bool = False,
        fault_aware: bool = False,
        fault_shutdown: bool = True,
    ):
        if not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        if render_mode is not None:
            raise ValueError("the vector env does not render; use the single env")
        if not isinstance(max_episode_steps, (int, np.integer)) or max_episode_steps < 1:
            raise ValueError(
                f"max_episode_steps must be an integer >= 1, got {max_episode_steps!r}"
            )
        n = int(num_envs)
        self.num_envs = n
        self.max_episode_steps = int(max_episode_steps)
        self.render_mode = None
        cfg = load_config(config)
        if (
            isinstance(mach, Sequence)
            and not isinstance(mach, str)
            and len(mach) == n
            and (n != 2 or any(isinstance(m, Sequence) and not isinstance(m, str) for m in mach))
        ):
            machs = [parse_mach(m) for m in mach]
        else:
            machs = [parse_mach(mach)] * n
        task_ = parse_task(task, cfg)
        self.fleet = Fleet(
            n,
            machs,
            task_,
            action_mode,
            allocation,
            slosh,  # the Fleet checks the flags
            cfg,
            record_trace=record_trace,
            slosh_lockstep=slosh_lockstep,
            fault_aware=fault_aware,
            fault_shutdown=fault_shutdown,
            version=self.version,
        )
        lim = self.fleet.gimbal_limit_rad
        self._suite: FaultSuite | None = None
        self._scenarios = None
        if isinstance(faults, str):
            self._suite = load_suite(faults, np.degrees(lim))
        elif faults is not None:
            fl = list(faults)
            if len(fl) == n and all(
                f is None or (isinstance(f, Sequence) and not isinstance(f, Mapping)) for f in fl
            ):
                self._scenarios = [parse_scenario(f, np.degrees(lim)) for f in fl]
            else:
                sc = parse_scenario(fl, np.degrees(lim))
                self._scenarios = [sc] * n
        self.scenario_index = np.full(n, -1, dtype=np.int64)
        self.single_action_space = spaces.Box(-1.0, 1.0, (self.fleet.n_action,), np.float32)
        self.single_observation_space = spaces.Box(
            self.fleet.obs_low, self.fleet.obs_high, dtype=np.float32
        )
        self.action_space = batch_space(self.single_action_space, n)
        self.observation_space = batch_space(self.single_observation_space, n)
        self._autoreset = np.zeros(n, dtype=bool)
        self._rngs = [seeding.np_random(None)[0] for _ in range(n)]
        self.fleet.rngs = self._rngs
        self._has_reset = False

    @property
    def fault_interface(self):
        """The batch's :class:`~spaceplane_env.envs.fault_interface.FaultInterface`."""
        return self.fleet.fi

    @property
    def traces(self):
        return self.fleet.traces

    def _reset_rows(self, rows: np.ndarray) -> None:
        """New episodes for sub-envs ``rows``: the fleet's reset, then each row's fault
        scenario (drawn from its own generator after the fleet's draws, as a single env)."""
        fl = self.fleet
        rngs = [self._rngs[k] for k in rows.tolist()]
        fl.reset_rows(rows, rngs)
        for k, rng in zip(rows.tolist(), rngs, strict=True):
            if self._suite is not None:
                j = self._suite.draw(rng)
                self.scenario_index[k] = j
                fl.schedule_faults(k, self._suite.scenarios[j])
            elif self._scenarios is not None:
                fl.schedule_faults(k, self._scenarios[k])

    def reset(self, *, seed: int | Sequence[int] | None = None, options: dict | None = None):
        seeds, mask = reset_arguments(seed, options, self.num_envs)
        rows = np.flatnonzero(mask)
        if seed is not None or not self._has_reset:
            for k in rows.tolist():
                if seeds[k] is not None or not self._has_reset:
                    self._rngs[k] = seeding.np_random(seeds[k])[0]
        self._reset_rows(rows)
        self.fleet.rngs = self._rngs
        self._autoreset[mask] = False
        self._has_reset = True
        return self.fleet.obs.copy(), {}

    def step(self, actions):
        if not self._has_reset:
            raise RuntimeError("call reset() before step()")
        fl = self.fleet
        ar = self._autoreset
        a = actions if isinstance(actions, np.ndarray) else np.asarray(actions)
        if a.dtype != np.float32 and a.dtype != np.float64:
            a = a.astype(np.float64)
        a = np.ascontiguousarray(a)
        # the actions are checked before the autoresets run: a rejected step must change
        # nothing (the resets draw from the rows' generators)
        shape = (self.num_envs, fl.n_action)
        if a.shape != shape and a.size != fl.n * fl.n_action:
            raise ValueError(f"actions must have shape {shape}, got {a.shape}")
        a2 = a.reshape(shape)
        active = ~ar if ar.any() else None
        fl.check_actions(a2, active)
        if active is not None:
            self._reset_rows(np.flatnonzero(ar))
        fl.step(a2, active, checked=True)
        terminated = fl.lost.copy()
        # As Gymnasium's TimeLimit: truncated at the horizon even on the step that terminates.
        truncated = fl.steps >= self.max_episode_steps
        if active is not None:
            terminated[ar] = False
            truncated[ar] = False
        self._autoreset = terminated | truncated
        return fl.obs.copy(), fl.reward.copy(), terminated, truncated, {}

    def close_extras(self, **kwargs):
        pass


class TVCAttitudeV1VectorEnv(TVCAttitudeVectorEnv):
    """``num_envs`` copies of :class:`~spaceplane_env.envs.TVCAttitudeV1Env` in one batch (the
    arguments, autoreset and equality with the single env as for
    :class:`TVCAttitudeVectorEnv`; ``action_mode`` also takes ``"gimbal_cutoff"``)."""

    version = 1
