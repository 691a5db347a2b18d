"""The one narrow interface through which faults act on the vehicles of an env.

Wrappers, the random-fault wrapper and the vector env call only these methods (via
:func:`spaceplane_env.faults.apply_fault`); the env turns the arrays into plant parameters and
sensor corruption. Engines are numbered 1 (upper), 2, 3 (lower) at this interface; angles are
in degrees here (the edge), stored in radians.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from spaceplane_env.faults import SENSOR_SIGNALS, FaultSpec, check_engine

_SIGNAL_INDEX = {s: i for i, s in enumerate(SENSOR_SIGNALS)}


class FaultInterface:
    """Per-vehicle fault state of ``n`` vehicles (``n = 1`` for the single env).

    Attributes (all numpy arrays, first axis the vehicle):
        thrust_scale: (n, 3) multiplier of each engine's thrust (0 = engine out).
        fluct_amplitude, fluct_period_s, fluct_phase_rad: (n, 3) sine thrust fluctuation:
            thrust factor ``1 + a sin(2 pi t / T + phase)`` on top of ``thrust_scale``.
        stuck: (n, 3) bool; stuck_rad: (n, 3, 2) the (eps, psi) the stuck engine holds [rad].
        rate_limit_rps: (n,) gimbal rate limit [rad/s] (inf = ideal); lag_s: (n,) first-order
            gimbal lag time constant [s] (0 = ideal).
        noise_std, bias: (n, 2, 3) per signal (rates [rad/s], angular acceleration [rad/s^2]).
        delay_steps: (n, 2) int sensor delay in control steps per signal.
        active: per vehicle, list of dicts describing each applied fault (for ``info``).
    """

    def __init__(self, n: int, gimbal_limit_rad: float, control_dt_s: float):
        self.n = int(n)
        self.gimbal_limit_rad = float(gimbal_limit_rad)
        self.control_dt_s = float(control_dt_s)
        self.thrust_scale = np.ones((n, 3))
        self.fluct_amplitude = np.zeros((n, 3))
        self.fluct_period_s = np.ones((n, 3))
        self.fluct_phase_rad = np.zeros((n, 3))
        self.stuck = np.zeros((n, 3), dtype=bool)
        self.stuck_rad = np.zeros((n, 3, 2))
        self.rate_limit_rps = np.full(n, math.inf)
        self.lag_s = np.zeros(n)
        self.noise_std = np.zeros((n, 2, 3))
        self.bias = np.zeros((n, 2, 3))
        self.delay_steps = np.zeros((n, 2), dtype=np.int64)
        self.active: list[list[dict]] = [[] for _ in range(n)]
        # True once any sensor fault is set on any vehicle (the env's fast path checks it).
        self.sensor_corrupt = False
        # Vehicles whose plant parameters must be re-derived (set on every change, through
        # _mark; the env clears them when it has), and whether any is (the env's per-step test).
        self.dirty = np.zeros(n, dtype=bool)
        self.any_dirty = False
        self.pending: list[list[FaultSpec]] = [[] for _ in range(n)]
        # earliest onset among each vehicle's pending faults [s] (inf: none), so the env finds
        # the vehicles with a fault due without visiting every vehicle's list
        self.next_onset_s = np.full(n, math.inf)
        # Set by the env: time since reset of vehicle i [s], and a hook called on each onset.
        self.clock = lambda index: 0.0
        self.on_apply = None

    # -- lifecycle -----------------------------------------------------------------------------
    def clear(self, index=None) -> None:
        """Back to the nominal vehicle: vehicle ``index`` (an int or an int array of vehicles),
        all vehicles when None."""
        rows = np.arange(self.n) if index is None else np.atleast_1d(index)
        _clear_rows(
            rows,
            self.thrust_scale,
            self.fluct_amplitude,
            self.fluct_period_s,
            self.fluct_phase_rad,
            self.stuck,
            self.stuck_rad,
            self.rate_limit_rps,
            self.lag_s,
            self.noise_std,
            self.bias,
            self.delay_steps,
            self.next_onset_s,
        )
        for i in rows.tolist():
            self.active[i] = []
            self.pending[i] = []
        idx = slice(None) if index is None else index
        if self.sensor_corrupt:
            self.sensor_corrupt = bool(
                self.noise_std.any() or self.bias.any() or self.delay_steps.any()
            )
        self._mark(idx)

    def _mark(self, idx) -> None:
        """Vehicles ``idx`` (an index, slice or mask) need their plant parameters re-derived."""
        self.dirty[idx] = True
        self.any_dirty = True

    def clear_dirty(self) -> None:
        """The env has re-derived every marked vehicle's parameters."""
        self.dirty[:] = False
        self.any_dirty = False

    @property
    def pending_any(self) -> bool:
        """Whether any vehicle has a fault waiting for its onset."""
        return bool(self.next_onset_s.min() < math.inf)  # never NaN: inf or an onset time

    def record(self, spec: FaultSpec, time_s: float, index: int = 0) -> None:
        """Note an applied fault for ``info['faults']`` and the episode trace's events."""
        entry = dict(spec.to_dict(), applied_at_s=float(time_s))
        self.active[index].append(entry)
        if self.on_apply is not None:
            self.on_apply(index, spec, time_s)

    # -- scheduling ----------------------------------------------------------------------------
    def schedule(self, specs, index: int = 0) -> None:
        """Apply parsed faults now if their onset has come, else at the first step after it.

        This is how wrappers use the interface: they schedule at reset; the env applies what
        is due at the start of each step (before the action acts), so an onset of 1.0 s acts
        from the step that starts at t = 1.0 s.
        """
        from spaceplane_env.faults import apply_fault, check_thrust_scales

        specs = list(specs)
        # the whole schedule at once: stacked thrust deviations that multiply beyond the
        # plant's range fail here, at reset, with the scenario named, not at the last onset
        check_thrust_scales(self.thrust_scale[index], self.pending[index] + specs)
        now = self.clock(index)
        for spec in specs:
            if spec.onset_s <= now + 1e-9:
                apply_fault(self, spec, index=index, time_s=now)
            else:
                self.pending[index].append(spec)
                self.next_onset_s[index] = min(self.next_onset_s[index], spec.onset_s)

    def apply_due(self, index: int) -> None:
        """Apply the pending faults of vehicle ``index`` whose onset has come."""
        from spaceplane_env.faults import apply_fault

        pend = self.pending[index]
        if not pend:
            return
        now = self.clock(index)
        due = [s for s in pend if s.onset_s <= now + 1e-9]
        if due:
            left = [s for s in pend if s.onset_s > now + 1e-9]
            self.pending[index] = left
            self.next_onset_s[index] = min((s.onset_s for s in left), default=math.inf)
            for s in due:
                apply_fault(self, s, index=index, time_s=now)

    # -- actuator / plant faults ---------------------------------------------------------------
    def _check_index(self, index: int) -> int:
        if not 0 <= index < self.n:
            raise ValueError(f"vehicle index must be in [0, {self.n - 1}], got {index}")
        return index

    def set_thrust_scale(self, engine: int, scale: float, index: int = 0) -> None:
        """Scale engine ``engine``'s thrust by ``scale`` in [0, 2] (0 = engine out)."""
        e = check_engine(engine)
        if not (math.isfinite(scale) and 0.0 <= scale <= 2.0):
            raise ValueError(f"scale must be in [0, 2], got {scale!r}")
        i = self._check_index(index)
        self.thrust_scale[i, e] = scale
        self._mark(i)

    def set_stuck(self, engine: int, eps_deg: float, psi_deg: float, index: int = 0) -> None:
        """Freeze engine ``engine`` at gimbal elevation ``eps_deg`` and azimuth ``psi_deg``."""
        e = check_engine(engine)
        lim = math.degrees(self.gimbal_limit_rad)
        for name, v in (("eps_deg", eps_deg), ("psi_deg", psi_deg)):
            if not (math.isfinite(v) and abs(v) <= lim + 1e-12):
                raise ValueError(f"{name} must be within the gimbal limit +-{lim:g} deg, got {v!r}")
        i = self._check_index(index)
        self.stuck[i, e] = True
        self.stuck_rad[i, e] = (math.radians(eps_deg), math.radians(psi_deg))
        self._mark(i)

    def set_fluctuation(
        self, engine: int, amplitude: float, period_s: float, phase_deg: float = 0.0, index: int = 0
    ) -> None:
        """Sine thrust fluctuation of relative ``amplitude`` in [0, 1] and ``period_s`` > 0."""
        e = check_engine(engine)
        if not (math.isfinite(amplitude) and 0.0 <= amplitude <= 1.0):
            raise ValueError(f"amplitude must be in [0, 1], got {amplitude!r}")
        if not (math.isfinite(period_s) and period_s > 0.0):
            raise ValueError(f"period_s must be > 0, got {period_s!r}")
        i = self._check_index(index)
        self.fluct_amplitude[i, e] = amplitude
        self.fluct_period_s[i, e] = period_s
        self.fluct_phase_rad[i, e] = math.radians(phase_deg)
        self._mark(i)

    def set_actuator_dynamics(self, rate_limit_dps: float, lag_s: float, index: int = 0) -> None:
        """Gimbal rate limit [deg/s] (inf = none) and first-order lag [s] (0 = none)."""
        if not (rate_limit_dps > 0.0):
            raise ValueError(f"rate_limit_dps must be > 0 (inf for none), got {rate_limit_dps!r}")
        if not (math.isfinite(lag_s) and lag_s >= 0.0):
            raise ValueError(f"lag_s must be >= 0, got {lag_s!r}")
        i = self._check_index(index)
        self.rate_limit_rps[i] = min(self.rate_limit_rps[i], math.radians(rate_limit_dps))
        self.lag_s[i] = max(self.lag_s[i], lag_s)
        self._mark(i)

    # -- sensor faults -------------------------------------------------------------------------
    @staticmethod
    def _signal(signal: str) -> int:
        if signal not in _SIGNAL_INDEX:
            raise ValueError(f"signal must be one of {SENSOR_SIGNALS}, got {signal!r}")
        return _SIGNAL_INDEX[signal]

    def set_sensor_noise(self, signal: str, std_deg, index: int = 0) -> None:
        """White Gaussian noise, std per axis in deg/s (rates) or deg/s^2 (acceleration)."""
        s = self._signal(signal)
        std = np.broadcast_to(np.radians(np.asarray(std_deg, dtype=float)), (3,))
        if not np.all(np.isfinite(std)) or np.any(std < 0):
            raise ValueError(f"std must be finite and >= 0, got {std_deg!r}")
        i = self._check_index(index)
        # Independent noise sources add in variance.
        self.noise_std[i, s] = np.sqrt(self.noise_std[i, s] ** 2 + std**2)
        self.sensor_corrupt = True
        self._mark(i)

    def set_sensor_bias(self, signal: str, bias_deg, index: int = 0) -> None:
        """Constant bias per axis in deg/s (rates) or deg/s^2 (acceleration)."""
        s = self._signal(signal)
        b = np.broadcast_to(np.radians(np.asarray(bias_deg, dtype=float)), (3,))
        if not np.all(np.isfinite(b)):
            raise ValueError(f"bias must be finite, got {bias_deg!r}")
        i = self._check_index(index)
        self.bias[i, s] += b
        self.sensor_corrupt = True
        self._mark(i)

    def set_sensor_delay(self, signal: str, delay_s: float, index: int = 0) -> None:
        """Transport delay, rounded to whole control steps (0.04 s)."""
        s = self._signal(signal)
        if not (math.isfinite(delay_s) and 0.0 <= delay_s <= 2.0):
            raise ValueError(f"delay_s must be in [0, 2], got {delay_s!r}")
        steps = int(round(delay_s / self.control_dt_s))
        i = self._check_index(index)
        self.delay_steps[i, s] = max(self.delay_steps[i, s], steps)
        self.sensor_corrupt = True
        self._mark(i)


@njit(cache=True)
def _clear_rows(
    rows, scale, fl_amp, fl_period, fl_phase, stuck, stuck_rad, rate_limit, lag, noise, bias,
    delay, next_onset,
):  # fmt: skip
    """The nominal fault state of vehicles ``rows`` (see :meth:`FaultInterface.clear`), in
    one compiled pass: an autoreset clears one vehicle, and a dozen row assignments from
    Python cost more than the rest of its reset."""
    for k in rows:
        for i in range(scale.shape[1]):
            scale[k, i] = 1.0
            fl_amp[k, i] = 0.0
            fl_period[k, i] = 1.0
            fl_phase[k, i] = 0.0
            stuck[k, i] = False
            stuck_rad[k, i, 0] = 0.0
            stuck_rad[k, i, 1] = 0.0
        rate_limit[k] = math.inf
        lag[k] = 0.0
        for j in range(noise.shape[1]):
            delay[k, j] = 0
            for i in range(noise.shape[2]):
                noise[k, j, i] = 0.0
                bias[k, j, i] = 0.0
        next_onset[k] = math.inf
