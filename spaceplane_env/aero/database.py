"""HORUS-2B-structured aerodynamic database for FSSC-12 (thesis Appendix A).

Structure (Table A.1, eqs. A.1 without the altitude correction Delta C_D,h, see below)::

    CD = CD0 + dCD_el(de_l) + dCD_el(de_r) + dCD_rl(dr_l) + dCD_rl(dr_r) + dCD_b(db)
    CS = dCS_el(de_l) - dCS_el(de_r) + dCS_rl(dr_l) - dCS_rl(dr_r)
         + [CS_beta + dCSbeta_el(de_l) + dCSbeta_el(de_r)] beta
    CL = CL0 + dCL_el(de_l) + dCL_el(de_r) + dCL_b(db)
    Cl = dCl_el(de_l) - dCl_el(de_r) + Cl_beta beta
    Cm = Cm0 + dCm_el(de_l) + dCm_el(de_r) + dCm_b(db)
    Cn = dCn_el(de_l) - dCn_el(de_r) + dCn_rl(dr_l) - dCn_rl(dr_r)
         + [Cn_beta + dCnbeta_rl(dr_l) + dCnbeta_rl(dr_r)] beta

every term a function of (alpha, M) or (alpha, delta, M). Only the left elevon and the left
rudder are tabulated; the right-hand ones follow from the symmetry conditions of Table A.2
(D, L, m and the beta-derivatives equal; S, l, n opposite). Deflection inputs:
``de_l = delta_e + delta_a``, ``de_r = delta_e - delta_a`` (trailing edge down positive, so
positive delta_a rolls right); the rudders deflect outward only (Table A.3: 0..40 deg):
``dr_l = max(delta_r, 0)``, ``dr_r = max(-delta_r, 0)`` (positive delta_r moves the left
rudder's trailing edge to the left: nose left).

Axes and signs: CD, CS, CL in the aerodynamic frame with ``F_A = -(D, S, L) qbar S_ref``
(thesis eq. 5.4; CS positive pushes toward -Y_A, i.e. to the left). Cl, Cm, Cn in body axes
(X forward, Y right, Z down) about the moment reference point ``reference.r_mrp_b``;
Cl, Cn normalised with b_ref, Cm with c_ref (eq. 5.2). Beta derivatives per rad.

Data files (``spaceplane_env/aero/data``, one CSV per term, named as above): comment lines
starting with ``#`` (provenance; ``# unit: 1/deg`` or ``1/rad`` is required on the five beta
derivative files), then a header row ``alpha_deg[,delta_deg],M<mach>,M<mach>,...`` and one
row per (delta, alpha) node: a full rectangular grid, any spacing, any number of Mach columns.
The loader reads whatever grid it finds, so a transcription of Mooij (1995) replaces a file
without code changes. Files with other names are listed in ``ignored_files``.

Interpolation: monotone cubic Hermite (PCHIP, thesis section 7.2.2) along Mach, then delta,
then alpha (linear where an axis has two nodes). Queries outside a table's grid are clamped to
its edge and flagged (``out_of_range`` in the result, counted in ``out_of_range_count``); they
are never extrapolated.

Not modelled: Delta C_D,h = f(alpha, h), Mooij's viscous altitude correction (not public, and
the inviscid Newtonian estimate has nothing to say about it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np
import yaml
from scipy.interpolate import PchipInterpolator

from spaceplane_env.resources import config_path, resolve

DATA_DIR = Path(__file__).resolve().parent / "data"

COEFFS_2D = ("CD0", "CL0", "Cm0", "CS_beta", "Cl_beta", "Cn_beta")
COEFFS_ELEVON = ("dCD_el", "dCS_el", "dCL_el", "dCl_el", "dCm_el", "dCn_el", "dCSbeta_el")
COEFFS_RUDDER = ("dCD_rl", "dCS_rl", "dCn_rl", "dCnbeta_rl")
COEFFS_FLAP = ("dCD_b", "dCL_b", "dCm_b")
COEFFS_3D = COEFFS_ELEVON + COEFFS_RUDDER + COEFFS_FLAP
REQUIRED = COEFFS_2D + COEFFS_3D
DERIVATIVES = ("CS_beta", "Cl_beta", "Cn_beta", "dCSbeta_el", "dCnbeta_rl")

# Kernel table layout: column 0 alpha knot [rad]; coefficient j has its value in column
# 1 + 2 j and its d/dalpha [1/rad] in column 2 + 2 j. The first six match
# spaceplane_env.dynamics.layout (AC_CD ... AC_CN_BETA); the last three carry the
# zero-sideslip side force, roll and yaw of asymmetric deflections (zero when
# delta_a = delta_r = 0).
KERNEL_COEFFICIENTS = ("CD", "CL", "Cm", "CS_beta", "Cl_beta", "Cn_beta", "CS0", "Cl0", "Cn0")
K_CD, K_CL, K_CM, K_CS_BETA, K_CL_BETA, K_CN_BETA, K_CS0, K_CL0, K_CN0 = range(9)
KERNEL_COLS = 1 + 2 * len(KERNEL_COEFFICIENTS)


def pchip_slopes(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Node derivatives of the monotone cubic Hermite (Fritsch-Carlson, as scipy's
    ``PchipInterpolator``) of ``y`` along axis 0; ``x`` strictly increasing, >= 2 nodes."""
    h = np.diff(x).reshape((-1,) + (1,) * (y.ndim - 1))
    m = np.diff(y, axis=0) / h
    if x.size == 2:
        return np.concatenate([m, m], axis=0)
    d = np.zeros_like(y, dtype=np.float64)
    sm = np.sign(m)
    flat = (sm[1:] != sm[:-1]) | (m[1:] == 0.0) | (m[:-1] == 0.0)
    w1 = 2.0 * h[1:] + h[:-1]
    w2 = h[1:] + 2.0 * h[:-1]
    with np.errstate(divide="ignore", invalid="ignore"):
        whmean = (w1 / m[:-1] + w2 / m[1:]) / (w1 + w2)
        inner = np.where(flat, 0.0, 1.0 / whmean)
    d[1:-1] = inner

    def edge(h0, h1, m0, m1):
        e = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
        e = np.where(np.sign(e) != np.sign(m0), 0.0, e)
        return np.where((np.sign(m0) != np.sign(m1)) & (np.abs(e) > 3.0 * np.abs(m0)), 3.0 * m0, e)

    d[0] = edge(h[0], h[1], m[0], m[1])
    d[-1] = edge(h[-1], h[-2], m[-1], m[-2])
    return d


