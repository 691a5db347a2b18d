"""The guided point-mass ascent from the Mach 5 design point to Mach 20.

:func:`fly_point_mass_ascent` integrates the translational equations (:mod:`.eom`) at the
env's 0.04 s step with the angle of attack from the guidance (:class:`.ProfileGuidance`),
zero sideslip and bank, the three engines at their nominal operating point (vacuum thrust,
mass flow and exit area from the engine model, ``configs/engine_fssc12.yaml``; the thrust
loses ``p_a A_e`` to the ambient pressure) and the attitude taken as flown exactly (the
rotational motion is not integrated here: this is the reference trajectory the attitude
controllers are to follow, and the check of the guidance and of the propellant state the
frozen design points assume).

Start (docs/ascent.md): the Mach 5 design point's altitude and speed, due east over the
equator, at the flight-path angle of the design points' own climb there (their altitude's
slope in Mach times the Mach rate of the energy schedule of
:mod:`spaceplane_env.mass.ascent`), the orbiter's separation mass (Table 2.1). End: Mach 20
(engine cutoff), propellant depletion, or ``max_duration_s``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from spaceplane_env.trajectory import Earth, TranslationalModel, initial_state
from spaceplane_env.trajectory.guidance import ProfileGuidance

__all__ = [
    "ALTITUDE_TOLERANCE_M",
    "AscentResult",
    "EnginePoint",
    "MachRecord",
    "PropellantLoad",
    "ascent_success",
    "fly_point_mass_ascent",
    "initial_flight_path_angle",
    "mach_crossings",
    "nominal_engine",
    "propellant_load",
    "start_mach_rate",
    "start_state",
]

#: The orbiter's mass at separation [kg] (thesis Table 2.1).
SEPARATION_MASS_KG = 193.0e3


#: The largest altitude residual [m] against the design points at an integer Mach that a
#: successful ascent may have (issue 21's bar).
ALTITUDE_TOLERANCE_M = 5000.0


def ascent_success(end: str | None, max_residual_m: float, used_kg: float, usable_kg: float):
    """The ascent's success: the end Mach reached (``end == "mach"``, so control kept),
    within :data:`ALTITUDE_TOLERANCE_M` of the design points' altitude at every integer Mach
    passed (``max_residual_m``), and no more propellant burnt than the usable load."""
    return end == "mach" and max_residual_m <= ALTITUDE_TOLERANCE_M and used_kg <= usable_kg


@dataclass(frozen=True)
class MachRecord:
    """The flight as it passed an integer Mach number: time [s], altitude and the design
    points' altitude there [m], mass [kg], propellant used since Mach 5 [kg] and what the
    frozen design point assumes (configs/vehicle_fssc12.yaml) [kg], angle of attack and
    flight-path angle [rad]."""

    mach: float
    time_s: float
    altitude_m: float
    reference_altitude_m: float
    mass_kg: float
    propellant_used_kg: float
    design_point_used_kg: float
    alpha_rad: float
    gamma_rad: float


@dataclass(frozen=True)
class AscentResult:
    """The ascent's outcome. ``end``: ``"mach"`` (the end Mach reached), ``"depleted"`` (a
    propellant burnt) or ``"time"``. ``records``: one per integer Mach passed;
    ``propellant_load_kg`` the usable load (:class:`PropellantLoad`)."""

    final_mach: float
    final_altitude_m: float
    duration_s: float
    propellant_used_kg: float
    propellant_load_kg: float
    end: str
    records: tuple[MachRecord, ...] = field(default=())
    times_s: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    states: np.ndarray = field(default_factory=lambda: np.zeros((0, 7)), repr=False)

    @property
    def max_altitude_residual_m(self) -> float:
        """Largest |altitude - design points' altitude| at the integer Mach numbers passed."""
        return max((abs(r.altitude_m - r.reference_altitude_m) for r in self.records), default=0.0)

    @property
    def success(self) -> bool:
        """:func:`ascent_success` of this ascent."""
        return ascent_success(
            self.end, self.max_altitude_residual_m, self.propellant_used_kg, self.propellant_load_kg
        )


@dataclass(frozen=True)
class EnginePoint:
    """One engine at its nominal operating point (``configs/engine_fssc12.yaml``): vacuum
    thrust [N], mass flow [kg/s], nozzle exit area [m^2]."""

    thrust_vac_n: float
    mdot_kgps: float
    exit_area_m2: float


def nominal_engine() -> EnginePoint:
    """The FSSC-12 engine's nominal operating point from the engine model."""
    from spaceplane_env.propulsion.engine import Engine
    from spaceplane_env.resources import config_path

    e = Engine.from_yaml(config_path("engine_fssc12.yaml"))
    return EnginePoint(float(e.vacuum_thrust()), float(e.mass_flow()), float(e.exit_area))


