"""Train a stable-baselines3 agent on the TVC attitude env under random faults.

::

    python -m train.train --algo sac --env spaceplane_env/TVCAttitude-v0 \
        --config configs/train/sac.yaml --seed 0 [--total-timesteps N] [--out DIR]
        [--set key=value ...]

The hyperparameters are the config file's entry for ``--env`` (:mod:`train.config`); each
``--set key=value`` overrides one of them (value parsed as YAML, e.g. ``--set
learning_rate=1.0e-3``). Training envs draw a fault scenario per episode from the suite
``train_faults`` (``configs/faults/training.yaml``); an ``EvalCallback`` runs the deterministic
policy every ``eval_freq`` steps over the suite ``eval_faults``
(``configs/faults/validation.yaml``), one scenario per episode in turn, and keeps the best model.
The held-out suite (``heldout.yaml``) is refused there (:func:`train.config.check_eval_suite`):
the results are scored on it, so it must not choose the checkpoint.

Written to ``--out`` (default ``runs/ALGO/seedSEED``):

- ``model.zip`` (final), ``best_model.zip`` (best mean eval reward) and their observation
  normalisation ``vecnormalize.pkl`` / ``best_vecnormalize.pkl``;
- ``config.yaml``: the resolved configuration (algo, env id, seed, every hyperparameter, the
  command line, package versions, wall time and timesteps done);
- ``progress.csv`` (SB3 CSV logger; TensorBoard files too when ``tensorboard`` is installed),
  ``evaluations.npz`` (EvalCallback), ``monitor/`` (the episodes' Monitor CSV: one
  ``train.monitor.csv`` of VecMonitor with ``vec_env: batched``, one per sub-env with ``dummy``);
- ``learning_curve.png`` (:mod:`train.plot`).
"""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from pathlib import Path
from typing import Any

import yaml

from spaceplane_env.resources import config_path, resolve
from train.config import (
    ALGOS,
    algo_class,
    build_algo_kwargs,
    check_eval_selection,
    check_eval_suite,
    load_hyperparams,
    split_hyperparams,
)
from train.envs import ENV_ID, make_vec_env


def _parse_set(items: list[str]) -> dict[str, Any]:
    out = {}
    for item in items:
        if "=" not in item:
            raise ValueError(f"--set expects key=value, got {item!r}")
        key, text = item.split("=", 1)
        out[key.strip()] = yaml.safe_load(text)
    return out


def _versions() -> dict[str, str]:
    import gymnasium
    import numpy
    import stable_baselines3
    import torch

    return {
        "python": sys.version.split()[0],
        "numpy": numpy.__version__,
        "torch": str(torch.__version__),
        "gymnasium": gymnasium.__version__,
        "stable_baselines3": stable_baselines3.__version__,
    }


def _logger_formats() -> list[str]:
    formats = ["stdout", "csv"]
    try:
        import tensorboard  # noqa: F401

        formats.append("tensorboard")
    except ImportError:
        pass
    return formats


def _wrap_normalize(venv, normalize: Any, gamma: float, training: bool):
    from stable_baselines3.common.vec_env import VecNormalize

    if not normalize:
        return venv
    opts = dict(normalize) if isinstance(normalize, dict) else {}
    return VecNormalize(
        venv,
        training=training,
        norm_obs=bool(opts.get("norm_obs", True)),
        norm_reward=bool(opts.get("norm_reward", False)) and training,
        clip_obs=float(opts.get("clip_obs", 10.0)),
        gamma=gamma,
    )


def _eval_callback(meta, env_id, env_kwargs, seed, gamma, out, per_call):
    """SB3's ``EvalCallback`` (``eval_selection: return``): best mean return over
    ``n_eval_episodes`` episodes of the ``eval_faults`` suite in turn, Mach drawn in
    ``eval_mach``."""
    from stable_baselines3.common.callbacks import BaseCallback, EvalCallback

    eval_kwargs = dict(env_kwargs)
    eval_kwargs["mach"] = meta["eval_mach"]
    eval_env = make_vec_env(
        1,
        seed + 10_000,
        env_id,
        eval_kwargs,
        train_faults=None,
        eval_faults=meta["eval_faults"],
        residual=meta["residual"],
        vec_env="dummy",
        frame_stack=meta["frame_stack"],
    )
    eval_env = _wrap_normalize(eval_env, meta["normalize"], gamma, training=False)

    class _SaveNormalize(BaseCallback):
        def _on_step(self) -> bool:
            vn = self.model.get_vec_normalize_env()
            if vn is not None:
                vn.save(str(out / "best_vecnormalize.pkl"))
            return True

    return EvalCallback(
        eval_env,
        callback_on_new_best=_SaveNormalize(),
        n_eval_episodes=int(meta["n_eval_episodes"]),
        eval_freq=per_call,
        log_path=str(out),
        best_model_save_path=str(out),
        deterministic=True,
        verbose=0,
    )


