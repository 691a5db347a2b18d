"""A rocket engine (propellants, O/F, chamber pressure, nozzle) and its thrust table.

Thrust and mass flow follow thesis Table 3.1 and eq. 3.25 with the nozzle geometry fixed:
``mdot = pc A_t / c*`` and ``F = mdot Isp_vac - pa A_e`` (identical to
``mdot u_e + A_e (p_e - pa)``). Flow separation in strongly over-expanded operation is not
modelled (the thesis does not either).
"""

from __future__ import annotations

import json
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numba import njit

from .rocket import (
    AREA_RATIO_RANGE,
    OF_RANGES,
    PC_RANGE_PA,
    RocketPerformance,
    propellant,
    rocket_performance,
)
from .thermo import G0


def _positive(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}") from exc
    if not math.isfinite(v) or v <= 0.0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return v


#: The nominal performance card of an engine YAML lives beside it: ``NAME.performance.json``.
CARD_SUFFIX = ".performance.json"
#: What a card records: the inputs it was computed from, and the vacuum performance at them.
CARD_INPUTS = ("fuel", "oxidizer", "of", "pc", "area_ratio")
CARD_VALUES = ("mass_flux_throat", "isp_vac", "pe")


def card_path(yaml_path: str | Path) -> Path:
    """Where the performance card of the engine YAML ``yaml_path`` lives."""
    path = Path(yaml_path)
    return path.with_name(path.stem + CARD_SUFFIX)