def hermite(x: np.ndarray, y: np.ndarray, d: np.ndarray, xq) -> np.ndarray:
    """Cubic Hermite with node values ``y`` and slopes ``d`` (axis 0) on the grid ``x``, at
    ``xq`` in the grid: one query (``y`` may have more axes), or an array of queries (``y``,
    ``d`` one-dimensional)."""
    i = np.clip(np.searchsorted(x, xq, side="right") - 1, 0, x.size - 2)
    h = x[i + 1] - x[i]
    s = (xq - x[i]) / h
    s2, s3 = s * s, s * s * s
    return (
        (2 * s3 - 3 * s2 + 1) * y[i]
        + (s3 - 2 * s2 + s) * h * d[i]
        + (-2 * s3 + 3 * s2) * y[i + 1]
        + (s3 - s2) * h * d[i + 1]
    )


def _pchip_along(x: np.ndarray, y: np.ndarray, xq: float, slopes=None) -> np.ndarray:
    """PCHIP of ``y`` along axis 0 at ``xq`` (inside [x0, x-1]); 1 node: constant."""
    if x.size == 1:
        return y[0]
    d = pchip_slopes(x, y) if slopes is None else slopes
    return hermite(x, y, d, xq)


def _clamp(x: np.ndarray, xq: float) -> tuple[float, bool]:
    lo, hi = float(x[0]), float(x[-1])
    if xq < lo:
        return lo, True
    if xq > hi:
        return hi, True
    return xq, False


