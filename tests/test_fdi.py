"""Onboard fault detection and the ``indi-ft`` policy on TVCAttitude-v1 (issue 19).

The three stuck-nozzle cases that plain INDI loses without being told; detection of the right
engine at the right angles and its delay; no detection (and no cut) on nominal flight,
thrust deviations, gyro noise and gimbal dynamics; the configuration and env checks.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from baselines.fdi import FdiConfig
from baselines.policies import IndiFtPolicy, make_policy
from spaceplane_env.envs import ENV_ID, ENV_ID_V1
from spaceplane_env.envs.episodes import run_episode
from spaceplane_env.wrappers import FaultScenario


def _fly(policy: str, mach, task, faults, seed=0):
    env = gym.make(
        ENV_ID_V1, mach=mach, task=task, action_mode="gimbal_cutoff", allocation="roll-tvc"
    )
    env = FaultScenario(env, faults)
    pol = make_policy(policy, env)
    _, info, _, n = run_episode(env, pol, seed=seed)
    return info, n, pol


# the cases of issue 19 that INDI (roll-capable assignment) loses when it is not told
ISSUE_CASES = [
    (14.4, "sigma=1", 3, (4.0, 4.0)),
    (19.1, "alpha=1", 1, (4.0, 4.0)),
    (6.3, "alpha=1", 2, (-4.0, 4.0)),
]


@pytest.mark.parametrize("mach, task, engine, angles", ISSUE_CASES)
def test_indi_ft_keeps_control_where_indi_is_lost(mach, task, engine, angles):
    stuck = [{"type": "stuck_nozzle", "engine": engine, "eps_deg": angles[0], "psi_deg": angles[1]}]
    info, n, _ = _fly("indi", mach, task, stuck)
    assert info["metrics"]["lost_control"] and n < 250
    info, n, pol = _fly("indi-ft", mach, task, stuck)
    assert n == 250 and info["metrics"]["success"]
    assert info["cutoffs"] == [engine]
    det = pol.detections(0)
    assert [(d["kind"], d["engine"]) for d in det] == [("stuck_nozzle", engine)]
    assert det[0]["t_s"] <= 0.2  # three steps of persistence after the first command
    np.testing.assert_allclose(
        pol._fdi.stuck_rad[0, engine - 1],
        np.deg2rad(angles),
        rtol=0,
        atol=1e-6,  # float32 observations
    )


def test_late_faults_are_detected_quickly_and_recovered_from():
    stuck = [{"type": "stuck_nozzle", "engine": 2, "eps_deg": -4, "psi_deg": 4, "onset_s": 3.0}]
    info, n, pol = _fly("indi-ft", 10.0, "alpha=1", stuck)
    m = info["metrics"]
    assert n == 250 and m["success"] and m["recovered"] and m["fault_onset_s"] == 3.0
    assert 0.0 < pol.detections(0)[0]["t_s"] - 3.0 <= 0.2
    out = [{"type": "engine_out", "engine": 1, "onset_s": 2.0}]
    info, n, pol = _fly("indi-ft", 10.0, "beta=1", out)
    assert n == 250 and info["metrics"]["success"]
    det = pol.detections(0)
    assert det[0]["kind"] == "engine_out" and det[0]["engine"] == 1
    assert 0.0 < det[0]["t_s"] - 2.0 <= 0.12
    assert "cutoffs" not in info  # an engine out is not cut by the vehicle


@pytest.mark.parametrize(
    "faults",
    [
        [],
        [{"type": "thrust_deviation", "scale": 0.8}],
        [{"type": "thrust_deviation", "scale": [1.2, 1.0, 0.85], "onset_s": 1.0}],
        [{"type": "sensor_noise", "signal": "rates", "std": 0.05}],
        [{"type": "sensor_noise", "signal": "angular_acceleration", "std": 1.0}],
        [{"type": "gimbal_dynamics", "rate_limit_dps": 10.0, "lag_s": 0.05}],
        [{"type": "thrust_fluctuation", "amplitude": 0.2, "period_s": 1.0}],
    ],
)
@pytest.mark.parametrize("mach, task", [(5.0, "alpha=1"), (17.0, "sigma=2")])
def test_no_false_cutoff(faults, mach, task):
    info, n, pol = _fly("indi-ft", mach, task, faults, seed=1)
    assert "cutoffs" not in info
    kinds = {d["kind"] for d in pol.detections(0)}
    assert not kinds & {"stuck_nozzle", "engine_out"}


def test_fdi_config_and_env_checks():
    with pytest.raises(ValueError, match="fdi.stuck_steps"):
        FdiConfig(stuck_steps=0)
    with pytest.raises(ValueError, match="unknown fdi keys"):
        FdiConfig.from_dict({"stuck_deg": 1.0})
    with pytest.raises(ValueError, match="gimbal_cutoff"):
        IndiFtPolicy.from_env(gym.make(ENV_ID_V1, action_mode="gimbal"))
    with pytest.raises(ValueError, match="TVCAttitude-v0"):
        make_policy("indi", gym.make(ENV_ID, action_mode="gimbal")).__class__.from_env(
            gym.make(ENV_ID, action_mode="gimbal"), fdi="onboard"
        )
    with pytest.raises(ValueError, match="moment_fractions"):
        IndiFtPolicy(action_mode="moment_fractions")


def test_indi_ft_on_the_vector_env_equals_single_envs():
    """The batched policy's rows are independent: three sub-envs with different faults fly
    as three single envs."""
    faults = [
        [{"type": "stuck_nozzle", "engine": 3, "eps_deg": 4, "psi_deg": 4, "onset_s": 1.0}],
        [],
        [{"type": "engine_out", "engine": 2, "onset_s": 0.5}],
    ]
    kw = dict(mach=12.0, task="alpha=1", action_mode="gimbal_cutoff", allocation="roll-tvc")
    vec = gym.make_vec(ENV_ID_V1, num_envs=3, faults=faults, **kw)
    vpol = IndiFtPolicy.from_env(vec)
    obs, _ = vec.reset(seed=0)
    singles, spol, sobs = [], [], []
    for i in range(3):
        e = FaultScenario(gym.make(ENV_ID_V1, **kw), faults[i])
        singles.append(e)
        spol.append(IndiFtPolicy.from_env(e))
        sobs.append(e.reset(seed=i)[0])
    start = np.ones(3, dtype=bool)
    for _ in range(60):
        a, _ = vpol.predict(obs, episode_start=start)
        start[:] = False
        for i in range(3):
            ai, _ = spol[i].predict(sobs[i])
            np.testing.assert_array_equal(a[i], ai)
            sobs[i] = singles[i].step(ai)[0]
        obs = vec.step(a)[0]
        for i in range(3):
            np.testing.assert_array_equal(obs[i], sobs[i])


def test_cli_fdi_modes(capsys):
    """``--fdi onboard`` flies v1 with the cutoff and reports detections and cuts; ``indi-ft``
    is the same; ``--fault-aware`` is ``--fdi oracle``; contradictions are named."""
    import json

    from spaceplane_env.cli import main

    base = [
        "evaluate",
        "--mach",
        "14.4",
        "--command",
        "sigma=1",
        "--fault",
        "stuck:3:4:4",
        "--json",
    ]
    assert main([*base, "--controller", "indi-ft"]) == 0
    ft = json.loads(capsys.readouterr().out)
    assert ft["fdi"] == "onboard" and ft["env_version"] == 1 and ft["success"]
    assert ft["cutoffs"] == [3] and ft["detections"][0]["kind"] == "stuck_nozzle"
    assert (
        main([*base, "--controller", "indi", "--fdi", "onboard", "--allocation", "roll-tvc"]) == 0
    )
    assert json.loads(capsys.readouterr().out)["settling_time"] == ft["settling_time"]
    assert main([*base, "--controller", "indi", "--allocation", "roll-tvc"]) == 0
    assert not json.loads(capsys.readouterr().out)["success"]  # not told: lost
    assert main([*base, "--fault-aware", "--allocation", "roll-tvc"]) == 0
    oracle = json.loads(capsys.readouterr().out)
    assert oracle["fdi"] == "oracle" and oracle["shutdown"] == [3] and oracle["success"]
    assert main([*base, "--fault-aware", "--fdi", "onboard"]) == 2
    assert "--fault-aware is --fdi oracle" in capsys.readouterr().err
    assert main([*base, "--fdi", "onboard", "--env-version", "0"]) == 2
    assert "TVCAttitude-v1's sensors" in capsys.readouterr().err


def test_campaign_with_onboard_detection_matches_the_oracle_pattern(tmp_path, capsys):
    """``spaceplane campaign stuck --fdi onboard``: the thesis's stuck-at-(4, 4) cases flown
    with the controller's own detections give the oracle's pattern (docs/results.md): with
    the roll-capable assignment and the shutdown every case succeeds, engines 1 and 3 cut."""
    import csv

    from spaceplane_env.cli import main

    assert main(["campaign", "stuck", "--fdi", "onboard", "--quiet", "--workers", "1",
                 "--out", str(tmp_path)]) == 0  # fmt: skip
    rows = list(csv.DictReader((tmp_path / "stuck.csv").open()))
    shut = [r for r in rows if r["case"].endswith("roll-tvc") and "4:4" in r["faults"]]
    assert len(shut) == 6 and all(r["success"] == "True" for r in shut)
    assert sorted({r["shutdown_engines"] for r in shut}) == ["", "1", "3"]
    held = [r for r in rows if "no shutdown" in r["case"] and r["faults"].startswith("stuck:3:4")]
    assert all(r["lost_control"] == "True" and r["shutdown_engines"] == "" for r in held)
    assert main(["campaign", "tank-mc", "--fdi", "onboard", "--runs", "1", "--quiet",
                 "--workers", "1", "--out", str(tmp_path)]) == 2  # fmt: skip
    assert "plant variants" in capsys.readouterr().err


def test_policy_reset_forgets_detections_and_no_shutdown_is_honoured(capsys):
    """``reset()`` clears what the onboard FDI found (a next episode starts with every engine
    kept), and ``--no-shutdown`` keeps a detected stuck engine thrusting."""
    import json

    from spaceplane_env.cli import main

    stuck = [{"type": "stuck_nozzle", "engine": 3, "eps_deg": 4, "psi_deg": 4}]
    info, _, pol = _fly("indi-ft", 14.4, "sigma=1", stuck)
    assert info["cutoffs"] == [3] and pol._cut[0, 2]
    pol.reset()
    assert not pol._cut.any() and pol.detections(0) == []
    env = gym.make(
        ENV_ID_V1, mach=14.4, task="sigma=1", action_mode="gimbal_cutoff", allocation="roll-tvc"
    )
    obs, _ = env.reset(seed=0)
    a, _ = pol.predict(obs)  # no episode_start: reset() alone started afresh
    np.testing.assert_array_equal(a[7:], -1.0)
    base = ["evaluate", "--mach", "14.4", "--command", "sigma=1", "--fault", "stuck:3:4:4"]
    assert main([*base, "--controller", "indi-ft", "--no-shutdown", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["cutoffs"] == [] and out["detections"][0]["kind"] == "stuck_nozzle"


def test_one_list_of_policy_names_and_fault_information():
    """The command line, train.evaluate and the policies know the same controller names, and
    ``indi-ft`` means one thing everywhere (``baselines.fdi.resolve_policy``)."""
    from baselines.fdi import FDI_MODES, resolve_policy
    from baselines.policies import POLICIES
    from baselines.simulate import CONTROLLERS
    from spaceplane_env.cli import episode
    from train import evaluate

    names = {*CONTROLLERS, "indi-ft"}
    assert set(episode.CONTROLLERS) == names == set(evaluate.CLASSIC) == set(POLICIES)
    assert episode.FDI_MODES == FDI_MODES
    assert resolve_policy("indi-ft") == ("indi", "roll-tvc", "onboard")
    assert resolve_policy("indi-ft", "thesis") == ("indi", "thesis", "onboard")
    assert resolve_policy("aindi", None, "oracle") == ("aindi", None, "oracle")
    with pytest.raises(ValueError, match="contradicts"):
        resolve_policy("indi-ft", fdi="oracle")
    with pytest.raises(ValueError, match="fdi must be one of"):
        resolve_policy("indi", fdi="sometimes")
