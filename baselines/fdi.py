"""Onboard fault detection and isolation from TVCAttitude-v1's sensors.

A vehicle knows its faults only from what it measures. :class:`OnboardFdi` watches, for every
row of a batch (one vehicle per sub-env), three residuals and turns them into detections that
replace the oracle in the fault-aware assignment and the shutdown plan
(:class:`baselines.policies.ClassicPolicy` with ``fdi="onboard"``, the ``indi-ft`` policy):

* **stuck nozzle** - each engine's measured gimbal position against the position the nominal
  (ideal) actuator would have taken, the command: an engine whose position stays more than
  ``stuck_residual_deg`` from its command while it does not move (``stationary_deg`` per
  step) for ``stuck_steps`` consecutive steps is stuck at the measured angles. A rate-limited
  or lagging actuator moves towards its command every step and is not taken for stuck; a
  nozzle stuck where it is commanded is harmless until the command moves away, and then
  detected;
* **engine out and thrust loss** - each engine's chamber-pressure thrust sensor
  (``thrust_frac``): below ``out_below`` for ``out_steps`` steps is an engine out (an engine
  the vehicle cut itself is not a fault); off nominal by more than ``deviation`` for
  ``deviation_steps`` steps is a thrust deviation (reported; the incremental controllers
  absorb it);
* **control-moment residual** - what no sensor shows: the measured angular acceleration
  against the one INDI's own model expects from its last moment increment,
  ``r = omega_dot(k) - omega_dot(k-1) - I^-1 (M_c(k-1) - M_c(k-2))``, low-passed over
  ``residual_tau_s``; above ``residual_fraction`` of the angular acceleration the moment
  authority gives, on any axis, for ``residual_steps`` steps it raises an alarm (reported,
  with the time; it isolates nothing, as it cannot say which actuator).

A detected stuck engine is cut when the healthy actuators, each kept ``shutdown_margin`` of its
range from its limits, cannot hold the design trim with it
(:meth:`baselines.model.NominalModel.plan_shutdowns`). The margin is wider than the oracle's
(``configs/env_default.yaml``, ``accommodation``, 0.1): an engine the others can hold only near
their limits leaves them too little authority to recover from the transient within the
recovery criterion's 3 s (``spaceplane fault-grid stuck``: docs/controllers.md).

Detections latch for the episode (``reset`` clears rows). ``detections(k)`` reports them with
their times; ``known(k)`` is the :class:`~spaceplane_env.allocation.ActuatorFaults` the
allocator is told. Thresholds: ``configs/controllers.yaml``, ``fdi``.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from spaceplane_env.allocation import ActuatorFaults

__all__ = ["FDI_MODES", "FdiConfig", "OnboardFdi", "resolve_policy"]

#: Where a controller's fault information comes from, wherever one is chosen: ``none`` (not
#: told), ``onboard`` (its own detections from TVCAttitude-v1's sensors, :class:`OnboardFdi`,
#: engines cut through the cutoff channels) or ``oracle`` (the env tells its allocator,
#: thesis 9.3.2; ``--fault-aware``).
FDI_MODES = ("none", "onboard", "oracle")


def resolve_policy(
    name: str, allocation: str | None = None, fdi: str | None = None
) -> tuple[str, str | None, str]:
    """``(controller, allocation, fdi)`` of a policy name: ``indi-ft`` is INDI with onboard
    detection and, unless ``allocation`` says otherwise, the roll-capable assignment; any other
    name is its own controller with ``fdi`` (default ``none``). ValueError names a
    contradiction (``indi-ft`` with another ``fdi``) or an unknown ``fdi``."""
    if fdi is not None and fdi not in FDI_MODES:
        raise ValueError(f"fdi must be one of {FDI_MODES}, got {fdi!r}")
    if name == "indi-ft":
        if fdi not in (None, "onboard"):
            raise ValueError(f"indi-ft detects its faults onboard; it contradicts fdi={fdi!r}")
        return "indi", allocation or "roll-tvc", "onboard"
    return name, allocation, fdi or "none"


@dataclass(frozen=True)
class FdiConfig:
    """Thresholds of :class:`OnboardFdi` (degrees and seconds at the edge, as in the YAML)."""

    stuck_residual_deg: float = 0.2
    stationary_deg: float = 0.01
    stuck_steps: int = 3
    out_below: float = 0.3
    out_steps: int = 2
    deviation: float = 0.05
    deviation_steps: int = 3
    residual_tau_s: float = 0.2
    residual_fraction: float = 0.3
    residual_steps: int = 5
    shutdown_margin: float = 0.2

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name.endswith("_steps"):
                if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= 1000:
                    raise ValueError(f"fdi.{f.name} must be an integer in [1, 1000], got {v!r}")
            elif not (np.isfinite(v) and v > 0.0):
                raise ValueError(f"fdi.{f.name} must be a finite number > 0, got {v!r}")
        if self.out_below >= 1.0 or self.deviation >= 1.0 or self.shutdown_margin >= 1.0:
            raise ValueError("fdi.out_below, fdi.deviation and fdi.shutdown_margin must be below 1")

    @classmethod
    def from_dict(cls, d: dict | None) -> FdiConfig:
        d = dict(d or {})
        unknown = set(d) - {f.name for f in fields(cls)}
        if unknown:
            known = [f.name for f in fields(cls)]
            raise ValueError(f"unknown fdi keys {sorted(unknown)}; known: {known}")
        return cls(**d)


class OnboardFdi:
    """Detectors of ``n`` vehicles (rows grow on demand); see the module docstring.

    Args:
        config: the thresholds.
        dt_s: control step [s].
    """

    def __init__(self, config: FdiConfig | None = None, dt_s: float = 0.04):
        self.config = FdiConfig() if config is None else config
        self.dt_s = float(dt_s)
        self._alloc_rows(0)

    # ------------------------------------------------------------------ state
    def _alloc_rows(self, n: int) -> None:
        self.n = n
        self.step = np.zeros(n, dtype=np.int64)
        self.stuck_count = np.zeros((n, 3), dtype=np.int64)
        self.stuck = np.zeros((n, 3), dtype=bool)
        self.stuck_rad = np.zeros((n, 3, 2))
        self.out_count = np.zeros((n, 3), dtype=np.int64)
        self.out = np.zeros((n, 3), dtype=bool)
        self.dev_count = np.zeros((n, 3), dtype=np.int64)
        self.deviated = np.zeros((n, 3), dtype=bool)
        self.res_f = np.zeros((n, 3))
        self.res_count = np.zeros(n, dtype=np.int64)
        self.alarm = np.zeros(n, dtype=bool)
        self.prev_pos = np.full((n, 6), np.nan)
        self.prev_wdot = np.full((n, 3), np.nan)
        self.events: list[list[tuple[float, str, int]]] = [[] for _ in range(n)]

    def _grow(self, n: int) -> None:
        if n <= self.n:
            return
        old = {k: v for k, v in vars(self).items() if isinstance(v, np.ndarray)}
        events = self.events
        m = self.n
        self._alloc_rows(n)
        for k, v in old.items():
            getattr(self, k)[:m] = v
        self.events[:m] = events

    def reset(self, rows=None) -> None:
        """Forget the detections of ``rows`` (all when None): a new episode."""
        rows = np.arange(self.n) if rows is None else np.atleast_1d(np.asarray(rows, np.int64))
        rows = rows[rows < self.n]
        self.step[rows] = 0
        for a in (self.stuck_count, self.out_count, self.dev_count, self.res_count):
            a[rows] = 0
        for a in (self.stuck, self.out, self.deviated, self.alarm):
            a[rows] = False
        self.stuck_rad[rows] = 0.0
        self.res_f[rows] = 0.0
        for a in (self.prev_pos, self.prev_wdot):
            a[rows] = np.nan
        for k in rows.tolist():
            self.events[k] = []

    # ------------------------------------------------------------------ update
    def update(
        self,
        rows: np.ndarray,
        gimbal_rad: np.ndarray,
        command_rad: np.ndarray,
        thrust_frac: np.ndarray,
        engine_cut: np.ndarray,
        omega_dot: np.ndarray | None = None,
        dm_expected: np.ndarray | None = None,
        wdot_scale: np.ndarray | None = None,
    ) -> np.ndarray:
        """One control step of the detectors of ``rows`` (m,); returns the (m,) mask of rows
        whose stuck or out detections changed (their allocator must be told).

        gimbal_rad (m, 6): measured gimbal angles; command_rad (m, 6): the gimbal command of
        the last step (what produced this measurement; NaN rows: no command yet);
        thrust_frac, engine_cut (m, 3): the thrust sensors and cut states; omega_dot (m, 3)
        the measured angular acceleration [rad/s^2] (after the last command acted);
        dm_expected (m, 3) the last command's moment increment over the one before it, through
        the inverse inertia [rad/s^2] (NaN rows: not known yet); wdot_scale (m, 3) the
        angular acceleration of the full moment authority (the residual's unit).
        """
        c = self.config
        rows = np.asarray(rows, dtype=np.int64)
        self._grow(int(rows.max()) + 1 if rows.size else 0)
        t = self.step[rows] * self.dt_s
        self.step[rows] += 1
        before = np.concatenate([self.stuck[rows], self.out[rows]], axis=1)
        cut = np.asarray(engine_cut) > 0.5
        thr = np.asarray(thrust_frac, dtype=float)
        # engine out: no thrust that the vehicle did not cut itself
        low = (thr < c.out_below) & ~cut
        self.out_count[rows] = np.where(low, self.out_count[rows] + 1, 0)
        self._latch(rows, t, self.out, self.out_count[rows] >= c.out_steps, "engine_out")
        # thrust deviation: off nominal, still running
        off = (np.abs(thr - 1.0) > c.deviation) & ~low & ~cut
        self.dev_count[rows] = np.where(off, self.dev_count[rows] + 1, 0)
        self._latch(
            rows, t, self.deviated, self.dev_count[rows] >= c.deviation_steps, "thrust_deviation"
        )
        # stuck nozzle: away from its command and not moving
        pos = np.asarray(gimbal_rad, dtype=float).reshape(-1, 3, 2)
        cmd = np.asarray(command_rad, dtype=float).reshape(-1, 3, 2)
        prev = self.prev_pos[rows].reshape(-1, 3, 2)
        resid = np.abs(pos - cmd).max(axis=2)
        moved = np.abs(pos - prev).max(axis=2)
        away = (resid > np.deg2rad(c.stuck_residual_deg)) & (moved < np.deg2rad(c.stationary_deg))
        away &= ~(cut | self.out[rows])  # a nozzle without thrust moves nothing
        self.stuck_count[rows] = np.where(away, self.stuck_count[rows] + 1, 0)
        reached = self.stuck_count[rows] >= c.stuck_steps
        for i, e in zip(*np.nonzero(reached & ~self.stuck[rows]), strict=True):
            self.stuck_rad[rows[i], e] = pos[i, e]
        self._latch(rows, t, self.stuck, reached, "stuck_nozzle")
        self.prev_pos[rows] = pos.reshape(-1, 6)
        # control-moment residual
        if omega_dot is not None and dm_expected is not None and wdot_scale is not None:
            wd = np.asarray(omega_dot, dtype=float)
            # this step's measurement answers the last command: its increment is expected to be
            # the inverse inertia times the last moment increment
            r = wd - self.prev_wdot[rows] - np.asarray(dm_expected, dtype=float)
            ok = np.isfinite(r).all(axis=1)
            a = self.dt_s / (c.residual_tau_s + self.dt_s)
            rf = self.res_f[rows]
            rf[ok] += a * (r[ok] - rf[ok])
            self.res_f[rows] = rf
            big = (np.abs(rf) > c.residual_fraction * np.asarray(wdot_scale)).any(axis=1) & ok
            self.res_count[rows] = np.where(big, self.res_count[rows] + 1, 0)
            hit = (self.res_count[rows] >= c.residual_steps) & ~self.alarm[rows]
            for i in np.flatnonzero(hit).tolist():
                self.alarm[rows[i]] = True
                self.events[int(rows[i])].append((float(t[i]), "moment_residual", 0))
            self.prev_wdot[rows] = wd
        after = np.concatenate([self.stuck[rows], self.out[rows]], axis=1)
        return (after != before).any(axis=1)

    def _latch(self, rows, t, flags, reached, kind: str) -> None:
        """Latch ``flags`` where ``reached`` (m, 3: the rows' persistence met) and note it."""
        new = reached & ~flags[rows]
        for i, e in zip(*np.nonzero(new), strict=True):
            flags[rows[i], e] = True
            self.events[int(rows[i])].append((float(t[i]), kind, int(e) + 1))

    # ------------------------------------------------------------------ reports
    def known(self, k: int) -> ActuatorFaults:
        """What vehicle ``k``'s allocator is told: engines out (detected, or cut by the
        vehicle is added by the caller) and engines stuck with their measured angles."""
        out = tuple(int(e) + 1 for e in np.flatnonzero(self.out[k]))
        stuck = {
            int(e) + 1: (float(self.stuck_rad[k, e, 0]), float(self.stuck_rad[k, e, 1]))
            for e in np.flatnonzero(self.stuck[k])
            if not self.out[k, e]
        }
        return ActuatorFaults(out=out, stuck=stuck)

    def detections(self, k: int) -> list[dict]:
        """Vehicle ``k``'s detections in order: ``{"t_s", "kind", "engine"}`` (engine 0: the
        moment residual, which names none); ``t_s`` is the time of the step whose
        measurement completed the detection."""
        return [{"t_s": t, "kind": kind, "engine": e} for t, kind, e in self.events[k]]
