"""``spaceplane warm-up``: compile the kernels a first run needs, once, into numba's cache.

A fresh checkout, container or CI machine has an empty cache: the first ``gymnasium.make`` and
``env.step`` would compile the plant and env kernels before anything moves. The set-up script
runs this command so that they come from the cache afterwards; each step prints a line with
its time. ``--slosh`` also compiles the slosh paths (the env with slosh on, the vector env's
lockstep slosh step, which the plant's slosh batches share), which take longer; ``--all``
adds the batched classic policies (the residual bases of training through the vector env) and
TVCAttitude-v1's step.
The test command's set-up asks for ``--all``: the test suite steps every path.

Numba compiles on one core. The lockstep step shares little with the others, so with
``--slosh`` or ``--all`` it runs in a process of its own beside them (``--jobs``: processes
at once, by default one per core); both fill the same on-disk cache.
"""

from __future__ import annotations

import argparse
import os
import time


def _env_step(**kwargs) -> None:
    import gymnasium as gym

    import spaceplane_env  # noqa: F401
    from baselines.policies import make_policy
    from spaceplane_env.envs import ENV_ID

    env = gym.make(ENV_ID, mach=15.0, **kwargs)
    obs, _ = env.reset(seed=0)
    action, _ = make_policy("indi", env).predict(obs)
    env.step(action)
    env.close()


def _vector_step(num_envs: int = 2, v1: bool = False, **kwargs) -> None:
    """A step of the vector env (``v1``: TVCAttitude-v1's) of ``num_envs`` (from
    ``PLANT_PATH_MIN_ROWS`` on: the plant path, where it runs; ``envs/_vehicle.step_path``)."""
    import gymnasium as gym
    import numpy as np

    import spaceplane_env  # noqa: F401
    from spaceplane_env.envs import ENV_ID, ENV_ID_V1

    vec = gym.make_vec(ENV_ID_V1 if v1 else ENV_ID, num_envs=num_envs, **kwargs)
    vec.reset(seed=0)
    vec.step(np.zeros(vec.action_space.shape, dtype=np.float32))
    vec.close()


def _batched_policies() -> None:
    import numpy as np

    from baselines.policies import BATCHED_CONTROLLERS, POLICIES
    from spaceplane_env.sb3 import make_vec_env

    for mode, allocation in (("moment_fractions", "thesis"), ("gimbal", "roll-tvc")):
        venv = make_vec_env(2, seed=0, action_mode=mode, allocation=allocation, monitor=False)
        obs = venv.reset()
        for name in BATCHED_CONTROLLERS:
            action, _ = (
                POLICIES[name].from_env(venv.venv).predict(obs, episode_start=np.ones(2, bool))
            )
        venv.step(action)
        venv.close()


def _v1_step() -> None:
    """TVCAttitude-v1's step (its sensor pass) under ``indi-ft`` (the onboard detection)."""
    import gymnasium as gym

    import spaceplane_env  # noqa: F401
    from baselines.policies import make_policy
    from spaceplane_env.envs import ENV_ID_V1

    env = gym.make(ENV_ID_V1, mach=15.0, action_mode="gimbal_cutoff", allocation="roll-tvc")
    obs, _ = env.reset(seed=0)
    action, _ = make_policy("indi-ft", env).predict(obs)
    env.step(action)
    env.close()


def _ascent_step(slosh: bool = False) -> None:
    """TVCAscent-v0's vector env step (the ascent's compiled pass), under INDI's policy, and
    a sensor fault's path."""
    import numpy as np

    from baselines.policies import make_policy
    from spaceplane_env.envs.ascent import TVCAscentVectorEnv

    venv = TVCAscentVectorEnv(2, slosh=slosh, faults=[None, ["noise:rates:0.1"]])
    obs, _ = venv.reset(seed=0)
    action, _ = make_policy("indi", venv).predict(obs, episode_start=np.ones(2, bool))
    venv.step(action)
    venv.close()


