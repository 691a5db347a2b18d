"""FSSC-12 actuator configuration: engine layout, gimbal limits and dynamics, roll thrusters.

Frozen dataclasses in SI units (angles in rad) built from ``configs/vehicle_fssc12_actuators.yaml``
(degrees there, converted at the edge). The file also names the other configuration files the
plant is built from (engine, mass, mission, aero), relative to the YAML file's folder.

Body frame B (docs/interfaces.md): X forward, Y right wing, Z down, origin at the nose tip, so the
engines at the base have x_b of about -35.5 m. Engines are numbered as in the thesis (9.3.2):
engine 1 is the upper engine on the symmetry plane, engines 2 and 3 the lower pair, mirror images
in y (engine 2 on the left, y < 0; engine 3 on the right, y > 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import yaml

from spaceplane_env.resources import config_path, configs_dir, resolve

N_ENGINES = 3


def _finite(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


@dataclass(frozen=True)
class EngineMount:
    """One main engine's mount.

    Attributes:
        name: label ("engine_1", ...).
        position_b: gimbal point in the body frame [m] (3,).
        gimbal_zero_rad: (eps0, psi0) direction of the thrust at zero gimbal command [rad].
        eps_limit_rad, psi_limit_rad: symmetric gimbal limits about the gimbal zero [rad].
    """

    name: str
    position_b: tuple[float, float, float]
    gimbal_zero_rad: tuple[float, float]
    eps_limit_rad: float
    psi_limit_rad: float

    def __post_init__(self):
        if len(self.position_b) != 3:
            raise ValueError(f"{self.name}.position_m must have 3 entries, got {self.position_b}")
        for k, v in zip("xyz", self.position_b, strict=True):
            _finite(f"{self.name}.position_m[{k}]", v)
        if self.position_b[0] >= 0.0:
            raise ValueError(
                f"{self.name}.position_m[x] must be < 0 (aft of the nose tip), "
                f"got {self.position_b[0]}"
            )
        for nm, lim in (("eps_limit", self.eps_limit_rad), ("psi_limit", self.psi_limit_rad)):
            _finite(f"gimbal.{nm}_deg", lim)
            if not 0.0 < lim <= math.radians(30.0):
                raise ValueError(
                    f"gimbal.{nm}_deg must be in (0, 30] deg, got {math.degrees(lim):.6g} deg"
                )
        for nm, v in zip(("eps0", "psi0"), self.gimbal_zero_rad, strict=True):
            _finite(f"{self.name}.gimbal_zero_deg[{nm}]", v)
            if abs(v) > math.radians(30.0):
                raise ValueError(
                    f"{self.name}.gimbal_zero_deg[{nm}] must be within +-30 deg, "
                    f"got {math.degrees(v):.6g}"
                )


@dataclass(frozen=True)
class GimbalDynamics:
    """Gimbal actuator model. Ideal (instant) by default, as in the thesis.

    Attributes:
        rate_limit_rps: maximum gimbal rate [rad/s]; ``math.inf`` = no limit.
        lag_s: first-order lag time constant [s]; 0 = no lag.
    """

    rate_limit_rps: float = math.inf
    lag_s: float = 0.0

    def __post_init__(self):
        if math.isnan(self.rate_limit_rps) or self.rate_limit_rps <= 0.0:
            raise ValueError(
                f"gimbal.rate_limit_dps must be > 0 (or null for none), got {self.rate_limit_rps}"
            )
        if not math.isfinite(self.lag_s) or self.lag_s < 0.0:
            raise ValueError(f"gimbal.lag_s must be finite and >= 0 s, got {self.lag_s}")


@dataclass(frozen=True)
class RollThrusters:
    """Reaction-control roll thrusters: a pure torque about X_B, saturated at ``torque_max_nm``."""

    torque_max_nm: float

    def __post_init__(self):
        v = _finite("rcs.roll_torque_max_nm", self.torque_max_nm)
        if v <= 0.0:
            raise ValueError(f"rcs.roll_torque_max_nm must be > 0 N m, got {v}")


@dataclass(frozen=True)
class IntegratorConfig:
    """Fixed-step DOPRI5 settings: substep ``dt_s`` [s], ``substeps`` per control step,
    ``mass_update`` "step" (mass properties held over each 0.04 s control step; default, fastest),
    "substep" (held over each 0.01 s substep) or "stage" (recomputed at every RHS evaluation)."""

    dt_s: float = 0.01
    substeps: int = 4
    mass_update: str = "step"

    def __post_init__(self):
        if not (math.isfinite(self.dt_s) and 0.0 < self.dt_s <= 0.1):
            raise ValueError(f"integrator.dt_s must be in (0, 0.1] s, got {self.dt_s}")
        if int(self.substeps) != self.substeps or self.substeps < 1:
            raise ValueError(f"integrator.substeps must be an integer >= 1, got {self.substeps}")
        if self.mass_update not in ("stage", "substep", "step"):
            raise ValueError(
                "integrator.mass_update must be 'stage', 'substep' or 'step', "
                f"got {self.mass_update!r}"
            )

    @property
    def control_dt_s(self) -> float:
        """Control step [s] (0.04 s by default)."""
        return self.dt_s * self.substeps


@dataclass(frozen=True)
class VehicleConfig:
    """Everything the plant needs besides the models of the other packages.

    Attributes:
        engines: the three engine mounts, thesis numbering (engine 1 upper, 2 and 3 lower).
        gimbal: gimbal dynamics (shared by all engines).
        rcs: roll thrusters.
        integrator: step settings.
        engine_config, mass_config, mission_config: paths of the other configuration files.
        aero_dir: folder of the aero data files (None: the package's own).
        slosh: slosh states on.
        inclination_mode: "specific_force" (default) or "angle_of_attack" (thesis 5.6).
    """

    engines: tuple[EngineMount, ...]
    gimbal: GimbalDynamics
    rcs: RollThrusters
    integrator: IntegratorConfig
    engine_config: Path
    mass_config: Path
    mission_config: Path
    aero_dir: Path | None = None
    slosh: bool = False
    inclination_mode: str = "specific_force"
    source: Path | None = None

    def __post_init__(self):
        # overrides (Plant.from_config(..., field=value)) arrive here unchecked by the loader
        for name, typ in (
            ("gimbal", GimbalDynamics),
            ("rcs", RollThrusters),
            ("integrator", IntegratorConfig),
        ):
            if not isinstance(getattr(self, name), typ):
                raise ValueError(
                    f"{name} must be a {typ.__name__}, got {type(getattr(self, name)).__name__}"
                )
        if not isinstance(self.engines, (tuple, list)) or not all(
            isinstance(e, EngineMount) for e in self.engines
        ):
            raise ValueError(f"engines must be a sequence of {N_ENGINES} EngineMount")
        if not isinstance(self.slosh, bool):
            raise ValueError(f"slosh must be True or False, got {self.slosh!r}")
        for name in ("engine_config", "mass_config", "mission_config"):
            path = Path(getattr(self, name))
            # the loaders also accept the configs/... spelling from any directory
            if not resolve(path).is_file():
                raise ValueError(f"{name}: file not found: {path}")
        if len(self.engines) != N_ENGINES:
            raise ValueError(
                f"engines must list exactly {N_ENGINES} engines (FSSC-12: engine 1 upper, "
                f"engines 2 and 3 lower), got {len(self.engines)}"
            )
        if self.inclination_mode not in ("specific_force", "angle_of_attack"):
            raise ValueError(
                "inclination_mode must be 'specific_force' or 'angle_of_attack', "
                f"got {self.inclination_mode!r}"
            )

    @classmethod
    def from_yaml(cls, path: str | Path | None = None, **overrides) -> VehicleConfig:
        """Load and validate the actuator configuration; ``overrides`` replace top-level fields."""
        path = resolve(path) if path is not None else config_path("vehicle_fssc12_actuators.yaml")
        with open(path) as fh:
            raw = yaml.safe_load(fh)
        if not isinstance(raw, dict):
            raise ValueError(f"{path}: expected a mapping at the top level")
        return cls.from_dict(raw, base_dir=path.parent, source=path, **overrides)

    @classmethod
    def from_dict(
        cls, raw: dict, base_dir: Path | None = None, source: Path | None = None, **overrides
    ) -> VehicleConfig:
        """Build from a parsed YAML mapping (degrees for angles, as in the file)."""
        base_dir = Path(base_dir) if base_dir is not None else configs_dir()
        for key in ("engines", "gimbal", "rcs", "files"):
            if key not in raw:
                raise ValueError(f"vehicle config is missing the field {key!r}")
        g = raw["gimbal"]
        for key in ("eps_limit_deg", "psi_limit_deg"):
            if key not in g:
                raise ValueError(f"vehicle config is missing the field 'gimbal.{key}'")
        eps_lim = math.radians(_finite("gimbal.eps_limit_deg", g["eps_limit_deg"]))
        psi_lim = math.radians(_finite("gimbal.psi_limit_deg", g["psi_limit_deg"]))
        if eps_lim <= 0.0:
            raise ValueError(f"gimbal.eps_limit_deg must be > 0 deg, got {g['eps_limit_deg']}")
        if psi_lim <= 0.0:
            raise ValueError(f"gimbal.psi_limit_deg must be > 0 deg, got {g['psi_limit_deg']}")
        engines_raw = raw["engines"]
        if not isinstance(engines_raw, list):
            raise ValueError("engines must be a list of engine mounts")
        names = [f"engine_{i}" for i in range(1, N_ENGINES + 1)]
        by_name = {}
        for e in engines_raw:
            if not isinstance(e, dict) or "name" not in e:
                raise ValueError(f"each engine needs a 'name' field, got {e!r}")
            by_name[e["name"]] = e
        for nm in names:
            if nm not in by_name:
                raise ValueError(
                    f"engines: missing engine {nm!r} (need {', '.join(names)}), "
                    f"got {sorted(by_name)}"
                )
        extra = sorted(set(by_name) - set(names))
        if extra:
            raise ValueError(f"engines: unknown engine names {extra} (allowed {names})")
        mounts = []
        for nm in names:
            e = by_name[nm]
            if "position_m" not in e:
                raise ValueError(f"vehicle config is missing the field 'engines.{nm}.position_m'")
            pos = tuple(float(v) for v in e["position_m"])
            zero = e.get("gimbal_zero_deg", [0.0, 0.0])
            if len(zero) != 2:
                raise ValueError(f"{nm}.gimbal_zero_deg must have 2 entries (eps0, psi0)")
            mounts.append(
                EngineMount(
                    name=nm,
                    position_b=pos,
                    gimbal_zero_rad=(math.radians(float(zero[0])), math.radians(float(zero[1]))),
                    eps_limit_rad=eps_lim,
                    psi_limit_rad=psi_lim,
                )
            )
        rate = g.get("rate_limit_dps")
        rate_rps = (
            math.inf if rate is None else math.radians(_finite("gimbal.rate_limit_dps", rate))
        )
        gimbal = GimbalDynamics(
            rate_limit_rps=rate_rps, lag_s=_finite("gimbal.lag_s", g.get("lag_s", 0.0))
        )
        rcs_raw = raw["rcs"]
        if "roll_torque_max_nm" not in rcs_raw:
            raise ValueError("vehicle config is missing the field 'rcs.roll_torque_max_nm'")
        rcs = RollThrusters(torque_max_nm=float(rcs_raw["roll_torque_max_nm"]))
        integ_raw = raw.get("integrator", {}) or {}
        integ = IntegratorConfig(
            dt_s=float(integ_raw.get("dt_s", 0.01)),
            substeps=int(integ_raw.get("substeps", 4)),
            mass_update=str(integ_raw.get("mass_update", "step")),
        )
        files = raw["files"]
        for key in ("engine", "mass", "mission"):
            if key not in files:
                raise ValueError(f"vehicle config is missing the field 'files.{key}'")
        aero = files.get("aero")
        kwargs = dict(
            engines=tuple(mounts),
            gimbal=gimbal,
            rcs=rcs,
            integrator=integ,
            engine_config=(base_dir / files["engine"]).resolve(),
            mass_config=(base_dir / files["mass"]).resolve(),
            mission_config=(base_dir / files["mission"]).resolve(),
            aero_dir=None if aero is None else (base_dir / aero).resolve(),
            slosh=bool(raw.get("slosh", False)),
            inclination_mode=str(raw.get("inclination_mode", "specific_force")),
            source=source,
        )
        check_overrides(overrides)
        kwargs.update(overrides)
        return cls(**kwargs)


def check_overrides(overrides) -> None:
    """Raise ValueError unless every key of ``overrides`` is a VehicleConfig field."""
    from dataclasses import fields

    allowed = {f.name for f in fields(VehicleConfig)} - {"source"}
    unknown = sorted(set(overrides) - allowed)
    if unknown:
        raise ValueError(
            f"unknown vehicle configuration field(s) {unknown}; allowed: {sorted(allowed)}"
        )
