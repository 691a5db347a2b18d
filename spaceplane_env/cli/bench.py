"""``spaceplane bench NAME [ARGS...]``: run a benchmark script of ``benchmarks/``.

Each script prints its figures beside a reference measured in the same run (NASA's ``cea``,
Gymnasium's Acrobot-v1, the episode without recording); arguments after NAME go to the script
(``spaceplane bench plant -- --batch 256``). ``all`` runs every script in turn with its defaults.
The scripts live in the repository (``benchmarks/``), next to ``configs/``.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

BENCHMARKS = {
    "propulsion": "bench_propulsion.py",
    "mass": "bench_mass.py",
    "plant": "bench_plant.py",
    "env": "bench_env.py",
    "recording": "bench_recording.py",
    "threads": "bench_threads.py",
    "compile": "bench_compile.py",
}


def _bench_dir() -> Path:
    path = Path(__file__).resolve().parents[2] / "benchmarks"
    if not path.is_dir():
        raise ValueError(f"benchmarks folder not found at {path}: run from a repository checkout")
    return path


def run(args: argparse.Namespace) -> int:
    folder = _bench_dir()
    names = list(BENCHMARKS) if args.name == "all" else [args.name]
    extra = [a for a in args.args if a != "--"]
    if args.name == "all" and extra:
        raise ValueError("script arguments are only accepted with one benchmark NAME, not 'all'")
    rc = 0
    for name in names:
        print(f"== spaceplane bench {name}", flush=True)
        done = subprocess.run([sys.executable, str(folder / BENCHMARKS[name]), *extra])
        rc = rc or done.returncode
    return rc


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "bench",
        help="run a speed benchmark (figures beside a reference measured in the same run)",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("name", choices=[*BENCHMARKS, "all"], help="which benchmark")
    parser.add_argument("args", nargs=argparse.REMAINDER, help="arguments for the script")
    parser.set_defaults(func=run)