@dataclass(frozen=True)
class PropellantLoad:
    """The tanks' load [kg] (configs/vehicle_fssc12.yaml) and how much of it the engines can
    burn at their mixture ratio: they stop when either propellant runs out (the plant's
    ``P_USED_OX_MAX`` / ``P_USED_FUEL_MAX``), so the usable mass is the smaller of the
    oxidizer's and the fuel's share."""

    oxidizer_kg: float
    fuel_kg: float
    of_ratio: float

    @property
    def total_kg(self) -> float:
        return self.oxidizer_kg + self.fuel_kg

    @property
    def usable_kg(self) -> float:
        r = self.of_ratio
        return min(self.oxidizer_kg * (1.0 + r) / r, self.fuel_kg * (1.0 + r))

    def depleted(self, used_ox_kg: float, used_fuel_kg: float) -> bool:
        """Whether either propellant is burnt (within 1 g)."""
        return used_ox_kg >= self.oxidizer_kg - 1e-3 or used_fuel_kg >= self.fuel_kg - 1e-3


def propellant_load():
    """The FSSC-12 tanks' load and the engines' mixture ratio."""
    from spaceplane_env.mass.vehicle import VehicleMassModel
    from spaceplane_env.resources import config_path

    m = VehicleMassModel.from_yaml(config_path("vehicle_fssc12.yaml"))
    return PropellantLoad(m.capacity("oxidizer"), m.capacity("fuel"), float(m.of_ratio)), m


def start_state(earth: Earth) -> np.ndarray:
    """The ascent's first state: the Mach 5 design point's altitude and speed, due east over
    the equator, at :func:`initial_flight_path_angle`, the separation mass."""
    from spaceplane_env.mission import design_point

    d5 = design_point(5.0)
    return initial_state(
        earth,
        d5.altitude_m,
        d5.velocity_mps,
        initial_flight_path_angle(),
        math.pi / 2,
        mass_kg=SEPARATION_MASS_KG,
    )


def start_mach_rate(guidance: ProfileGuidance, fs) -> float:
    """The Mach rate [1/s] at which flight state ``fs``'s climb is the profile's: the
    guidance's first climb-rate reference (no Mach rate is measured before the first step)."""
    return fs.speed_mps * math.sin(fs.gamma_rad) / guidance.reference(fs.mach)[1]


def mach_crossings(mach0: float, mach1: float, next_mach: int, mach_end: float):
    """The integer Mach numbers from ``next_mach`` passed between ``mach0`` and ``mach1`` (up
    to ``mach_end``), each with its fraction of the step (linear in the step)."""
    out = []
    m = next_mach
    while m <= min(mach1, mach_end) + 1e-12:
        out.append((m, (m - mach0) / (mach1 - mach0)))
        m += 1
    return out


@lru_cache(maxsize=8)
def initial_flight_path_angle(mach: float = 5.0, dmach: float = 0.1) -> float:
    """The flight-path angle [rad] of the design points' climb at ``mach``: asin(h'(M) dM/dt /
    V), dM/dt from the energy schedule (:func:`spaceplane_env.mass.ascent.ascent_schedule`)."""
    from spaceplane_env.mass.ascent import ascent_schedule
    from spaceplane_env.mission import design_point

    (_, t0, *_), (_, t1, *_) = ascent_schedule(machs=(mach, mach + dmach))
    d0, d1 = design_point(mach), design_point(mach + dmach)
    return math.asin((d1.altitude_m - d0.altitude_m) / (t1 - t0) / d0.velocity_mps)


