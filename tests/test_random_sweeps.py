"""Property sweeps with random valid input (fixed seeds): random stacks of fault wrappers on
random design points, action modes, assignments and slosh settings, flown with random,
bang-bang or zero actions; and random ``spaceplane evaluate`` runs (controller, Mach, command,
allocation, up to two plant faults, fault-aware or not, sensor noise). Nothing may raise
(except the documented refusal of stacked thrust deviations beyond the plant's range) and
nothing may come out non-finite or outside the observation space."""

from __future__ import annotations

import contextlib
import io
import json

import gymnasium as gym
import numpy as np
import pytest

import spaceplane_env.envs  # noqa: F401
from spaceplane_env.cli import main
from spaceplane_env.envs import ENV_ID
from spaceplane_env.wrappers import faults as F


def _random_fault(env, rng):
    k = int(rng.integers(0, 9))
    onset = float(rng.uniform(0.0, 3.0))
    e = int(rng.integers(1, 4))
    sig = ("rates", "angular_acceleration")[int(rng.integers(0, 2))]
    if k == 0:
        return F.EngineOut(env, engine=e, onset_s=onset)
    if k == 1:
        eps, psi = rng.uniform(-4.0, 4.0, 2)
        return F.StuckNozzle(env, engine=e, eps_deg=float(eps), psi_deg=float(psi), onset_s=onset)
    if k == 2:
        eng = (None, 1, 2, 3)[int(rng.integers(0, 4))]
        return F.ThrustDeviation(env, scale=float(rng.uniform(0.0, 2.0)), engine=eng, onset_s=onset)
    if k == 3:
        return F.ThrustFluctuation(
            env,
            amplitude=float(rng.uniform(0.0, 0.5)),
            period_s=float(rng.choice([0.1, 1.0, 10.0, 50.0])),
            phase_deg=float(rng.uniform(0.0, 360.0)),
            onset_s=onset,
        )
    if k == 4:
        rate = (None, float(rng.uniform(1.0, 50.0)))[int(rng.integers(0, 2))]
        return F.GimbalDynamics(env, rate_limit_dps=rate, lag_s=float(rng.uniform(0, 0.3)))
    if k == 5:
        return F.SensorNoise(env, signal=sig, std=float(rng.uniform(0.0, 0.5)), onset_s=onset)
    if k == 6:
        return F.SensorBias(env, signal=sig, bias=float(rng.uniform(-1.0, 1.0)), onset_s=onset)
    if k == 7:
        return F.SensorDelay(env, signal=sig, delay_s=float(rng.uniform(0.0, 0.3)), onset_s=onset)
    return F.RandomFault(env)


@pytest.mark.parametrize("seed", [0, 1])
def test_random_fault_stacks_fly_without_errors_or_non_finite_output(seed):
    rng = np.random.default_rng(seed)
    refused = 0
    for _ in range(40):
        env = gym.make(
            ENV_ID,
            mach=float(rng.uniform(5.0, 20.0)),
            action_mode=("moment_fractions", "gimbal")[int(rng.integers(0, 2))],
            allocation=("thesis", "roll-tvc")[int(rng.integers(0, 2))],
            slosh=bool(rng.integers(0, 5) == 0),
            max_episode_steps=100,
        )
        for _ in range(int(rng.integers(0, 4))):
            env = _random_fault(env, rng)
        kind = int(rng.integers(0, 3))
        try:
            obs, _ = env.reset(seed=int(rng.integers(0, 1 << 30)))
        except ValueError as exc:
            assert "multiply to" in str(exc)  # stacked deviations beyond [0, 2], refused
            refused += 1
            continue
        env.action_space.seed(seed)
        done = False
        while not done:
            a = env.action_space.sample()
            if kind == 1:
                a = np.sign(a) * env.action_space.high
            elif kind == 2:
                a = np.zeros_like(a)
            obs, r, term, trunc, _ = env.step(a)
            assert np.all(np.isfinite(obs)) and np.isfinite(r)
            assert env.observation_space.contains(obs)
            done = term or trunc
        env.close()
    assert refused < 40


def test_random_classic_episodes_give_finite_json():
    rng = np.random.default_rng(7)
    for _ in range(20):
        args = [
            "evaluate",
            "--controller",
            ("indi", "ndi", "ndi-tss", "lqr", "mf-lqr")[int(rng.integers(0, 5))],
            "--mach",
            f"{rng.uniform(5, 20):.3f}",
            "--command",
            f"{('alpha', 'beta', 'sigma')[int(rng.integers(0, 3))]}="
            f"{rng.choice([-1, 1]) * rng.uniform(0.2, 5):.2f}",
            "--allocation",
            ("thesis", "roll-tvc")[int(rng.integers(0, 2))],
            "--duration",
            f"{rng.uniform(2, 6):.1f}",
            "--json",
        ]
        for _ in range(int(rng.integers(0, 3))):
            e = int(rng.integers(1, 4))
            args += [
                "--fault",
                (
                    f"engine-out:{e}",
                    f"stuck:{e}:{rng.uniform(-4, 4):.2f}:{rng.uniform(-4, 4):.2f}",
                    f"thrust:{rng.uniform(0.5, 1.3):.2f}:{e}",
                    f"fluctuation:{rng.uniform(0, 0.3):.2f}:{rng.choice([0.1, 1, 10])}:{e}",
                )[int(rng.integers(0, 4))],
            ]
        if rng.integers(0, 3) == 0:
            args.append("--fault-aware")
        if rng.integers(0, 4) == 0:
            args += ["--noise", f"{rng.uniform(0, 2):.2f}"]
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            assert main(args) == 0, args
        text = out.getvalue()
        assert "NaN" not in text and "Infinity" not in text, args
        d = json.loads(text)
        assert isinstance(d["success"], bool) and isinstance(d["lost_control"], bool)
