"""Campaigns of step-command episodes (thesis ch. 9): run specs, local worker pool, CSV, plots.

A campaign is a list of run specs (plain dicts, JSON-friendly); :func:`run_campaign` runs them in
local worker processes (``concurrent.futures``, the default) or as Ray tasks (``backend="ray"``,
a local Ray instance or a cluster), shows a progress bar, and returns one metrics row per run.
:func:`write_outputs` writes ``NAME.csv`` and PNG figures like the thesis's.

Campaigns (:data:`CAMPAIGNS`):

* ``nominal``: 1 and 5 deg steps in alpha, beta and bank at the 16 design points (Figs. 9.2-9.7);
* ``controllers``: every controller, 1 deg steps in alpha, beta and bank, 16 design points;
* ``thrust-mc``: thrust magnitude of all engines uniform in +-20 %, ``--runs`` runs (1000) at
  M15, 1 deg alpha and bank steps (Figs. 9.8-9.9);
* ``fluctuation``: sine thrust fluctuation +-20 %, periods 0.1, 1, 10, 50 s, M15 (Fig. 9.10);
* ``engine-out``: nominal and each engine out, 1 deg steps in alpha, beta, bank, M15
  (Figs. 9.11-9.16);
* ``stuck``: each engine stuck at (0, 0) and (4, 4) deg, 1 deg alpha and bank steps, M15
  (Fig. 9.17): the thesis assignment (not told of the fault), the fault-aware roll-capable one
  holding the stuck engine ("no shutdown"), and the fault-aware roll-capable one with the
  stuck-engine shutdown of :func:`spaceplane_env.allocation.plan_shutdowns` (column
  ``shutdown_engines``);
* ``stuck-grid``: each engine stuck at (+-4, +-4), (2, 2), (0, 4), (4, 0) and (-3, 2) deg at
  the 16 design points, 1 deg alpha, beta and bank steps, fault-aware roll-capable assignment
  with the shutdown (1152 runs; the plot shows success and shut-downs per Mach number);
* ``noise``: INDI angular-acceleration noise 0, 0.01, 0.1, 1 deg/s^2 (1 sigma), M15 (Fig. 9.26);
* ``slosh``: slosh off and on in the simulated vehicle (the controller's nominal model has no
  slosh), 1 deg alpha and bank steps at the 16 design points.

* ``tank-mc``: each tank's position uniform within +-1 m in x, y and z, ``--runs`` runs at M15,
  1 deg alpha, beta and bank steps (Figs. 9.18-9.20). Every run builds its own mass model
  (about 3 s), so 1000 runs take about 50 CPU minutes;
* ``sequence``: tank emptying sequences ``[1,2],3`` (nominal), ``1,2,3`` and ``2,1,3`` at M15,
  1 deg alpha, beta and bank steps (Fig. 9.21).

In ``tank-mc`` and ``sequence`` only the simulated vehicle changes; the controller keeps the
nominal model (as the thesis's gains were tuned for the nominal case).
"""

from __future__ import annotations

import csv
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from spaceplane_env.extras import require
from spaceplane_env.resources import config_path

__all__ = ["BACKENDS", "CAMPAIGNS", "campaign_specs", "run_campaign", "run_spec", "write_outputs"]

CAMPAIGNS = (
    "nominal",
    "controllers",
    "thrust-mc",
    "fluctuation",
    "engine-out",
    "stuck",
    "stuck-grid",
    "noise",
    "slosh",
    "tank-mc",
    "sequence",
)
MACHS = tuple(range(5, 21))
_CACHE: dict = {}


def _spec(**kw) -> dict:
    base = {
        "controller": "indi",
        "mach": 15.0,
        "axis": "alpha",
        "deg": 1.0,
        "faults": [],
        "allocation": "thesis",
        "fault_aware": False,
        "fdi": "none",
        "shutdown": True,
        "noise_degps2": 0.0,
        "seed": 0,
        "duration_s": 10.0,
        "trace": False,
        "slosh": False,
        "mass": None,
        "case": "",
    }
    base.update(kw)
    return base


