"""``TVCAttitude-v0`` keeps its behaviour: episodes recorded at commit ff1fa9a (before the
re-layering) are flown again and must agree.

The reference holds three single-env episodes (both action modes, a fault with an onset, rate
noise) and a vector-env run, 120 and 60 steps of seeded random actions (observations and
rewards, flattened). On the machine that recorded it the agreement is bit for bit; the
tolerance leaves room for another CPU's fused multiply-adds only. A change of v0's dynamics,
spaces or reward fails here: it belongs in a new env version.
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np

from spaceplane_env.envs import ENV_ID
from spaceplane_env.wrappers import FaultScenario

REFERENCE = Path(__file__).parent / "data" / "tvc_v0_reference.npz"
CASES = [
    (15.0, "alpha=1", "moment_fractions", []),
    (8.3, "sigma=2", "gimbal", [{"type": "engine_out", "engine": 2, "onset_s": 0.4}]),
    (
        19.0,
        "beta=-1",
        "moment_fractions",
        [{"type": "sensor_noise", "signal": "rates", "std": 0.05}],
    ),
]


def _episodes() -> np.ndarray:
    out = []
    for mach, task, mode, faults in CASES:
        env = gym.make(ENV_ID, mach=mach, task=task, action_mode=mode)
        if faults:
            env = FaultScenario(env, faults)
        obs, _ = env.reset(seed=3)
        rng = np.random.default_rng(1)
        rows = [obs]
        for _ in range(120):
            a = rng.uniform(-1, 1, env.action_space.shape).astype(np.float32)
            obs, r, term, trunc, _ = env.step(a)
            rows.append(np.append(obs, r))
            if term or trunc:
                break
        out.append(np.concatenate([np.ravel(x) for x in rows]))
    vec = gym.make_vec(ENV_ID, num_envs=3, mach=12.0)
    o, _ = vec.reset(seed=5)
    acc = [o.ravel()]
    for _ in range(60):
        a = np.random.default_rng(2).uniform(-1, 1, (3, 3)).astype(np.float32)
        o, r, *_ = vec.step(a)
        acc += [o.ravel(), r]
    out.append(np.concatenate(acc))
    return np.concatenate(out)


def test_v0_flies_as_it_did():
    ref = np.load(REFERENCE)["episodes"]
    got = _episodes()
    assert got.shape == ref.shape
    np.testing.assert_allclose(got, ref, rtol=1e-6, atol=1e-8)
