"""The batched classic policies (one compiled call for all rows) equal per-row controllers."""

from __future__ import annotations

import numpy as np
import pytest

from baselines.batch_kernels import box_least_squares
from baselines.policies import BATCHED_CONTROLLERS, POLICIES, IndiPolicy

pytest.importorskip("stable_baselines3")

from spaceplane_env.sb3 import make_vec_env  # noqa: E402

MODES = [
    ("moment_fractions", "thesis"),
    ("moment_fractions", "roll-tvc"),
    ("gimbal", "thesis"),
    ("gimbal", "roll-tvc"),
]
# The controller's pass and the action mode's are separate kernels (batch_kernels): INDI through
# every action mode, and every other controller through the roll-capable allocation (the
# allocator with memory) and the thesis scale of moment fractions.
# (indi-ft: TVCAttitude-v1's gimbal_cutoff only, tests/test_fdi.py; the controllers without a
# batched kernel run per row either way)
CASES = [("indi", *m) for m in MODES] + [
    (c, *m)
    for c in sorted(set(POLICIES) & set(BATCHED_CONTROLLERS) - {"indi"})
    for m in (MODES[0], MODES[3])
]


@pytest.mark.parametrize(("controller", "action_mode", "allocation"), CASES)
def test_batched_policy_equals_per_row_controllers(controller, action_mode, allocation):
    # a Mach range (design points change at resets), faults and short episodes: both the
    # per-row memories and the design-point parameters are renewed at autoresets
    venv = make_vec_env(
        5,
        seed=4,
        mach=[5.0, 20.0],
        faults="training",
        action_mode=action_mode,
        allocation=allocation,
        max_episode_steps=15,
    )
    batched = POLICIES[controller].from_env(venv.venv)
    rows = POLICIES[controller].from_env(venv.venv, batched=False)
    obs = venv.reset()
    starts = np.ones(5, dtype=bool)
    worst = 0.0
    n_done = 0
    for _ in range(40):
        a, _ = batched.predict(obs, episode_start=starts)
        b, _ = rows.predict(obs, episode_start=starts)
        assert a.dtype == b.dtype == np.float32 and a.shape == b.shape
        worst = max(worst, float(np.max(np.abs(a.astype(float) - b))))
        obs, _, starts, _ = venv.step(a)
        n_done += int(starts.sum())
    assert n_done >= 5
    # round-off of float64 arithmetic, then one float32 rounding
    assert worst <= 2e-6, worst


def test_single_observation_and_batch_give_the_same_bits():
    venv = make_vec_env(3, seed=0, mach=[5.0, 20.0], action_mode="gimbal", allocation="roll-tvc")
    obs = venv.reset()
    pol = IndiPolicy.from_env(venv.venv)
    ones = [IndiPolicy.from_env(venv.venv) for _ in range(3)]
    for _ in range(10):
        a, _ = pol.predict(obs)
        for i in range(3):
            assert np.array_equal(ones[i].predict(obs[i])[0], a[i])
        obs, *_ = venv.step(a)


def test_box_least_squares_meets_the_kkt_conditions():
    rng = np.random.default_rng(0)
    for _ in range(200):
        n = int(rng.integers(1, 8))
        a = rng.normal(size=(n + 3, n))
        h = a.T @ a + 1e-3 * np.eye(n)
        g = rng.normal(size=n) * 3.0
        lo = -rng.uniform(0.1, 1.0, n)
        hi = rng.uniform(0.1, 1.0, n)
        v = np.clip(rng.normal(size=n), lo, hi)
        box_least_squares(h, g, lo, hi, v)
        assert np.all(v >= lo) and np.all(v <= hi)
        grad = h @ v - g
        free = (v > lo) & (v < hi)
        assert np.allclose(grad[free], 0.0, atol=1e-9)
        assert np.all(grad[v <= lo] >= -1e-9) and np.all(grad[v >= hi] <= 1e-9)
