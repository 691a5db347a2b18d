"""Whether two checkouts fly the plant to the same bits: slosh rollouts and lockstep batches.

    .venv/bin/python benchmarks/trajectory_bits.py --reference DIR

Runs, in this checkout and in ``DIR`` (e.g. ``git worktree add DIR <commit>``), a 40-step
``Plant.step`` rollout with slosh on (the one-vehicle path) and 20 steps of a 5-vehicle slosh
batch (the lockstep path) at Mach 7 and 15 from a perturbed state, and prints per case whether
the states are identical or their largest difference. For refactors that must not change a
bit of the slosh dynamics, which no frozen test records.
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

from side_by_side import run_in

ROOT = Path(__file__).resolve().parents[1]

_CHILD = r"""
import sys, numpy as np
from spaceplane_env.dynamics import Plant
out = {}
for mach in (7.0, 15.0):
    p = Plant.from_config(mach, slosh=True)
    x = p.initial_state()
    x[3:6] = (0.02, -0.01, 0.03)
    x[15:] += 1e-3 * np.arange(x.size - 15)
    u = np.zeros(7); u[0] = 0.01; u[3] = -0.02
    xs = [x]
    for _ in range(40):
        x = p.step(x, u); xs.append(x)
    out[f"rollout M{mach:g}"] = np.array(xs)
    X = np.tile(xs[0], (5, 1)); X[:, 3] += np.linspace(0, 0.01, 5)
    U = np.tile(u, (5, 1))
    for _ in range(20):
        X = np.asarray(p.step_batch(X, U)[0])
    out[f"lockstep batch M{mach:g}"] = X
np.savez(sys.argv[1], **out)
"""


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--reference", type=Path, required=True, help="the other checkout")
    args = parser.parse_args()
    import numpy as np

    with tempfile.TemporaryDirectory() as tmp:
        files = {}
        for label, tree in (("this", ROOT), ("reference", args.reference.resolve())):
            files[label] = Path(tmp) / f"{label}.npz"
            run_in(tree, ["-c", _CHILD, str(files[label])], "trajectory_bits")
        a, b = np.load(files["this"]), np.load(files["reference"])
        result = {}
        for k in a.files:
            same = np.array_equal(a[k], b[k])
            result[k] = "identical" if same else f"max |diff| {np.max(np.abs(a[k] - b[k])):.3e}"
        print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
