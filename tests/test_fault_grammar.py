"""One fault vocabulary: every spelling of the text grammar means one FaultSpec, and every
command that takes faults (``spaceplane evaluate``, ``replay``, ``campaign``, ``python -m
train.evaluate``) accepts every spelling; ``evaluate`` and ``replay`` fly the same episode."""

from __future__ import annotations

import json

import pytest

from spaceplane_env.cli import main
from spaceplane_env.faults import FAULT_FORMS, parse_fault, parse_fault_text

# (spellings that must mean the same fault, the spec dict they mean)
SPELLINGS = [
    (("out:2", "engine-out:2", "engine_out:2", "OUT:2"), {"type": "engine_out", "engine": 2}),
    (
        (
            "stuck:1:3:-2",
            "stuck_nozzle:1:3:-2",
            '{"type": "stuck_nozzle", "engine": 1, "eps_deg": 3, "psi_deg": -2}',
        ),
        {"type": "stuck_nozzle", "engine": 1, "eps_deg": 3.0, "psi_deg": -2.0},
    ),
    (("thrust:0.8", "thrust_deviation:0.8"), {"type": "thrust_deviation", "scale": 0.8}),
    (
        ("thrust:1.1:3", "thrust_deviation:1.1:3"),
        {"type": "thrust_deviation", "scale": 1.1, "engine": 3},
    ),
    (
        ("fluct:0.2:1", "fluctuation:0.2:1", "thrust_fluctuation:0.2:1"),
        {"type": "thrust_fluctuation", "amplitude": 0.2, "period_s": 1.0},
    ),
    (
        ("fluct:0.1:10:2", "fluctuation:0.1:10:2"),
        {"type": "thrust_fluctuation", "amplitude": 0.1, "period_s": 10.0, "engines": [2]},
    ),
    (
        ("gimbal:20:0.05", "gimbal_dynamics:20:0.05"),
        {"type": "gimbal_dynamics", "rate_limit_dps": 20.0, "lag_s": 0.05},
    ),
    (
        ("noise:rates:0.01", "sensor_noise:rates:0.01"),
        {"type": "sensor_noise", "signal": "rates", "std": 0.01},
    ),
    (
        ("bias:angular_acceleration:0,0.1,0", "sensor_bias:angular_acceleration:0,0.1,0"),
        {"type": "sensor_bias", "signal": "angular_acceleration", "bias": [0.0, 0.1, 0.0]},
    ),
    (
        ("delay:rates:0.04", "sensor_delay:rates:0.04"),
        {"type": "sensor_delay", "signal": "rates", "delay_s": 0.04},
    ),
    (("out:3@0.2", "engine-out:3@0.2"), {"type": "engine_out", "engine": 3, "onset_s": 0.2}),
]
ALL_SPELLINGS = [s for group, _ in SPELLINGS for s in group]


@pytest.mark.parametrize(("group", "spec"), SPELLINGS)
def test_every_spelling_of_a_fault_is_one_spec(group, spec):
    parsed = {parse_fault(s) for s in group}
    assert parsed == {parse_fault(spec)}
    for s in group:
        if not s.startswith("{"):
            assert parse_fault_text(s) == {
                **spec,
                **({"engines": spec["engines"]} if "engines" in spec else {}),
            }


def test_every_kind_of_fault_has_a_text_form():
    kinds = {parse_fault(s).type for s in ALL_SPELLINGS}
    from spaceplane_env.faults import FAULT_TYPES

    assert kinds == set(FAULT_TYPES)
    assert len(FAULT_FORMS) == len(FAULT_TYPES)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("stuck:1:4", "stuck:ENGINE:EPS_DEG:PSI_DEG"),
        ("out:4", "engine"),
        ("stuck:1:9:0", "gimbal limit"),
        ("thrust:3", "scale"),
        ("noise:gps:1", "SIGNAL"),
        ("melt:1", "unknown fault"),
        ("out:1@-1", "onset_s"),
    ],
)
def test_a_bad_spelling_names_what_is_wrong(text, match):
    with pytest.raises(ValueError, match=match):
        parse_fault(text)


def _json(capsys):
    out = capsys.readouterr().out
    return json.loads(out[out.index("{") :])


@pytest.mark.parametrize("spelling", ALL_SPELLINGS)
def test_evaluate_and_replay_take_every_spelling(spelling, capsys):
    base = ["--mach", "15", "--fault", spelling, "--duration", "0.4", "--json"]
    assert main(["evaluate", *base]) == 0, capsys.readouterr().err
    assert _json(capsys)["faults"] == [spelling]
    assert main(["replay", *base]) == 0, capsys.readouterr().err
    assert _json(capsys)["steps"] == 10


def test_train_evaluate_and_campaign_take_every_spelling(tmp_path, capsys):
    from train.evaluate import main as train_evaluate

    # one scenario of every spelling at once (stacked thrust deviations stay within [0, 2])
    faults = [a for s in ALL_SPELLINGS for a in ("--fault", s)]
    argv = ["--policies", "indi", "--suite", "none", "--no-nominal", "--mach", "15"]
    assert train_evaluate([*argv, *faults, "--out", str(tmp_path), "--no-progress"]) == 0
    assert "lost_control" in (tmp_path / "episodes.csv").read_text().splitlines()[0]
    # the campaigns' plant-level runner measures the rates exactly: their sensor faults are
    # refused with the reason; every other spelling is flown
    plant_level = [s for s in ALL_SPELLINGS if ":rates:" not in s and "rates" not in s]
    faults = [a for s in plant_level for a in ("--fault", s)]
    argv = ["campaign", "noise", *faults, "--workers", "1", "--quiet", "--out", str(tmp_path)]
    assert main(argv) == 0, capsys.readouterr().err
    assert "noise: 4 runs" in capsys.readouterr().out
    assert (
        main(
            [
                "campaign",
                "noise",
                "--fault",
                "noise:rates:0.1",
                "--workers",
                "1",
                "--quiet",
                "--out",
                str(tmp_path),
            ]
        )
        == 2
    )
    assert "measures angles and rates exactly" in capsys.readouterr().err


@pytest.mark.parametrize(
    "extra",
    [
        ["--controller", "indi", "--fault", "out:2"],
        [
            "--controller",
            "ndi-tss",
            "--task",
            "sigma=1",
            "--fault",
            "stuck:3:4:4",
            "--allocation",
            "roll-tvc",
            "--fault-aware",
        ],
        [
            "--controller",
            "lqr",
            "--task",
            "beta=-2",
            "--fault",
            "thrust:0.9:1@1.0",
            "--noise",
            "0.5",
            "--seed",
            "3",
        ],
    ],
)
def test_evaluate_and_replay_report_the_same_metrics(extra, capsys):
    argv = ["--mach", "12.5", "--duration", "4", "--json", *extra]
    assert main(["evaluate", *argv]) == 0
    ev = _json(capsys)
    assert main(["replay", *argv]) == 0
    rp = _json(capsys)["metrics"]
    metrics = {k: v for k, v in ev.items() if k in rp}
    assert len(metrics) >= 15 and metrics == rp
