"""TVCAttitude-v1's sensor models, compiled: the rate gyro's derived angular acceleration, the
chamber-pressure thrust sensors and the engines' cut state.

The v0 env reports the plant's exact angular acceleration (the thesis's perfect INDI sensor,
6.3). A vehicle has no such sensor: INDI as flown derives it from the rate gyro (Smeur, Chu and
de Croon, JGCD 2016, sec. III; Paparazzi's ``stabilization_indi``). v1 does the same:

- the gyro is sampled at every integration substep (``h = P_DT``, 0.01 s; the plant records
  the rates in its gyro slots, :data:`spaceplane_env.dynamics.layout.A_GYRO`); each sample
  carries the gyro's bias and white noise (the ``rates`` signal of the sensor faults);
- the samples pass a second-order low-pass filter (Butterworth, cut-off ``f_c``, discretised
  by the bilinear transform with the cut-off pre-warped:
  :func:`spaceplane_env.signals.lowpass_coefficients`) and the filtered rate is
  differentiated by a backward difference over one sample:
  ``omega_dot_k = (y_k - y_{k-1}) / h``;
- the value after the last substep of the control step is the reported angular acceleration;
  the ``angular_acceleration`` signal's own bias, noise and delay then act on it as in v0.

The filter's group delay at low frequency is ``sqrt(2) / (2 pi f_c)`` and the backward
difference adds half a sample (``h / 2``): 15 ms + 5 ms at the default ``f_c = 15 Hz``.

Thrust sensors: each engine's thrust over its nominal thrust at the design point, as its
chamber pressure reports it: the thrust scale of the step (a cut engine's tail-off as the
step's mean), the fluctuation at the end of the step, zero when the tanks are empty. Cut
state: 1.0 for an engine the vehicle has commanded off (the cutoff action, or the
fault-detection shutdown), 0.0 while it is commanded on; an engine that fails on its own is
still "commanded on" and shows only in its thrust.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from spaceplane_env.dynamics.layout import (
    A_GYRO,
    E_FLUCT_AMP,
    E_FLUCT_OMEGA,
    E_FLUCT_PHASE,
    E_SCALE,
    ENG_STRIDE,
    N_ENGINES,
    P_DT,
    P_ENG,
    P_NSUB,
    P_USED_FUEL_MAX,
    P_USED_OX_MAX,
    X_P,
    X_TIME,
    X_USED_FUEL,
    X_USED_OX,
)

#: Filter state columns per vehicle and axis: the two states of the transposed direct form II,
#: the previous filtered rate, 1.0 until the row's first step, and the rates at reset (the
#: filter is put at rest on them, with the gyro's bias then, at that first step).
F_Z1, F_Z2, F_PREV, F_FRESH, F_W0 = 0, 1, 2, 3, 4
N_FILTER = 5
#: Coefficient row: b0, b1, b2, a1, a2 (a0 = 1).
N_COEF = 5


class SensorRows(NamedTuple):
    """What v1's sensor pass reads and writes (held by the env as a plain tuple; see
    ``_kernels``: numba types a plain tuple of arrays cheaply)."""

    gyro_z: np.ndarray  #: (n, N_GYRO_SAMPLES, 3) this step's standard normals of the gyro noise
    noise_std: np.ndarray  #: (n, 2, 3) the fault interface's noise std (rates, omega_dot)
    bias: np.ndarray  #: (n, 2, 3) the fault interface's bias
    filt: np.ndarray  #: (n, 3, N_FILTER) filter state per axis
    coef: np.ndarray  #: (N_COEF,) the filter's coefficients
    thrust: np.ndarray  #: (n, 3) thrust over nominal, as the chamber-pressure sensors report
    cut_step: np.ndarray  #: (n, 3) int64 the control step of each engine's cut, -1: commanded on
    o_extra: int  #: observation column of thrust_frac_1 (then the cut states)


@njit(cache=True, inline="always")
def _rest(filt, k, i, coef, w):
    """Axis ``i`` of vehicle ``k``'s filter at rest on a constant input ``w`` (output ``w``,
    derivative 0): the steady state of the transposed direct form II."""
    filt[k, i, F_Z2] = (coef[2] - coef[4]) * w
    filt[k, i, F_Z1] = (1.0 - coef[0]) * w
    filt[k, i, F_PREV] = w


@njit(cache=True)
def reset_rows(rows, x, sensors):
    """v1's sensor state of the freshly reset vehicles ``rows``: nominal thrust, the filters
    to be put at rest on their first step's reading (the rates at reset plus the gyro's bias
    then: ``F_W0``, ``F_FRESH``). The cut states are the fleet's (``cut_step``)."""
    _, _, _, filt, _, thrust, _, _ = sensors
    for k in rows:
        for i in range(3):
            filt[k, i, F_W0] = x[k, X_P + i]
            filt[k, i, F_FRESH] = 1.0
        for i in range(N_ENGINES):
            thrust[k, i] = 1.0


