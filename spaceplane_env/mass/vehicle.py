"""Vehicle mass, COM and inertia: dry part (Eq. 2.1) plus propellant tanks (thesis 5.6).

Body frame B (docs/interfaces.md): X forward, Y right, Z down, origin at the nose tip.
Inertia tensors use the convention of :mod:`spaceplane_env.mass.tank` (J_xz = -sum m x z).

Emptying sequences (5.6): a string of comma-separated items, each a tank index (1-based, in
the order of the configuration) or a bracketed group emptied together, e.g. ``"[1,2,3],[4,5]"``
or ``"[1,2],3,5,4"``. Items of one propellant type are emptied in the order they appear; the
oxidizer and fuel sequences are independent (their relative order in the string does not
matter). A group's tanks have equal mass flow (thesis: "all tanks of the same type have equal
mass flow"), so a smaller tank of a group empties first and the rest share the flow. Every
tank must appear exactly once; a group may not mix oxidizer and fuel tanks.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np
import yaml
from scipy.interpolate import PchipInterpolator

from spaceplane_env.resources import resolve

from .inclination import (
    INCLINATION_MODES,
    inclination_from_alpha,
    inclination_from_specific_force,
)
from .tank import DEFAULT_N_SLICES, CylindricalTank, LiquidState, parallel_axis

PROPELLANTS = ("oxidizer", "fuel")

_ITEM = r"(?:\[\s*\d+(?:\s*,\s*\d+)*\s*\]|\d+)"
_SEQ_RE = re.compile(rf"^\s*{_ITEM}(?:\s*,\s*{_ITEM})*\s*$")


def parse_sequence(sequence: str, propellants) -> tuple[tuple[int, ...], ...]:
    """Parse an emptying sequence into groups of 0-based tank indices.

    Args:
        sequence: e.g. ``"[1,2],3"`` (1-based tank indices).
        propellants: propellant type per tank ("oxidizer" or "fuel").

    Raises ValueError for a malformed string, unknown or repeated indices, missing tanks, or a
    group holding both oxidizer and fuel tanks.
    """
    if not isinstance(sequence, str) or not _SEQ_RE.match(sequence):
        raise ValueError(
            f"sequence must look like '[1,2],3' (1-based tank indices, brackets for tanks "
            f"emptied together), got {sequence!r}"
        )
    n = len(propellants)
    groups = []
    seen = set()
    for item in re.findall(_ITEM, sequence):
        idx = tuple(int(t) for t in re.findall(r"\d+", item))
        for i in idx:
            if not 1 <= i <= n:
                raise ValueError(f"sequence {sequence!r}: unknown tank index {i} (tanks 1..{n})")
            if i in seen:
                raise ValueError(f"sequence {sequence!r}: tank {i} appears more than once")
            seen.add(i)
        kinds = {propellants[i - 1] for i in idx}
        if len(kinds) > 1:
            raise ValueError(
                f"sequence {sequence!r}: group {item} mixes oxidizer and fuel tanks; "
                "oxidizer and fuel tanks must be in separate groups"
            )
        groups.append(tuple(i - 1 for i in idx))
    missing = sorted(set(range(1, n + 1)) - seen)
    if missing:
        raise ValueError(f"sequence {sequence!r}: tanks {missing} are missing")
    return tuple(groups)


def equal_flow_split(used, capacities) -> np.ndarray:
    """Split ``used`` [kg] over tanks of one group with equal mass flow (water filling).

    Each tank gives min(capacity, lambda) with sum = used; used <= sum(capacities).
    """
    caps = np.asarray(capacities, dtype=float)
    order = np.argsort(caps)
    out = np.zeros_like(caps)
    left = float(used)
    k = len(caps)
    for j, i in enumerate(order):
        share = left / (k - j)
        take = min(share, caps[i])
        out[i] = take
        left -= take
    return out


def distribute_used_mass(used_ox, used_fuel, capacities, propellants, groups) -> np.ndarray:
    """Used mass per tank [kg] for total used oxidizer / fuel [kg] and a parsed sequence."""
    caps = np.asarray(capacities, dtype=float)
    out = np.zeros(len(caps))
    left = {"oxidizer": float(used_ox), "fuel": float(used_fuel)}
    for g in groups:
        kind = propellants[g[0]]
        cap_g = caps[list(g)]
        take = min(left[kind], float(cap_g.sum()))
        out[list(g)] = equal_flow_split(take, cap_g)
        left[kind] -= take
    return out


@dataclass(frozen=True)
class DryMass:
    """Dry (empty) vehicle: mass [kg], COM in B [m], inertia about its COM, B axes [kg m^2]."""

    mass: float
    com_b: tuple
    inertia: tuple  # 3x3 nested tuple

    def __post_init__(self):
        if not (math.isfinite(self.mass) and self.mass > 0):
            raise ValueError(f"dry mass must be > 0 kg, got {self.mass!r}")
        c = np.asarray(self.com_b, dtype=float)
        j = np.asarray(self.inertia, dtype=float)
        if c.shape != (3,) or j.shape != (3, 3) or not np.allclose(j, j.T):
            raise ValueError("dry com_b must be (3,) and dry inertia a symmetric (3, 3) tensor")
        if np.any(np.linalg.eigvalsh(j) <= 0):
            raise ValueError("dry inertia must be positive definite")
        object.__setattr__(self, "com_b", tuple(map(float, c)))
        object.__setattr__(self, "inertia", tuple(tuple(map(float, r)) for r in j))


@dataclass(frozen=True)
class VehicleMassState:
    """Vehicle mass state: ``mass`` [kg], ``com_b`` (3,) [m], ``inertia_b`` (3, 3) about the
    vehicle COM, B axes [kg m^2], ``used_per_tank`` (n,) [kg], ``tanks`` (LiquidState per tank)."""

    mass: float
    com_b: np.ndarray
    inertia_b: np.ndarray
    used_per_tank: np.ndarray
    tanks: tuple[LiquidState, ...]


@dataclass(frozen=True)
class VehicleMassModel:
    """Dry vehicle plus cylindrical tanks (thesis eqs. 5.23-5.24).

    Args:
        dry: the dry vehicle (Eq. 2.1).
        tanks: the tanks, index i+1 in sequence strings.
        propellants: "oxidizer" or "fuel" per tank.
        of_ratio: oxidizer-to-fuel mass ratio of the engines (7.2, Table 2.2).
        sequence: default emptying sequence.
        inclination_mode: "specific_force" (default) or "angle_of_attack" (module inclination).
        design_machs, design_used_ox, design_used_fuel: propellant state along the ascent
            (used oxidizer / fuel [kg] at each Mach), interpolated with PCHIP.
    """

    dry: DryMass
    tanks: tuple[CylindricalTank, ...]
    propellants: tuple[str, ...]
    of_ratio: float = 7.2
    sequence: str = ""
    inclination_mode: str = "specific_force"
    design_machs: tuple = ()
    design_used_ox: tuple = ()
    design_used_fuel: tuple = ()
    _groups: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        if len(self.tanks) == 0 or len(self.tanks) != len(self.propellants):
            raise ValueError("tanks and propellants must be non-empty and of equal length")
        for p in self.propellants:
            if p not in PROPELLANTS:
                raise ValueError(f"propellants must be one of {PROPELLANTS}, got {p!r}")
        if not (math.isfinite(self.of_ratio) and self.of_ratio > 0):
            raise ValueError(f"of_ratio must be > 0, got {self.of_ratio!r}")
        if self.inclination_mode not in INCLINATION_MODES:
            raise ValueError(
                f"inclination_mode must be one of {INCLINATION_MODES}, "
                f"got {self.inclination_mode!r}"
            )
        seq = self.sequence or ",".join(str(i + 1) for i in range(len(self.tanks)))
        object.__setattr__(self, "sequence", seq)
        object.__setattr__(self, "_groups", parse_sequence(seq, self.propellants))
        n = len(self.design_machs)
        if n and (len(self.design_used_ox) != n or len(self.design_used_fuel) != n):
            raise ValueError("design_machs, design_used_ox and design_used_fuel differ in length")

    # ------------------------------------------------------------------ capacities
    @property
    def capacities(self) -> np.ndarray:
        """Full liquid mass per tank [kg]."""
        return np.array([t.capacity for t in self.tanks])

    def capacity(self, propellant: str) -> float:
        """Total capacity [kg] of all tanks holding ``propellant``."""
        return float(
            sum(
                t.capacity
                for t, p in zip(self.tanks, self.propellants, strict=True)
                if p == propellant
            )
        )

    def split_used_mass(self, used_total):
        """Oxidizer and fuel share [kg] of a total used mass by the O/F ratio (5.6 step 2)."""
        u = float(used_total)
        if not math.isfinite(u) or u < 0:
            raise ValueError(f"used_total must be >= 0 kg, got {used_total!r}")
        return u * self.of_ratio / (self.of_ratio + 1.0), u / (self.of_ratio + 1.0)

    def groups(self, sequence=None):
        """Parsed emptying sequence (0-based groups)."""
        if sequence is None:
            return self._groups
        return parse_sequence(sequence, self.propellants)

    def check_used(self, used_ox, used_fuel):
        """Validate used oxidizer / fuel [kg]; ValueError naming the parameter."""
        out = []
        for pname, v, kind in (("used_ox", used_ox, "oxidizer"), ("used_fuel", used_fuel, "fuel")):
            cap = self.capacity(kind)
            f = float(v)
            if not math.isfinite(f) or f < 0.0 or f > cap * (1.0 + 1.0e-12):
                raise ValueError(f"{pname} must be in [0, {cap:.6g}] kg, got {v!r}")
            out.append(min(f, cap))
        return tuple(out)

    def used_per_tank(self, used_ox, used_fuel, sequence=None) -> np.ndarray:
        """Used mass per tank [kg] (5.6 step 3)."""
        uo, uf = self.check_used(used_ox, used_fuel)
        used = distribute_used_mass(
            uo, uf, self.capacities, self.propellants, self.groups(sequence)
        )
        return np.minimum(used, self.capacities)

    def inclination(self, f_b=None, alpha_rad=None) -> float:
        """Free-surface inclination [rad] by the model's ``inclination_mode``: from the specific
        force ``f_b`` (3,) [m/s^2] ("specific_force") or the angle of attack ("angle_of_attack")."""
        if self.inclination_mode == "specific_force":
            if f_b is None:
                raise ValueError("f_b (specific force, body axes, m/s^2) is required")
            return inclination_from_specific_force(f_b)
        if alpha_rad is None:
            raise ValueError("alpha_rad is required for inclination_mode 'angle_of_attack'")
        return inclination_from_alpha(alpha_rad)

    # ------------------------------------------------------------------ properties
    def properties(self, used_ox, used_fuel, inclination, sequence=None) -> VehicleMassState:
        """Vehicle mass, COM (5.23) and inertia about the vehicle COM (5.24).

        Args:
            used_ox, used_fuel: oxidizer / fuel already expelled [kg].
            inclination: free-surface inclination [rad] in [-pi/2, pi/2] (see inclination.py).
            sequence: emptying sequence (default: the model's).
        """
        used = self.used_per_tank(used_ox, used_fuel, sequence)
        states = tuple(
            t.liquid_properties(u, inclination) for t, u in zip(self.tanks, used, strict=True)
        )
        return self.combine(states)

    def combine(self, states) -> VehicleMassState:
        """Assemble dry part and tank liquid states (eqs. 5.23-5.24, products included)."""
        dry_c = np.asarray(self.dry.com_b)
        masses = np.array([self.dry.mass] + [s.mass for s in states])
        coms = np.vstack([dry_c] + [s.com for s in states])
        m = masses.sum()
        c = masses @ coms / m
        j = np.asarray(self.dry.inertia) + parallel_axis(self.dry.mass, dry_c - c)
        for s in states:
            j = j + s.inertia + parallel_axis(s.mass, s.com - c)
        j = 0.5 * (j + j.T)
        used = np.array([s.mass_used for s in states])
        return VehicleMassState(
            mass=float(m), com_b=c, inertia_b=j, used_per_tank=used, tanks=states
        )

    # ------------------------------------------------------------------ ascent
    def design_point_used_mass(self, mach):
        """(used_ox, used_fuel) [kg] on the nominal ascent at ``mach`` in the table's range."""
        if not self.design_machs:
            raise ValueError("this model has no design-point propellant table")
        lo, hi = self.design_machs[0], self.design_machs[-1]
        m = float(mach)
        if not (math.isfinite(m) and lo <= m <= hi):
            raise ValueError(f"mach must be in [{lo}, {hi}], got {mach!r}")
        uo = float(PchipInterpolator(self.design_machs, self.design_used_ox)(m))
        uf = float(PchipInterpolator(self.design_machs, self.design_used_fuel)(m))
        return max(uo, 0.0), max(uf, 0.0)

    # ------------------------------------------------------------------ config
    @classmethod
    def from_yaml(cls, path="configs/vehicle_fssc12.yaml", n_slices=None):
        """Build from a vehicle YAML (see configs/vehicle_fssc12.yaml for the schema)."""
        path = resolve(path)
        with open(path) as fh:
            cfg = yaml.safe_load(fh)
        return cls.from_dict(cfg, n_slices=n_slices)

    @classmethod
    def from_dict(cls, cfg, n_slices=None):
        """Build from the parsed YAML mapping."""
        if not isinstance(cfg, dict):
            raise ValueError(f"mass config must be a mapping, got {type(cfg).__name__}")
        try:
            return cls._from_dict(cfg, n_slices)
        except KeyError as exc:
            # a file of another kind (or a truncated one) names its first missing field
            raise ValueError(f"mass config is missing the field {exc.args[0]!r}") from None

    @classmethod
    def _from_dict(cls, cfg, n_slices=None):
        d = cfg["dry"]
        ji = d["inertia_kgm2"]
        jd = np.array(
            [
                [ji["xx"], -ji.get("xy", 0.0), -ji.get("xz", 0.0)],
                [-ji.get("xy", 0.0), ji["yy"], -ji.get("yz", 0.0)],
                [-ji.get("xz", 0.0), -ji.get("yz", 0.0), ji["zz"]],
            ],
            dtype=float,
        )
        dry = DryMass(float(d["mass_kg"]), tuple(d["com_b_m"]), tuple(map(tuple, jd)))
        ns = int(n_slices or cfg.get("n_slices", DEFAULT_N_SLICES))
        tanks, props = [], []
        for t in cfg["tanks"]:
            tanks.append(
                CylindricalTank(
                    float(t["length_m"]),
                    float(t["radius_m"]),
                    float(t["density_kgpm3"]),
                    tuple(float(x) for x in t["position_b_m"]),
                    n_slices=ns,
                    name=str(t.get("name", "")),
                )
            )
            props.append(str(t["propellant"]))
        dp = cfg.get("design_points") or {}
        rows = dp.get("rows", [])
        return cls(
            dry=dry,
            tanks=tuple(tanks),
            propellants=tuple(props),
            of_ratio=float(cfg.get("of_ratio", 7.2)),
            sequence=str(cfg.get("sequence", "")),
            inclination_mode=str(cfg.get("inclination_mode", "specific_force")),
            design_machs=tuple(float(r[0]) for r in rows),
            design_used_ox=tuple(float(r[1]) for r in rows),
            design_used_fuel=tuple(float(r[2]) for r in rows),
        )
