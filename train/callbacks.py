"""Training callbacks: a plain-tqdm progress bar and a wall-clock record.

SB3's own ``ProgressBarCallback`` needs ``rich`` (not a dependency of this project); this one
uses ``tqdm`` only and writes to stderr (updated at most every 2 s, or 30 s when stderr is not
a terminal, so a ``nohup`` log stays short).
"""

from __future__ import annotations

import csv
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from train.terms import ObsHistory, check_frame_stack


class TqdmProgress(BaseCallback):
    """Progress bar over the total timesteps of ``learn``."""

    def __init__(self):
        super().__init__()
        self._bar = None
        self._last = 0

    def _on_training_start(self) -> None:
        from tqdm import tqdm

        total = int(self.locals["total_timesteps"]) - int(self.model.num_timesteps)
        tty = sys.stderr.isatty()
        self._bar = tqdm(
            total=total,
            unit="step",
            mininterval=2.0 if tty else 30.0,
            dynamic_ncols=tty,
            file=sys.stderr,
        )
        self._last = int(self.model.num_timesteps)

    def _on_step(self) -> bool:
        now = int(self.model.num_timesteps)
        self._bar.update(now - self._last)
        self._last = now
        return True

    def _on_training_end(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None


class WallClock(BaseCallback):
    """Records the wall time of ``learn`` [s] in ``wall_s`` and logs ``time/wall_s``."""

    def __init__(self):
        super().__init__()
        self.t0 = 0.0
        self.wall_s = 0.0

    def _on_training_start(self) -> None:
        self.t0 = time.perf_counter()

    def _on_step(self) -> bool:
        self.wall_s = time.perf_counter() - self.t0
        return True

    def _on_rollout_end(self) -> None:
        self.logger.record("time/wall_s", round(time.perf_counter() - self.t0, 1))

    def _on_training_end(self) -> None:
        self.wall_s = time.perf_counter() - self.t0


# --------------------------------------------------------------------- grid validation
#: Design points of the validation grid [Mach] (issue 8 scores the nominal steps at these).
GRID_MACH = (5.0, 10.0, 15.0, 20.0)
#: Selection rules of ``eval_selection``: SB3's ``EvalCallback`` (best mean return over
#: ``n_eval_episodes`` random-Mach episodes) or :class:`GridValidation` (best success rate).
SELECTIONS = ("success", "return")
#: Keys of the single env that the vector env does not take (it records no render, and its
#: horizon is ``max_episode_steps``).
_SINGLE_ONLY = ("mach", "render_mode", "horizon_steps", "record_trace")


@dataclass(frozen=True)
class GridPoint:
    """One episode of the validation grid: a scenario of the suite at one Mach number, seed."""

    scenario: str
    faults: tuple
    mach: float
    seed: int


@dataclass
class GridScore:
    """One evaluation over the grid. ``success_rate`` [-], ``mean_return`` (env reward),
    ``mean_int_angle_err_deg_s``: mean over episodes of the integrated absolute alpha + beta +
    sigma errors (thesis eq. 9.1a) [deg s]; episodes that lose control end early, so their
    integrals cover less time (``loss_of_control`` counts them); ``wall_s`` [s]."""

    success_rate: float
    mean_return: float
    mean_int_angle_err_deg_s: float
    loss_of_control: int
    n: int
    wall_s: float = 0.0
    episodes: list = field(default_factory=list)

    def key(self) -> tuple[float, int, float]:
        """Selection order: higher success rate, then fewer losses of control, then lower mean
        integrated angle error. The losses come before the error because an episode that loses
        control stops integrating at the loss: by error alone, losing control early would
        look better than keeping control and drifting."""
        return (self.success_rate, -self.loss_of_control, -self.mean_int_angle_err_deg_s)


def is_better(new: GridScore, best: GridScore | None) -> bool:
    """Whether ``new`` replaces ``best`` as the kept checkpoint: a strictly higher success
    rate; at the same success rate fewer losses of control; at the same success rate and
    losses a strictly lower mean integrated angle error (a full tie keeps the earlier
    checkpoint)."""
    return best is None or new.key() > best.key()


def validation_grid(suite: str, machs=GRID_MACH, seeds=(0,)) -> list[GridPoint]:
    """Every scenario of ``suite`` (a name of ``configs/faults/`` or a YAML path) x each Mach
    number of ``machs`` x each seed of ``seeds``; the held-out suite is refused
    (:func:`train.config.check_eval_suite`)."""
    from spaceplane_env.faults import load_suite
    from train.config import check_eval_suite

    if suite in (None, "none"):
        raise ValueError("eval_faults must name a suite for grid validation, got 'none'")
    check_eval_suite(suite)
    machs = [float(m) for m in np.atleast_1d(np.asarray(machs, dtype=float))]
    if not machs or not all(5.0 <= m <= 20.0 for m in machs):
        raise ValueError(f"eval_grid_mach must be Mach numbers in [5, 20], got {machs}")
    seeds = list(np.atleast_1d(seeds))
    if not seeds or not all(isinstance(s, (int, np.integer)) and s >= 0 for s in seeds):
        raise ValueError(f"eval_grid_seeds must be integers >= 0, got {seeds}")
    loaded = load_suite(suite)
    return [
        GridPoint(name, faults, m, int(s))
        for name, faults in zip(loaded.scenario_names, loaded.scenarios, strict=True)
        for m in machs
        for s in seeds
    ]


class GridEvaluator:
    """Flies a deterministic policy over a validation grid in one batched vector env.

    All grid episodes are sub-envs of one :class:`spaceplane_env.envs.vector.TVCAttitudeVectorEnv`
    (one compiled plant call per control step for the whole grid, one batched network forward),
    each with its own design point, fault scenario (from t = 0 of its schedule, as in
    :mod:`train.evaluate`) and seed, so two calls with the same policy give the same score.
    ``residual`` (``{base: indi, scale: 0.5}``) adds the classic controller's action as in
    training (:class:`train.envs.ResidualBase`); ``env_kwargs`` are the training env's (its
    ``mach`` is replaced by the grid's); ``env_id`` the registered env whose vector env flies
    the grid (v0 or v1); ``frame_stack`` k: the agent sees its last k observations
    (:class:`train.terms.ObsHistory`, as ``VecFrameStack`` in training).
    """

    def __init__(
        self,
        grid: list[GridPoint],
        env_kwargs: dict | None = None,
        residual: dict | None = None,
        max_episode_steps: int = 250,
        env_id: str = "spaceplane_env/TVCAttitude-v0",
        frame_stack: int | None = None,
    ):
        import gymnasium as gym

        from spaceplane_env.envs.vector import TVCAttitudeV1VectorEnv, TVCAttitudeVectorEnv

        version = int(gym.spec(env_id).version or 0)
        vector_env = TVCAttitudeV1VectorEnv if version == 1 else TVCAttitudeVectorEnv

        if not grid:
            raise ValueError("the validation grid is empty")
        self.grid = list(grid)
        kw = {k: v for k, v in dict(env_kwargs or {}).items() if k not in _SINGLE_ONLY}
        n = len(self.grid)
        self.env = vector_env(
            num_envs=n,
            # Per-sub-env design points as [lo, hi] pairs (a flat pair would read as one range).
            mach=[[p.mach, p.mach] for p in self.grid],
            faults=[list(p.faults) for p in self.grid],
            max_episode_steps=max_episode_steps,
            record_trace=True,
            **kw,
        )
        task = self.env.fleet.task.type
        if task != "step":
            raise ValueError(f"grid validation needs a step task (success envelope), got {task!r}")
        self.action_mode = kw.get("action_mode", "moment_fractions")
        self.residual = None
        if residual:
            from train.terms import ResidualBase

            self.residual = ResidualBase(
                **residual,
                action_mode=self.action_mode,
                allocation=kw.get("allocation", "thesis"),
            )
        self.max_episode_steps = int(max_episode_steps)
        self.frame_stack = check_frame_stack(frame_stack)

    def evaluate_model(self, model, vec_normalize=None) -> GridScore:
        """Score an SB3 ``model`` (deterministic actions), its observations normalised by
        ``vec_normalize``'s running statistics (not updated)."""

        def act(obs):
            if vec_normalize is not None:
                obs = vec_normalize.normalize_obs(obs)
            return model.predict(obs, deterministic=True)[0]

        return self.evaluate(act)

    def evaluate(self, act) -> GridScore:
        """Score ``act``: (n, n_obs [+ n_action for a residual]) observations -> (n, n_action)
        actions in [-1, 1] (the residual's, for a residual agent)."""
        from spaceplane_env.envs.episodes import run_vector_episodes

        t0 = time.perf_counter()
        if self.residual is not None:
            self.residual.policy.reset()
        history = None

        def actions(obs, start):
            def agent(x):
                nonlocal history
                if self.frame_stack:
                    if history is None:
                        history = ObsHistory(self.frame_stack, x.shape[1], x.shape[0])
                    x = history.push(x, start)
                return act(x)

            if self.residual is not None:
                return self.residual.action(obs, start, agent)
            return np.clip(np.asarray(agent(obs), np.float32), -1.0, 1.0)

        episodes, ret = run_vector_episodes(
            self.env,
            actions,
            seed=[p.seed for p in self.grid],
            on_end=self._episode,
            max_steps=self.max_episode_steps,
        )
        n = len(self.grid)
        succ = np.array([e["success"] for e in episodes], dtype=float)
        err = np.array([e["int_angle_err_deg_s"] for e in episodes])
        return GridScore(
            success_rate=float(succ.mean()),
            mean_return=float(ret.mean()),
            mean_int_angle_err_deg_s=float(err.mean()),
            loss_of_control=int(sum(e["lost_control"] for e in episodes)),
            n=n,
            wall_s=time.perf_counter() - t0,
            episodes=episodes,
        )

    def _episode(self, k: int, ret: float) -> dict:
        # From sub-env k's trace buffer (the vector env returns no infos), as the single env's
        # info["metrics"]; tests/test_train_validation.py compares them episode by episode.
        m = self.env.fleet.episode_metrics(k)
        p = self.grid[k]
        return {
            "scenario": p.scenario,
            "mach": p.mach,
            "seed": p.seed,
            "steps": int(self.env.fleet.steps[k]),
            "return": ret,
            "success": bool(m["success"]),
            "lost_control": bool(m["lost_control"]),
            "int_alpha_err_deg_s": float(m["int_alpha_err_deg_s"]),
            "int_angle_err_deg_s": float(
                m["int_alpha_err_deg_s"] + m["int_beta_err_deg_s"] + m["int_sigma_err_deg_s"]
            ),
        }


class GridValidation(BaseCallback):
    """Every ``eval_freq`` calls (one call steps all training sub-envs), scores the current
    policy with a :class:`GridEvaluator` and keeps ``best_model.zip`` (and
    ``best_vecnormalize.pkl``) by :func:`is_better`: success rate first, then losses of control,
    then mean integrated angle error.

    Logged per evaluation (SB3 logger, so ``progress.csv``): ``eval/success_rate``,
    ``eval/mean_reward`` (mean return), ``eval/mean_int_angle_err_deg_s``,
    ``eval/loss_of_control``, ``eval/wall_s``, ``eval/best_success_rate``; one row per evaluation
    in ``validation.csv`` (with ``is_best``) and, as SB3's ``EvalCallback``, ``evaluations.npz``
    (``timesteps``, ``results`` = returns, ``ep_lengths``, ``successes``).
    """

    def __init__(self, evaluator: GridEvaluator, eval_freq: int, out: str | Path):
        super().__init__()
        if not isinstance(eval_freq, int) or eval_freq < 1:
            raise ValueError(f"eval_freq must be an integer >= 1, got {eval_freq!r}")
        self.evaluator = evaluator
        self.eval_freq = eval_freq
        self.out = Path(out)
        self.best: GridScore | None = None
        self.best_timesteps = -1
        self.history: list[tuple[int, GridScore, bool]] = []

    def _on_step(self) -> bool:
        if self.n_calls % self.eval_freq == 0:
            self.run_evaluation()
        return True

    def run_evaluation(self) -> GridScore:
        vn = self.model.get_vec_normalize_env()
        score = self.evaluator.evaluate_model(self.model, vn)
        t = int(self.model.num_timesteps)
        new_best = is_better(score, self.best)
        if new_best:
            self.best, self.best_timesteps = score, t
            self.model.save(str(self.out / "best_model.zip"))
            if vn is not None:
                vn.save(str(self.out / "best_vecnormalize.pkl"))
        self.history.append((t, score, new_best))
        self._write(t, score, new_best)
        for key, value in (
            ("eval/success_rate", score.success_rate),
            ("eval/mean_reward", score.mean_return),
            ("eval/mean_int_angle_err_deg_s", score.mean_int_angle_err_deg_s),
            ("eval/loss_of_control", score.loss_of_control),
            ("eval/wall_s", round(score.wall_s, 2)),
            ("eval/best_success_rate", self.best.success_rate),
        ):
            self.logger.record(key, value)
        self.logger.record("time/total_timesteps", t, exclude="tensorboard")
        self.logger.dump(t)
        return score

    def _write(self, t: int, score: GridScore, new_best: bool) -> None:
        path = self.out / "validation.csv"
        cols = (
            "timesteps",
            "success_rate",
            "mean_return",
            "mean_int_angle_err_deg_s",
            "loss_of_control",
            "n",
            "wall_s",
            "is_best",
        )
        first = not path.is_file() or len(self.history) == 1
        with path.open("w" if first else "a", newline="") as f:
            w = csv.writer(f)
            if first:
                w.writerow(cols)
            w.writerow(
                [
                    t,
                    f"{score.success_rate:.6g}",
                    f"{score.mean_return:.6g}",
                    f"{score.mean_int_angle_err_deg_s:.6g}",
                    score.loss_of_control,
                    score.n,
                    f"{score.wall_s:.3f}",
                    int(new_best),
                ]
            )
        eps = [[e["return"] for e in s.episodes] for _, s, _ in self.history]
        np.savez(
            self.out / "evaluations.npz",
            timesteps=np.array([h[0] for h in self.history]),
            results=np.array(eps),
            ep_lengths=np.array([[e["steps"] for e in s.episodes] for _, s, _ in self.history]),
            successes=np.array([[e["success"] for e in s.episodes] for _, s, _ in self.history]),
        )
