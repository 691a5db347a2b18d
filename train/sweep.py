"""Seeds x hyperparameter grids, one training run each, locally or as Ray tasks.

::

    python -m train.sweep --config configs/sweep/NAME.yaml --backend {local,ray} [--address ADDR]
        [--out DIR] [--total-timesteps N]

A sweep file names the algorithm, the env id, the hyperparameter file the runs start from, the
seeds, a grid (every combination of the listed values is one configuration; each is trained
once per seed) and fixed overrides, and the evaluation that ends the sweep::

    algo: ppo
    env: spaceplane_env/TVCAttitude-v0
    config: configs/train/ppo_residual_rolltvc.yaml   # relative to the package's configs/
    total_timesteps: 400000
    seeds: [0, 1, 2]
    grid: {learning_rate: [1.0e-4, 3.0e-4]}
    overrides: {eval_freq: 20000}
    evaluate: {suite: heldout, mach: [5.0, 10.0, 15.0, 20.0], seeds: [0, 1]}

Every run writes its own folder ``OUT/RUN`` (``RUN`` = the grid values and the seed, e.g.
``learning_rate-0.0001_seed0``) with what :func:`train.train.train` writes there (config,
models, monitor, curves). A run that fails is reported (``OUT/RUN/error.txt``, and in the
summary) and the others go on; a rerun skips every run whose ``config.yaml`` says ``done``.
At the end :func:`train.evaluate.evaluate` scores the best model of every finished run on the
``evaluate`` suite, into ``OUT/evaluation/`` (``summary.md`` and the CSV tables), and
``OUT/sweep.yaml`` lists the runs with their status.

``--backend local`` trains the runs one after another in this process; ``--backend ray``
submits each as a Ray task (``--address``: an existing cluster, e.g. ``auto`` or
``ray://host:10001``; without it a local Ray instance is started), each task asking for one
CPU. Ray is an optional dependency (the ``cluster`` extra).
"""

from __future__ import annotations

import argparse
import itertools
import traceback
from pathlib import Path
from typing import Any

import yaml

from spaceplane_env.resources import config_path, resolve

BACKENDS = ("local", "ray")
_KEYS = ("algo", "env", "config", "total_timesteps", "seeds", "grid", "overrides", "evaluate")


def load_sweep(path: str | Path) -> dict[str, Any]:
    """The sweep file, checked: unknown keys, empty seeds or grid values are refused."""
    p = resolve(path)
    spec = yaml.safe_load(Path(p).read_text()) or {}
    if not isinstance(spec, dict):
        raise ValueError(f"sweep file {p}: expected a mapping, got {type(spec).__name__}")
    unknown = sorted(set(spec) - set(_KEYS))
    if unknown:
        raise ValueError(f"sweep file {p}: unknown key(s) {unknown}; allowed {list(_KEYS)}")
    from train.config import ALGOS

    if spec.get("algo") not in ALGOS:
        raise ValueError(f"sweep file {p}: algo must be one of {ALGOS}, got {spec.get('algo')!r}")
    seeds = spec.get("seeds", [0])
    if not seeds or not all(isinstance(s, int) and s >= 0 for s in seeds):
        raise ValueError(f"sweep file {p}: seeds must be a non-empty list of integers >= 0")
    grid = spec.get("grid") or {}
    if not isinstance(grid, dict) or any(not isinstance(v, list) or not v for v in grid.values()):
        raise ValueError(f"sweep file {p}: grid must map names to non-empty lists of values")
    steps = spec.get("total_timesteps")
    if steps is not None and (not isinstance(steps, int) or steps < 1):
        raise ValueError(f"sweep file {p}: total_timesteps must be an integer >= 1")
    out = dict(spec)
    out["seeds"] = list(seeds)
    out["grid"] = grid
    out["overrides"] = dict(spec.get("overrides") or {})
    out["evaluate"] = dict(spec.get("evaluate") or {})
    out["env"] = spec.get("env", "spaceplane_env/TVCAttitude-v0")
    out["source"] = str(p)
    return out


def _value_text(v: Any) -> str:
    return str(v).replace("/", "-").replace(" ", "")


def runs_of(spec: dict[str, Any]) -> list[dict[str, Any]]:
    """Every (grid combination, seed) of the sweep: name, seed and hyperparameter overrides."""
    names = sorted(spec["grid"])
    combos = itertools.product(*(spec["grid"][k] for k in names)) if names else [()]
    out = []
    for combo in combos:
        values = dict(zip(names, combo, strict=True))
        label = "_".join(f"{k}-{_value_text(v)}" for k, v in values.items())
        for seed in spec["seeds"]:
            name = f"{label}_seed{seed}" if label else f"seed{seed}"
            out.append({"name": name, "seed": seed, "overrides": {**spec["overrides"], **values}})
    return out


def _done(run_dir: Path) -> bool:
    cfg = run_dir / "config.yaml"
    if not cfg.is_file():
        return False
    try:
        return (yaml.safe_load(cfg.read_text()) or {}).get("status") == "done"
    except yaml.YAMLError:
        return False


