"""Closed-form checks of the step-response metrics (first- and second-order systems)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from spaceplane_env.metrics import (
    LossOfControlBounds,
    SuccessEnvelope,
    episode_metrics,
    lost_control,
    step_metrics,
)


def first_order(t, tau):
    return 1.0 - np.exp(-t / tau)


def second_order(t, wn, zeta):
    wd = wn * np.sqrt(1.0 - zeta**2)
    phi = np.arccos(zeta)
    return 1.0 - np.exp(-zeta * wn * t) / np.sqrt(1.0 - zeta**2) * np.sin(wd * t + phi)


@given(tau=st.floats(0.2, 3.0), gain=st.floats(0.1, 5.0), y0=st.floats(-0.5, 0.5))
@settings(max_examples=30, deadline=None)
def test_first_order_closed_form(tau, gain, y0):
    t = np.linspace(0.0, 12.0 * tau + 1.0, 200001)
    y = y0 + gain * first_order(t, tau)
    m = step_metrics(t, y, y0 + gain, y0)
    dt = t[1] - t[0]
    assert m.delay_time == pytest.approx(tau * np.log(2.0), abs=2 * dt)
    assert m.rise_time == pytest.approx(tau * np.log(9.0), abs=2 * dt)
    assert m.settling_time == pytest.approx(tau * np.log(50.0), abs=2 * dt)
    assert m.overshoot == 0.0
    assert np.isnan(m.peak_time)
    assert abs(m.steady_state_error) < 1e-4 * gain


@given(wn=st.floats(0.5, 5.0), zeta=st.floats(0.1, 0.9))
@settings(max_examples=30, deadline=None)
def test_second_order_overshoot_peak_and_settling(wn, zeta):
    t = np.linspace(0.0, 40.0 / (zeta * wn), 400001)
    y = second_order(t, wn, zeta)
    m = step_metrics(t, y, 1.0, 0.0)
    dt = t[1] - t[0]
    assert m.overshoot == pytest.approx(np.exp(-zeta * np.pi / np.sqrt(1 - zeta**2)), abs=1e-6)
    assert m.peak_time == pytest.approx(np.pi / (wn * np.sqrt(1 - zeta**2)), abs=2 * dt)
    # At the settling time the response is on the band's edge and stays inside afterwards.
    ys = second_order(np.array([m.settling_time]), wn, zeta)[0]
    assert abs(abs(ys - 1.0) - 0.02) < 1e-4
    after = t > m.settling_time + 2 * dt
    assert np.all(np.abs(y[after] - 1.0) <= 0.02 + 1e-12)
    # The classical envelope bound: t_s <= -ln(0.02 sqrt(1-zeta^2)) / (zeta wn).
    assert m.settling_time <= -np.log(0.02 * np.sqrt(1 - zeta**2)) / (zeta * wn) + dt


def test_negative_step_and_unsettled_record():
    t = np.linspace(0.0, 10.0, 1001)
    y = -2.0 * first_order(t, 0.5)
    m = step_metrics(t, y, -2.0, 0.0)
    assert m.rise_time == pytest.approx(0.5 * np.log(9.0), abs=0.02)
    ramp = step_metrics(t, 0.05 * t, 1.0, 0.0)
    assert ramp.settling_time == float("inf")
    assert ramp.steady_state_error == pytest.approx(1.0 - 0.05 * 9.5, abs=0.01)


def test_step_metrics_rejects_bad_input():
    t = np.linspace(0, 1, 11)
    with pytest.raises(ValueError, match="y_cmd"):
        step_metrics(t, t, 0.0, 0.0)
    with pytest.raises(ValueError, match="band"):
        step_metrics(t, t, 1.0, 0.0, band=0.0)
    with pytest.raises(ValueError, match="increasing"):
        step_metrics(t[::-1], t, 1.0, 0.0)
    with pytest.raises(ValueError, match="t_step_s must be finite and before the last sample"):
        step_metrics(t, t, 1.0, 0.0, t_step_s=2.0)
    with pytest.raises(ValueError, match="final_window_s"):
        step_metrics(t, t, 1.0, 0.0, final_window_s=-1.0)


def _episode(y_alpha, t, cmd=0.017453292519943295, rate=0.0):
    n = t.size
    th = np.zeros((n, 3))
    th[:, 0] = y_alpha
    tc = np.zeros((n, 3))
    tc[:, 0] = cmd
    om = np.full((n, 3), rate)
    eta = np.full((n, 3), 0.5)
    u = np.zeros((n, 7))
    u[:, 0] = np.deg2rad(4.0)
    u[: n // 2, 1] = np.deg2rad(1.0)
    return th, tc, om, eta, u


def test_episode_integrals_and_success():
    t = np.linspace(0.0, 10.0, 2001)
    cmd = np.deg2rad(1.0)
    y = cmd * first_order(t, 0.5)
    th, tc, om, eta, u = _episode(y, t, cmd)
    out = episode_metrics(t, th, tc, om, eta, u, axis=0)
    # int |alpha_c - alpha| dt = cmd * tau (1 - exp(-T/tau)) in deg s.
    assert out["int_alpha_err_deg_s"] == pytest.approx(0.5 * (1 - np.exp(-20.0)), rel=1e-4)
    assert out["int_beta_err_deg_s"] == 0.0
    assert out["int_eta_y_s"] == pytest.approx(5.0, rel=1e-9)
    assert out["int_eps_deg_s"][0] == pytest.approx(40.0, rel=1e-9)
    assert out["int_psi_deg_s"][0] == pytest.approx(5.0, rel=1e-2)
    assert out["saturation_fraction"] == 1.0
    assert out["max_gimbal_deg"] == pytest.approx(4.0)
    assert out["success"] and not out["lost_control"]
    slow = episode_metrics(t, *_episode(cmd * first_order(t, 2.0), t, cmd), axis=0)
    assert slow["settling_time"] > 5.0 and not slow["success"]


def test_lost_control_bounds():
    b = LossOfControlBounds()
    z = np.zeros(3)
    assert not lost_control(z, z, z, b)
    assert lost_control(np.array([0.0, np.deg2rad(11.0), 0.0]), z, z, b)
    assert lost_control(z, z, np.array([0.0, 0.0, np.deg2rad(21.0)]), b)
    assert lost_control(np.array([np.nan, 0, 0]), z, z, b)
    t = np.linspace(0.0, 10.0, 501)
    out = episode_metrics(
        t, *_episode(np.deg2rad(1.0) * first_order(t, 0.5), t, rate=np.deg2rad(30.0)), axis=0
    )
    assert out["lost_control"] and not out["success"]


def test_envelope_validation_and_config():
    with pytest.raises(ValueError, match="settling_band"):
        SuccessEnvelope(settling_band=1.5)
    with pytest.raises(ValueError, match="rate_radps"):
        LossOfControlBounds(rate_radps=-1.0)
    env = SuccessEnvelope.from_dict({"settling_time_s": 4.0, "off_axis_deg": 1.0})
    assert env.settling_time_s == 4.0
    assert env.off_axis_rad == pytest.approx(np.deg2rad(1.0))


def _late_fault_record(kick_deg, decay_s, onset_s=6.0, n=2001, t_end=10.0):
    """A 1 deg alpha step settled by ~3 s (first order, tau 0.5 s), then a fault at ``onset_s``
    kicks it by about ``kick_deg`` (built up over 20 ms), decaying as
    exp(-(t - onset) / decay_s)."""
    t = np.linspace(0.0, t_end, n)
    step = np.deg2rad(1.0)
    y = step * first_order(t, 0.5)
    after = t >= onset_s
    tau = t[after] - onset_s  # the kick builds up over some 20 ms, as a fault's does
    y[after] += np.deg2rad(kick_deg) * -np.expm1(-tau / 0.02) * np.exp(-tau / decay_s)
    th = np.zeros((n, 3))
    th[:, 0] = y
    tc = np.zeros((n, 3))
    tc[:, 0] = step
    z3 = np.zeros((n, 3))
    return t, th, tc, z3, np.zeros((n, 7))


def test_recovery_criterion_closed_form():
    """A kick of k deg decaying with time constant T re-enters the 2 % band (0.02 deg) at
    T ln(k / 0.02) after the onset: recovered when that is <= 3 s and k <= 1 deg."""
    from spaceplane_env.metrics import RecoveryCriterion

    for kick, decay in ((0.5, 0.5), (0.5, 1.2), (1.5, 0.3), (0.01, 1.0)):
        t, th, tc, om, u = _late_fault_record(kick, decay)
        m = episode_metrics(t, th, tc, om, om, u, axis=0, fault_onset_s=6.0)
        t_rec = decay * np.log(kick / 0.02) if kick > 0.02 else 0.0
        assert m["recovery_time"] == pytest.approx(t_rec, abs=0.01)
        peak = np.max(-np.expm1(-(t - 6.0)[t >= 6.0] / 0.02) * np.exp(-(t - 6.0)[t >= 6.0] / decay))
        assert m["post_fault_deviation_deg"] == pytest.approx(kick * peak, rel=1e-3, abs=1e-4)
        assert m["recovered"] == (t_rec <= 3.0 and kick * peak <= 1.0)  # onset 6 s: 9 s deadline
        assert m["success"] == m["recovered"]
    # without the onset, the same record is judged by the envelope (the kick ends after 5 s:
    # the response leaves the band and settling fails)
    t, th, tc, om, u = _late_fault_record(0.5, 0.5)
    assert not episode_metrics(t, th, tc, om, om, u, axis=0)["success"]
    # a stricter criterion, and a bad one
    m = episode_metrics(
        t, th, tc, om, om, u, axis=0, fault_onset_s=6.0, recovery=RecoveryCriterion(1.0)
    )
    assert not m["recovered"]  # 0.5 ln 25 = 1.6 s > 1 s
    with pytest.raises(ValueError, match="recovery_time_s"):
        RecoveryCriterion(recovery_time_s=0.0)


def test_recovery_off_axis_and_early_onset():
    """Off-axis motion after the onset beyond 1 deg fails; a fault during the step response
    (onset 1 s) must still let it settle by max(5 s, onset + 3 s)."""
    t, th, tc, om, u = _late_fault_record(0.3, 0.3)
    th[t >= 6.0, 1] = np.deg2rad(1.2)
    m = episode_metrics(t, th, tc, om, om, u, axis=0, fault_onset_s=6.0)
    assert m["post_fault_off_axis_deg"] == pytest.approx(1.2)
    assert not m["recovered"] and not m["success"]
    t, th, tc, om, u = _late_fault_record(0.3, 0.3, onset_s=1.0)
    m = episode_metrics(t, th, tc, om, om, u, axis=0, fault_onset_s=1.0)
    assert m["success"]
    # a fault in the first second: the deadline is the envelope's 5 s, not onset + 3 s
    t, th, tc, om, u = _late_fault_record(0.5, 1.3, onset_s=0.5)
    m = episode_metrics(t, th, tc, om, om, u, axis=0, fault_onset_s=0.5)
    assert 3.0 < m["recovery_time"] < 4.5 and m["success"]  # 0.5 + 1.3 ln 25 = 4.68 s
    t, th, tc, om, u = _late_fault_record(0.5, 1.6, onset_s=0.5)
    m = episode_metrics(t, th, tc, om, om, u, axis=0, fault_onset_s=0.5)
    assert m["recovery_time"] > 4.5 and not m["success"]  # 0.5 + 1.6 ln 25 = 5.65 s


def test_recovery_counts_an_overshoot_after_an_early_onset():
    """A fault in the first 40 ms, then the response passes its command and swings 1.5 deg
    beyond it: the error's growth from its smallest value since the onset is 1.5 deg, beyond
    the criterion's 1 deg, though it never exceeds the 1 deg the step started with by much."""
    t = np.linspace(0.0, 10.0, 2001)
    step = np.deg2rad(1.0)
    y = step * first_order(t, 0.5) + np.deg2rad(1.5) * np.exp(-((t - 2.0) ** 2) / 0.02)
    th, tc, om, eta, u = _episode(y, t, step)
    m = episode_metrics(t, th, tc, om, eta, u, axis=0, fault_onset_s=0.04)
    assert m["post_fault_deviation_deg"] == pytest.approx(1.5, abs=0.05)
    assert not m["recovered"] and not m["success"]
    th, tc, om, eta, u = _episode(step * first_order(t, 0.5), t, step)
    assert episode_metrics(t, th, tc, om, eta, u, axis=0, fault_onset_s=0.04)["success"]
