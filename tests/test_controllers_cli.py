"""API conformance of ``spaceplane evaluate`` and ``spaceplane campaign``."""

import json

import pytest

from baselines.campaign import CAMPAIGNS, campaign_specs, run_campaign, write_outputs
from spaceplane_env.cli import main
from spaceplane_env.cli.evaluate import parse_command


def test_evaluate_json_has_the_promised_keys(capsys):
    rc = main(
        [
            "evaluate",
            "--controller",
            "indi",
            "--mach",
            "15",
            "--command",
            "alpha=1",
            "--fault",
            "engine-out:2",
            "--json",
        ]
    )
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    for key in (
        "settling_time",
        "overshoot",
        "rise_time",
        "success",
        "lost_control",
        "int_alpha_err_deg_s",
        "int_eta_y_s",
    ):
        assert key in out
    assert isinstance(out["success"], bool) and isinstance(out["lost_control"], bool)
    assert out["faults"] == ["engine-out:2"] and not out["lost_control"]


def test_evaluate_stuck_roll_tvc(capsys):
    rc = main(
        [
            "evaluate",
            "--controller",
            "ndi-tss",
            "--command",
            "sigma=1",
            "--fault",
            "stuck:2:4:4",
            "--allocation",
            "roll-tvc",
            "--fault-aware",
            "--json",
            "--duration",
            "6",
        ]
    )
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert out["allocation"] == "roll-tvc" and out["fault_aware"] is True
    assert out["shutdown"] == []  # engine 2's moment is held by the others


@pytest.mark.parametrize("extra, shutdown, lost", [([], [3], False), (["--no-shutdown"], [], True)])
def test_evaluate_stuck_engine_3_shutdown(extra, shutdown, lost, capsys):
    """Engine 3 stuck at (4, 4) deg at M15 cannot be held by the other actuators: fault-aware,
    it is shut down and the vehicle stays under control; held, control is lost."""
    argv = ["evaluate", "--mach", "15", "--command", "beta=1", "--fault", "stuck:3:4:4"]
    argv += ["--allocation", "roll-tvc", "--fault-aware", "--json", *extra]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["shutdown"] == shutdown and out["lost_control"] is lost


@pytest.mark.parametrize(
    "argv, match",
    [
        (["--command", "gamma=1"], "command"),
        (["--command", "alpha=0"], "command"),
        (["--mach", "25"], "mach"),
        (["--fault", "engine-out:4"], "engine"),
        (["--fault", "stuck:1:4"], "fault"),
    ],
)
def test_evaluate_bad_arguments(argv, match, capsys):
    assert main(["evaluate", *argv]) == 2
    assert match in capsys.readouterr().err


def test_parse_command():
    assert parse_command("beta=-2.5") == ("beta", -2.5)


def test_campaign_specs_and_outputs(tmp_path):
    for name in CAMPAIGNS:
        specs = campaign_specs(name, runs=3)
        assert specs and all(s["mach"] >= 5 for s in specs)
    assert len(campaign_specs("thrust-mc", runs=7)) == 14
    assert len(campaign_specs("nominal")) == 2 * 3 * 16
    with pytest.raises(ValueError, match="campaign"):
        campaign_specs("everything")
    specs = campaign_specs("engine-out")[:2]
    rows = run_campaign(specs, workers=1, progress=False)
    assert [r["case"] for r in rows] == [s["case"] for s in specs]
    paths = write_outputs("engine-out", rows, tmp_path)
    assert (tmp_path / "engine-out.csv").exists() and any(p.suffix == ".png" for p in paths)
    text = (tmp_path / "engine-out.csv").read_text().splitlines()
    assert len(text) == 3 and "settling_time" in text[0]
