"""The vector env's three step paths side by side at each batch size.

    .venv/bin/python benchmarks/bench_step_paths.py [--envs 16 32 64 128 192 256 1024]
        [--slosh] [--seconds 1.5]

Prints env-steps/s of ``TVCAttitudeVectorEnv`` through the SB3 adapter (Mach 5-20, random
actions in [-0.3, 0.3] with their autoresets, as ``bench_train.py`` steps it) on each path of
``spaceplane_env.envs._vehicle.step_path`` (``Fleet.use_step_path``): one serial pass, the
rows path (the whole env step split between Python workers) and the plant path (the env's
passes around the plant's GIL-free workers; only where they run), and the path the env
chooses at that size. ``--slosh``: slosh states stepped in lockstep groups. Best of three
blocks of ``--seconds`` each, the paths' blocks interleaved. These figures set the
crossovers ``PLANT_PATH_MIN_ROWS`` and ``ROWS_PATH_MIN_ROWS``; compare only figures of one
run.
"""

from __future__ import annotations

import argparse

from bench_train import _rates


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--envs", type=int, nargs="+", default=[16, 32, 64, 128, 192, 256, 1024])
    parser.add_argument("--slosh", action="store_true", help="slosh states, in lockstep groups")
    parser.add_argument("--seconds", type=float, default=1.5, help="block length (1.5 s)")
    args = parser.parse_args(argv)
    if args.seconds <= 0 or any(n < 1 for n in args.envs):
        raise SystemExit("--seconds and --envs must be positive")

    from spaceplane_env.envs._vehicle import plant_path_runs
    from spaceplane_env.sb3 import make_vec_env

    kw = {"mach": [5.0, 20.0]}
    if args.slosh:
        kw.update(slosh=True, slosh_lockstep=True)
    paths = ["serial", "rows"]
    probe = make_vec_env(1, seed=0, **kw).venv.fleet
    if plant_path_runs(probe.nx, probe.lockstep):
        paths.append("plant")
    what = " with slosh (lockstep)" if args.slosh else ""
    print(f"env-steps/s by step path, TVCAttitude-v0{what}")
    print(f"{'num_envs':>9} " + " ".join(f"{p:>9}" for p in paths) + f" {'chosen':>8}")
    for n in args.envs:
        venvs = []
        for path in paths:
            venv = make_vec_env(n, seed=0, **kw)
            chosen = venv.venv.fleet.step_path
            venv.venv.fleet.use_step_path(path)
            venvs.append(venv)
        rates = _rates(venvs, args.seconds)
        print(f"{n:>9} " + " ".join(f"{r:>9,.0f}" for r in rates) + f" {chosen:>8}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
