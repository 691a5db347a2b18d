"""API conformance of train/: hyperparameter files, policy specs, suite sweeps, tables."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml

pytest.importorskip("stable_baselines3")

from train import config as C  # noqa: E402
from train import evaluate as ev  # noqa: E402
from train.envs import NOMINAL, CycleFaults, suite_scenarios  # noqa: E402

ENV = "spaceplane_env/TVCAttitude-v0"
CONFIGS = Path(__file__).resolve().parents[1] / "configs" / "train"


@pytest.mark.parametrize("algo", C.ALGOS)
def test_shipped_configs_build_the_algorithm(algo):
    hp = C.load_hyperparams(CONFIGS / f"{algo}.yaml", ENV)
    meta, kwargs = C.split_hyperparams(hp)
    assert set(meta) == set(C.META_KEYS)
    assert not set(kwargs) & set(C.META_KEYS)
    # Every numeric hyperparameter is a number, not a string (the 1e-3 PyYAML trap).
    for key, value in kwargs.items():
        assert not (isinstance(value, str) and C._looks_like_number(value)), key
    assert meta["train_faults"] == "training" and meta["eval_faults"] == "validation"
    built = C.build_algo_kwargs(kwargs, meta["action_noise"], 3)
    import inspect

    params = inspect.signature(C.algo_class(algo).__init__).parameters
    unknown = set(built) - set(params)
    assert not unknown, f"{algo}.yaml has keys the SB3 constructor does not take: {unknown}"


def test_string_float_is_rejected(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text(f"{ENV}:\n  learning_rate: 1e-3\n")
    with pytest.raises(ValueError, match="1.0e-3"):
        C.load_hyperparams(p, ENV)


def test_unknown_env_id_and_algo_are_rejected(tmp_path):
    p = tmp_path / "c.yaml"
    p.write_text(yaml.safe_dump({ENV: {"n_timesteps": 10}}))
    with pytest.raises(ValueError, match="no entry for env id"):
        C.load_hyperparams(p, "Pendulum-v1")
    with pytest.raises(ValueError, match="algo must be one of"):
        C.algo_class("dqn")
    with pytest.raises(ValueError, match="does not exist"):
        C.load_hyperparams(tmp_path / "missing.yaml", ENV)


def test_activation_and_noise_resolution():
    import torch
    from stable_baselines3.common.noise import NormalActionNoise

    out = C.build_algo_kwargs(
        {"policy_kwargs": {"activation_fn": "tanh"}}, {"type": "normal", "sigma": 0.2}, 3
    )
    assert out["policy_kwargs"]["activation_fn"] is torch.nn.Tanh
    assert isinstance(out["action_noise"], NormalActionNoise)
    with pytest.raises(ValueError, match="activation_fn"):
        C.build_algo_kwargs({"policy_kwargs": {"activation_fn": "swish"}}, None, 3)
    with pytest.raises(ValueError, match="sigma"):
        C.build_algo_kwargs({}, {"type": "normal", "sigma": 0.0}, 3)


def test_parse_policy():
    assert ev.parse_policy("indi") == ev.PolicySpec("indi", "indi")
    assert ev.parse_policy("mine=x/model.zip") == ev.PolicySpec("mine", "x/model.zip")
    assert ev.parse_policy("x/best_model.zip").label == "x/best_model"
    assert ev.parse_policy("indi:roll-tvc") == ev.PolicySpec("indi:roll-tvc", "indi:roll-tvc")
    assert ev.parse_policy("rt=indi:roll-tvc").label == "rt"
    with pytest.raises(ValueError, match="neither a classic controller"):
        ev.parse_policy("pid")
    with pytest.raises(ValueError, match="assignment after ':'"):
        ev.parse_policy("indi:magic")


def test_classic_policy_with_an_assignment_flies_it():
    """``indi:roll-tvc`` in an evaluation equals INDI on an env built with that allocation."""
    rows = ev.run_episodes(
        ["indi:roll-tvc"], suite="none", machs=[15.0], env_kwargs={"task": "alpha=1"}
    )
    ref = ev.run_episodes(
        ["indi"],
        suite="none",
        machs=[15.0],
        env_kwargs={"task": "alpha=1", "allocation": "roll-tvc"},
    )
    thesis = ev.run_episodes(["indi"], suite="none", machs=[15.0], env_kwargs={"task": "alpha=1"})
    assert rows[0]["return"] == ref[0]["return"]
    assert rows[0]["int_gimbal_deg_s"] == ref[0]["int_gimbal_deg_s"]
    assert rows[0]["int_gimbal_deg_s"] != thesis[0]["int_gimbal_deg_s"]


def test_suite_sweep_visits_every_scenario_in_order():
    import gymnasium as gym

    from spaceplane_env.faults import load_suite

    suite = load_suite("heldout")
    env = CycleFaults(gym.make(ENV, mach=15.0), "heldout", include_nominal=True)
    seen = []
    for k in range(len(suite) + 2):
        _, info = env.reset(seed=k)
        seen.append(info["fault_scenario"])
        if info["fault_scenario"] == NOMINAL:
            assert info["faults"] == []
        else:
            assert len(info["faults"]) >= 1
    names = [NOMINAL, *suite.scenario_names]
    assert seen == (names + names)[: len(seen)]
    assert [n for n, _ in suite_scenarios("heldout")] == names
    assert suite_scenarios(None) == [(NOMINAL, ())]
    with pytest.raises(ValueError, match="no scenarios"):
        suite_scenarios(None, include_nominal=False)


def _row(policy, scenario, mach, success, lost, settle, err, ret):
    return {
        "policy": policy,
        "scenario": scenario,
        "mach": mach,
        "success": success,
        "lost_control": lost,
        "settling_time_s": settle,
        "overshoot_pct": 10.0 * mach,
        "int_alpha_err_deg_s": err,
        "int_beta_err_deg_s": 0.0,
        "int_sigma_err_deg_s": 0.0,
        "int_eta_s": 1.0,
        "int_gimbal_deg_s": 2.0,
        "return": ret,
    }


def test_summarize_aggregates_per_policy_scenario_and_mach():
    rows = [
        _row("a", "f", 5.0, True, False, 2.0, 1.0, -3.0),
        _row("a", "f", 10.0, False, True, math.inf, 3.0, -300.0),
        _row("a", "f", 10.0, True, False, 4.0, 2.0, -5.0),
        _row("b", "f", 5.0, True, False, 1.0, 0.5, -1.0),
    ]
    per_fault = {(r["policy"], r["scenario"]): r for r in ev.summarize(rows, by_mach=False)}
    a = per_fault[("a", "f")]
    assert a["n"] == 3 and a["loss_of_control"] == 1
    assert a["success_rate"] == pytest.approx(2 / 3)
    assert a["settling_time_s"] == 4.0  # median of 2, 4, inf
    assert a["int_alpha_err_deg_s"] == pytest.approx(2.0)
    assert a["overshoot_pct"] == pytest.approx(250.0 / 3)
    per_mach = {(r["policy"], r["mach"]): r for r in ev.summarize(rows, by_mach=True)}
    assert per_mach[("a", 10.0)]["n"] == 2
    assert per_mach[("a", 10.0)]["settling_time_s"] == math.inf
    assert per_mach[("b", 5.0)]["mean_return"] == -1.0
    md = ev.markdown_table(ev.summarize(rows, by_mach=False), ev.SUMMARY_COLUMNS)
    assert md.count("\n") == 2 + 2 and "inf" not in md.splitlines()[2]


def test_zero_residual_flies_exactly_the_base_controller():
    import gymnasium as gym
    import numpy as np

    from baselines.policies import IndiPolicy
    from train.envs import ResidualAction

    ref = gym.make(ENV, mach=15.0)
    pol = IndiPolicy.from_env(ref)
    obs, _ = ref.reset(seed=3)
    res = ResidualAction(gym.make(ENV, mach=15.0), base="indi", scale=0.5)
    assert res.observation_space.shape == (ref.observation_space.shape[0] + 3,)
    aug, _ = res.reset(seed=3)
    start = True
    for _ in range(60):
        a, _ = pol.predict(obs, episode_start=np.array([start]))
        start = False
        np.testing.assert_array_equal(aug[:-3], obs)
        np.testing.assert_allclose(aug[-3:], a, rtol=0, atol=0)
        obs, r_ref, *_ = ref.step(a)
        aug, r_res, *_ = res.step(np.zeros(3, np.float32))
        assert r_res == r_ref
    # the residual's own cost: only the training reward pays it, in proportion to a^2
    pen = ResidualAction(gym.make(ENV, mach=15.0), base="indi", scale=0.5, penalty=0.2)
    plain = ResidualAction(gym.make(ENV, mach=15.0), base="indi", scale=0.5)
    pen.reset(seed=3)
    plain.reset(seed=3)
    for a in (np.zeros(3), np.full(3, 0.5), np.array([1.0, -2.0, 0.0])):
        _, r_pen, *_, info = pen.step(a.astype(np.float32))
        _, r_plain, *_ = plain.step(a.astype(np.float32))
        cost = 0.2 * np.mean(np.clip(a, -1, 1) ** 2)
        assert r_pen == pytest.approx(r_plain - cost, abs=1e-12)
        assert info.get("residual_cost", 0.0) == pytest.approx(cost)
    with pytest.raises(ValueError, match="penalty"):
        ResidualAction(gym.make(ENV, mach=15.0), penalty=-0.1)
    with pytest.raises(ValueError, match="scale"):
        ResidualAction(gym.make(ENV, mach=15.0), scale=0.0)
    with pytest.raises(ValueError, match="base"):
        ResidualAction(gym.make(ENV, mach=15.0), base="pid")
    gim = ResidualAction(gym.make(ENV, mach=15.0, action_mode="gimbal"))
    assert gim.observation_space.shape == (gim.env.observation_space.shape[0] + 7,)
    aug, _ = gim.reset(seed=0)
    assert gim.observation_space.contains(aug)


def test_validation_suite_loads_and_differs_from_heldout_and_training():
    from spaceplane_env.faults import load_suite

    val, held, trn = load_suite("validation"), load_suite("heldout"), load_suite("training")
    assert val.name == "validation" and len(val) == 8
    # Same kinds of fault as the held-out suite, so validation predicts it ...
    kinds = {f.type for sc in held.scenarios for f in sc}
    assert {f.type for sc in val.scenarios for f in sc} == kinds
    # ... but no scenario of either other suite, under any name.
    for other in (held, trn):
        assert not set(val.scenarios) & set(other.scenarios), other.name
        assert not set(val.scenario_names) & set(other.scenario_names), other.name


@pytest.mark.parametrize("path", sorted(CONFIGS.glob("*.yaml")), ids=lambda p: p.stem)
def test_checkpoint_selection_suite_is_not_heldout(path):
    # each env version selects on its own validation suite, never a held-out one
    for env_id in yaml.safe_load(path.read_text()):
        meta, _ = C.split_hyperparams(C.load_hyperparams(path, env_id))
        want = "v1_validation" if env_id.endswith("-v1") else "validation"
        assert meta["eval_faults"] == want, (path.name, env_id)
        C.check_eval_suite(meta["eval_faults"])
    assert C.META_DEFAULTS["eval_faults"] not in C.HELDOUT_SUITES


def test_heldout_is_refused_for_checkpoint_selection(tmp_path):
    from train import train as tr

    heldout = Path(__file__).resolve().parents[1] / "configs" / "faults" / "heldout.yaml"
    copy = tmp_path / "renamed.yaml"
    data = yaml.safe_load(heldout.read_text())
    data["name"] = "renamed"
    copy.write_text(yaml.safe_dump(data))
    for suite in ("heldout", str(heldout), str(copy)):
        with pytest.raises(ValueError, match="held-out suite"):
            C.check_eval_suite(suite)
    C.check_eval_suite(None)
    C.check_eval_suite("none")
    # train.train refuses before building an env or writing anything.
    with pytest.raises(ValueError, match="eval_faults='heldout'"):
        tr.train(
            "ppo",
            ENV,
            CONFIGS / "ppo.yaml",
            out=tmp_path / "run",
            overrides={"eval_faults": "heldout"},
            progress=False,
        )
    assert not (tmp_path / "run").exists()


def test_envelope_shaping_pays_for_threshold_violations_only_after_its_start():
    """EnvelopeShaping: nothing before ``after_s``; afterwards ``weight`` per violated threshold
    (commanded axis outside its band, each other axis beyond the off-axis limit)."""
    import gymnasium as gym
    import numpy as np

    from spaceplane_env.envs.layout import O_ERR
    from train.envs import EnvelopeShaping

    shaped = EnvelopeShaping(gym.make(ENV, mach=15.0), weight=0.3, after_s=0.2)
    plain = gym.make(ENV, mach=15.0)
    obs, _ = shaped.reset(seed=0)
    plain.reset(seed=0)
    assert shaped._axis == 0  # the default task steps alpha
    a = np.zeros(3, np.float32)  # hold the trim: alpha stays 1 deg from its command
    for k in range(1, 9):
        obs, r, *_, info = shaped.step(a)
        _, r0, *_ = plain.step(a)
        err = np.abs(obs[O_ERR : O_ERR + 3])
        n = (err[0] > shaped._band) + np.sum(err[1:] > np.deg2rad(0.4))
        expect = r0 - (0.3 * n if k >= 5 else 0.0)
        assert r == pytest.approx(expect, abs=1e-12)
        assert (info.get("envelope_cost", 0.0) > 0) == (k >= 5 and n > 0)
    with pytest.raises(ValueError, match="shaping weight"):
        EnvelopeShaping(gym.make(ENV, mach=15.0), weight=-1.0)


def test_training_scripts_report_bad_input_in_one_line(capsys):
    """Bad arguments to the training CLIs: exit status 2 and one line, no traceback."""
    from train import evaluate as ev
    from train import train as tr
    from train._cli import run

    cases = [
        (
            lambda: ev.main(["--policies", "indi:bogus", "--no-progress"]),
            "python -m train.evaluate",
        ),
        (lambda: ev.main(["--mach", "99", "--no-progress"]), "python -m train.evaluate"),
        (
            lambda: tr.main(["--algo", "ppo", "--config", "/nonexistent.yaml"]),
            "python -m train.train",
        ),
        (
            lambda: tr.main(["--algo", "ppo", "--set", "bogus=1", "--total-timesteps", "64"]),
            "python -m train.train",
        ),
    ]
    for call, prog in cases:
        assert run(call, prog) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"{prog}: error: ") and err.count("\n") == 1, err
