"""The classic controllers as stable-baselines3-style policies of the TVC attitude env.

``IndiPolicy.from_env(env)`` (and :class:`NdiPolicy`, :class:`NdiTssPolicy`,
:class:`LqrPolicy`, :class:`MfLqrPolicy`) builds the controller of :mod:`baselines.controllers`
from the *nominal* configuration at the env's design point (never the faulted plant) and offers
SB3's ``predict(obs, state=None, episode_start=None, deterministic=True) -> (action, state)``,
so classic and learned policies share ``stable_baselines3.common.evaluation.evaluate_policy``.

The policy reads only the observation (sensor outputs, commands, flight condition; layout in
:class:`spaceplane_env.envs.TVCAttitudeEnv`), so it works under any wrapper. With a batch of
observations (a VecEnv) it keeps one controller per sub-env; ``episode_start`` (as SB3 passes
it) resets the controller of each sub-env that starts an episode; call :meth:`reset` when
driving it by hand. In ``action_mode="gimbal"`` the moment fractions go through the nominal
allocator of the env's assignment and come out as normalised gimbal commands.

A Mach range env is handled by building (and caching) the nominal model at the Mach number the
observation reports.
"""

from __future__ import annotations

import numpy as np

from spaceplane_env.envs import layout as EL

__all__ = [
    "ClassicPolicy",
    "IndiPolicy",
    "LqrPolicy",
    "MfLqrPolicy",
    "NdiPolicy",
    "NdiTssPolicy",
    "POLICIES",
    "make_policy",
]


# Nominal models and designed controllers, shared by every policy of the process (never mutated:
# each sub-env works on its own shallow copy).
_MODELS: dict[tuple, object] = {}
_PROTOTYPES: dict[tuple, object] = {}


