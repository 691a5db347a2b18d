"""Classic attitude controllers commanding moment fractions (thesis ch. 6, App. D and E).

Every controller is called once per 0.04 s control step as
``controller.command(measurement, reference) -> eta`` with ``eta`` (3,) in [-1, 1] the moment
fractions of eq. E.11 (``M_cmd = eta * moment_max_b``, the allocator's scale). ``measurement``
is what the sensors report (:class:`Measurement`, a dict or an array), ``reference`` the
commanded ``(alpha, beta, sigma)`` [rad]. The controllers know the vehicle only through a
:class:`~baselines.model.NominalModel` built from the nominal configuration.

* :class:`NdiController` (6.1): one inversion of the second-order attitude dynamics,
  ``theta_ddot = d(N w)/dtheta N w + N I^-1 (M_a + M_c - w x I w)`` with the virtual control
  ``v = Kp (theta_ref - theta) - Kd theta_dot``; the nominal aerodynamic moment is inverted too.
* :class:`NdiTssController` (6.2): outer loop ``w_ref = N^-1 Kp (theta_ref - theta)``, inner
  loop ``M_c = I Kd (w_ref - w) + w x I w - M_a``.
* :class:`IndiController` (6.3): same outer loop; the inner loop is incremental,
  ``M_c = M_c,prev + I (Kd (w_ref - w) - w_dot_measured)``, so the model's moments drop out.
* :class:`LqrController` (App. D.3): decoupled longitudinal (q, alpha) and lateral
  (p, r, beta, sigma) designs with a diagonal inertia, inputs the control moments [N m].
* :class:`MfLqrController` (App. D.4, E.12): one coupled design in moment fractions with the
  full inertia tensor.

* :class:`AdaptiveIndiController` (``aindi``; Smeur, Chu and de Croon, JGCD 2016): INDI whose
  angular acceleration (the derivative of the filtered rate gyro, as in Paparazzi) and
  actuator feedback pass through one and the same low-pass, so that the increment is taken
  on synchronised signals, with the control effectiveness estimated online per axis
  (normalised least mean squares on the filtered increments).
* :class:`LqiController` and :class:`MfLqiController` (``lqi``, ``mf-lqi``): the two LQRs
  with integral action on the three angle errors (one Riccati design on the augmented state),
  so that a model mismatch leaves no steady error.

Both LQRs add the nominal trim moment at the reference attitude as a feed-forward, so that
``Delta u = 0`` holds the commanded attitude on the nominal vehicle. Gains come from
:mod:`baselines.gains` (pole placement for the NDIs, continuous Riccati equation for the LQRs),
from the design targets in ``configs/controllers.yaml``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from baselines.gains import Gains, LqrGains
from baselines.kinematics import attitude_matrix, attitude_matrix_inverse, theta_dot_jacobian

__all__ = [
    "AdaptiveIndiController",
    "Controller",
    "IndiController",
    "LqiController",
    "LqrController",
    "Measurement",
    "MfLqiController",
    "MfLqrController",
    "NdiController",
    "NdiTssController",
]

_KEYS_THETA = ("alpha", "beta", "sigma")


def _cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


_KEYS_OMEGA = ("p", "q", "r")


@dataclass(frozen=True)
class Measurement:
    """What the sensors report at one control step.

    theta_rad: (3,) alpha, beta, sigma [rad]; omega_radps: (3,) body rates p, q, r [rad/s];
    omega_dot_radps2: (3,) angular acceleration about the body axes [rad/s^2] (INDI) or None.
    """

    theta_rad: np.ndarray
    omega_radps: np.ndarray
    omega_dot_radps2: np.ndarray | None = None

    @classmethod
    def from_any(cls, obj) -> Measurement:
        """Accept a Measurement, a dict (keys alpha..r or theta/omega/omega_dot, SI) or an
        array ``[alpha, beta, sigma, p, q, r(, p_dot, q_dot, r_dot)]``."""
        if isinstance(obj, Measurement):
            return obj
        if isinstance(obj, dict):
            if "theta" in obj:
                th = np.asarray(obj["theta"], dtype=float)
                om = np.asarray(obj["omega"], dtype=float)
            else:
                th = np.array([obj[k] for k in _KEYS_THETA], dtype=float)
                om = np.array([obj[k] for k in _KEYS_OMEGA], dtype=float)
            wd = obj.get("omega_dot")
            wd = None if wd is None else np.asarray(wd, dtype=float)
        else:
            arr = np.asarray(obj, dtype=float).ravel()
            if arr.size not in (6, 9):
                raise ValueError(f"measurement array must have 6 or 9 entries, got {arr.size}")
            th, om = arr[:3], arr[3:6]
            wd = arr[6:9] if arr.size == 9 else None
        if th.shape != (3,) or om.shape != (3,) or (wd is not None and wd.shape != (3,)):
            raise ValueError("measurement theta, omega and omega_dot must each have 3 entries")
        if not (np.all(np.isfinite(th)) and np.all(np.isfinite(om))):
            raise ValueError("measurement contains non-finite values")
        return cls(th, om, wd)


def _reference(ref) -> np.ndarray:
    if isinstance(ref, dict):
        ref = [ref.get(k, 0.0) for k in _KEYS_THETA]
    r = np.asarray(ref, dtype=float)
    if r.shape != (3,) or not np.all(np.isfinite(r)):
        raise ValueError(f"reference must be a finite (alpha, beta, sigma) in rad, got {ref!r}")
    return r


class Controller:
    """Base class. ``command(measurement, reference) -> eta`` at every 0.04 s step."""

    name = "controller"
    needs_omega_dot = False

    def __init__(self, model, gains: Gains | LqrGains):
        self.model = model
        self.gains = gains
        self.moment_max_b = np.asarray(model.moment_max_b, dtype=float)
        self.dt_s = float(model.dt_s)
        self.reset()

    def reset(self) -> None:
        """Forget the internal state (start of an episode)."""

    def adopt_design(self, other: Controller) -> None:
        """Take ``other``'s design point (nominal model, gains, authority) and keep this
        controller's memory (INDI's last moment, an integrator): a gain schedule's bumpless
        switch between design points."""
        self.model = other.model
        self.gains = other.gains
        self.moment_max_b = other.moment_max_b

    def command(self, measurement, reference) -> np.ndarray:
        m = Measurement.from_any(measurement)
        m_c = self.control_moment_b(m, _reference(reference))
        return np.clip(m_c / self.moment_max_b, -1.0, 1.0)

    def control_moment_b(self, m: Measurement, theta_ref: np.ndarray) -> np.ndarray:
        raise NotImplementedError  # pragma: no cover


class NdiController(Controller):
    """Basic NDI (thesis 6.1): inverts the full second-order attitude dynamics."""

    name = "ndi"

    def control_moment_b(self, m: Measurement, theta_ref: np.ndarray) -> np.ndarray:
        th, w = m.theta_rad, m.omega_radps
        inertia = self.model.inertia_b(th, w)
        n_mat = attitude_matrix(th)
        th_dot = n_mat @ w
        v = self.gains.kp * (theta_ref - th) - self.gains.kd * th_dot
        drift = theta_dot_jacobian(th, w) @ th_dot
        w_dot_des = attitude_matrix_inverse(th) @ (v - drift)
        return inertia @ w_dot_des + _cross3(w, inertia @ w) - self.model.aero_moment_b(th, w)


class NdiTssController(Controller):
    """NDI with time-scale separation (thesis 6.2, eq. 6.8-6.9)."""

    name = "ndi-tss"

    def omega_ref(self, th: np.ndarray, theta_ref: np.ndarray) -> np.ndarray:
        return attitude_matrix_inverse(th) @ (self.gains.kp * (theta_ref - th))

    def control_moment_b(self, m: Measurement, theta_ref: np.ndarray) -> np.ndarray:
        th, w = m.theta_rad, m.omega_radps
        inertia = self.model.inertia_b(th, w)
        v_w = self.gains.kd * (self.omega_ref(th, theta_ref) - w)
        return inertia @ v_w + _cross3(w, inertia @ w) - self.model.aero_moment_b(th, w)


class IndiController(NdiTssController):
    """Incremental NDI (thesis 6.3): ``Delta M = I (v_w - w_dot_measured)``.

    The previous command is the moment it last asked for, clipped to the allocator's
    authority, which bounds the wind-up when the actuators saturate. On the first step the
    increment starts from the nominal trim moment of the measured attitude.
    """

    name = "indi"
    needs_omega_dot = True

    def reset(self) -> None:
        self._m_prev = None

    def control_moment_b(self, m: Measurement, theta_ref: np.ndarray) -> np.ndarray:
        if m.omega_dot_radps2 is None:
            raise ValueError("INDI needs the measured angular acceleration (omega_dot)")
        th, w = m.theta_rad, m.omega_radps
        inertia = self.model.inertia_b(th, w)
        if self._m_prev is None:
            self._m_prev = _cross3(w, inertia @ w) - self.model.aero_moment_b(th, w)
        v_w = self.gains.kd * (self.omega_ref(th, theta_ref) - w)
        m_c = self._m_prev + inertia @ (v_w - m.omega_dot_radps2)
        m_c = np.clip(m_c, -self.moment_max_b, self.moment_max_b)
        self._m_prev = m_c
        return m_c


class _LqrBase(Controller):
    """State feedback ``Delta u = -K Delta x`` about the commanded attitude plus trim."""

    def control_moment_b(self, m: Measurement, theta_ref: np.ndarray) -> np.ndarray:
        dx = np.concatenate([m.omega_radps, m.theta_rad - theta_ref])
        du = -self.gains.k @ dx
        m_trim = self.model.trim_moment_b(theta_ref)
        return m_trim + self._to_moment(du)

    def _to_moment(self, du: np.ndarray) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError


class LqrController(_LqrBase):
    """LQR of App. D.3: inputs the control moments [N m], decoupled, diagonal inertia."""

    name = "lqr"

    def _to_moment(self, du: np.ndarray) -> np.ndarray:
        return du


class MfLqrController(_LqrBase):
    """Moment-fraction LQR of App. D.4 / eq. E.12: inputs eta, coupled, full inertia."""

    name = "mf-lqr"

    def _to_moment(self, du: np.ndarray) -> np.ndarray:
        return du * self.moment_max_b


class AdaptiveIndiController(IndiController):
    """Adaptive INDI (Smeur, Chu, de Croon, "Adaptive Incremental Nonlinear Dynamic Inversion
    for Attitude Control of Micro Air Vehicles", JGCD 39(3), 2016; as flown in Paparazzi's
    ``stabilization_indi``).

    Same outer loop and virtual control as INDI, ``v_w = Kd (w_ref - w)``. As in Paparazzi,
    the angular acceleration is the derivative of the *filtered* rate gyro,
    ``w_dot_f = (F(w)_k - F(w)_(k-1)) / dt``, and the actuator feedback (the control moment the
    last step applied, INDI's ``M_c,prev``) passes through the same second-order low-pass
    ``F`` (:class:`spaceplane_env.signals.Biquad`, ``filter_hz``), so that the increment is
    taken on synchronised signals (the filter's delay acts on both, and drops out of the
    increment). With ``omega_dot_source: sensor`` the filter acts on the measured angular
    acceleration instead (the thesis's separate sensor). The inversion is divided by an
    online estimate ``g`` of the control effectiveness per axis (1 on the nominal vehicle):

        M_c = F(M_prev) + I ((v_w - w_dot_f) / g)

        g <- g + mu (d_w - g a) a / (a_min^2 + a^2),   a = I^-1 d F(M_prev),  d_w = d w_dot_f

    (normalised LMS on the increments ``d`` of the filtered signals, per axis, ``g`` kept in
    ``[g_min, g_max]``; an axis adapts only on an informative increment, ``|a| > a_min``).
    ``gains``: the INDI cascade gains; ``adapt``: ``configs/controllers.yaml`` ``aindi``.
    """

    name = "aindi"

    def __init__(self, model, gains: Gains, adapt: dict | None = None):
        from spaceplane_env.signals import Biquad

        a = dict(adapt or {})
        self.filter_hz = float(a.get("filter_hz", 4.0))
        self.mu = float(a.get("mu", 0.05))
        self.g_min = float(a.get("g_min", 0.3))
        self.g_max = float(a.get("g_max", 2.0))
        self.a_min = float(a.get("a_min_radps2", 1e-4))
        self.source = str(a.get("omega_dot_source", "gyro"))
        if self.source not in ("gyro", "sensor"):
            raise ValueError(
                f"aindi omega_dot_source must be 'gyro' or 'sensor', got {self.source!r}"
            )
        if not (0.0 < self.mu <= 1.0):
            raise ValueError(f"aindi mu must be in (0, 1], got {self.mu!r}")
        if not (0.0 < self.g_min <= 1.0 <= self.g_max):
            raise ValueError(
                f"aindi needs 0 < g_min <= 1 <= g_max, got g_min={self.g_min}, g_max={self.g_max}"
            )
        self._f_w = Biquad(self.filter_hz, float(model.dt_s))
        self._f_m = Biquad(self.filter_hz, float(model.dt_s))
        super().__init__(model, gains)
        self.needs_omega_dot = self.source == "sensor"

    def reset(self) -> None:
        super().reset()
        self.g = np.ones(3)
        self._w_last = None  # F(w) of the last step (gyro source)
        self._wf_prev = None
        self._mf_prev = None

    def __copy__(self):
        # a policy copies the designed controller per sub-env: its filters must not be shared
        import copy

        new = self.__class__.__new__(self.__class__)
        new.__dict__.update(self.__dict__)
        new._f_w = copy.deepcopy(self._f_w)
        new._f_m = copy.deepcopy(self._f_m)
        new.g = np.ones(3)
        return new

    def control_moment_b(self, m: Measurement, theta_ref: np.ndarray) -> np.ndarray:
        if self.source == "sensor" and m.omega_dot_radps2 is None:
            raise ValueError("aindi with omega_dot_source 'sensor' needs the angular acceleration")
        th, w = m.theta_rad, m.omega_radps
        inertia = self.model.inertia_b(th, w)
        if self._m_prev is None:
            # at rest on the measured attitude: trim moment, no angular acceleration
            self._m_prev = _cross3(w, inertia @ w) - self.model.aero_moment_b(th, w)
            self._f_m.reset(self._m_prev)
            if self.source == "gyro":
                self._f_w.reset(w)
                self._w_last = np.asarray(w, dtype=float).copy()
            else:
                self._f_w.reset(m.omega_dot_radps2)
        mf = self._f_m(self._m_prev)
        if self.source == "gyro":
            fw = self._f_w(w)
            wf = (fw - self._w_last) / self.dt_s
            self._w_last = fw
        else:
            wf = self._f_w(m.omega_dot_radps2)
        if self._mf_prev is not None:
            a = np.linalg.solve(inertia, mf - self._mf_prev)
            dw = wf - self._wf_prev
            use = np.abs(a) > self.a_min
            step = self.mu * (dw - self.g * a) * a / (self.a_min**2 + a * a)
            self.g = np.clip(np.where(use, self.g + step, self.g), self.g_min, self.g_max)
        self._mf_prev, self._wf_prev = mf, wf
        v_w = self.gains.kd * (self.omega_ref(th, theta_ref) - w)
        m_c = mf + inertia @ ((v_w - wf) / self.g)
        m_c = np.clip(m_c, -self.moment_max_b, self.moment_max_b)
        self._m_prev = m_c
        return m_c


class _LqiBase(_LqrBase):
    """LQR plus integral action: ``Delta u = -K [Delta x; xi]`` with ``xi`` the integral of
    the angle errors ``theta - theta_ref`` [rad s] (forward Euler over the control step).

    The integral is meant for the steady error a model mismatch leaves, not for the transient
    of a commanded step (integrating the step's own error would only add overshoot): an
    axis integrates while its error is within ``integrate_within_rad`` of the command, and
    every axis holds its integral while the command saturates (no wind-up)."""

    def __init__(self, model, gains: LqrGains, integrate_within_rad: float = np.deg2rad(0.4)):
        if not (np.isfinite(integrate_within_rad) and integrate_within_rad > 0.0):
            raise ValueError(f"integrate_within_rad must be > 0, got {integrate_within_rad!r}")
        self.integrate_within_rad = float(integrate_within_rad)
        super().__init__(model, gains)

    def reset(self) -> None:
        self._xi = np.zeros(3)

    def control_moment_b(self, m: Measurement, theta_ref: np.ndarray) -> np.ndarray:
        err = m.theta_rad - theta_ref
        dx = np.concatenate([m.omega_radps, err, self._xi])
        du = -self.gains.k @ dx
        m_c = self.model.trim_moment_b(theta_ref) + self._to_moment(du)
        if np.all(np.abs(m_c) < self.moment_max_b):
            near = np.abs(err) <= self.integrate_within_rad
            self._xi = self._xi + np.where(near, err, 0.0) * self.dt_s
        return m_c


class LqiController(_LqiBase):
    """LQR of App. D.3 (moments, decoupled, diagonal inertia) with integral action."""

    name = "lqi"

    def _to_moment(self, du: np.ndarray) -> np.ndarray:
        return du


class MfLqiController(_LqiBase):
    """Moment-fraction LQR of App. D.4 with integral action."""

    name = "mf-lqi"

    def _to_moment(self, du: np.ndarray) -> np.ndarray:
        return du * self.moment_max_b
