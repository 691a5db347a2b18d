"""Propulsion-model sensitivities (thesis section 8.1).

* ``one_at_a_time``: each input ranged over nominal -10 % .. +10 % alone; the minimum and
  maximum deviation [%] of every output from nominal (the layout of thesis Table 8.3).
* ``monte_carlo``: all inputs drawn uniformly within +-10 % together (thesis: 10000 runs);
  histograms of the output deviations (thesis Figs. 8.1-8.9).

Cases: FSSC-12 (thesis Table 8.2 inputs), FSSC-1 (Table 8.4) and the three verification cases of
Table 7.1 (no nozzle size given, so no thrust or mass flow; inputs O/F, pc, area ratio, pa).

Mass flow is ``pc A_t / c*`` (eq. 3.25 with the throat state): choked flow, proportional to
A_t and independent of A_e. The thesis's Tables 8.3 and 8.5 show mass flow proportional to A_e
and independent of A_t; its A_e and A_th columns agree with this module's A_th and A_e columns
respectively (thrust -10.4/+10.4 % and -0.42/+0.38 % for FSSC-12), so we read those two thesis
columns as swapped.
"""

from __future__ import annotations

import csv
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .rocket import rocket_performance
from .thermo import G0

#: Reference ambient pressure of the thesis's sensitivity runs: 15 km (Tables 8.2, 8.4).
PA_15KM = 12111.0


@dataclass(frozen=True)
class SensitivityCase:
    """Nominal inputs of one sensitivity case (SI units).

    ``exit_area``/``throat_area`` [m^2] are given for engines (then the inputs varied are
    of, pc, exit_area, throat_area, pa); without them the area ratio is an input instead.
    """

    name: str
    description: str
    fuel: str
    of: float
    pc: float
    pa: float
    area_ratio: float
    exit_area: float | None = None
    throat_area: float | None = None

    @property
    def has_geometry(self) -> bool:
        return self.exit_area is not None

    @property
    def inputs(self) -> tuple[str, ...]:
        if self.has_geometry:
            return ("of", "pc", "exit_area", "throat_area", "pa")
        return ("of", "pc", "area_ratio", "pa")

    def nominal(self) -> dict[str, float]:
        out = {"of": self.of, "pc": self.pc, "pa": self.pa}
        if self.has_geometry:
            out["exit_area"] = self.exit_area
            out["throat_area"] = self.throat_area
        else:
            out["area_ratio"] = self.area_ratio
        return out


CASES: dict[str, SensitivityCase] = {
    # Thesis Table 8.2 (Daimler-Benz Aerospace 1996a): A_e 4.4488 m^2, area ratio 275.
    "fssc12": SensitivityCase(
        "fssc12",
        "FSSC-12 upper stage, LOX/LH2 (thesis Table 8.2)",
        "LH2",
        7.2,
        244.5e5,
        PA_15KM,
        275.0,
        exit_area=4.4488,
        throat_area=4.4488 / 275.0,
    ),
    # Thesis Table 8.4 (Daimler-Benz Aerospace 1996c).
    "fssc1": SensitivityCase(
        "fssc1",
        "FSSC-1, LOX/LH2 (thesis Table 8.4)",
        "LH2",
        6.6,
        95.0e5,
        PA_15KM,
        1.570322 / 0.104688,
        exit_area=1.570322,
        throat_area=0.104688,
    ),
    # Thesis Table 7.1 (Ponomarenko 2009 test cases); pa as in the thesis's other cases.
    "test1": SensitivityCase(
        "test1", "Test case 1, LOX/LH2 (thesis Table 7.1)", "LH2", 5.5, 10.0e6, PA_15KM, 70.0
    ),
    "test2": SensitivityCase(
        "test2", "Test case 2, LOX/CH4 (thesis Table 7.1)", "CH4", 3.2, 10.0e6, PA_15KM, 70.0
    ),
    "test3": SensitivityCase(
        "test3", "Test case 3, LOX/RP-1 (thesis Table 7.1)", "RP-1", 2.6, 10.0e6, PA_15KM, 70.0
    ),
}

INPUT_LABELS = {
    "of": "OF",
    "pc": "pc",
    "exit_area": "Ae",
    "throat_area": "Ath",
    "area_ratio": "A_ratio",
    "pa": "pa",
}