@dataclass(frozen=True)
class Engine:
    """One rocket engine.

    Attributes:
        fuel: ``"LH2"``, ``"CH4"`` or ``"RP-1"``.
        oxidizer: ``"LOX"``.
        of: nominal oxidizer-to-fuel mass ratio.
        pc: nominal chamber pressure [Pa].
        area_ratio: nozzle area ratio A_e/A_t (> 1).
        exit_area: nozzle exit area A_e [m^2] (give this or ``throat_area``).
        throat_area: nozzle throat area A_t [m^2]; derived from the other two if not given.
        name: a label.
    """

    fuel: str
    oxidizer: str = "LOX"
    of: float = 6.0
    pc: float = 1.0e7
    area_ratio: float = 50.0
    exit_area: float | None = None
    throat_area: float | None = None
    name: str = "engine"
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self):
        propellant(self.fuel, self.oxidizer)  # validates the names
        of = _positive("of", self.of)
        lo, hi = OF_RANGES[self.fuel]
        if not lo <= of <= hi:
            raise ValueError(f"of must satisfy {lo:g} <= of <= {hi:g} for {self.fuel}, got {of:g}")
        pc = _positive("pc", self.pc)
        if not PC_RANGE_PA[0] <= pc <= PC_RANGE_PA[1]:
            raise ValueError(
                f"pc must satisfy {PC_RANGE_PA[0]:g} <= pc <= {PC_RANGE_PA[1]:g} Pa, got {pc:g}"
            )
        eps = _positive("area_ratio", self.area_ratio)
        if not AREA_RATIO_RANGE[0] < eps <= AREA_RATIO_RANGE[1]:
            raise ValueError(
                f"area_ratio must satisfy {AREA_RATIO_RANGE[0]:g} < area_ratio <= "
                f"{AREA_RATIO_RANGE[1]:g}, got {eps:g}"
            )
        if self.exit_area is None and self.throat_area is None:
            raise ValueError("give exit_area or throat_area (m^2, > 0)")
        if self.exit_area is not None:
            ae = _positive("exit_area", self.exit_area)
            at = ae / eps
            if self.throat_area is not None:
                at_given = _positive("throat_area", self.throat_area)
                if abs(at_given - at) > 1.0e-6 * at:
                    raise ValueError(
                        f"throat_area {at_given:g} m^2 is inconsistent with exit_area/area_ratio "
                        f"= {at:g} m^2; give only one of them"
                    )
        else:
            at = _positive("throat_area", self.throat_area)
            ae = at * eps
        for k, v in (("of", of), ("pc", pc), ("area_ratio", eps), ("exit_area", ae)):
            object.__setattr__(self, k, v)
        object.__setattr__(self, "throat_area", at)

    @classmethod
    def from_yaml(cls, path: str | Path) -> Engine:
        """Build from a YAML file with an ``engine:`` mapping (or the mapping at top level)
        with keys ``fuel``, ``oxidizer``, ``of``, ``pc_pa``, ``area_ratio`` and
        ``exit_area_m2`` or ``throat_area_m2`` (``name`` optional)."""
        import yaml

        data = yaml.safe_load(Path(path).read_text())
        if not isinstance(data, dict):
            raise ValueError(f"{path}: expected a mapping")
        cfg = data.get("engine", data)
        known = {
            "name",
            "fuel",
            "oxidizer",
            "of",
            "pc_pa",
            "area_ratio",
            "exit_area_m2",
            "throat_area_m2",
            "count",
        }
        unknown = set(cfg) - known
        if unknown:
            raise ValueError(f"{path}: unknown engine keys {sorted(unknown)}")
        for key in ("fuel", "of", "pc_pa", "area_ratio"):
            if key not in cfg:
                raise ValueError(f"{path}: engine needs {key!r}")

        def num(key):
            v = cfg.get(key)
            if v is None:
                return None
            if isinstance(v, str):
                raise ValueError(
                    f"{path}: {key} must be a number, got the string {v!r} "
                    "(write floats as 1.0e-3, not 1e-3)"
                )
            return float(v)

        engine = cls(
            fuel=str(cfg["fuel"]),
            oxidizer=str(cfg.get("oxidizer", "LOX")),
            of=num("of"),
            pc=num("pc_pa"),
            area_ratio=num("area_ratio"),
            exit_area=num("exit_area_m2"),
            throat_area=num("throat_area_m2"),
            name=str(cfg.get("name", "engine")),
        )
        card = card_path(path)
        if card.is_file():
            engine.seed_from_card(json.loads(card.read_text()))
        return engine

    # -- the performance card ----------------------------------------------------------------
    # The nominal vacuum performance is what an env needs of the engine (thrust at each design
    # point's ambient pressure follows from it); computing it compiles the equilibrium solver,
    # most of a first run's set-up time. A card stores it beside the YAML, with the inputs it
    # came from: a card whose inputs differ from the engine's is ignored, and
    # tests/test_propulsion_engine.py recomputes every shipped card bit for bit.
    def card(self) -> dict:
        """The nominal performance card: the inputs and the vacuum performance at them,
        computed afresh (never read back from a card)."""
        perf = self.performance(0.0, 1.0, self.of)
        return {
            "inputs": {k: getattr(self, k) for k in CARD_INPUTS},
            "performance": {k: float(getattr(perf, k)) for k in CARD_VALUES},
            "written_by": "spaceplane engine --config ENGINE_YAML --write-card",
        }

    def seed_from_card(self, card: dict) -> bool:
        """Use ``card`` (see :meth:`card`) for the nominal performance if it was computed
        from this engine's inputs; returns whether it was."""
        if not isinstance(card, dict) or card.get("inputs") != {
            k: getattr(self, k) for k in CARD_INPUTS
        }:
            return False
        perf = card.get("performance", {})
        try:
            flux, isp_vac, pe = (float(perf[k]) for k in CARD_VALUES)
        except (KeyError, TypeError, ValueError):
            return False
        mdot = self.throat_area * flux
        self._cache[(1.0, float(self.of))] = (mdot, mdot * isp_vac, pe)
        return True

    # -- direct evaluation ---------------------------------------------------------------
    def performance(self, pa=0.0, pc_scale=1.0, of=None) -> RocketPerformance:
        """Full rocket performance at ``pa`` [Pa], chamber pressure ``pc_scale * pc`` and
        mixture ratio ``of`` (default the nominal); arrays broadcast."""
        of = self.of if of is None else of
        scale = np.asarray(pc_scale, dtype=float)
        if not np.all(np.isfinite(scale)) or np.any(scale <= 0.0):
            raise ValueError(f"pc_scale must be finite and > 0, got {pc_scale!r}")
        return rocket_performance(
            self.fuel, self.oxidizer, of=of, pc=self.pc * scale, area_ratio=self.area_ratio, pa=pa
        )

    def _vacuum(self, pc_scale, of):
        """(mdot [kg/s], vacuum thrust [N], exit pressure [Pa]) at pc_scale and of; scalars
        are cached."""
        of = self.of if of is None else of
        if np.ndim(pc_scale) == 0 and np.ndim(of) == 0:
            key = (float(pc_scale), float(of))
            hit = self._cache.get(key)
            if hit is None:
                perf = self.performance(0.0, key[0], key[1])
                mdot = self.throat_area * perf.mass_flux_throat
                hit = (mdot, mdot * perf.isp_vac, perf.pe)
                if len(self._cache) < 4096:
                    self._cache[key] = hit
            return hit
        perf = self.performance(0.0, pc_scale, of)
        mdot = self.throat_area * perf.mass_flux_throat
        return mdot, mdot * perf.isp_vac, perf.pe

    def mass_flow(self, pc_scale=1.0, of=None):
        """Propellant mass flow pc A_t / c* [kg/s] (eq. 3.25)."""
        return self._vacuum(pc_scale, of)[0]

    def vacuum_thrust(self, pc_scale=1.0, of=None):
        """Thrust in vacuum, mdot Isp_vac [N]."""
        return self._vacuum(pc_scale, of)[1]

    def thrust(self, pa, pc_scale=1.0, of=None):
        """Thrust at ambient pressure ``pa`` [Pa]: mdot Isp_vac - pa A_e [N]."""
        pa_a = np.asarray(pa, dtype=float)
        if not np.all(np.isfinite(pa_a)) or np.any(pa_a < 0.0):
            raise ValueError(f"pa must be finite and >= 0 Pa, got {pa!r}")
        scale = np.asarray(pc_scale, dtype=float)
        if not np.all(np.isfinite(scale)) or np.any(scale <= 0.0):
            raise ValueError(f"pc_scale must be finite and > 0, got {pc_scale!r}")
        if np.any(pa_a >= self.pc * scale):
            raise ValueError("pa must be lower than the chamber pressure (pc > pa)")
        _, f_vac, pe = self._vacuum(pc_scale, of)
        out = f_vac - pa_a * self.exit_area
        if np.any(np.asarray(out) <= 0.0):
            warnings.warn(
                f"engine thrust at ambient {np.max(pa_a):.4g} Pa is {np.min(out):.4g} N (exit "
                f"pressure {np.min(pe):.4g} Pa): a full-flowing nozzle this overexpanded gives no "
                "thrust, and a real one's flow would separate",
                RuntimeWarning,
                stacklevel=2,
            )
        return float(out) if np.ndim(out) == 0 else out

    def isp(self, pa, pc_scale=1.0, of=None):
        """Specific impulse at ``pa`` [Pa]: F / (mdot g0) [s]."""
        mdot = self.mass_flow(pc_scale, of)
        out = self.thrust(pa, pc_scale, of) / (mdot * G0)
        return float(out) if np.ndim(out) == 0 else out

    # -- tables ----------------------------------------------------------------------------
    def thrust_table(
        self,
        pc_scale=(0.5, 1.1, 25),
        of=None,
        pa_max=None,
    ) -> ThrustTable:
        """Tabulate vacuum thrust and mass flow over (pc scale, O/F) for cheap interpolation.

        Args:
            pc_scale: (min, max, n) uniform grid of chamber-pressure scale.
            of: (min, max, n) uniform grid of O/F; default nominal -10 % .. +10 %, 31 points.
            pa_max: largest ambient pressure [Pa] the table accepts; default the lowest
                chamber pressure of the grid.

        The ambient-pressure dependence is exact: F(pa) = F_vac - pa A_e, so the table's
        third axis (ambient pressure) needs no grid.
        """
        if of is None:
            of = (0.9 * self.of, 1.1 * self.of, 31)
        grids = []
        for name, spec in (("pc_scale", pc_scale), ("of", of)):
            try:
                lo, hi, n = float(spec[0]), float(spec[1]), int(spec[2])
            except (TypeError, ValueError, IndexError) as exc:
                raise ValueError(f"{name} grid must be (min, max, n), got {spec!r}") from exc
            if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 < lo < hi and n >= 4):
                raise ValueError(f"{name} grid must have 0 < min < max and n >= 4, got {spec!r}")
            grids.append(np.linspace(lo, hi, n))
        s_grid, of_grid = grids
        ss, oo = np.meshgrid(s_grid, of_grid, indexing="ij")
        perf = self.performance(0.0, ss, oo)
        mdot = self.throat_area * perf.mass_flux_throat
        fvac = mdot * perf.isp_vac
        if pa_max is None:
            pa_max = 0.999 * self.pc * s_grid[0]
        return ThrustTable(
            pc_scale_grid=s_grid,
            of_grid=of_grid,
            vacuum_thrust_table=np.ascontiguousarray(fvac),
            mass_flow_table=np.ascontiguousarray(mdot),
            exit_area=self.exit_area,
            pa_max=float(pa_max),
            of_nominal=self.of,
        )