def campaign_specs(
    name: str,
    controller: str = "indi",
    runs: int = 1000,
    seed: int = 0,
    allocation: str = "thesis",
) -> list[dict]:
    """The run specs of campaign ``name`` (see the module docstring); ``allocation`` applies to
    every campaign but ``stuck`` and ``stuck-grid``, which fix their own."""
    specs = _campaign_specs(name, controller, runs, seed)
    if allocation not in ("thesis", "roll-tvc"):
        raise ValueError(f"allocation must be 'thesis' or 'roll-tvc', got {allocation!r}")
    if name not in ("stuck", "stuck-grid"):
        for s in specs:
            s["allocation"] = allocation
    return specs


def _campaign_specs(name: str, controller: str, runs: int, seed: int) -> list[dict]:
    if name not in CAMPAIGNS:
        raise ValueError(f"campaign must be one of {CAMPAIGNS}, got {name!r}")
    if runs < 1:
        raise ValueError(f"runs must be >= 1, got {runs}")
    c = controller
    if name == "nominal":
        return [
            _spec(controller=c, mach=float(m), axis=ax, deg=d, trace=True, case=f"{ax} {d:g} deg")
            for d in (1.0, 5.0)
            for ax in ("alpha", "beta", "sigma")
            for m in MACHS
        ]
    if name == "controllers":
        from baselines.simulate import CONTROLLERS

        return [
            _spec(controller=k, mach=float(m), axis=ax, case=k)
            for k in CONTROLLERS
            for ax in ("alpha", "beta", "sigma")
            for m in MACHS
        ]
    if name == "thrust-mc":
        rng = np.random.default_rng(seed)
        scales = rng.uniform(0.8, 1.2, runs)
        return [
            _spec(controller=c, axis=ax, faults=[f"thrust:{s:.6f}"], case=f"{ax}", seed=i)
            for ax in ("alpha", "sigma")
            for i, s in enumerate(scales)
        ]
    if name == "fluctuation":
        return [
            _spec(
                controller=c,
                axis=ax,
                faults=[f"fluctuation:0.2:{p:g}"],
                trace=True,
                case=f"period {p:g} s",
            )
            for ax in ("alpha", "sigma")
            for p in (0.1, 1.0, 10.0, 50.0)
        ]
    if name == "engine-out":
        cases = [[]] + [[f"engine-out:{e}"] for e in (1, 2, 3)]
        return [
            _spec(controller=c, axis=ax, faults=f, trace=True, case=(f[0] if f else "nominal"))
            for ax in ("alpha", "beta", "sigma")
            for f in cases
        ]
    if name == "stuck":
        out = []
        variants = (
            ("thesis", False, False, ""),
            ("roll-tvc", True, False, " no shutdown"),
            ("roll-tvc", True, True, ""),
        )
        for alloc, aware, shut, tag in variants:
            for ang in (0.0, 4.0):
                for e in (1, 2, 3):
                    for ax in ("alpha", "sigma"):
                        f = [f"stuck:{e}:{ang:g}:{ang:g}"]
                        out.append(
                            _spec(
                                controller=c,
                                axis=ax,
                                faults=f,
                                allocation=alloc,
                                fault_aware=aware,
                                shutdown=shut,
                                trace=True,
                                case=f"{f[0]} {alloc}{tag}",
                            )
                        )
        return out
    if name == "stuck-grid":
        angles = ((4, 4), (-4, -4), (4, -4), (-4, 4), (2, 2), (0, 4), (4, 0), (-3, 2))
        return [
            _spec(
                controller=c,
                mach=float(m),
                axis=ax,
                faults=[f"stuck:{e}:{a:g}:{b:g}"],
                allocation="roll-tvc",
                fault_aware=True,
                case=f"engine {e}",
            )
            for m in MACHS
            for e in (1, 2, 3)
            for a, b in angles
            for ax in ("alpha", "beta", "sigma")
        ]
    if name == "tank-mc":
        rng = np.random.default_rng(seed)
        out = []
        for i in range(runs):
            shift = np.round(rng.uniform(-1.0, 1.0, (3, 3)), 6).tolist()
            for ax in ("alpha", "beta", "sigma"):
                out.append(
                    _spec(controller=c, axis=ax, mass={"tank_shift_m": shift}, seed=i, case=ax)
                )
        return out
    if name == "sequence":
        return [
            _spec(controller=c, axis=ax, mass={"sequence": seq}, trace=True, case=f"seq {seq}")
            for ax in ("alpha", "beta", "sigma")
            for seq in ("[1,2],3", "1,2,3", "2,1,3")
        ]
    if name == "slosh":
        return [
            _spec(
                controller=c,
                mach=float(m),
                axis=ax,
                slosh=sl,
                case=f"slosh {'on' if sl else 'off'}",
            )
            for sl in (False, True)
            for ax in ("alpha", "sigma")
            for m in MACHS
        ]
    return [
        _spec(controller="indi", noise_degps2=n, seed=seed, trace=True, case=f"noise {n:g}")
        for n in (0.0, 0.01, 0.1, 1.0)
    ]


