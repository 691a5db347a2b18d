"""What ``spaceplane evaluate`` and ``spaceplane replay`` share: their episode options, and the
one episode runner behind both (the registered env through
:func:`spaceplane_env.envs.episodes.run_episode`), so the same arguments fly the same episode
and report the same metrics.
"""

from __future__ import annotations

import argparse
import json
import math
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from spaceplane_env.envs.episodes import run_episode
from spaceplane_env.faults import FAULT_FORMS, parse_fault_text
from spaceplane_env.mission import MACH_MAX, MACH_MIN

CONTROLLERS = ("indi", "ndi", "ndi-tss", "lqr", "mf-lqr", "aindi", "lqi", "mf-lqi", "indi-ft")
#: Where a controller's fault information comes from (:data:`baselines.fdi.FDI_MODES`).
FDI_MODES = ("none", "onboard", "oracle")
#: Control step of the env [s] (durations are whole steps of it).
CONTROL_DT_S = 0.04


def add_episode_arguments(p: argparse.ArgumentParser, *, task_default: str | None) -> None:
    """The options of one episode, the same for every command that flies one."""
    who = p.add_mutually_exclusive_group()
    who.add_argument("--controller", choices=CONTROLLERS, help="classic controller (default indi)")
    who.add_argument("--model", help="trained model: a train.train run directory or an SB3 zip")
    p.add_argument("--algo", default="auto", help="SB3 algorithm of --model (default: from zip)")
    p.add_argument("--mach", type=float, default=15.0, help="design Mach number, 5-20 (15)")
    p.add_argument(
        "--task",
        "--command",
        dest="task",
        default=task_default,
        help="command: alpha=DEG, beta=DEG or sigma=DEG (a step at t = 0), or random",
    )
    p.add_argument(
        "--fault",
        action="append",
        metavar="SPEC",
        help="fault, repeatable: " + " | ".join(FAULT_FORMS) + ", @T for the onset, or JSON",
    )
    p.add_argument(
        "--allocation",
        choices=("thesis", "roll-tvc"),
        help="actuator assignment (default: a trained model's own, else thesis)",
    )
    p.add_argument(
        "--fdi",
        choices=FDI_MODES,
        default=None,
        help="fault information: none (default), onboard (detections from TVCAttitude-v1's "
        "sensors, engine cutoff) or oracle (the env tells the allocator)",
    )
    p.add_argument(
        "--fault-aware",
        action="store_true",
        help="the same as --fdi oracle (tell the allocator which engines are out or stuck)",
    )
    p.add_argument(
        "--env-version",
        type=int,
        choices=(0, 1),
        default=None,
        help="TVCAttitude-v0 (exact angular acceleration; default) or v1 (the vehicle's own "
        "sensors); --fdi onboard and indi-ft fly v1",
    )
    p.add_argument(
        "--no-shutdown",
        action="store_true",
        help="fault-aware without shutting down a stuck engine the others cannot balance",
    )
    p.add_argument(
        "--noise",
        type=float,
        default=0.0,
        help="angular-acceleration sensor noise, standard deviation [deg/s^2] (0)",
    )
    p.add_argument("--duration", type=float, default=10.0, help="episode length [s] (10)")
    p.add_argument("--seed", type=int, default=0, help="reset seed (0)")
    p.add_argument("--slosh", action="store_true", help="propellant slosh on")
    p.add_argument("--json", action="store_true", help="print one JSON object")


@dataclass
class Episode:
    """One flown episode: its trace, last ``info``, return, steps, the policy's name, the
    faults as specs and the actuator assignment it flew with."""

    trace: Any
    info: dict
    total_reward: float
    n_steps: int
    name: str
    faults: list
    allocation: str
    fdi: str = "none"
    version: int = 0
    detections: list | None = None


