"""Wall time of the ascents and the env-steps/s of TVCAscent-v0 beside TVCAttitude-v0's.

    .venv/bin/python benchmarks/bench_ascent.py [--controller indi] [--rounds 3]
        [--envs 1 8 64 256] [--seconds 2] [--blocks 5]

Prints, in one process:

1. the first coupled flight of ``baselines.ascent.fly_ascent`` (it builds the 16 design
   points' plants, nominal models and controllers), then the best of ``--rounds`` flights with
   them built, and the best of ``--rounds`` point-mass ascents (the attitude flown exactly),
   each with its step count and microseconds per 0.04 s step (one core: the flight is one
   vehicle, stepped in the calling thread);
2. ``env.step`` of the single envs, INDI's moment fractions, the controller's time excluded;
3. the vector envs side by side at each ``--envs`` count, best-of-blocks env-steps/s
   (``--blocks`` blocks of ``--seconds`` per case, the cases' blocks interleaved: the shared
   VM's speed drifts by tens of percent within minutes), autoresets included: TVCAscent-v0's
   vector env replaying INDI's moment fractions of a whole ascent (recorded once through the
   vector env with ``IndiPolicy``; the replay flies every sub-env through the same ascent bit
   for bit, Mach 5 to 20 and its design-point switches), the same with random actions in
   [-0.3, 0.3] (control is lost within seconds: mostly autoresets at Mach 5), and the
   reference, TVCAttitude-v0's vector env with random actions in [-0.3, 0.3] as
   ``benchmarks/bench_train.py`` steps it, with the ratio of the replayed ascent to it.

Numba's cache must be warm (``spaceplane warm-up``); machines differ in speed by 3x or more:
compare only figures of one run.
"""

from __future__ import annotations

import argparse
import time


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--controller", default="indi")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--envs", type=int, nargs="+", default=[1, 8, 64, 256])
    parser.add_argument("--seconds", type=float, default=2.0)
    parser.add_argument("--blocks", type=int, default=5)
    args = parser.parse_args(argv)
    if args.rounds < 1:
        raise SystemExit(f"--rounds must be >= 1, got {args.rounds}")
    if min(args.envs) < 1:
        raise SystemExit(f"--envs must be >= 1, got {args.envs}")
    if not args.seconds > 0.0:
        raise SystemExit(f"--seconds must be > 0, got {args.seconds}")
    if args.blocks < 1:
        raise SystemExit(f"--blocks must be >= 1, got {args.blocks}")
    from baselines.ascent import fly_ascent
    from spaceplane_env.trajectory.ascent import fly_point_mass_ascent

    def timed(fn):
        t0 = time.perf_counter()
        out = fn()
        return time.perf_counter() - t0, out

    first, flight = timed(lambda: fly_ascent(args.controller))
    n = len(flight.times_s) - 1
    warm = min(timed(lambda: fly_ascent(args.controller))[0] for _ in range(args.rounds))
    point = [timed(fly_point_mass_ascent) for _ in range(args.rounds)]
    pm = min(p[0] for p in point)
    n_pm = round(point[0][1].duration_s / 0.04)
    print(f"{'case':>44} {'wall [s]':>9} {'steps':>6} {'us/step':>8}")
    print(f"{'coupled, ' + args.controller + ', first flight (builds)':>44} {first:9.2f} {n:6d}")
    print(f"{'coupled, ' + args.controller + ', design points built':>44} {warm:9.2f} {n:6d} "
          f"{warm / n * 1e6:8.0f}")  # fmt: skip
    print(f"{'point mass, attitude flown exactly':>44} {pm:9.2f} {n_pm:6d} {pm / n_pm * 1e6:8.0f}")
    env_rate, v0_rate = _env_rates(args.rounds)
    print(f"\n{'env.step [steps/s]':>44} {'rate':>9}")
    print(f"{'TVCAscent-v0, INDI moment fractions':>44} {env_rate:9,.0f}")
    print(f"{'TVCAttitude-v0, the same (the reference)':>44} {v0_rate:9,.0f}")
    _vector_table(args.envs, args.seconds, args.blocks)
    return 0


