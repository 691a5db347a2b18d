"""spaceplane_env/TVCAttitude-v1: the vehicle's own sensors and engine cutoff (issue 19).

API conformance in every action mode; the sensor layer leaves the dynamics alone; the derived
angular acceleration follows the exact one within the filter's lag; the filter and the noise it
passes against their closed forms; the cutoff's tail-off and irreversibility; the vector env
equal to the single env; bad input named.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

from spaceplane_env.dynamics import layout as L
from spaceplane_env.envs import ENV_ID, ENV_ID_V1, V1_OBSERVATION_NAMES
from spaceplane_env.signals import Biquad, lowpass_coefficients
from spaceplane_env.wrappers import FaultScenario
from tests.test_env import sb3_check, strict_check

MODES = ("moment_fractions", "gimbal", "gimbal_cutoff")
N_ACT = {"moment_fractions": 3, "gimbal": 7, "gimbal_cutoff": 10}


def _frac_cols(env, what: str) -> slice:
    names = env.unwrapped.observation_names
    i = names.index(f"{what}_1")
    return slice(i, i + 3)


@pytest.mark.parametrize("mode", MODES)
def test_checkers_and_spaces(mode):
    env = gym.make(ENV_ID_V1, mach=12.0, action_mode=mode)
    strict_check(env)
    sb3_check(gym.make(ENV_ID_V1, mach=12.0, action_mode=mode))
    n = N_ACT[mode]
    assert env.action_space.shape == (n,)
    assert env.observation_space.shape == (24 + n + 6,)
    names = env.unwrapped.observation_names
    assert len(names) == 24 + n + 6 and names[-6:] == V1_OBSERVATION_NAMES


def test_v0_rejects_the_cutoff_mode():
    with pytest.raises(ValueError, match="action_mode must be one of .*TVCAttitude-v0"):
        gym.make(ENV_ID, action_mode="gimbal_cutoff")


def test_sensors_leave_the_dynamics_alone():
    """Same seed and actions: v0 and v1 fly the same true states bit for bit (the sensors read
    the plant, they do not act on it), and v1's derived angular acceleration follows v0's exact
    one within the filter's lag."""
    e0 = gym.make(ENV_ID, mach=9.0, task="beta=1", action_mode="gimbal")
    e1 = gym.make(ENV_ID_V1, mach=9.0, task="beta=1", action_mode="gimbal")
    e0.reset(seed=4)
    e1.reset(seed=4)
    rng = np.random.default_rng(0)
    exact, derived = [], []
    a = np.zeros(7, np.float32)
    for k in range(120):
        if k % 10 == 0:  # piecewise-constant commands: the acceleration jumps, then settles
            a = rng.uniform(-0.3, 0.3, 7).astype(np.float32)
        o0, r0, t0, _, i0 = e0.step(a)
        o1, r1, t1, _, i1 = e1.step(a)
        np.testing.assert_array_equal(i0["state"], i1["state"])
        assert r0 == r1 and t0 == t1
        np.testing.assert_array_equal(o0[:6], o1[:6])  # angles, exact rates
        exact.append(o0[6:9])
        derived.append(o1[6:9])
    exact, derived = np.array(exact), np.array(derived)
    # settled part of each 10-step hold (the filter's delay is ~20 ms, half a control step)
    settled = np.array([k % 10 >= 3 for k in range(120)])
    err = np.abs(derived - exact)[settled]
    assert err.max() <= 0.05 * np.abs(exact).max() + 1e-4


def test_lowpass_closed_form():
    """The Butterworth filter: unit gain at DC, 1/sqrt(2) at the cut-off, -40 dB/decade far
    above it (bilinear transform with pre-warping: exact at f_c)."""
    h, fc = 0.01, 15.0
    b0, b1, b2, a1, a2 = lowpass_coefficients(fc, h)

    def gain(f):
        z = np.exp(-2j * np.pi * f * h)
        return abs((b0 + b1 * z + b2 * z * z) / (1 + a1 * z + a2 * z * z))

    assert gain(0.0) == pytest.approx(1.0, rel=1e-12)
    assert gain(fc) == pytest.approx(1 / math.sqrt(2), rel=1e-12)
    assert gain(1.0) == pytest.approx(1.0, abs=1e-3)
    with pytest.raises(ValueError, match="filter.s cut-off must be in"):
        lowpass_coefficients(60.0, h)


def _noise_gain(coef, h, n=4000):
    """Std of the derived acceleration per unit std of white gyro noise: the filter's impulse
    response g, differenced over one sample: sqrt(sum (g_k - g_{k-1})^2) / h."""
    b0, b1, b2, a1, a2 = coef
    g = np.zeros(n)
    z1 = z2 = 0.0
    for k in range(n):
        x = 1.0 if k == 0 else 0.0
        y = b0 * x + z1
        z1 = b1 * x - a1 * y + z2
        z2 = b2 * x - a2 * y
        g[k] = y
    d = np.diff(np.concatenate([[0.0], g]))
    return math.sqrt(float(np.sum(d * d))) / h


