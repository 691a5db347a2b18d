"""Engine and ThrustTable: construction, validation, table against direct evaluation."""

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from spaceplane_env.cli import main
from spaceplane_env.propulsion import (
    G0,
    Engine,
    rocket_performance,
    thrust_table_eval,
    thrust_table_from_yaml,
)
from spaceplane_env.propulsion.engine import CARD_SUFFIX, card_path

CONFIG = Path(__file__).resolve().parents[1] / "configs" / "engine_fssc12.yaml"


@pytest.fixture(scope="module")
def engine():
    return Engine.from_yaml(CONFIG)


@pytest.fixture(scope="module")
def table(engine):
    return thrust_table_from_yaml(CONFIG, engine)


def test_config_holds_table_2_2_inputs(engine):
    assert (engine.fuel, engine.oxidizer, engine.of, engine.pc, engine.area_ratio) == (
        "LH2", "LOX", 7.2, 244.5e5, 275.0,
    )  # fmt: skip
    assert engine.exit_area == pytest.approx(np.pi / 4 * 2.380**2, rel=1e-4)


def test_engine_throat_or_exit_area_equivalent():
    a = Engine("CH4", of=3.2, pc=1e7, area_ratio=70.0, exit_area=0.7)
    b = Engine("CH4", of=3.2, pc=1e7, area_ratio=70.0, throat_area=0.01)
    assert a.throat_area == pytest.approx(0.01) and b.exit_area == pytest.approx(0.7)
    assert a.thrust(5e4) == pytest.approx(b.thrust(5e4), rel=1e-12)


def test_mass_flow_scales_with_pc_and_thrust_is_linear_in_pa(engine):
    perf = rocket_performance("LH2", of=7.2, pc=244.5e5, area_ratio=275.0)
    assert engine.mass_flow() == pytest.approx(244.5e5 * engine.throat_area / perf.cstar, rel=1e-12)
    # c* barely depends on pc, so mdot is nearly proportional to pc.
    assert engine.mass_flow(0.8) / engine.mass_flow() == pytest.approx(0.8, rel=5e-3)
    f0, f1, f2 = engine.thrust(np.array([0.0, 1e4, 2e4]))
    assert f0 - f1 == pytest.approx(1e4 * engine.exit_area, rel=1e-12)
    assert f1 - f2 == pytest.approx(1e4 * engine.exit_area, rel=1e-12)
    assert engine.isp(0.0) == pytest.approx(perf.isp_vac / G0, rel=1e-12)


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"fuel": "kerosene"}, "fuel must be one of"),
        ({"of": 0.0}, "of must be a finite number > 0"),
        ({"of": 99.0}, "of must satisfy"),
        ({"pc": float("nan")}, "pc must be a finite number > 0"),
        ({"area_ratio": 1.0}, "area_ratio must satisfy 1 < area_ratio"),
        ({"exit_area": None}, "give exit_area or throat_area"),
        ({"exit_area": -1.0}, "exit_area must be a finite number > 0"),
        ({"throat_area": 1.0}, "inconsistent"),
    ],
)
def test_engine_validation(kwargs, match):
    args = {"fuel": "LH2", "of": 6.0, "pc": 1e7, "area_ratio": 50.0, "exit_area": 1.0}
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        Engine(**args)


def test_engine_thrust_rejects_bad_ambient(engine):
    with pytest.raises(ValueError, match="pa must be finite and >= 0"):
        engine.thrust(-5.0)
    with pytest.raises(ValueError, match="pc > pa"):
        engine.thrust(3e7)
    with pytest.raises(ValueError, match="pc_scale must be finite and > 0"):
        engine.mass_flow(pc_scale=0.0)


