"""Step-response and episode metrics (thesis ch. 9.1, eq. 9.1) and the success envelope.

Step metrics follow Ogata (2010) as the thesis lists them (section 9.1):

* delay time: first time the normalised response reaches 0.5;
* rise time: from the first crossing of 0.1 to the first crossing of 0.9 (10-90 %);
* peak time: time of the maximum of the normalised response (``nan`` when it never passes 1);
* maximum overshoot: ``max(y_n) - 1`` as a fraction of the step (0 when there is none);
* settling time: the time after which the response stays within +-2 % of the step size around
  the commanded value (``inf`` when it is outside that band at the end of the record);
* steady-state error: command minus the mean of the last second of the record [same unit as y].

``y_n = (y - y_0) / (y_cmd - y_0)`` is the normalised response. Times are measured from the
step's onset.

Success envelope (SR-CTRL-2). The FESTIP envelope of the thesis's Fig. 2.2 is not printed, so
this module defines one from the thesis's own statements (section 9.1 and 9.2): the commanded
angle is reached "after about 5 seconds" with settling times "close to or below 5 s"; "the
commanded angle cannot go down for the command", apart from a small initial correction that
the thesis ignores. :class:`SuccessEnvelope` holds the numbers (defaults below, overridable in
``configs/controllers.yaml``):

* 2 % settling time <= 5.0 s;
* maximum overshoot <= 0.20 (20 % of the step);
* normalised response never below -0.10 (a 10 % initial counter-motion is tolerated);
* the off-axis angles stay within 0.5 deg of their commanded values;
* control not lost (:class:`LossOfControlBounds`).

Recovery criterion (TVCAttitude-v1, faults that strike after the command step). The envelope
above judges a response from its step; a fault at ``t_f`` after it disturbs a response that
may have settled already. :class:`RecoveryCriterion` then replaces the settling and shape
bounds (its defaults; ``episode_metrics(recovery=...)`` takes others):

* before ``t_f``: overshoot, counter-motion and off-axis bounds of the envelope;
* after ``t_f``: the commanded angle's error grows by at most 1 deg beyond the smallest it
  has been since the onset, and the off-axis angles stay within 1 deg of their commands;
* the response inside the 2 % band for good by ``max(t_step + 5 s, t_f + 3 s)``: within 3 s
  of the onset, and never later than the envelope asks of a fault-free response (a fault in
  the first seconds of the response does not shorten its 5 s);
* control not lost.

``recovery_time`` is the time from the onset to the response's settling for good (0 when the
response never leaves the band after the onset).

Loss of control (:func:`lost_control`) is declared when any state is not finite, when an
aerodynamic angle departs from its command by more than 10 deg, or when a body rate exceeds
20 deg/s; these are far outside any response the thesis reports (rates below 1 deg/s).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

__all__ = [
    "LossOfControlBounds",
    "RecoveryCriterion",
    "StepMetrics",
    "SuccessEnvelope",
    "episode_metrics",
    "lost_control",
    "step_metrics",
]

_AXES = ("alpha", "beta", "sigma")


@dataclass(frozen=True)
class StepMetrics:
    """Metrics of one step response; times in s, overshoot as a fraction of the step."""

    delay_time: float
    rise_time: float
    peak_time: float
    settling_time: float
    overshoot: float
    steady_state_error: float
    undershoot: float

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


@dataclass(frozen=True)
class LossOfControlBounds:
    """Bounds whose violation means the vehicle is no longer under control.

    angle_error_rad: largest tolerated |angle - command| for alpha, beta and sigma [rad].
    rate_radps: largest tolerated |p|, |q|, |r| [rad/s].
    """

    angle_error_rad: float = float(np.deg2rad(10.0))
    rate_radps: float = float(np.deg2rad(20.0))

    def __post_init__(self) -> None:
        if not (self.angle_error_rad > 0.0 and np.isfinite(self.angle_error_rad)):
            raise ValueError(f"angle_error_rad must be finite and > 0, got {self.angle_error_rad}")
        if not (self.rate_radps > 0.0 and np.isfinite(self.rate_radps)):
            raise ValueError(f"rate_radps must be finite and > 0, got {self.rate_radps}")


@dataclass(frozen=True)
class SuccessEnvelope:
    """The step-response envelope a run must stay in to count as a success (SR-CTRL-2).

    settling_time_s: largest 2 % settling time [s]; overshoot_max: largest overshoot [fraction
    of the step]; undershoot_max: largest counter-motion [fraction of the step];
    off_axis_rad: largest deviation of the non-commanded angles from their commands [rad];
    settling_band: the settling band [fraction of the step].
    """

    settling_time_s: float = 5.0
    overshoot_max: float = 0.20
    undershoot_max: float = 0.10
    off_axis_rad: float = float(np.deg2rad(0.5))
    settling_band: float = 0.02
    loss: LossOfControlBounds = field(default_factory=LossOfControlBounds)

    def __post_init__(self) -> None:
        for name in ("settling_time_s", "overshoot_max", "undershoot_max", "off_axis_rad"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} must be finite and >= 0, got {value}")
        if not (0.0 < self.settling_band < 1.0):
            raise ValueError(f"settling_band must be in (0, 1), got {self.settling_band}")

    @classmethod
    def from_dict(cls, d: dict) -> SuccessEnvelope:
        """Build from a config mapping with angles in degrees (``off_axis_deg`` etc.)."""
        loss = d.get("loss_of_control", {})
        return cls(
            settling_time_s=float(d.get("settling_time_s", 5.0)),
            overshoot_max=float(d.get("overshoot_max", 0.20)),
            undershoot_max=float(d.get("undershoot_max", 0.10)),
            off_axis_rad=float(np.deg2rad(d.get("off_axis_deg", 0.5))),
            settling_band=float(d.get("settling_band", 0.02)),
            loss=LossOfControlBounds(
                angle_error_rad=float(np.deg2rad(loss.get("angle_error_deg", 10.0))),
                rate_radps=float(np.deg2rad(loss.get("rate_degps", 20.0))),
            ),
        )


@dataclass(frozen=True)
class RecoveryCriterion:
    """When a response hit by a fault after its step counts as recovered (module docstring).

    recovery_time_s: the response must be inside the settling band for good this long after
        the onset, or by the envelope's settling time, whichever is later [s];
    deviation_rad: largest growth of |angle - command| of the commanded angle after the onset,
        beyond the smallest it has been since the onset [rad];
    off_axis_rad: largest deviation of the other angles after the onset [rad].
    """

    recovery_time_s: float = 3.0
    deviation_rad: float = float(np.deg2rad(1.0))
    off_axis_rad: float = float(np.deg2rad(1.0))

    def __post_init__(self) -> None:
        for name in ("recovery_time_s", "deviation_rad", "off_axis_rad"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} must be finite and > 0, got {value}")

    @classmethod
    def from_dict(cls, d: dict) -> RecoveryCriterion:
        """Build from a config mapping with angles in degrees (``recovery_time_s``,
        ``deviation_deg``, ``off_axis_deg``)."""
        vals = {}
        for key, default in (
            ("recovery_time_s", 3.0),
            ("deviation_deg", 1.0),
            ("off_axis_deg", 1.0),
        ):
            v = d.get(key, default)
            ok = (
                isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v) and v > 0
            )
            if not ok:
                raise ValueError(f"recovery {key} must be a finite number > 0, got {v!r}")
            vals[key] = float(v)
        return cls(
            recovery_time_s=vals["recovery_time_s"],
            deviation_rad=float(np.deg2rad(vals["deviation_deg"])),
            off_axis_rad=float(np.deg2rad(vals["off_axis_deg"])),
        )


def _first_crossing(t: np.ndarray, yn: np.ndarray, level: float) -> float:
    """First time yn reaches ``level`` (linear interpolation between samples); nan if never."""
    idx = np.flatnonzero(yn >= level)
    if idx.size == 0:
        return float("nan")
    k = int(idx[0])
    if k == 0:
        return float(t[0])
    y0, y1 = yn[k - 1], yn[k]
    frac = (level - y0) / (y1 - y0) if y1 != y0 else 1.0
    return float(t[k - 1] + frac * (t[k] - t[k - 1]))


def step_metrics(
    t_s: np.ndarray,
    y: np.ndarray,
    y_cmd: float,
    y_0: float | None = None,
    *,
    band: float = 0.02,
    t_step_s: float = 0.0,
    final_window_s: float = 1.0,
) -> StepMetrics:
    """Ogata step-response metrics of the record ``(t_s, y)`` for a step to ``y_cmd``.

    t_s: sample times [s], strictly increasing; y: response (any unit, same as y_cmd);
    y_0: value before the step (default y[0]); band: settling band as a fraction of the step;
    t_step_s: time of the step's onset [s] (times are reported from it); final_window_s: the
    steady-state error is the command less the mean of the last ``final_window_s`` seconds.
    A record with a non-finite sample (a vehicle lost) gives NaN metrics and an infinite
    settling time.
    """
    t = np.asarray(t_s, dtype=float)
    yy = np.asarray(y, dtype=float)
    if t.ndim != 1 or yy.shape != t.shape or t.size < 2:
        raise ValueError("t_s and y must be 1-D arrays of equal length >= 2")
    if np.any(np.diff(t) <= 0.0):
        raise ValueError("t_s must be strictly increasing")
    if not (0.0 < band < 1.0):
        raise ValueError(f"band must be in (0, 1), got {band}")
    if not (np.isfinite(t_step_s) and t_step_s < t[-1]):
        raise ValueError(
            f"t_step_s must be finite and before the last sample ({t[-1]:g} s), got {t_step_s}"
        )
    if not (np.isfinite(final_window_s) and final_window_s >= 0.0):
        raise ValueError(f"final_window_s must be finite and >= 0 s, got {final_window_s}")
    y0 = float(yy[0]) if y_0 is None else float(y_0)
    step = float(y_cmd) - y0
    if step == 0.0 or not np.isfinite(step):
        raise ValueError(f"y_cmd must differ from y_0 and be finite, got y_cmd={y_cmd}, y_0={y0}")
    if not np.all(np.isfinite(yy)):
        nan = float("nan")
        return StepMetrics(nan, nan, nan, float("inf"), nan, nan, nan)
    sel = t >= t_step_s
    t = t[sel] - t_step_s
    yn = (yy[sel] - y0) / step
    t10 = _first_crossing(t, yn, 0.1)
    t90 = _first_crossing(t, yn, 0.9)
    delay = _first_crossing(t, yn, 0.5)
    k_peak = int(np.argmax(yn))
    overshoot = max(0.0, float(yn[k_peak]) - 1.0)
    peak_time = float(t[k_peak]) if overshoot > 0.0 else float("nan")
    outside = np.flatnonzero(np.abs(yn - 1.0) > band)
    if outside.size == 0:
        settling = 0.0
    elif outside[-1] == yn.size - 1:
        settling = float("inf")
    else:
        k = int(outside[-1])
        # Interpolate the last exit from the band between samples k and k+1.
        e0, e1 = abs(yn[k] - 1.0) - band, abs(yn[k + 1] - 1.0) - band
        frac = e0 / (e0 - e1) if e0 != e1 else 0.0
        settling = float(t[k] + frac * (t[k + 1] - t[k]))
    tail = t >= t[-1] - final_window_s
    sse = float(y_cmd) - float(np.mean(yy[sel][tail]))
    undershoot = max(0.0, -float(np.min(yn)))
    return StepMetrics(
        delay_time=delay,
        rise_time=t90 - t10,
        peak_time=peak_time,
        settling_time=settling,
        overshoot=overshoot,
        steady_state_error=sse,
        undershoot=undershoot,
    )


def lost_control(
    theta_rad: np.ndarray,
    theta_cmd_rad: np.ndarray,
    omega_radps: np.ndarray,
    bounds: LossOfControlBounds | None = None,
) -> bool:
    """True when any sample breaks the :class:`LossOfControlBounds` or is not finite.

    theta_rad, theta_cmd_rad: (n, 3) or (3,) alpha, beta, sigma and their commands [rad];
    omega_radps: (n, 3) or (3,) body rates p, q, r [rad/s].
    """
    b = LossOfControlBounds() if bounds is None else bounds
    th = np.atleast_2d(np.asarray(theta_rad, dtype=float))
    tc = np.atleast_2d(np.asarray(theta_cmd_rad, dtype=float))
    om = np.atleast_2d(np.asarray(omega_radps, dtype=float))
    if not (np.all(np.isfinite(th)) and np.all(np.isfinite(om))):
        return True
    return bool(np.any(np.abs(th - tc) > b.angle_error_rad) or np.any(np.abs(om) > b.rate_radps))


def _trapz(y: np.ndarray, t: np.ndarray) -> float:
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))


def episode_metrics(
    t_s: np.ndarray,
    theta_rad: np.ndarray,
    theta_cmd_rad: np.ndarray,
    omega_radps: np.ndarray,
    eta: np.ndarray,
    u: np.ndarray,
    *,
    axis: int,
    theta_0_rad: float | None = None,
    gimbal_limit_rad: float = float(np.deg2rad(4.0)),
    gimbal_trim_rad: np.ndarray | None = None,
    envelope: SuccessEnvelope | None = None,
    t_step_s: float = 0.0,
    fault_onset_s: float | None = None,
    recovery: RecoveryCriterion | None = None,
) -> dict:
    """All metrics of one step-command episode, as a JSON-friendly dict.

    t_s (n,) [s]; theta_rad, theta_cmd_rad (n, 3): alpha, beta, sigma and commands [rad];
    omega_radps (n, 3) [rad/s]; eta (n, 3) moment fractions; u (n, 7) controls (gimbal angles
    [rad], roll torque [N m]); axis: index of the commanded angle (0 alpha, 1 beta, 2 sigma).
    gimbal_trim_rad: (6,) gimbal angles at trim; the gimbal-usage integrals are taken about it
    (the thesis's int eps_T err includes the trim offset, so the default is zero).

    Keys: the step metrics of :class:`StepMetrics` (times in s, overshoot as a fraction),
    ``int_alpha_err_deg_s``, ``int_beta_err_deg_s``, ``int_sigma_err_deg_s`` (eq. 9.1a, deg s),
    ``int_eta_x_s``, ``int_eta_y_s``, ``int_eta_z_s`` (eq. 9.1b, s), ``int_eps_deg_s`` and
    ``int_psi_deg_s`` (per engine, deg s), ``max_gimbal_deg``, ``saturation_fraction`` (fraction
    of samples with a gimbal within 1e-3 deg of its limit or |eta| >= 1), ``off_axis_max_deg``,
    ``lost_control``, ``success``.

    fault_onset_s: the first onset of a fault after the step [s] (None: none, or every fault
    struck by the step): ``success`` is then judged by ``recovery`` (a
    :class:`RecoveryCriterion`, default one), and the keys ``fault_onset_s``,
    ``recovery_time``, ``post_fault_deviation_deg``, ``post_fault_off_axis_deg`` and
    ``recovered`` are added.
    """
    if axis not in (0, 1, 2):
        raise ValueError(f"axis must be 0, 1 or 2, got {axis}")
    env = SuccessEnvelope() if envelope is None else envelope
    t = np.asarray(t_s, dtype=float)
    th = np.asarray(theta_rad, dtype=float)
    tc = np.asarray(theta_cmd_rad, dtype=float)
    om = np.asarray(omega_radps, dtype=float)
    et = np.asarray(eta, dtype=float)
    uu = np.asarray(u, dtype=float)
    n = t.size
    for name, arr, cols in (
        ("theta_rad", th, 3),
        ("theta_cmd_rad", tc, 3),
        ("omega_radps", om, 3),
        ("eta", et, 3),
        ("u", uu, 7),
    ):
        if arr.shape != (n, cols):
            raise ValueError(f"{name} must have shape ({n}, {cols}), got {arr.shape}")
    lost = lost_control(th, tc, om, env.loss)
    y0 = float(th[0, axis]) if theta_0_rad is None else float(theta_0_rad)
    sm = step_metrics(
        t, th[:, axis], float(tc[-1, axis]), y0, band=env.settling_band, t_step_s=t_step_s
    )
    out: dict = sm.as_dict()
    err = np.abs(tc - th)
    for k, name in enumerate(_AXES):
        out[f"int_{name}_err_deg_s"] = float(np.rad2deg(_trapz(err[:, k], t)))
    for k, name in enumerate(("x", "y", "z")):
        out[f"int_eta_{name}_s"] = _trapz(np.abs(et[:, k]), t)
    trim = np.zeros(6) if gimbal_trim_rad is None else np.asarray(gimbal_trim_rad, dtype=float)
    g = uu[:, :6] - trim
    out["int_eps_deg_s"] = [float(np.rad2deg(_trapz(np.abs(g[:, 2 * i]), t))) for i in range(3)]
    out["int_psi_deg_s"] = [float(np.rad2deg(_trapz(np.abs(g[:, 2 * i + 1]), t))) for i in range(3)]
    out["max_gimbal_deg"] = float(np.rad2deg(np.max(np.abs(uu[:, :6])))) if n else 0.0
    sat = (np.abs(uu[:, :6]) >= gimbal_limit_rad - np.deg2rad(1e-3)).any(axis=1) | (
        np.abs(et) >= 1.0 - 1e-9
    ).any(axis=1)
    out["saturation_fraction"] = float(np.mean(sat))
    off = [k for k in range(3) if k != axis]
    off_dev = float(np.max(err[:, off])) if np.all(np.isfinite(err)) else float("inf")
    out["off_axis_max_deg"] = float(np.rad2deg(off_dev))
    out["lost_control"] = bool(lost)
    if fault_onset_s is not None and fault_onset_s > t_step_s:
        out.update(
            _recovery(t, th, tc, axis, y0, float(fault_onset_s), t_step_s, env, recovery, lost)
        )
        return out
    out["success"] = bool(
        not lost
        and sm.settling_time <= env.settling_time_s
        and sm.overshoot <= env.overshoot_max
        and sm.undershoot <= env.undershoot_max
        and off_dev <= env.off_axis_rad
    )
    return out


def _recovery(t, th, tc, axis, y0, t_f, t_step, env, crit, lost) -> dict:
    """The recovery keys of :func:`episode_metrics` for a fault at ``t_f`` after the step."""
    crit = RecoveryCriterion() if crit is None else crit
    if not np.all(np.isfinite(th)):
        inf = float("inf")
        return dict(
            fault_onset_s=t_f,
            recovery_time=inf,
            post_fault_deviation_deg=inf,
            post_fault_off_axis_deg=inf,
            recovered=False,
            success=False,
        )
    y_cmd = float(tc[-1, axis])
    step = y_cmd - y0
    yn = (th[:, axis] - y0) / step
    off = [k for k in range(3) if k != axis]
    err = np.abs(tc - th)
    pre = (t >= t_step) & (t < t_f)
    post = t >= t_f
    pre_ok = True
    if pre.any():
        pre_ok = (
            max(0.0, float(yn[pre].max()) - 1.0) <= env.overshoot_max
            and max(0.0, -float(yn[pre].min())) <= env.undershoot_max
            and float(err[pre][:, off].max()) <= env.off_axis_rad
        )
    # settled from the first sample after the last one outside the band (inf: never)
    outside = np.flatnonzero(np.abs(yn - 1.0) > env.settling_band)
    if outside.size == 0:
        settled_at, recovery_time = float(t[0]), 0.0
    elif outside[-1] == t.size - 1:
        settled_at = recovery_time = float("inf")
    else:
        settled_at = float(t[outside[-1] + 1])
        recovery_time = max(0.0, settled_at - t_f) if t[outside[-1]] >= t_f else 0.0
    # the growth of the commanded angle's error after the onset, from the smallest it has been
    # since: a fault in the step's own transient starts from that transient's error, and an
    # overshoot after the response passed its command counts in full
    e = err[post, axis]
    dev = float(np.max(e - np.minimum.accumulate(e))) if e.size else 0.0
    off_dev = float(err[post][:, off].max()) if post.any() else 0.0
    deadline = max(t_step + env.settling_time_s, t_f + crit.recovery_time_s)
    recovered = bool(
        not lost
        and settled_at <= deadline
        and dev <= crit.deviation_rad
        and off_dev <= crit.off_axis_rad
    )
    return dict(
        fault_onset_s=t_f,
        recovery_time=recovery_time,
        post_fault_deviation_deg=float(np.rad2deg(dev)),
        post_fault_off_axis_deg=float(np.rad2deg(off_dev)),
        recovered=recovered,
        success=bool(recovered and pre_ok),
    )
