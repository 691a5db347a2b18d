"""Evaluate learned agents and classic controllers over a fault suite, design points and seeds.

::

    python -m train.evaluate --policies indi ndi ndi-tss lqr mf-lqr runs/sac/seed0 \
        --suite heldout --mach 5 10 15 20 --seeds 0 --out out/eval

Each policy flies every (scenario, Mach, seed): the env's task (default: the 1 deg alpha step at
t = 0, 10 s) under the scenario's faults from t = 0 (``nominal`` first unless
``--no-nominal``). A policy is a classic controller name (``indi``, ``ndi``, ``ndi-tss``,
``lqr``, ``mf-lqr``, ``aindi``, ``lqi``, ``mf-lqi``, ``indi-ft``: :mod:`baselines.policies`,
built from the nominal configuration; with ``:roll-tvc`` or ``:thesis`` appended, e.g.
``indi:roll-tvc``, it flies that actuator assignment instead of the env's; with a further
``:none``, ``:onboard`` or ``:oracle``, e.g. ``indi:roll-tvc:oracle``, it is not told of the
faults, finds them itself from TVCAttitude-v1's sensors (``baselines.fdi``, engines cut
through ``gimbal_cutoff``; ``indi-ft`` is ``indi:roll-tvc:onboard``) or is told by the env
(``fault_aware``); ``--fdi`` sets the default), or a
trained SB3 model: a run directory of :mod:`train.train` (uses ``best_model.zip`` if present,
else ``model.zip``; ``--final`` for ``model.zip``) or a ``.zip`` path, optionally labelled
``label=path``. Its observation normalisation (``*vecnormalize.pkl`` beside it) is applied.

Written to ``--out``: ``episodes.csv`` (one row per episode, every metric), ``summary.csv`` and
``summary.md`` (per policy and scenario, aggregated over Mach numbers and seeds; and per policy,
scenario and Mach number). Columns of the summary (:data:`SUMMARY_COLUMNS`):

- ``n``: episodes; ``success_rate``: fraction inside the success envelope of
  :class:`spaceplane_env.metrics.SuccessEnvelope` (2 % settling <= 5 s, overshoot <= 20 %,
  counter-motion <= 10 %, off-axis <= 0.5 deg, control kept);
- ``settling_time_s``: median 2 % settling time [s] (``inf`` if not settled in most episodes);
- ``overshoot_pct``: mean maximum overshoot [% of the step];
- ``int_alpha_err_deg_s``, ``int_beta_err_deg_s``, ``int_sigma_err_deg_s``: mean integrated
  absolute angle errors (thesis eq. 9.1a) [deg s];
- ``int_eta_s``: mean control effort, the integral of |eta_x| + |eta_y| + |eta_z| (eq. 9.1b) [s];
- ``int_gimbal_deg_s``: mean integral of |gimbal angle| summed over the six gimbal axes [deg s];
- ``loss_of_control``: number of episodes that lost control (they end early, so their
  integrals cover less time: compare them through this count, not the integrals);
- ``mean_return``: mean episode return of the env's reward.
"""

from __future__ import annotations

import argparse
import csv
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from baselines.fdi import FDI_MODES, resolve_policy
from spaceplane_env.envs.episodes import run_episode
from train.envs import ENV_ID, FixedFaults, suite_scenarios
from train.terms import ObsHistory, check_frame_stack

CLASSIC = ("indi", "ndi", "ndi-tss", "lqr", "mf-lqr", "aindi", "lqi", "mf-lqi", "indi-ft")
EPISODE_COLUMNS = (
    "policy",
    "scenario",
    "mach",
    "seed",
    "steps",
    "return",
    "success",
    "lost_control",
    "settling_time_s",
    "overshoot_pct",
    "rise_time_s",
    "steady_state_error_deg",
    "int_alpha_err_deg_s",
    "int_beta_err_deg_s",
    "int_sigma_err_deg_s",
    "int_eta_s",
    "int_gimbal_deg_s",
    "max_gimbal_deg",
    "off_axis_max_deg",
)

SUMMARY_COLUMNS = (
    "policy",
    "scenario",
    "mach",
    "n",
    "success_rate",
    "settling_time_s",
    "overshoot_pct",
    "int_alpha_err_deg_s",
    "int_beta_err_deg_s",
    "int_sigma_err_deg_s",
    "int_eta_s",
    "int_gimbal_deg_s",
    "loss_of_control",
    "mean_return",
)


