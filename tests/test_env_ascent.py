"""spaceplane_env/TVCAscent-v0: the whole ascent as one episode. API conformance (Gymnasium's
and SB3's checkers), the env flown by INDI equals the coupled ascent runner step for step,
faults through the wrappers with an onset in flight, bad input."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import spaceplane_env  # noqa: F401
from spaceplane_env.envs import ASCENT_ENV_ID
from spaceplane_env.wrappers import FaultScenario


@pytest.mark.parametrize("action_mode", ["moment_fractions", "gimbal"])
def test_tvc_ascent_passes_both_checkers(action_mode):
    from gymnasium.utils.env_checker import check_env

    check_env(gym.make(ASCENT_ENV_ID, action_mode=action_mode).unwrapped)
    sb3 = pytest.importorskip("stable_baselines3.common.env_checker")
    sb3.check_env(gym.make(ASCENT_ENV_ID, action_mode=action_mode))


def _indi_at_mach_5():
    from baselines.model import NominalModel
    from baselines.simulate import load_controller_config, make_controller
    from spaceplane_env.envs.ascent import design_point_plant

    model = NominalModel(design_point_plant(5), allocation="thesis")
    return make_controller("indi", model, load_controller_config())


def test_the_env_flown_by_indi_is_the_coupled_runner():
    """For the first 12 s (still at the Mach 5 design point: no schedule switch) INDI's
    moment fractions through the env give the runner's states bit for bit."""
    from baselines.ascent import fly_ascent
    from baselines.controllers import Measurement

    ref = fly_ascent("indi", max_duration_s=12.0)
    env = gym.make(ASCENT_ENV_ID)
    obs, _ = env.reset(seed=0)
    ctrl = _indi_at_mach_5()
    c = env.unwrapped.coupled
    for k in range(300):
        assert np.array_equal(c.y[0], ref.states[k])
        assert np.array_equal(c.x[0, :3], ref.attitude[k])
        # the controller reads the exact state, as the runner's does (the observation is
        # float32)
        meas = Measurement(c.x[0, 0:3].copy(), c.x[0, 3:6].copy(), c.omega_dot[0].copy())
        obs, reward, term, trunc, info = env.step(ctrl.command(meas, c.cmd[0].copy()))
        assert not term and not trunc and reward <= 0.0
    assert info["point"] == 5 and info["mach"] > 5.25


def test_an_engine_out_in_flight_acts_through_the_wrapper():
    env = FaultScenario(gym.make(ASCENT_ENV_ID, allocation="roll-tvc"), ["out:2@1.0"])
    env.reset(seed=0)
    a = np.zeros(3, np.float32)
    for _ in range(25):  # t = 0 .. 0.96 s at the steps' starts
        _, _, _, _, info = env.step(a)
    assert info["faults"] == [] and info["time_s"] == pytest.approx(1.0)
    _, _, _, _, info = env.step(a)  # the step that starts at t = 1.0 s
    assert [f["type"] for f in info["faults"]] == ["engine_out"]
    params = env.unwrapped.coupled.p[0]  # the row the step flew with its faults
    from spaceplane_env.dynamics.layout import E_SCALE, engine_slot

    assert params[engine_slot(2, E_SCALE)] == 0.0 and params[engine_slot(1, E_SCALE)] == 1.0


def test_ascent_env_refuses_bad_input():
    with pytest.raises(ValueError, match="action_mode must be one of"):
        gym.make(ASCENT_ENV_ID, action_mode="thrust")
    with pytest.raises(ValueError, match="allocation must be 'thesis' or 'roll-tvc'"):
        gym.make(ASCENT_ENV_ID, allocation="x")
    env = gym.make(ASCENT_ENV_ID).unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action must be finite"):
        env.step(np.array([np.nan, 0.0, 0.0]))
    with pytest.raises(ValueError, match=r"action must have shape \(3,\)"):
        env.step(np.zeros(4))
    noisy = FaultScenario(gym.make(ASCENT_ENV_ID), ["noise:rates:0.01"])
    noisy.reset(seed=0)
    with pytest.raises(ValueError, match="takes plant faults only"):
        noisy.step(np.zeros(3, np.float32))


