"""``spaceplane replay``: fault shorthand parsing and the command-line surface."""

from __future__ import annotations

import argparse

import pytest

from spaceplane_env.cli.replay import register
from spaceplane_env.faults import parse_fault_text


@pytest.mark.parametrize(
    "text, spec",
    [
        ("stuck:1:4:4", {"type": "stuck_nozzle", "engine": 1, "eps_deg": 4.0, "psi_deg": 4.0}),
        ("out:2@1.5", {"type": "engine_out", "engine": 2, "onset_s": 1.5}),
        ("engine_out:3", {"type": "engine_out", "engine": 3}),
        ("thrust:0.8", {"type": "thrust_deviation", "scale": 0.8}),
        ("thrust:0.5:2", {"type": "thrust_deviation", "scale": 0.5, "engine": 2}),
        ("fluct:0.2:1", {"type": "thrust_fluctuation", "amplitude": 0.2, "period_s": 1.0}),
        ("gimbal:20:0.05", {"type": "gimbal_dynamics", "rate_limit_dps": 20.0, "lag_s": 0.05}),
        (
            "noise:angular_acceleration:1",
            {"type": "sensor_noise", "signal": "angular_acceleration", "std": 1.0},
        ),
        ("bias:rates:0,0.1,0", {"type": "sensor_bias", "signal": "rates", "bias": [0, 0.1, 0]}),
        ("delay:rates:0.04", {"type": "sensor_delay", "signal": "rates", "delay_s": 0.04}),
        ('{"type": "engine_out", "engine": 1}', {"type": "engine_out", "engine": 1}),
    ],
)
def test_fault_shorthand(text, spec):
    assert parse_fault_text(text) == spec


@pytest.mark.parametrize(
    "text, match",
    [
        ("stuck:1:4", "stuck:ENGINE:EPS_DEG:PSI_DEG"),
        ("out:x", "engine must be a number"),
        ("out:1.5", "integer"),
        ("stuck:1:nan:4", "finite"),
        ("noise:gps:1", "SIGNAL"),
        ("bias:rates:1,2", "3 comma-separated"),
        ("melt:1", "unknown fault"),
        ("{not json", "invalid JSON"),
        ("out:1@soon", "onset"),
    ],
)
def test_fault_shorthand_errors(text, match):
    with pytest.raises(ValueError, match=match):
        parse_fault_text(text)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="spaceplane")
    register(parser.add_subparsers(dest="command"))
    return parser


def test_replay_arguments():
    args = _parser().parse_args(
        [
            "replay",
            "--controller",
            "indi",
            "--mach",
            "15",
            "--fault",
            "stuck:1:4:4",
            "--fault",
            "out:2",
            "--rrd",
            "out.rrd",
            "--duration",
            "30",
        ]
    )
    assert args.controller == "indi" and args.mach == 15.0 and args.rrd == "out.rrd"
    assert args.fault == ["stuck:1:4:4", "out:2"] and args.duration == 30.0
    with pytest.raises(SystemExit):
        _parser().parse_args(["replay", "--controller", "indi", "--model", "m.zip"])
