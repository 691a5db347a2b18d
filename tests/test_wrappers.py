"""Fault wrappers: conformance, determinism, what each fault does, argument validation."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import spaceplane_env.envs  # noqa: F401
from spaceplane_env.dynamics import layout as L
from spaceplane_env.envs import ENV_ID
from spaceplane_env.envs import layout as Kn
from spaceplane_env.wrappers import (
    EngineOut,
    FaultScenario,
    GimbalDynamics,
    RandomFault,
    SensorBias,
    SensorDelay,
    SensorNoise,
    StuckNozzle,
    ThrustDeviation,
    ThrustFluctuation,
)
from tests.test_env import sb3_check, strict_check

DT = 0.04

WRAPPER_CASES = {
    "engine_out": lambda e: EngineOut(e, engine=2, onset_s=0.12),
    "stuck": lambda e: StuckNozzle(e, engine=1, eps_deg=4.0, psi_deg=4.0),
    "thrust_dev": lambda e: ThrustDeviation(e, scale=0.8),
    "fluct": lambda e: ThrustFluctuation(e, amplitude=0.2, period_s=1.0),
    "gimbal_dyn": lambda e: GimbalDynamics(e, rate_limit_dps=5.0, lag_s=0.05),
    "noise": lambda e: SensorNoise(e, signal="angular_acceleration", std=1.0),
    "noise_rates": lambda e: SensorNoise(e, signal="rates", std=[0.1, 0.2, 0.1], onset_s=0.08),
    "bias": lambda e: SensorBias(e, signal="rates", bias=0.1),
    "delay": lambda e: SensorDelay(e, signal="angular_acceleration", delay_s=0.08),
    "random": lambda e: RandomFault(e, suite="training"),
    "random_heldout": lambda e: RandomFault(e, suite="heldout"),
    "scenario": lambda e: FaultScenario(
        e,
        [
            {"type": "engine_out", "engine": 3},
            {"type": "sensor_bias", "signal": "rates", "bias": [0.0, 0.05, 0.0]},
        ],
    ),
}


def rollout(env, seed, n=25):
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    out = [obs]
    rewards = []
    for _ in range(n):
        obs, r, term, trunc, _ = env.step(env.action_space.sample() * 0.2)
        out.append(obs)
        rewards.append(r)
        if term or trunc:
            break
    return np.array(out), np.array(rewards)


@pytest.mark.parametrize("mode", ["moment_fractions", "gimbal"])
@pytest.mark.parametrize("name", sorted(WRAPPER_CASES))
def test_check_env_under_every_wrapper(name, mode):
    env = WRAPPER_CASES[name](gym.make(ENV_ID, action_mode=mode))
    strict_check(env)
    sb3_check(env)


@pytest.mark.parametrize("name", sorted(WRAPPER_CASES))
def test_same_seed_same_trajectory_bit_for_bit(name):
    a = rollout(WRAPPER_CASES[name](gym.make(ENV_ID)), seed=11)
    b = rollout(WRAPPER_CASES[name](gym.make(ENV_ID)), seed=11)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


def test_engine_out_acts_at_onset_only():
    nominal = gym.make(ENV_ID)
    faulty = EngineOut(gym.make(ENV_ID), engine=2, onset_s=0.2)
    on, _ = nominal.reset(seed=0)
    of, info = faulty.reset(seed=0)
    assert info["fault_engine_out"]["active"] is False
    eta = np.array([0.0, 0.1, 0.0], dtype=np.float32)
    for k in range(10):
        on = nominal.step(eta)[0]
        of, _, _, _, info = faulty.step(eta)
        t_start = k * DT
        if t_start < 0.2 - 1e-9:
            assert np.array_equal(on, of)
        else:
            assert info["fault_engine_out"]["active"] is True
    assert not np.array_equal(on, of)
    tr = faulty.unwrapped.trace
    assert tr.thrust_n[-1, 1] == 0.0 and tr.thrust_n[-1, 0] > 0.0
    assert [e.name for e in tr.events] == ["engine_out"]
    assert tr.events[0].t_s == pytest.approx(0.2)
    assert info["faults"][0]["engine"] == 2


def test_stuck_nozzle_holds_its_angles():
    env = StuckNozzle(gym.make(ENV_ID), engine=3, eps_deg=-2.0, psi_deg=3.0)
    env.reset(seed=0)
    for _ in range(5):
        obs = env.step(np.array([0.3, -0.5, 0.7], dtype=np.float32))[0]
    x = env.unwrapped.state
    g = x[L.X_GIMBAL + 4 : L.X_GIMBAL + 6]
    assert g == pytest.approx(np.radians([-2.0, 3.0]), abs=1e-15)
    assert obs[Kn.O_GIMBAL + 4 : Kn.O_GIMBAL + 6] == pytest.approx(np.radians([-2.0, 3.0]))


def test_thrust_deviation_and_fluctuation_scale_the_thrust():
    nominal = gym.make(ENV_ID)
    nominal.reset(seed=0)
    nominal.step(np.zeros(3))
    t_nom = nominal.unwrapped.trace.thrust_n[-1].copy()
    dev = ThrustDeviation(gym.make(ENV_ID), scale=[1.0, 0.8, 1.1])
    dev.reset(seed=0)
    dev.step(np.zeros(3))
    assert dev.unwrapped.trace.thrust_n[-1] == pytest.approx(t_nom * [1.0, 0.8, 1.1], rel=1e-12)
    fl = ThrustFluctuation(gym.make(ENV_ID), amplitude=0.2, period_s=1.0, engines=[1])
    fl.reset(seed=0)
    for k in range(1, 8):
        fl.step(np.zeros(3))
        t = k * DT
        expect = t_nom[0] * (1.0 + 0.2 * math.sin(2 * math.pi * t))
        assert fl.unwrapped.trace.thrust_n[-1, 0] == pytest.approx(expect, rel=1e-9)
        assert fl.unwrapped.trace.thrust_n[-1, 1] == pytest.approx(t_nom[1], rel=1e-12)


def test_gimbal_rate_limit_bounds_the_gimbal_speed():
    env = GimbalDynamics(gym.make(ENV_ID, action_mode="gimbal"), rate_limit_dps=5.0)
    env.reset(seed=0)
    prev = env.unwrapped.state[L.X_GIMBAL : L.X_GIMBAL + 6]
    for k in range(6):
        a = np.full(7, 1.0 if k % 2 == 0 else -1.0, dtype=np.float32)
        env.step(a)
        g = env.unwrapped.state[L.X_GIMBAL : L.X_GIMBAL + 6]
        assert np.all(np.abs(g - prev) <= math.radians(5.0) * DT + 1e-12)
        prev = g


def test_sensor_bias_and_delay_are_exact():
    bias = SensorBias(gym.make(ENV_ID), signal="rates", bias=[0.5, -0.25, 1.0])
    bias.reset(seed=0)
    for _ in range(3):
        obs = bias.step(np.array([0.0, 0.2, 0.0], dtype=np.float32))[0]
        true = bias.unwrapped.state[L.X_P : L.X_P + 3]
        assert obs[Kn.O_RATES : Kn.O_RATES + 3] == pytest.approx(
            (true + np.radians([0.5, -0.25, 1.0])).astype(np.float32)
        )
    delay = SensorDelay(gym.make(ENV_ID), signal="angular_acceleration", delay_s=0.12)
    delay.reset(seed=0)
    measured = []
    for _ in range(8):
        obs = delay.step(np.array([0.0, 0.3, 0.0], dtype=np.float32))[0]
        measured.append(obs[Kn.O_OMEGA_DOT : Kn.O_OMEGA_DOT + 3])
    # The delay acts on the sensor only: the exact sensor of an undelayed run is the reference.
    ref = gym.make(ENV_ID)
    ref.reset(seed=0)
    ref_acc = [ref.step(np.array([0.0, 0.3, 0.0], dtype=np.float32))[0][6:9] for _ in range(8)]
    for k in range(3, 8):
        assert np.array_equal(measured[k], ref_acc[k - 3])


def test_sensor_noise_has_the_stated_std():
    env = SensorNoise(gym.make(ENV_ID), signal="angular_acceleration", std=1.0)
    ref = gym.make(ENV_ID)
    env.reset(seed=4)
    ref.reset(seed=4)
    diffs = []
    for _ in range(200):
        a = np.zeros(3, dtype=np.float32)
        o = env.step(a)[0]
        # the noise enters only the sensor, so the plant follows the same path
        r = ref.step(a)[0]
        diffs.append(o[Kn.O_OMEGA_DOT : Kn.O_OMEGA_DOT + 3].astype(float) - r[6:9])
    d = np.degrees(np.array(diffs))
    assert np.std(d) == pytest.approx(1.0, rel=0.1)
    assert abs(np.mean(d)) < 0.15


def test_random_fault_draws_per_episode_from_seed():
    env = RandomFault(gym.make(ENV_ID), suite="heldout")
    names = [env.reset(seed=s)[1]["fault_scenario"] for s in range(20)]
    assert len(set(names)) >= 4
    assert names == [env.reset(seed=s)[1]["fault_scenario"] for s in range(20)]


def test_spec_rebuilds_the_fault_scenario():
    env = StuckNozzle(EngineOut(gym.make(ENV_ID), engine=1), engine=2, eps_deg=1.0, psi_deg=-1.0)
    again = gym.make(env.spec)
    assert isinstance(again, StuckNozzle) and isinstance(again.env, EngineOut)
    assert again.fault == env.fault and again.env.fault == env.env.fault
    assert np.array_equal(rollout(env, 2)[0], rollout(again, 2)[0])


@pytest.mark.parametrize(
    "build, match",
    [
        (lambda e: EngineOut(e, engine=4), "engine"),
        (lambda e: EngineOut(e, engine=0), "engine"),
        (lambda e: StuckNozzle(e, engine=1, eps_deg=5.0), "eps_deg"),
        (lambda e: StuckNozzle(e, engine=1, psi_deg=-4.5), "psi_deg"),
        (lambda e: ThrustDeviation(e, scale=-0.1), "scale"),
        (lambda e: ThrustDeviation(e, scale=[1.0, 1.0]), "scale"),
        (lambda e: ThrustFluctuation(e, amplitude=1.5, period_s=1.0), "amplitude"),
        (lambda e: ThrustFluctuation(e, amplitude=0.2, period_s=0.0), "period_s"),
        (lambda e: ThrustFluctuation(e, amplitude=0.2, period_s=1.0, engines=[5]), "engine"),
        (lambda e: GimbalDynamics(e, rate_limit_dps=-1.0), "rate_limit_dps"),
        (lambda e: GimbalDynamics(e, lag_s=float("nan")), "lag_s"),
        (lambda e: SensorNoise(e, signal="attitude", std=1.0), "signal"),
        (lambda e: SensorNoise(e, signal="rates", std=-1.0), "std"),
        (lambda e: SensorDelay(e, signal="rates", delay_s=3.0), "delay_s"),
        (lambda e: EngineOut(e, engine=1, onset_s=-1.0), "onset_s"),
        (lambda e: RandomFault(e, suite="no-such-suite"), "suite"),
        (lambda e: FaultScenario(e, [{"type": "wing_off"}]), "fault type"),
    ],
)
def test_bad_wrapper_arguments_raise(build, match):
    with pytest.raises(ValueError, match=match):
        build(gym.make(ENV_ID))


def test_fault_wrapper_needs_the_tvc_env():
    with pytest.raises(ValueError, match="fault_interface"):
        EngineOut(gym.make("Pendulum-v1"), engine=1)


def test_stacked_thrust_deviations_multiply_and_fail_at_reset_beyond_the_range():
    """Two deviations multiply (1.2 x 1.5 = 1.8 holds); a third that takes an engine past 2 is
    refused when the episode is reset, naming the engine, not deep in a later step at its
    onset; an engine out scheduled before the deviations keeps that engine at 0."""
    env = ThrustDeviation(ThrustDeviation(gym.make(ENV_ID), scale=1.2), scale=1.5, onset_s=0.08)
    env.reset(seed=0)
    for _ in range(3):
        env.step(np.zeros(3))
    np.testing.assert_allclose(env.unwrapped.fault_interface.thrust_scale[0], 1.8, rtol=1e-12)
    over = ThrustDeviation(env, scale=[1.0, 1.2, 1.0], onset_s=1.0)
    with pytest.raises(ValueError, match=r"engine 2 multiply to a scale of 2\.16"):
        over.reset(seed=0)
    dev2 = [1.0, 1.5, 1.0]
    out_first = ThrustDeviation(
        ThrustDeviation(EngineOut(gym.make(ENV_ID), engine=2), scale=dev2), scale=dev2
    )
    out_first.reset(seed=0)
    out_first.step(np.zeros(3))
    np.testing.assert_allclose(
        out_first.unwrapped.fault_interface.thrust_scale[0], [1.0, 0.0, 1.0], rtol=1e-12
    )


@pytest.mark.parametrize(
    "build, match",
    [
        (lambda e: ThrustDeviation(e, scale=None), "scale must be a number or a list of 3"),
        (lambda e: FaultScenario(e, [{"type": "sensor_noise", "signal": "rates"}]), "std must be"),
        (lambda e: FaultScenario(e, "engine_out"), "faults must be a list of fault specs"),
        (lambda e: RandomFault(e, suite=None), "suite must be a suite name or a YAML path"),
    ],
)
def test_malformed_fault_specs_are_named(build, match):
    with pytest.raises(ValueError, match=match):
        build(gym.make(ENV_ID))


def test_malformed_suite_file_is_named(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("scenarios: [1, 2]\n")
    with pytest.raises(ValueError, match="'scenarios' must be a list of mappings"):
        RandomFault(gym.make(ENV_ID), suite=str(bad))
    (tmp_path / "empty.yaml").write_text("")
    with pytest.raises(ValueError, match="has no 'scenarios'"):
        RandomFault(gym.make(ENV_ID), suite=str(tmp_path / "empty.yaml"))
