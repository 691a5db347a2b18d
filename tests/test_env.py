"""API conformance and behaviour of spaceplane_env/TVCAttitude-v0 (issue 7)."""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import spaceplane_env.envs  # noqa: F401  (registers the env)
from spaceplane_env.envs import ENV_ID, TVCAttitudeEnv
from spaceplane_env.envs import _kernels as Kn
from spaceplane_env.envs import layout as EL

# check_env warns that a wrapped env is not the raw env; that is a note about the checker, not
# about the env, so it is the one warning let through.
_WRAPPED_NOTE = ".*is different from the unwrapped version"


def strict_check(env, skip_render: bool = True) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message=_WRAPPED_NOTE)
        check_env(env, skip_render_check=skip_render)


def sb3_check(env) -> None:
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_check_env(env, warn=True)


@pytest.fixture(scope="module")
def env():
    e = gym.make(ENV_ID, mach=15.0)
    yield e
    e.close()


@pytest.mark.parametrize("mode", ["moment_fractions", "gimbal"])
def test_check_env_both_action_modes(mode):
    env = gym.make(ENV_ID, mach=15.0, action_mode=mode, render_mode="rgb_array")
    strict_check(env.unwrapped, skip_render=False)
    strict_check(env)
    sb3_check(env)
    assert env.action_space.shape == ((3,) if mode == "moment_fractions" else (7,))
    assert env.observation_space.dtype == np.float32
    assert np.all(np.isfinite(env.observation_space.low))
    assert np.all(np.isfinite(env.observation_space.high))


def test_registered_with_time_limit(env):
    assert env.spec.max_episode_steps == 250
    short = gym.make(ENV_ID, max_episode_steps=5)
    short.reset(seed=0)
    flags = [short.step(np.zeros(3))[3] for _ in range(5)]
    assert flags == [False] * 4 + [True]


def test_step_types_and_reset_state(env):
    obs, info = env.reset(seed=1)
    base = env.unwrapped
    assert obs.dtype == np.float32 and obs.shape == env.observation_space.shape
    # Trim start: alpha at the design point's reference, beta = sigma = rates = 0.
    assert obs[EL.O_ANGLES] == pytest.approx(base.design.alpha_ref_rad, abs=1e-7)
    assert np.all(obs[EL.O_RATES : EL.O_RATES + 3] == 0.0)
    assert obs[EL.O_MACH] == pytest.approx(15.0)
    # The default task: 1 deg alpha step at t = 0.
    assert obs[EL.O_CMD] - obs[EL.O_ANGLES] == pytest.approx(math.radians(1.0), rel=1e-5)
    obs, r, term, trunc, info = env.step(np.zeros(3, dtype=np.float32))
    assert type(r) is float and type(term) is bool and type(trunc) is bool
    assert info["t_s"] == pytest.approx(0.04)
    assert info["state"].shape == (len(base.state_names),)
    assert info["faults"] == []
    assert len(base.trace) == 2


def test_reward_is_tracking_plus_effort():
    env = gym.make(ENV_ID, mach=10.0, task="alpha=2")
    env.reset(seed=0)
    a = np.array([0.0, 0.3, 0.0], dtype=np.float32)
    obs, r, *_ = env.step(a)
    e = obs[EL.O_ERR : EL.O_ERR + 3].astype(np.float64)
    s = math.radians(2.0)
    expected = -(0.9 * math.tanh(np.sum((e / s) ** 2)) + 0.1 * float(np.mean(a.astype(float) ** 2)))
    assert r == pytest.approx(expected, rel=1e-5)
    assert -1.0 <= r <= 0.0


def test_loss_of_control_terminates_with_penalty():
    env = gym.make(ENV_ID, mach=15.0)
    env.reset(seed=0)
    for _ in range(250):
        obs, r, term, trunc, info = env.step(np.array([0.0, 1.0, 0.0], dtype=np.float32))
        if term:
            break
    assert term and not trunc, "full pitch-up moment must lose control within 10 s"
    assert info["lost_control"] is True
    assert r < -200.0
    assert "metrics" in info and info["metrics"]["lost_control"] is True


def test_actions_outside_space_are_clipped():
    e1 = gym.make(ENV_ID)
    e2 = gym.make(ENV_ID)
    o1, _ = e1.reset(seed=3)
    o2, _ = e2.reset(seed=3)
    o1 = e1.step(np.array([0.0, 5.0, -7.0], dtype=np.float32))[0]
    o2 = e2.step(np.array([0.0, 1.0, -1.0], dtype=np.float32))[0]
    assert np.array_equal(o1, o2)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"mach": 25.0}, "design point"),
        ({"mach": 4.0}, "design point"),
        ({"mach": "Mach-fifteen"}, "design point"),
        ({"mach": [12.0, 8.0]}, "design point"),
        ({"action_mode": "thrust"}, "action_mode"),
        ({"allocation": "magic"}, "allocation"),
        ({"task": "gamma=1"}, "axis"),
        ({"task": {"type": "ramp"}}, "task type"),
        ({"config": {"reward": {"bogus": 1.0}}}, "unknown keys"),
        ({"render_mode": "human"}, "render_mode"),
    ],
)
def test_bad_arguments_raise(kwargs, match):
    with pytest.raises(ValueError, match=match):
        TVCAttitudeEnv(**kwargs)