@njit(cache=True)
def _catmull_rom_weights(u, w):
    u2 = u * u
    u3 = u2 * u
    w[0] = -0.5 * u3 + u2 - 0.5 * u
    w[1] = 1.5 * u3 - 2.5 * u2 + 1.0
    w[2] = -1.5 * u3 + 2.0 * u2 + 0.5 * u
    w[3] = 0.5 * u3 - 0.5 * u2


@njit(cache=True)
def _ghost(idx, n):
    """Index pair and weights of a stencil node; nodes one beyond an edge are linear
    extrapolations (ghost points), so the cubic stencil never leaves the table."""
    if idx < 0:
        return 0, 2.0, 1, -1.0
    if idx >= n:
        return n - 1, 2.0, n - 2, -1.0
    return idx, 1.0, idx, 0.0


@njit(cache=True)
def _interp2(v, n0, x0, dx0, n1, x1, dx1, a, b):
    fa = (a - x0) / dx0
    if fa < 0.0:
        fa = 0.0
    elif fa > n0 - 1.0:
        fa = n0 - 1.0
    fb = (b - x1) / dx1
    if fb < 0.0:
        fb = 0.0
    elif fb > n1 - 1.0:
        fb = n1 - 1.0
    i = min(int(fa), n0 - 2)
    j = min(int(fb), n1 - 2)
    wa = np.empty(4)
    wb = np.empty(4)
    _catmull_rom_weights(fa - i, wa)
    _catmull_rom_weights(fb - j, wb)
    acc = 0.0
    for p in range(4):
        ia, ca, ib, cb = _ghost(i - 1 + p, n0)
        row = 0.0
        for q in range(4):
            ja, da, jb, db = _ghost(j - 1 + q, n1)
            val = ca * (da * v[ia * n1 + ja] + db * v[ia * n1 + jb])
            if cb != 0.0:
                val += cb * (da * v[ib * n1 + ja] + db * v[ib * n1 + jb])
            row += wb[q] * val
        acc += wa[p] * row
    return acc


