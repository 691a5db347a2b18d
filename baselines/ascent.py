"""The coupled ascent flown by a classic controller, gain-scheduled on the measured Mach.

:func:`fly_ascent` flies ``TVCAscent-v0`` (its vector env of one sub-env,
:class:`spaceplane_env.envs.ascent.TVCAscentVectorEnv`: the rotational plant and the
translational equations coupled at every 0.04 s step; the coupling is described there and in
docs/ascent.md) with the classic policy of :mod:`baselines.policies` of one of the
controllers, in moment fractions through the env's actuator assignment, and logs the flight.
The schedule (the policy's ``schedule="design_points"``): each step the controller of the
integer-Mach design point nearest the measured Mach; when the flight passes to the next
point the controller takes that point's model, gains and authority and keeps its memory
(INDI's last moment, an integrator), and the env's assignment is rebuilt on the vehicle's
state there, the roll-capable one warm-started from the last command, so neither jumps.

Faults (one grammar, :mod:`spaceplane_env.faults`; ``out:2@95`` for engine 2 out at 95 s)
act from their onset: plant faults on the plant's row, sensor faults
(``noise:angular_acceleration:1``) on the readings the controller gets. Control is lost when
the attitude leaves the loss bounds of :class:`~spaceplane_env.metrics.LossOfControlBounds`
(10 deg from the command, 20 deg/s) or the plant's state becomes invalid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from baselines.simulate import CONTROLLERS
from spaceplane_env.dynamics.layout import X_ALPHA, X_GIMBAL
from spaceplane_env.envs.ascent import TVCAscentVectorEnv
from spaceplane_env.envs.core import ALLOCATIONS
from spaceplane_env.faults import parse_scenario
from spaceplane_env.trajectory import Earth
from spaceplane_env.trajectory.ascent import ascent_success
from spaceplane_env.trajectory.eom import F_H, F_MACH
from spaceplane_env.trajectory.guidance import ProfileGuidance

__all__ = ["AscentFlight", "fly_ascent"]

#: the control step [s] (the design points' plants')
DT_S = 0.04


@dataclass(frozen=True)
class AscentFlight:
    """One coupled ascent. Per step (``times_s``): ``states`` the translational state (r, V,
    m), ``attitude`` (alpha, beta, sigma) [rad], ``alpha_cmd`` [rad], ``gimbal`` (6,) [rad],
    ``mach``, ``altitude_m`` and ``downrange_m`` (along the surface from the start).
    ``records``: (Mach, time [s], altitude [m], the design points' altitude [m]) at each
    integer Mach passed. ``end``: ``"mach"``, ``"depleted"``, ``"lost"`` or ``"time"``;
    ``propellant_load_kg`` the usable load."""

    controller: str
    allocation: str
    faults: tuple
    end: str
    final_mach: float
    final_altitude_m: float
    duration_s: float
    propellant_used_kg: float
    propellant_load_kg: float
    records: tuple
    times_s: np.ndarray = field(repr=False)
    states: np.ndarray = field(repr=False)
    attitude: np.ndarray = field(repr=False)
    alpha_cmd: np.ndarray = field(repr=False)
    gimbal: np.ndarray = field(repr=False)
    mach: np.ndarray = field(repr=False)
    altitude_m: np.ndarray = field(repr=False)
    downrange_m: np.ndarray = field(repr=False)

    @property
    def max_altitude_residual_m(self) -> float:
        return max((abs(r[2] - r[3]) for r in self.records), default=0.0)

    @property
    def max_alpha_error_rad(self) -> float:
        return float(np.max(np.abs(self.attitude[:, 0] - self.alpha_cmd), initial=0.0))

    @property
    def lost_control(self) -> bool:
        return self.end == "lost"

    @property
    def success(self) -> bool:
        """:func:`~spaceplane_env.trajectory.ascent.ascent_success` of this flight."""
        return ascent_success(
            self.end, self.max_altitude_residual_m, self.propellant_used_kg, self.propellant_load_kg
        )

    def summary(self) -> dict:
        """The ``spaceplane ascent --json`` fields."""
        return {
            "controller": self.controller,
            "allocation": self.allocation,
            "faults": list(self.faults),
            "end": self.end,
            "final_mach": self.final_mach,
            "final_altitude_m": self.final_altitude_m,
            "max_altitude_residual_m": self.max_altitude_residual_m,
            "max_alpha_error_deg": math.degrees(self.max_alpha_error_rad),
            "propellant_used_kg": self.propellant_used_kg,
            "propellant_load_kg": self.propellant_load_kg,
            "duration_s": self.duration_s,
            "lost_control": self.lost_control,
            "success": self.success,
        }


def fly_ascent(
    controller: str = "indi",
    allocation: str = "thesis",
    faults=(),
    guidance: ProfileGuidance | None = None,
    earth: Earth | None = None,
    mach_end: float = 20.0,
    max_duration_s: float = 600.0,
    controller_config: dict | None = None,
    seed: int = 0,
    slosh: bool = False,
) -> AscentFlight:
    """Fly the coupled ascent from the Mach 5 design point (see the module docstring);
    ``seed`` seeds the sensor noise of a noise fault; ``slosh``: the plant with the tanks'
    slosh modes (the controllers' nominal models too)."""
    from baselines.policies import make_policy

    if controller not in CONTROLLERS:
        raise ValueError(f"controller must be one of {CONTROLLERS}, got {controller!r}")
    if allocation not in ALLOCATIONS:
        raise ValueError(f"allocation must be one of {ALLOCATIONS}, got {allocation!r}")
    if not (math.isfinite(mach_end) and 5.0 < mach_end <= 20.0):
        raise ValueError(f"mach_end must be in (5, 20], got {mach_end!r}")
    if not (math.isfinite(max_duration_s) and 0.0 < max_duration_s <= 1200.0):
        raise ValueError(f"max_duration_s must be in (0, 1200] s, got {max_duration_s!r}")
    specs = parse_scenario(faults)
    steps = max(1, math.ceil(max_duration_s / DT_S - 1e-6))
    venv = TVCAscentVectorEnv(
        1, allocation=allocation, faults=[list(specs)] if specs else None,
        max_episode_steps=steps, guidance=guidance, earth=earth, mach_end=mach_end,
        slosh=slosh,
    )  # fmt: skip
    policy = make_policy(controller, venv, controller_config=controller_config)
    c = venv.coupled
    log: dict[str, list] = {k: [] for k in ("t", "y", "att", "cmd", "g", "mach", "h")}
    x, y, fsv = c.x[0], c.y[0], c.fsv[0]

    def record() -> None:
        log["t"].append(float(c.t[0]))
        log["y"].append(y.copy())
        log["att"].append(x[X_ALPHA : X_ALPHA + 3].copy())
        log["cmd"].append(float(c.cmd[0, 0]))
        log["g"].append(x[X_GIMBAL : X_GIMBAL + 6].copy())
        log["mach"].append(float(fsv[F_MACH]))
        log["h"].append(float(fsv[F_H]))

    obs, _ = venv.reset(seed=seed)
    start = np.ones(1, dtype=bool)
    while True:
        record()
        action, _ = policy.predict(obs, episode_start=start)
        obs, _, terminated, truncated, _ = venv.step(action)
        start[:] = False
        if terminated[0] or truncated[0]:
            break
    record()
    states = np.array(log["y"])
    r0, r1 = states[0, :3], states[:, :3]
    cosang = np.clip(r1 @ r0 / (np.linalg.norm(r1, axis=1) * np.linalg.norm(r0)), -1.0, 1.0)
    end = c.end_name(0) or "time"
    return AscentFlight(
        controller=controller,
        allocation=allocation,
        faults=tuple(f.to_dict() for f in specs),
        end=end,
        final_mach=float(fsv[F_MACH]),
        final_altitude_m=float(fsv[F_H]),
        duration_s=float(c.t[0]),
        propellant_used_kg=c.propellant_used_kg(0),
        propellant_load_kg=c.load.usable_kg,
        records=tuple(c.records(0)),
        times_s=np.array(log["t"]),
        states=states,
        attitude=np.array(log["att"]),
        alpha_cmd=np.array(log["cmd"]),
        gimbal=np.array(log["g"]),
        mach=np.array(log["mach"]),
        altitude_m=np.array(log["h"]),
        downrange_m=c.earth.radius_m * np.arccos(cosang),
    )