def test_nan_action_raises(env):
    env.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([0.0, np.nan, 0.0], dtype=np.float32))
    with pytest.raises(ValueError, match="entries"):
        env.step(np.zeros(7, dtype=np.float32))


def test_mach_range_sampled_per_episode_and_seeded():
    env = gym.make(ENV_ID, mach=[8.0, 12.0])
    machs = []
    for seed in range(6):
        obs, info = env.reset(seed=seed)
        machs.append(info["mach"])
        assert 8.0 <= info["mach"] <= 12.0
        assert obs[EL.O_MACH] == pytest.approx(info["mach"])
        # snapped to the 0.25 grid
        assert (info["mach"] - 8.0) / 0.25 == pytest.approx(round((info["mach"] - 8.0) / 0.25))
    assert len(set(machs)) > 1
    again = [env.reset(seed=s)[1]["mach"] for s in range(6)]
    assert again == machs


def test_step_time_and_random_schedule():
    env = gym.make(
        ENV_ID, task={"type": "step", "axis": "sigma", "magnitude_deg": 5.0, "time_s": 0.2}
    )
    obs, _ = env.reset(seed=0)
    assert obs[EL.O_CMD + 2] == 0.0
    cmds = [env.step(np.zeros(3))[0][EL.O_CMD + 2] for _ in range(6)]
    # observation k is taken at t = 0.04 (k + 1) s; the command switches at t = 0.2 s
    assert cmds[4] == pytest.approx(math.radians(5.0)) and cmds[4] == cmds[5]
    assert cmds[3] == 0.0

    rnd = gym.make(ENV_ID, task="random")
    o_a, _ = rnd.reset(seed=5)
    o_b, _ = rnd.reset(seed=5)
    assert np.array_equal(o_a, o_b)
    ref = rnd.unwrapped.design.alpha_ref_rad
    assert abs(o_a[EL.O_CMD] - ref) <= math.radians(4.0) + 1e-6
    assert abs(o_a[EL.O_CMD + 1]) <= math.radians(2.0) + 1e-6


def test_render_rgb_array():
    env = gym.make(ENV_ID, render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(5):
        env.step(env.action_space.sample())
    img = env.render()
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    assert img.std() > 0


@pytest.mark.parametrize("mach", [5.0, 15.0, 20.0])
def test_compiled_thesis_assignment_equals_the_baselines_allocator(mach):
    from spaceplane_env.allocation import ThesisAllocator

    rows = TVCAttitudeEnv(mach=mach).design
    alloc = ThesisAllocator(rows.geometry)
    etas = np.random.default_rng(0).uniform(-1.3, 1.3, size=(64, 3))
    u = np.zeros((64, 7))
    Kn.thesis_allocate(etas, np.tile(rows.alloc_consts, (64, 1)), u)
    for k in range(64):
        assert u[k] == pytest.approx(alloc(etas[k]), rel=1e-12, abs=1e-15)


def test_observations_stay_in_the_space_for_any_actions():
    from hypothesis import given, settings
    from hypothesis import strategies as st
    from hypothesis.extra.numpy import arrays

    env = TVCAttitudeEnv(mach=12.0, record_trace=False)
    space = env.observation_space
    penalty = 250.0

    @settings(max_examples=25, deadline=None)
    @given(arrays(np.float64, (40, 3), elements=st.floats(-3.0, 3.0)), st.integers(0, 2**16))
    def run(actions, seed):
        obs, _ = env.reset(seed=seed)
        assert space.contains(obs)
        for a in actions:
            obs, r, term, trunc, _ = env.step(a)
            assert space.contains(obs)
            assert -1.0 - penalty <= r <= 0.0
            assert not trunc
            if term:
                assert r <= -penalty
                break

    run()


@pytest.mark.parametrize(
    "config, match",
    [
        ({"mach_grid_step": 0}, r"config\['mach_grid_step'\] must be a number in \(0, 15\]"),
        ({"termination": {"rate_dps": float("nan")}}, r"config\['termination'\]\['rate_dps'\]"),
        ({"termination": {"angle_error_deg": -1.0}}, r"\['angle_error_deg'\] must be a number"),
        ({"reward": {"w_track": "a"}}, r"config\['reward'\]\['w_track'\] must be a number"),
        ({"reward": None}, r"config\['reward'\] must be a mapping"),
        ({"random_task": {"hold_s": [3.0, 1.0]}}, r"\['hold_s'\]\[1\] must be a number in \[3"),
        (5, "config must be a mapping, a file path or None"),
        ("a YAML list", "must hold a mapping at the top level"),
    ],
)
def test_bad_config_entries_are_named(config, match, tmp_path):
    if config == "a YAML list":
        config = tmp_path / "list.yaml"
        config.write_text("- 1\n- 2\n")
    with pytest.raises(ValueError, match=match):
        gym.make(ENV_ID, mach=[5, 20], config=config)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"task": {"type": "step", "magnitude_deg": "a"}}, "task magnitude_deg must be a number"),
        ({"task": {"type": "random", "max_deg": "x"}}, "task max_deg must be a list of numbers"),
        ({"render_mode": "rgb_array", "record_trace": False}, "needs record_trace=True"),
        ({"record_trace": "x"}, "record_trace must be True or False"),
    ],
)
def test_bad_task_and_trace_arguments_are_named_at_construction(kwargs, match):
    with pytest.raises(ValueError, match=match):
        gym.make(ENV_ID, **kwargs)
