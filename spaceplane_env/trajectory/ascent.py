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

import numpy as np

from spaceplane_env.trajectory import Earth, TranslationalModel, initial_state
from spaceplane_env.trajectory.guidance import ProfileGuidance

__all__ = ["AscentResult", "MachRecord", "fly_point_mass_ascent", "initial_flight_path_angle"]

#: The orbiter's mass at separation [kg] (thesis Table 2.1).
SEPARATION_MASS_KG = 193.0e3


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
    """The ascent's outcome. ``end``: ``"mach"`` (the end Mach reached), ``"depleted"`` (the
    tanks' load burnt) or ``"time"``. ``records``: one per integer Mach passed."""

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
        """Mach 20 reached within 5 km of the design points at every integer Mach, within the
        tanks' load."""
        return (
            self.end == "mach"
            and self.max_altitude_residual_m <= 5000.0
            and self.propellant_used_kg <= self.propellant_load_kg
        )


def _engines():
    from spaceplane_env.propulsion.engine import Engine
    from spaceplane_env.resources import config_path

    e = Engine.from_yaml(config_path("engine_fssc12.yaml"))
    return float(e.vacuum_thrust()), float(e.mass_flow()), float(e.exit_area)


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
    from spaceplane_env.mass.vehicle import VehicleMassModel
    from spaceplane_env.mission import design_point
    from spaceplane_env.resources import config_path

    if not (math.isfinite(dt_s) and 0.0 < dt_s <= 1.0):
        raise ValueError(f"dt_s must be in (0, 1] s, got {dt_s!r}")
    if not (math.isfinite(mach_end) and 5.0 < mach_end <= 20.0):
        raise ValueError(f"mach_end must be in (5, 20], got {mach_end!r}")
    if not (math.isfinite(max_duration_s) and max_duration_s > 0.0):
        raise ValueError(f"max_duration_s must be > 0 s, got {max_duration_s!r}")
    guidance = guidance or ProfileGuidance()
    earth = earth or Earth()
    mass_model = VehicleMassModel.from_yaml(config_path("vehicle_fssc12.yaml"))
    load = float(np.sum(mass_model.capacities))
    t_vac, mdot, a_exit = _engines()
    n_eng = 3
    model = TranslationalModel(earth=earth)
    d5 = design_point(5.0)
    y = initial_state(
        earth,
        d5.altitude_m,
        d5.velocity_mps,
        initial_flight_path_angle(),
        math.pi / 2,
        mass_kg=SEPARATION_MASS_KG,
    )
    t = 0.0
    fs = model.flight_state(y)
    prev_mach = fs.mach
    # the Mach rate at which the start's climb is the profile's (the guidance's first step)
    mach_rate = fs.speed_mps * math.sin(fs.gamma_rad) / guidance.reference(fs.mach)[1]
    next_mach = math.floor(fs.mach) + 1
    records = []
    times, states = [t], [y.copy()]
    end = "time"
    alpha = None
    while t < max_duration_s - 1e-9:
        climb = fs.speed_mps * math.sin(fs.gamma_rad)
        alpha = guidance.step(alpha, dt_s, fs.mach, fs.altitude_m, climb, mach_rate)
        model.set_inputs(
            alpha_rad=alpha,
            thrust_vac_n=n_eng * t_vac,
            exit_area_m2=n_eng * a_exit,
            mdot_kgps=n_eng * mdot,
        )
        y_new = model.step(y, dt_s)
        fs_new = model.flight_state(y_new)
        used = SEPARATION_MASS_KG - y_new[6]
        # the integer Mach numbers passed in this step, by linear interpolation in the step
        while next_mach <= min(fs_new.mach, mach_end) + 1e-12:
            f = (next_mach - fs.mach) / (fs_new.mach - fs.mach)
            m = y[6] + f * (y_new[6] - y[6])
            records.append(
                MachRecord(
                    float(next_mach),
                    t + f * dt_s,
                    fs.altitude_m + f * (fs_new.altitude_m - fs.altitude_m),
                    guidance.reference(next_mach)[0],
                    m,
                    SEPARATION_MASS_KG - m,
                    sum(mass_model.design_point_used_mass(float(next_mach))),
                    alpha,
                    fs.gamma_rad + f * (fs_new.gamma_rad - fs.gamma_rad),
                )
            )
            next_mach += 1
        mach_rate = (fs_new.mach - prev_mach) / dt_s
        prev_mach = fs_new.mach
        y, fs, t = y_new, fs_new, t + dt_s
        if keep_states:
            times.append(t)
            states.append(y.copy())
        if fs.mach >= mach_end:
            end = "mach"
            break
        if used >= load:
            end = "depleted"
            break
    return AscentResult(
        final_mach=fs.mach,
        final_altitude_m=fs.altitude_m,
        duration_s=t,
        propellant_used_kg=SEPARATION_MASS_KG - y[6],
        propellant_load_kg=load,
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
    fs = model.flight_state(fly_point_mass_ascent(max_duration_s=1e-3, keep_states=True).states[0])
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
            f"{res / rec.design_point_used_kg:+9.1%} {math.degrees(rec.alpha_rad):11.2f} "
            f"{math.degrees(rec.gamma_rad):12.2f}"
        )
    print(
        f"end: {r.end}, Mach {r.final_mach:.3f} at {r.final_altitude_m / 1e3:.2f} km after "
        f"{r.duration_s:.2f} s; propellant used {r.propellant_used_kg:.0f} of "
        f"{r.propellant_load_kg:.0f} kg; largest altitude residual "
        f"{r.max_altitude_residual_m:.0f} m; success {r.success}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