def evaluate(case: SensitivityCase, **inputs) -> dict[str, np.ndarray]:
    """Outputs of a case for (arrays of) inputs; missing inputs take the nominal value.

    Returns a dict: ``thrust`` [N] and ``mass_flow`` [kg/s] (engine cases only),
    ``thrust_coefficient``, ``isp`` [s] at pa, ``exit_mach``, ``exit_velocity`` [m/s],
    ``pe`` [Pa], ``tc`` [K], and ``x_<species>`` (chamber mole fractions).
    """
    unknown = set(inputs) - set(case.inputs)
    if unknown:
        raise ValueError(f"case {case.name!r} has no inputs {sorted(unknown)}; use {case.inputs}")
    v = {**case.nominal(), **inputs}
    of, pc, pa = np.broadcast_arrays(*(np.asarray(v[k], dtype=float) for k in ("of", "pc", "pa")))
    if case.has_geometry:
        ae = np.asarray(v["exit_area"], dtype=float)
        at = np.asarray(v["throat_area"], dtype=float)
        eps = ae / at
    else:
        eps = np.asarray(v["area_ratio"], dtype=float)
    perf = rocket_performance(case.fuel, of=of, pc=pc, area_ratio=eps, pa=pa)
    out: dict[str, np.ndarray] = {}
    if case.has_geometry:
        mdot = at * perf.mass_flux_throat
        thrust = mdot * perf.isp_vac - pa * ae
        out["thrust"] = thrust
        out["mass_flow"] = mdot
        out["isp"] = thrust / (mdot * G0)
    else:
        out["isp"] = perf.isp / G0
    out["thrust_coefficient"] = perf.thrust_coefficient
    out["exit_mach"] = perf.exit_mach
    out["exit_velocity"] = perf.exit_velocity
    out["pe"] = perf.pe
    out["tc"] = perf.tc
    for name in perf.species:
        out[f"x_{name}"] = perf.mole_fractions[name]
    order = [
        "thrust",
        "mass_flow",
        "thrust_coefficient",
        "isp",
        "exit_mach",
        "exit_velocity",
        "pe",
        "tc",
    ]
    ordered = {k: np.asarray(out[k], dtype=float) for k in order if k in out}
    ordered.update(
        {k: np.asarray(val, dtype=float) for k, val in out.items() if k.startswith("x_")}
    )
    return ordered


def _evaluate_spread(case, spread, **inputs):
    """:func:`evaluate`, with an input that the spread took outside the solver's range named
    as the spread's doing."""
    try:
        return evaluate(case, **inputs)
    except ValueError as exc:
        raise ValueError(
            f"spread {spread:g} takes an input outside the solver's range ({exc}); "
            "use a smaller spread"
        ) from None


@dataclass(frozen=True)
class OatTable:
    """One-at-a-time sensitivities: ``minimum[output][input]`` and ``maximum[...]`` are the
    extreme deviations [%] from nominal over the input range."""

    case: SensitivityCase
    spread: float
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    nominal: dict
    minimum: dict
    maximum: dict

    def rows(self) -> list[list]:
        header = ["output"] + [
            f"{INPUT_LABELS[i]}_{m}" for i in self.inputs for m in ("min", "max")
        ]
        rows = [header]
        for o in self.outputs:
            row = [o]
            for i in self.inputs:
                row += [self.minimum[o][i], self.maximum[o][i]]
            rows.append(row)
        return rows

    def format(self) -> str:
        """Plain-text table in the layout of thesis Table 8.3 (deviations in %)."""
        lines = [f"{self.case.description}: +-{100 * self.spread:g} % one at a time, deviation [%]"]
        head = f"{'':>14}" + "".join(f"{INPUT_LABELS[i]:>20}" for i in self.inputs)
        lines.append(head)
        for o in self.outputs:
            cells = "".join(
                f"{self.minimum[o][i]:>10.3g}{self.maximum[o][i]:>10.3g}" for i in self.inputs
            )
            lines.append(f"{o:>14}{cells}")
        return "\n".join(lines)


def _deviation(values: np.ndarray, nominal: float) -> np.ndarray:
    if nominal == 0.0:
        return np.zeros_like(values)
    return 100.0 * (values / nominal - 1.0)


def one_at_a_time(
    case: SensitivityCase, spread: float = 0.1, n_points: int = 21, progress: Callable | None = None
) -> OatTable:
    """Range each input over nominal*(1-spread) .. nominal*(1+spread) alone (``n_points``)."""
    if not 0.0 < spread < 1.0:
        raise ValueError(f"spread must satisfy 0 < spread < 1, got {spread!r}")
    if n_points < 2:
        raise ValueError(f"n_points must be >= 2, got {n_points!r}")
    nominal = {k: float(v) for k, v in evaluate(case).items()}
    factors = np.linspace(1.0 - spread, 1.0 + spread, n_points)
    mins: dict = {o: {} for o in nominal}
    maxs: dict = {o: {} for o in nominal}
    nom_in = case.nominal()
    for inp in case.inputs:
        res = _evaluate_spread(case, spread, **{inp: nom_in[inp] * factors})
        for o, vals in res.items():
            dev = _deviation(np.broadcast_to(vals, factors.shape), nominal[o])
            mins[o][inp] = float(dev.min())
            maxs[o][inp] = float(dev.max())
        if progress is not None:
            progress(1)
    return OatTable(case, spread, case.inputs, tuple(nominal), nominal, mins, maxs)


@dataclass(frozen=True)
class MonteCarloResult:
    """Inputs drawn and outputs of a Monte Carlo run; ``deviation[output]`` in %."""

    case: SensitivityCase
    spread: float
    inputs: dict
    outputs: dict
    nominal: dict
    deviation: dict = field(repr=False)


