"""Hyperparameter files (``configs/train/ALGO.yaml``), keyed by env id as in rl-baselines3-zoo.

A file maps env ids to a flat mapping. The keys in :data:`META_KEYS` are read by
:mod:`train.train` (how long, which envs, normalisation, evaluation); every other key is passed
to the SB3 algorithm's constructor, with ``policy_kwargs.activation_fn`` given by name
("relu", "tanh", "elu", "leaky_relu") and ``action_noise`` as ``{type: normal, sigma: 0.1}``.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import yaml

ALGOS = ("ppo", "sac", "td3")

#: Keys of a hyperparameter entry that are not SB3 constructor arguments, with defaults.
META_DEFAULTS: dict[str, Any] = {
    "n_timesteps": 100000,
    "policy": "MlpPolicy",
    "n_envs": 1,
    # "batched": the sub-envs in one compiled step (spaceplane_env.sb3, train.vec); "dummy":
    # SB3's DummyVecEnv of single envs (train.envs.make_vec_env)
    "vec_env": "batched",
    "normalize": {"norm_obs": True, "norm_reward": False, "clip_obs": 10.0},
    "env_kwargs": {},
    "train_faults": "training",
    # The EvalCallback's suite picks best_model.zip: never the held-out suite (check_eval_suite).
    "eval_faults": "validation",
    # best_model.zip by: "success" (train.callbacks.GridValidation: success rate over every
    # eval_faults scenario x eval_grid_mach x eval_grid_seeds; ties broken by fewer losses of
    # control, then lower integrated angle error) or "return" (SB3's EvalCallback: best mean
    # return over n_eval_episodes episodes, Mach drawn in eval_mach).
    "eval_selection": "success",
    "eval_grid_mach": [5.0, 10.0, 15.0, 20.0],
    "eval_grid_seeds": [0],
    "eval_mach": [5.0, 20.0],
    "eval_freq": 10000,
    "n_eval_episodes": 16,
    "torch_threads": 1,
    "action_noise": None,
    # {base: indi, scale: 0.5}: learn a correction of a classic controller (train.envs).
    "residual": None,
    # {weight: 0.1, after_s: 4.0, ...}: training-reward terms for the envelope's thresholds
    # (train.envs.EnvelopeShaping); evaluation and checkpoint selection never see them.
    "shaping": None,
    # k >= 2: the agent sees its last k observations side by side (SB3's VecFrameStack, oldest
    # first; train.terms.ObsHistory at evaluation), so that it can infer from the response what
    # one observation does not show (a fault, the noise on a sensor).
    "frame_stack": None,
}
META_KEYS = tuple(META_DEFAULTS)

_ACTIVATIONS = ("relu", "tanh", "elu", "leaky_relu")


def algo_class(algo: str):
    """The SB3 class of ``algo`` ("ppo", "sac", "td3")."""
    from stable_baselines3 import PPO, SAC, TD3

    classes = {"ppo": PPO, "sac": SAC, "td3": TD3}
    if algo not in classes:
        raise ValueError(f"algo must be one of {ALGOS}, got {algo!r}")
    return classes[algo]


def load_hyperparams(path: str | Path, env_id: str) -> dict[str, Any]:
    """The entry for ``env_id`` of a hyperparameter file, merged over :data:`META_DEFAULTS`."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"config file {path} does not exist")
    data = yaml.safe_load(path.read_text()) or {}
    if env_id not in data:
        raise ValueError(f"config {path} has no entry for env id {env_id!r}; has {sorted(data)}")
    entry = data[env_id] or {}
    for key, value in entry.items():
        if isinstance(value, str) and _looks_like_number(value):
            raise ValueError(
                f"{path}: {env_id}.{key} = {value!r} is read as a string; write floats as 1.0e-3"
            )
    out = copy.deepcopy(META_DEFAULTS)
    out.update(copy.deepcopy(entry))
    return out


#: The suite the results are scored on (train.evaluate's default); no checkpoint is chosen on it.
HELDOUT_SUITE = "heldout"
#: the held-out suites of every env version (none may select a checkpoint)
HELDOUT_SUITES = (HELDOUT_SUITE, "v1_heldout")


def check_eval_suite(eval_faults: str | None) -> None:
    """Raise ValueError if ``eval_faults`` (the EvalCallback's suite, a name of
    ``configs/faults/`` or a YAML path) is the held-out suite: by name, by file, or by the same
    scenarios under another name. ``None``/"none" (no evaluation) passes."""
    if eval_faults in (None, "none"):
        return
    from spaceplane_env.faults import load_suite

    cand = load_suite(eval_faults)
    for name in HELDOUT_SUITES:
        held = load_suite(name)
        if cand.name == held.name or cand.scenarios == held.scenarios:
            raise ValueError(
                f"eval_faults={eval_faults!r} is the held-out suite {name!r}, on which the "
                "results are scored; choosing best_model.zip on it leaks the test set into the "
                "selection. Use eval_faults: validation or v1_validation (configs/faults/) or "
                "'none'"
            )


EVAL_SELECTIONS = ("success", "return")


def check_eval_selection(selection: str) -> None:
    """Raise ValueError unless ``selection`` is one of :data:`EVAL_SELECTIONS`."""
    if selection not in EVAL_SELECTIONS:
        raise ValueError(f"eval_selection must be one of {EVAL_SELECTIONS}, got {selection!r}")


def _looks_like_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def split_hyperparams(hp: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """``(meta, algo_kwargs)``: train.train's keys and the SB3 constructor's."""
    meta = {k: hp[k] for k in META_KEYS if k in hp}
    kwargs = {k: v for k, v in hp.items() if k not in META_KEYS}
    return meta, kwargs


def build_algo_kwargs(kwargs: dict[str, Any], action_noise: Any, n_actions: int) -> dict:
    """SB3 constructor arguments: resolve ``activation_fn`` names and the action noise."""
    import numpy as np
    import torch

    out = copy.deepcopy(kwargs)
    pk = out.get("policy_kwargs")
    if pk is not None and "activation_fn" in pk:
        name = pk["activation_fn"]
        if name not in _ACTIVATIONS:
            raise ValueError(
                f"policy_kwargs.activation_fn must be one of {_ACTIVATIONS}, got {name!r}"
            )
        pk["activation_fn"] = {
            "relu": torch.nn.ReLU,
            "tanh": torch.nn.Tanh,
            "elu": torch.nn.ELU,
            "leaky_relu": torch.nn.LeakyReLU,
        }[name]
    if action_noise is not None:
        from stable_baselines3.common.noise import NormalActionNoise

        if not isinstance(action_noise, dict) or action_noise.get("type") != "normal":
            raise ValueError(
                f"action_noise must be {{type: normal, sigma: S}}, got {action_noise!r}"
            )
        sigma = float(action_noise.get("sigma", 0.1))
        if not sigma > 0.0:
            raise ValueError(f"action_noise.sigma must be > 0, got {sigma}")
        out["action_noise"] = NormalActionNoise(np.zeros(n_actions), sigma * np.ones(n_actions))
    return out