def train_one(spec: dict[str, Any], run: dict[str, Any], out: str) -> dict[str, Any]:
    """Train one run of the sweep into ``out/NAME``; returns its status (never raises: a
    failure is reported in the result and in ``error.txt``)."""
    from train.train import train

    run_dir = Path(out) / run["name"]
    if _done(run_dir):
        return {"name": run["name"], "status": "skipped (done)", "dir": str(run_dir)}
    run_dir.mkdir(parents=True, exist_ok=True)
    config = spec.get("config")
    try:
        train(
            spec["algo"],
            spec["env"],
            config_path("train", f"{spec['algo']}.yaml") if config is None else config,
            run["seed"],
            spec.get("total_timesteps"),
            run_dir,
            run["overrides"],
            progress=False,
            command=f"python -m train.sweep --config {spec['source']} (run {run['name']})",
        )
    except Exception as exc:  # a failed run is reported; the sweep goes on
        (run_dir / "error.txt").write_text(traceback.format_exc())
        return {"name": run["name"], "status": f"failed: {type(exc).__name__}: {exc}"}
    (run_dir / "error.txt").unlink(missing_ok=True)
    return {"name": run["name"], "status": "done", "dir": str(run_dir)}


def _run_local(spec, runs, out) -> list[dict[str, Any]]:
    results = []
    for run in runs:
        res = train_one(spec, run, out)
        print(f"{res['name']}: {res['status']}", flush=True)
        results.append(res)
    return results


def _run_ray(spec, runs, out, address: str | None) -> list[dict[str, Any]]:
    from spaceplane_env.extras import require

    ray = require("ray", "train.sweep --backend ray")
    started = not ray.is_initialized()
    if started:
        ray.init(address=address, include_dashboard=False, log_to_driver=False)
    try:
        task = ray.remote(num_cpus=1)(train_one)
        pending = {task.remote(spec, run, str(Path(out).resolve())): run for run in runs}
        results = []
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            run = pending.pop(ready[0])
            try:
                res = ray.get(ready[0])
            except Exception as exc:  # the worker itself died
                res = {"name": run["name"], "status": f"failed: {type(exc).__name__}: {exc}"}
            print(f"{res['name']}: {res['status']}", flush=True)
            results.append(res)
        order = {r["name"]: i for i, r in enumerate(runs)}
        return sorted(results, key=lambda r: order[r["name"]])
    finally:
        if started:
            ray.shutdown()


def sweep(
    config: str | Path,
    backend: str = "local",
    address: str | None = None,
    out: str | Path | None = None,
    total_timesteps: int | None = None,
) -> Path:
    """Run the sweep of ``config``; returns its output folder (contents in the module doc)."""
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if address is not None and backend != "ray":
        raise ValueError("--address needs --backend ray")
    spec = load_sweep(config)
    if total_timesteps is not None:
        if not isinstance(total_timesteps, int) or total_timesteps < 1:
            raise ValueError(f"total_timesteps must be an integer >= 1, got {total_timesteps!r}")
        spec["total_timesteps"] = total_timesteps
    out = Path(out) if out is not None else Path("runs") / "sweep" / Path(spec["source"]).stem
    out.mkdir(parents=True, exist_ok=True)
    runs = runs_of(spec)
    if backend == "local":
        results = _run_local(spec, runs, str(out))
    else:
        results = _run_ray(spec, runs, str(out), address)
    finished = [r for r in results if r["status"] == "done" or r["status"].startswith("skip")]
    ev = spec["evaluate"]
    table = None
    if finished:
        from train.evaluate import evaluate

        policies = [f"{r['name']}={out / r['name']}" for r in finished]
        paths = evaluate(
            policies,
            suite=ev.get("suite", "validation"),
            machs=list(ev.get("mach", [5.0, 10.0, 15.0, 20.0])),
            seeds=list(ev.get("seeds", [0])),
            out=out / "evaluation",
            env_id=spec["env"],
            command=f"python -m train.sweep --config {spec['source']}",
        )
        table = str(paths["markdown"])
    summary = {
        "sweep": spec["source"],
        "backend": backend,
        "runs": results,
        "evaluation": table,
        "failed": [r["name"] for r in results if r["status"].startswith("failed")],
    }
    (out / "sweep.yaml").write_text(yaml.safe_dump(summary, sort_keys=False))
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m train.sweep", description=__doc__.split("\n")[0]
    )
    parser.add_argument("--config", required=True, help="sweep YAML (configs/sweep/NAME.yaml)")
    parser.add_argument("--backend", choices=BACKENDS, default="local")
    parser.add_argument("--address", default=None, help="Ray cluster address (backend ray)")
    parser.add_argument("--out", default=None, help="output folder (runs/sweep/NAME)")
    parser.add_argument("--total-timesteps", type=int, default=None, help="per run")
    args = parser.parse_args(argv)
    out = sweep(args.config, args.backend, args.address, args.out, args.total_timesteps)
    summary = yaml.safe_load((out / "sweep.yaml").read_text())
    for r in summary["runs"]:
        print(f"  {r['name']}: {r['status']}")
    if summary["evaluation"]:
        print(f"evaluation table: {summary['evaluation']}")
    print(f"wrote {out}")
    return 1 if summary["failed"] else 0


if __name__ == "__main__":
    from train import _cli

    raise SystemExit(_cli.run(main, "python -m train.sweep"))