def test_from_yaml_rejects_string_floats(tmp_path):
    p = tmp_path / "e.yaml"
    p.write_text("engine:\n  fuel: LH2\n  of: 6.0\n  pc_pa: 1e7\n  area_ratio: 50.0\n"
                 "  exit_area_m2: 1.0\n")  # fmt: skip
    with pytest.raises(ValueError, match="pc_pa must be a number"):
        Engine.from_yaml(p)
    p.write_text("engine:\n  fuel: LH2\n  of: 6.0\n  pc_pa: 1.0e+7\n  area_ratio: 50.0\n")
    with pytest.raises(ValueError, match="give exit_area or throat_area"):
        Engine.from_yaml(p)


def test_thrust_table_matches_direct_evaluation(engine, table):
    rng = np.random.default_rng(7)
    n = 300
    s = rng.uniform(table.pc_scale_grid[0], table.pc_scale_grid[-1], n)
    of = rng.uniform(table.of_grid[0], table.of_grid[-1], n)
    pa = rng.uniform(0.0, 3e4, n)
    direct_f = engine.thrust(pa, s, of)
    direct_m = engine.mass_flow(s, of)
    fvac = engine.vacuum_thrust(s, of)
    # Interpolation error relative to the vacuum thrust (the pa term is exact): 2e-6 over
    # most of the grid, 3e-5 at its rich end near stoichiometric O/F (7.94), where the exit
    # composition changes sharply.
    err = np.abs(table.thrust(pa, s, of) - direct_f) / fvac
    assert err.max() <= 3e-5
    assert err[of < 7.7].max() <= 2e-6
    np.testing.assert_allclose(table.mass_flow(s, of), direct_m, rtol=1e-5)
    np.testing.assert_allclose(table.isp(pa, s, of), direct_f / (direct_m * G0), rtol=2e-5)
    # At the grid nodes the table is exact.
    i, j = 3, 5
    assert table.thrust(0.0, table.pc_scale_grid[i], table.of_grid[j]) == pytest.approx(
        table.vacuum_thrust_table[i, j], rel=1e-14
    )


def test_compiled_evaluator_equals_table_methods(table):
    params, fvac, mdot = table.arrays()
    assert fvac.ndim == 1 and fvac.size == table.pc_scale_grid.size * table.of_grid.size
    for pa, s, of in [(0.0, 1.0, 7.2), (12111.0, 0.73, 6.5), (5e3, 1.1, 7.9)]:
        f, m = thrust_table_eval(params, fvac, mdot, pa, s, of)
        assert f == pytest.approx(table.thrust(pa, s, of), rel=1e-14)
        assert m == pytest.approx(table.mass_flow(s, of), rel=1e-14)
    # Outside the grid the compiled evaluator clamps; the Python methods refuse.
    f_hi, _ = thrust_table_eval(params, fvac, mdot, 0.0, 2.0, 7.2)
    assert f_hi == pytest.approx(table.thrust(0.0, table.pc_scale_grid[-1], 7.2), rel=1e-14)
    with pytest.raises(ValueError, match="pc_scale must be within the table range"):
        table.thrust(0.0, 2.0, 7.2)
    with pytest.raises(ValueError, match="pa must be within the table range"):
        table.thrust(-1.0, 1.0, 7.2)


def test_cli_engine_json(capsys):
    argv = ["engine", "--fuel", "LH2", "--of", "7.2", "--pc", "244.5e5", "--area-ratio", "275",
            "--exit-area", "4.4488", "--pa", "12111", "--json"]  # fmt: skip
    assert main(argv) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 1
    d = json.loads(out[0])
    for key in ("tc", "cstar", "isp_vac", "isp", "exit_mach", "pe", "exit_velocity",
                "thrust_coefficient", "mole_fractions", "mass_flow", "thrust"):  # fmt: skip
        assert key in d, key
    assert d["mass_flow"] == pytest.approx(176.79, rel=1e-3)
    assert d["thrust"] == pytest.approx(776.3e3, rel=1e-3)
    assert d["isp"] / G0 == pytest.approx(447.77, rel=1e-3)


