"""``spaceplane replay``: run one episode with a policy and write it to a Rerun recording.

Examples::

    spaceplane replay --controller indi --mach 15 --fault stuck:1:4:4 --rrd out.rrd
    spaceplane replay --model runs/sac/model.zip --mach 12 --task beta=1 --rrd sac.rrd --png sac.png
    spaceplane replay --controller indi --fault out:2@1.5 --duration 30 --json

Faults (``--fault``, repeatable) in the one grammar of :mod:`spaceplane_env.faults`, as every
command takes them (angles in deg, times in s; ``@T`` sets the onset; engines 1 upper, 2, 3
lower):

    out:E                   engine E delivers no thrust
    stuck:E:EPS:PSI         engine E's nozzle stuck at (EPS, PSI)
    thrust:SCALE[:E]        thrust multiplied by SCALE (all engines, or engine E)
    fluct:AMP:PERIOD[:E]    thrust fluctuation, amplitude (fraction) and period [s]
    gimbal:RATE_DPS:LAG_S   gimbal rate limit [deg/s] and first-order lag [s]
    noise:SIGNAL:STD        sensor noise (SIGNAL: rates | angular_acceleration)
    bias:SIGNAL:BX,BY,BZ    sensor bias
    delay:SIGNAL:DELAY_S    sensor delay

or a JSON fault spec.
"""

from __future__ import annotations

import argparse
import json
import math
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from spaceplane_env.envs.episodes import run_episode
from spaceplane_env.faults import parse_fault_text

CONTROLLERS = ("indi", "ndi", "ndi-tss", "lqr", "mf-lqr")


def make_env(
    mach: float,
    task: str | None,
    faults: list[dict] | None,
    duration_s: float | None,
    slosh: bool,
    render_mode: str | None = None,
    overrides: dict | None = None,
):
    """The registered env (TimeLimit set from ``duration_s``), with a fault scenario;
    ``overrides`` (action mode, allocation) come from a trained model's configuration."""
    import gymnasium as gym

    import spaceplane_env.envs  # noqa: F401  (registers the env)
    from spaceplane_env.envs import ENV_ID

    kwargs: dict[str, Any] = {"mach": mach, "slosh": slosh, "record_trace": True}
    if task:
        kwargs["task"] = task
    if render_mode:
        kwargs["render_mode"] = render_mode
    kwargs.update(overrides or {})
    if duration_s is not None:
        if not (math.isfinite(duration_s) and duration_s > 0):
            raise ValueError(f"--duration must be a positive number of seconds, got {duration_s}")
        kwargs["max_episode_steps"] = max(1, round(duration_s / 0.04))
    env = gym.make(ENV_ID, **kwargs)
    if faults:
        from spaceplane_env.wrappers import FaultScenario

        env = FaultScenario(env, faults=faults)
    return env


def make_policy(controller: str | None, model: str | None, env, algo: str = "auto"):
    """A policy with SB3's ``predict``: a classic controller from ``baselines.policies``
    (built from the nominal configuration) or a trained SB3 model loaded from a ``.zip``."""
    if model:
        return load_trained(model, algo)[0]
    import baselines.policies as policies

    if controller not in CONTROLLERS:
        raise ValueError(f"--controller must be one of {CONTROLLERS}, got {controller!r}")
    if hasattr(policies, "make_policy"):
        return policies.make_policy(controller, env)
    class_name = {
        "indi": "IndiPolicy",
        "ndi": "NdiPolicy",
        "ndi-tss": "NdiTssPolicy",
        "lqr": "LqrPolicy",
        "mf-lqr": "MfLqrPolicy",
    }[controller]
    return getattr(policies, class_name).from_env(env)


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


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if hasattr(obj, "tolist"):
        return obj.tolist()
    if hasattr(obj, "__dataclass_fields__"):
        return {k: _jsonable(getattr(obj, k)) for k in obj.__dataclass_fields__}
    if isinstance(obj, float) and not math.isfinite(obj):
        return None if math.isnan(obj) else ("inf" if obj > 0 else "-inf")
    return obj