def json_safe(obj):
    """A JSON-friendly copy of ``obj`` (what both commands print): numpy arrays and scalars as
    lists and numbers, dataclasses as dicts, a non-finite number as None."""
    if isinstance(obj, dict):
        return {str(k): json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [json_safe(v) for v in obj]
    if hasattr(obj, "tolist"):
        return json_safe(obj.tolist())
    if hasattr(obj, "__dataclass_fields__"):
        return {k: json_safe(getattr(obj, k)) for k in obj.__dataclass_fields__}
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def fly(args: argparse.Namespace, progress: bool = False) -> Episode:
    """Fly the episode that ``args`` (the options of :func:`add_episode_arguments`) name."""
    if not (MACH_MIN <= args.mach <= MACH_MAX):
        raise ValueError(f"mach must be in [{MACH_MIN:g}, {MACH_MAX:g}], got {args.mach}")
    if args.seed < 0:
        raise ValueError(f"--seed must be an integer >= 0, got {args.seed}")
    if not (math.isfinite(args.noise) and args.noise >= 0.0):
        raise ValueError(f"noise must be >= 0 deg/s^2, got {args.noise}")
    if not (math.isfinite(args.duration) and CONTROL_DT_S <= args.duration <= 600.0):
        raise ValueError(f"--duration must be in [0.04, 600] s, got {args.duration}")
    faults = [parse_fault_text(f) for f in (args.fault or [])]
    fdi, version, controller, policy_kw = fault_information(args)
    if args.noise > 0.0:
        faults.append(
            {"type": "sensor_noise", "signal": "angular_acceleration", "std": float(args.noise)}
        )
    overrides: dict = {}
    if args.model is not None:
        # the model first: the env must be built with the action mode it was trained on
        policy, overrides = load_trained(args.model, args.algo)
    if args.allocation is not None:
        overrides["allocation"] = args.allocation
    if fdi == "oracle":
        overrides.update(fault_aware=True, fault_shutdown=not args.no_shutdown)
    elif fdi == "onboard":
        overrides.update(action_mode="gimbal_cutoff")
        overrides.setdefault("allocation", policy_kw.get("allocation", "thesis"))
    env = make_env(
        args.mach,
        args.task,
        faults,
        args.duration,
        args.slosh,
        overrides=overrides,
        version=version,
    )
    try:
        if args.model is None:
            policy = make_policy(controller, None, env, args.algo, **policy_kw)
        trace, info, total, n = run_episode(env, policy, seed=args.seed, progress=progress)
    finally:
        env.close()
    name = (args.controller or "indi") if args.model is None else Path(args.model).stem
    ep = Episode(trace, info, total, n, name, faults, env.unwrapped.fleet.allocation)
    ep.fdi, ep.version = fdi, version
    if fdi == "onboard":
        ep.detections = policy.detections(0)
    return ep


def fault_information(args: argparse.Namespace) -> tuple[str, int, str, dict]:
    """``(fdi, env version, controller, policy kwargs)`` of the options: ``--fault-aware`` is
    ``--fdi oracle``; a policy name resolves as everywhere (``baselines.fdi.resolve_policy``:
    ``indi-ft`` is INDI with onboard detection, roll-capable unless ``--allocation`` says
    otherwise); onboard detection flies TVCAttitude-v1 (its sensors) in ``gimbal_cutoff``."""
    from baselines.fdi import resolve_policy

    fdi = getattr(args, "fdi", None)
    if args.fault_aware:
        if fdi not in (None, "oracle"):
            raise ValueError(f"--fault-aware is --fdi oracle; it contradicts --fdi {fdi}")
        fdi = "oracle"
    controller, allocation, fdi = resolve_policy(args.controller or "indi", args.allocation, fdi)
    version = getattr(args, "env_version", None)
    kw: dict = {}
    if fdi == "onboard":
        if args.model is not None:
            raise ValueError("--fdi onboard is a classic controller's; a trained model has its own")
        if version == 0:
            raise ValueError(
                "--fdi onboard detects faults from TVCAttitude-v1's sensors: not --env-version 0"
            )
        version = 1
        kw = {"fdi": "onboard", "allocation": allocation or "thesis"}
        kw["fdi_shutdown"] = not args.no_shutdown
    trained = _trained_env_version(args.model) if args.model is not None else None
    if trained is not None:
        # a trained run flies the env version it was trained on unless told otherwise
        if version is not None and version != trained:
            raise ValueError(
                f"--model {args.model!r} was trained on TVCAttitude-v{trained}: not "
                f"--env-version {version}"
            )
        version = trained
    return fdi, 0 if version is None else version, controller, kw


def _trained_env_version(model: str) -> int | None:
    """The env version a ``train.train`` run (its directory, or a zip beside its
    ``config.yaml``) was trained on; None for a bare zip."""
    import yaml

    p = Path(model)
    cfg = (p if p.is_dir() else p.parent) / "config.yaml"
    if not cfg.is_file():
        return None
    env_id = str((yaml.safe_load(cfg.read_text()) or {}).get("env_id", ""))
    return 1 if env_id.endswith("-v1") else 0 if env_id.endswith("-v0") else None


def make_env(
    mach: float,
    task: str | None,
    faults: list | None,
    duration_s: float | None,
    slosh: bool,
    render_mode: str | None = None,
    overrides: dict | None = None,
    version: int = 0,
):
    """The registered env, TVCAttitude-v``version`` (TimeLimit and metrics horizon set from
    ``duration_s``), with a fault scenario; ``overrides`` are further env arguments
    (allocation, fault_aware, and a trained model's action mode)."""
    import gymnasium as gym

    import spaceplane_env.envs  # noqa: F401  (registers the env)
    from spaceplane_env.envs import ENV_ID, ENV_ID_V1

    kwargs: dict[str, Any] = {"mach": mach, "slosh": slosh, "record_trace": True}
    if task:
        kwargs["task"] = task
    if render_mode:
        kwargs["render_mode"] = render_mode
    kwargs.update(overrides or {})
    if duration_s is not None:
        if not (math.isfinite(duration_s) and duration_s > 0):
            raise ValueError(f"--duration must be a positive number of seconds, got {duration_s}")
        kwargs["max_episode_steps"] = max(1, round(duration_s / CONTROL_DT_S))
        kwargs["horizon_steps"] = kwargs["max_episode_steps"]
    env = gym.make(ENV_ID_V1 if version == 1 else ENV_ID, **kwargs)
    if faults:
        from spaceplane_env.wrappers import FaultScenario

        env = FaultScenario(env, faults=faults)
    return env


def make_policy(controller: str | None, model: str | None, env, algo: str = "auto", **kwargs):
    """A policy with SB3's ``predict``: a classic controller from ``baselines.policies``
    (built from the nominal configuration; ``kwargs`` such as ``fdi`` go to it) or a trained
    SB3 model loaded from a ``.zip``."""
    if model:
        return load_trained(model, algo)[0]
    from baselines.policies import make_policy as classic

    if controller not in CONTROLLERS:
        raise ValueError(f"--controller must be one of {CONTROLLERS}, got {controller!r}")
    return classic(controller, env, **kwargs)


def load_trained(path: str, algo: str = "auto"):
    """A trained model as a policy. A run of ``train.train`` (its directory, or a zip with the
    run's ``config.yaml`` beside it) goes through :class:`train.evaluate.LearnedPolicy`: the
    saved observation normalisation, a residual base and the env settings it was trained
    with all apply, as in the held-out evaluation. A bare zip is loaded as it is, with a
    ``vecnormalize.pkl`` beside it applied to the observations. Returns ``(policy, env
    overrides)``."""
    p = Path(path)
    if p.is_dir() or (p.is_file() and (p.parent / "config.yaml").is_file()):
        from train.evaluate import LearnedPolicy

        pol = LearnedPolicy(p)
        trained = str(pol.name).split(":")[0]
        if algo != "auto" and algo.lower() != trained:
            raise ValueError(f"--algo {algo!r}: the run {path!r} was trained with {trained}")
        return pol, dict(pol.env_overrides)
    model = load_sb3_model(path, algo)
    vn = p.parent / "vecnormalize.pkl"
    if vn.is_file():
        return _Normalized(model, vn), {}
    return model, {}


class _Normalized:
    """``model.predict`` on observations normalised with saved VecNormalize statistics."""

    def __init__(self, model, vn_path: Path):
        from train.evaluate import ObsNormalizer

        self.model = model
        self.normalize = ObsNormalizer(vn_path)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = self.normalize(np.asarray(observation, dtype=np.float32))
        return self.model.predict(obs, state, episode_start, deterministic)


def load_sb3_model(path: str, algo: str = "auto"):
    """Load a stable-baselines3 model; ``algo="auto"`` reads the algorithm from the zip."""
    p = Path(path)
    if not p.is_file():
        raise ValueError(f"--model {path!r}: no such file")
    import stable_baselines3 as sb3

    algos = {
        name.lower(): getattr(sb3, name) for name in ("PPO", "SAC", "TD3", "A2C", "DDPG", "DQN")
    }
    if algo == "auto":
        try:
            with zipfile.ZipFile(p) as z:
                data = json.loads(z.read("data"))
        except (KeyError, ValueError, zipfile.BadZipFile) as exc:
            raise ValueError(f"--model {path!r}: not a stable-baselines3 zip ({exc})") from None
        algo = _guess_algo(data)
        if algo is None:
            raise ValueError(f"--model {path!r}: cannot tell the algorithm; pass --algo")
    if algo.lower() not in algos:
        raise ValueError(f"--algo must be one of {sorted(algos)} or auto, got {algo!r}")
    return algos[algo.lower()].load(p, device="cpu")


def _guess_algo(data: dict) -> str | None:
    """The SB3 algorithm of a saved model, from its policy module or its hyperparameters."""
    module = str((data.get("policy_class") or {}).get("__module__", ""))
    for name in ("sac", "td3", "dqn", "ddpg"):
        if f".{name}." in module:
            return name
    if "clip_range" in data:
        return "ppo"
    if "gae_lambda" in data:
        return "a2c"
    if "target_policy_noise" in data:
        return "td3" if data.get("policy_delay", 2) != 1 else "ddpg"
    if "ent_coef" in data and "buffer_size" in data:
        return "sac"
    return None