def _built(mach: float, controller: str, allocation: str):
    from baselines.model import NominalModel
    from baselines.simulate import load_controller_config, make_controller
    from spaceplane_env.dynamics.plant import Plant

    key = (mach, controller, allocation)
    if key not in _CACHE:
        pkey = ("plant", mach)
        if pkey not in _CACHE:
            _CACHE[pkey] = Plant.from_config(float(mach))
        cfg = _CACHE.setdefault("cfg", load_controller_config())
        model = NominalModel(_CACHE[pkey], allocation)
        _CACHE[key] = (_CACHE[pkey], model, make_controller(controller, model, cfg), cfg)
    return _CACHE[key]


def _truth(mach: float, slosh: bool):
    if not slosh:
        return None
    from spaceplane_env.dynamics.plant import Plant

    key = ("slosh", mach)
    if key not in _CACHE:
        _CACHE[key] = Plant.from_config(float(mach), slosh=True)
    return _CACHE[key]


def _mass_variant(mach: float, mass: dict):
    """A plant whose mass configuration differs from the nominal file as ``mass`` says."""
    import tempfile

    import yaml

    from spaceplane_env.dynamics.plant import Plant

    key = ("mass", mach, repr(sorted(mass.items())))
    if key in _CACHE:
        return _CACHE[key]
    last = _CACHE.get("mass_last")
    if last is not None and last[0] == key:  # consecutive specs of one Monte Carlo draw
        return last[1]
    src_path = config_path("vehicle_fssc12.yaml")
    with open(src_path) as fh:
        cfg = yaml.safe_load(fh)
    if "tank_shift_m" in mass:
        for tank, d in zip(cfg["tanks"], mass["tank_shift_m"], strict=True):
            tank["position_b_m"] = [
                float(a + b) for a, b in zip(tank["position_b_m"], d, strict=True)
            ]
    if "sequence" in mass:
        cfg["sequence"] = str(mass["sequence"])
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "vehicle_mass.yaml"
        with open(path, "w") as fh:
            yaml.safe_dump(cfg, fh)
        plant = Plant.from_config(float(mach), mass_config=path)
    if "sequence" in mass:  # few and reused
        _CACHE[key] = plant
    else:  # a Monte Carlo draw: reused by its next axes only
        _CACHE["mass_last"] = (key, plant)
    return plant