def train(
    algo: str,
    env_id: str = ENV_ID,
    config: str | Path | None = None,
    seed: int = 0,
    total_timesteps: int | None = None,
    out: str | Path | None = None,
    overrides: dict[str, Any] | None = None,
    progress: bool = True,
    command: str | None = None,
) -> Path:
    """Train one agent; return the output directory (contents in the module docstring)."""
    import torch
    from stable_baselines3.common.callbacks import BaseCallback, CallbackList
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.utils import set_random_seed

    from train.callbacks import (
        GridEvaluator,
        GridValidation,
        TqdmProgress,
        WallClock,
        validation_grid,
    )
    from train.plot import plot_learning_curves

    cls = algo_class(algo)
    if not isinstance(seed, int) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    config = resolve(config) if config is not None else config_path("train", f"{algo}.yaml")
    hp = load_hyperparams(config, env_id)
    hp.update(overrides or {})
    if total_timesteps is not None:
        hp["n_timesteps"] = total_timesteps
    n_timesteps = int(hp["n_timesteps"])
    if n_timesteps < 1:
        raise ValueError(f"total timesteps must be >= 1, got {n_timesteps}")
    meta, kwargs = split_hyperparams(hp)
    import inspect

    # an unknown key would otherwise fail as a TypeError inside the algorithm's constructor
    allowed = set(inspect.signature(cls.__init__).parameters) - {"self", "policy", "env"}
    unknown = sorted(set(kwargs) - allowed)
    if unknown:
        raise ValueError(
            f"unknown hyperparameter(s) {unknown} for {algo}; {algo} takes {sorted(allowed)} "
            "(and the project keys of train.config)"
        )
    check_eval_selection(meta["eval_selection"])
    if int(meta["eval_freq"]) > 0:
        check_eval_suite(meta["eval_faults"])
    out = Path(out) if out is not None else Path("runs") / algo / f"seed{seed}"
    out.mkdir(parents=True, exist_ok=True)

    torch.set_num_threads(int(meta["torch_threads"]))
    set_random_seed(seed)
    env_kwargs = dict(meta["env_kwargs"] or {})
    gamma = float(kwargs.get("gamma", 0.99))
    venv = make_vec_env(
        int(meta["n_envs"]),
        seed,
        env_id,
        env_kwargs,
        train_faults=meta["train_faults"],
        monitor_dir=out / "monitor",
        residual=meta["residual"],
        shaping=meta["shaping"],
        vec_env=meta["vec_env"],
        frame_stack=meta["frame_stack"],
    )
    venv = _wrap_normalize(venv, meta["normalize"], gamma, training=True)

    resolved = {
        "algo": algo,
        "env_id": env_id,
        "seed": seed,
        "config_file": str(config),
        "command": command or "",
        "hyperparams": hp,
        "versions": _versions(),
        "status": "running",
    }
    (out / "config.yaml").write_text(yaml.safe_dump(resolved, sort_keys=False))

    algo_kwargs = build_algo_kwargs(kwargs, meta["action_noise"], venv.action_space.shape[0])
    model = cls(meta["policy"], venv, seed=seed, device="cpu", verbose=0, **algo_kwargs)
    model.set_logger(configure(str(out), _logger_formats()))

    callbacks: list[BaseCallback] = [WallClock()]
    if progress:
        callbacks.append(TqdmProgress())
    eval_freq = int(meta["eval_freq"])
    grid_cb = None
    if eval_freq > 0 and meta["eval_faults"] not in (None, "none"):
        per_call = max(eval_freq // int(meta["n_envs"]), 1)
        if meta["eval_selection"] == "success":
            grid = validation_grid(
                meta["eval_faults"], meta["eval_grid_mach"], meta["eval_grid_seeds"]
            )
            evaluator = GridEvaluator(
                grid, env_kwargs, meta["residual"], env_id=env_id, frame_stack=meta["frame_stack"]
            )
            grid_cb = GridValidation(evaluator, per_call, out)
            callbacks.append(grid_cb)
        else:
            callbacks.append(_eval_callback(meta, env_id, env_kwargs, seed, gamma, out, per_call))
    wall = callbacks[0]
    t0 = time.perf_counter()
    model.learn(total_timesteps=n_timesteps, callback=CallbackList(callbacks))
    wall_s = time.perf_counter() - t0

    model.save(str(out / "model.zip"))
    vn = model.get_vec_normalize_env()
    if vn is not None:
        vn.save(str(out / "vecnormalize.pkl"))
    resolved["status"] = "done"
    resolved["timesteps_done"] = int(model.num_timesteps)
    resolved["wall_s"] = round(wall_s, 1)
    resolved["learn_wall_s"] = round(wall.wall_s, 1)
    if grid_cb is not None and grid_cb.best is not None:
        resolved["selection"] = {
            "rule": "success rate, then losses of control, then mean integrated angle error",
            "grid_episodes": grid_cb.best.n,
            "evaluations": len(grid_cb.history),
            "eval_wall_s_total": round(sum(h[1].wall_s for h in grid_cb.history), 1),
            "best_timesteps": grid_cb.best_timesteps,
            "best_success_rate": grid_cb.best.success_rate,
            "best_mean_int_angle_err_deg_s": round(grid_cb.best.mean_int_angle_err_deg_s, 4),
            "best_loss_of_control": grid_cb.best.loss_of_control,
        }
    (out / "config.yaml").write_text(yaml.safe_dump(resolved, sort_keys=False))
    if (out / "progress.csv").is_file():
        plot_learning_curves([out], out / "learning_curve.png")
    venv.close()
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m train.train", description=__doc__.split("\n")[0]
    )
    parser.add_argument("--algo", required=True, choices=ALGOS)
    parser.add_argument("--env", default=ENV_ID, help="env id (the config file's key)")
    parser.add_argument(
        "--config", default=None, help="hyperparameter YAML (configs/train/ALGO.yaml)"
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--total-timesteps", type=int, default=None, help="overrides n_timesteps")
    parser.add_argument("--out", default=None, help="output directory (runs/ALGO/seedSEED)")
    parser.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE", help="overrides")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    command = "python -m train.train " + " ".join(
        shlex.quote(a) for a in (sys.argv[1:] if argv is None else argv)
    )
    out = train(
        args.algo,
        args.env,
        args.config,
        args.seed,
        args.total_timesteps,
        args.out,
        _parse_set(args.set),
        progress=not args.no_progress,
        command=command,
    )
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    from train._cli import run

    raise SystemExit(run(main, "python -m train.train"))