def test_without_control_the_ascent_ends_lost():
    env = gym.make(ASCENT_ENV_ID)
    env.reset(seed=0)
    for _ in range(500):
        _, reward, term, trunc, info = env.step(np.zeros(3, np.float32))
        if term:
            break
    assert term and info["end"] == "lost" and not info["success"] and reward == -100.0


def _single_side_by_side(n, scenarios, actions):
    """``n`` single envs (each with its scenario through the FaultScenario wrapper) stepped
    with ``actions`` (steps, n, 3), autoreset on the step after an end as the vector env's
    NEXT_STEP: (observations, rewards, terminated) per step."""
    envs = [
        FaultScenario(gym.make(ASCENT_ENV_ID), sc) if sc else gym.make(ASCENT_ENV_ID)
        for sc in scenarios
    ]
    obs = [e.reset(seed=0)[0] for e in envs]
    done = [False] * n
    out = []
    for a in actions:
        step_obs, step_rew, step_term = [], [], []
        for i, e in enumerate(envs):
            if done[i]:
                o, _ = e.reset(seed=0)
                r, te = 0.0, False
            else:
                o, r, te, _, _ = e.step(a[i])
            done[i] = te
            step_obs.append(o)
            step_rew.append(r)
            step_term.append(te)
        out.append((np.array(step_obs), np.array(step_rew), np.array(step_term)))
    return obs, out


def test_the_vector_env_equals_single_envs_through_faults_and_autoresets():
    """Sub-env i of TVCAscentVectorEnv is a single TVCAscent-v0 env bit for bit: faults with
    onsets in flight, losses of control and the autoresets after them."""
    from spaceplane_env.envs.ascent import TVCAscentVectorEnv

    scenarios = [None, ["out:3@0.5"], ["stuck:1:1:0@0.2", "thrust:0.9@0.4"]]
    rng = np.random.default_rng(3)
    actions = rng.uniform(-0.1, 0.1, (160, 3, 3)).astype(np.float32)
    obs0, ref = _single_side_by_side(3, scenarios, actions)
    venv = TVCAscentVectorEnv(3, faults=scenarios)
    obs, _ = venv.reset(seed=0)
    assert np.array_equal(obs, np.array(obs0))
    n_term = 0
    for a, (o, r, te) in zip(actions, ref, strict=True):
        obs, rew, term, trunc, info = venv.step(a)
        assert np.array_equal(obs, o) and np.array_equal(rew, r) and np.array_equal(term, te)
        assert not trunc.any()
        if term.any():
            assert set(info["end"][term]) == {"lost"} and not info["success"][term].any()
        n_term += int(term.sum())
    assert n_term >= 3  # every sub-env ended at least once: the autoresets were compared


def test_threaded_rows_equal_one_row():
    """From THREAD_MIN_ROWS rows on the rows are split between threads; every row still flies
    as a batch of one (the rows are independent)."""
    from spaceplane_env.envs.ascent import THREAD_MIN_ROWS, TVCAscentVectorEnv

    n = max(THREAD_MIN_ROWS, 9)
    rng = np.random.default_rng(5)
    actions = rng.uniform(-0.05, 0.05, (60, n, 7))
    big = TVCAscentVectorEnv(n, action_mode="gimbal")
    one = TVCAscentVectorEnv(1, action_mode="gimbal")
    big.reset()
    obs_one = []
    for i in (0, n - 1):
        one.reset()
        obs_one.append([one.step(a[i : i + 1])[0][0] for a in actions])
    obs_big = [big.step(a)[0] for a in actions]
    for j, i in enumerate((0, n - 1)):
        assert np.array_equal(np.array([o[i] for o in obs_big]), np.array(obs_one[j]))


