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


def test_the_single_env_flown_by_indi_is_the_ascent_runner():
    """``IndiPolicy.from_env`` through the single env gives ``fly_ascent``'s flight (which
    steps the vector env of one) bit for bit, from Mach 5 through every design-point switch
    to the end at Mach 20."""
    from baselines.ascent import fly_ascent
    from baselines.policies import IndiPolicy

    ref = fly_ascent("indi")
    env = gym.make(ASCENT_ENV_ID)
    policy = IndiPolicy.from_env(env)
    obs, info = env.reset(seed=0)
    c = env.unwrapped.coupled
    start = True
    for k in range(len(ref.times_s) - 1):
        assert np.array_equal(c.y[0], ref.states[k])
        assert np.array_equal(c.x[0, :3], ref.attitude[k])
        action, _ = policy.predict(obs, episode_start=[start])
        start = False
        obs, reward, term, trunc, info = env.step(action)
        assert reward <= 0.0 and not trunc
    assert np.array_equal(c.y[0], ref.states[-1])
    assert term and info["end"] == "mach" and info["success"]
    assert info["max_altitude_residual_m"] == ref.max_altitude_residual_m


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
                o, _ = e.reset()  # the generator goes on, as the vector env's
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
    """Sub-env i of TVCAscentVectorEnv is a single TVCAscent-v0 env bit for bit (both seeded
    0): plant and sensor faults with onsets in flight, the noise's draws, losses of control
    and the autoresets after them."""
    from spaceplane_env.envs.ascent import TVCAscentVectorEnv

    scenarios = [
        None,
        ["out:3@0.5", "noise:angular_acceleration:2@0.3"],
        ["stuck:1:1:0@0.2", "thrust:0.9@0.4", "noise:rates:0.2", "delay:rates:0.08@0.5"],
        ["bias:angular_acceleration:0.5,-0.5,1@0.2", "gimbal:20:0.05", "delay:rates:0.12"],
    ]
    rng = np.random.default_rng(3)
    actions = rng.uniform(-0.1, 0.1, (160, 4, 3)).astype(np.float32)
    obs0, ref = _single_side_by_side(4, scenarios, actions)
    venv = TVCAscentVectorEnv(4, faults=scenarios)
    obs, _ = venv.reset(seed=[0] * 4)
    assert np.array_equal(obs, np.array(obs0))
    n_term = 0
    for a, (o, r, te) in zip(actions, ref, strict=True):
        obs, rew, term, trunc, info = venv.step(a)
        assert np.array_equal(obs, o) and np.array_equal(rew, r) and np.array_equal(term, te)
        assert not trunc.any()
        if term.any():
            assert set(info["end"][term]) == {"lost"} and not info["success"][term].any()
        n_term += int(term.sum())
    assert n_term >= 4  # every sub-env ended at least once: the autoresets were compared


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
    with pytest.raises(ValueError, match="seed list must have 2 entries"):
        TVCAscentVectorEnv(2).reset(seed=[1, 2, 3])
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


def test_sensor_faults_act_on_the_readings_only():
    """A rate-gyro bias shows in the observation's rates, not in the true state; the
    angular acceleration's noise is the seed's (two runs with one seed agree, another seed
    differs) and its standard deviation the fault's."""
    import math

    def run(faults, seed):
        env = FaultScenario(gym.make(ASCENT_ENV_ID, action_mode="gimbal"), faults)
        obs, _ = env.reset(seed=seed)
        c = env.unwrapped.coupled
        out = []
        for _ in range(20):
            obs, *_ = env.step(np.zeros(7, np.float32))
            out.append((obs.copy(), c.x[0, 3:6].copy(), c.omega_dot[0].copy()))
        return out

    bias = run(["bias:rates:0.5,0,-1"], 0)
    for obs, rates, _ in bias:
        expect = rates + np.radians([0.5, 0.0, -1.0])
        np.testing.assert_allclose(obs[3:6], expect.astype(np.float32), rtol=1e-6, atol=1e-7)
    std = 5.0
    a, b, other = (run([f"noise:angular_acceleration:{std}"], s) for s in (7, 7, 8))
    assert all(np.array_equal(x[0], y[0]) for x, y in zip(a, b, strict=True))
    assert not all(np.array_equal(x[0], y[0]) for x, y in zip(a, other, strict=True))
    err = np.array([obs[6:9] - od for obs, _, od in a])
    assert 0.5 * math.radians(std) < np.std(err) < 1.5 * math.radians(std)


