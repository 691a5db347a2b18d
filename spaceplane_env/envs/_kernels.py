"""Compiled per-step helpers of the env: action -> u, and state -> observation, reward, done.

These are not physics (the plant kernel in :mod:`spaceplane_env.dynamics` integrates the
vehicle); they are the env's bookkeeping, compiled so that a step costs little besides the
plant. Every function works on a batch (first axis = vehicle), so the single env (batch of one)
and the vector env run the same code and give the same numbers bit for bit.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from spaceplane_env.dynamics.integrator import (
    advance_row,
    keep_alive,
    ws_size,
    ws_views,
)
from spaceplane_env.dynamics.lanes import run_lanes
from spaceplane_env.dynamics.layout import (
    A_OMEGA_DOT,
    A_STATUS,
    E_FLUCT_AMP,
    E_FLUCT_OMEGA,
    E_FLUCT_PHASE,
    E_SCALE,
    E_STUCK,
    E_STUCK_EPS,
    E_STUCK_PSI,
    E_THRUST,
    ENG_STRIDE,
    N_ENGINES,
    N_RIGID,
    P_DT,
    P_ENG,
    P_LAG_GAIN,
    P_RATE_LIMIT,
    U_RCS_X,
    X_GIMBAL,
    X_P,
    X_TIME,
)
from spaceplane_env.envs._sensors import sense_row
from spaceplane_env.envs.layout import (
    AC_DE,
    AC_DP,
    AC_LIM,
    AC_M0Y,
    AC_M0Z,
    AC_MMAX,
    AC_RCS,
    N_OBS_BASE,
    O_ANGLES,
    O_CMD,
    O_ERR,
    O_GIMBAL,
    O_MACH,
    O_OMEGA_DOT,
    O_PREV,
    O_QBAR,
    O_RATES,
    O_RCS,
    RC_ANGLE_SCALE,
    RC_ERR_MAX,
    RC_N_EFFORT,
    RC_PENALTY,
    RC_RATE_MAX,
    RC_W_EFFORT,
    RC_W_TRACK,
)


# The compiled step's arguments, in named bundles. The env holds each bundle as a plain tuple in
# the field order below (numba types a plain tuple of arrays at the cost of its arrays; a
# NamedTuple instance takes numba's slow typing path, several microseconds per call) and the
# compiled functions unpack them by position, so the order here is the one place it is defined.
class PlantRows(NamedTuple):
    """The plant's batch arrays, one row per vehicle (layouts in
    :mod:`spaceplane_env.dynamics.layout`)."""

    x: np.ndarray  #: (n, n_x) state: before the step, after it the new state
    u: np.ndarray  #: (n, 7) plant command: six gimbal angles [rad], roll torque [N m]
    p: np.ndarray  #: (n, N_PARAM) parameter rows
    at: np.ndarray  #: (n, n_alpha, AT_COLS) aero tables
    mt: np.ndarray  #: (m, n_mt) mass-model tables
    mt_index: np.ndarray  #: (n,) int64 row of ``mt`` per vehicle
    xo: np.ndarray  #: (n, n_x) the plant step's output state
    aux: np.ndarray  #: (n, N_AUX) the plant step's diagnostics


class ActionRows(NamedTuple):
    """From action to plant command."""

    mode: int  #: MODE_THESIS, MODE_GIMBAL or MODE_EXTERNAL
    ac: np.ndarray  #: (n, N_AC) assignment constants (layout AC_*)
    action: np.ndarray  #: (n, n_action) the clipped action of the step
    eta: np.ndarray  #: (n, 3) commanded moment fractions (thesis mode)


class ClockRows(NamedTuple):
    """Episode clock and attitude command."""

    steps: np.ndarray  #: (n,) int64 control steps taken
    task_static: bool  #: the command never changes within an episode
    cmd_times: np.ndarray  #: (n, MAX_SEGMENTS) start of each command segment [s]
    cmd_vals: np.ndarray  #: (n, MAX_SEGMENTS, 3) commanded angles of each segment [rad]
    dt: float  #: control step [s]
    cmd: np.ndarray  #: (n, 3) command in force [rad]


class Readings(NamedTuple):
    """Sensors and what the step returns."""

    rates_meas: np.ndarray  #: (n, 3) rate gyro [rad/s]
    acc_meas: np.ndarray  #: (n, 3) angular acceleration sensor [rad/s^2]
    flight: np.ndarray  #: (n, 2) Mach and dynamic pressure [Pa]
    obs: np.ndarray  #: (n, n_obs) float32 observation
    reward: np.ndarray  #: (n,) reward
    lost: np.ndarray  #: (n,) bool loss of control


class RewardConfig(NamedTuple):
    """Reward and termination constants and the observation bounds."""

    rc: np.ndarray  #: (N_RC,) reward constants (layout RC_*)
    lo: np.ndarray  #: (n_obs,) float32 observation lower bounds
    hi: np.ndarray  #: (n_obs,) float32 observation upper bounds


class TraceRows(NamedTuple):
    """The per-step trace buffer."""

    record: bool  #: write trace rows
    tbuf: np.ndarray  #: (n, capacity, N_T + n_slosh_q) trace rows (layout T_*)


class SensorFaultRows(NamedTuple):
    """Sensor faults: delay, bias, noise on the gyro and the angular acceleration sensor."""

    corrupt: bool  #: some row has a sensor fault
    history: np.ndarray  #: (n, H, 2, 3) delay ring buffer (any array when no row has a delay)
    delay_steps: np.ndarray  #: (n, 2) int64 delay of each signal [control steps]
    bias: np.ndarray  #: (n, 2, 3) bias [rad/s, rad/s^2]
    noise_std: np.ndarray  #: (n, 2, 3) noise standard deviation [rad/s, rad/s^2]
    noise_z: np.ndarray  #: (n, 2, 3) this step's standard normal draws
    use_delay: bool  #: some row has a delay (the ring buffer is written)


@njit(cache=True)
def wrap_pi(a):
    """Angle wrapped to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True)
