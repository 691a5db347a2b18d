"""Smoke training (PPO and SAC, a few hundred steps) and a tiny evaluation through the CLIs.

Checks that every promised file is written, that the resolved configuration records the run,
and that the results table has the documented columns with values in their ranges. The
training is far too short to learn anything, so only INDI's numbers are checked against a
behaviour (issue 7: it settles the 1 deg alpha step at M15 within 5 s).
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import pytest
import yaml

pytest.importorskip("stable_baselines3")

from spaceplane_env.faults import load_suite  # noqa: E402
from train import evaluate as ev  # noqa: E402
from train import train as tr  # noqa: E402

ENV = "spaceplane_env/TVCAttitude-v0"


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("runs")
    out = {}
    # Short rollouts so that a full PPO update and an evaluation both happen.
    tr.main(
        [
            "--algo",
            "ppo",
            "--env",
            ENV,
            "--seed",
            "0",
            "--total-timesteps",
            "256",
            "--out",
            str(root / "ppo"),
            "--no-progress",
            "--set",
            "n_envs=2",
            "n_steps=64",
            "batch_size=64",
            "n_epochs=1",
            "eval_freq=128",
            "n_eval_episodes=1",
            "env_kwargs={mach: 15.0}",
            # Grid selection (the default) on a one-Mach grid: 8 validation episodes.
            "eval_grid_mach=[15.0]",
        ]
    )
    out["ppo"] = root / "ppo"
    tr.main(
        [
            "--algo",
            "sac",
            "--seed",
            "1",
            "--total-timesteps",
            "200",
            "--out",
            str(root / "sac"),
            "--set",
            "learning_starts=100",
            "batch_size=32",
            "gradient_steps=1",
            "train_freq=4",
            "eval_freq=200",
            # SB3's EvalCallback, the other selection rule.
            "eval_selection=return",
            "n_eval_episodes=1",
            "buffer_size=1000",
            "env_kwargs={mach: [10.0, 12.0]}",
        ]
    )
    out["sac"] = root / "sac"
    return out


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_training_writes_model_config_logs_and_curve(runs, algo):
    out = runs[algo]
    for name in (
        "model.zip",
        "vecnormalize.pkl",
        "best_model.zip",
        "best_vecnormalize.pkl",
        "config.yaml",
        "progress.csv",
        "evaluations.npz",
        "learning_curve.png",
    ):
        assert (out / name).is_file(), name
    assert list((out / "monitor").glob("*.monitor.csv"))
    cfg = yaml.safe_load((out / "config.yaml").read_text())
    assert cfg["algo"] == algo and cfg["env_id"] == ENV
    assert cfg["status"] == "done"
    assert cfg["timesteps_done"] >= cfg["hyperparams"]["n_timesteps"]
    assert cfg["hyperparams"]["train_faults"] == "training"
    assert cfg["hyperparams"]["eval_faults"] == "validation"
    assert cfg["wall_s"] > 0.0 and "--total-timesteps" in cfg["command"]
    with (out / "progress.csv").open() as f:
        header = next(csv.reader(f))
    assert "time/total_timesteps" in header and "eval/mean_reward" in header
    assert "eval/success_rate" in header
    if algo == "ppo":
        # Grid selection: two evaluations (128 and 256 steps) of 8 validation episodes.
        with (out / "validation.csv").open() as f:
            rows = list(csv.DictReader(f))
        assert [int(r["timesteps"]) for r in rows] == [128, 256]
        assert all(int(r["n"]) == 8 for r in rows) and int(rows[0]["is_best"]) == 1
        sel = cfg["selection"]
        assert sel["evaluations"] == 2 and sel["grid_episodes"] == 8
        assert sel["best_timesteps"] in (128, 256)
        assert "eval/mean_int_angle_err_deg_s" in header
    else:
        assert cfg["hyperparams"]["eval_selection"] == "return"
        assert not (out / "validation.csv").exists() and "selection" not in cfg


def test_overrides_reach_the_algorithm(runs):
    from stable_baselines3 import PPO

    model = PPO.load(str(runs["ppo"] / "model.zip"), device="cpu")
    assert model.n_steps == 64 and model.batch_size == 64 and model.n_envs == 2
    assert model.gamma == pytest.approx(0.99)


def test_tiny_evaluation_table(runs, tmp_path):
    suite = tmp_path / "one.yaml"
    suite.write_text(
        yaml.safe_dump(
            {
                "name": "one",
                "scenarios": [
                    {"name": "engine_2_out", "faults": [{"type": "engine_out", "engine": 2}]}
                ],
            }
        )
    )
    out = tmp_path / "eval"
    ev.main(
        [
            "--policies",
            "indi",
            f"sac={runs['sac']}",
            "--suite",
            str(suite),
            "--mach",
            "15",
            "--seeds",
            "0",
            "1",
            "--out",
            str(out),
            "--no-progress",
        ]
    )
    for name in ("episodes.csv", "summary.csv", "summary_by_mach.csv", "summary.md"):
        assert (out / name).is_file(), name
    with (out / "summary.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert tuple(rows[0].keys()) == ev.SUMMARY_COLUMNS
    # 2 policies x (nominal + 1 scenario).
    assert sorted((r["policy"], r["scenario"]) for r in rows) == [
        ("indi", "engine_2_out"),
        ("indi", "nominal"),
        ("sac", "engine_2_out"),
        ("sac", "nominal"),
    ]
    for r in rows:
        assert int(r["n"]) == 2
        assert 0.0 <= float(r["success_rate"]) <= 1.0
        assert 0 <= int(r["loss_of_control"]) <= 2
        for col in ("int_alpha_err_deg_s", "int_eta_s", "int_gimbal_deg_s", "overshoot_pct"):
            assert math.isfinite(float(r[col])) and float(r[col]) >= 0.0, col
        assert float(r["mean_return"]) <= 0.0
    indi = next(r for r in rows if r["policy"] == "indi" and r["scenario"] == "nominal")
    assert float(indi["success_rate"]) == 1.0
    assert float(indi["settling_time_s"]) < 5.0
    # The alpha error integral of a 1 deg step is below 1 deg times the settling time.
    assert 0.1 < float(indi["int_alpha_err_deg_s"]) < float(indi["settling_time_s"])
    with (out / "episodes.csv").open() as f:
        episodes = list(csv.DictReader(f))
    assert len(episodes) == 2 * 2 * 2
    assert tuple(episodes[0].keys()) == ev.EPISODE_COLUMNS
    md = (out / "summary.md").read_text()
    assert "| policy | scenario | n | success_rate |" in md


def test_replay_of_a_run_equals_its_evaluation(runs, tmp_path, capsys):
    """``spaceplane replay --model`` flies a training run as ``train.evaluate`` does: the saved
    observation normalisation applies (without it the PPO smoke model flew another episode)."""
    import json

    from spaceplane_env.cli import main

    out = tmp_path / "eval"
    ev.main(
        [
            "--policies",
            f"ppo={runs['ppo'] / 'model.zip'}",
            "--suite",
            "none",
            "--mach",
            "15",
            "--seeds",
            "0",
        ]
        + ["--out", str(out), "--no-progress"]
    )
    with (out / "episodes.csv").open() as f:
        row = next(csv.DictReader(f))
    capsys.readouterr()
    assert main(["replay", "--model", str(runs["ppo"] / "model.zip"), "--seed", "0", "--json"]) == 0
    text = capsys.readouterr().out
    got = json.loads(text[text.index("{") :])
    assert got["steps"] == int(row["steps"])
    assert got["return"] == pytest.approx(float(row["return"]), rel=1e-9)


def test_training_on_v1_with_an_indi_ft_residual(tmp_path):
    """TVCAttitude-v1 trains through the batched adapter with a residual on ``indi-ft``
    (gimbal_cutoff), chooses its checkpoint on the v1 validation grid and evaluates as a policy
    on v1 (its residual base flying the same env)."""
    out = tmp_path / "v1"
    tr.main(
        [
            "--algo", "ppo", "--env", "spaceplane_env/TVCAttitude-v1", "--seed", "0",
            "--config", "configs/train/ppo_residual_v1_indift.yaml",
            "--total-timesteps", "512", "--out", str(out), "--no-progress",
            "--set", "n_envs=4", "n_steps=64", "batch_size=128", "n_epochs=1",
            "eval_freq=256", "eval_grid_mach=[10.0]",
        ]
    )  # fmt: skip
    cfg = yaml.safe_load((out / "config.yaml").read_text())
    assert cfg["hyperparams"]["residual"]["base"] == "indi-ft"
    assert (out / "best_model.zip").is_file()
    rows = ev.run_episodes(
        ["indi-ft", f"agent={out}"],
        suite="v1_validation",
        machs=[10.0],
        env_id="spaceplane_env/TVCAttitude-v1",
        include_nominal=False,
    )
    n_val = len(load_suite("v1_validation").scenarios)
    assert {r["policy"] for r in rows} == {"indi-ft", "agent"} and len(rows) == 2 * n_val


def test_a_frame_stacked_agent_flies_the_same_in_the_grid_and_in_evaluation(tmp_path):
    """A ``frame_stack`` agent (its last 3 observations, VecFrameStack in training) scores the
    same episodes through the batched validation grid (train.terms.ObsHistory over all rows)
    as through train.evaluate's single envs (LearnedPolicy's own history), and its saved
    config carries the stack."""
    from stable_baselines3 import PPO

    from train.callbacks import GridEvaluator, validation_grid

    out = tmp_path / "stack"
    tr.main(
        [
            "--algo", "ppo", "--env", "spaceplane_env/TVCAttitude-v1", "--seed", "0",
            "--config", "configs/train/ppo_v1_residual_stack.yaml",
            "--total-timesteps", "512", "--out", str(out), "--no-progress",
            "--set", "n_envs=4", "n_steps=64", "batch_size=128", "n_epochs=1",
            "eval_freq=0", "frame_stack=3", "policy_kwargs={log_std_init: 0.0}",
        ]
    )  # fmt: skip
    cfg = yaml.safe_load((out / "config.yaml").read_text())
    hp = cfg["hyperparams"]
    assert hp["frame_stack"] == 3
    model = PPO.load(str(out / "model.zip"), device="cpu")
    n_obs = model.observation_space.shape[0]
    assert n_obs % 3 == 0
    pol = ev.LearnedPolicy(out)
    grid = validation_grid("v1_validation", [10.0], [0])[:6]
    g = GridEvaluator(
        grid, hp["env_kwargs"], hp["residual"], env_id="spaceplane_env/TVCAttitude-v1",
        frame_stack=3,
    )  # fmt: skip
    score = g.evaluate(lambda obs: pol.model.predict(pol.normalize(obs), deterministic=True)[0])
    rows = ev.run_episodes(
        [f"agent={out}"],
        suite="v1_validation",
        machs=[10.0],
        env_id="spaceplane_env/TVCAttitude-v1",
        include_nominal=False,
    )
    ref = {r["scenario"]: r for r in rows}
    for e in score.episodes:
        r = ref[e["scenario"]]
        assert e["steps"] == r["steps"] and e["success"] == r["success"], e
        # (returns differ: train.evaluate scores with the env's default reward, the grid with
        # the training config's; the flight itself is the same)
        assert e["int_alpha_err_deg_s"] == pytest.approx(r["int_alpha_err_deg_s"], rel=1e-6), e
    # the untrained agent moves the controls: its flights are not indi-ft's
    base = ev.run_episodes(
        ["indi-ft"],
        suite="v1_validation",
        machs=[10.0],
        env_id="spaceplane_env/TVCAttitude-v1",
        include_nominal=False,
    )
    assert [r["int_alpha_err_deg_s"] for r in rows] != [r["int_alpha_err_deg_s"] for r in base]


def test_diagnose_measures_a_run_and_a_reward_gap(runs, capsys):
    """train.diagnose: a run's deterministic and sampled rollouts in its own training stack
    (counts add up, a sampled policy moves more than its mean), and the return and success
    differences of two classic policies under a config's reward, per scenario class."""
    from train import diagnose

    res = diagnose.rollout(runs["ppo"], episodes=4, n_envs=2, seed=3)
    assert set(res) == {"deterministic", "sampled"}
    for m in res.values():
        assert m["episodes"] >= 4 and 0 <= m["ended_early"] <= m["episodes"]
        assert m["episodes_with_cut"] == 0  # v0 has no cutoff
        assert math.isfinite(m["mean_return"]) and m["mean_abs_action"] >= 0.0
    rows = diagnose.reward_gap(
        "configs/train/ppo_residual_v1_indift.yaml",
        ["indi-ft", "aindi:roll-tvc:onboard"],
        suite="v1_validation",
        machs=[10.0],
    )
    by = {r["class"]: r for r in rows}
    assert "gyro_noise" in by and "stuck_any" in by
    assert sum(r["n"] for r in rows) == len(load_suite("v1_validation").scenarios)
    for r in rows:
        assert math.isfinite(r["return_gap"]) and abs(r["success_flips"]) <= r["n"]
    assert diagnose.main(["rollout", str(runs["ppo"]), "--episodes", "2", "--envs", "2"]) == 0
    assert "deterministic" in capsys.readouterr().out
    with pytest.raises(ValueError, match="two policies"):
        diagnose.reward_gap("configs/train/ppo_residual_v1_indift.yaml", ["indi"])
    with pytest.raises(ValueError, match="config.yaml"):
        diagnose.rollout(runs["ppo"].parent / "nowhere")