def _alpha_values_slopes(alpha: np.ndarray, y: np.ndarray, aq: np.ndarray):
    """Values and d/dalpha of the alpha-PCHIP of ``y`` at nodes ``aq`` (inside the grid)."""
    if alpha.size == 1:
        return np.full(aq.shape, y[0]), np.zeros(aq.shape)
    if aq.shape == alpha.shape and np.array_equal(aq, alpha):
        return y.copy(), pchip_slopes(alpha, y)
    p = PchipInterpolator(alpha, y)
    return p(aq), p.derivative()(aq)


@dataclass(frozen=True)
class CoefficientTable:
    """One term of Table A.1 on its grid. Angles in rad, derivatives per rad.

    ``values`` has shape (n_delta, n_alpha, n_mach); n_delta = 1 for f(alpha, M).
    """

    name: str
    alpha_rad: np.ndarray
    delta_rad: np.ndarray | None
    mach: np.ndarray
    values: np.ndarray
    metadata: dict
    path: str
    mach_slopes: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        # values are fixed once read: the Mach-direction slopes are computed once
        v = np.moveaxis(self.values, 2, 0)
        sl = pchip_slopes(self.mach, v) if self.mach.size > 1 else np.zeros_like(v)
        object.__setattr__(self, "mach_slopes", sl)

    @classmethod
    def read(cls, path: str | Path, name: str | None = None) -> CoefficientTable:
        """Parse one CSV data file (format in the module docstring)."""
        path = Path(path)
        name = name or path.stem
        meta: dict[str, str] = {}
        comments: list[str] = []
        rows: list[list[str]] = []
        header: list[str] | None = None
        with open(path) as fh:
            for line in fh:
                s = line.strip()
                if not s:
                    continue
                if s.startswith("#"):
                    body = s.lstrip("#").strip()
                    comments.append(body)
                    if ":" in body:
                        k, v = body.split(":", 1)
                        meta.setdefault(k.strip().lower(), v.strip())
                    continue
                cells = [c.strip() for c in s.split(",")]
                if header is None:
                    header = cells
                else:
                    rows.append(cells)
        if header is None or not rows:
            raise ValueError(f"{path}: no header row or no data rows")
        if header[0] != "alpha_deg":
            raise ValueError(f"{path}: first column must be alpha_deg, got {header[0]!r}")
        has_delta = len(header) > 1 and header[1] == "delta_deg"
        if name in COEFFS_3D and not has_delta:
            raise ValueError(f"{path}: {name} is f(alpha, delta, M): needs a delta_deg column")
        if name in COEFFS_2D and has_delta:
            raise ValueError(f"{path}: {name} is f(alpha, M): must not have a delta_deg column")
        m0 = 2 if has_delta else 1
        mach_cols = header[m0:]
        if not mach_cols or not all(c.upper().startswith("M") for c in mach_cols):
            raise ValueError(f"{path}: columns after the keys must be M<mach>, got {mach_cols}")
        mach = np.array([float(c[1:]) for c in mach_cols])
        if any(len(r) != len(header) for r in rows):
            raise ValueError(f"{path}: every row must have {len(header)} cells like the header")
        try:
            data = np.array([[float(c) for c in r] for r in rows])
        except ValueError as exc:
            raise ValueError(f"{path}: non-numeric cell ({exc})") from None
        if not np.all(np.isfinite(data)):
            raise ValueError(f"{path}: all cells must be finite numbers (no NaN holes)")
        if np.any(np.diff(mach) <= 0.0):
            raise ValueError(f"{path}: Mach columns must increase strictly")
        alpha = np.unique(data[:, 0])
        delta = np.unique(data[:, 1]) if has_delta else np.array([0.0])
        n_d, n_a = delta.size, alpha.size
        if data.shape[0] != n_d * n_a:
            raise ValueError(
                f"{path}: grid is not rectangular ({data.shape[0]} rows for {n_d} deflections "
                f"x {n_a} angles of attack)"
            )
        values = np.full((n_d, n_a, mach.size), np.nan)
        ia = np.searchsorted(alpha, data[:, 0])
        idd = np.searchsorted(delta, data[:, 1]) if has_delta else np.zeros(len(data), int)
        values[idd, ia, :] = data[:, m0:]
        if np.any(np.isnan(values)):
            raise ValueError(f"{path}: duplicate (delta, alpha) rows")
        scale = 1.0
        if name in DERIVATIVES:
            unit = meta.get("unit", "").replace(" ", "").lower()
            if unit in ("1/rad", "/rad", "perrad"):
                scale = 1.0
            elif unit in ("1/deg", "/deg", "perdeg"):
                scale = 180.0 / math.pi
            else:
                raise ValueError(f"{path}: derivative file needs '# unit: 1/rad' or '1/deg'")
        meta["comments"] = "\n".join(comments)
        return cls(
            name=name,
            alpha_rad=np.radians(alpha),
            delta_rad=np.radians(delta) if has_delta else None,
            mach=mach,
            values=values * scale,
            metadata=meta,
            path=str(path),
        )

    def along_alpha(self, mach: float, delta: float = 0.0) -> tuple[np.ndarray, bool]:
        """Node values along this table's alpha grid at (mach, delta [rad]), clamped."""
        m, f1 = _clamp(self.mach, mach)
        v = _pchip_along(self.mach, np.moveaxis(self.values, 2, 0), m, self.mach_slopes)
        f2 = False
        if self.delta_rad is not None:
            d, f2 = _clamp(self.delta_rad, delta)
            v = _pchip_along(self.delta_rad, v, d)
        else:
            v = v[0]
        return np.asarray(v, dtype=np.float64), (f1 or f2)

    def __call__(self, mach: float, alpha: float, delta: float = 0.0) -> tuple[float, bool]:
        """Interpolated value at (mach, alpha [rad], delta [rad]) and the clamped flag."""
        v, flag = self.along_alpha(mach, delta)
        a, f3 = _clamp(self.alpha_rad, alpha)
        return float(_pchip_along(self.alpha_rad, v, a)), (flag or f3)

    @property
    def ranges(self) -> dict[str, tuple[float, float]]:
        """Grid extent: alpha/delta in deg, Mach."""
        r = {
            "alpha_deg": (math.degrees(self.alpha_rad[0]), math.degrees(self.alpha_rad[-1])),
            "mach": (float(self.mach[0]), float(self.mach[-1])),
        }
        if self.delta_rad is not None:
            r["delta_deg"] = (math.degrees(self.delta_rad[0]), math.degrees(self.delta_rad[-1]))
        return r


