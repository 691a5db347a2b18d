"""The command line is complete and consistent (issue 9): every sub-command has --help, bad
input exits 2 with one line naming the problem, and the main job of the README runs."""

from __future__ import annotations

import json

import pytest

from spaceplane_env.cli import build_parser, main

COMMANDS = ("engine", "evaluate", "campaign", "replay", "propulsion", "bench", "demo", "warm-up")


def test_every_documented_command_is_registered():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "subcommand")
    assert set(COMMANDS) <= set(sub.choices)


@pytest.mark.parametrize("command", COMMANDS)
def test_help_of_each_command(command, capsys):
    with pytest.raises(SystemExit) as exc:
        main([command, "--help"])
    assert exc.value.code == 0
    assert "usage: spaceplane " + command in capsys.readouterr().out


def test_warm_up_prints_a_line_per_step(capsys):
    assert main(["warm-up"]) == 0
    out = capsys.readouterr().out
    assert "warm-up 1/3: plant, trim and the env step (rigid) ..." in out
    assert "warm-up 3/3: the vector env step on the plant's threads (rigid, 64 sub-envs)" in out
    assert "warm-up done in" in out


def test_warm_up_names_a_bad_jobs_count(capsys):
    assert main(["warm-up", "--all", "--jobs", "0"]) == 2
    assert "--jobs must be >= 1, got 0" in capsys.readouterr().err


def test_error_line_names_the_sub_command(capsys):
    """``evaluate`` has its own --command option; the error line still names the sub-command."""
    assert main(["evaluate", "--command", "alpha=1", "--mach", "25"]) == 2
    assert capsys.readouterr().err.startswith("spaceplane evaluate: error: mach must be in [5, 20]")
    assert main(["evaluate", "--noise", "-1"]) == 2
    assert "noise must be >= 0 deg/s^2" in capsys.readouterr().err
    assert main(["evaluate", "--fault", "stuck:1:5:0"]) == 2
    assert "within the gimbal limit +-4 deg, got 5 deg" in capsys.readouterr().err


def test_bench_rejects_unknown_benchmark(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["bench", "nonexistent"])
    assert exc.value.code == 2
    assert "invalid choice" in capsys.readouterr().err


def test_bench_all_takes_no_script_arguments(capsys):
    assert main(["bench", "all", "--", "--steps", "5"]) == 2
    assert "only accepted with one benchmark" in capsys.readouterr().err


def test_demo_runs_the_main_job(tmp_path, capsys):
    """The README's first command: INDI at M15 with engine 2 out, metrics and a recording."""
    assert main(["demo", "--out", str(tmp_path), "--json"]) == 0
    out = capsys.readouterr().out
    summary = json.loads(out[out.index("{") :])
    assert summary["faults"] and summary["metrics"]["lost_control"] is False
    assert summary["metrics"]["settling_time"] < 5.0
    assert (tmp_path / "demo_indi_m15_engine2_out.rrd").stat().st_size > 0
    assert (tmp_path / "demo_indi_m15_engine2_out.png").stat().st_size > 0


@pytest.mark.parametrize(
    ("evaluate_form", "replay_form"),
    [("engine-out:2", "out:2"), ("fluctuation:0.2:10", "fluct:0.2:10")],
)
def test_replay_accepts_the_evaluate_fault_spelling(evaluate_form, replay_form):
    from spaceplane_env.faults import parse_fault_text

    assert parse_fault_text(evaluate_form) == parse_fault_text(replay_form)


def test_missing_or_malformed_files_are_one_line_errors(tmp_path, capsys):
    """A config file that does not exist or is not YAML: exit 2 and one line, no traceback."""
    assert main(["engine", "--config", str(tmp_path / "nope.yaml")]) == 2
    assert "No such file or directory" in capsys.readouterr().err
    bad = tmp_path / "bad.yaml"
    bad.write_text("a: [1, 2\nb: `x`\n")
    assert main(["engine", "--config", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("spaceplane engine: error: not valid YAML") and err.count("\n") == 1


def test_unknown_option_names_the_sub_command(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["evaluate", "--bogus"])
    assert exc.value.code == 2
    assert "spaceplane evaluate: error: unrecognized arguments: --bogus" in capsys.readouterr().err