def test_sensor_gain_one_is_the_base_itself():
    """train.diagnose.sensor_gain at gain 1 flies indi-ft itself (the same successes per
    scenario class as train.evaluate's indi-ft); a gain outside (0, 2] is refused."""
    from train import diagnose
    from train.evaluate import scenario_class

    got = diagnose.sensor_gain("indi-ft", 1.0, suite="v1_validation", machs=[10.0])
    rows = ev.run_episodes(
        ["indi-ft"], suite="v1_validation", machs=[10.0], env_id="spaceplane_env/TVCAttitude-v1"
    )
    want: dict[str, int] = {}
    for r in rows:
        want[scenario_class(r["scenario"])] = want.get(scenario_class(r["scenario"]), 0) + int(
            r["success"]
        )
    assert {r["class"]: r["success"] for r in got} == want
    with pytest.raises(ValueError, match="gain must be in"):
        diagnose.sensor_gain("indi-ft", 0.0)


def test_the_committed_v1_agent_flies_as_a_policy():
    """models/tvc-v1 loads as a policy (normalisation, frame stack, indi-ft base, the gain
    residual) and meets the envelope on the nominal 1 deg step at Mach 10."""
    import gymnasium as gym

    from spaceplane_env.envs.episodes import run_episode

    pol = ev.LearnedPolicy("models/tvc-v1")
    assert pol.frame_stack == 4 and pol.residual.target == "omega_dot_gain"
    env = gym.make(
        "spaceplane_env/TVCAttitude-v1", mach=10.0, action_mode="gimbal_cutoff",
        allocation="roll-tvc",
    )  # fmt: skip
    pol.reset()
    _, info, _, steps = run_episode(env, pol, seed=0)
    assert steps == 250 and info["metrics"]["success"]