def run(args: argparse.Namespace) -> int:
    faults = [parse_fault_text(f) for f in (args.fault or [])]
    if args.model is None and args.controller is None:
        args.controller = "indi"
    overrides: dict = {}
    if args.model is not None:
        # the model first: the env must be built with the action mode it was trained on
        policy, overrides = load_trained(args.model, args.algo)
    env = make_env(args.mach, args.task, faults, args.duration, args.slosh, overrides=overrides)
    try:
        if args.model is None:
            policy = make_policy(args.controller, None, env, args.algo)
        trace, info, total, n = run_episode(env, policy, seed=args.seed, progress=True)
    finally:
        env.close()
    name = args.controller if args.model is None else Path(args.model).stem
    trace.metadata.update(
        {
            "controller": name,
            "seed": args.seed,
            "faults": faults,
            "task": args.task or "default",
            "name": f"{name} M{args.mach:g}" + (" " + " ".join(args.fault) if args.fault else ""),
        }
    )
    summary: dict[str, Any] = {
        "controller": name,
        "mach": args.mach,
        "seed": args.seed,
        "faults": faults,
        "steps": n,
        "duration_s": float(trace.t_s[-1]) if len(trace) else 0.0,
        "return": total,
        "terminated": bool(info.get("lost_control", False)),
        "metrics": _jsonable(info.get("metrics")),
    }
    if args.rrd:
        from spaceplane_env.viz.rerun_adapter import write_rrd

        summary["rrd"] = str(write_rrd(trace, args.rrd, slosh_exaggeration=args.slosh_exaggeration))
    if args.png:
        from spaceplane_env.viz.plots import plot_step_response

        png = Path(args.png)
        if png.suffix.lower() != ".png":
            # matplotlib would append .png itself; report the file that is written
            png = png.with_name(png.name + ".png")
        args.png = str(png)
        plot_step_response(
            trace,
            labels=[f"{name} M{args.mach:g}"],
            path=args.png,
            title=summary.get("name") or trace.metadata["name"],
        )
        summary["png"] = str(args.png)
    if args.json:
        print(json.dumps(_jsonable(summary), indent=2))
    else:
        print(
            f"{name} at Mach {args.mach:g}: {n} steps ({summary['duration_s']:.2f} s), "
            f"return {total:.3f}" + (" - lost control" if summary["terminated"] else "")
        )
        if summary["metrics"]:
            print(json.dumps(summary["metrics"], indent=2))
        for key in ("rrd", "png"):
            if key in summary:
                print(f"wrote {summary[key]}")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "replay",
        help="run one episode with a policy and record it (Rerun .rrd, PNG plot)",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    who = p.add_mutually_exclusive_group()
    who.add_argument("--controller", choices=CONTROLLERS, help="classic controller (default indi)")
    who.add_argument("--model", help="trained stable-baselines3 model (.zip)")
    p.add_argument("--algo", default="auto", help="SB3 algorithm of --model (default: from zip)")
    p.add_argument("--mach", type=float, default=15.0, help="design Mach number, 5-20 (15)")
    p.add_argument("--task", help='command, e.g. "alpha=1", "sigma=5", "random" (env default)')
    p.add_argument(
        "--fault",
        action="append",
        metavar="SPEC",
        help="fault, repeatable: out:2, stuck:1:4:4@2.0, thrust:0.8, ... (see above)",
    )
    p.add_argument("--duration", type=float, help="episode length [s] (env default: 10 s)")
    p.add_argument("--seed", type=int, default=0, help="reset seed (0)")
    p.add_argument("--slosh", action="store_true", help="propellant slosh on")
    p.add_argument("--rrd", help="write the Rerun recording here")
    p.add_argument("--png", help="write a step-response plot here")
    p.add_argument(
        "--slosh-exaggeration",
        type=float,
        default=1.0,
        help="scale slosh displacements in the 3D view (1)",
    )
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=run)
