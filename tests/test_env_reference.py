"""The compiled env step equals its plain-numpy reference (spaceplane_env.envs.reference)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from spaceplane_env.envs import ENV_ID
from spaceplane_env.envs.reference import ReferenceTVCAttitude
from spaceplane_env.wrappers import FaultScenario


@pytest.mark.parametrize(
    ("mach", "task", "mode", "faults"),
    [
        (15.0, "alpha=1", "moment_fractions", []),
        (8.0, "beta=-2", "moment_fractions", ["out:2"]),
        (17.5, "sigma=3", "gimbal", ["stuck:1:2:-1", "thrust:0.9:3"]),
        (5.0, "alpha=-1", "gimbal", ["fluct:0.2:0.5"]),
    ],
)
def test_compiled_step_equals_the_numpy_reference(mach, task, mode, faults):
    env = gym.make(ENV_ID, mach=mach, task=task, action_mode=mode)
    if faults:
        env = FaultScenario(env, faults)
    ref = ReferenceTVCAttitude(mach=mach, task=task, action_mode=mode, faults=faults)
    obs, _ = env.reset(seed=1)
    obs_ref, _ = ref.reset()
    np.testing.assert_allclose(obs, obs_ref, rtol=1e-6, atol=1e-7)
    rng = np.random.default_rng(0)
    for k in range(80):
        a = rng.uniform(-1.2, 1.2, env.action_space.shape).astype(np.float32)
        obs, r, term, _, _ = env.step(a)
        obs_ref, r_ref, term_ref, _, _ = ref.step(a)
        np.testing.assert_allclose(obs, obs_ref, rtol=1e-5, atol=1e-6, err_msg=f"step {k}")
        assert r == pytest.approx(r_ref, rel=1e-9, abs=1e-12), k
        assert term == term_ref, k
        if term:
            break


def test_reference_refuses_what_it_does_not_cover():
    with pytest.raises(ValueError, match="step commands"):
        ReferenceTVCAttitude(task="random")
    with pytest.raises(ValueError, match="action_mode"):
        ReferenceTVCAttitude(action_mode="thrust")