def _indi_actions():
    """INDI's moment fractions over one whole ascent, through TVCAscent-v0's vector env."""
    import numpy as np

    from baselines.policies import IndiPolicy
    from spaceplane_env.envs.ascent import TVCAscentVectorEnv

    venv = TVCAscentVectorEnv(1)
    policy = IndiPolicy.from_env(venv)
    obs, _ = venv.reset()
    out, start = [], np.ones(1, bool)
    while True:
        a, _ = policy.predict(obs, episode_start=start)
        out.append(a[0].astype(np.float64))
        obs, _, term, trunc, info = venv.step(a)
        start = term | trunc
        if start[0]:
            if info["end"][0] != "mach":
                raise RuntimeError(f"INDI's ascent ended {info['end'][0]!r}, not at Mach 20")
            return np.array(out)


def _vector_table(counts: list[int], seconds: float, blocks: int) -> None:
    import numpy as np

    from spaceplane_env.envs.ascent import TVCAscentVectorEnv
    from spaceplane_env.envs.vector import TVCAttitudeVectorEnv

    indi = _indi_actions()
    print(f"\nvector envs [env-steps/s]: INDI's {len(indi)} actions of a whole ascent replayed")
    print(f"{'num_envs':>9} {'ascent INDI':>12} {'ascent rand':>12} {'attitude':>12} {'ratio':>7}")
    for n in counts:
        rng = np.random.default_rng(0)
        replay = np.ascontiguousarray(np.repeat(indi[:, None, :], n, axis=1))
        rand = [rng.uniform(-0.3, 0.3, (n, 3)).astype(np.float32) for _ in range(16)]
        cases = [
            (TVCAscentVectorEnv(n), replay),
            (TVCAscentVectorEnv(n), rand),
            (TVCAttitudeVectorEnv(n), rand),
        ]
        pos = [0, 0, 0]
        best = [0.0, 0.0, 0.0]
        for venv, _ in cases:
            venv.reset(seed=0)
        for _ in range(blocks):
            for i, (venv, acts) in enumerate(cases):
                steps, t0 = 0, time.perf_counter()
                while time.perf_counter() - t0 < seconds:
                    for _ in range(16):
                        # the replay's step after the last action is the autoreset's
                        venv.step(acts[pos[i] % len(acts)])
                        pos[i] = (pos[i] + 1) % (len(acts) + (1 if acts is replay else 0))
                    steps += 16
                best[i] = max(best[i], steps * n / (time.perf_counter() - t0))
        print(f"{n:9d} {best[0]:12,.0f} {best[1]:12,.0f} {best[2]:12,.0f} "
              f"{best[0] / best[2]:7.2f}")  # fmt: skip


def _env_rates(rounds: int) -> tuple[float, float]:
    """Best env.step rate of TVCAscent-v0 over its first 250 steps (the Mach 5 design point)
    and of TVCAttitude-v0 at Mach 5 over a 250-step episode, both with INDI's moment
    fractions (the controller's time excluded)."""
    import gymnasium as gym
    import numpy as np

    import spaceplane_env  # noqa: F401
    from baselines.controllers import Measurement
    from baselines.model import NominalModel
    from baselines.simulate import load_controller_config, make_controller
    from spaceplane_env.envs import ASCENT_ENV_ID, ENV_ID
    from spaceplane_env.envs.ascent import design_point_plant

    cfg = load_controller_config()
    ctrl = make_controller("indi", NominalModel(design_point_plant(5)), cfg)

    def run(env, meas_of, ref_of) -> float:
        best = 0.0
        for _ in range(rounds):
            env.reset(seed=0)
            ctrl.reset()
            spent = 0.0
            for _ in range(250):
                a = ctrl.command(meas_of(), ref_of()).astype(np.float32)
                t0 = time.perf_counter()
                env.step(a)
                spent += time.perf_counter() - t0
            best = max(best, 250 / spent)
        return best

    asc = gym.make(ASCENT_ENV_ID)
    c = asc.unwrapped.coupled
    r_asc = run(
        asc,
        lambda: Measurement(c.x[0, 0:3].copy(), c.x[0, 3:6].copy(), c.omega_dot[0].copy()),
        lambda: c.cmd[0].copy(),
    )
    v0 = gym.make(ENV_ID, mach=5.0, max_episode_steps=10_000)
    fl = v0.unwrapped.fleet
    ref = np.array([0.0, 0.0, 0.0])

    def meas_v0():
        ref[0] = fl.cmd[0, 0]
        return Measurement(fl.X[0, 0:3].copy(), fl.X[0, 3:6].copy(), fl.acc_meas[0].copy())

    return r_asc, run(v0, meas_v0, lambda: ref)


if __name__ == "__main__":
    raise SystemExit(main())
