"""Build a :class:`~spaceplane_env.dynamics.plant.Plant` from the configuration files.

The plant consumes the other packages through their documented interfaces (docs/interfaces.md):

- mission: ``design_point(mach)`` -> qbar, airspeed, ambient pressure, alpha_ref;
- propulsion: ``Engine.from_yaml(...)`` -> thrust at the design point's ambient pressure and the
  mass flow (each engine identical; per-engine scale in the parameter row);
- aero: ``AeroDatabase.load(dir)`` -> reference geometry and ``kernel_arrays(mach)``, the alpha
  table at the design Mach that the kernel evaluates with the aero package's compiled
  ``kernel_coefficients_body`` (zero control-surface deflections: above M 5 the TVC alone
  controls, thesis 6.4);
- mass: ``VehicleMassModel`` + ``MassTables`` -> the compiled evaluator's flat arrays, and the
  design-point propellant state.

Expensive pieces (engine performance, mass tables) are cached per configuration file.
"""

from __future__ import annotations

import math
from functools import lru_cache
from pathlib import Path

import numpy as np

from ..mission import MACH_MAX, MACH_MIN
from ..vehicle import VehicleConfig, check_overrides
from .layout import (
    AT_COLS,
    N_RIGID,
    P_MASS_MODE,
    P_SLOSH_ON,
    X_ALPHA,
    X_BETA,
    X_SIGMA,
    X_USED_FUEL,
    X_USED_OX,
)
from .row import AeroSpec, ConstantMass, EngineSpec, build_param_row


def _check_mach(mach) -> float:
    try:
        m = float(mach)
    except (TypeError, ValueError):
        raise ValueError(
            f"mach must be a number in [{MACH_MIN}, {MACH_MAX}], got {mach!r}"
        ) from None
    if not (math.isfinite(m) and MACH_MIN <= m <= MACH_MAX):
        raise ValueError(f"mach must be in [{MACH_MIN:g}, {MACH_MAX:g}], got {mach!r}")
    return m


@lru_cache(maxsize=8)
def _engine_performance(path: str, pa_pa: float):
    from spaceplane_env.propulsion import Engine

    eng = Engine.from_yaml(path)
    return float(eng.thrust(pa_pa)), float(eng.mass_flow()), float(eng.of)


@lru_cache(maxsize=32)
def _aero(aero_dir: str | None, mach: float):
    from spaceplane_env.aero import KERNEL_COLS, AeroDatabase

    if KERNEL_COLS != AT_COLS:
        raise RuntimeError(f"aero kernel table has {KERNEL_COLS} columns, the plant {AT_COLS}")
    db = AeroDatabase.load(None if aero_dir is None else Path(aero_dir))
    ref = db.reference
    ka = db.kernel_arrays(mach)
    return (
        float(ref.s_ref),
        float(ref.b_ref),
        float(ref.c_ref),
        tuple(float(v) for v in ref.r_mrp_b),
        np.ascontiguousarray(ka.table[: ka.n_alpha], dtype=np.float64),
    )


@lru_cache(maxsize=4)
def _mass_model(path: str):
    from spaceplane_env.mass import MassTables, VehicleMassModel

    model = VehicleMassModel.from_yaml(path)
    tables = MassTables(model)
    mt = np.concatenate(
        [[float(tables.params.size), float(tables.table.size)], tables.params, tables.table]
    )
    return model, tables, mt


#: Kinematic viscosity of liquid hydrogen near 20 K [m^2/s] (mu ~ 1.3e-5 Pa s over
#: rho ~ 70.8 kg/m^3; order of magnitude, for the slosh damping of eq. 3.41).
LH2_KINEMATIC_VISCOSITY = 1.9e-7
#: Slosh modes per tank (issue 5 default).
SLOSH_MODES_PER_TANK = 3


def slosh_block(model, used_ox, used_fuel, specific_force_b, n_modes=SLOSH_MODES_PER_TANK):
    """Slosh arrays for the kernel (see kernel.slosh_workspace) at one propellant state and
    specific force: every tank with liquid left contributes ``n_modes`` modes."""
    from spaceplane_env.mass.slosh import LO2_KINEMATIC_VISCOSITY, slosh_modes

    from .slosh import pack_modes

    used = model.used_per_tank(used_ox, used_fuel)
    modes = []
    for tank, u, prop in zip(model.tanks, used, model.propellants, strict=True):
        if tank.capacity - u <= 1.0e-6 * tank.capacity:
            continue
        nu = LO2_KINEMATIC_VISCOSITY if prop == "oxidizer" else LH2_KINEMATIC_VISCOSITY
        modes.append(
            slosh_modes(tank, float(u), specific_force_b, n_modes=n_modes, kinematic_viscosity=nu)
        )
    mass, pos, dirs, k, c = pack_modes(modes)
    n = mass.size
    block = np.concatenate([[float(n)], mass, pos.ravel(), dirs.ravel(), k.ravel(), c.ravel()])
    return n, block, modes


