"""Cold start: the first env step on a machine whose numba cache is empty.

    .venv/bin/python benchmarks/bench_compile.py [--reference CHECKOUT] [--top 15] [--slosh]
        [--lockstep]

Each measurement runs in a fresh interpreter with an empty ``NUMBA_CACHE_DIR``: import,
``gymnasium.make("spaceplane_env/TVCAttitude-v0", mach=15)`` and ``reset``, an INDI policy, and
one ``env.step`` (what a fresh container, CI run, notebook or Ray worker pays before anything
moves). It prints the wall time of each phase, the compile time numba reports for it, and the
functions whose own compilation (nested compilations subtracted) took longest. ``--lockstep``
adds the plant's first lockstep batch of slosh vehicles (the lane code of
``dynamics/lanes.py`` and ``dynamics/slosh_lanes.py``) as a last phase.

``--reference CHECKOUT`` runs the same measurement on another checkout of the project (for
example ``git worktree add /tmp/old <commit>``) in the same run, imported through
``PYTHONPATH``, and prints both side by side: machines here differ in speed by 3x or more, so
only figures from one run compare.
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

from side_by_side import run_in

ROOT = Path(__file__).resolve().parents[1]

# Runs in the child interpreter (BENCH: this script's folder, for compile_events); prints one
# JSON line.
_CHILD = r"""
import json, sys, time
t0 = time.perf_counter()
sys.path.insert(0, BENCH)
from compile_events import CompileRecorder
rec = CompileRecorder.install()
import gymnasium as gym
import spaceplane_env  # noqa: F401
from baselines.policies import make_policy
t1 = time.perf_counter(); rec.phase = "make+reset"
env = gym.make("spaceplane_env/TVCAttitude-v0", mach=15.0, slosh=SLOSH)
obs, _ = env.reset(seed=0)
t2 = time.perf_counter(); rec.phase = "policy"
policy = make_policy("indi", env)
action, _ = policy.predict(obs)
t3 = time.perf_counter(); rec.phase = "first step"
env.step(action)
t4 = time.perf_counter()
phases = {"import": t1 - t0, "make+reset": t2 - t1, "policy": t3 - t2, "first step": t4 - t3}
if LOCKSTEP:
    # the plant's lockstep batch of slosh vehicles (the lane code), after the env step
    import numpy as np
    from spaceplane_env.dynamics import Plant
    rec.phase = "lockstep batch"
    p = Plant.from_config(15.0, slosh=True)
    p.step_batch(np.tile(p.initial_state(), (5, 1)), np.zeros((5, 7)))
    phases["lockstep batch"] = time.perf_counter() - t4
phases["total"] = time.perf_counter() - t0
print(json.dumps({
    "phases": phases,
    "compile": dict(rec.by_phase),
    "own": rec.own_by_function(),
}))
"""


def measure(checkout: Path, slosh: bool, lockstep: bool = False) -> dict:
    """One cold measurement of ``checkout`` in a fresh interpreter and an empty numba cache."""
    with tempfile.TemporaryDirectory(prefix="numba-cold-") as cache:
        code = (
            _CHILD.replace("BENCH", repr(str(Path(__file__).resolve().parent)))
            .replace("SLOSH", repr(bool(slosh)))
            .replace("LOCKSTEP", repr(lockstep))
        )
        out = run_in(checkout, ["-c", code], "the cold run", NUMBA_CACHE_DIR=cache)
    return json.loads(out.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--reference", type=Path, help="another checkout to measure beside")
    parser.add_argument("--top", type=int, default=15, help="slowest functions to list (15)")
    parser.add_argument("--slosh", action="store_true", help="the env with slosh on")
    parser.add_argument(
        "--lockstep",
        action="store_true",
        help="then the plant's first lockstep batch of slosh vehicles (the lane code)",
    )
    args = parser.parse_args(argv)
    if args.reference is not None and not (args.reference / "spaceplane_env").is_dir():
        raise SystemExit(f"--reference {args.reference}: not a checkout of spaceplane_env")
    runs = {"this checkout": measure(ROOT, args.slosh, args.lockstep)}
    if args.reference is not None:
        runs[f"reference {args.reference}"] = measure(args.reference, args.slosh, args.lockstep)
    names = list(runs)
    print(f"cold first step (empty NUMBA_CACHE_DIR), slosh {'on' if args.slosh else 'off'}:")
    print(f"{'phase':<14}" + "".join(f"{n[:34]:>36}" for n in names))
    phases = ["import", "make+reset", "policy", "first step"]
    phases += ["lockstep batch", "total"] if args.lockstep else ["total"]
    for ph in phases:
        cells = []
        for n in names:
            r = runs[n]
            c = r["compile"].get(ph)
            cells.append(f"{r['phases'][ph]:8.1f} s" + (f" ({c:5.1f} s compile)" if c else ""))
        print(f"{ph:<14}" + "".join(f"{c:>36}" for c in cells))
    if len(names) == 2:
        a, b = (runs[n]["phases"]["total"] for n in names)
        print(f"total: {a:.1f} s against {b:.1f} s, {a / b:.2f} of the reference")
    for n in names:
        print(f"\n{n}: functions by their own compile time")
        for name, sec in runs[n]["own"][: args.top]:
            print(f"  {sec:6.2f} s  {name}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