class ObsNormalizer:
    """The observation normalisation of a saved ``VecNormalize`` (``vecnormalize.pkl``), applied
    outside a VecEnv: ``clip((obs - mean) / sqrt(var + epsilon), +-clip_obs)``; the identity
    when the statistics did not normalise observations."""

    def __init__(self, vn_path: str | Path):
        import pickle

        with Path(vn_path).open("rb") as f:
            vn = pickle.load(f)
        self.obs_rms = vn.obs_rms if getattr(vn, "norm_obs", False) else None
        self.clip_obs = float(getattr(vn, "clip_obs", 10.0))
        self.epsilon = float(getattr(vn, "epsilon", 1e-8))

    def __call__(self, obs):
        if self.obs_rms is None:
            return obs
        z = (obs - self.obs_rms.mean) / np.sqrt(self.obs_rms.var + self.epsilon)
        return np.clip(z, -self.clip_obs, self.clip_obs).astype(np.float32)


class LearnedPolicy:
    """A trained SB3 model behind the same ``predict`` as the classic policies.

    Observations are normalised with the saved ``VecNormalize`` statistics (if any) before
    ``model.predict(deterministic=True)``; a residual agent sees them followed by its base
    controller's action, and a ``frame_stack`` agent its last k of those
    (:class:`train.terms.ObsHistory`), as in training.
    """

    def __init__(self, model_path: str | Path, label: str | None = None):
        import yaml

        from train.config import ALGOS, algo_class

        path = Path(model_path)
        if path.is_dir():
            best = path / "best_model.zip"
            path = best if best.is_file() else path / "model.zip"
        if not path.is_file():
            raise ValueError(f"no SB3 model at {model_path} (expected a .zip or a run directory)")
        cfg_path = path.parent / "config.yaml"
        cfg = yaml.safe_load(cfg_path.read_text()) if cfg_path.is_file() else {}
        algo = cfg.get("algo")
        if algo not in ALGOS:
            raise ValueError(f"{cfg_path} does not name an algo in {ALGOS}; cannot load {path}")
        self.model = algo_class(algo).load(str(path), device="cpu")
        self.env_kwargs = dict((cfg.get("hyperparams") or {}).get("env_kwargs") or {})
        self.env_overrides = {
            k: self.env_kwargs[k] for k in ("action_mode", "allocation") if k in self.env_kwargs
        }
        stem = "best_" if path.name == "best_model.zip" else ""
        vn_path = path.parent / f"{stem}vecnormalize.pkl"
        if not vn_path.is_file():
            vn_path = path.parent / "vecnormalize.pkl"
        self.normalize = ObsNormalizer(vn_path) if vn_path.is_file() else None
        self.name = label or f"{algo}:{path.parent.name}/{path.stem}"
        self.path = path
        hyper = cfg.get("hyperparams") or {}
        self.frame_stack = check_frame_stack(hyper.get("frame_stack"))
        self.history: ObsHistory | None = None
        residual = hyper.get("residual")
        self.residual = None
        if residual:
            from train.terms import ResidualBase

            self.residual = ResidualBase(
                **residual,
                action_mode=self.env_kwargs.get("action_mode", "moment_fractions"),
                allocation=self.env_kwargs.get("allocation", "thesis"),
            )

    def reset(self, index: int | None = None) -> None:
        if self.residual is not None:
            self.residual.policy.reset(index)
        self.history = None

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        obs = np.asarray(observation, dtype=np.float32)
        if self.residual is None and not self.frame_stack:
            return self._predict(obs, state, episode_start, deterministic)
        if obs.ndim != 1:
            raise ValueError("a residual or frame-stacked policy is evaluated on one env at a time")
        start = np.array([False]) if episode_start is None else np.asarray(episode_start)
        if self.residual is None:
            return self._predict(obs, state, start, deterministic)
        out_state = [state]

        def agent(x):
            a, out_state[0] = self._predict(x, state, start, True)
            return a

        return self.residual.action(obs, start, agent), out_state[0]

    def _predict(self, obs, state, episode_start, deterministic):
        if self.frame_stack:
            if self.history is None:
                self.history = ObsHistory(self.frame_stack, obs.shape[-1])
                episode_start = np.array([True])
            obs = self.history.push(obs[None, :], episode_start)[0]
        if self.normalize is not None:
            obs = self.normalize(obs)
        return self.model.predict(obs, state, episode_start, deterministic)


