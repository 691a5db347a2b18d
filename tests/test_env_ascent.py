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
        assert np.array_equal(c.y, ref.states[k])
        assert np.array_equal(c.x[:3], ref.attitude[k])
        # the controller reads the exact state, as the runner's does (the observation is
        # float32)
        meas = Measurement(c.x[0:3].copy(), c.x[3:6].copy(), c.omega_dot)
        obs, reward, term, trunc, info = env.step(ctrl.command(meas, c.theta_ref))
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
    params = env.unwrapped.coupled.params()  # the row the step flew with its faults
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
