"""What limits a learned agent: measurements of a trained run and of the training reward.

::

    python -m train.diagnose rollout runs/ppo/seed0 --episodes 192
    python -m train.diagnose sensor-gain --base indi-ft --gain 0.5 --suite v1_heldout
    python -m train.diagnose reward-gap --config configs/train/ppo_v1_residual_stack.yaml \
        --policies indi-ft aindi:roll-tvc:onboard --suite v1_validation

``rollout`` flies a run's model (``best_model.zip`` unless ``--final``) in its own training
stack (the run's ``config.yaml``: env, training suite, residual, shaping, frame stack, its saved
``VecNormalize`` statistics), once with deterministic actions and once sampling them as in
training, and reports per mode: the mean episode return, the episodes that ended before the
time limit (lost control), the mean magnitude of the agent's action, and the episodes in which an
engine was cut (TVCAttitude-v1). A large gap between the modes means the exploration noise, not
the policy's mean, flew the training episodes; no cut in the sampled episodes means the policy
never experienced one.

``sensor-gain`` flies a classic policy that reads its measured angular acceleration at fixed
gains (the ``omega_dot_gain`` residual with a constant action) over a suite and reports the
success per scenario class: what a learned gain could reach at best with one number.

``reward-gap`` flies classic policies through :func:`train.evaluate.run_episodes` with the
training config's env options (its reward) and reports, per scenario class (the scenario name
without its trailing number), the mean return of the second policy minus the first's and the
episodes where their success differs: whether the training reward prefers the behaviour that
the success criterion counts.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from spaceplane_env.envs.layout import O_PREV

__all__ = ["main", "reward_gap", "rollout", "sensor_gain"]


def _load_run(run: str | Path, final: bool):
    import pickle

    import yaml

    from train.config import ALGOS, algo_class

    run = Path(run)
    cfg_path = run / "config.yaml"
    if not cfg_path.is_file():
        raise ValueError(f"run {run} has no config.yaml (not a train.train run directory)")
    cfg = yaml.safe_load(cfg_path.read_text()) or {}
    if cfg.get("algo") not in ALGOS:
        raise ValueError(f"{cfg_path} does not name an algo in {ALGOS}")
    stem = "" if final or not (run / "best_model.zip").is_file() else "best_"
    model_path = run / f"{'model' if not stem else 'best_model'}.zip"
    if not model_path.is_file():
        raise ValueError(f"run {run} has no {model_path.name}")
    model = algo_class(cfg["algo"]).load(str(model_path), device="cpu")
    vn = None
    for name in (f"{stem}vecnormalize.pkl", "vecnormalize.pkl"):
        if (run / name).is_file():
            with (run / name).open("rb") as f:
                vn = pickle.load(f)
            break
    return cfg, model, vn


def rollout(
    run: str | Path, episodes: int = 192, n_envs: int = 64, seed: int = 1000, final: bool = False
) -> dict[str, dict[str, float]]:
    """The deterministic and the sampled policy of ``run`` in its training stack: per mode
    ``{"episodes", "mean_return", "ended_early", "mean_abs_action", "episodes_with_cut"}``."""
    from train.envs import make_vec_env

    if not isinstance(episodes, int) or episodes < 1:
        raise ValueError(f"episodes must be an integer >= 1, got {episodes!r}")
    if not isinstance(n_envs, int) or n_envs < 1:
        raise ValueError(f"n_envs must be an integer >= 1, got {n_envs!r}")
    cfg, model, vn = _load_run(run, final)
    hp = cfg.get("hyperparams") or {}
    frame_stack = hp.get("frame_stack")
    limit = int((hp.get("env_kwargs") or {}).get("max_episode_steps", 250))
    out: dict[str, dict[str, float]] = {}
    for mode, deterministic in (("deterministic", True), ("sampled", False)):
        venv = make_vec_env(
            n_envs,
            seed,
            cfg["env_id"],
            hp.get("env_kwargs"),
            train_faults=hp.get("train_faults", "training"),
            residual=hp.get("residual"),
            shaping=hp.get("shaping"),
            frame_stack=frame_stack,
        )
        obs = venv.reset()
        n_obs = obs.shape[1] // (frame_stack or 1)
        n_act = venv.action_space.shape[0]
        n_cut_obs = cfg["env_id"].endswith("-v1")
        cut = np.zeros(n_envs, bool)
        rets, lens, cuts, amp = [], [], [], []
        while len(rets) < episodes:
            x = vn.normalize_obs(obs) if vn is not None else obs
            act = model.predict(x, deterministic=deterministic)[0]
            amp.append(float(np.mean(np.abs(np.clip(act, -1.0, 1.0)))))
            obs, _, dones, infos = venv.step(act)
            newest = obs[:, -n_obs:]
            if n_cut_obs:
                # engine_cut_1..3 follow the previous action and thrust_frac_1..3 (v1)
                c0 = O_PREV + n_act + 3
                cut |= newest[:, c0 : c0 + 3].max(axis=1) > 0.5
            for k in np.flatnonzero(dones).tolist():
                ep = infos[k]["episode"]
                rets.append(float(ep["r"]))
                lens.append(int(ep["l"]))
                cuts.append(bool(cut[k]))
                cut[k] = False
        venv.close()
        out[mode] = {
            "episodes": len(rets),
            "mean_return": float(np.mean(rets)),
            "ended_early": int(sum(n < limit for n in lens)),
            "mean_abs_action": float(np.mean(amp)),
            "episodes_with_cut": int(sum(cuts)),
        }
    return out


class _FixedGain:
    """A policy: the residual's base reading its angular acceleration at ``1 + scale * a``
    (``a`` the same on every axis and every step), for :func:`train.evaluate.run_episodes`."""

    def __init__(self, residual, a: float, env_overrides: dict):
        self.residual = residual
        self.a = np.full(3, float(a))
        self.env_overrides = env_overrides  # the env it flies (run_episodes reads it)

    def reset(self, index=None) -> None:
        self.residual.policy.reset(index)

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        start = np.array([False]) if episode_start is None else np.asarray(episode_start)
        return self.residual.act(np.asarray(obs), self.a, start), state


def sensor_gain(
    base: str,
    gain: float,
    suite: str = "v1_heldout",
    machs: list[float] = (5.0, 10.0, 15.0, 20.0),
    seed: int = 0,
    env_id: str = "spaceplane_env/TVCAttitude-v1",
) -> list[dict[str, Any]]:
    """``base`` (a classic policy) reading its measured angular acceleration at ``gain`` on
    every axis, over ``suite`` x ``machs`` (:func:`train.evaluate.run_episodes`, scenarios
    from t = 0): per scenario class ``{"class", "n", "success", "lost_control"}`` (counts)."""
    import gymnasium as gym

    from train.evaluate import PolicySpec, run_episodes, scenario_class
    from train.terms import ResidualBase

    gain = float(gain)
    if not (0.0 < gain <= 2.0):
        raise ValueError(f"gain must be in (0, 2], got {gain}")
    mode = "gimbal_cutoff" if int(gym.spec(env_id).version or 0) >= 1 else "gimbal"
    overrides = {"action_mode": mode, "allocation": "roll-tvc"}
    # gain = 1 + scale * a with a = -1 (or +1 above unit gain): the omega_dot_gain residual
    # with a constant action
    scale, a = (1.0 - gain, -1.0) if gain < 1.0 else (max(gain - 1.0, 1e-9), 1.0)

    def fixed(env_for):
        res = ResidualBase(base, scale, env_for(overrides), target="omega_dot_gain")
        return _FixedGain(res, a, overrides)

    rows = run_episodes(
        [PolicySpec(f"{base}@gain{gain:g}", fixed)], suite, list(machs), [int(seed)], env_id
    )
    classes: dict[str, dict[str, Any]] = {}
    for r in rows:
        name = scenario_class(r["scenario"])
        c = classes.setdefault(name, {"class": name, "n": 0, "success": 0, "lost_control": 0})
        c["n"] += 1
        c["success"] += int(r["success"])
        c["lost_control"] += int(r["lost_control"])
    return list(classes.values())


def reward_gap(
    config: str | Path,
    policies: list[str],
    suite: str = "v1_validation",
    machs: list[float] = (5.0, 10.0, 15.0, 20.0),
    seeds: list[int] = (0,),
    env_id: str | None = None,
) -> list[dict[str, Any]]:
    """Per scenario class: ``{"class", "n", "return_gap", "success_flips"}`` with
    ``return_gap`` = mean return of ``policies[1]`` minus ``policies[0]``'s under the env
    options (reward) of the training ``config`` and ``success_flips`` = episodes where exactly
    the second succeeds minus those where exactly the first does."""
    import yaml

    from train.evaluate import run_episodes, scenario_class

    if len(policies) != 2:
        raise ValueError(f"policies must name two policies, got {policies!r}")
    data = yaml.safe_load(Path(config).read_text()) or {}
    if env_id is None:
        if len(data) != 1:
            raise ValueError(f"{config} has {len(data)} env ids; name one with --env")
        env_id = next(iter(data))
    if env_id not in data:
        raise ValueError(f"{config} has no entry for env id {env_id!r}")
    kw = dict((data[env_id] or {}).get("env_kwargs") or {})
    kw = {k: v for k, v in kw.items() if k == "config"}  # the reward; each policy its own mode
    rows = run_episodes(
        list(policies),
        suite=suite,
        machs=list(machs),
        seeds=list(seeds),
        env_id=env_id,
        env_kwargs=kw,
        include_nominal=False,
    )
    a, b = (r.partition("=")[0] for r in policies)
    by: dict[tuple, dict[str, dict]] = {}
    for r in rows:
        by.setdefault((r["scenario"], r["mach"], r["seed"]), {})[r["policy"]] = r
    classes: dict[str, dict[str, Any]] = {}
    for (scenario, _, _), pair in by.items():
        c = classes.setdefault(scenario_class(scenario), {"n": 0, "gap": 0.0, "flips": 0})
        c["n"] += 1
        c["gap"] += pair[b]["return"] - pair[a]["return"]
        c["flips"] += int(pair[b]["success"]) - int(pair[a]["success"])
    return [
        {"class": k, "n": v["n"], "return_gap": v["gap"] / v["n"], "success_flips": v["flips"]}
        for k, v in classes.items()
    ]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m train.diagnose", description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("rollout", help="deterministic vs sampled policy in its training stack")
    r.add_argument("run", help="a train.train run directory")
    r.add_argument("--episodes", type=int, default=192)
    r.add_argument("--envs", type=int, default=64)
    r.add_argument("--seed", type=int, default=1000)
    r.add_argument("--final", action="store_true", help="model.zip instead of best_model.zip")
    f = sub.add_parser("sensor-gain", help="a classic policy reading omega_dot at fixed gains")
    f.add_argument("--base", default="indi-ft")
    f.add_argument("--gain", type=float, nargs="+", required=True)
    f.add_argument("--suite", default="v1_heldout")
    f.add_argument("--mach", type=float, nargs="+", default=[5.0, 10.0, 15.0, 20.0])
    f.add_argument("--env", default="spaceplane_env/TVCAttitude-v1")
    g = sub.add_parser("reward-gap", help="two classic policies' returns under a config's reward")
    g.add_argument("--config", required=True)
    g.add_argument("--env", default=None)
    g.add_argument("--policies", nargs=2, required=True)
    g.add_argument("--suite", default="v1_validation")
    g.add_argument("--mach", type=float, nargs="+", default=[5.0, 10.0, 15.0, 20.0])
    g.add_argument("--seeds", type=int, nargs="+", default=[0])
    args = p.parse_args(argv)
    if args.cmd == "rollout":
        res = rollout(args.run, args.episodes, args.envs, args.seed, args.final)
        print(f"{'mode':<14} {'episodes':>8} {'return':>9} {'ended early':>11} "
              f"{'|action|':>9} {'with a cut':>10}")  # fmt: skip
        for mode, m in res.items():
            print(
                f"{mode:<14} {m['episodes']:>8d} {m['mean_return']:>9.2f} "
                f"{m['ended_early']:>11d} {m['mean_abs_action']:>9.3f} "
                f"{m['episodes_with_cut']:>10d}"
            )
        return 0
    if args.cmd == "sensor-gain":
        for gain in args.gain:
            rows = sensor_gain(args.base, gain, args.suite, args.mach, env_id=args.env)
            tot = sum(r["n"] for r in rows)
            ok = sum(r["success"] for r in rows)
            print(f"{args.base} reading omega_dot at gain {gain:g}: {ok} of {tot} met")
            for r in rows:
                print(
                    f"  {r['class']:<26} {r['success']:>3d} / {r['n']:<3d} "
                    f"lost control {r['lost_control']}"
                )
        return 0
    rows = reward_gap(args.config, args.policies, args.suite, args.mach, args.seeds, args.env)
    print(f"{args.policies[1]} minus {args.policies[0]} under {args.config}'s reward")
    print(f"{'class':<22} {'n':>4} {'return gap':>10} {'success flips':>13}")
    for row in rows:
        print(
            f"{row['class']:<22} {row['n']:>4d} {row['return_gap']:>10.3f} "
            f"{row['success_flips']:>13d}"
        )
    return 0


if __name__ == "__main__":
    from train._cli import run

    raise SystemExit(run(main, "python -m train.diagnose"))