def run_spec(spec: dict) -> dict:
    """One episode; returns the spec's fields plus the metrics (and a decimated trace)."""
    if spec.get("fdi", "none") == "onboard":
        return _run_spec_onboard(spec)
    from baselines.simulate import SensorModel, accommodate, plant_faults, run_episode
    from spaceplane_env.metrics import SuccessEnvelope

    plant, model, ctrl, cfg = _built(float(spec["mach"]), spec["controller"], spec["allocation"])
    plant = _truth(float(spec["mach"]), bool(spec.get("slosh", False))) or plant
    if spec.get("mass"):
        plant = _mass_variant(float(spec["mach"]), spec["mass"])
    faults = plant_faults(plant, spec["faults"])
    acc = accommodate(
        model,
        faults,
        fault_aware=bool(spec["fault_aware"]),
        shutdown=bool(spec.get("shutdown", True)),
        config=cfg,
    )
    sensor = SensorModel(
        noise_std_radps2=float(np.deg2rad(spec["noise_degps2"])),
        rng=np.random.default_rng(int(spec["seed"])),
    )
    res = run_episode(
        ctrl,
        acc.allocator,
        plant,
        axis=spec["axis"],
        command_rad=float(np.deg2rad(spec["deg"])),
        duration_s=spec["duration_s"],
        faults=faults,
        sensor=sensor,
        envelope=SuccessEnvelope.from_dict(cfg["envelope"]),
        shutdown=acc.shutdown,
        shutdown_delay_s=acc.shutdown_delay_s,
    )
    row = {k: v for k, v in spec.items() if k not in ("trace", "mass")}
    row["shutdown_engines"] = ";".join(str(e) for e in acc.shutdown)
    mass = spec.get("mass") or {}
    if "tank_shift_m" in mass:
        for i, d in enumerate(mass["tank_shift_m"]):
            for j, xyz in enumerate("xyz"):
                row[f"tank{i + 1}_d{xyz}_m"] = d[j]
    if "sequence" in mass:
        row["sequence"] = mass["sequence"]
    row["faults"] = ";".join(spec["faults"])
    return _with_metrics(row, res.metrics, spec, res.t_s, res.theta_rad, res.u[:, :6])


def _with_metrics(row: dict, metrics: dict, spec: dict, t_s, theta_rad, gimbal_rad) -> dict:
    """``row`` with the episode's metrics (per-engine gimbal integrals as columns of their
    own) and, when the spec asks for it, a decimated trace for the figures."""
    m = dict(metrics)
    for k in ("int_eps_deg_s", "int_psi_deg_s"):
        for i, v in enumerate(m.pop(k)):
            m[f"{k[:-6]}{i + 1}_deg_s"] = v
    row.update(m)
    if spec.get("trace"):
        sl = slice(None, None, 5)
        row["_trace"] = {
            "t_s": t_s[sl],
            "theta_deg": np.rad2deg(theta_rad[sl] - theta_rad[0]),
            "u_deg": np.rad2deg(gimbal_rad[sl]),
        }
    return row


def _run_spec_onboard(spec: dict) -> dict:
    """A run with onboard fault detection: the controller finds the faults from
    TVCAttitude-v1's sensors (``baselines.fdi``), so the episode is the env's (v1, action mode
    ``gimbal_cutoff``, the spec's assignment), not the plant-level runner's; same metrics,
    ``shutdown_engines`` the engines the controller cut."""
    import gymnasium as gym

    from baselines.policies import make_policy
    from spaceplane_env.envs import ENV_ID_V1
    from spaceplane_env.envs.episodes import run_episode
    from spaceplane_env.wrappers import FaultScenario

    if spec.get("mass") or spec.get("slosh"):
        raise ValueError(
            "onboard detection flies TVCAttitude-v1, whose vehicle is the nominal one: the "
            "tank-mc, sequence and slosh campaigns' plant variants need --fdi none or oracle"
        )
    plant = _built(float(spec["mach"]), spec["controller"], spec["allocation"])[0]
    steps = max(1, round(float(spec["duration_s"]) / plant.control_dt_s))
    env = gym.make(
        ENV_ID_V1,
        mach=float(spec["mach"]),
        task=f"{spec['axis']}={spec['deg']:g}",
        action_mode="gimbal_cutoff",
        allocation=spec["allocation"],
        record_trace=True,
        max_episode_steps=steps,
        horizon_steps=steps,
    )
    faults = list(spec["faults"])
    if spec["noise_degps2"]:
        faults.append(
            {"type": "sensor_noise", "signal": "angular_acceleration", "std": spec["noise_degps2"]}
        )
    if faults:
        env = FaultScenario(env, faults)
    pol = make_policy(
        spec["controller"],
        env,
        fdi="onboard",
        allocation=spec["allocation"],
        fdi_shutdown=bool(spec.get("shutdown", True)),
    )
    tr, info, _, _ = run_episode(env, pol, seed=int(spec["seed"]))
    env.close()
    row = {k: v for k, v in spec.items() if k not in ("trace", "mass")}
    row["shutdown_engines"] = ";".join(str(e) for e in info.get("cutoffs", []))
    row["faults"] = ";".join(str(f) for f in spec["faults"])
    gimbal = np.asarray(tr.gimbal_rad).reshape(len(tr.t_s), 6)
    return _with_metrics(row, info["metrics"], spec, tr.t_s, tr.angles_rad, gimbal)


