"""Run benchmark scripts of this checkout and of a reference checkout side by side.

    git worktree add /tmp/ref <commit>
    .venv/bin/python benchmarks/side_by_side.py --reference /tmp/ref plant env -- --seconds 2

Each named benchmark (``benchmarks/bench_NAME.py``) runs ``--rounds`` times in each checkout,
alternating (this, reference, this, reference, ...), with the same interpreter and arguments
and that checkout first on ``PYTHONPATH``, so both see the same machine load; each run's output
is printed under its label. Machines here differ in speed by 3x or more and a shared machine's
speed drifts within minutes: only figures of one such run compare. A warm-up run per checkout
fills its numba cache first (compile time is ``bench_compile.py``'s subject, not these).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run_in(checkout: Path, argv: list[str], what: str, **env_extra: str) -> str:
    """Stdout of ``python ARGV`` run in ``checkout`` with it first on ``PYTHONPATH`` (and
    ``env_extra`` in the environment); SystemExit with the tail of stderr if it fails."""
    env = dict(os.environ, PYTHONPATH=str(checkout), **env_extra)
    out = subprocess.run(
        [sys.executable, *argv], cwd=checkout, env=env, capture_output=True, text=True, check=False
    )
    if out.returncode != 0:
        raise SystemExit(f"{what} in {checkout} failed:\n{out.stderr[-4000:]}")
    return out.stdout


def checkouts_of(reference: Path) -> dict[str, Path]:
    """``{"this": this checkout, "reference": reference}``, both checked to be checkouts."""
    checkouts = {"this": ROOT, "reference": reference.resolve()}
    for label, path in checkouts.items():
        if not (path / "spaceplane_env").is_dir():
            raise SystemExit(f"{label} checkout {path}: not a checkout of spaceplane_env")
    return checkouts


def _run(checkout: Path, script: str, args: list[str]) -> str:
    return run_in(checkout, [str(checkout / "benchmarks" / script), *args], script)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--reference", type=Path, required=True, help="the other checkout")
    parser.add_argument("--rounds", type=int, default=2, help="runs per checkout (2)")
    parser.add_argument("--no-warm-up", action="store_true", help="skip the warm-up runs")
    parser.add_argument("names", nargs="+", help="benchmarks: propulsion, mass, plant, ...")
    parser.add_argument("args", nargs=argparse.REMAINDER, help="-- then the scripts' arguments")
    ns = parser.parse_args(argv)
    extra = [a for a in ns.args if a != "--"]
    if ns.rounds < 1:
        raise SystemExit(f"--rounds must be >= 1, got {ns.rounds}")
    checkouts = checkouts_of(ns.reference)
    for name in ns.names:
        script = f"bench_{name}.py"
        for label, path in checkouts.items():
            if not (path / "benchmarks" / script).is_file():
                raise SystemExit(f"{label} checkout has no benchmarks/{script}")
        if not ns.no_warm_up:
            for path in checkouts.values():
                _run(path, script, extra)
        for r in range(ns.rounds):
            for label, path in checkouts.items():
                print(f"===== {name} | {label} ({path}) | round {r + 1}", flush=True)
                print(_run(path, script, extra), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
