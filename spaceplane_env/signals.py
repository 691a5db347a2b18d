"""Discrete filters shared by the sensor models and the controllers.

One design of the second-order Butterworth low-pass, used where a signal is filtered: the gyro
of TVCAttitude-v1 (:mod:`spaceplane_env.envs`, at the integration step) and the adaptive INDI
controller's synchronised filtering (:mod:`baselines.controllers`, at the control step).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["Biquad", "lowpass_coefficients"]


def lowpass_coefficients(cutoff_hz: float, h_s: float) -> np.ndarray:
    """Second-order Butterworth low-pass at ``cutoff_hz`` for samples ``h_s`` apart, by the
    bilinear transform with the cut-off pre-warped (so the gain there is exactly 1/sqrt(2)):
    ``(b0, b1, b2, a1, a2)`` of ``y_k = b0 x_k + b1 x_{k-1} + b2 x_{k-2} - a1 y_{k-1} -
    a2 y_{k-2}``, unit gain at DC."""
    if not (h_s > 0.0 and math.isfinite(h_s)):
        raise ValueError(f"the sample interval must be a finite number > 0 s, got {h_s!r}")
    if not (0.0 < cutoff_hz < 0.5 / h_s):
        raise ValueError(
            f"the filter's cut-off must be in (0, {0.5 / h_s:g}) Hz (below Nyquist at the "
            f"{h_s:g} s sample interval), got {cutoff_hz!r}"
        )
    k = math.tan(math.pi * cutoff_hz * h_s)  # pre-warped analog cut-off, times h / 2
    q = math.sqrt(2.0)  # 1 / Q of a Butterworth pair
    norm = 1.0 / (1.0 + q * k + k * k)
    b0 = k * k * norm
    return np.array([b0, 2.0 * b0, b0, 2.0 * (k * k - 1.0) * norm, (1.0 - q * k + k * k) * norm])


class Biquad:
    """The filter of :func:`lowpass_coefficients` on a vector signal (transposed direct form
    II), started at rest on a value (``reset``) so that a constant input passes unchanged."""

    def __init__(self, cutoff_hz: float, h_s: float, size: int = 3):
        self.coef = lowpass_coefficients(cutoff_hz, h_s)
        self.z1 = np.zeros(size)
        self.z2 = np.zeros(size)

    def reset(self, value) -> None:
        """At rest on ``value``: the output is ``value`` as long as the input is."""
        b0, _, b2, _, a2 = self.coef
        v = np.asarray(value, dtype=float)
        self.z2 = (b2 - a2) * v
        self.z1 = (1.0 - b0) * v

    def __call__(self, x) -> np.ndarray:
        b0, b1, b2, a1, a2 = self.coef
        x = np.asarray(x, dtype=float)
        y = b0 * x + self.z1
        self.z1 = b1 * x - a1 * y + self.z2
        self.z2 = b2 * x - a2 * y
        return y
