"""``spaceplane warm-up``: compile the kernels a first run needs, once, into numba's cache.

A fresh checkout, container or CI machine has an empty cache: the first ``gymnasium.make`` and
``env.step`` would compile the plant and env kernels before anything moves. The set-up script
runs this command so that they come from the cache afterwards; each step prints a line with
its time. ``--slosh`` also compiles the slosh paths (the env with slosh on, the plant's
lockstep batches), which take longer.
"""

from __future__ import annotations

import argparse
import time


def _steps(slosh: bool):
    import gymnasium as gym
    import numpy as np

    import spaceplane_env  # noqa: F401
    from baselines.policies import make_policy
    from spaceplane_env.envs import ENV_ID

    def env_step(**kwargs):
        env = gym.make(ENV_ID, mach=15.0, **kwargs)
        obs, _ = env.reset(seed=0)
        action, _ = make_policy("indi", env).predict(obs)
        env.step(action)
        env.close()

    def vector_step(**kwargs):
        vec = gym.make_vec(ENV_ID, num_envs=2, **kwargs)
        vec.reset(seed=0)
        vec.step(np.zeros((2, 3), dtype=np.float32))
        vec.close()

    yield "plant, trim and the env step (rigid)", lambda: env_step()
    yield "the vector env step (rigid)", lambda: vector_step()
    if slosh:
        yield "the env step with slosh", lambda: env_step(slosh=True)
        yield (
            "the vector env's lockstep slosh step",
            lambda: vector_step(slosh=True, slosh_lockstep=True),
        )


def run(args: argparse.Namespace) -> int:
    t_all = time.perf_counter()
    steps = list(_steps(args.slosh))
    for i, (what, fn) in enumerate(steps, start=1):
        print(f"warm-up {i}/{len(steps)}: {what} ...", end="", flush=True)
        t0 = time.perf_counter()
        fn()
        print(f" {time.perf_counter() - t0:.1f} s", flush=True)
    print(f"warm-up done in {time.perf_counter() - t_all:.1f} s (numba cache filled)")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "warm-up",
        help="compile the kernels a first run needs into numba's cache (the set-up runs it)",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--slosh", action="store_true", help="the slosh paths too (slower)")
    p.set_defaults(func=run)