def build_from_config(cls, mach, config=None, *, slosh=None, mass_update=None, **overrides):
    """See :meth:`Plant.from_config`."""
    from spaceplane_env.mission import design_point

    m = _check_mach(mach)
    if isinstance(config, VehicleConfig):
        cfg = config
        if overrides:
            from dataclasses import replace

            check_overrides(overrides)  # from_yaml checks its own
            cfg = replace(cfg, **overrides)
    else:
        cfg = VehicleConfig.from_yaml(config, **overrides)
    if slosh is not None:
        from dataclasses import replace

        if not isinstance(slosh, (bool, np.bool_)):
            raise ValueError(f"slosh must be True, False or None, got {slosh!r}")
        cfg = replace(cfg, slosh=bool(slosh))
    mass_update = mass_update or cfg.integrator.mass_update
    dp = design_point(m, cfg.mission_config)

    thrust_n, mdot, of = _engine_performance(str(cfg.engine_config), float(dp.pressure_pa))
    engines = tuple(
        EngineSpec(
            position_b=e.position_b,
            thrust_n=thrust_n,
            mass_flow_kgps=mdot,
            gimbal_zero_rad=e.gimbal_zero_rad,
            eps_limit_rad=e.eps_limit_rad,
            psi_limit_rad=e.psi_limit_rad,
        )
        for e in cfg.engines
    )

    aero_raw = _aero(None if cfg.aero_dir is None else str(cfg.aero_dir), m)
    s_ref, b_ref, c_ref, mrp, table = aero_raw
    aero = AeroSpec(s_ref, b_ref, c_ref, mrp, table, float(dp.qbar_pa))

    x = np.zeros(N_RIGID)
    x[X_ALPHA] = dp.alpha_rad
    x[X_BETA] = dp.beta_rad
    x[X_SIGMA] = dp.sigma_rad
    model, tables, mass_table = _mass_model(str(cfg.mass_config))
    used_ox, used_fuel = model.design_point_used_mass(m)
    cap_ox, cap_fu = model.capacity("oxidizer"), model.capacity("fuel")
    # mass mode 1 takes COM and inertia from the tables; the row keeps the design-point values
    # (settled liquid, inclination 90 deg) for reference and the total mass with nothing used
    st = tables.evaluate(used_ox, used_fuel, math.pi / 2)
    mass_full = float(st[0]) + used_ox + used_fuel
    cmass = ConstantMass(mass_full, tuple(st[1]), tuple(map(tuple, st[2])), cap_ox, cap_fu)
    x[X_USED_OX] = used_ox
    x[X_USED_FUEL] = used_fuel
    P = _row(cls, cfg, engines, aero, cmass, of, m, dp, mass_update)
    P[P_MASS_MODE] = 1.0
    if cfg.slosh:
        # Slosh modes at the design propellant state, in the specific force of the trimmed
        # vehicle; held over the run (mode parameters per episode, documented in docs/plant.md).
        rigid = cls(P, table, np.concatenate([mass_table, [0.0]]), N_RIGID, dp, x, cfg)
        tr = rigid.trim()
        f_b = rigid.specific_force_b(tr.x, tr.u)
        n, block, _ = slosh_block(model, used_ox, used_fuel, f_b)
        mass_table = np.concatenate([mass_table, block])
        x = np.concatenate([x, np.zeros(4 * n)])
        P[P_SLOSH_ON] = 1.0 if n > 0 else 0.0
        return cls(P, table, mass_table, x.size, dp, x, cfg)
    mass_table = np.concatenate([mass_table, [0.0]])
    return cls(P, table, mass_table, N_RIGID, dp, x, cfg)


def _row(cls, cfg, engines, aero, cmass, of, mach, dp, mass_update):

    return build_param_row(
        engines=engines,
        aero=aero,
        mass=cmass,
        of_ratio=of,
        rcs_max_nm=cfg.rcs.torque_max_nm,
        mach=mach,
        velocity_mps=float(dp.velocity_mps),
        pressure_pa=float(dp.pressure_pa),
        dt_s=cfg.integrator.dt_s,
        substeps=cfg.integrator.substeps,
        mass_update=mass_update,
        rate_limit_rps=cfg.gimbal.rate_limit_rps,
        lag_s=cfg.gimbal.lag_s,
        inclination_mode=cfg.inclination_mode,
    )