def test_the_committed_agent_scores_the_same_in_the_grid_and_in_evaluation():
    """The gain residual with a frame stack flies the same episodes through the batched
    validation grid (what chose the checkpoint) as through train.evaluate's single envs."""
    from train.callbacks import GridEvaluator, validation_grid

    pol = ev.LearnedPolicy("models/tvc-v1")
    hp = yaml.safe_load(Path("models/tvc-v1/config.yaml").read_text())["hyperparams"]
    grid = [p for p in validation_grid("v1_validation", [10.0], [0]) if "noise" in p.scenario]
    g = GridEvaluator(
        grid, hp["env_kwargs"], hp["residual"], env_id="spaceplane_env/TVCAttitude-v1",
        frame_stack=hp["frame_stack"],
    )  # fmt: skip
    score = g.evaluate(lambda obs: pol.model.predict(pol.normalize(obs), deterministic=True)[0])
    rows = ev.run_episodes(
        ["agent=models/tvc-v1"], suite="v1_validation", machs=[10.0],
        env_id="spaceplane_env/TVCAttitude-v1", include_nominal=False,
    )  # fmt: skip
    ref = {r["scenario"]: r for r in rows}
    assert len(score.episodes) == 5
    for e in score.episodes:
        r = ref[e["scenario"]]
        assert e["steps"] == r["steps"] and e["success"] == r["success"], e
        assert e["int_alpha_err_deg_s"] == pytest.approx(r["int_alpha_err_deg_s"], rel=1e-6), e


def test_the_cli_flies_a_v1_run_on_v1(capsys):
    """spaceplane evaluate --model takes the env version from the run's config.yaml, and
    refuses another one with a one-line error."""
    import json

    from spaceplane_env.cli import main

    assert main(["evaluate", "--model", "models/tvc-v1", "--mach", "10", "--json"]) == 0
    text = capsys.readouterr().out
    got = json.loads(text[text.index("{") :])
    assert got["env_version"] == 1 and got["success"]
    assert main(["evaluate", "--model", "models/tvc-v1", "--env-version", "0"]) == 2
    assert "trained on TVCAttitude-v1" in capsys.readouterr().err