#: (what the line says, the function, its keyword arguments, its group, the option that asks
#: for it: None for every warm-up, "slosh" for --slosh or --all, "all" for --all only), in
#: the order of the lines of a one-process run. The steps of a group share most of their
#: kernels and run one after the other in one process; groups are independent and may run at
#: once.
STEPS = (
    ("plant, trim and the env step (rigid)", _env_step, {}, "rigid", None),
    ("the vector env step (rigid)", _vector_step, {}, "rigid", None),
    (
        "the vector env step on the plant's threads (rigid, 64 sub-envs)",
        _vector_step,
        {"num_envs": 64},
        "rigid",
        None,
    ),
    ("the env step with slosh", _env_step, {"slosh": True}, "rigid", "slosh"),
    (
        "the vector env's lockstep slosh step",
        _vector_step,
        {"slosh": True, "slosh_lockstep": True},
        "lockstep",
        "slosh",
    ),
    (
        "the batched classic policies (training's residual bases)",
        _batched_policies,
        {},
        "rigid",
        "all",
    ),
    ("TVCAttitude-v1's step under indi-ft", _v1_step, {}, "rigid", "all"),
    ("TVCAscent-v0's step (the whole ascent, rigid)", _ascent_step, {}, "rigid", "all"),
    (
        "TVCAscent-v0's step with slosh",
        _ascent_step,
        {"slosh": True},
        "ascent-slosh",
        "all",
    ),
    (
        "TVCAttitude-v1's vector env step on the plant's threads (64 sub-envs)",
        _vector_step,
        {"num_envs": 64, "v1": True},
        "rigid",
        "all",
    ),
    (
        "the vector env's lockstep slosh step on the plant's threads (64 sub-envs)",
        _vector_step,
        {"num_envs": 64, "slosh": True, "slosh_lockstep": True},
        "lockstep",
        "slosh",
    ),
)


def _run_steps(indices: list[int]) -> list[tuple[int, float]]:
    """Steps ``indices`` of :data:`STEPS` in turn, each with its time [s] (in a worker
    process: a module-level function)."""
    times = []
    for index in indices:
        _, fn, kwargs, _, _ = STEPS[index]
        t0 = time.perf_counter()
        fn(**kwargs)
        times.append((index, time.perf_counter() - t0))
    return times


def run(args: argparse.Namespace) -> int:
    if args.jobs is not None and args.jobs < 1:
        raise ValueError(f"--jobs must be >= 1, got {args.jobs}")
    t_all = time.perf_counter()
    wanted = {None, "slosh", "all"} if args.all else {None, "slosh"} if args.slosh else {None}
    chosen = [k for k, step in enumerate(STEPS) if step[4] in wanted]
    groups: dict[str, list[int]] = {}
    for k in chosen:
        groups.setdefault(STEPS[k][3], []).append(k)
    jobs = min(args.jobs or os.cpu_count() or 1, len(groups))
    n = len(chosen)
    if jobs == 1:
        for i, index in enumerate(chosen, start=1):
            print(f"warm-up {i}/{n}: {STEPS[index][0]} ...", end="", flush=True)
            ((_, dt),) = _run_steps([index])
            print(f" {dt:.1f} s", flush=True)
    else:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor, as_completed

        print(f"warm-up: {n} steps in {jobs} processes", flush=True)
        # spawn: a fresh interpreter per worker (nothing compiled or threaded is inherited);
        # the lockstep group, the slowest, first
        ctx = multiprocessing.get_context("spawn")
        done = 0
        with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx) as pool:
            futures = [pool.submit(_run_steps, g) for g in reversed(groups.values())]
            for future in as_completed(futures):
                for index, dt in future.result():
                    done += 1
                    print(f"warm-up {done}/{n}: {STEPS[index][0]} ... {dt:.1f} s", flush=True)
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
    p.add_argument(
        "--all",
        action="store_true",
        help="every compiled path: the slosh paths and the batched classic policies",
    )
    p.add_argument(
        "--jobs",
        type=int,
        default=None,
        help="processes compiling at once (default: one per core)",
    )
    p.set_defaults(func=run)
