"""The env's view of the plant: flat nominal rows of one design point, built once and cached.

Everything here comes from :class:`spaceplane_env.dynamics.Plant` (the shared compiled plant);
the env adds only the allocation constants of the thesis's actuator assignment.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from spaceplane_env.allocation import EngineGeometry, engine_geometry
from spaceplane_env.dynamics import layout as L
from spaceplane_env.envs import layout as EL


@dataclass(frozen=True)
class VehicleRows:
    """Nominal vehicle at one design point, as flat arrays for the kernel."""

    mach: float
    qbar_pa: float
    alpha_ref_rad: float
    params: np.ndarray  # (N_PARAM,)
    aero_table: np.ndarray  # (n_alpha, AT_COLS)
    mass_table: np.ndarray  # flat
    x0: np.ndarray  # trimmed initial state
    u_trim: np.ndarray  # (7,)
    alloc_consts: np.ndarray  # (N_AC,)
    engine_positions_b: np.ndarray  # (3, 3)
    com_b: np.ndarray  # (3,)
    gimbal_limit_rad: float
    control_dt_s: float
    geometry: EngineGeometry  # of the nominal vehicle
    plant: object  # the Plant (python-level model functions for controllers)
    slosh_mass_kg: np.ndarray  # (n_modes,) slosh masses (empty without slosh)
    slosh_pos_b: np.ndarray  # (n_modes, 3) rest positions [m]
    slosh_dirs_b: np.ndarray  # (n_modes, 2, 3) unit displacement directions
    trim_moment_b: np.ndarray  # (3,) control moment that holds the trim attitude [N m]


def allocation_constants(geometry) -> np.ndarray:
    """Row of the compiled thesis assignment (see :func:`_kernels.thesis_allocate`)."""
    ac = np.zeros(EL.N_AC)
    ac[EL.AC_MMAX : EL.AC_MMAX + 3] = geometry.moment_max_b(roll_tvc=False)
    zero = np.zeros(L.N_CONTROL)
    m0 = geometry.moment_b(zero)
    jac = geometry.jacobian(zero)
    ac[EL.AC_M0Y], ac[EL.AC_M0Z] = m0[1], m0[2]
    ac[EL.AC_DE] = float(np.sum(jac[1, 0:6:2]))
    ac[EL.AC_DP] = float(np.sum(jac[2, 1:6:2]))
    ac[EL.AC_LIM : EL.AC_LIM + 6 : 2] = geometry.eps_max_rad
    ac[EL.AC_LIM + 1 : EL.AC_LIM + 6 : 2] = geometry.psi_max_rad
    ac[EL.AC_RCS] = geometry.rcs_max_nm
    return ac


_CACHE: dict[tuple, VehicleRows] = {}


def build_vehicle(mach: float, slosh: bool = False, plant_config=None) -> VehicleRows:
    """The nominal plant at ``mach``, flattened for the env; cached per process (the rows are
    never written: every env copies them into its own batch arrays)."""
    key = (round(float(mach), 9), bool(slosh), None if plant_config is None else str(plant_config))
    rows = _CACHE.get(key)
    if rows is None:
        rows = _build_vehicle(*key)
        for arr in (
            rows.params,
            rows.aero_table,
            rows.mass_table,
            rows.x0,
            rows.u_trim,
            rows.alloc_consts,
        ):
            arr.setflags(write=False)
        _CACHE[key] = rows
    return rows


def _build_vehicle(mach: float, slosh: bool, plant_config) -> VehicleRows:
    from spaceplane_env.dynamics import Plant

    plant = Plant.from_config(float(mach), plant_config, slosh=bool(slosh))
    x0 = np.ascontiguousarray(plant.initial_state(trimmed=True), dtype=np.float64)
    u_trim = np.zeros(L.N_CONTROL)
    u_trim[:6] = x0[L.X_GIMBAL : L.X_GIMBAL + 6]
    geometry = engine_geometry(plant, x0)
    P = plant.params
    pos = np.array(
        [
            P[L.P_ENG + i * L.ENG_STRIDE + L.E_POS : L.P_ENG + i * L.ENG_STRIDE + L.E_POS + 3]
            for i in range(L.N_ENGINES)
        ]
    )
    lim = float(max(geometry.eps_max_rad.max(), geometry.psi_max_rad.max()))
    n_modes = (plant.n_x - L.N_RIGID) // 4
    s_mass, s_pos, s_dirs = np.zeros(0), np.zeros((0, 3)), np.zeros((0, 2, 3))
    if n_modes > 0:
        # The plant appends its slosh block [n, mass, pos, dirs, k, c] to the mass table.
        blk = plant.mass_table[-(1 + 14 * n_modes) :]
        if int(blk[0]) == n_modes:
            o = 1
            s_mass = blk[o : o + n_modes].copy()
            o += n_modes
            s_pos = blk[o : o + 3 * n_modes].reshape(n_modes, 3).copy()
            o += 3 * n_modes
            s_dirs = blk[o : o + 6 * n_modes].reshape(n_modes, 2, 3).copy()
    return VehicleRows(
        mach=float(P[L.P_MACH]),
        qbar_pa=float(P[L.P_QBAR]),
        alpha_ref_rad=float(x0[L.X_ALPHA]),
        params=P.copy(),
        aero_table=plant.aero_table.copy(),
        mass_table=plant.mass_table.copy(),
        x0=x0,
        u_trim=u_trim,
        alloc_consts=allocation_constants(geometry),
        engine_positions_b=pos,
        com_b=np.asarray(plant.com_b(x0), dtype=float),
        gimbal_limit_rad=lim,
        control_dt_s=float(plant.control_dt_s),
        geometry=geometry,
        plant=plant,
        slosh_mass_kg=s_mass,
        slosh_pos_b=s_pos,
        slosh_dirs_b=s_dirs,
        trim_moment_b=-np.asarray(plant.aero_moment_b(x0), dtype=float),
    )


def step_function(n: int, n_x: int = L.N_RIGID, lockstep: bool = False):
    """The batch driver of the plant kernel for ``n`` vehicles with ``n_x`` states: serial for
    small batches, parallel from the plant's ``parallel_min_batch(n_x, lockstep)`` on
    (``lockstep``: slosh rows stepped in lockstep groups, whose threads must fill them). Both
    call the plant's per-vehicle :func:`~spaceplane_env.dynamics.integrator.advance`."""
    from spaceplane_env.dynamics import batch, drivers

    if n >= drivers.parallel_min_batch(n_x, lockstep=lockstep):
        return drivers.step_batch_threads
    return batch.step_batch_indexed_serial