def monte_carlo(
    case: SensitivityCase,
    n_runs: int = 10000,
    spread: float = 0.1,
    rng: np.random.Generator | int | None = 0,
    chunk: int = 1000,
    progress: Callable | None = None,
) -> MonteCarloResult:
    """All inputs uniform in nominal*(1 +- spread) together; ``n_runs`` cases in batches."""
    if int(n_runs) < 1:
        raise ValueError(f"n_runs must be >= 1, got {n_runs!r}")
    if not 0.0 < spread < 1.0:
        raise ValueError(f"spread must satisfy 0 < spread < 1, got {spread!r}")
    n_runs = int(n_runs)
    rng = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    nom_in = case.nominal()
    draws = {k: nom_in[k] * rng.uniform(1.0 - spread, 1.0 + spread, n_runs) for k in case.inputs}
    nominal = {k: float(v) for k, v in evaluate(case).items()}
    parts: dict = {o: [] for o in nominal}
    for start in range(0, n_runs, chunk):
        sl = slice(start, min(start + chunk, n_runs))
        res = _evaluate_spread(case, spread, **{k: v[sl] for k, v in draws.items()})
        for o, vals in res.items():
            parts[o].append(np.broadcast_to(vals, (sl.stop - sl.start,)))
        if progress is not None:
            progress(sl.stop - sl.start)
    outputs = {o: np.concatenate(p) for o, p in parts.items()}
    dev = {o: _deviation(outputs[o], nominal[o]) for o in outputs}
    return MonteCarloResult(case, spread, draws, outputs, nominal, dev)


_GROUPS = {
    "thrust": ("thrust", "mass_flow"),
    "rocket": ("thrust_coefficient", "isp", "exit_mach", "exit_velocity", "pe", "tc"),
}


def plot_histograms(result: MonteCarloResult, out_dir: Path) -> list[Path]:
    """Histograms of the deviations [%] (thesis Figs. 8.1-8.3); returns the PNG paths."""
    from matplotlib.figure import Figure

    out_dir = Path(out_dir)
    groups = {g: [o for o in outs if o in result.deviation] for g, outs in _GROUPS.items()}
    groups["mole_fractions"] = [o for o in result.deviation if o.startswith("x_")]
    paths = []
    for group, outs in groups.items():
        if not outs:
            continue
        ncol = min(3, len(outs))
        nrow = -(-len(outs) // ncol)
        fig = Figure(figsize=(4.0 * ncol, 3.0 * nrow))
        axes = fig.subplots(nrow, ncol, squeeze=False)
        for ax, o in zip(axes.flat, outs, strict=False):
            ax.hist(result.deviation[o], bins=50, color="tab:blue", alpha=0.8)
            ax.set_xlabel(f"{o} deviation [%]")
            ax.set_ylabel("runs")
        for ax in list(axes.flat)[len(outs) :]:
            ax.set_visible(False)
        n = len(next(iter(result.deviation.values())))
        fig.suptitle(f"{result.case.description}: {n} runs, inputs +-{100 * result.spread:g} %")
        fig.subplots_adjust(left=0.08, right=0.98, bottom=0.1, top=0.9, wspace=0.3, hspace=0.5)
        path = out_dir / f"{result.case.name}_mc_{group}.png"
        fig.savefig(path, dpi=100)
        paths.append(path)
    return paths


def write_report(
    case_name: str,
    out_dir: str | Path,
    n_runs: int = 10000,
    spread: float = 0.1,
    seed: int = 0,
    n_points: int = 21,
    show_progress: bool = True,
) -> tuple[OatTable, MonteCarloResult, list[Path]]:
    """OAT table and Monte Carlo for one case, written as CSV + PNG into ``out_dir``."""
    if case_name not in CASES:
        raise ValueError(f"case must be one of {sorted(CASES)}, got {case_name!r}")
    case = CASES[case_name]
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    bar = None
    if show_progress:
        from tqdm import tqdm

        bar = tqdm(total=len(case.inputs) + int(n_runs), desc=case_name, unit="case")
    update = bar.update if bar is not None else None
    try:
        table = one_at_a_time(case, spread, n_points, progress=update)
        mc = monte_carlo(case, n_runs, spread, seed, progress=update)
    finally:
        if bar is not None:
            bar.close()
    paths = []
    p = out_dir / f"{case_name}_oat.csv"
    with p.open("w", newline="") as fh:
        csv.writer(fh).writerows(table.rows())
    paths.append(p)
    p = out_dir / f"{case_name}_mc.csv"
    with p.open("w", newline="") as fh:
        w = csv.writer(fh)
        ins, outs = list(mc.inputs), list(mc.outputs)
        w.writerow(ins + outs)
        cols = [mc.inputs[k] for k in ins] + [mc.outputs[k] for k in outs]
        w.writerows(np.column_stack(cols).tolist())
    paths.append(p)
    paths += plot_histograms(mc, out_dir)
    return table, mc, paths