@dataclass(frozen=True)
class AeroReference:
    """Reference values: s_ref [m^2], b_ref, c_ref [m], r_mrp_b (3,) body frame [m]."""

    s_ref: float
    b_ref: float
    c_ref: float
    r_mrp_b: tuple[float, float, float]

    def __post_init__(self):
        for k in ("s_ref", "b_ref", "c_ref"):
            v = getattr(self, k)
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f"reference.{k} must be a finite number > 0, got {v}")
        if len(self.r_mrp_b) != 3 or not all(math.isfinite(v) for v in self.r_mrp_b):
            raise ValueError("reference.r_mrp_b_m must be 3 finite numbers [m]")

    @classmethod
    def from_yaml(cls, path: str | Path | None = None) -> AeroReference:
        path = resolve(path) if path is not None else config_path("aero_fssc12.yaml")
        with open(path) as fh:
            raw = yaml.safe_load(fh)
        ref = raw.get("reference") if isinstance(raw, dict) else None
        if not isinstance(ref, dict):
            raise ValueError(f"{path}: missing the 'reference' mapping")
        for k in ("s_ref_m2", "b_ref_m", "c_ref_m", "r_mrp_b_m"):
            if k not in ref:
                raise ValueError(f"{path}: missing the field 'reference.{k}'")
        return cls(
            s_ref=float(ref["s_ref_m2"]),
            b_ref=float(ref["b_ref_m"]),
            c_ref=float(ref["c_ref_m"]),
            r_mrp_b=tuple(float(v) for v in ref["r_mrp_b_m"]),
        )


class AeroCoefficients(NamedTuple):
    """Total coefficients: forces in aero axes (eq. 5.4 signs), moments in body axes at MRP."""

    CL: float
    CD: float
    CS: float
    Cl: float
    Cm: float
    Cn: float
    out_of_range: bool