def test_a_learned_policy_trains_on_the_ascent_vector_env():
    """SB3's PPO learns through the batched adapter over TVCAscentVectorEnv, and its model
    is a policy of the same interface as the classic ones (``predict``)."""
    sb3 = pytest.importorskip("stable_baselines3")
    import torch

    from spaceplane_env.sb3 import make_vec_env

    torch.set_num_threads(1)
    venv = make_vec_env(4, seed=0, env_id=ASCENT_ENV_ID)
    model = sb3.PPO("MlpPolicy", venv, n_steps=16, batch_size=32, n_epochs=1, seed=0)
    model.learn(total_timesteps=128)
    obs = venv.reset()
    action, _ = model.predict(obs, deterministic=True)
    assert action.shape == (4, 3) and np.all(np.abs(action) <= 1.0)
    assert model.num_timesteps >= 128


def test_coupled_ascent_refuses_bad_input():
    from spaceplane_env.envs.ascent import CoupledAscent
    from spaceplane_env.trajectory.guidance import ProfileGuidance

    with pytest.raises(ValueError, match="n_action must be 7 in mode 'gimbal'"):
        CoupledAscent(2, mode="gimbal")
    with pytest.raises(ValueError, match="guidance must be a ProfileGuidance"):
        CoupledAscent(1, guidance=object())

    class Custom(ProfileGuidance):
        pass

    with pytest.raises(ValueError, match="guidance must be a ProfileGuidance"):
        CoupledAscent(1, guidance=Custom())
    c = CoupledAscent(3, mode="thesis")
    with pytest.raises(ValueError, match=r"actions must be a C-contiguous float64 array"):
        c.step(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="actions must be finite"):
        c.step(np.full((3, 3), np.nan))
    with pytest.raises(ValueError, match="active must be a bool array of shape"):
        c.step(np.zeros((3, 3)), active=np.array([0, 1, 2]))
    with pytest.raises(ValueError, match="steps with actions"):
        c.step()
    with pytest.raises(ValueError, match=r"rows must be vehicle indices in \[0, 2\]"):
        c.reset([3])
    c.step(np.zeros((3, 3)))
    c.reset(np.array([False, True, False]))  # a mask: row 1 only
    assert c.t.tolist() == [pytest.approx(0.04), 0.0, pytest.approx(0.04)]


def test_the_per_row_policy_reference_switches_its_allocator_too():
    """ClassicPolicy(batched=False), the per-row reference of the compiled batch, takes the
    next design point's allocator at a schedule switch (gimbal mode): both fly the same
    ascent through the first switches (Mach 5.5, 6.5) to round-off."""
    from baselines.policies import IndiPolicy
    from spaceplane_env.envs.ascent import TVCAscentVectorEnv

    flights = []
    for batched in (True, False):
        venv = TVCAscentVectorEnv(1, action_mode="gimbal")
        policy = IndiPolicy.from_env(venv, batched=batched)
        obs, _ = venv.reset()
        out = []
        for k in range(1500):
            a, _ = policy.predict(obs, episode_start=np.array([k == 0]))
            obs, *_ = venv.step(a)
            out.append(obs[0, :3].copy())
        assert venv.coupled.point[0] >= 7
        flights.append(np.array(out))
    np.testing.assert_allclose(flights[0], flights[1], atol=1e-6)
