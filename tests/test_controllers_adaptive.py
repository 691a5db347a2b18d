"""Adaptive INDI (``aindi``) and the LQRs with integral action (``lqi``, ``mf-lqi``), issue 19.

The envelope under the angular-acceleration noise that breaks INDI; gyro noise on
TVCAttitude-v1; the effectiveness estimate under a thrust loss; the LQI's zero steady error
(closed form on the linear design) and its settling at the design points.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from baselines.model import NominalModel
from baselines.policies import make_policy
from baselines.simulate import load_controller_config, make_controller
from spaceplane_env.cli.evaluate import evaluate
from spaceplane_env.dynamics import Plant
from spaceplane_env.envs import ENV_ID, ENV_ID_V1
from spaceplane_env.envs.episodes import run_episode
from spaceplane_env.wrappers import FaultScenario

AXES = ("alpha", "beta", "sigma")


def _fly(controller, mach, task, faults=(), env_id=ENV_ID):
    env = gym.make(env_id, mach=float(mach), task=task)
    if faults:
        env = FaultScenario(env, list(faults))
    pol = make_policy(controller, env)
    _, info, _, _ = run_episode(env, pol, seed=0)
    return info["metrics"], pol


@pytest.mark.parametrize("mach", [5, 10, 15, 20])
def test_aindi_meets_the_envelope_with_one_deg_s2_of_noise(mach):
    """``spaceplane evaluate --controller aindi --noise 1``: INDI misses the envelope there
    (the noise acts as a disturbance it cancels); aindi takes its angular acceleration from
    the filtered gyro, as Paparazzi does, and meets it on every axis."""
    for axis in AXES:
        out = evaluate("aindi", mach, f"{axis}=1", noise_degps2=1.0)
        assert out["success"], (mach, axis, out["settling_time"], out["overshoot"])
    assert not evaluate("indi", mach, "alpha=1", noise_degps2=1.0)["success"]


@pytest.mark.parametrize("mach", [5, 12, 20])
def test_aindi_on_v1_with_gyro_noise(mach):
    """TVCAttitude-v1 derives the angular acceleration from the gyro: a gyro noise of 0.0275
    deg/s per sample is about 1 deg/s^2 on the derived value (docs/env.md). INDI then never
    settles into the 2 % band; aindi does."""
    noise = [{"type": "sensor_noise", "signal": "rates", "std": 0.0275}]
    m, _ = _fly("indi", mach, "sigma=1", noise, ENV_ID_V1)
    assert not m["success"]
    for axis in AXES:
        m, _ = _fly("aindi", mach, f"{axis}=1", noise, ENV_ID_V1)
        assert m["success"], (mach, axis, m["settling_time"])


def test_aindi_estimates_the_control_effectiveness():
    """With every engine at 60 % thrust the pitch effectiveness estimate falls to about the
    thrust's share (the gimbal moment scales with thrust); nominal it stays near 1."""
    m, pol = _fly("aindi", 12.0, "alpha=1")
    assert m["success"] and abs(pol._ctrl[0].g[1] - 1.0) < 0.1
    m, pol = _fly("aindi", 12.0, "alpha=1", [{"type": "thrust_deviation", "scale": 0.6}])
    assert m["success"] and 0.5 < pol._ctrl[0].g[1] < 0.75


def test_aindi_config_errors_name_the_entry():
    cfg = load_controller_config()
    model = NominalModel(Plant.from_config(15.0))
    for key, bad, match in (
        ("mu", 0.0, "mu must be"),
        ("g_max", 0.5, "g_min <= 1 <= g_max"),
        ("omega_dot_source", "lidar", "omega_dot_source"),
        ("filter_hz", 20.0, "cut-off must be in"),
    ):
        c = dict(cfg, aindi=dict(cfg["aindi"], **{key: bad}))
        with pytest.raises(ValueError, match=match):
            make_controller("aindi", model, c)


@pytest.mark.parametrize("name", ["lqi", "mf-lqi"])
def test_lqi_leaves_no_steady_error_closed_form(name):
    """On the linear design a constant moment disturbance d leaves the LQR a steady angle
    error; the LQI's equilibrium ``(A - B K) z = -B d`` has none (its integrals take it)."""
    model = NominalModel(Plant.from_config(12.0))
    lqi = make_controller(name, model)
    lqr = make_controller(name.replace("lqi", "lqr"), model)
    # 2-3 % of the authority, in the design's input units (N m for lqi, fractions for mf-lqi)
    d = np.array([0.02, -0.03, 0.01]) * (model.moment_max_b if name == "lqi" else 1.0)
    g = lqi.gains
    z = np.linalg.solve(g.a - g.b @ g.k, -g.b @ d)
    np.testing.assert_allclose(z[3:6], 0.0, atol=1e-12)
    assert np.all(np.linalg.eigvals(g.a - g.b @ g.k).real < 0)
    x = np.linalg.solve(lqr.gains.a - lqr.gains.b @ lqr.gains.k, -lqr.gains.b @ d)
    assert np.max(np.abs(x[3:6])) > np.deg2rad(0.01)


def _settles(name, machs):
    bad = []
    for mach in machs:
        for axis in AXES:
            m, _ = _fly(name, mach, f"{axis}=1")
            if not (m["success"] and m["settling_time"] <= 5.0):
                bad.append((mach, axis, m["settling_time"]))
    return bad


@pytest.mark.parametrize("name", ["lqi", "mf-lqi"])
def test_lqi_settles_one_deg_steps_within_5_s(name):
    """The LQR misses the 2 % band at M11-M15 (the linear model's steady error); the LQI
    settles there and at the ends of the envelope."""
    assert not _fly(name.replace("lqi", "lqr"), 12, "alpha=1")[0]["success"]
    assert _settles(name, [5, 12, 20]) == []


@pytest.mark.slow
@pytest.mark.parametrize("name", ["lqi", "mf-lqi", "aindi"])
def test_every_design_point(name):
    """All 16 design points, 1 deg steps on every axis (issue 19, Done-when 3)."""
    assert _settles(name, range(5, 21)) == []