@njit(cache=True)
def thrust_table_eval(params, vacuum_thrust, mass_flow, pa, pc_scale, of):
    """Compiled evaluator of a ``ThrustTable``'s flat arrays (``ThrustTable.arrays()``).

    Args:
        params: float64 [pc_scale_min, pc_scale_step, n_pc_scale, of_min, of_step, n_of,
            exit_area_m2].
        vacuum_thrust, mass_flow: flat (n_pc_scale * n_of,) row-major tables [N], [kg/s].
        pa: ambient pressure [Pa]; pc_scale; of.

    Returns:
        (thrust [N], mass flow [kg/s]). Queries outside the grid are clamped to its edge
        (the Python ``ThrustTable`` methods raise instead).
    """
    n0 = int(params[2])
    n1 = int(params[5])
    fvac = _interp2(vacuum_thrust, n0, params[0], params[1], n1, params[3], params[4], pc_scale, of)
    mdot = _interp2(mass_flow, n0, params[0], params[1], n1, params[3], params[4], pc_scale, of)
    return fvac - pa * params[6], mdot


@njit(cache=True)
def _eval_many(params, fvac, mdot, pa, s, of, out_f, out_m):
    for k in range(pa.shape[0]):
        f, m = thrust_table_eval(params, fvac, mdot, pa[k], s[k], of[k])
        out_f[k] = f
        out_m[k] = m


