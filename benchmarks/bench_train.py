"""Training throughput: the batched SB3 adapter against SB3's DummyVecEnv, side by side.

    .venv/bin/python benchmarks/bench_train.py [--envs 8 64 256] [--seconds 3] [--ppo-steps N]
        [--ppo-rounds 2]

Prints, in one run on one machine:

1. env-steps/s of stepping alone (random actions in [-0.3, 0.3], autoresets included) through
   :func:`spaceplane_env.sb3.make_vec_env` and through SB3's ``make_vec_env`` of single envs
   (``DummyVecEnv`` of ``Monitor``), at each ``--envs`` count, and their ratio;
2. the same through the training stacks of :func:`train.envs.make_vec_env` (faults suite,
   residual on INDI in gimbal commands through the roll-capable assignment, VecMonitor), as
   the residual config ``configs/train/ppo_residual_rolltvc.yaml`` trains;
3. end-to-end PPO steps/s (MlpPolicy, n_steps 64, batch 1024, 4 epochs, one torch thread) on
   64 sub-envs of each, and on Pendulum-v1 with 8 envs as the reference, with where the time
   went: stepping the envs (``collect_rollouts``) against the gradient updates (``train``).

Figures are best-of-blocks rates (each block ``--seconds`` long; the two sides' blocks
interleaved, and the PPO cases run in turn ``--ppo-rounds`` times, best run shown): a shared
machine's speed drifts and its load comes in bursts. Machines differ in speed by 3x or more:
compare only figures of one run.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def _rates(venvs, seconds: float, blocks: int = 3) -> list[float]:
    """Best env-steps/s of each VecEnv over ``blocks`` blocks of about ``seconds`` each, the
    VecEnvs' blocks interleaved (one of each in turn), so that all see the same minutes of a
    machine whose speed drifts."""
    acts = []
    for venv in venvs:
        rng = np.random.default_rng(0)
        shape = (venv.num_envs,) + venv.action_space.shape
        acts.append([rng.uniform(-0.3, 0.3, shape).astype(np.float32) for _ in range(16)])
        venv.reset()
        for a in acts[-1][:4]:
            venv.step(a)
    best = [0.0] * len(venvs)
    for _ in range(blocks):
        for i, venv in enumerate(venvs):
            steps = 0
            t0 = time.perf_counter()
            while time.perf_counter() - t0 < seconds:
                for a in acts[i]:
                    venv.step(a)
                steps += len(acts[i])
            best[i] = max(best[i], steps * venv.num_envs / (time.perf_counter() - t0))
    return best


def _ppo_rate(venv, total: int) -> tuple[float, float, float]:
    """PPO steps/s over ``total`` steps, and the seconds spent collecting and training."""
    import torch
    from stable_baselines3 import PPO

    torch.set_num_threads(1)
    model = PPO(
        "MlpPolicy", venv, n_steps=64, batch_size=1024, n_epochs=4, device="cpu", verbose=0, seed=0
    )
    spent = {"collect": 0.0, "train": 0.0}
    for name in ("collect_rollouts", "train"):
        fn = getattr(model, name)
        key = "collect" if name == "collect_rollouts" else "train"

        def timed(*a, _fn=fn, _key=key, **k):
            t0 = time.perf_counter()
            out = _fn(*a, **k)
            spent[_key] += time.perf_counter() - t0
            return out

        setattr(model, name, timed)
    model.learn(total_timesteps=min(total, venv.num_envs * 64))  # warm-up (numba, torch)
    spent["collect"] = spent["train"] = 0.0
    t0 = time.perf_counter()
    model.learn(total_timesteps=total, reset_num_timesteps=True)
    wall = time.perf_counter() - t0
    return total / wall, spent["collect"], spent["train"]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--envs", type=int, nargs="+", default=[8, 64, 256])
    parser.add_argument("--seconds", type=float, default=3.0, help="block length (3 s)")
    parser.add_argument(
        "--ppo-steps", type=int, default=65536, help="PPO steps per measurement (65536)"
    )
    parser.add_argument("--ppo-rounds", type=int, default=2, help="PPO runs per case (2)")
    args = parser.parse_args(argv)
    if (
        args.seconds <= 0
        or any(n < 1 for n in args.envs)
        or args.ppo_steps < 1
        or args.ppo_rounds < 1
    ):
        raise SystemExit("--seconds, --envs, --ppo-steps and --ppo-rounds must be positive")

    from stable_baselines3.common.env_util import make_vec_env as sb3_make_vec_env

    from spaceplane_env.envs import ENV_ID
    from spaceplane_env.sb3 import make_vec_env
    from train.envs import make_vec_env as train_vec_env

    kw = {"mach": [5.0, 20.0]}
    print("1. stepping the env alone [env-steps/s], TVCAttitude-v0, Mach 5-20")
    print(f"{'num_envs':>9} {'adapter':>12} {'DummyVecEnv':>12} {'ratio':>7}")
    for n in args.envs:
        fast, slow = _rates(
            [
                make_vec_env(n, seed=0, **kw),
                sb3_make_vec_env(ENV_ID, n_envs=n, seed=0, env_kwargs=kw),
            ],
            args.seconds,
        )
        print(f"{n:>9} {fast:>12,.0f} {slow:>12,.0f} {fast / slow:>7.1f}")

    residual = {"base": "indi", "scale": 0.25, "penalty": 0.05}
    tkw = dict(kw, action_mode="gimbal", allocation="roll-tvc")
    print("\n2. the residual training stack (faults, INDI + roll-tvc base, VecMonitor)")
    print(f"{'num_envs':>9} {'batched':>12} {'dummy':>12} {'ratio':>7}")
    for n in args.envs:
        rates = _rates(
            [
                train_vec_env(n, 0, ENV_ID, tkw, residual=residual, vec_env=kind)
                for kind in ("batched", "dummy")
            ],
            args.seconds,
        )
        print(f"{n:>9} {rates[0]:>12,.0f} {rates[1]:>12,.0f} {rates[0] / rates[1]:>7.1f}")

    print(f"\n3. PPO end to end, {args.ppo_steps} steps, n_steps 64, batch 1024, 4 epochs")
    print(f"{'env':>34} {'steps/s':>9} {'collect s':>10} {'train s':>8}")
    cases = [
        ("TVCAttitude-v0 adapter, 64 envs", lambda: make_vec_env(64, seed=0, **kw)),
        (
            "TVCAttitude-v0 DummyVecEnv, 64",
            lambda: sb3_make_vec_env(ENV_ID, n_envs=64, seed=0, env_kwargs=kw),
        ),
        ("Pendulum-v1 DummyVecEnv, 8 envs", lambda: sb3_make_vec_env("Pendulum-v1", n_envs=8)),
    ]
    # the cases in turn, --ppo-rounds times; the best run of each is printed
    best: dict[str, tuple[float, float, float]] = {}
    for _ in range(args.ppo_rounds):
        for name, make in cases:
            run = _ppo_rate(make(), args.ppo_steps)
            if name not in best or run[0] > best[name][0]:
                best[name] = run
    rates = {}
    for name, _ in cases:
        rate, collect, train = best[name]
        rates[name] = rate
        print(f"{name:>34} {rate:>9,.0f} {collect:>10.1f} {train:>8.1f}")
    names = [c[0] for c in cases]
    print(f"\nPPO ratio adapter / DummyVecEnv at 64 envs: {rates[names[0]] / rates[names[1]]:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