@dataclass(frozen=True)
class PolicySpec:
    label: str
    # a classic controller name, a model path, or a callable env_for -> policy (a policy built
    # in code, flying the env of its ``env_overrides``)
    target: Any


ALLOCATIONS = ("thesis", "roll-tvc")


def _classic(target: str) -> tuple[str, str | None, str | None] | None:
    """``indi`` -> ("indi", None, None), ``indi:roll-tvc`` -> ("indi", "roll-tvc", None),
    ``indi:roll-tvc:oracle`` -> ("indi", "roll-tvc", "oracle"); not a classic name -> None."""
    name, *rest = target.split(":")
    if name not in CLASSIC:
        return None
    if len(rest) > 2:
        raise ValueError(f"policy {target!r}: NAME[:ASSIGNMENT][:FDI] has at most two ':'")
    alloc = rest[0] if rest else None
    fdi = rest[1] if len(rest) == 2 else None
    if alloc is not None and alloc not in ALLOCATIONS:
        raise ValueError(
            f"policy {target!r}: the assignment after ':' must be one of {ALLOCATIONS}"
        )
    try:
        name, alloc, resolved = resolve_policy(name, alloc, fdi)
    except ValueError as exc:
        raise ValueError(f"policy {target!r}: {exc}") from None
    return name, alloc, (resolved if fdi is not None or resolved != "none" else None)


def parse_policy(text: str) -> PolicySpec:
    """``indi`` / ``indi:roll-tvc`` / ``runs/sac/seed0`` / ``label=path`` -> :class:`PolicySpec`."""
    label, _, target = text.partition("=") if "=" in text else ("", "", text)
    if _classic(target) is not None:
        return PolicySpec(label or target, target)
    path = Path(target)
    if not (path.is_dir() or path.suffix == ".zip"):
        raise ValueError(
            f"policy {text!r} is neither a classic controller {CLASSIC} nor a model path "
            "(.zip or run directory)"
        )
    if not label:
        label = path.name if path.is_dir() else f"{path.parent.name}/{path.stem}"
    return PolicySpec(label, target)


def _make_policy(spec: PolicySpec, env_for, fdi_default: str = "none", version: int = 0):
    """The policy of ``spec``; ``env_for(overrides)`` gives the env it flies (a classic policy
    with an assignment suffix is built from, and flies, the env with that allocation; with
    onboard detection, the env in ``gimbal_cutoff``; told by the oracle, the fault-aware env)."""
    if callable(spec.target):
        return spec.target(env_for)
    classic = _classic(spec.target)
    if classic is not None:
        from baselines.policies import make_policy

        name, alloc, fdi = classic
        fdi = fdi or fdi_default
        overrides: dict[str, Any] = {} if alloc is None else {"allocation": alloc}
        kw: dict[str, Any] = {}
        if fdi == "oracle":
            overrides["fault_aware"] = True
        elif fdi == "onboard":
            if version < 1:
                raise ValueError(
                    f"policy {spec.target!r}: onboard detection reads TVCAttitude-v1's sensors; "
                    "evaluate with --env spaceplane_env/TVCAttitude-v1"
                )
            overrides["action_mode"] = "gimbal_cutoff"
            kw = {"fdi": "onboard"}  # the allocation: the suffix's, else the env's
        # (the policy's own name picks its controller; rows carry spec.label)
        pol = make_policy(name, env_for(overrides), **kw)
        pol.env_overrides = overrides
        return pol
    return LearnedPolicy(spec.target, spec.label)


def _episode_row(policy_label, scenario, mach, seed, steps, ret, info) -> dict[str, Any]:
    m = info.get("metrics")
    if m is None:
        raise ValueError("evaluation needs a step task with record_trace=True (info['metrics'])")
    gimbal = float(np.sum(m["int_eps_deg_s"]) + np.sum(m["int_psi_deg_s"]))
    return {
        "policy": policy_label,
        "scenario": scenario,
        "mach": float(mach),
        "seed": int(seed),
        "steps": int(steps),
        "return": float(ret),
        "success": bool(m["success"]),
        "lost_control": bool(m["lost_control"]),
        "settling_time_s": float(m["settling_time"]),
        "overshoot_pct": 100.0 * float(m["overshoot"]),
        "rise_time_s": float(m["rise_time"]),
        "steady_state_error_deg": math.degrees(float(m["steady_state_error"])),
        "int_alpha_err_deg_s": float(m["int_alpha_err_deg_s"]),
        "int_beta_err_deg_s": float(m["int_beta_err_deg_s"]),
        "int_sigma_err_deg_s": float(m["int_sigma_err_deg_s"]),
        "int_eta_s": float(m["int_eta_x_s"] + m["int_eta_y_s"] + m["int_eta_z_s"]),
        "int_gimbal_deg_s": gimbal,
        "max_gimbal_deg": float(m["max_gimbal_deg"]),
        "off_axis_max_deg": float(m["off_axis_max_deg"]),
    }


