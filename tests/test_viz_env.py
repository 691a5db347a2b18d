"""Recordings of the real env: same seed, same recorded data; the wrapper changes nothing."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("rerun")
pytest.importorskip("spaceplane_env.envs")
pytest.importorskip("baselines.policies")

from spaceplane_env.cli.episode import make_env, make_policy, run_episode  # noqa: E402
from spaceplane_env.viz.recording import RecordEpisodes  # noqa: E402
from spaceplane_env.viz.rerun_adapter import read_rrd, temporal_entity_paths  # noqa: E402

FAULTS = [{"type": "engine_out", "engine": 2, "onset_s": 0.4}]
DURATION_S = 2.0


def _recorded(tmp_path, name, seed):
    env = RecordEpisodes(make_env(15.0, None, FAULTS, DURATION_S, slosh=False), tmp_path / name)
    trace, *_ = run_episode(env, make_policy("indi", None, env), seed=seed)
    env.close()
    return trace, read_rrd(env.paths[0])


def test_same_seed_same_recording(tmp_path):
    tr_a, rec_a = _recorded(tmp_path, "a", seed=3)
    tr_b, rec_b = _recorded(tmp_path, "b", seed=3)
    n = len(tr_a)
    assert n == round(DURATION_S / 0.04) + 1
    for path in temporal_entity_paths(tr_a):
        assert rec_a.temporal[path].n_rows == n, path
    assert rec_a.recording_id == rec_b.recording_id
    for path, ent in rec_a.temporal.items():
        other = rec_b.temporal[path]
        for comp, rows in ent.components.items():
            np.testing.assert_array_equal(np.stack(rows), np.stack(other.components[comp]))
    # The fault shows as an event at its onset.
    ev = rec_a.temporal["events"]
    np.testing.assert_allclose(ev.index["time"], [0.4], atol=0.04)


def test_wrapper_does_not_change_the_episode(tmp_path):
    plain_env = make_env(15.0, None, FAULTS, DURATION_S, slosh=False)
    plain, *_ = run_episode(plain_env, make_policy("indi", None, plain_env), seed=5)
    plain_env.close()
    rec, _ = _recorded(tmp_path, "c", seed=5)
    for name in ("angles_rad", "omega_b_radps", "gimbal_rad", "thrust_n", "reward"):
        np.testing.assert_array_equal(getattr(plain, name), getattr(rec, name))


@pytest.mark.slow
def test_replay_sb3_model(tmp_path, capsys):
    import gymnasium as gym
    from stable_baselines3 import PPO

    from spaceplane_env.cli import main
    from spaceplane_env.envs import ENV_ID

    PPO("MlpPolicy", gym.make(ENV_ID, mach=12.0), device="cpu").save(tmp_path / "ppo.zip")
    rrd = tmp_path / "ppo.rrd"
    argv = ["replay", "--model", str(tmp_path / "ppo.zip"), "--mach", "12", "--duration", "1"]
    assert main([*argv, "--rrd", str(rrd), "--json"]) == 0
    assert '"controller": "ppo"' in capsys.readouterr().out
    assert read_rrd(rrd).temporal["plots/alpha"].n_rows == 26