def thesis_allocate(eta, ac, u_out):
    """Moment fractions (n, 3) -> u (n, 7) with the thesis's assignment (eq. 5.11, 6.13).

    Pitch and yaw by equal gimbal increments of all engines about their gimbal zero,
    ``d_eps = (M_y - M_y0) / sum_i dM_y/d eps_i`` (likewise yaw), each clipped at its limit; roll
    by the roll thrusters only (eq. 5.11 exactly when the engines are not canted). Same
    arithmetic as :class:`spaceplane_env.allocation.ThesisAllocator` on the nominal vehicle.
    """
    for k in range(eta.shape[0]):
        _thesis_row(k, eta, ac, u_out)


@njit(cache=True, inline="always")
def _thesis_row(k, eta, ac, u_out):
    """Row ``k`` of :func:`thesis_allocate`."""
    ex = min(1.0, max(-1.0, eta[k, 0]))
    ey = min(1.0, max(-1.0, eta[k, 1]))
    ez = min(1.0, max(-1.0, eta[k, 2]))
    m_x = ex * ac[k, AC_MMAX]
    m_y = ey * ac[k, AC_MMAX + 1]
    m_z = ez * ac[k, AC_MMAX + 2]
    rcs = ac[k, AC_RCS]
    u_out[k, 6] = min(max(m_x, -rcs), rcs)
    d_eps = (m_y - ac[k, AC_M0Y]) / ac[k, AC_DE]
    d_psi = (m_z - ac[k, AC_M0Z]) / ac[k, AC_DP]
    for i in range(3):
        le = ac[k, AC_LIM + 2 * i]
        lp = ac[k, AC_LIM + 2 * i + 1]
        u_out[k, 2 * i] = min(max(d_eps, -le), le)
        u_out[k, 2 * i + 1] = min(max(d_psi, -lp), lp)


@njit(cache=True, inline="always")
def _gimbal_row(k, a, ac, u_out):
    """Gimbal-mode actions of row ``k`` in [-1, 1] (clipped) -> u: limits times action."""
    for j in range(6):
        u_out[k, j] = min(1.0, max(-1.0, a[k, j])) * ac[k, AC_LIM + j]
    u_out[k, 6] = min(1.0, max(-1.0, a[k, 6])) * ac[k, AC_RCS]