def run_episodes(
    policies: list[str | PolicySpec],
    suite: str | None = "heldout",
    machs: list[float] = (5.0, 10.0, 15.0, 20.0),
    seeds: list[int] = (0,),
    env_id: str = ENV_ID,
    env_kwargs: dict[str, Any] | None = None,
    include_nominal: bool = True,
    progress: bool = False,
    faults=None,
    fdi: str = "none",
) -> list[dict[str, Any]]:
    """One row (dict of :data:`EPISODE_COLUMNS`) per (policy, scenario, Mach, seed) episode;
    ``faults`` adds one scenario of its own (:func:`train.envs.suite_scenarios`); ``fdi``:
    the classic policies' fault information unless their name says it."""
    import gymnasium as gym

    if fdi not in FDI_MODES:
        raise ValueError(f"fdi must be one of {FDI_MODES}, got {fdi!r}")
    version = int(gym.spec(env_id).version or 0)
    specs = [p if isinstance(p, PolicySpec) else parse_policy(p) for p in policies]
    if not specs:
        raise ValueError("policies must name at least one policy")
    labels = [s.label for s in specs]
    if len(set(labels)) != len(labels):
        raise ValueError(f"policy labels must be unique, got {labels}")
    scenarios = suite_scenarios(suite, include_nominal, faults)
    kwargs = dict(env_kwargs or {})
    kwargs.pop("mach", None)
    rows: list[dict[str, Any]] = []
    jobs = [(m, sc) for m in machs for sc in scenarios]
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(jobs) * len(seeds) * len(specs), unit="episode")
    pols: dict[str, Any] = {}
    for mach, (sc_name, faults) in jobs:
        envs: dict[tuple, gym.Env] = {}

        def env_for(overrides: dict, mach=mach, faults=faults, sc_name=sc_name, envs=envs):
            key = tuple(sorted(overrides.items()))
            if key not in envs:
                kw = {**kwargs, **overrides}
                envs[key] = FixedFaults(gym.make(env_id, mach=float(mach), **kw), faults, sc_name)
            return envs[key]

        for spec in specs:
            if spec.label not in pols:
                pols[spec.label] = _make_policy(spec, env_for, fdi, version)
            pol = pols[spec.label]
            # A learned model flies the action mode and allocation it was trained with.
            env = env_for(getattr(pol, "env_overrides", {}))
            for seed in seeds:
                pol.reset()
                _, info, ret, steps = run_episode(env, pol, seed=int(seed))
                rows.append(_episode_row(spec.label, sc_name, mach, seed, steps, ret, info))
                if bar is not None:
                    bar.update(1)
        for env in envs.values():
            env.close()
    if bar is not None:
        bar.close()
    return rows


def summarize(rows: list[dict[str, Any]], by_mach: bool) -> list[dict[str, Any]]:
    """Aggregate episode rows per (policy, scenario[, mach]); order of first appearance."""
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        key = (r["policy"], r["scenario"], r["mach"] if by_mach else "all")
        groups.setdefault(key, []).append(r)
    out = []
    for (pol, sc, mach), rs in groups.items():

        def mean(col, rs=rs):
            return float(np.mean([r[col] for r in rs]))

        out.append(
            {
                "policy": pol,
                "scenario": sc,
                "mach": mach,
                "n": len(rs),
                "success_rate": mean("success"),
                "settling_time_s": float(np.median([r["settling_time_s"] for r in rs])),
                "overshoot_pct": mean("overshoot_pct"),
                "int_alpha_err_deg_s": mean("int_alpha_err_deg_s"),
                "int_beta_err_deg_s": mean("int_beta_err_deg_s"),
                "int_sigma_err_deg_s": mean("int_sigma_err_deg_s"),
                "int_eta_s": mean("int_eta_s"),
                "int_gimbal_deg_s": mean("int_gimbal_deg_s"),
                "loss_of_control": int(sum(r["lost_control"] for r in rs)),
                "mean_return": mean("return"),
            }
        )
    return out


