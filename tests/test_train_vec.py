"""Training envs through the batched adapter equal the DummyVecEnv stack of single envs."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from train.envs import ENV_ID, make_vec_env  # noqa: E402

TIGHT = {"termination": {"angle_error_deg": 1.5, "rate_dps": 4.0}}


@pytest.mark.parametrize(
    ("env_kwargs", "residual", "shaping"),
    [
        ({"mach": [5.0, 20.0], "config": TIGHT, "max_episode_steps": 12}, None, None),
        (
            {
                "mach": [5.0, 20.0],
                "action_mode": "gimbal",
                "allocation": "roll-tvc",
                "config": TIGHT,
                "max_episode_steps": 12,
            },
            {"base": "indi", "scale": 0.25, "penalty": 0.05},
            {"weight": 0.1, "after_s": 0.2},
        ),
        (
            {
                "mach": [5.0, 20.0],
                "action_mode": "gimbal",
                "allocation": "roll-tvc",
                "config": TIGHT,
                "max_episode_steps": 12,
            },
            {"base": "indi", "target": "omega_dot_gain", "scale": 0.9, "penalty": 0.05},
            None,
        ),
    ],
)
def test_batched_training_stack_equals_the_dummy_stack(env_kwargs, residual, shaping):
    kw = dict(env_kwargs=env_kwargs, train_faults="training", residual=residual, shaping=shaping)
    a = make_vec_env(4, 9, ENV_ID, vec_env="batched", **kw)
    b = make_vec_env(4, 9, ENV_ID, vec_env="dummy", **kw)
    assert a.observation_space == b.observation_space
    oa, ob = a.reset(), b.reset()
    assert np.array_equal(oa, ob)
    rng = np.random.default_rng(0)
    ends = 0
    for _ in range(36):
        act = rng.uniform(-1, 1, (4,) + a.action_space.shape).astype(np.float32)
        oa, ra, da, ia = a.step(act)
        ob, rb, db, ib = b.step(act)
        assert np.array_equal(oa, ob)
        assert np.array_equal(da, db)
        # the same rewards up to float32 rounding of the intermediate sums
        np.testing.assert_allclose(ra, rb, rtol=2e-7, atol=1e-6)
        for x, y in zip(ia, ib, strict=True):
            assert x["TimeLimit.truncated"] == y["TimeLimit.truncated"]
            if "terminal_observation" in y:
                assert np.array_equal(x["terminal_observation"], y["terminal_observation"])
                assert x["episode"]["l"] == y["episode"]["l"]
                assert x["episode"]["r"] == pytest.approx(y["episode"]["r"], rel=1e-5, abs=1e-4)
                ends += 1
            if residual:
                assert np.array_equal(x["base_action"], y["base_action"])
    assert ends >= 4


def test_batched_stack_refuses_an_eval_suite_and_unknown_kinds():
    with pytest.raises(ValueError, match="vec_env='dummy'"):
        make_vec_env(2, 0, ENV_ID, eval_faults="validation")
    with pytest.raises(ValueError, match="vec_env must be one of"):
        make_vec_env(2, 0, ENV_ID, vec_env="subproc")


def test_obs_history_equals_vec_frame_stack_through_resets():
    """train.terms.ObsHistory (the evaluation's history) gives the agent what SB3's
    VecFrameStack gives it in training, step by step, episode ends included."""
    from train.terms import ObsHistory

    kw = dict(
        env_kwargs={"mach": [5.0, 20.0], "config": TIGHT, "max_episode_steps": 12},
        train_faults="training",
    )
    stacked = make_vec_env(3, 4, ENV_ID, frame_stack=3, **kw)
    plain = make_vec_env(3, 4, ENV_ID, **kw)
    obs, raw = stacked.reset(), plain.reset()
    n_obs = raw.shape[1]
    assert stacked.observation_space.shape == (3 * n_obs,)
    hist = ObsHistory(3, n_obs, 3)
    start = np.ones(3, bool)
    rng = np.random.default_rng(1)
    ends = 0
    for t in range(40):
        assert np.array_equal(obs, hist.push(raw, start)), t
        if t == 0:  # at an episode start the older slots are zeros
            assert not obs[:, : 2 * n_obs].any()
        act = rng.uniform(-1, 1, (3,) + plain.action_space.shape).astype(np.float32)
        obs, _, done, _ = stacked.step(act)
        raw, _, start, _ = plain.step(act)
        assert np.array_equal(done, start)
        ends += int(done.sum())
    assert ends >= 3


@pytest.mark.parametrize("bad", [0, 1, 33, 2.5, True, "4"])
def test_frame_stack_out_of_range_is_refused(bad):
    with pytest.raises(ValueError, match="frame_stack"):
        make_vec_env(1, 0, ENV_ID, frame_stack=bad)


def test_residual_scale_per_action_entry():
    """A list scale corrects each action entry by its own factor; a wrong length or a value
    outside (0, 2] is refused with the parameter's name."""
    from train.terms import ResidualBase

    r = ResidualBase("indi", [0.25] * 7 + [1.5] * 3, action_mode="gimbal_cutoff")
    base = -np.ones((2, 10), np.float32)
    out = r.combine(base, np.ones((2, 10), np.float32))
    np.testing.assert_allclose(out[:, :7], -0.75)
    np.testing.assert_allclose(out[:, 7:], 0.5)
    with pytest.raises(ValueError, match="residual scale has 10 entries"):
        ResidualBase("indi", [0.25] * 7 + [1.5] * 3, action_mode="gimbal")
    for bad in ([], [0.5, 0.0], [[0.5]], 3.0):
        with pytest.raises(ValueError, match="residual scale"):
            ResidualBase("indi", bad)


def test_an_omega_dot_residual_corrects_what_the_base_reads():
    """``target: omega_dot_gain``: the env flies the base controller's action for the
    observation whose angular acceleration is read at the gain 1 + scale * agent."""
    from baselines.policies import make_policy
    from spaceplane_env.envs.layout import O_OMEGA_DOT
    from spaceplane_env.envs.vector import TVCAttitudeVectorEnv
    from train.terms import ResidualBase

    vector_env = TVCAttitudeVectorEnv(num_envs=3, mach=[5.0, 20.0], action_mode="gimbal")
    obs, _ = vector_env.reset(seed=2)
    fly = make_policy("indi", vector_env)
    for k in range(5):  # into the step response, where the angular acceleration is not zero
        obs = vector_env.step(fly.predict(obs, episode_start=np.full(3, k == 0))[0])[0]
    assert np.all(np.abs(obs[:, O_OMEGA_DOT + 1]) > 0.0)
    r = ResidualBase("indi", [0.5, 1.0, 0.25], vector_env, target="omega_dot_gain")
    ref = make_policy("indi", vector_env)
    assert r.n_agent == 3
    start = np.ones(3, bool)
    agent = np.array([[0.0, 0.0, 0.0], [1.0, -0.5, 0.25], [2.0, 2.0, 2.0]], np.float32)
    got = r.act(obs, agent, start)
    moved = np.array(obs, np.float64)
    # the agent's entries are clipped to [-1, 1] first
    moved[:, O_OMEGA_DOT : O_OMEGA_DOT + 3] *= 1.0 + np.array([0.5, 1.0, 0.25]) * np.clip(
        agent, -1, 1
    )
    want = ref.predict(moved, episode_start=start)[0]
    np.testing.assert_array_equal(got, want)
    assert not np.array_equal(got[1], ref.predict(obs, episode_start=start)[0][1])
    with pytest.raises(ValueError, match="one entry per axis"):
        ResidualBase("indi", [0.1] * 7, target="omega_dot_gain")
    with pytest.raises(ValueError, match="keeps its sign"):
        ResidualBase("indi", 1.5, target="omega_dot_gain")
    with pytest.raises(ValueError, match="residual target must be one of"):
        ResidualBase("indi", 0.1, target="gimbal")
