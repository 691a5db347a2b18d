"""Gain design for the classic controllers: a repeatable method, no hand-set numbers.

The design targets live in ``configs/controllers.yaml``; this module turns them into gains.

NDI (6.1). The inversion leaves the decoupled error dynamics ``e'' + Kd e' + Kp e = 0`` per
axis. Pole placement: a double pole pair of damping ``zeta`` and natural frequency ``w_n`` with
``Kp = w_n^2``, ``Kd = 2 zeta w_n``; ``w_n`` is solved (Brent's method) so that the ideal
closed loop's 2 % settling time of a unit step equals the target (measured with
:func:`spaceplane_env.metrics.step_metrics` on the closed-form response).

NDI-TSS and INDI (6.2, 6.3). Outer loop ``omega_ref = N^-1 Kp (theta_ref - theta)``, inner loop
``omega' = Kd (omega_ref - omega)`` with ``Kd = ratio Kp`` (the time-scale ratio from the config).
The ideal cascade per axis is ``e'' + Kd e' + Kd Kp e = 0``: damping ``sqrt(ratio) / 2`` (a
ratio of 4 is critically damped) and natural frequency ``sqrt(ratio) Kp``; ``Kp`` is solved so
that its 2 % settling time equals the target.

LQR (App. D). Bryson's rule (eq. D.7) gives the starting weights ``Q = diag(1/dx_max^2)``,
``R = diag(1/du_max^2)``; the gain ``K = R^-1 B^T P`` comes from the continuous algebraic Riccati
equation (:func:`scipy.linalg.solve_continuous_are`). One scalar ``rho`` per channel
(longitudinal: the pitch input; lateral: the roll and yaw inputs) then scales those entries of
``R`` and is solved (Brent's method on log rho, longitudinal first) so that the linear closed
loop's 2 % settling time of a step in the channel's commanded angle (alpha, sigma) equals the
target. That is the "iterative" weight choice of D.2 made repeatable.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import expm, solve_continuous_are
from scipy.optimize import brentq

from spaceplane_env.metrics import step_metrics

__all__ = [
    "Gains",
    "LqrGains",
    "cascade_gains",
    "lqr_gains",
    "ndi_gains",
    "riccati_residual",
]


@dataclass(frozen=True)
class Gains:
    """NDI-family gains per axis (alpha, beta, sigma): kp [1/s^2 or 1/s], kd [1/s]."""

    kp: np.ndarray
    kd: np.ndarray
    method: str
    targets: dict = field(default_factory=dict)


@dataclass(frozen=True)
class LqrGains:
    """LQR design: k (3, 6) on dx = (p, q, r, alpha, beta, sigma) - reference; a, b, q, r, p."""

    k: np.ndarray
    a: np.ndarray
    b: np.ndarray
    q: np.ndarray
    r: np.ndarray
    p: np.ndarray
    rho: tuple[float, float]
    method: str

    @property
    def closed_loop_eigenvalues(self) -> np.ndarray:
        return np.linalg.eigvals(self.a - self.b @ self.k)


def _settling(t: np.ndarray, y: np.ndarray) -> float:
    return step_metrics(t, y, 1.0, 0.0).settling_time


def _second_order_response(t: np.ndarray, wn: float, zeta: float) -> np.ndarray:
    if abs(zeta - 1.0) < 1e-9:
        return 1.0 - (1.0 + wn * t) * np.exp(-wn * t)
    if zeta < 1.0:
        wd = wn * np.sqrt(1.0 - zeta**2)
        return 1.0 - np.exp(-zeta * wn * t) * (
            np.cos(wd * t) + zeta / np.sqrt(1.0 - zeta**2) * np.sin(wd * t)
        )
    s = np.sqrt(zeta**2 - 1.0)
    p1, p2 = wn * (zeta - s), wn * (zeta + s)
    return 1.0 - (p2 * np.exp(-p1 * t) - p1 * np.exp(-p2 * t)) / (p2 - p1)


def _cascade_response(t: np.ndarray, kp: float, ratio: float) -> np.ndarray:
    return _second_order_response(t, np.sqrt(ratio) * kp, 0.5 * np.sqrt(ratio))


def _check_target(settling_time_s: float) -> None:
    if not (np.isfinite(settling_time_s) and 0.1 <= settling_time_s <= 60.0):
        raise ValueError(f"settling_time_s must be in [0.1, 60] s, got {settling_time_s}")


def _rate_for_settling(target: float, response) -> float:
    """The rate w [1/s] for which ``response(t, w)``, a unit step response, settles (2 %) in
    ``target`` seconds."""
    _check_target(target)
    t = np.linspace(0.0, 20.0 * target, 20001)
    return brentq(
        lambda w: _settling(t, response(t, w)) - target, 0.5 / target, 50.0 / target, xtol=1e-10
    )


def ndi_gains(settling_time_s, damping: float = 1.0) -> Gains:
    """Pole placement for NDI; settling_time_s scalar or (3,) per axis [s]."""
    ts = np.broadcast_to(np.asarray(settling_time_s, dtype=float), (3,))
    if not (0.3 <= damping <= 3.0):
        raise ValueError(f"damping must be in [0.3, 3], got {damping}")
    kp, kd = np.empty(3), np.empty(3)
    for k, target in enumerate(ts):
        wn = _rate_for_settling(target, lambda t, w: _second_order_response(t, w, damping))
        kp[k], kd[k] = wn**2, 2.0 * damping * wn
    return Gains(
        kp,
        kd,
        "pole placement, 2nd-order error dynamics",
        {"settling_time_s": ts.tolist(), "damping": damping},
    )


def cascade_gains(settling_time_s, time_scale_ratio: float = 4.0) -> Gains:
    """Outer/inner first-order loops for NDI-TSS and INDI; Kd = ratio Kp."""
    ts = np.broadcast_to(np.asarray(settling_time_s, dtype=float), (3,))
    if not (1.5 <= time_scale_ratio <= 50.0):
        raise ValueError(f"time_scale_ratio must be in [1.5, 50], got {time_scale_ratio}")
    kp, kd = np.empty(3), np.empty(3)
    for k, target in enumerate(ts):
        a = _rate_for_settling(target, lambda t, a: _cascade_response(t, a, time_scale_ratio))
        kp[k], kd[k] = a, time_scale_ratio * a
    return Gains(
        kp,
        kd,
        "pole placement, time-scale-separated cascade",
        {"settling_time_s": ts.tolist(), "time_scale_ratio": time_scale_ratio},
    )


def riccati_residual(a, b, q, r, p) -> float:
    """Largest |A^T P + P A - P B R^-1 B^T P + Q| relative to |Q| (eq. D.8b)."""
    res = a.T @ p + p @ a - p @ b @ np.linalg.solve(r, b.T) @ p + q
    return float(np.max(np.abs(res)) / np.max(np.abs(q)))


def _care_gain(a, b, q, r):
    p = solve_continuous_are(a, b, q, r)
    return np.linalg.solve(r, b.T @ p), p


# State order (p, q, r, alpha, beta, sigma) as eq. E.6.
LONGITUDINAL = np.array([1, 3])
LATERAL = np.array([0, 2, 4, 5])


def _step_settling(acl: np.ndarray, axis_state: int, t_end: float) -> float:
    """2 % settling time of the commanded angle after a unit reference step (linear model)."""
    t = np.linspace(0.0, t_end, 1501)
    e0 = np.zeros(acl.shape[0])
    e0[axis_state] = -1.0
    lam, vec = np.linalg.eig(acl)
    if np.linalg.cond(vec) < 1e8:
        # Modal solution e(t) = V exp(lambda t) V^-1 e0, all samples at once.
        c = np.linalg.solve(vec, e0)
        y = 1.0 + np.real((vec[axis_state] * c) @ np.exp(np.outer(lam, t)))
    else:  # nearly defective: step the exact discrete map
        phi = expm(acl * (t[1] - t[0]))
        e = e0.copy()
        y = np.empty(t.size)
        for k in range(t.size):
            y[k] = 1.0 + e[axis_state]
            e = phi @ e
    if not np.all(np.isfinite(y)):
        return float("inf")
    return _settling(t, y)


def lqr_gains(
    a: np.ndarray,
    b: np.ndarray,
    dx_max: np.ndarray,
    du_max: np.ndarray,
    settling_time_s: float | None = None,
    *,
    decoupled: bool,
) -> LqrGains:
    """LQR on dx = (p, q, r, alpha, beta, sigma) with Bryson weights and one R scale per channel.

    a (6, 6), b (6, 3); dx_max (6,), du_max (3,) Bryson amplitudes (units of the states and
    inputs); settling_time_s: target for the rho search (None keeps Bryson's rho = 1);
    decoupled: design the longitudinal (q, alpha; input y) and lateral (p, r, beta, sigma;
    inputs x, z) channels separately (App. D.3), otherwise one coupled design (App. D.4); either
    way rho_lon scales the pitch input's weight and rho_lat the roll and yaw inputs'.
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    if a.shape != (6, 6) or b.shape != (6, 3):
        raise ValueError(f"a must be (6, 6) and b (6, 3), got {a.shape}, {b.shape}")
    dx_max = np.asarray(dx_max, dtype=float)
    du_max = np.asarray(du_max, dtype=float)
    if np.any(dx_max <= 0) or np.any(du_max <= 0):
        raise ValueError("dx_max and du_max must be > 0 (Bryson amplitudes)")
    q = np.diag(1.0 / dx_max**2)
    r0 = np.diag(1.0 / du_max**2)
    if decoupled:
        a_use = np.zeros_like(a)
        b_use = np.zeros_like(b)
        for rows, cols in ((LONGITUDINAL, [1]), (LATERAL, [0, 2])):
            a_use[np.ix_(rows, rows)] = a[np.ix_(rows, rows)]
            b_use[np.ix_(rows, cols)] = b[np.ix_(rows, cols)]
    else:
        a_use, b_use = a, b

    def design(rho_lon: float, rho_lat: float):
        r = r0.copy()
        r[1, 1] *= rho_lon
        r[0, 0] *= rho_lat
        r[2, 2] *= rho_lat
        # Solve in inputs normalised by their Bryson amplitude (R of order one), then map back:
        # u = du_max * v, so B_v = B diag(du_max) and R_v = diag(du_max) R diag(du_max).
        b_v = b_use * du_max[None, :]
        r_v = du_max[:, None] * r * du_max[None, :]
        k_v, p = _care_gain(a_use, b_v, q, r_v)
        return du_max[:, None] * k_v, p, r

    rho = [1.0, 1.0]
    if settling_time_s is not None:
        _check_target(settling_time_s)
        t_end = 8.0 * settling_time_s

        def miss(log_rho: float, which: int) -> float:
            rr = list(rho)
            rr[which] = np.exp(log_rho)
            try:
                k, _, _ = design(*rr)
            except np.linalg.LinAlgError:
                return np.inf
            axis = 3 if which == 0 else 5
            return _step_settling(a_use - b_use @ k, axis, t_end) - settling_time_s

        for which in (0, 1):
            lo, hi = np.log(1e-6), np.log(1e6)
            try:
                lr = brentq(miss, lo, hi, args=(which,), xtol=1e-2)
            except ValueError:
                lr = 0.0  # no bracket: keep Bryson's weights
            rho[which] = float(np.exp(lr))
    k, p, r = design(*rho)
    method = "LQR, Bryson weights, R scaled per channel to the settling target" + (
        " (decoupled, App. D.3)" if decoupled else " (coupled, App. D.4)"
    )
    return LqrGains(k=k, a=a_use, b=b_use, q=q, r=r, p=p, rho=(rho[0], rho[1]), method=method)


def lqi_gains(lqr: LqrGains, angle_max_rad: float, integral_time_s: float) -> LqrGains:
    """LQR with integral action: the design of ``lqr`` (its ``a``, ``b``, ``q`` and scaled
    ``r``) on the state augmented with ``xi``, the integral of the angle errors [rad s],
    ``xi_dot = (alpha, beta, sigma) - reference``, weighted by Bryson's rule with
    ``xi_max = angle_max_rad * integral_time_s`` (the error the integral may accumulate over
    ``integral_time_s`` seconds). Returns ``k`` (3, 9) on ``(dx, xi)``."""
    if not (np.isfinite(integral_time_s) and integral_time_s > 0.0):
        raise ValueError(f"integral_time_s must be a finite number > 0 s, got {integral_time_s!r}")
    if not (np.isfinite(angle_max_rad) and angle_max_rad > 0.0):
        raise ValueError(f"angle_max_rad must be > 0, got {angle_max_rad!r}")
    a = np.zeros((9, 9))
    a[:6, :6] = lqr.a
    a[6:, 3:6] = np.eye(3)
    b = np.zeros((9, 3))
    b[:6] = lqr.b
    q = np.zeros((9, 9))
    q[:6, :6] = lqr.q
    q[6:, 6:] = np.eye(3) / (angle_max_rad * integral_time_s) ** 2
    k, p = _care_gain(a, b, q, lqr.r)
    method = (
        lqr.method
        + f"; integral action on the angle errors (xi_max = angle_max x {integral_time_s:g} s)"
    )
    return LqrGains(k=k, a=a, b=b, q=q, r=lqr.r, p=p, rho=lqr.rho, method=method)
