"""Parameter-row construction and the fault hooks that act on it.

A parameter row ``P`` (float64, ``layout.N_PARAM``) holds everything the kernel needs besides the
aero and mass tables: design point, reference geometry, engines, actuator model, integrator
settings, mass mode. Rows of a batch are independent, so each sub-env can fly its own design
point and its own faults.

Fault hooks (engines numbered 1, 2, 3 as in the thesis; ``P`` may be one row (N_PARAM,) or a batch
(n, N_PARAM), changed in place):

- :func:`set_thrust_scale` -- thrust deviation; 0 is an engine out (mass flow scales too).
- :func:`set_thrust_fluctuation` -- thrust factor ``1 + a sin(2 pi t / period + phase)``, evaluated
  inside the kernel at every RHS evaluation (no Python per step).
- :func:`set_stuck` / :func:`clear_stuck` -- the gimbal holds fixed angles whatever the command.
- :func:`set_gimbal_dynamics` -- rate limit and first-order lag (ideal by default).
- :func:`set_disturbance_moment` -- a constant external body moment.
- :func:`apply_fault_interface` -- all of the above from the env's ``FaultInterface`` arrays.
"""

from __future__ import annotations

import math

import numpy as np

from .layout import (
    E_EPS_MAX,
    E_FLUCT_AMP,
    E_FLUCT_OMEGA,
    E_FLUCT_PHASE,
    E_PSI_MAX,
    E_SCALE,
    E_STUCK,
    E_STUCK_EPS,
    E_STUCK_PSI,
    N_ENGINES,
    N_PARAM,
    P_DT,
    P_LAG_GAIN,
    P_MDIST,
    P_RATE_LIMIT,
    engine_slot,
)


def _rows(P) -> np.ndarray:
    P = np.asarray(P)
    if P.dtype != np.float64 or P.shape[-1] != N_PARAM or P.ndim not in (1, 2):
        raise ValueError(
            f"P must be a float64 parameter row ({N_PARAM},) or batch (n, {N_PARAM}), "
            f"got {P.dtype} {P.shape}"
        )
    return P


def set_thrust_scale(P, engine: int, scale: float) -> None:
    """Scale engine ``engine``'s thrust and mass flow (1 nominal, 0 engine out)."""
    P = _rows(P)
    s = float(scale)
    if not math.isfinite(s) or s < 0.0 or s > 2.0:
        raise ValueError(f"thrust scale must be in [0, 2], got {scale!r}")
    P[..., engine_slot(engine, E_SCALE)] = s


def set_thrust_fluctuation(
    P, engine: int, amplitude: float, period_s: float, phase_rad: float = 0.0
) -> None:
    """Sinusoidal thrust fluctuation of relative ``amplitude`` [-] and ``period_s`` [s]."""
    P = _rows(P)
    a = float(amplitude)
    if not math.isfinite(a) or not 0.0 <= a <= 1.0:
        raise ValueError(f"fluctuation amplitude must be in [0, 1], got {amplitude!r}")
    T = float(period_s)
    if not math.isfinite(T) or T <= 0.0:
        raise ValueError(f"fluctuation period_s must be > 0 s, got {period_s!r}")
    P[..., engine_slot(engine, E_FLUCT_AMP)] = a
    P[..., engine_slot(engine, E_FLUCT_OMEGA)] = 0.0 if a == 0.0 else 2.0 * math.pi / T
    P[..., engine_slot(engine, E_FLUCT_PHASE)] = float(phase_rad)


def set_stuck(P, engine: int, eps_rad: float, psi_rad: float) -> None:
    """Engine ``engine``'s gimbal stuck at (eps, psi) [rad] relative to its gimbal zero."""
    P = _rows(P)
    for name, v, k in (("eps", eps_rad, E_EPS_MAX), ("psi", psi_rad, E_PSI_MAX)):
        lim = np.asarray(P[..., engine_slot(engine, k)])
        if not math.isfinite(float(v)) or np.any(abs(float(v)) > lim + 1e-12):
            lim_deg, v_deg = math.degrees(float(np.min(lim))), math.degrees(float(v))
            raise ValueError(
                f"stuck {name} of engine {engine} must lie within the gimbal limit "
                f"+-{lim_deg:.6g} deg, got {v_deg:.6g} deg"
            )
    P[..., engine_slot(engine, E_STUCK)] = 1.0
    P[..., engine_slot(engine, E_STUCK_EPS)] = float(eps_rad)
    P[..., engine_slot(engine, E_STUCK_PSI)] = float(psi_rad)


def clear_stuck(P, engine: int) -> None:
    """Free engine ``engine``'s gimbal again."""
    P = _rows(P)
    P[..., engine_slot(engine, E_STUCK)] = 0.0


def set_gimbal_dynamics(P, rate_limit_rps: float = math.inf, lag_s: float = 0.0) -> None:
    """Gimbal rate limit [rad/s] (inf = none) and first-order lag [s] (0 = none), all engines.

    The lag is applied exactly per substep (zero-order hold of the command over the substep):
    gimbal += (1 - exp(-dt / lag_s)) (target - gimbal).
    """
    P = _rows(P)
    r = float(rate_limit_rps)
    if math.isnan(r) or r <= 0.0:
        raise ValueError(f"rate_limit_rps must be > 0 (inf for none), got {rate_limit_rps!r}")
    tau = float(lag_s)
    if not math.isfinite(tau) or tau < 0.0:
        raise ValueError(f"lag_s must be finite and >= 0 s, got {lag_s!r}")
    P[..., P_RATE_LIMIT] = 0.0 if math.isinf(r) else r
    dt = np.asarray(P[..., P_DT])
    P[..., P_LAG_GAIN] = 1.0 if tau == 0.0 else -np.expm1(-dt / tau)


def set_disturbance_moment(P, moment_b_nm) -> None:
    """Constant external moment in the body frame [N m] (3,)."""
    P = _rows(P)
    m = np.asarray(moment_b_nm, dtype=float)
    if m.shape != (3,) or not np.all(np.isfinite(m)):
        raise ValueError(f"moment_b_nm must be a finite (3,) vector, got {moment_b_nm!r}")
    P[..., P_MDIST : P_MDIST + 3] = m


def apply_fault_interface(P, fi, index=None) -> None:
    """Write a ``FaultInterface``'s actuator faults into parameter rows (in place).

    ``P`` is the (n, N_PARAM) batch matching ``fi.n`` (or one row with ``index``). Reads
    ``thrust_scale``, ``fluct_amplitude``, ``fluct_period_s``, ``fluct_phase_rad``, ``stuck``,
    ``stuck_rad``, ``rate_limit_rps`` and ``lag_s``; sensor faults stay with the env.
    """
    P = _rows(P)
    idx = range(fi.n) if index is None else [int(index)]
    for b in idx:
        row = P if P.ndim == 1 else P[b]
        for i in range(N_ENGINES):
            e = i + 1
            set_thrust_scale(row, e, fi.thrust_scale[b, i])
            set_thrust_fluctuation(
                row, e, fi.fluct_amplitude[b, i], fi.fluct_period_s[b, i], fi.fluct_phase_rad[b, i]
            )
            if fi.stuck[b, i]:
                set_stuck(row, e, fi.stuck_rad[b, i, 0], fi.stuck_rad[b, i, 1])
            else:
                clear_stuck(row, e)
        set_gimbal_dynamics(row, fi.rate_limit_rps[b], fi.lag_s[b])