def test_gyro_noise_reaches_the_derived_acceleration_as_the_filter_predicts():
    """Gyro white noise (std sigma per sample) gives the derived acceleration a noise of std
    sigma * sqrt(sum (g_k - g_{k-1})^2) / h; the plant does not see it, so the difference of a
    noisy and a clean run with the same actions is the noise alone."""
    sigma = 0.002
    clean = gym.make(ENV_ID_V1, mach=15.0)
    noisy = FaultScenario(
        gym.make(ENV_ID_V1, mach=15.0),
        [{"type": "sensor_noise", "signal": "rates", "std": math.degrees(sigma)}],
    )
    diffs = []
    for seed in range(4):
        clean.reset(seed=seed)
        noisy.reset(seed=seed)
        for _ in range(240):
            a = np.zeros(3, np.float32)
            oc, *_ = clean.step(a)
            on, *_ = noisy.step(a)
            diffs.append(on[6:9] - oc[6:9])
    d = np.array(diffs[5:], dtype=np.float64)
    coef = lowpass_coefficients(15.0, 0.01)
    expected = sigma * _noise_gain(coef, 0.01)
    # 2880 x 3 nearly independent samples (the filter's memory is a few samples, the readings
    # are 4 samples apart): the std is known to about 2 %
    assert d.std() == pytest.approx(expected, rel=0.06)


def test_cutoff_tail_off_and_irreversible():
    env = gym.make(ENV_ID_V1, mach=15.0, action_mode="gimbal_cutoff")
    obs, info = env.reset(seed=0)
    thr, cut = _frac_cols(env, "thrust_frac"), _frac_cols(env, "engine_cut")
    np.testing.assert_array_equal(obs[thr], 1.0)
    np.testing.assert_array_equal(obs[cut], 0.0)
    cfg = env.unwrapped.fleet.cfg["engine_cutoff"]
    tau, dt, floor = cfg["tail_off_tau_s"], 0.04, cfg["off_below"]
    a = np.zeros(10, np.float32)
    a[7:] = -1.0
    for _ in range(5):
        obs, *_ = env.step(a)
    a[8] = 0.5  # cut engine 2
    seen = []
    for _ in range(20):
        obs, r, term, trunc, info = env.step(a)
        a[8] = -1.0  # the command back off does not restart it
        seen.append(obs[thr].copy())
        assert obs[cut].tolist() == [0.0, 1.0, 0.0]
    seen = np.array(seen)
    # the mean of exp(-t / tau) over each control step after the command, zero below the floor
    j = np.arange(20)
    mean = tau / dt * (1 - math.exp(-dt / tau)) * np.exp(-j * dt / tau)
    mean[mean < floor] = 0.0
    np.testing.assert_allclose(seen[:, 1], mean, rtol=1e-6, atol=0)
    k_off = int(np.argmax(mean == 0.0))
    assert k_off * dt <= tau * math.log(1 / floor) + dt  # below 1 % within the tail-off
    np.testing.assert_array_equal(seen[:, [0, 2]], 1.0)  # the others stay
    assert info["cutoffs"] == [2]
    assert env.unwrapped.fleet.events[0][0][1] == "engine_cutoff"
    # a new episode starts with every engine on
    obs, _ = env.reset(seed=1)
    np.testing.assert_array_equal(obs[thr], 1.0)
    np.testing.assert_array_equal(obs[cut], 0.0)


def test_thrust_sensors_show_faults_but_not_as_cuts():
    env = FaultScenario(
        gym.make(ENV_ID_V1, mach=10.0),
        [
            {"type": "engine_out", "engine": 3, "onset_s": 0.2},
            {"type": "thrust_deviation", "scale": [0.8, 1.0, 1.0]},
        ],
    )
    env.reset(seed=0)
    thr, cut = _frac_cols(env, "thrust_frac"), _frac_cols(env, "engine_cut")
    for k in range(10):
        obs, *_ = env.step(np.zeros(3, np.float32))
        expect = [0.8, 1.0, 0.0 if k >= 5 else 1.0]
        np.testing.assert_allclose(obs[thr], expect, rtol=1e-6)
        np.testing.assert_array_equal(obs[cut], 0.0)


