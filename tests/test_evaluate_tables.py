"""train.evaluate's per-class table: scenario classes, rates over seeds, errors."""

from __future__ import annotations

import pytest

pytest.importorskip("stable_baselines3")

from train.evaluate import class_matrix, scenario_class  # noqa: E402


@pytest.mark.parametrize(
    ("name", "cls"),
    [
        ("stuck_any_003", "stuck_any"),
        ("engine_2_stuck_4_-4@2", "stuck_corner@2"),
        ("engine_3_stuck_-4_-4@2.5", "stuck_corner@2.5"),
        ("engine_1_out@3", "engine_out@3"),
        ("thrust_one_engine_+20pct_001", "thrust_one_engine_+20pct"),
        ("nominal", "nominal"),
    ],
)
def test_scenario_class(name, cls):
    assert scenario_class(name) == cls


def _row(policy, scenario, success, lost=False):
    return {"policy": policy, "scenario": scenario, "success": success, "lost_control": lost}


def test_class_matrix_rates_groups_and_losses():
    rows = [
        _row("a", "nominal", True),
        _row("a", "stuck_any_000", True),
        _row("a", "stuck_any_001", False, lost=True),
        _row("b", "nominal", True),
        _row("b", "stuck_any_000", True),
        _row("b", "stuck_any_001", True),
    ]
    md = class_matrix(rows, {"g": ["a", "b"]})
    lines = {line.split(" | ")[0].strip("| "): line for line in md.splitlines()}
    assert lines["stuck_any"] == "| stuck_any | 2 | 0.50 | 1.00 | 0.75 [0.50, 1.00] |"
    # the fault row leaves the nominal case out
    assert lines["**faults**"] == "| **faults** | 2 | 0.50 | 1.00 | 0.75 [0.50, 1.00] |"
    assert lines["losses of control"] == "| losses of control | | 1 | 0 | 0.5 [0, 1] |"
    with pytest.raises(ValueError, match="not evaluated"):
        class_matrix(rows, {"g": ["a", "c"]})


def test_tabulating_an_earlier_run_gives_its_tables(tmp_path):
    """--tabulate reads an episodes.csv back with its types and writes the same tables."""
    from train.evaluate import EPISODE_COLUMNS, evaluate, read_episodes

    base = {c: 0.5 for c in EPISODE_COLUMNS}
    rows = []
    for pol, ok in (("a", True), ("b", False)):
        for sc in ("nominal", "stuck_any_000"):
            rows.append(
                {**base, "policy": pol, "scenario": sc, "mach": 10.0, "seed": 0, "steps": 250,
                 "success": ok or sc == "nominal", "lost_control": not ok and sc != "nominal"}
            )  # fmt: skip
    first = evaluate([], out=tmp_path / "one", episodes=rows, groups={"g": ["a", "b"]})
    back = read_episodes(first["episodes"])
    assert back == rows
    again = evaluate([], out=tmp_path / "two", episodes=back, groups={"g": ["a", "b"]})
    assert again["markdown"].read_text() == first["markdown"].read_text()
    assert "| stuck_any | 1 | 1.00 | 0.00 | 0.50 [0.00, 1.00] |" in first["markdown"].read_text()
    with pytest.raises(ValueError, match="no episodes file"):
        read_episodes(tmp_path / "none.csv")
