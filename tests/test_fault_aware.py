"""The env's fault-aware assignment (``fault_aware=True``, the told oracle of thesis 9.3.2) and
the plant-level runner's fault onsets and sensor faults."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from baselines.episodes import run_policy_episode
from baselines.model import NominalModel
from baselines.simulate import SensorModel, make_controller, run_episode
from spaceplane_env.dynamics.plant import Plant
from spaceplane_env.envs import ENV_ID
from spaceplane_env.wrappers import FaultScenario


def _rollout(env, n=30, seed=4):
    obs, _ = env.reset(seed=seed)
    out = [obs]
    rng = np.random.default_rng(0)
    for _ in range(n):
        obs, *_ = env.step(rng.uniform(-0.3, 0.3, 3).astype(np.float32))
        out.append(obs)
    return np.array(out)


def test_not_told_is_the_default_env_bit_for_bit():
    faults = ["stuck:1:4:4", "out:2@0.4"]
    a = _rollout(FaultScenario(gym.make(ENV_ID, allocation="roll-tvc"), faults))
    b = _rollout(FaultScenario(gym.make(ENV_ID, allocation="roll-tvc", fault_aware=False), faults))
    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("allocation", ["thesis", "roll-tvc"])
def test_told_of_nothing_flies_like_the_default(allocation):
    """With no fault the told allocator is the nominal one: the same episode (the thesis
    assignment then runs in Python instead of the compiled kernel, to round-off)."""
    a = _rollout(gym.make(ENV_ID, allocation=allocation))
    b = _rollout(gym.make(ENV_ID, allocation=allocation, fault_aware=True))
    np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-6)


def test_stuck_engine_is_shut_down_after_the_delay_and_flown():
    """Engine 3 stuck at (4, 4) deg at M15 (bank... here beta) cannot be held by the others:
    told, the env shuts it down 0.2 s after the onset and the vehicle keeps control; told
    without the shutdown, or not told, it is lost."""
    kw = dict(mach=15.0, task="beta=1", allocation="roll-tvc")
    told, _ = run_policy_episode("indi", faults=["stuck:3:4:4@1.0"], fault_aware=True, **kw)
    assert told["success"] and not told["lost_control"]
    cut = [f for f in told["faults"] if f["type"] == "engine_out"]
    assert [f["engine"] for f in cut] == [3]
    assert cut[0]["applied_at_s"] == pytest.approx(1.2, abs=1e-9)
    held, _ = run_policy_episode(
        "indi", faults=["stuck:3:4:4"], fault_aware=True, fault_shutdown=False, **kw
    )
    blind, _ = run_policy_episode("indi", faults=["stuck:3:4:4"], **kw)
    assert held["lost_control"] and blind["lost_control"]


def test_info_lists_the_shutdown_and_gimbal_mode_is_refused():
    env = FaultScenario(gym.make(ENV_ID, allocation="roll-tvc", fault_aware=True), ["stuck:3:4:4"])
    env.reset(seed=0)
    for _ in range(6):
        *_, info = env.step(np.zeros(3, dtype=np.float32))
    assert info["shutdown"] == [3]
    assert "shutdown" not in gym.make(ENV_ID).reset(seed=0)[1]
    with pytest.raises(ValueError, match="fault_aware"):
        gym.make(ENV_ID, action_mode="gimbal", fault_aware=True)


def _fly(faults, sensor=None):
    p = Plant.from_config(15.0)
    model = NominalModel(p)
    return run_episode(
        make_controller("indi", model), model.make_allocator(), p, faults=faults, sensor=sensor
    )


def test_plant_level_onsets_act_from_their_control_step():
    nominal = _fly([])
    late = _fly(["out:2@1.0"])
    k = 25  # 1.0 s / 0.04 s
    np.testing.assert_array_equal(late.theta_rad[: k + 1], nominal.theta_rad[: k + 1])
    assert not np.array_equal(late.theta_rad[k + 2 :], nominal.theta_rad[k + 2 :])


def test_plant_level_sensor_faults_join_the_sensor_model():
    by_text = _fly(
        ["noise:angular_acceleration:0.05", "bias:angular_acceleration:0,0.01,0"],
        SensorModel(rng=np.random.default_rng(2)),
    )
    by_model = _fly(
        [],
        SensorModel(
            noise_std_radps2=np.radians(0.05),
            bias_radps2=np.radians([0.0, 0.01, 0.0]),
            rng=np.random.default_rng(2),
        ),
    )
    np.testing.assert_array_equal(by_text.theta_rad, by_model.theta_rad)
    with pytest.raises(ValueError, match="rates exactly"):
        _fly(["noise:rates:0.1"])