BACKENDS = ("local", "ray")


def _chunks(n: int, workers: int) -> list[tuple[int, int]]:
    chunk = max(1, n // (workers * 8))
    chunk = 3 * max(1, chunk // 3)  # the axes of one Monte Carlo draw stay together
    return [(i, min(n, i + chunk)) for i in range(0, n, chunk)]


def _run_chunk(specs: list[dict]) -> list[dict]:
    return [run_spec(s) for s in specs]


def run_campaign(
    specs: list[dict],
    workers: int | None = None,
    progress: bool = True,
    backend: str = "local",
    address: str | None = None,
):
    """Run ``specs`` and return one row per spec, in order.

    ``backend="local"`` (default): ``workers`` local processes (default: the CPU count).
    ``backend="ray"``: Ray tasks, one per chunk of specs. ``address`` is passed to
    ``ray.init``: ``None`` or ``"local"`` starts a local Ray instance with ``workers`` CPUs (the
    CPU count by default), ``"auto"`` or ``"HOST:PORT"`` / ``"ray://HOST:PORT"`` joins a running
    cluster (whose nodes must have this package installed at the same commit). Every run is a
    pure function of its spec (the seeds are in the spec), so both backends give the same rows.
    """
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if workers is not None and workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    n = len(specs)
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover
        tqdm = None
    bar = tqdm(total=n, disable=not progress, unit="run") if tqdm else None
    try:
        if backend == "ray":
            return _run_ray(specs, workers, address, bar)
        workers = max(1, min(workers or os.cpu_count() or 1, n))
        rows: list = []
        if workers == 1:
            for s in specs:
                rows.append(run_spec(s))
                if bar:
                    bar.update()
        else:
            chunk = _chunks(n, workers)[0][1] if n else 1
            with ProcessPoolExecutor(max_workers=workers) as ex:
                for r in ex.map(run_spec, specs, chunksize=chunk):
                    rows.append(r)
                    if bar:
                        bar.update()
        return rows
    finally:
        if bar:
            bar.close()


def _run_ray(specs: list[dict], workers: int | None, address: str | None, bar) -> list[dict]:
    ray = require("ray", "the campaign backend 'ray'")
    started = False
    if not ray.is_initialized():
        if address in (None, "", "local"):
            ray.init(
                num_cpus=workers or os.cpu_count() or 1,
                include_dashboard=False,
                log_to_driver=False,
                configure_logging=False,
                # Ray renices its workers (15) by default; these tasks are the whole job
                _system_config={"worker_niceness": 0},
            )
        else:
            ray.init(address=address, log_to_driver=False, configure_logging=False)
        started = True
    try:
        if not specs:
            return []
        cpus = int(ray.cluster_resources().get("CPU", 1))
        task = ray.remote(num_cpus=1)(_run_chunk)
        bounds = _chunks(len(specs), max(1, cpus))
        pending = {task.remote(specs[a:b]): k for k, (a, b) in enumerate(bounds)}
        out: list = [None] * len(bounds)
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                k = pending.pop(ref)
                out[k] = ray.get(ref)
                if bar:
                    bar.update(len(out[k]))
        return [r for part in out for r in part]
    finally:
        if started:
            ray.shutdown()


def write_outputs(name: str, rows: list[dict], out_dir: str | Path) -> list[Path]:
    """``NAME.csv`` plus the campaign's PNG figures in ``out_dir``; returns the paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    keys = [k for k in rows[0] if not k.startswith("_")]
    path = out / f"{name}.csv"
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow(r)
    paths = [path]
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if name in ("nominal", "controllers", "slosh"):
        groups: dict = {}
        for r in rows:
            groups.setdefault(
                (r["case"], r["axis"]) if name in ("controllers", "slosh") else r["case"], []
            ).append(r)
        fig, axs = plt.subplots(2, 2, figsize=(10, 7))
        for label, rs in groups.items():
            mach = [r["mach"] for r in rs]
            for a, key in zip(
                axs.flat, ("settling_time", "rise_time", "overshoot", "int_eta_y_s"), strict=True
            ):
                a.plot(mach, [r[key] for r in rs], "o-", label=str(label), ms=3)
                a.set_xlabel("Mach [-]")
                a.set_ylabel(key)
        axs[0, 0].axhline(5.0, color="r", lw=0.8)
        axs[0, 0].legend(fontsize=6)
        fig.tight_layout()
        p = out / f"{name}_metrics.png"
        fig.savefig(p, dpi=120)
        plt.close(fig)
        paths.append(p)
    if name == "stuck-grid":
        fig, axs = plt.subplots(1, 2, figsize=(11, 3.5))
        for e in (1, 2, 3):
            rs = [r for r in rows if r["case"] == f"engine {e}"]
            mach = sorted({r["mach"] for r in rs})
            for a, key in zip(axs, ("success", "shutdown_engines"), strict=True):
                frac = [np.mean([bool(r[key]) for r in rs if r["mach"] == m]) for m in mach]
                a.plot(mach, frac, "o-", ms=3, label=f"engine {e} stuck")
        axs[0].set_ylabel("fraction inside the envelope")
        axs[1].set_ylabel("fraction shut down")
        for a in axs:
            a.set_xlabel("Mach [-]")
            a.set_ylim(-0.05, 1.05)
        axs[0].legend(fontsize=7)
        fig.suptitle("stuck nozzles, fault-aware roll-capable assignment with shutdown")
        fig.tight_layout()
        p = out / f"{name}.png"
        fig.savefig(p, dpi=120)
        plt.close(fig)
        paths.append(p)
    if name in ("thrust-mc", "tank-mc"):
        for ax in ("alpha", "beta", "sigma"):
            rs = [r for r in rows if r["axis"] == ax]
            if not rs:
                continue
            fig, axs = plt.subplots(1, 4, figsize=(14, 3.2))
            keys4 = (
                "settling_time",
                "rise_time",
                f"int_{ax}_err_deg_s",
                {"alpha": "int_eta_y_s", "beta": "int_eta_z_s"}.get(ax, "int_eta_x_s"),
            )
            for a, key in zip(axs, keys4, strict=True):
                vals = np.array([r[key] for r in rs], dtype=float)
                a.hist(vals[np.isfinite(vals)], bins=30)
                a.set_xlabel(key)
            what = "thrust +-20 %" if name == "thrust-mc" else "tank positions +-1 m"
            fig.suptitle(f"{what} Monte Carlo, {len(rs)} runs, 1 deg {ax} step, M15")
            fig.tight_layout()
            p = out / f"{name}_{ax}.png"
            fig.savefig(p, dpi=120)
            plt.close(fig)
            paths.append(p)
    traced = [r for r in rows if "_trace" in r]
    if traced:
        by_axis: dict = {}
        for r in traced:
            by_axis.setdefault((r["axis"], r["deg"]), []).append(r)
        for (ax, deg), rs in by_axis.items():
            fig, axs = plt.subplots(1, 2, figsize=(11, 3.5))
            k = ("alpha", "beta", "sigma").index(ax)
            for r in rs:
                tr = r["_trace"]
                lab = f"M{r['mach']:g} {r['case']}" if name == "nominal" else r["case"]
                axs[0].plot(tr["t_s"], tr["theta_deg"][:, k], lw=0.8, label=lab)
                axs[1].plot(tr["t_s"], tr["u_deg"][:, 1], lw=0.8)
            axs[0].set_xlabel("t [s]")
            axs[0].set_ylabel(f"delta {ax} [deg]")
            axs[1].set_xlabel("t [s]")
            axs[1].set_ylabel("psi_1 [deg]")
            if len(rs) <= 12:
                axs[0].legend(fontsize=6)
            fig.tight_layout()
            p = out / f"{name}_{ax}_{deg:g}deg_response.png"
            fig.savefig(p, dpi=120)
            plt.close(fig)
            paths.append(p)
    return paths