def test_the_vector_env_through_make_vec_and_the_sb3_adapter():
    from spaceplane_env.envs.ascent import TVCAscentVectorEnv
    from spaceplane_env.sb3 import make_vec_env

    venv = gym.make_vec(ASCENT_ENV_ID, num_envs=2, vectorization_mode="vector_entry_point")
    assert isinstance(venv, TVCAscentVectorEnv)
    assert venv.single_observation_space == gym.make(ASCENT_ENV_ID).observation_space
    obs, _ = venv.reset()
    assert venv.observation_space.contains(obs)
    sb3_env = make_vec_env(2, seed=0, env_id=ASCENT_ENV_ID)
    obs = sb3_env.reset()
    assert obs.shape == (2, venv.single_observation_space.shape[0])
    sb3_env.step_async(np.zeros((2, 3), np.float32))
    obs, rew, done, infos = sb3_env.step_wait()
    assert obs.shape[0] == 2 and rew.shape == (2,) and len(infos) == 2


def test_the_vector_env_refuses_bad_input():
    from spaceplane_env.envs.ascent import TVCAscentVectorEnv

    with pytest.raises(ValueError, match="num_envs must be an integer >= 1"):
        TVCAscentVectorEnv(0)
    with pytest.raises(ValueError, match="takes plant faults only"):
        TVCAscentVectorEnv(2, faults=["noise:rates:0.1"])
    with pytest.raises(ValueError, match="action_mode must be one of"):
        TVCAscentVectorEnv(2, action_mode="thrust")
    venv = TVCAscentVectorEnv(2)
    with pytest.raises(RuntimeError, match="reset"):
        venv.step(np.zeros((2, 3)))
    venv.reset()
    with pytest.raises(ValueError, match=r"actions must have shape \(2, 3\)"):
        venv.step(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="actions must be finite"):
        venv.step(np.array([[0.0, np.nan, 0.0], [0.0, 0.0, 0.0]]))
    with pytest.raises(ValueError, match="reset_mask"):
        venv.reset(options={"reset_mask": np.ones(3, bool)})


def _fly(venv, policy, max_steps=15000):
    """Step ``venv`` with ``policy`` until every sub-env's first flight has ended: per
    sub-env (end, success, max altitude residual [m])."""
    obs, _ = venv.reset()
    starts = np.ones(venv.num_envs, bool)
    ended = {}
    for _ in range(max_steps):
        a, _ = policy.predict(obs, episode_start=starts)
        obs, _, term, trunc, info = venv.step(a)
        starts = term | trunc
        for i in np.flatnonzero(starts).tolist():
            ended.setdefault(i, (info["end"][i], bool(info["success"][i]),
                                 float(info["max_altitude_residual_m"][i])))  # fmt: skip
        if len(ended) == venv.num_envs:
            break
    return ended


@pytest.mark.parametrize("action_mode", ["moment_fractions", "gimbal"])
def test_the_classic_policies_fly_the_ascent_env_on_their_gain_schedule(action_mode):
    """``IndiPolicy.from_env`` on TVCAscent-v0 schedules on the measured Mach (the nearest
    design point, memory kept at a switch) and flies the whole ascent through the vector
    env: Mach 20 within 5 km of the design points."""
    from baselines.policies import IndiPolicy
    from spaceplane_env.envs.ascent import TVCAscentVectorEnv

    venv = TVCAscentVectorEnv(2, action_mode=action_mode)
    policy = IndiPolicy.from_env(venv)
    assert policy.schedule == "design_points"
    for end, success, resid in _fly(venv, policy).values():
        assert end == "mach" and success and resid < 5000.0


def test_a_classic_policy_keeps_control_with_engine_2_out_in_the_ascent_env():
    from baselines.policies import make_policy
    from spaceplane_env.envs.ascent import TVCAscentVectorEnv

    venv = TVCAscentVectorEnv(1, allocation="roll-tvc", faults=["out:2@95"])
    ((end, success, resid),) = _fly(venv, make_policy("ndi", venv)).values()
    assert end == "mach" and success and resid < 5000.0
