"""train.sweep: a two-run sweep on local Ray and in-process, its table, skips and failures."""

from __future__ import annotations

import pytest
import yaml

pytest.importorskip("stable_baselines3")

from train.sweep import load_sweep, main, runs_of, sweep  # noqa: E402


def test_grid_times_seeds_names_every_run(tmp_path):
    p = tmp_path / "s.yaml"
    p.write_text(
        yaml.safe_dump(
            {
                "algo": "ppo",
                "seeds": [0, 3],
                "grid": {"learning_rate": [1e-4, 3e-4], "gamma": [0.9]},
            }
        )
    )
    runs = runs_of(load_sweep(p))
    assert [r["name"] for r in runs] == [
        "gamma-0.9_learning_rate-0.0001_seed0",
        "gamma-0.9_learning_rate-0.0001_seed3",
        "gamma-0.9_learning_rate-0.0003_seed0",
        "gamma-0.9_learning_rate-0.0003_seed3",
    ]
    assert runs[2]["overrides"] == {"gamma": 0.9, "learning_rate": 3e-4}


@pytest.mark.parametrize(
    ("spec", "match"),
    [
        ({"algo": "a2c"}, "algo must be one of"),
        ({"algo": "ppo", "seeds": []}, "seeds"),
        ({"algo": "ppo", "grid": {"gamma": []}}, "grid"),
        ({"algo": "ppo", "sedes": [0]}, "unknown key"),
    ],
)
def test_bad_sweep_files_are_refused(tmp_path, spec, match):
    p = tmp_path / "s.yaml"
    p.write_text(yaml.safe_dump(spec))
    with pytest.raises(ValueError, match=match):
        load_sweep(p)


def test_ray_sweep_writes_runs_and_table_then_skips_them(tmp_path):
    pytest.importorskip("ray")
    out = sweep("configs/sweep/smoke.yaml", backend="ray", out=tmp_path / "sw")
    summary = yaml.safe_load((out / "sweep.yaml").read_text())
    assert [r["status"] for r in summary["runs"]] == ["done", "done"]
    for name in ("seed0", "seed1"):
        assert (out / name / "model.zip").is_file()
        assert (out / name / "config.yaml").is_file()
        assert list((out / name / "monitor").glob("*.monitor.csv"))
    table = (out / "evaluation" / "summary.md").read_text()
    assert "seed0" in table and "seed1" in table
    # a rerun skips the finished runs (locally this time)
    again = sweep("configs/sweep/smoke.yaml", backend="local", out=tmp_path / "sw")
    summary = yaml.safe_load((again / "sweep.yaml").read_text())
    assert all(r["status"].startswith("skipped") for r in summary["runs"])


def test_a_failed_run_is_reported_and_the_others_go_on(tmp_path, capsys):
    p = tmp_path / "s.yaml"
    p.write_text(
        yaml.safe_dump(
            {
                "algo": "ppo",
                "config": "configs/train/ppo.yaml",
                "total_timesteps": 256,
                "seeds": [0],
                # n_steps 0 fails inside the algorithm; 64 trains
                "grid": {"n_steps": [0, 64]},
                "overrides": {"n_envs": 2, "batch_size": 64, "n_epochs": 1, "eval_freq": 0},
                "evaluate": {"suite": "none", "mach": [10.0], "seeds": [0]},
            }
        )
    )
    rc = main(["--config", str(p), "--out", str(tmp_path / "sw")])
    assert rc == 1
    summary = yaml.safe_load((tmp_path / "sw" / "sweep.yaml").read_text())
    status = {r["name"]: r["status"] for r in summary["runs"]}
    assert status["n_steps-0_seed0"].startswith("failed")
    assert status["n_steps-64_seed0"] == "done"
    assert (tmp_path / "sw" / "n_steps-0_seed0" / "error.txt").is_file()
    assert summary["failed"] == ["n_steps-0_seed0"]
    assert "evaluation table" in capsys.readouterr().out
