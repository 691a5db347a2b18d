"""Speed of the TVC attitude env beside Gymnasium's classic envs, measured in the same run.

    .venv/bin/python benchmarks/bench_env.py [--steps 20000] [--num-envs 1024] [--json]

Prints env.step per second for ``spaceplane_env/TVCAttitude-v0`` as ``gymnasium.make`` builds
it (TimeLimit, OrderEnforcing, PassiveEnvChecker; with and without the episode trace) and for
``-v1`` (the sensor pass; ``gimbal_cutoff`` with the cut channels held off), for
Acrobot-v1, Pendulum-v1 and LunarLanderContinuous-v3 (when Box2D is installed), the batched
vector env's env-steps per second at N = 1024 (best block of 40 steps, median block beside it;
v0 and v1),
the same with slosh on at N = 256 (``--slosh-envs``), row by row and with ``slosh_lockstep``,
and the reset time. Targets (issue 7): >= 20,000
steps/s single (and faster than Acrobot-v1), >= 500,000 env-steps/s batched, reset < 1 ms.
The vector env's rate is also given per CPU-second of this process (all threads), which other
load on a shared machine distorts less than the wall rate.
"""

from __future__ import annotations

import argparse
import json
import time

import gymnasium as gym
import numpy as np

import spaceplane_env.envs  # noqa: F401
from spaceplane_env.envs import ENV_ID, ENV_ID_V1, TVCAttitudeV1VectorEnv, TVCAttitudeVectorEnv


def steps_per_s(env, n_steps: int, seed: int = 0) -> float:
    env.reset(seed=seed)
    env.action_space.seed(seed)
    scale = 0.1 if isinstance(env.action_space, gym.spaces.Box) else 1
    actions = [env.action_space.sample() * scale for _ in range(min(n_steps, 4096))]
    for a in actions[:200]:  # warm-up (JIT, caches)
        if any(env.step(a)[2:4]):
            env.reset()
    t0 = time.perf_counter()
    for k in range(n_steps):
        _, _, term, trunc, _ = env.step(actions[k % len(actions)])
        if term or trunc:
            env.reset()
    return n_steps / (time.perf_counter() - t0)


class _keep_engines(gym.ActionWrapper):
    """Random gimbal actions with the cutoff channels held at -1 (a random cut would leave
    the rest of the episode one engine short)."""

    def action(self, action):
        a = np.array(action, dtype=np.float32)
        a[7:] = -1.0
        return a


def reset_time_s(env, n: int = 2000) -> float:
    env.reset(seed=0)
    t0 = time.perf_counter()
    for _ in range(n):
        env.reset()
    return (time.perf_counter() - t0) / n


_CPU: dict[str, float] = {}