def _fmt(value: Any) -> str:
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        if math.isinf(value):
            return "inf"
        if math.isnan(value):
            return "nan"
        if value == int(value) and abs(value) < 1e6 and not 0 < abs(value) < 1:
            return f"{value:.0f}" if abs(value) >= 100 else f"{value:.2f}"
        return f"{value:.3g}" if abs(value) < 0.01 else f"{value:.2f}"
    return str(value)


def markdown_table(rows: list[dict[str, Any]], columns: tuple[str, ...]) -> str:
    """A GitHub markdown table of ``rows`` restricted to ``columns``."""
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for r in rows:
        lines.append("| " + " | ".join(_fmt(r[c]) for c in columns) + " |")
    return "\n".join(lines) + "\n"


def success_matrix(per_fault: list[dict[str, Any]]) -> str:
    """Success rates as a markdown table: one row per scenario, one column per policy (in
    order of first appearance), and a last row with every scenario's episodes together."""
    policies = list(dict.fromkeys(r["policy"] for r in per_fault))
    scenarios = list(dict.fromkeys(r["scenario"] for r in per_fault))
    cell = {(r["scenario"], r["policy"]): r for r in per_fault}
    lines = ["| scenario | " + " | ".join(policies) + " |", "|---|" + "---|" * len(policies)]
    for sc in scenarios:
        vals = [cell.get((sc, p)) for p in policies]
        lines.append(
            f"| {sc} | "
            + " | ".join("" if v is None else f"{v['success_rate']:.2f}" for v in vals)
            + " |"
        )
    tot = []
    for p in policies:
        rs = [r for r in per_fault if r["policy"] == p]
        n = sum(r["n"] for r in rs)
        ok = sum(r["success_rate"] * r["n"] for r in rs)
        tot.append(f"**{ok / n:.3f}** ({round(ok)}/{n})" if n else "")
    lines.append("| all | " + " | ".join(tot) + " |")
    return "\n".join(lines) + "\n"


def scenario_class(name: str) -> str:
    """The class a scenario belongs to: its name without the generator's count
    (``stuck_any_003`` -> ``stuck_any``), the engine of a listed fault dropped
    (``engine_2_stuck_4_-4@2`` -> ``stuck_corner@2``, ``engine_1_out@3`` -> ``engine_out@3``)."""
    m = re.fullmatch(r"engine_\d+_stuck_[^@]*@(.+)", name)
    if m:
        return f"stuck_corner@{m.group(1)}"
    m = re.fullmatch(r"engine_\d+_out@(.+)", name)
    if m:
        return f"engine_out@{m.group(1)}"
    return re.sub(r"_\d+$", "", name)


def class_matrix(rows: list[dict[str, Any]], groups: dict[str, list[str]] | None = None) -> str:
    """Success rates per scenario class (rows) and policy (columns) as a markdown table, with
    a row over every fault scenario (nominal left out) and the losses of control. ``groups``
    (name -> policy labels, e.g. the seeds of one design) adds a column per group: the mean
    over its policies and, in brackets, their lowest and highest."""
    policies = list(dict.fromkeys(r["policy"] for r in rows))
    for name, members in (groups or {}).items():
        missing = [m for m in members if m not in policies]
        if missing:
            raise ValueError(f"group {name!r} names policies not evaluated: {missing}")
    classes = list(dict.fromkeys(scenario_class(r["scenario"]) for r in rows))

    def rate(pol: str, keep) -> tuple[float, int]:
        rs = [r for r in rows if r["policy"] == pol and keep(r)]
        return (sum(r["success"] for r in rs) / len(rs) if rs else float("nan")), len(rs)

    cols = policies + list(groups or {})
    lines = ["| class | n | " + " | ".join(cols) + " |", "|---|---|" + "---|" * len(cols)]
    selectors = [(c, lambda r, c=c: scenario_class(r["scenario"]) == c) for c in classes]
    selectors.append(("**faults**", lambda r: r["scenario"] != "nominal"))
    for label, keep in selectors:
        cells = []
        n = rate(policies[0], keep)[1]
        for p in policies:
            cells.append(f"{rate(p, keep)[0]:.2f}")
        for members in (groups or {}).values():
            v = [rate(m, keep)[0] for m in members]
            cells.append(f"{np.mean(v):.2f} [{min(v):.2f}, {max(v):.2f}]")
        lines.append(f"| {label} | {n} | " + " | ".join(cells) + " |")
    lost = [sum(r["lost_control"] for r in rows if r["policy"] == p) for p in policies]
    lost += [
        f"{np.mean(v):.1f} [{min(v)}, {max(v)}]"
        for v in (
            [sum(r["lost_control"] for r in rows if r["policy"] == m) for m in members]
            for members in (groups or {}).values()
        )
    ]
    lines.append("| losses of control | | " + " | ".join(str(x) for x in lost) + " |")
    return "\n".join(lines) + "\n"


