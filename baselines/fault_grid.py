"""Random grids of fault cases flown on TVCAttitude-v1's vector env: does a policy keep control,
meet the envelope and the recovery criterion, cut only what it must, and how fast does it
detect?

    spaceplane fault-grid stuck --cases 1000 [--policy indi-ft] [--seed 0] [--out results]
    spaceplane fault-grid engine-out --cases 300
    spaceplane fault-grid false-alarm --cases 10000

Grids (:data:`GRIDS`), each case a design point (Mach uniform on the env's 0.25 grid in
[5, 20]), a 1 deg step in
alpha, beta or bank (at t = 0) and a fault scenario:

* ``stuck``: one engine stuck, angles uniform within the +-4 deg limits with the four corners
  of every engine included (a tenth of the cases), onset uniform in 0-6 s;
* ``engine-out``: one engine out at an onset uniform in 0-6 s;
* ``false-alarm``: no fault that calls for a cut: nominal, thrust deviations of one or all
  engines uniform in +-20 % (onset 0-6 s), gyro noise 0.005-0.05 deg/s, angular-acceleration
  noise 0.1-1 deg/s^2, in equal shares; any cut or stuck/out detection is a false alarm.

Cases are drawn from ``numpy.random.default_rng(seed)``; the episodes of one task run as
sub-envs of one batched vector env (``record_trace`` on; metrics from
:meth:`spaceplane_env.envs.core.Fleet.episode_metrics`, the recovery criterion for faults
after the step). Each row of the result: the case, ``success``, ``lost_control``,
``recovered``, ``recovery_time``, the engines cut and each detection's delay after the onset.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["GRIDS", "Case", "draw_cases", "run_grid", "summarize", "write_rows"]

GRIDS = ("stuck", "engine-out", "false-alarm")
TASKS = ("alpha=1", "beta=1", "sigma=1")


@dataclass(frozen=True)
class Case:
    """One episode of a grid: design point, task and fault scenario (the fault grammar's
    dicts, angles in deg, times in s)."""

    mach: float
    task: str
    faults: tuple = field(default_factory=tuple)
    kind: str = "nominal"

    def onset_s(self) -> float | None:
        return min((f.get("onset_s", 0.0) for f in self.faults), default=None)


def draw_cases(grid: str, n: int, seed: int = 0, limit_deg: float = 4.0) -> list[Case]:
    """``n`` cases of ``grid`` (one of :data:`GRIDS`) from ``default_rng(seed)``."""
    if grid not in GRIDS:
        raise ValueError(f"grid must be one of {GRIDS}, got {grid!r}")
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"--cases must be an integer >= 1, got {n!r}")
    rng = np.random.default_rng(seed)
    cases = []
    corners = [
        (e, se * limit_deg, sp * limit_deg) for e in (1, 2, 3) for se in (1, -1) for sp in (1, -1)
    ]
    for i in range(n):
        # the env's own Mach grid (config mach_grid_step, 0.25): each design point is built once
        mach = 5.0 + 0.25 * int(rng.integers(0, 61))
        task = TASKS[int(rng.integers(3))]
        onset = round(float(rng.uniform(0.0, 6.0)), 3)
        if grid == "stuck":
            if i < len(corners) * max(1, n // (10 * len(corners))) and n >= len(corners):
                e, eps, psi = corners[i % len(corners)]
            else:
                e = int(rng.integers(1, 4))
                eps = round(float(rng.uniform(-limit_deg, limit_deg)), 3)
                psi = round(float(rng.uniform(-limit_deg, limit_deg)), 3)
            f = {
                "type": "stuck_nozzle",
                "engine": e,
                "eps_deg": eps,
                "psi_deg": psi,
                "onset_s": onset,
            }
            cases.append(Case(mach, task, (f,), "stuck_nozzle"))
        elif grid == "engine-out":
            f = {"type": "engine_out", "engine": int(rng.integers(1, 4)), "onset_s": onset}
            cases.append(Case(mach, task, (f,), "engine_out"))
        else:
            kind = ("nominal", "thrust_one", "thrust_all", "gyro_noise", "wdot_noise")[i % 5]
            if kind == "nominal":
                faults = ()
            elif kind == "thrust_one":
                faults = (
                    {
                        "type": "thrust_deviation",
                        "engine": int(rng.integers(1, 4)),
                        "scale": round(float(rng.uniform(0.8, 1.2)), 4),
                        "onset_s": onset,
                    },
                )
            elif kind == "thrust_all":
                s = round(float(rng.uniform(0.8, 1.2)), 4)
                faults = ({"type": "thrust_deviation", "scale": s, "onset_s": onset},)
            elif kind == "gyro_noise":
                std = round(float(rng.uniform(0.005, 0.05)), 4)
                faults = ({"type": "sensor_noise", "signal": "rates", "std": std},)
            else:
                std = round(float(rng.uniform(0.1, 1.0)), 3)
                faults = ({"type": "sensor_noise", "signal": "angular_acceleration", "std": std},)
            cases.append(Case(mach, task, faults, kind))
    return cases


def run_grid(
    cases: list[Case], policy: str = "indi-ft", batch: int = 500, seed: int = 0
) -> list[dict]:
    """Fly ``cases`` with ``policy`` (any name of :func:`baselines.policies.make_policy`) on
    TVCAttitude-v1 in ``action_mode="gimbal_cutoff"`` (roll-capable assignment), ``batch``
    sub-envs at a time; one result row per case, in order."""
    import gymnasium as gym

    from baselines.policies import make_policy
    from spaceplane_env.envs import ENV_ID_V1, MAX_EPISODE_STEPS
    from spaceplane_env.envs.episodes import run_vector_episodes

    if isinstance(batch, bool) or not isinstance(batch, int) or batch < 1:
        raise ValueError(f"batch must be an integer >= 1, got {batch!r}")
    rows: list[dict | None] = [None] * len(cases)
    by_task: dict[str, list[int]] = {}
    for i, c in enumerate(cases):
        by_task.setdefault(c.task, []).append(i)
    for task, idx in by_task.items():
        for b0 in range(0, len(idx), batch):
            part = idx[b0 : b0 + batch]
            n = len(part)
            vec = gym.make_vec(
                ENV_ID_V1,
                num_envs=n,
                mach=[[cases[i].mach, cases[i].mach] for i in part],  # per sub-env
                task=task,
                action_mode="gimbal_cutoff",
                allocation="roll-tvc",
                faults=[list(cases[i].faults) for i in part],
                record_trace=True,
            )
            pol = make_policy(policy, vec)
            fleet = vec.unwrapped.fleet

            def row_of(k, _ret, part=part, fleet=fleet, pol=pol):
                return _row(cases[part[k]], fleet, k, pol)

            got, _ = run_vector_episodes(
                vec,
                lambda obs, start, pol=pol: pol.predict(obs, episode_start=start)[0],
                seed=seed + b0,
                on_end=row_of,
                max_steps=MAX_EPISODE_STEPS,
            )
            for k, r in enumerate(got):
                rows[part[k]] = r
            vec.close()
    return rows  # type: ignore[return-value]


def _row(case: Case, fleet, k: int, pol) -> dict:
    m = fleet.episode_metrics(k)
    cuts = [d["engine"] for _, name, d in fleet.events[k] if name == "engine_cutoff"]
    onset = case.onset_s()
    delays = {}
    for d in pol.detections(k):
        key = f"delay_{d['kind']}_s"
        if key not in delays and onset is not None:
            delays[key] = round(d["t_s"] - onset, 6)
    return {
        "kind": case.kind,
        "mach": case.mach,
        "task": case.task,
        "faults": json.dumps(list(case.faults)),
        "success": bool(m["success"]),
        "lost_control": bool(m["lost_control"]),
        "recovered": m.get("recovered"),
        "recovery_time": m.get("recovery_time"),
        "settling_time": m["settling_time"],
        "cuts": cuts,
        "detections": [(d["kind"], d["engine"]) for d in pol.detections(k)],
        **delays,
    }


def summarize(rows: list[dict]) -> dict:
    """Counts over a grid's rows: cases, kept control, success (envelope and recovery),
    cases with a cut, cases with a stuck/out detection, and each detection kind's delay
    (median, maximum) [s]."""
    n = len(rows)
    out = {
        "cases": n,
        "kept_control": sum(not r["lost_control"] for r in rows),
        "success": sum(bool(r["success"]) for r in rows),
        "with_cut": sum(bool(r["cuts"]) for r in rows),
        "with_detection": sum(
            any(k in ("stuck_nozzle", "engine_out") for k, _ in r["detections"]) for r in rows
        ),
    }
    keys = sorted({k for r in rows for k in r if k.startswith("delay_")})
    for key in keys:
        v = np.array([r[key] for r in rows if key in r])
        out[key] = {"n": int(v.size), "median": float(np.median(v)), "max": float(v.max())}
    return out


def write_rows(rows: list[dict], path: Path) -> None:
    """The rows as CSV (lists as JSON text)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    keys: list[str] = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: json.dumps(v) if isinstance(v, list) else v for k, v in r.items()})