@njit(cache=True, inline="always")
def _observe_row(
    k, x, aux, cmd, rates_meas, acc_meas, flight, u, action, ac, rc, lo, hi, obs, reward, lost
):
    """Observation (float32, clipped to [lo, hi]), reward and loss-of-control flag of row ``k``.

    x (n, nx) true state after the step; aux (n, N_AUX) plant outputs (status at 0);
    cmd (n, 3) commanded angles [rad]; rates_meas, acc_meas (n, 3) sensor outputs;
    flight (n, 2) Mach and qbar [Pa]; u (n, 7) the applied command; action (n, m) the
    (clipped) action; rc reward constants. The reward is
    ``-(w_track tanh(sum (e_k / scale)^2) + w_effort mean(action^2))`` minus the penalty when
    control is lost. Full arrays and a row index, no per-row views (numba reference-counts every
    view: 13 per row were a quarter of a 1024-row step).
    """
    m = action.shape[1]
    tr = 0.0
    bad = aux[k, A_STATUS] != 0.0
    for j in range(3):
        e = cmd[k, j] - x[k, j]
        if j == 2:
            e = wrap_pi(e)
        if not math.isfinite(e):
            bad = True
            e = 0.0
        if abs(e) > rc[RC_ERR_MAX]:
            bad = True
        if not abs(x[k, X_P + j]) <= rc[RC_RATE_MAX]:
            bad = True
        tr += (e / rc[RC_ANGLE_SCALE]) ** 2
        obs[k, O_ANGLES + j] = x[k, j] if j != 2 else wrap_pi(x[k, j])
        obs[k, O_RATES + j] = rates_meas[k, j]
        obs[k, O_OMEGA_DOT + j] = acc_meas[k, j]
        obs[k, O_CMD + j] = cmd[k, j]
        obs[k, O_ERR + j] = e
    eff = 0.0
    ne = int(rc[RC_N_EFFORT])
    for j in range(m):
        if j < ne:
            eff += action[k, j] * action[k, j]
        obs[k, O_PREV + j] = action[k, j]
    r = -(rc[RC_W_TRACK] * math.tanh(tr) + rc[RC_W_EFFORT] * eff / ne)
    if bad:
        r -= rc[RC_PENALTY]
    reward[k] = r
    lost[k] = bad
    obs[k, O_MACH] = flight[k, 0]
    obs[k, O_QBAR] = flight[k, 1]
    for j in range(6):
        obs[k, O_GIMBAL + j] = x[k, X_GIMBAL + j]
    obs[k, O_RCS] = u[k, U_RCS_X] / ac[k, AC_RCS] if ac[k, AC_RCS] > 0.0 else 0.0
    for j in range(obs.shape[1]):
        v = obs[k, j]
        if not v >= lo[j]:  # also catches NaN
            v = lo[j]
        elif v > hi[j]:
            v = hi[j]
        obs[k, j] = v