def read_episodes(path: str | Path) -> list[dict[str, Any]]:
    """The rows of an ``episodes.csv`` that :func:`evaluate` wrote, typed as it wrote them."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"no episodes file at {path}")
    text = {"policy", "scenario"}
    flags = {"success", "lost_control"}
    ints = {"seed", "steps"}
    rows = []
    with path.open() as f:
        reader = csv.DictReader(f)
        missing = set(EPISODE_COLUMNS) - set(reader.fieldnames or ())
        if missing:
            raise ValueError(f"{path} is not an episodes.csv of train.evaluate: lacks {missing}")
        for r in reader:
            row: dict[str, Any] = {}
            for k in EPISODE_COLUMNS:
                v = r[k]
                if k in text:
                    row[k] = v
                elif k in flags:
                    row[k] = v == "True"
                elif k in ints:
                    row[k] = int(v)
                else:
                    row[k] = float(v)
            rows.append(row)
    return rows


def merge_episodes(runs: list[list[dict[str, Any]]]) -> list[dict[str, Any]]:
    """Several runs' episode rows as one list: an episode (policy, scenario, Mach, seed) that
    two runs both flew is kept once, and must be the same flight in both."""
    seen: dict[tuple, dict[str, Any]] = {}
    out = []
    for rows in runs:
        for r in rows:
            key = (r["policy"], r["scenario"], r["mach"], r["seed"])
            if key in seen:
                if seen[key] != r:
                    raise ValueError(f"episode {key} differs between the tabulated runs")
                continue
            seen[key] = r
            out.append(r)
    return out


def write_csv(rows: list[dict[str, Any]], columns: tuple[str, ...], path: Path) -> None:
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(columns))
        w.writeheader()
        for r in rows:
            w.writerow({c: r[c] for c in columns})


def evaluate(
    policies: list[str],
    suite: str | None = "heldout",
    machs: list[float] = (5.0, 10.0, 15.0, 20.0),
    seeds: list[int] = (0,),
    out: str | Path = "out/eval",
    env_id: str = ENV_ID,
    env_kwargs: dict[str, Any] | None = None,
    include_nominal: bool = True,
    progress: bool = False,
    command: str = "",
    faults=None,
    fdi: str = "none",
    groups: dict[str, list[str]] | None = None,
    episodes: list[dict[str, Any]] | None = None,
) -> dict[str, Path]:
    """Run :func:`run_episodes`, write the CSV and markdown tables; return their paths.
    ``groups`` (name -> policy labels): columns of :func:`class_matrix` over several policies
    (a design's seeds). ``episodes`` (rows of an earlier ``episodes.csv``,
    :func:`read_episodes`): tabulate those instead of flying."""
    if episodes is not None:
        rows = list(episodes)
    else:
        rows = run_episodes(
            policies, suite, machs, seeds, env_id, env_kwargs, include_nominal, progress,
            faults, fdi,
        )  # fmt: skip
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    per_fault = summarize(rows, by_mach=False)
    per_mach = summarize(rows, by_mach=True)
    paths = {
        "episodes": out / "episodes.csv",
        "summary": out / "summary.csv",
        "summary_by_mach": out / "summary_by_mach.csv",
        "markdown": out / "summary.md",
    }
    write_csv(rows, EPISODE_COLUMNS, paths["episodes"])
    write_csv(per_fault, SUMMARY_COLUMNS, paths["summary"])
    write_csv(per_mach, SUMMARY_COLUMNS, paths["summary_by_mach"])
    cols_fault = tuple(c for c in SUMMARY_COLUMNS if c != "mach")
    if episodes is None:
        head = (
            f"Suite `{suite}`, Mach {', '.join(f'{m:g}' for m in machs)}, seeds "
            f"{', '.join(str(s) for s in seeds)}; env `{env_id}` {env_kwargs or ''}.\n"
        )
    else:
        head = (
            f"{len(rows)} episodes tabulated from an earlier run: Mach "
            f"{', '.join(f'{m:g}' for m in sorted({r['mach'] for r in rows}))}, seeds "
            f"{', '.join(str(s) for s in sorted({r['seed'] for r in rows}))}.\n"
        )
    md = [head]
    if command:
        md.append(f"\nCommand: `{command}`\n")
    md += [
        "\n### Success rate per scenario class (rows) and policy (columns)\n\n",
        class_matrix(rows, groups),
        "\n### Success rate per fault (rows) and policy (columns), all Mach numbers and seeds\n\n",
        success_matrix(per_fault),
        "\n### Per fault and policy (all Mach numbers and seeds)\n\n",
        markdown_table(sorted(per_fault, key=lambda r: (r["scenario"], r["policy"])), cols_fault),
        "\n### Per fault, policy and Mach number\n\n",
        markdown_table(
            sorted(per_mach, key=lambda r: (r["scenario"], r["mach"], r["policy"])),
            SUMMARY_COLUMNS,
        ),
    ]
    paths["markdown"].write_text("".join(md))
    return paths


def main(argv: list[str] | None = None) -> int:
    import shlex
    import sys

    import yaml

    parser = argparse.ArgumentParser(
        prog="python -m train.evaluate", description=__doc__.split("\n")[0]
    )
    parser.add_argument(
        "--policies",
        nargs="+",
        default=list(CLASSIC),
        help=f"classic names {CLASSIC} and/or model paths (run dir or .zip), label=path ok",
    )
    parser.add_argument("--suite", default="heldout", help="fault suite name/path, or 'none'")
    parser.add_argument(
        "--fault",
        action="append",
        metavar="SPEC",
        help="one more scenario of these faults (repeatable; the grammar of spaceplane --fault)",
    )
    parser.add_argument("--no-nominal", action="store_true", help="leave out the nominal case")
    parser.add_argument(
        "--fdi",
        choices=FDI_MODES,
        default="none",
        help="the classic policies' fault information unless NAME[:ASSIGNMENT][:FDI] says it",
    )
    parser.add_argument("--mach", type=float, nargs="+", default=[5.0, 10.0, 15.0, 20.0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--env", default=ENV_ID)
    parser.add_argument(
        "--env-kwargs", default=None, help='YAML mapping, e.g. "{task: alpha=1, slosh: false}"'
    )
    parser.add_argument("--out", default="out/eval")
    parser.add_argument(
        "--group",
        action="append",
        metavar="NAME=LABEL,LABEL,...",
        help="a column over several policies (a design's seeds): mean [lowest, highest]",
    )
    parser.add_argument(
        "--tabulate",
        nargs="+",
        metavar="EPISODES_CSV",
        help="tabulate earlier runs' episodes.csv files together (with --group) instead of flying",
    )
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    groups: dict[str, list[str]] = {}
    for g in args.group or []:
        name, sep, members = g.partition("=")
        if not sep or not name or not members:
            raise ValueError(f"--group must be NAME=LABEL,LABEL,..., got {g!r}")
        groups[name] = [m for m in members.split(",") if m]
    for m in args.mach:
        if not 5.0 <= m <= 20.0:
            raise ValueError(f"--mach values must lie in [5, 20], got {m}")
    env_kwargs = yaml.safe_load(args.env_kwargs) if args.env_kwargs else None
    if env_kwargs is not None and not isinstance(env_kwargs, dict):
        raise ValueError(f"--env-kwargs must be a YAML mapping, got {args.env_kwargs!r}")
    command = "python -m train.evaluate " + " ".join(
        shlex.quote(a) for a in (sys.argv[1:] if argv is None else argv)
    )
    paths = evaluate(
        args.policies,
        args.suite,
        args.mach,
        args.seeds,
        args.out,
        args.env,
        env_kwargs,
        not args.no_nominal,
        progress=not args.no_progress,
        command=command,
        faults=args.fault,
        fdi=args.fdi,
        groups=groups or None,
        episodes=merge_episodes([read_episodes(p) for p in args.tabulate])
        if args.tabulate
        else None,
    )
    print(paths["markdown"].read_text())
    for p in paths.values():
        print(f"wrote {p}")
    return 0


if __name__ == "__main__":
    from train._cli import run

    raise SystemExit(run(main, "python -m train.evaluate"))