def test_cli_engine_config_table_and_errors(capsys):
    assert main(["engine", "--config", str(CONFIG), "--pa", "12111"]) == 0
    out = capsys.readouterr().out
    assert "thrust" in out and "776.31" in out
    assert main(["engine", "--fuel", "LH2", "--of", "0", "--pc", "1e7", "--area-ratio", "50"]) == 2
    assert "of must be > 0" in capsys.readouterr().err
    assert main(["engine", "--of", "6"]) == 2
    assert "give --config or --fuel" in capsys.readouterr().err


def test_thrust_names_pc_scale_and_warns_where_the_nozzle_gives_no_thrust(engine):
    with pytest.raises(ValueError, match="pc_scale must be finite and > 0"):
        engine.thrust(0.0, pc_scale=0.0)
    with pytest.warns(RuntimeWarning, match="gives no thrust"):
        assert engine.thrust(2.0e7) < 0.0


# The performance card: the nominal vacuum performance stored beside an engine YAML, so that
# building an env does not compile the equilibrium solver.
CONFIGS = CONFIG.parent


@pytest.mark.parametrize("card", sorted(CONFIGS.glob("*" + CARD_SUFFIX)), ids=lambda p: p.name)
def test_shipped_cards_equal_a_fresh_computation_bit_for_bit(card):
    yaml_path = card.with_name(card.name[: -len(CARD_SUFFIX)] + ".yaml")
    assert yaml_path.is_file(), f"{card.name} has no engine YAML beside it"
    stored = json.loads(card.read_text())
    fresh = Engine.from_yaml(yaml_path).card()
    assert stored["inputs"] == fresh["inputs"]
    assert stored["performance"] == fresh["performance"]  # exact floats (JSON round-trips them)


def _uncarded(e: Engine) -> Engine:
    """The same engine built without its card (nothing cached)."""
    return Engine(e.fuel, e.oxidizer, e.of, e.pc, e.area_ratio, exit_area=e.exit_area)


def test_the_card_changes_no_bit_of_thrust_or_mass_flow():
    with_card = Engine.from_yaml(CONFIG)
    assert card_path(CONFIG).is_file() and with_card._cache, "the shipped card was not read"
    fresh = _uncarded(with_card)
    for pa in (0.0, 1234.5, 12111.0, 40000.0):
        assert with_card.thrust(pa) == fresh.thrust(pa)
    assert with_card.mass_flow() == fresh.mass_flow()
    assert with_card.vacuum_thrust() == fresh.vacuum_thrust()


def test_a_card_from_other_inputs_or_malformed_is_ignored(tmp_path):
    base = yaml.safe_load(CONFIG.read_text())
    base["engine"]["of"] = 7.0  # the card beside it was written for O/F 7.2
    path = tmp_path / "engine.yaml"
    path.write_text(yaml.safe_dump(base))
    card = json.loads(card_path(CONFIG).read_text())
    card_path(path).write_text(json.dumps(card))
    eng = Engine.from_yaml(path)
    assert not eng._cache  # not seeded: computed when asked
    fresh = Engine("LH2", of=7.0, pc=eng.pc, area_ratio=eng.area_ratio, exit_area=eng.exit_area)
    assert eng.mass_flow() == fresh.mass_flow()
    good = Engine.from_yaml(CONFIG)
    assert not _uncarded(good).seed_from_card(
        {"inputs": card["inputs"], "performance": {"isp_vac": 1.0}}
    )


def test_cli_writes_the_card_and_refuses_overrides(tmp_path, capsys):
    path = tmp_path / "engine.yaml"
    path.write_text(CONFIG.read_text())
    assert main(["engine", "--config", str(path), "--write-card"]) == 0
    assert (
        json.loads(card_path(path).read_text())["performance"]
        == json.loads(card_path(CONFIG).read_text())["performance"]
    )
    assert main(["engine", "--config", str(path), "--of", "7.0", "--write-card"]) != 0
    assert "needs --config and no other engine flags (got --of)" in capsys.readouterr().err