class ClassicPolicy:
    """A classic controller behind SB3's ``predict``; see the module docstring."""

    controller_name = ""

    def __init__(
        self,
        action_mode: str = "moment_fractions",
        allocation: str = "thesis",
        slosh: bool = False,
        plant_config=None,
        controller_config: dict | None = None,
        controller: str | None = None,
    ):
        from spaceplane_env.envs.core import ACTION_MODES, ALLOCATIONS

        name = controller or self.controller_name
        from baselines.simulate import CONTROLLERS

        if name not in CONTROLLERS:
            raise ValueError(f"controller must be one of {CONTROLLERS}, got {name!r}")
        if action_mode not in ACTION_MODES:
            raise ValueError(f"action_mode must be one of {ACTION_MODES}, got {action_mode!r}")
        if allocation not in ALLOCATIONS:
            raise ValueError(f"allocation must be one of {ALLOCATIONS}, got {allocation!r}")
        self.name = name
        self.action_mode = action_mode
        self.allocation = allocation
        self.slosh = bool(slosh)
        self.plant_config = plant_config
        self.controller_config = controller_config
        self._protos: dict[float, object] = {}
        self._ctrl: list = []
        self._alloc: list = []
        self._mach: list[float] = []

    @classmethod
    def from_env(cls, env, controller: str | None = None, **kwargs) -> ClassicPolicy:
        """The policy for ``env`` (any wrapper stack over the TVC attitude env, or its vector
        env): same action mode, allocation, slosh setting and plant configuration."""
        base = env.unwrapped
        fleet = getattr(base, "fleet", None)
        if fleet is None:
            raise ValueError(f"from_env needs a spaceplane_env TVCAttitude env, got {base!r}")
        pol = cls(
            action_mode=fleet.action_mode,
            allocation=fleet.allocation,
            slosh=fleet.slosh,
            plant_config=fleet.cfg["plant_config"],
            controller=controller,
            **kwargs,
        )
        # Warm the model cache with the nominal vehicle(s) of the env's design point(s).
        for lo, _hi in fleet.mach_ranges[:1]:
            pol._model(lo)
        return pol

    # ------------------------------------------------------------------ models
    def _model(self, mach: float):
        key = (round(float(mach), 6), self.allocation, self.slosh, str(self.plant_config))
        model = _MODELS.get(key)
        if model is None:
            from baselines.model import NominalModel
            from spaceplane_env.dynamics.plant import Plant

            plant = Plant.from_config(key[0], self.plant_config, slosh=self.slosh)
            model = NominalModel(plant, allocation=self.allocation)
            _MODELS[key] = model
        return model

    def _controller(self, i: int, mach: float):
        import copy

        from baselines.simulate import make_controller

        while len(self._ctrl) <= i:
            self._ctrl.append(None)
            self._alloc.append(None)
            self._mach.append(float("nan"))
        key = round(float(mach), 6)
        if self._ctrl[i] is None or self._mach[i] != key:
            model = self._model(key)
            ck = (self.name, key, self.allocation, self.slosh, str(self.plant_config))
            shareable = self.controller_config is None
            proto = _PROTOTYPES.get(ck) if shareable else self._protos.get(key)
            if proto is None:
                # Gain design (e.g. the LQR's Riccati search) runs once per design point; each
                # sub-env gets its own shallow copy with fresh memory.
                proto = make_controller(self.name, model, self.controller_config)
                if shareable:
                    _PROTOTYPES[ck] = proto
                else:
                    self._protos[key] = proto
            ctrl = copy.copy(proto)
            ctrl.reset()
            self._ctrl[i] = ctrl
            self._alloc[i] = model.make_allocator() if self.action_mode == "gimbal" else None
            self._mach[i] = key
        return self._ctrl[i]

    def reset(self, index: int | None = None) -> None:
        """Forget the controllers' memory (all sub-envs, or sub-env ``index``)."""
        for i, c in enumerate(self._ctrl):
            if c is not None and (index is None or i == index):
                c.reset()
                if self._alloc[i] is not None:
                    self._alloc[i].reset()

    # ------------------------------------------------------------------ SB3 interface
    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        """Actions for ``observation`` (n_obs,) or (n_envs, n_obs); returns (actions, state).

        ``state`` is passed through (the controllers keep their own memory per sub-env);
        ``deterministic`` is accepted for SB3 compatibility (the controllers are deterministic).
        """
        obs = np.asarray(observation, dtype=np.float64)
        single = obs.ndim == 1
        batch = obs[None] if single else obs
        if batch.ndim != 2 or batch.shape[1] < EL.N_OBS_BASE:
            raise ValueError(f"observation must be (n_obs,) or (n_envs, n_obs), got {obs.shape}")
        if not np.all(np.isfinite(batch)):
            raise ValueError("observation contains non-finite values")
        n_act = 3 if self.action_mode == "moment_fractions" else 7
        starts = (
            np.zeros(len(batch), dtype=bool)
            if episode_start is None
            else np.broadcast_to(np.asarray(episode_start, dtype=bool), (len(batch),))
        )
        actions = np.zeros((len(batch), n_act), dtype=np.float32)
        for i, o in enumerate(batch):
            ctrl = self._controller(i, o[EL.O_MACH])
            if starts[i]:
                ctrl.reset()
                if self._alloc[i] is not None:
                    self._alloc[i].reset()
            meas = o[EL.O_ANGLES : EL.O_OMEGA_DOT + 3]
            eta = ctrl.command(meas, o[EL.O_CMD : EL.O_CMD + 3])
            if self.action_mode == "moment_fractions":
                actions[i] = eta
            else:
                alloc = self._alloc[i]
                u = alloc(eta)
                g = alloc.geometry
                lim = np.empty(7)
                lim[0:6:2], lim[1:6:2], lim[6] = g.eps_max_rad, g.psi_max_rad, g.rcs_max_nm
                actions[i] = np.clip(u / lim, -1.0, 1.0)
        return (actions[0] if single else actions), state

    def __call__(self, observation):
        return self.predict(observation)[0]


class IndiPolicy(ClassicPolicy):
    """Incremental NDI (thesis 6.3), the thesis's controller of choice."""

    controller_name = "indi"


class NdiPolicy(ClassicPolicy):
    """Basic NDI (thesis 6.1)."""

    controller_name = "ndi"


class NdiTssPolicy(ClassicPolicy):
    """NDI with time-scale separation (thesis 6.2)."""

    controller_name = "ndi-tss"


class LqrPolicy(ClassicPolicy):
    """LQR in control moments (App. D.3)."""

    controller_name = "lqr"


class MfLqrPolicy(ClassicPolicy):
    """Moment-fraction LQR (App. D.4)."""

    controller_name = "mf-lqr"


#: Policy class by controller name (the names of the CLI and the configs).
POLICIES = {
    c.controller_name: c for c in (IndiPolicy, NdiPolicy, NdiTssPolicy, LqrPolicy, MfLqrPolicy)
}


def make_policy(name: str, env) -> ClassicPolicy:
    """``make_policy("indi", env)`` == ``IndiPolicy.from_env(env)``; names as in the CLI."""
    if name not in POLICIES:
        raise ValueError(f"policy must be one of {sorted(POLICIES)}, got {name!r}")
    return POLICIES[name].from_env(env)