@pytest.mark.parametrize(
    "mode, n", [("gimbal_cutoff", 3), ("moment_fractions", 3), ("gimbal_cutoff", 49)]
)
def test_vector_v1_equals_single_envs(mode, n):
    """Sub-envs equal single envs bit for bit; 49 rows step on threads (the plant's GIL-free
    workers where they run)."""
    vec = gym.make_vec(ENV_ID_V1, num_envs=n, mach=[5.0, 20.0], action_mode=mode)
    from spaceplane_env.dynamics import drivers

    if n >= 48 and drivers.native_driver() is not None:
        assert vec.unwrapped.fleet.step_path == "plant"
    singles = [gym.make(ENV_ID_V1, mach=[5.0, 20.0], action_mode=mode) for _ in range(n)]
    ov, _ = vec.reset(seed=7)
    for i, e in enumerate(singles):
        o, _ = e.reset(seed=7 + i)
        np.testing.assert_array_equal(ov[i], o)
    rng = np.random.default_rng(3)
    for _ in range(40):
        a = rng.uniform(-0.3, 0.3, (n, N_ACT[mode])).astype(np.float32)
        if mode == "gimbal_cutoff":
            a[:, 7:] = -1.0
            a[1, 7] = 1.0  # sub-env 1 cuts engine 1
        ov, rv, tv, _, _ = vec.step(a)
        for i, e in enumerate(singles):
            o, r, t, _, _ = e.step(a[i])
            np.testing.assert_array_equal(ov[i], o)
            assert rv[i] == r and tv[i] == t
            if t:
                e.reset()


def test_v1_config_errors_name_the_entry():
    with pytest.raises(ValueError, match=r"config\['sensors'\]\['gyro_filter_hz'\]"):
        gym.make(ENV_ID_V1, config={"sensors": {"gyro_filter_hz": -1.0}})
    with pytest.raises(ValueError, match=r"gyro_filter_hz'\]: the filter's cut-off must be in"):
        gym.make(ENV_ID_V1, config={"sensors": {"gyro_filter_hz": 80.0}})
    with pytest.raises(ValueError, match=r"config\['engine_cutoff'\]\['off_below'\]"):
        gym.make(ENV_ID_V1, config={"engine_cutoff": {"off_below": 2.0}})


def test_gyro_samples_are_the_substep_rates():
    """The plant's gyro slots hold the rates after each substep; the last equals the state's."""
    from spaceplane_env.dynamics import Plant

    p = Plant.from_config(12.0)
    x = p.initial_state()
    x[L.X_P : L.X_P + 3] = (0.01, -0.02, 0.005)
    u = np.zeros(7)
    u[0] = 0.02
    x1 = p.step(x, u)
    aux = p.last_aux
    nsub = int(p.params[L.P_NSUB])
    g = aux[L.A_GYRO : L.A_GYRO + 3 * L.N_GYRO_SAMPLES].reshape(L.N_GYRO_SAMPLES, 3)
    np.testing.assert_array_equal(g[nsub - 1], x1[L.X_P : L.X_P + 3])
    np.testing.assert_array_equal(g[nsub:], np.tile(x1[L.X_P : L.X_P + 3], (len(g) - nsub, 1)))
    # the substeps in between: one substep of a plant with a quarter of the step
    assert not np.array_equal(g[0], g[nsub - 1])


def test_biquad_rests_on_its_value_and_has_unit_dc_gain():
    f = Biquad(4.0, 0.04)
    f.reset([1.0, -2.0, 0.5])
    for _ in range(5):
        np.testing.assert_allclose(f([1.0, -2.0, 0.5]), [1.0, -2.0, 0.5], rtol=1e-14)
    f.reset(np.zeros(3))
    y = [f(np.ones(3))[0] for _ in range(200)]
    assert y[-1] == pytest.approx(1.0, rel=1e-9)
    # the continuous Butterworth pair overshoots 4.3 %; at 4 Hz sampled at 25 Hz the
    # bilinear map (pre-warped) adds a little
    assert 1.0 < max(y) < 1.08


def test_vector_v1_autoreset_keeps_the_first_observation():
    """A sub-env that autoresets keeps its reset observation through the step that resets it
    (its thrust columns too, with a fault from t = 0 applied at that step): the vector env
    equals single envs across episode ends."""
    faults = [{"type": "thrust_deviation", "scale": [0.8, 1.0, 1.1]}]
    n, horizon = 2, 15
    vec = gym.make_vec(ENV_ID_V1, num_envs=n, mach=12.0, faults=faults, max_episode_steps=horizon)
    singles = [
        FaultScenario(gym.make(ENV_ID_V1, mach=12.0, max_episode_steps=horizon), faults)
        for _ in range(n)
    ]
    ov, _ = vec.reset(seed=0)
    os_ = [e.reset(seed=i)[0] for i, e in enumerate(singles)]
    np.testing.assert_array_equal(ov, np.array(os_))
    done = np.zeros(n, dtype=bool)
    a = np.zeros((n, 3), np.float32)
    for _ in range(2 * horizon + 3):
        ov, rv, tv, trv, _ = vec.step(a)
        for i, e in enumerate(singles):
            if done[i]:
                os_[i], _ = e.reset()
            else:
                os_[i], *_ = e.step(a[i])
            np.testing.assert_array_equal(ov[i], os_[i])
        done = tv | trv