def observation_bounds(
    n_action: int, gimbal_limit_rad: float, n_extra: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """Finite (low, high) float32 bounds of the observation vector (values are clipped);
    ``n_extra`` = N_OBS_V1 for TVCAttitude-v1's thrust fractions (0 to 2) and cut states (0 or
    1) after the previous action."""
    n = N_OBS_BASE + n_action + n_extra
    lo = np.empty(n, dtype=np.float32)
    hi = np.empty(n, dtype=np.float32)
    pi = np.float32(math.pi)
    lo[O_ANGLES : O_ANGLES + 3] = (-pi, -pi / 2, -pi)
    hi[O_ANGLES : O_ANGLES + 3] = (pi, pi / 2, pi)
    lo[O_RATES : O_RATES + 3], hi[O_RATES : O_RATES + 3] = -2.0, 2.0
    lo[O_OMEGA_DOT : O_OMEGA_DOT + 3], hi[O_OMEGA_DOT : O_OMEGA_DOT + 3] = -50.0, 50.0
    lo[O_CMD : O_CMD + 3] = (-pi, -pi / 2, -pi)
    hi[O_CMD : O_CMD + 3] = (pi, pi / 2, pi)
    lo[O_ERR : O_ERR + 3], hi[O_ERR : O_ERR + 3] = -2 * pi, 2 * pi
    lo[O_MACH], hi[O_MACH] = 5.0, 20.0
    lo[O_QBAR], hi[O_QBAR] = 0.0, 5000.0
    lo[O_GIMBAL : O_GIMBAL + 6] = -np.float32(gimbal_limit_rad)
    hi[O_GIMBAL : O_GIMBAL + 6] = np.float32(gimbal_limit_rad)
    lo[O_RCS], hi[O_RCS] = -1.0, 1.0
    lo[O_PREV:], hi[O_PREV:] = -1.0, 1.0
    if n_extra:
        o = O_PREV + n_action
        lo[o : o + 3], hi[o : o + 3] = 0.0, 2.0
        lo[o + 3 : o + 6], hi[o + 3 : o + 6] = 0.0, 1.0
    return lo, hi


# Trace buffer columns (one row per control step; see core.Fleet.trace).
T_T = 0
T_ANG = 1  # 3
T_CMD = 4  # 3
T_OMEGA = 7  # 3 true rates
T_OMEGA_DOT = 10  # 3 as the sensor reports
T_ETA = 13  # 3
T_GIMBAL = 16  # 6 actual gimbal angles
T_THRUST = 22  # 3
T_RCS = 25
T_REWARD = 26
N_T = 27

MODE_THESIS = 0
MODE_GIMBAL = 1
MODE_EXTERNAL = 2  # u computed outside (roll-tvc least squares)


@njit(cache=True, inline="always")
def _commands_row(k, cmd_times, cmd_vals, steps, dt, cmd):
    """Command in force at row ``k``'s time: the last segment that has started."""
    m = cmd_times.shape[1]
    t = steps[k] * dt + 1e-9
    j = 0
    while j + 1 < m and cmd_times[k, j + 1] <= t:
        j += 1
    for i in range(3):
        cmd[k, i] = cmd_vals[k, j, i]


@njit(cache=True)
def record_row(k, row, x, cmd, acc_meas, eta, u, P, reward, tbuf):
    """Write vehicle ``k``'s row ``row`` of the trace buffer (state after the step)."""
    b = tbuf[k, row]
    t = x[k, X_TIME]
    b[T_T] = t
    for i in range(3):
        b[T_ANG + i] = x[k, i]
        b[T_CMD + i] = cmd[k, i]
        b[T_OMEGA + i] = x[k, X_P + i]
        b[T_OMEGA_DOT + i] = acc_meas[k, i]
        b[T_ETA + i] = eta[k, i]
    for j in range(6):
        b[T_GIMBAL + j] = x[k, X_GIMBAL + j]
    for i in range(3):
        e = P_ENG + ENG_STRIDE * i
        b[T_THRUST + i] = (
            P[k, e + E_THRUST]
            * P[k, e + E_SCALE]
            * (
                1.0
                + P[k, e + E_FLUCT_AMP]
                * math.sin(P[k, e + E_FLUCT_OMEGA] * t + P[k, e + E_FLUCT_PHASE])
            )
        )
    b[T_RCS] = u[k, U_RCS_X]
    b[T_REWARD] = reward[k]
    # Slosh displacements q (the plant stores q.ravel() then qdot.ravel() after the rigid states).
    nq = (x.shape[1] - N_RIGID) // 2
    for j in range(nq):
        b[N_T + j] = x[k, N_RIGID + j]


@njit(cache=True, inline="always")
def _pre_row(k, a_in, active, actions, u):
    """Row ``k`` before the plant: the clipped action (active rows) and the plant command ``u``
    from it (thesis assignment or gimbal mode; the external assignment wrote ``u`` already)."""
    mode, ac, action, eta = actions
    if active[k]:
        for j in range(action.shape[1]):
            action[k, j] = min(1.0, max(-1.0, a_in[k, j]))
    if mode == MODE_GIMBAL:
        _gimbal_row(k, action, ac, u)
    elif mode == MODE_THESIS:
        _thesis_row(k, action, ac, u)
        if active[k]:
            for i in range(3):
                eta[k, i] = action[k, i]


@njit(cache=True, inline="always")
def _post_row(k, active, plant, clock, readings):
    """Row ``k`` after the plant: adopt its new state (active rows) and advance its clock, update
    its command and read the exact sensors."""
    x, u, p, at, mt, mt_index, xo, aux = plant
    steps, task_static, cmd_times, cmd_vals, dt, cmd = clock
    rates_meas, acc_meas, _, _, _, _ = readings
    if active[k]:
        for i in range(x.shape[1]):
            x[k, i] = xo[k, i]
        steps[k] += 1
    if not task_static:
        _commands_row(k, cmd_times, cmd_vals, steps, dt, cmd)
    for i in range(3):
        rates_meas[k, i] = x[k, X_P + i]
        acc_meas[k, i] = aux[k, A_OMEGA_DOT + i]


@njit(cache=True)
def clip_actions(a_in, active, action):
    """Clipped actions of the active rows into ``action`` (for the external assignment)."""
    for k in range(a_in.shape[0]):
        if active[k]:
            for j in range(a_in.shape[1]):
                action[k, j] = min(1.0, max(-1.0, a_in[k, j]))


@njit(cache=True, inline="always")
def _finish_row(k, plant, actions, clock, readings, config, trace):
    """Observation, reward and loss-of-control flag of row ``k``; its trace row with
    ``trace.record``."""
    x, u, p, _, _, _, _, aux = plant
    _, ac, action, eta = actions
    steps, _, _, _, _, cmd = clock
    rates_meas, acc_meas, flight, obs, reward, lost = readings
    rc, lo, hi = config
    record, tbuf = trace
    _observe_row(
        k, x, aux, cmd, rates_meas, acc_meas, flight, u, action, ac, rc, lo, hi, obs, reward, lost
    )
    if record:
        record_row(k, steps[k], x, cmd, acc_meas, eta, u, p, reward, tbuf)


@njit(cache=True)
def observe_reset_rows(rows, plant, actions, clock, readings, config):
    """Observations of freshly reset vehicles ``rows``: exact sensors, zero angular
    acceleration, no reward, control not lost (the bundles of :func:`step_rows`)."""
    x, u, _, _, _, _, _, aux = plant
    _, ac, action, _ = actions
    cmd = clock[5]  # ClockRows.cmd
    rates_meas, acc_meas, flight, obs, reward, lost = readings
    rc, lo, hi = config
    for k in rows:
        for i in range(3):
            aux[k, A_OMEGA_DOT + i] = 0.0
            rates_meas[k, i] = x[k, X_P + i]
            acc_meas[k, i] = 0.0
        _observe_row(
            k,
            x,
            aux,
            cmd,
            rates_meas,
            acc_meas,
            flight,
            u,
            action,
            ac,
            rc,
            lo,
            hi,
            obs,
            reward,
            lost,
        )
        reward[k] = 0.0
        lost[k] = False


@njit(cache=True)
def reset_state_rows(rows, x0, x, xo, u_trim, u, aux, steps, action, eta, episode, cut_step, tail):
    """The state of freshly reset vehicles ``rows``: the design point's initial state and trim
    command, no plant outputs, step 0, zero action and deflection command, the next episode,
    every engine on at full thrust. One compiled pass: a dozen row assignments from Python
    cost several times the rest of an autoreset."""
    for k in rows:
        for i in range(x.shape[1]):
            x[k, i] = x0[k, i]
            xo[k, i] = x0[k, i]
        for i in range(u.shape[1]):
            u[k, i] = u_trim[k, i]
        for i in range(aux.shape[1]):
            aux[k, i] = 0.0
        steps[k] = 0
        for i in range(action.shape[1]):
            action[k, i] = 0.0
        for i in range(eta.shape[1]):
            eta[k, i] = 0.0
        episode[k] += 1
        for i in range(cut_step.shape[1]):
            cut_step[k, i] = -1
            tail[k, i] = 1.0


@njit(cache=True)
def sync_params(
    rows, P, P_nom, scale, tail, fl_amp, fl_period, fl_phase, stuck, stuck_rad, rate_limit, lag
):
    """Plant parameter rows ``rows`` = nominal rows + the fault interface's state (thrust
    scale, sine fluctuation, stuck gimbal, gimbal rate limit [rad/s] and first-order lag [s]:
    the tighter of the nominal and the fault's value) and the engines' cutoff ``tail`` (the
    thrust factor of a cut engine's tail-off this step, 1.0 for an engine commanded on)."""
    for k in rows:
        for j in range(P.shape[1]):
            P[k, j] = P_nom[k, j]
        faults_into_row(
            k, P, scale, tail, fl_amp, fl_period, fl_phase, stuck, stuck_rad, rate_limit, lag
        )


@njit(cache=True, inline="always")
def faults_into_row(
    k, P, scale, tail, fl_amp, fl_period, fl_phase, stuck, stuck_rad, rate_limit, lag
):
    """The fault interface's state of vehicle ``k`` (and its engines' cutoff ``tail``) applied
    to its parameter row ``P[k]``, which holds the nominal values (:func:`sync_params`)."""
    for i in range(N_ENGINES):
        b = P_ENG + i * ENG_STRIDE
        P[k, b + E_SCALE] *= scale[k, i] * tail[k, i]
        if fl_amp[k, i] > 0.0:
            P[k, b + E_FLUCT_AMP] = fl_amp[k, i]
            P[k, b + E_FLUCT_OMEGA] = 2.0 * math.pi / fl_period[k, i]
            P[k, b + E_FLUCT_PHASE] = fl_phase[k, i]
        if stuck[k, i]:
            P[k, b + E_STUCK] = 1.0
            P[k, b + E_STUCK_EPS] = stuck_rad[k, i, 0]
            P[k, b + E_STUCK_PSI] = stuck_rad[k, i, 1]
    rl = rate_limit[k]
    if math.isfinite(rl):
        nom = P[k, P_RATE_LIMIT]
        P[k, P_RATE_LIMIT] = min(nom, rl) if nom > 0.0 else rl
    if lag[k] > 0.0:
        gain = -math.expm1(-P[k, P_DT] / lag[k])
        P[k, P_LAG_GAIN] = min(P[k, P_LAG_GAIN], gain)


@njit(cache=True, inline="always")
def _corrupt_row(k, active_k, steps, faults, readings):
    """Sensor delay, bias and noise of row ``k`` on top of its exact readings: the arithmetic
    for one row (delay ring buffer written for every row when any row has a delay, read where
    this row's delay > 0; noise on active rows only)."""
    _, history, delay_steps, bias, noise_std, z, use_delay = faults
    rates_meas, acc_meas, _, _, _, _ = readings
    nh = history.shape[1]
    if use_delay:
        slot = steps[k] % nh
        for i in range(3):
            history[k, slot, 0, i] = rates_meas[k, i]
            history[k, slot, 1, i] = acc_meas[k, i]
        for sig in range(2):
            ds = min(delay_steps[k, sig], nh - 1)
            if ds > 0:
                idx = (steps[k] - ds) % nh
                if steps[k] - ds < 1:
                    idx = 1 % nh  # before the delay has filled, the first reading is held
                for i in range(3):
                    if sig == 0:
                        rates_meas[k, i] = history[k, idx, 0, i]
                    else:
                        acc_meas[k, i] = history[k, idx, 1, i]
    for i in range(3):
        rates_meas[k, i] += bias[k, 0, i]
        acc_meas[k, i] += bias[k, 1, i]
    if active_k:
        noisy = False
        for sig in range(2):
            for i in range(3):
                if noise_std[k, sig, i] != 0.0:
                    noisy = True
        if noisy:
            for i in range(3):
                rates_meas[k, i] += noise_std[k, 0, i] * z[k, 0, i]
                acc_meas[k, i] += noise_std[k, 1, i] * z[k, 1, i]


@njit(cache=True, nogil=True)
def step_rows(
    a_in,
    active,
    plant,
    actions,
    clock,
    readings,
    config,
    trace,
    faults,
    lockstep,
    slosh,
    sensors,
    b0,
    b1,
):
    """One env step of rows b0 <= k < b1, without the GIL: action and plant command, the plant
    step, clock, command and exact sensors, the sensor faults, observation, reward and trace row,
    row by row. The single env calls it for its one row, the vector env for all rows or, in
    large batches, once per thread (:mod:`spaceplane_env.dynamics.threads`), so both run the
    same arithmetic. ``a_in`` (n, n_action) the actions, which must have passed
    :func:`actions_finite`; ``active`` (n,) bool the rows that step; the other arguments are
    the bundles :class:`PlantRows`, :class:`ActionRows`, :class:`ClockRows`,
    :class:`Readings`, :class:`RewardConfig`, :class:`TraceRows` and
    :class:`SensorFaultRows` as plain tuples. With the external assignment ``plant.u`` and
    ``actions.eta`` are already written.

    ``lockstep`` (the vector env's ``slosh_lockstep``; None: off): every row's action and
    command first, then the plant step of all rows through the plant's lockstep slosh driver
    (``lanes.run_lanes``: groups of up to 32 vehicles, the coupled slosh kernel vectorised
    across them; a row's result does not depend on its group), then the rest row by row. The
    plant results then equal the one-vehicle path (the single env's) to round-off, not bit for
    bit. ``slosh``: None for rigid vehicles, True with slosh states. ``sensors``: None (v0:
    exact angular acceleration) or TVCAttitude-v1's :class:`~._sensors.SensorRows` as a tuple
    (the gyro-derived angular acceleration, the thrust sensors and the cut states, before the
    sensor faults act).

    Both switches are None or True, not False: numba drops the branches of a None argument
    before it compiles, so an env without lockstep never compiles the lane code and a rigid
    env never compiles the plant's slosh code.
    """
    x, u, p, at, mt, mt_index, xo, aux = plant
    nx = x.shape[1]
    WS = np.zeros(ws_size(nx))
    K, H, D, Ws = ws_views(WS, nx)
    if slosh is None:
        W = None
    else:
        W = Ws
    if lockstep is not None:
        for k in range(b0, b1):
            _pre_row(k, a_in, active, actions, u)
        run_lanes(x, u, p, at, mt, mt_index, xo, aux, b0, b1)
    for k in range(b0, b1):
        if lockstep is None:
            _pre_row(k, a_in, active, actions, u)
            advance_row(x, u, p, at, mt, mt_index[k], xo, aux, k, K, H, D, W)
        _after_plant_row(k, active, plant, actions, clock, readings, config, trace, faults, sensors)
    return keep_alive(WS)


@njit(cache=True, inline="always")
def _after_plant_row(k, active, plant, actions, clock, readings, config, trace, faults, sensors):
    """Row ``k`` after its plant step: new state, clock and exact sensors, the v1 sensors, the
    sensor faults, then observation, reward and trace row."""
    x, _, p, _, _, _, _, aux = plant
    _post_row(k, active, plant, clock, readings)
    if sensors is not None:
        sense_row(k, active[k], x, p, aux, readings[1], readings[3], sensors)
    if faults[0]:  # SensorFaultRows.corrupt
        _corrupt_row(k, active[k], clock[0], faults, readings)  # clock[0]: ClockRows.steps
    if active[k]:
        _finish_row(k, plant, actions, clock, readings, config, trace)


@njit(cache=True, nogil=True)
def pre_rows(a_in, active, actions, u, b0, b1):
    """:func:`step_rows` up to the plant step, for rows b0 <= k < b1: the clipped actions and
    the plant commands ``u``. With :func:`post_rows` it splits the env step around a plant
    batch step that runs elsewhere (the plant's GIL-free threads,
    :func:`spaceplane_env.dynamics.drivers.step_batch_threads`); the three give the same
    numbers as :func:`step_rows` bit for bit, because every row's arithmetic is the same."""
    for k in range(b0, b1):
        _pre_row(k, a_in, active, actions, u)


@njit(cache=True, nogil=True)
def post_rows(active, plant, actions, clock, readings, config, trace, faults, sensors, b0, b1):
    """:func:`step_rows` after the plant step (see :func:`pre_rows`), for rows b0 <= k < b1."""
    for k in range(b0, b1):
        _after_plant_row(k, active, plant, actions, clock, readings, config, trace, faults, sensors)


@njit(cache=True)
def actions_finite(a_in, active):
    """Whether every active row's action is finite (checked before :func:`step_rows`)."""
    for k in range(a_in.shape[0]):
        if active[k]:
            for j in range(a_in.shape[1]):
                if not math.isfinite(a_in[k, j]):
                    return False
    return True


@njit(cache=True)
def any_delay(delay_steps):
    """Whether some vehicle's sensor has a transport delay (the ring buffer is then written)."""
    for k in range(delay_steps.shape[0]):
        if delay_steps[k, 0] > 0 or delay_steps[k, 1] > 0:
            return True
    return False
