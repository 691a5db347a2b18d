"""Done-when 6 of the plant issue: a bad configuration raises ValueError naming the field."""

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from spaceplane_env.dynamics import ConstantMass, EngineSpec, Plant
from spaceplane_env.resources import config_path
from spaceplane_env.vehicle import VehicleConfig

DEFAULT_ACTUATOR_CONFIG = config_path("vehicle_fssc12_actuators.yaml")


def _raw():
    with open(DEFAULT_ACTUATOR_CONFIG) as fh:
        return yaml.safe_load(fh)


def _write(tmp_path: Path, raw) -> Path:
    p = tmp_path / "vehicle_actuators.yaml"
    # keep the other config files resolvable from the temporary folder
    raw["files"] = {
        k: (None if v is None else str(DEFAULT_ACTUATOR_CONFIG.parent / v))
        for k, v in raw["files"].items()
    }
    p.write_text(yaml.safe_dump(raw))
    return p


def test_default_config_loads():
    cfg = VehicleConfig.from_yaml()
    assert [e.name for e in cfg.engines] == ["engine_1", "engine_2", "engine_3"]
    assert cfg.engines[0].eps_limit_rad == pytest.approx(math.radians(4.0))
    # engines 2 and 3 mirror each other in y; engine 1 sits on the symmetry plane, above them
    e1, e2, e3 = (np.array(e.position_b) for e in cfg.engines)
    assert e1[1] == 0.0 and e2[1] == -e3[1] and e2[0] == e3[0] and e2[2] == e3[2]
    assert e1[2] < e2[2]


@pytest.mark.parametrize("key", ["eps_limit_deg", "psi_limit_deg"])
@pytest.mark.parametrize("value", [0.0, -4.0])
def test_gimbal_limit_must_be_positive(tmp_path, key, value):
    raw = _raw()
    raw["gimbal"][key] = value
    with pytest.raises(ValueError, match=f"gimbal.{key}"):
        VehicleConfig.from_yaml(_write(tmp_path, raw))


@pytest.mark.parametrize("mach", [4.9, 20.1, float("nan"), "fast"])
def test_mach_outside_range(mach):
    with pytest.raises(ValueError, match="mach"):
        Plant.from_config(mach)


@pytest.mark.parametrize("missing", ["engine_1", "engine_3"])
def test_missing_engine(tmp_path, missing):
    raw = _raw()
    raw["engines"] = [e for e in raw["engines"] if e["name"] != missing]
    with pytest.raises(ValueError, match=missing):
        VehicleConfig.from_yaml(_write(tmp_path, raw))


def test_missing_field_is_named(tmp_path):
    raw = _raw()
    del raw["rcs"]["roll_torque_max_nm"]
    with pytest.raises(ValueError, match="rcs.roll_torque_max_nm"):
        VehicleConfig.from_yaml(_write(tmp_path, raw))
    raw = _raw()
    del raw["engines"][1]["position_m"]
    with pytest.raises(ValueError, match="engine_2.position_m"):
        VehicleConfig.from_yaml(_write(tmp_path, raw))


def test_negative_mass():
    J = ((3e5, 0, 0), (0, 3e6, 0), (0, 0, 3e6))
    with pytest.raises(ValueError, match="mass_full_kg"):
        ConstantMass(-1.0, (-24.0, 0.0, 1.3), J)
    with pytest.raises(ValueError, match="inertia_b"):
        ConstantMass(1.0e5, (-24.0, 0.0, 1.3), ((3e5, 0, 0), (0, -3e6, 0), (0, 0, 3e6)))


def test_negative_mass_in_mass_config(tmp_path):
    mass_cfg = DEFAULT_ACTUATOR_CONFIG.parent / "vehicle_fssc12.yaml"
    raw_m = yaml.safe_load(mass_cfg.read_text())
    raw_m["dry"]["mass_kg"] = -30990.0
    mp = tmp_path / "mass.yaml"
    mp.write_text(yaml.safe_dump(raw_m))
    raw = _raw()
    p = _write(tmp_path, raw)
    with pytest.raises(ValueError, match="mass"):
        Plant.from_config(10.0, p, mass_config=mp)


def test_negative_thrust_and_bad_engine_position():
    with pytest.raises(ValueError, match="thrust_n"):
        EngineSpec((-35.5, 0.0, 0.0), -1.0, 100.0)
    with pytest.raises(ValueError, match="gimbal limit"):
        EngineSpec((-35.5, 0.0, 0.0), 1.0, 100.0, eps_limit_rad=0.0)
    raw = _raw()
    raw["engines"][0]["position_m"] = [1.0, 0.0, 0.0]
    with pytest.raises(ValueError, match=r"engine_1.position_m\[x\]"):
        VehicleConfig.from_dict(raw, base_dir=DEFAULT_ACTUATOR_CONFIG.parent)


def test_bad_integrator_settings():
    raw = _raw()
    raw["integrator"]["mass_update"] = "sometimes"
    with pytest.raises(ValueError, match="integrator.mass_update"):
        VehicleConfig.from_dict(raw, base_dir=DEFAULT_ACTUATOR_CONFIG.parent)
    raw = _raw()
    raw["integrator"]["dt_s"] = 0.0
    with pytest.raises(ValueError, match="integrator.dt_s"):
        VehicleConfig.from_dict(raw, base_dir=DEFAULT_ACTUATOR_CONFIG.parent)


def test_bad_overrides_are_named():
    """Plant.from_config's keyword overrides are VehicleConfig fields with their types; an
    unknown one, a None for a nested block, a non-bool slosh or a missing / wrong file raise
    ValueError naming it (not TypeError, AttributeError or KeyError from deep inside)."""
    from spaceplane_env.dynamics import Plant

    for kw, match in (
        ({"bogus": 1}, r"unknown vehicle configuration field\(s\) \['bogus'\]"),
        ({"gimbal": None}, "gimbal must be a GimbalDynamics"),
        ({"integrator": None}, "integrator must be a IntegratorConfig"),
        ({"engines": None}, "engines must be a sequence"),
        ({"slosh": "no"}, "slosh must be True, False or None"),
        ({"mass_config": "configs/no_such_file.yaml"}, "mass_config: file not found"),
        ({"mass_config": "configs/engine_fssc12.yaml"}, "mass config is missing the field 'dry'"),
    ):
        with pytest.raises(ValueError, match=match):
            Plant.from_config(12.0, **kw)