#: How the env steps its rows (:func:`step_path`).
PATH_SERIAL, PATH_ROWS, PATH_PLANT = "serial", "rows", "plant"
STEP_PATHS = (PATH_SERIAL, PATH_ROWS, PATH_PLANT)
#: The env's crossovers between its three paths, rigid or slosh in lockstep, where the plant's
#: GIL-free workers run (measured side by side with ``benchmarks/bench_train.py``'s stepping
#: table): below ``PLANT_PATH_MIN_ROWS`` a worker woken between the env's Python parts costs
#: more than its half of the plant saves; from ``ROWS_PATH_MIN_ROWS`` on the serial passes
#: before and after the plant cost more than the Python workers' hand-over, which split them
#: too.
PLANT_PATH_MIN_ROWS = 48
ROWS_PATH_MIN_ROWS = 256


def step_path(n: int, n_x: int = L.N_RIGID, lockstep: bool = False) -> str:
    """How the env steps ``n`` rows with ``n_x`` states (``lockstep``: slosh in the plant's
    lockstep groups):

    - ``"plant"``: the env's bookkeeping before and after the plant in two serial compiled
      passes (``_kernels.pre_rows``, ``post_rows``) around the plant's own threaded batch step,
      whose workers never take the GIL (:mod:`spaceplane_env.dynamics.native_rows`). Only where
      those workers run, and only where the plant's batch step does each row's arithmetic as
      the env's row by row does (rigid vehicles, or slosh in lockstep groups: the plant's
      batch step puts every slosh batch in lockstep groups); for ``PLANT_PATH_MIN_ROWS <= n <
      ROWS_PATH_MIN_ROWS``.
    - ``"rows"``: the whole env step (``_kernels.step_rows``) split by rows between Python
      worker threads (:mod:`spaceplane_env.dynamics.threads`), from the plant's threshold for
      Python workers on (and from ``ROWS_PATH_MIN_ROWS`` where the plant path runs).
    - ``"serial"``: one compiled pass over all rows.

    All three give the same numbers bit for bit (the rows are independent)."""
    from spaceplane_env.dynamics import drivers

    if plant_path_runs(n_x, lockstep) and PLANT_PATH_MIN_ROWS <= n < ROWS_PATH_MIN_ROWS:
        return PATH_PLANT
    if n >= drivers.parallel_min_batch(n_x, lockstep=lockstep):
        return PATH_ROWS
    return PATH_SERIAL


def plant_path_runs(n_x: int, lockstep: bool) -> bool:
    """Whether the plant path can step rows of ``n_x`` states: the plant's GIL-free workers
    run here, and its batch step does each row's arithmetic as the env's pass does (rigid
    vehicles, or slosh in lockstep groups)."""
    from spaceplane_env.dynamics import drivers

    return (n_x == L.N_RIGID or lockstep) and drivers.native_driver() is not None