def _vector_blocks(vec, n_envs: int, n_steps: int) -> tuple[float, float, float]:
    """(best, median, per CPU-second) env-steps/s of ``vec`` in blocks of 40 steps: the best
    block is reported (a shared machine's other load and CPU steal come in bursts)."""
    vec.reset(seed=0)
    rng = np.random.default_rng(0)
    a = rng.uniform(-0.1, 0.1, size=(n_envs, 3)).astype(np.float32)
    for _ in range(20):
        vec.step(a)
    rates = []
    c0 = time.process_time()
    for _ in range(max(1, n_steps // 40)):
        t0 = time.perf_counter()
        for _ in range(40):
            vec.step(a)
        rates.append(n_envs * 40 / (time.perf_counter() - t0))
    cpu = n_envs * 40 * len(rates) / max(time.process_time() - c0, 1e-9)
    return max(rates), float(np.median(rates)), cpu


def vector_steps_per_s(n_envs: int, n_steps: int, cls=TVCAttitudeVectorEnv) -> tuple[float, float]:
    """(env-steps/s of the vector env, vehicle-steps/s of its plant kernel call alone)."""
    vec = cls(n_envs, mach=15.0)
    env_rate, _CPU["vector_median"], _CPU["vector"] = _vector_blocks(vec, n_envs, n_steps)
    fl = vec.fleet
    X, XO, AUX = fl.X.copy(), fl.XO.copy(), fl.AUX.copy()
    prates = []
    for _ in range(max(1, n_steps // 40)):
        t0 = time.perf_counter()
        for _ in range(40):
            fl.step_fn(X, fl.U, fl.P, fl.AT, fl.MT, fl.MT_index, XO, AUX)
        prates.append(n_envs * 40 / (time.perf_counter() - t0))
    plant_rate = max(prates)
    return env_rate, plant_rate


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--num-envs", type=int, default=1024)
    ap.add_argument("--vector-steps", type=int, default=400)
    ap.add_argument(
        "--slosh-envs",
        type=int,
        default=256,
        help="sub-envs of the slosh-on vector env lines (row by row and slosh_lockstep)",
    )
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    for name in ("steps", "num_envs", "vector_steps", "slosh_envs"):
        if getattr(args, name) < 1:
            ap.error(f"--{name.replace('_', '-')} must be >= 1, got {getattr(args, name)}")

    import os

    import numba

    res: dict[str, float | None] = {}
    res["cpu_count"] = float(os.cpu_count() or 0)
    res["load_average_1min_at_start"] = os.getloadavg()[0]
    res["acrobot_v1_steps_per_s"] = steps_per_s(gym.make("Acrobot-v1"), args.steps)
    res["pendulum_v1_steps_per_s"] = steps_per_s(gym.make("Pendulum-v1"), args.steps)
    try:
        res["lunarlandercontinuous_v3_steps_per_s"] = steps_per_s(
            gym.make("LunarLanderContinuous-v3"), args.steps
        )
    except Exception as exc:  # Box2D not installed
        res["lunarlandercontinuous_v3_steps_per_s"] = None  # JSON null, not NaN
        print(f"LunarLanderContinuous-v3 not measured: {type(exc).__name__}: {exc}")
    res["tvc_steps_per_s"] = steps_per_s(gym.make(ENV_ID, mach=15.0), args.steps)
    res["tvc_no_trace_steps_per_s"] = steps_per_s(
        gym.make(ENV_ID, mach=15.0, record_trace=False), args.steps
    )
    res["tvc_gimbal_steps_per_s"] = steps_per_s(
        gym.make(ENV_ID, mach=15.0, action_mode="gimbal"), args.steps
    )
    # TVCAttitude-v1: the same plant with the sensor pass (gyro filter, thrust sensors)
    res["tvc_v1_steps_per_s"] = steps_per_s(gym.make(ENV_ID_V1, mach=15.0), args.steps)
    res["tvc_v1_gimbal_cutoff_steps_per_s"] = steps_per_s(
        _keep_engines(gym.make(ENV_ID_V1, mach=15.0, action_mode="gimbal_cutoff")), args.steps
    )
    res["tvc_reset_ms"] = 1e3 * reset_time_s(gym.make(ENV_ID, mach=15.0))
    res["tvc_reset_no_trace_ms"] = 1e3 * reset_time_s(
        gym.make(ENV_ID, mach=15.0, record_trace=False)
    )
    env_rate, plant_rate = vector_steps_per_s(args.num_envs, args.vector_steps)
    res[f"vector_n{args.num_envs}_env_steps_per_s"] = env_rate
    res[f"vector_n{args.num_envs}_env_steps_per_s_median_block"] = _CPU["vector_median"]
    res[f"vector_n{args.num_envs}_env_steps_per_cpu_s"] = _CPU["vector"]
    res[f"plant_kernel_only_n{args.num_envs}_vehicle_steps_per_s"] = plant_rate
    v1_rate, _ = vector_steps_per_s(args.num_envs, args.vector_steps, TVCAttitudeV1VectorEnv)
    res[f"vector_v1_n{args.num_envs}_env_steps_per_s"] = v1_rate
    res[f"vector_v1_n{args.num_envs}_env_steps_per_s_median_block"] = _CPU["vector_median"]
    ns = args.slosh_envs
    for lock in (False, True):
        vec = TVCAttitudeVectorEnv(ns, mach=15.0, slosh=True, slosh_lockstep=lock)
        best, med, _ = _vector_blocks(vec, ns, max(80, args.vector_steps // 2))
        key = f"vector_slosh_n{ns}{'_lockstep' if lock else ''}_env_steps_per_s"
        res[key] = best
        res[key + "_median_block"] = med
    res["load_average_1min_at_end"] = os.getloadavg()[0]
    res["ratio_tvc_to_acrobot"] = res["tvc_steps_per_s"] / res["acrobot_v1_steps_per_s"]
    if args.json:
        res["numba_threading_layer"] = numba.threading_layer()
        print(json.dumps(res, indent=2))
    else:
        for k, v in res.items():
            print(f"{k:45s} {'not measured':>14s}" if v is None else f"{k:45s} {v:14,.3f}")
        print(f"{'numba_threading_layer':45s} {numba.threading_layer():>14s}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
