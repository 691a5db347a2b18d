"""The SB3 VecEnv adapter over the batched env equals SB3's DummyVecEnv of single envs."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3.common.env_util import make_vec_env as sb3_make_vec_env  # noqa: E402
from stable_baselines3.common.monitor import Monitor  # noqa: E402
from stable_baselines3.common.vec_env import (  # noqa: E402
    VecFrameStack,
    VecMonitor,
    VecNormalize,
)

from spaceplane_env.envs import ENV_ID, TVCAttitudeVectorEnv  # noqa: E402
from spaceplane_env.sb3 import BatchedVecEnv, make_vec_env  # noqa: E402
from spaceplane_env.wrappers import RandomFault  # noqa: E402

# A tight loss-of-control bound and short episodes: terminations, truncations and both kinds
# of reset inside a few dozen steps.
TIGHT = {"termination": {"angle_error_deg": 1.3, "rate_dps": 3.0}}
KW = {"mach": [5.0, 20.0], "config": TIGHT, "max_episode_steps": 9}


def _pair(n, seed, faults=None, **kw):
    ours = make_vec_env(n, seed=seed, **KW, faults=faults, **kw)
    single_kw = dict(KW, **kw)
    theirs = sb3_make_vec_env(
        ENV_ID,
        n_envs=n,
        seed=seed,
        env_kwargs=single_kw,
        wrapper_class=None if faults is None else RandomFault,
        wrapper_kwargs=None if faults is None else {"suite": faults},
    )
    return ours, theirs


def _run_side_by_side(ours, theirs, n_steps, rng, scale=1.0):
    o1, o2 = ours.reset(), theirs.reset()
    assert o1.dtype == o2.dtype == np.float32 and np.array_equal(o1, o2)
    counts = {"terminated": 0, "truncated": 0}
    for _ in range(n_steps):
        a = rng.uniform(-scale, scale, (ours.num_envs,) + ours.action_space.shape)
        a = a.astype(np.float32)
        o1, r1, d1, i1 = ours.step(a)
        o2, r2, d2, i2 = theirs.step(a)
        assert np.array_equal(o1, o2)
        assert r1.dtype == r2.dtype and np.array_equal(r1, r2)
        assert np.array_equal(d1, d2)
        for a_, b_ in zip(i1, i2, strict=True):
            assert a_["TimeLimit.truncated"] == b_["TimeLimit.truncated"]
            assert ("terminal_observation" in a_) == ("terminal_observation" in b_)
            if "terminal_observation" in b_:
                assert np.array_equal(a_["terminal_observation"], b_["terminal_observation"])
                assert a_["episode"]["r"] == b_["episode"]["r"]
                assert a_["episode"]["l"] == b_["episode"]["l"]
                key = "truncated" if b_["TimeLimit.truncated"] else "terminated"
                counts[key] += 1
    return counts


def test_adapter_equals_dummy_vec_env_with_autoresets_and_truncation():
    ours, theirs = _pair(4, seed=3)
    counts = _run_side_by_side(ours, theirs, 40, np.random.default_rng(1))
    assert counts["terminated"] >= 4 and counts["truncated"] >= 4, counts


def test_adapter_equals_dummy_vec_env_with_a_fault_suite_and_gimbal_actions():
    ours, theirs = _pair(3, seed=11, faults="training", action_mode="gimbal", allocation="roll-tvc")
    counts = _run_side_by_side(ours, theirs, 30, np.random.default_rng(2), scale=0.3)
    assert sum(counts.values()) >= 3, counts


def test_seeds_are_taken_at_the_next_reset_only():
    ours, theirs = _pair(2, seed=5)
    _run_side_by_side(ours, theirs, 12, np.random.default_rng(3))
    # a reset without seed() continues each sub-env's generator, as DummyVecEnv's reset does
    _run_side_by_side(ours, theirs, 12, np.random.default_rng(4))
    ours.seed(100)
    theirs.seed(100)
    _run_side_by_side(ours, theirs, 5, np.random.default_rng(5))


def test_vec_env_contract():
    venv = make_vec_env(3, seed=0, mach=12.0)
    assert isinstance(venv, BatchedVecEnv)
    assert isinstance(venv.venv, TVCAttitudeVectorEnv)
    assert venv.num_envs == 3
    obs = venv.reset()
    assert obs.shape == (3,) + venv.observation_space.shape
    assert venv.observation_space.contains(obs[0])
    venv.step_async(np.zeros((3, 3), np.float32))
    obs, rew, done, infos = venv.step_wait()
    assert rew.shape == (3,) and rew.dtype == np.float32 and done.dtype == bool
    assert len(infos) == 3 and all("TimeLimit.truncated" in i for i in infos)
    assert venv.get_attr("max_episode_steps") == [250, 250, 250]
    assert venv.get_attr("max_episode_steps", indices=[1]) == [250]
    assert venv.has_attr("fault_interface")
    assert venv.env_is_wrapped(Monitor) == [True, True, True]
    assert make_vec_env(2, monitor=False).env_is_wrapped(Monitor) == [False, False]
    venv.set_attr("max_episode_steps", 30)
    assert venv.venv.max_episode_steps == 30
    with pytest.raises(ValueError, match="rows of one batched env"):
        venv.set_attr("max_episode_steps", 20, indices=[0])
    assert venv.env_method("close_extras") == [None, None, None]
    assert venv.render() is None
    assert venv.get_images() == [None, None, None]
    venv.close()


def test_step_wait_without_step_async_and_bad_arguments_are_refused():
    venv = make_vec_env(2, seed=0)
    venv.reset()
    with pytest.raises(RuntimeError, match="step_async"):
        venv.step_wait()
    with pytest.raises(ValueError, match="num_envs"):
        make_vec_env(0)
    with pytest.raises(ValueError, match="seed"):
        make_vec_env(2, seed="a")
    with pytest.raises(ValueError, match="actions must have shape"):
        venv.step(np.zeros((3, 3), np.float32))
    with pytest.raises(IndexError, match="outside"):
        venv.get_attr("max_episode_steps", indices=[5])


def test_works_under_vec_normalize_frame_stack_and_vec_monitor():
    rng = np.random.default_rng(0)
    inner = make_vec_env(4, seed=1, monitor=False, **KW)
    venv = VecNormalize(VecFrameStack(VecMonitor(inner), n_stack=2), gamma=0.99)
    obs = venv.reset()
    assert obs.shape == (4, 2 * inner.observation_space.shape[0])
    episodes = 0
    for _ in range(30):
        obs, rew, done, infos = venv.step(rng.uniform(-1, 1, (4, 3)).astype(np.float32))
        assert np.all(np.isfinite(obs)) and np.all(np.isfinite(rew))
        episodes += sum("episode" in i for i in infos)
    assert episodes >= 4
    assert venv.obs_rms.count > 30


def test_monitor_statistics_equal_vec_monitor():
    # the adapter's Monitor statistics against VecMonitor over the same (float32) rewards
    rng = np.random.default_rng(7)
    a = make_vec_env(3, seed=2, **KW)
    b = VecMonitor(make_vec_env(3, seed=2, monitor=False, **KW))
    a.reset()
    b.reset()
    for _ in range(25):
        act = rng.uniform(-1, 1, (3, 3)).astype(np.float32)
        _, _, _, ia = a.step(act)
        _, _, _, ib = b.step(act)
        for x, y in zip(ia, ib, strict=True):
            assert ("episode" in x) == ("episode" in y)
            if "episode" in x:
                assert x["episode"]["l"] == y["episode"]["l"]
                assert x["episode"]["r"] == pytest.approx(y["episode"]["r"], rel=1e-5)


@pytest.mark.slow
def test_adapter_equals_dummy_vec_env_with_slosh():
    # slosh states through the adapter (the vector env's row-by-row default, equal to single
    # envs bit for bit); compiles the slosh env step
    ours, theirs = _pair(2, seed=1, slosh=True)
    counts = _run_side_by_side(ours, theirs, 20, np.random.default_rng(6))
    assert sum(counts.values()) >= 2, counts
