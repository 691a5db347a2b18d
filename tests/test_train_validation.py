"""Checkpoint selection on the validation grid (train.callbacks.GridValidation, issue 8).

The selection rule is driven by a stub evaluator whose scores are given, so the kept checkpoint
is known; the grid evaluator itself is checked against the single env's per-episode metrics
(train.evaluate) and for determinism with a real (untrained) policy.
"""

from __future__ import annotations

import csv

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from train import callbacks as cb  # noqa: E402
from train import config as C  # noqa: E402

ENV = "spaceplane_env/TVCAttitude-v0"


def _score(success, err, ret=-50.0, n=8, lost=0):
    eps = [{"return": ret, "steps": 250, "success": i < round(success * n)} for i in range(n)]
    return cb.GridScore(success, ret, err, lost, n, 0.01, eps)


def test_is_better_orders_by_success_then_error():
    assert cb.is_better(_score(0.0, 9.0), None)
    assert cb.is_better(_score(0.5, 9.0), _score(0.375, 1.0))  # success first
    assert not cb.is_better(_score(0.375, 1.0), _score(0.5, 9.0))
    assert cb.is_better(_score(0.5, 3.0), _score(0.5, 4.0))  # then lower error
    assert not cb.is_better(_score(0.5, 4.0), _score(0.5, 3.0))
    assert not cb.is_better(_score(0.5, 3.0), _score(0.5, 3.0))  # a full tie keeps the first
    # At equal success, fewer losses of control beat a lower error (a lost episode stops
    # integrating its error early).
    assert cb.is_better(_score(0.5, 6.0, lost=2), _score(0.5, 3.0, lost=3))
    assert not cb.is_better(_score(0.5, 3.0, lost=3), _score(0.5, 6.0, lost=2))
    # The mean return plays no part (SB3's EvalCallback criterion).
    assert not cb.is_better(_score(0.5, 3.0, ret=-1.0), _score(0.5, 3.0, ret=-100.0))


class _StubEvaluator:
    def __init__(self, scores):
        self.scores = list(scores)

    def evaluate_model(self, model, vec_normalize=None):
        return self.scores.pop(0)


class _StubModel:
    """Enough of an SB3 algorithm for the callback: timesteps, a logger and ``save``."""

    def __init__(self, out):
        from stable_baselines3.common.logger import configure

        self.num_timesteps = 0
        self.logger = configure(str(out), ["csv"])

    def get_vec_normalize_env(self):
        return None

    def save(self, path):
        with open(path, "w") as f:
            f.write(str(self.num_timesteps))


def test_grid_validation_keeps_the_checkpoint_of_the_best_score(tmp_path):
    seq = [
        (0.375, 4.0),
        (0.625, 5.0),  # higher success: kept
        (0.625, 4.5),  # same success, lower error: kept
        (0.625, 4.5),  # full tie: not kept
        (0.5, 1.0),  # lower success, however small the error: not kept
        (0.25, 9.0),
    ]
    callback = cb.GridValidation(_StubEvaluator(_score(s, e) for s, e in seq), 10, tmp_path)
    model = _StubModel(tmp_path)
    callback.init_callback(model)
    for step in range(1, 10 * len(seq) + 1):
        model.num_timesteps = step * 4
        callback.on_step()
    assert [h[0] for h in callback.history] == [40, 80, 120, 160, 200, 240]
    assert callback.best_timesteps == 120
    assert (tmp_path / "best_model.zip").read_text() == "120"
    assert callback.best.success_rate == 0.625 and callback.best.mean_int_angle_err_deg_s == 4.5
    with (tmp_path / "validation.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert [int(r["is_best"]) for r in rows] == [1, 1, 1, 0, 0, 0]
    assert [float(r["success_rate"]) for r in rows] == [s for s, _ in seq]
    with (tmp_path / "progress.csv").open() as f:
        prog = list(csv.DictReader(f))
    assert len(prog) == len(seq)
    assert [float(r["eval/success_rate"]) for r in prog] == [s for s, _ in seq]
    assert [float(r["eval/best_success_rate"]) for r in prog] == [0.375] + [0.625] * 5
    assert all(float(r["eval/mean_reward"]) == -50.0 for r in prog)
    npz = np.load(tmp_path / "evaluations.npz")
    assert npz["timesteps"].tolist() == [40, 80, 120, 160, 200, 240]
    assert npz["results"].shape == npz["successes"].shape == (len(seq), 8)
    assert npz["successes"][1].mean() == 0.625


def test_grid_covers_every_validation_scenario_mach_and_seed():
    from spaceplane_env.faults import load_suite

    grid = cb.validation_grid("validation", [5, 10, 15, 20], [0, 3])
    names = load_suite("validation").scenario_names
    assert len(grid) == len(names) * 4 * 2
    assert {(p.scenario, p.mach, p.seed) for p in grid} == {
        (n, m, s) for n in names for m in (5.0, 10.0, 15.0, 20.0) for s in (0, 3)
    }


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"suite": "heldout"}, "held-out suite"),
        ({"suite": "none"}, "must name a suite"),
        ({"machs": [4.0]}, "eval_grid_mach"),
        ({"machs": []}, "eval_grid_mach"),
        ({"seeds": [-1]}, "eval_grid_seeds"),
        ({"seeds": [0.5]}, "eval_grid_seeds"),
    ],
)
def test_bad_grid_is_refused(kwargs, match):
    args = {"suite": "validation", "machs": [5.0], "seeds": [0], **kwargs}
    with pytest.raises(ValueError, match=match):
        cb.validation_grid(**args)