@dataclass(frozen=True)
class AeroKernelArrays:
    """Pre-interpolated tables at one Mach (and fixed deflections) for the compiled plant.

    ``table`` (n_alpha, KERNEL_COLS) float64, C-contiguous: column 0 alpha [rad], then value
    and d/dalpha of each of KERNEL_COEFFICIENTS (forces in aero axes, moments in body axes
    about the MRP, beta derivatives per rad). ``out_of_range``: the Mach number or a deflection
    was clamped while building it.
    """

    mach: float
    alpha_rad: np.ndarray
    table: np.ndarray
    n_alpha: int
    out_of_range: bool


def _finite(name: str, v) -> float:
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a finite number, got {v!r}") from None
    if not math.isfinite(x):
        raise ValueError(f"{name} must be a finite number, got {v!r}")
    return x


@dataclass
class AeroDatabase:
    """The Table A.1 database: coefficient tables plus reference values."""

    tables: dict[str, CoefficientTable]
    reference: AeroReference
    directory: Path
    ignored_files: tuple[str, ...] = ()
    out_of_range_count: int = field(default=0)

    @classmethod
    def load(
        cls, directory: str | Path | None = None, config: str | Path | None = None
    ) -> AeroDatabase:
        """Read every term of Table A.1 from ``directory`` (default: the package's data).

        ``config``: YAML with the ``reference`` block (default ``configs/aero_fssc12.yaml``).
        Raises ValueError naming a missing or malformed file.
        """
        directory = Path(directory) if directory is not None else DATA_DIR
        if not directory.is_dir():
            raise ValueError(f"directory {directory} does not exist")
        tables: dict[str, CoefficientTable] = {}
        ignored = []
        for p in sorted(directory.glob("*.csv")):
            if p.stem in REQUIRED:
                tables[p.stem] = CoefficientTable.read(p)
            else:
                ignored.append(p.name)
        missing = [n for n in REQUIRED if n not in tables]
        if missing:
            raise ValueError(f"{directory}: missing data files {[m + '.csv' for m in missing]}")
        return cls(
            tables=tables,
            reference=AeroReference.from_yaml(config),
            directory=directory,
            ignored_files=tuple(ignored),
        )

    def reset_out_of_range_count(self) -> None:
        self.out_of_range_count = 0

    @staticmethod
    def surface_deflections(delta_e, delta_a, delta_r):
        """(de_l, de_r, dr_l, dr_r) [rad] from the symmetric/differential commands."""
        return (
            delta_e + delta_a,
            delta_e - delta_a,
            max(delta_r, 0.0),
            max(-delta_r, 0.0),
        )

    def coefficients(
        self,
        mach: float,
        alpha: float,
        beta: float = 0.0,
        delta_e: float = 0.0,
        delta_a: float = 0.0,
        delta_r: float = 0.0,
        delta_b: float = 0.0,
    ) -> AeroCoefficients:
        """Total coefficients (eqs. A.1). Angles in rad. Clamped queries are flagged."""
        mach = _finite("mach", mach)
        alpha = _finite("alpha", alpha)
        beta = _finite("beta", beta)
        delta_e = _finite("delta_e", delta_e)
        delta_a = _finite("delta_a", delta_a)
        delta_r = _finite("delta_r", delta_r)
        delta_b = _finite("delta_b", delta_b)
        de_l, de_r, dr_l, dr_r = self.surface_deflections(delta_e, delta_a, delta_r)
        t = self.tables
        flags = []

        def f(name, delta=0.0):
            v, fl = t[name](mach, alpha, delta)
            flags.append(fl)
            return v

        def pair(name, d_l, d_r, sign):
            # Table A.2: right surface = left surface evaluated at its own deflection, with
            # the sign of S, l, n reversed
            return f(name, d_l) + sign * f(name, d_r)

        cd = (
            f("CD0")
            + pair("dCD_el", de_l, de_r, 1.0)
            + pair("dCD_rl", dr_l, dr_r, 1.0)
            + f("dCD_b", delta_b)
        )
        cs = (
            pair("dCS_el", de_l, de_r, -1.0)
            + pair("dCS_rl", dr_l, dr_r, -1.0)
            + (f("CS_beta") + pair("dCSbeta_el", de_l, de_r, 1.0)) * beta
        )
        cl_lift = f("CL0") + pair("dCL_el", de_l, de_r, 1.0) + f("dCL_b", delta_b)
        c_roll = pair("dCl_el", de_l, de_r, -1.0) + f("Cl_beta") * beta
        c_pitch = f("Cm0") + pair("dCm_el", de_l, de_r, 1.0) + f("dCm_b", delta_b)
        c_yaw = (
            pair("dCn_el", de_l, de_r, -1.0)
            + pair("dCn_rl", dr_l, dr_r, -1.0)
            + (f("Cn_beta") + pair("dCnbeta_rl", dr_l, dr_r, 1.0)) * beta
        )
        oor = any(flags)
        if oor:
            self.out_of_range_count += 1
        return AeroCoefficients(cl_lift, cd, cs, c_roll, c_pitch, c_yaw, oor)

    def kernel_arrays(
        self,
        mach: float,
        delta_e: float = 0.0,
        delta_a: float = 0.0,
        delta_r: float = 0.0,
        delta_b: float = 0.0,
    ) -> AeroKernelArrays:
        """Tables along alpha at this Mach and these (fixed) deflections [rad] for the plant.

        The alpha grid is the union of the files' grids (the shipped files share one, and then
        the kernel's cubic Hermite reproduces :meth:`coefficients` exactly).
        """
        mach = _finite("mach", mach)
        de_l, de_r, dr_l, dr_r = self.surface_deflections(
            _finite("delta_e", delta_e), _finite("delta_a", delta_a), _finite("delta_r", delta_r)
        )
        delta_b = _finite("delta_b", delta_b)
        alpha = np.unique(np.concatenate([t.alpha_rad for t in self.tables.values()]))
        n = alpha.size
        acc = np.zeros((len(KERNEL_COEFFICIENTS), 2, n))
        flags = []

        def add(k, name, delta=0.0, sign=1.0):
            tab = self.tables[name]
            v, fl = tab.along_alpha(mach, delta)
            flags.append(fl)
            val, slope = _alpha_values_slopes(tab.alpha_rad, v, alpha)
            acc[k, 0] += sign * val
            acc[k, 1] += sign * slope

        add(K_CD, "CD0")
        for d in (de_l, de_r):
            add(K_CD, "dCD_el", d)
            add(K_CL, "dCL_el", d)
            add(K_CM, "dCm_el", d)
            add(K_CS_BETA, "dCSbeta_el", d)
        for d, s in ((de_l, 1.0), (de_r, -1.0)):
            add(K_CS0, "dCS_el", d, s)
            add(K_CL0, "dCl_el", d, s)
            add(K_CN0, "dCn_el", d, s)
        for d, s in ((dr_l, 1.0), (dr_r, -1.0)):
            add(K_CD, "dCD_rl", d)
            add(K_CS0, "dCS_rl", d, s)
            add(K_CN0, "dCn_rl", d, s)
            add(K_CN_BETA, "dCnbeta_rl", d)
        add(K_CD, "dCD_b", delta_b)
        add(K_CL, "CL0")
        add(K_CL, "dCL_b", delta_b)
        add(K_CM, "Cm0")
        add(K_CM, "dCm_b", delta_b)
        add(K_CS_BETA, "CS_beta")
        add(K_CL_BETA, "Cl_beta")
        add(K_CN_BETA, "Cn_beta")
        table = np.empty((n, KERNEL_COLS))
        table[:, 0] = alpha
        for k in range(len(KERNEL_COEFFICIENTS)):
            table[:, 1 + 2 * k] = acc[k, 0]
            table[:, 2 + 2 * k] = acc[k, 1]
        return AeroKernelArrays(
            mach=mach,
            alpha_rad=alpha.copy(),
            table=np.ascontiguousarray(table),
            n_alpha=n,
            out_of_range=any(flags),
        )