@njit(cache=True, inline="always")
def sense_row(k, active_k, x, p, aux, acc_meas, obs, sensors):
    """Row ``k`` after the plant step: the derived angular acceleration into ``acc_meas``, the
    thrust sensors and cut states into ``thrust`` and the observation's v1 columns (active rows
    only: a row that did not step keeps its filter, readings and observation)."""
    gz, noise_std, bias, filt, coef, thrust, cut_step, o_extra = sensors
    if active_k:
        nsub = int(p[k, P_NSUB])
        h = p[k, P_DT]
        b0, b1, b2, a1, a2 = coef[0], coef[1], coef[2], coef[3], coef[4]
        for i in range(3):
            sg = noise_std[k, 0, i]
            bg = bias[k, 0, i]
            if filt[k, i, F_FRESH] != 0.0:
                # the row's first step: at rest on what the gyro read at reset (bias included),
                # so that a bias present from the start is no step into the filter
                _rest(filt, k, i, coef, filt[k, i, F_W0] + bg)
                filt[k, i, F_FRESH] = 0.0
            z1 = filt[k, i, F_Z1]
            z2 = filt[k, i, F_Z2]
            prev = filt[k, i, F_PREV]
            d = 0.0
            for s in range(nsub):
                g = aux[k, A_GYRO + 3 * s + i] + bg
                if sg != 0.0:
                    g += sg * gz[k, s, i]
                y = b0 * g + z1
                z1 = b1 * g - a1 * y + z2
                z2 = b2 * g - a2 * y
                d = (y - prev) / h
                prev = y
            filt[k, i, F_Z1] = z1
            filt[k, i, F_Z2] = z2
            filt[k, i, F_PREV] = prev
            acc_meas[k, i] = d
        # (a row that did not step keeps its observation: a reset row's first one)
        t = x[k, X_TIME]
        starved = (
            x[k, X_USED_OX] >= p[k, P_USED_OX_MAX] or x[k, X_USED_FUEL] >= p[k, P_USED_FUEL_MAX]
        )
        for i in range(N_ENGINES):
            e = P_ENG + i * ENG_STRIDE
            f = p[k, e + E_SCALE]
            w = p[k, e + E_FLUCT_OMEGA]
            if w != 0.0:
                f *= 1.0 + p[k, e + E_FLUCT_AMP] * math.sin(w * t + p[k, e + E_FLUCT_PHASE])
            if starved:
                f = 0.0
            thrust[k, i] = f
            obs[k, o_extra + i] = f
            obs[k, o_extra + N_ENGINES + i] = 1.0 if cut_step[k, i] >= 0 else 0.0


@njit(cache=True)
def observe_reset_rows(rows, obs, sensors):
    """The v1 columns of freshly reset vehicles' observations (nominal thrust, engines on)."""
    thrust, cut_step, o_extra = sensors[5], sensors[6], sensors[7]
    for k in rows:
        for i in range(N_ENGINES):
            obs[k, o_extra + i] = thrust[k, i]
            obs[k, o_extra + N_ENGINES + i] = 1.0 if cut_step[k, i] >= 0 else 0.0