def test_unknown_selection_rule_is_refused(tmp_path):
    from train import train as tr

    with pytest.raises(ValueError, match="eval_selection must be one of"):
        C.check_eval_selection("reward")
    with pytest.raises(ValueError, match="eval_selection must be one of"):
        tr.train("ppo", ENV, overrides={"eval_selection": "best"}, out=tmp_path / "r")
    assert not (tmp_path / "r").exists()


def test_grid_with_zero_residual_matches_the_single_env_evaluation():
    """INDI through the batched grid (zero residual) equals train.evaluate's single envs."""
    from train.evaluate import run_episodes

    machs = [5.0, 20.0]
    grid = cb.validation_grid("validation", machs, [0])
    ev = cb.GridEvaluator(grid, {"mach": [5.0, 20.0], "action_mode": "gimbal"}, {"base": "indi"})
    score = ev.evaluate(lambda obs: np.zeros((obs.shape[0], 7), np.float32))
    rows = run_episodes(
        ["indi"],
        "validation",
        machs,
        [0],
        env_kwargs={"action_mode": "gimbal"},
        include_nominal=False,
    )
    ref = {(r["scenario"], r["mach"]): r for r in rows}
    assert len(score.episodes) == len(ref) == 16
    for e in score.episodes:
        r = ref[(e["scenario"], e["mach"])]
        assert e["steps"] == r["steps"] and e["success"] == r["success"], e
        assert e["lost_control"] == r["lost_control"], e
        assert e["return"] == pytest.approx(r["return"], rel=1e-12), e
        assert e["int_alpha_err_deg_s"] == pytest.approx(r["int_alpha_err_deg_s"], rel=1e-12)
    assert score.success_rate == np.mean([r["success"] for r in rows])
    # Some validation cases are lost by INDI and some flown, so the score can discriminate.
    assert 0.0 < score.success_rate < 1.0 and score.loss_of_control > 0


def test_same_policy_scores_the_same_twice():
    from stable_baselines3 import PPO

    from train.envs import make_vec_env

    venv = make_vec_env(
        1, 0, ENV, {"mach": 15.0, "action_mode": "gimbal"}, residual={"base": "indi"}
    )
    model = PPO(
        "MlpPolicy", venv, n_steps=64, seed=0, device="cpu", policy_kwargs={"log_std_init": 0.0}
    )
    grid = cb.validation_grid("validation", [10.0], [0, 1])
    ev = cb.GridEvaluator(grid, {"action_mode": "gimbal"}, {"base": "indi", "scale": 0.5})
    a, b = ev.evaluate_model(model), ev.evaluate_model(model)
    assert a.episodes == b.episodes
    assert (a.success_rate, a.mean_return, a.mean_int_angle_err_deg_s) == (
        b.success_rate,
        b.mean_return,
        b.mean_int_angle_err_deg_s,
    )
    # The untrained residual moves the controls: its returns are not INDI's.
    indi = ev.evaluate(lambda obs: np.zeros((obs.shape[0], 7), np.float32))
    assert [e["return"] for e in a.episodes] != [e["return"] for e in indi.episodes]