@dataclass(frozen=True, eq=False)
class ThrustTable:
    """Vacuum thrust and mass flow on a uniform (pc scale, O/F) grid; bicubic (Catmull-Rom)
    interpolation; exact in ambient pressure (F = F_vac - pa A_e).

    Attributes:
        pc_scale_grid, of_grid: the grid axes.
        vacuum_thrust_table: (n_pc_scale, n_of) vacuum thrust [N].
        mass_flow_table: (n_pc_scale, n_of) mass flow [kg/s].
        exit_area: A_e [m^2].
        pa_max: largest accepted ambient pressure [Pa].
        of_nominal: the O/F used when a query gives none.
    """

    pc_scale_grid: np.ndarray
    of_grid: np.ndarray
    vacuum_thrust_table: np.ndarray
    mass_flow_table: np.ndarray
    exit_area: float
    pa_max: float
    of_nominal: float

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(params, vacuum_thrust_flat, mass_flow_flat) for ``thrust_table_eval``."""
        s, o = self.pc_scale_grid, self.of_grid
        params = np.array(
            [s[0], s[1] - s[0], len(s), o[0], o[1] - o[0], len(o), self.exit_area], dtype=float
        )
        return (
            params,
            np.ascontiguousarray(self.vacuum_thrust_table, dtype=float).ravel(),
            np.ascontiguousarray(self.mass_flow_table, dtype=float).ravel(),
        )

    def _evaluate(self, pa, pc_scale, of):
        of = self.of_nominal if of is None else of
        pa_a, s_a, of_a = np.broadcast_arrays(
            np.asarray(pa, dtype=float),
            np.asarray(pc_scale, dtype=float),
            np.asarray(of, dtype=float),
        )
        for name, arr, lo, hi in (
            ("pc_scale", s_a, self.pc_scale_grid[0], self.pc_scale_grid[-1]),
            ("of", of_a, self.of_grid[0], self.of_grid[-1]),
            ("pa", pa_a, 0.0, self.pa_max),
        ):
            if not np.all(np.isfinite(arr)) or np.any(arr < lo) or np.any(arr > hi):
                raise ValueError(f"{name} must be within the table range [{lo:g}, {hi:g}]")
        params, fvac, mdot = self.arrays()
        shape = pa_a.shape
        out_f = np.empty(pa_a.size)
        out_m = np.empty(pa_a.size)
        _eval_many(
            params,
            fvac,
            mdot,
            pa_a.ravel().copy(),
            s_a.ravel().copy(),
            of_a.ravel().copy(),
            out_f,
            out_m,
        )
        if shape == ():
            return float(out_f[0]), float(out_m[0])
        return out_f.reshape(shape), out_m.reshape(shape)

    def thrust(self, pa, pc_scale=1.0, of=None):
        """Interpolated thrust [N] at ``pa`` [Pa]; ``of`` defaults to the engine's nominal."""
        return self._evaluate(pa, pc_scale, of)[0]

    def mass_flow(self, pc_scale=1.0, of=None):
        """Interpolated mass flow [kg/s]."""
        return self._evaluate(0.0, pc_scale, of)[1]

    def isp(self, pa, pc_scale=1.0, of=None):
        """Interpolated specific impulse at ``pa`` [s]."""
        f, m = self._evaluate(pa, pc_scale, of)
        return f / (m * G0)


def thrust_table_from_yaml(path: str | Path, engine: Engine | None = None) -> ThrustTable:
    """The thrust table of an engine config: its ``thrust_table:`` mapping gives the
    ``pc_scale`` and ``of`` grids as [min, max, n] (defaults of ``Engine.thrust_table``)."""
    import yaml

    data = yaml.safe_load(Path(path).read_text()) or {}
    engine = Engine.from_yaml(path) if engine is None else engine
    spec = data.get("thrust_table", {}) if isinstance(data, dict) else {}
    kwargs = {k: tuple(spec[k]) for k in ("pc_scale", "of") if k in spec}
    return engine.thrust_table(**kwargs)
