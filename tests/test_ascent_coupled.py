"""The coupled ascent (baselines.ascent, ``spaceplane ascent``): a classic controller flies the
attitude on the rotational plant while the translational equations climb from Mach 5 to 20;
issue 21's bar (Mach 20 within 5 km of the design points at every integer Mach, within the
tanks' load, control kept with engine 2 out at 95 s on the roll-capable assignment)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from baselines.ascent import fly_ascent
from spaceplane_env.cli import main


@pytest.fixture(scope="module")
def indi_flight():
    return fly_ascent("indi")


def test_indi_flies_the_ascent_to_mach_20(indi_flight):
    f = indi_flight
    assert f.end == "mach" and f.success and not f.lost_control
    assert [r[0] for r in f.records] == [float(m) for m in range(6, 21)]
    assert f.max_altitude_residual_m < 5000.0
    assert f.propellant_used_kg < f.propellant_load_kg
    # the attitude follows the guidance's rate-limited command closely
    assert f.max_alpha_error_rad < math.radians(3.0)
    assert np.max(np.abs(f.attitude[:, 1:])) < math.radians(0.5)
    # the plant's own propellant count and the translational mass agree
    assert f.states[-1, 6] == pytest.approx(193e3 - f.propellant_used_kg, rel=1e-3)


def test_the_coupled_ascent_burns_as_the_point_mass_one(indi_flight):
    """The attitude flown by INDI instead of exactly: the same trajectory within a few
    hundred metres and seconds, the same propellant within 1 %."""
    from spaceplane_env.trajectory.ascent import fly_point_mass_ascent

    ref = fly_point_mass_ascent()
    assert indi_flight.duration_s == pytest.approx(ref.duration_s, abs=2.0)
    assert indi_flight.propellant_used_kg == pytest.approx(ref.propellant_used_kg, rel=0.01)
    for (m, _t, h, _), rec in zip(indi_flight.records, ref.records, strict=True):
        assert m == rec.mach
        assert abs(h - rec.altitude_m) < 500.0


def test_engine_2_out_at_95_s_keeps_control_on_the_roll_capable_assignment(capsys):
    code = main(
        ["ascent", "--controller", "indi", "--allocation", "roll-tvc", "--fault", "out:2@95",
         "--json"]
    )  # fmt: skip
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["success"] and not out["lost_control"]
    assert out["final_mach"] >= 20.0
    assert out["faults"] == [{"type": "engine_out", "engine": 2, "onset_s": 95.0}]
    for key in ("final_altitude_m", "max_altitude_residual_m", "propellant_used_kg", "duration_s"):
        assert math.isfinite(out[key])
    # two engines climb slower: later at Mach 20 than the nominal 219 s
    assert out["duration_s"] > 240.0


def test_ascent_inputs_are_checked(capsys):
    with pytest.raises(ValueError, match=r"std must be finite and in \[0.0, 1000.0\]"):
        fly_ascent("indi", faults=["noise:rates:-1"])
    with pytest.raises(ValueError, match="controller must be one of"):
        fly_ascent("pid")
    with pytest.raises(ValueError, match=r"mach_end must be in \(5, 20\]"):
        fly_ascent("indi", mach_end=3.0)
    assert main(["ascent", "--fault", "out:7"]) == 2
    assert "engine" in capsys.readouterr().err


def test_indi_flies_the_ascent_with_a_noisy_angular_acceleration_sensor(capsys):
    """A sensor fault in the ascent acts on what the controller reads: INDI, which reads the
    angular acceleration, still reaches Mach 20 with 1 deg/s^2 of noise on it, and the
    flight differs from the nominal one."""
    assert main(["ascent", "--fault", "noise:angular_acceleration:1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["success"] and not out["lost_control"]
    assert out["faults"] == [
        {"type": "sensor_noise", "signal": "angular_acceleration", "std": [1.0] * 3, "onset_s": 0.0}
    ]
    nominal = fly_ascent("indi")
    assert out["max_alpha_error_deg"] != pytest.approx(
        math.degrees(nominal.max_alpha_error_rad), abs=1e-6
    )


def test_the_command_lines_choices_are_the_runners():
    from baselines.simulate import CONTROLLERS as RUNNER
    from spaceplane_env.cli import ascent as cli
    from spaceplane_env.envs.core import ALLOCATIONS

    assert cli.CONTROLLERS == RUNNER and cli.ALLOCATIONS == ALLOCATIONS


def test_the_usable_load_is_the_hydrogens():
    """The tanks hold O/F 7.58 and the engines burn 7.2: the hydrogen runs out first."""
    from spaceplane_env.trajectory.ascent import propellant_load

    load, _ = propellant_load()
    assert load.usable_kg == pytest.approx(load.fuel_kg * (1 + load.of_ratio), rel=1e-12)
    assert load.usable_kg < load.total_kg
    assert not load.depleted(load.oxidizer_kg * 0.9, load.fuel_kg * 0.99)
    assert load.depleted(load.oxidizer_kg * 0.9, load.fuel_kg)


def test_a_thrust_fluctuation_acts_on_the_trajectory_too():
    """The plant's fluctuating thrust feeds the translational thrust as well: a +-20 %
    fluctuation of every engine changes the climb (mean thrust unchanged, so little)."""
    nominal = fly_ascent("indi", max_duration_s=20.0)
    fl = fly_ascent("indi", faults=["fluct:0.2:2.0"], max_duration_s=20.0)
    assert fl.end == nominal.end == "time"
    assert not np.array_equal(fl.states[-1], nominal.states[-1])
    assert abs(fl.states[-1, 6] - nominal.states[-1, 6]) < 50.0  # mean mass flow the same


def test_an_ascent_recording_holds_the_trajectory_and_the_series(tmp_path):
    pytest.importorskip("rerun")
    from spaceplane_env.viz.rerun_adapter import ascent_chunks, read_rrd, write_ascent_rrd

    f = fly_ascent("indi", max_duration_s=2.0)
    chunks = ascent_chunks(
        f.times_s, f.mach, f.altitude_m, f.downrange_m, f.attitude, f.alpha_cmd, title="indi"
    )
    rec = read_rrd(write_ascent_rrd(tmp_path / "a.rrd", chunks, title="indi"))
    assert {"trajectory/vehicle", "profile/vehicle", "plots/alpha", "plots/mach"} <= set(
        rec.temporal
    )
    assert {"trajectory/path", "profile/design_points"} <= set(rec.static)
    np.testing.assert_allclose(rec.temporal["plots/alpha"].index["time"], f.times_s)


@pytest.mark.parametrize("sigma", [0.0, 0.3])
def test_the_velocity_turn_splits_into_lift_and_side_directions(sigma):
    """A velocity turned by a small angle towards the (banked) lift lowers alpha by as much;
    turned towards the right wing it raises beta by as much (closed form, Earth at rest)."""
    from spaceplane_env.envs.ascent import velocity_turn as _velocity_turn

    r = np.array([6.4e6, 0.0, 0.0])  # up = +x; flying along +y (east)
    v = np.array([0.0, 3000.0, 0.0])
    up, fwd = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
    right = np.cross(fwd, up)
    lift = math.cos(sigma) * up + math.sin(sigma) * right
    side = math.cos(sigma) * right - math.sin(sigma) * up
    d = 1e-4
    for direction, expect in ((lift, (d, 0.0)), (side, (0.0, d))):
        v1 = 3000.0 * (math.cos(d) * fwd + math.sin(d) * direction)
        y0 = np.concatenate([r, v, [1e5]])
        y1 = np.concatenate([r, v1, [1e5]])
        got = _velocity_turn(y0, y1, sigma, 0.0, 0.04)
        np.testing.assert_allclose(got, expect, atol=1e-8)


def test_indi_flies_the_ascent_with_the_tanks_slosh_modes():
    """With slosh the plant carries the tanks' modes of the design point flown (their
    parameters switch with it, their states carry over): INDI still reaches Mach 20 on the
    profile, the modes move, and the trajectory stays within metres of the rigid one (the
    liquid's motion is small against the vehicle's)."""
    from spaceplane_env.envs.ascent import TVCAscentVectorEnv

    rigid = fly_ascent("indi", max_duration_s=40.0)
    f = fly_ascent("indi", slosh=True)
    assert f.end == "mach" and f.success
    from baselines.policies import make_policy

    venv = TVCAscentVectorEnv(1, slosh=True)
    policy = make_policy("indi", venv)
    obs, _ = venv.reset()
    for k in range(100):
        obs, *_ = venv.step(policy.predict(obs, episode_start=np.array([k == 0]))[0])
    slosh_states = venv.coupled.x[0, 15:]  # the modes' displacements and rates
    assert slosh_states.size > 0 and np.abs(slosh_states).max() > 0.0
    n = len(rigid.times_s)
    dh = np.abs(f.altitude_m[:n] - rigid.altitude_m)
    assert 0.0 < dh.max() < 10.0