def fly_point_mass_ascent(
    guidance: ProfileGuidance | None = None,
    earth: Earth | None = None,
    dt_s: float = 0.04,
    mach_end: float = 20.0,
    max_duration_s: float = 600.0,
    keep_states: bool = False,
) -> AscentResult:
    """Fly the ascent (see the module docstring); ``keep_states``: return every step's time
    and state."""
    if not (math.isfinite(dt_s) and 0.0 < dt_s <= 1.0):
        raise ValueError(f"dt_s must be in (0, 1] s, got {dt_s!r}")
    if not (math.isfinite(mach_end) and 5.0 < mach_end <= 20.0):
        raise ValueError(f"mach_end must be in (5, 20], got {mach_end!r}")
    if not (math.isfinite(max_duration_s) and max_duration_s > 0.0):
        raise ValueError(f"max_duration_s must be > 0 s, got {max_duration_s!r}")
    guidance = guidance or ProfileGuidance()
    earth = earth or Earth()
    load, mass_model = propellant_load()
    eng = nominal_engine()
    n_eng = 3
    model = TranslationalModel(earth=earth)
    y = start_state(earth)
    t = 0.0
    fs = model.flight_state(y)
    mach_rate = start_mach_rate(guidance, fs)
    next_mach = math.floor(fs.mach) + 1
    records = []
    times, states = [t], [y.copy()]
    end = "time"
    alpha = None
    of = load.of_ratio
    while t < max_duration_s - 1e-9:
        climb = fs.speed_mps * math.sin(fs.gamma_rad)
        alpha = guidance.step(alpha, dt_s, fs.mach, fs.altitude_m, climb, mach_rate)
        model.set_inputs(
            alpha_rad=alpha,
            thrust_vac_n=n_eng * eng.thrust_vac_n,
            exit_area_m2=n_eng * eng.exit_area_m2,
            mdot_kgps=n_eng * eng.mdot_kgps,
        )
        y_new = model.step(y, dt_s)
        fs_new = model.flight_state(y_new)
        used = SEPARATION_MASS_KG - y_new[6]
        for m_int, f in mach_crossings(fs.mach, fs_new.mach, next_mach, mach_end):
            m = y[6] + f * (y_new[6] - y[6])
            records.append(
                MachRecord(
                    float(m_int),
                    t + f * dt_s,
                    fs.altitude_m + f * (fs_new.altitude_m - fs.altitude_m),
                    guidance.reference(m_int)[0],
                    m,
                    SEPARATION_MASS_KG - m,
                    sum(mass_model.design_point_used_mass(float(m_int))),
                    alpha,
                    fs.gamma_rad + f * (fs_new.gamma_rad - fs.gamma_rad),
                )
            )
            next_mach = m_int + 1
        mach_rate = (fs_new.mach - fs.mach) / dt_s
        y, fs, t = y_new, fs_new, t + dt_s
        if keep_states:
            times.append(t)
            states.append(y.copy())
        if fs.mach >= mach_end:
            end = "mach"
            break
        if load.depleted(used * of / (1.0 + of), used / (1.0 + of)):
            end = "depleted"
            break
    return AscentResult(
        final_mach=fs.mach,
        final_altitude_m=fs.altitude_m,
        duration_s=t,
        propellant_used_kg=SEPARATION_MASS_KG - y[6],
        propellant_load_kg=load.usable_kg,
        end=end,
        records=tuple(records),
        times_s=np.array(times),
        states=np.array(states),
    )


def main(argv: list[str] | None = None) -> int:
    """``python -m spaceplane_env.trajectory.ascent [--open-loop]``: the ascent's table."""
    import argparse

    parser = argparse.ArgumentParser(description="The guided point-mass ascent, Mach 5 to 20.")
    parser.add_argument("--open-loop", action="store_true", help="Table 2.3's alpha only")
    args = parser.parse_args(argv)
    r = fly_point_mass_ascent(ProfileGuidance(closed_loop=not args.open_loop))
    model = TranslationalModel()
    fs = model.flight_state(start_state(Earth()))
    print(
        f"start: Mach {fs.mach:.3f}, h {fs.altitude_m / 1e3:.2f} km, V {fs.speed_mps:.1f} m/s, "
        f"gamma {math.degrees(fs.gamma_rad):.2f} deg, mass {SEPARATION_MASS_KG:.0f} kg"
    )
    print(
        "  Mach   t [s]  h [km]  h_ref [km]  dh [km]  used [kg]  design point [kg]  "
        "residual  alpha [deg]  gamma [deg]"
    )
    for rec in r.records:
        res = rec.propellant_used_kg - rec.design_point_used_kg
        dh = rec.altitude_m - rec.reference_altitude_m
        print(
            f"  {rec.mach:4.0f} {rec.time_s:7.1f} {rec.altitude_m / 1e3:7.2f} "
            f"{rec.reference_altitude_m / 1e3:11.2f} {dh / 1e3:8.2f} "
            f"{rec.propellant_used_kg:10.0f} {rec.design_point_used_kg:18.0f} "
            f"{res / max(rec.design_point_used_kg, 1.0):+9.1%} {math.degrees(rec.alpha_rad):11.2f} "
            f"{math.degrees(rec.gamma_rad):12.2f}"
        )
    print(
        f"end: {r.end}, Mach {r.final_mach:.3f} at {r.final_altitude_m / 1e3:.2f} km after "
        f"{r.duration_s:.2f} s; propellant used {r.propellant_used_kg:.0f} of the usable "
        f"{r.propellant_load_kg:.0f} kg; largest altitude residual "
        f"{r.max_altitude_residual_m:.0f} m; success {r.success}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
