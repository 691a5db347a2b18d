"""The coupled ascent's step, compiled: one pass per vehicle row (beneath
:class:`spaceplane_env.envs.ascent.CoupledAscent`).

One row's step, in the order of the operator splitting of :mod:`spaceplane_env.envs.ascent`:
the design point's parameter row with the flight condition, the engines' thrust at the
ambient pressure and the fault state; the plant command from the action; the plant step
(:func:`spaceplane_env.dynamics.integrator.advance_row`); the loss test; the translational
step (:func:`spaceplane_env.trajectory.eom.advance`) with the plant's alpha and bank and the
engines' thrust and mass flow; the velocity's turn; the integer Mach numbers passed; the end
tests; the next design point; reward; the guidance's next command; the observation. The
single env, the vector env and ``baselines.ascent.fly_ascent`` all step through
:func:`step_rows`, so they give the same numbers bit for bit. The arithmetic is that of the
Python coupling it replaced, operation for operation (``tests/test_env_ascent.py`` holds
the flights to it).

The arguments come in bundles (plain tuples, in the orders documented at :func:`step_rows`;
numba types a plain tuple of arrays cheaply).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from spaceplane_env.dynamics.integrator import advance_row, keep_alive, ws_size, ws_views
from spaceplane_env.dynamics.layout import (
    A_OMEGA_DOT,
    A_STATUS,
    E_FLUCT_AMP,
    E_FLUCT_OMEGA,
    E_FLUCT_PHASE,
    E_MDOT,
    E_SCALE,
    E_THRUST,
    ENG_STRIDE,
    N_ENGINES,
    P_ENG,
    P_MACH,
    P_PA,
    P_QBAR,
    P_VEL,
    X_ALPHA,
    X_BETA,
    X_GIMBAL,
    X_P,
    X_SIGMA,
    X_TIME,
    X_USED_FUEL,
    X_USED_OX,
)
from spaceplane_env.envs._kernels import (
    MODE_EXTERNAL,
    MODE_GIMBAL,
    MODE_THESIS,
    _corrupt_row,
    _pre_row,
    faults_into_row,
)
from spaceplane_env.trajectory.eom import (
    F_GAMMA,
    F_H,
    F_MACH,
    F_PA,
    F_QBAR,
    F_V,
    N_F,
    N_WS_ROWS,
    N_Y,
    Q_ALPHA,
    Q_EXIT_AREA,
    Q_MDOT,
    Q_SIGMA,
    Q_T_VAC,
    advance_ws,
    flight_state,
)
from spaceplane_env.trajectory.guidance import command, reference

__all__ = [
    "MODE_EXTERNAL",
    "MODE_GIMBAL",
    "MODE_THESIS",
    "observe_rows",
    "reset_rows",
    "step_rows",
    "velocity_turn",
]

# how a row's flight ended (CoupledAscent.END_NAMES)
END_FLYING, END_MACH, END_DEPLETED, END_LOST = 0, 1, 2, 3

#: the first design point (integer Mach) of the schedule; row i of the points' tables is Mach
#: FIRST_POINT + i
FIRST_POINT = 5

# slots of the constants row ``cst``
C_DT = 0  # control step [s]
C_T_VAC = 1  # one engine's vacuum thrust [N]
C_MDOT = 2  # one engine's mass flow [kg/s]
C_EXIT_AREA = 3  # one engine's nozzle exit area [m^2]
C_OMEGA = 4  # the Earth's rotation rate [rad/s]
C_MACH_END = 5  # the end Mach (engine cutoff)
C_OX_KG = 6  # the oxidizer load [kg]
C_FUEL_KG = 7  # the fuel load [kg]
C_LOSS_ANGLE = 8  # loss of control: |angle - command| beyond this [rad]
C_LOSS_RATE = 9  # loss of control: a body rate beyond this [rad/s]
C_ANGLE_SCALE = 10  # the reward's angle scale [rad]
C_EFFORT_WEIGHT = 11  # the reward's effort weight
C_LOSS_PENALTY = 12  # the reward on the step that loses control
N_CST = 13

# columns of a row's records (one per integer Mach passed)
R_MACH, R_TIME, R_ALT, R_REF_ALT = 0, 1, 2, 3
N_REC_COLS = 4
MAX_RECORDS = 20


@njit(cache=True, inline="always")
def velocity_turn(y0, y1, sigma, omega, dt):
    """:func:`spaceplane_env.envs.ascent.velocity_turn`: how far the air-relative velocity
    turned over the step in the inertial frame, towards the banked lift and towards the right
    wing [rad]."""
    c, s = math.cos(omega * dt), math.sin(omega * dt)
    w0, w1, w2 = y1[3], y1[4], y1[5]
    v1x, v1y, v1z = c * w0 - s * w1, s * w0 + c * w1, w2
    n1 = math.sqrt(v1x * v1x + v1y * v1y + v1z * v1z)
    a0, a1, a2 = y0[3], y0[4], y0[5]
    n0 = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
    ux, uy, uz = a0 / n0, a1 / n0, a2 / n0
    dx, dy, dz = v1x / n1 - ux, v1y / n1 - uy, v1z / n1 - uz
    r0, r1, r2 = y0[0], y0[1], y0[2]
    nr = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
    wx, wy, wz = r0 / nr, r1 / nr, r2 / nr
    d = wx * ux + wy * uy + wz * uz
    lx, ly, lz = wx - d * ux, wy - d * uy, wz - d * uz
    nl = math.sqrt(lx * lx + ly * ly + lz * lz)
    lx, ly, lz = lx / nl, ly / nl, lz / nl
    sx, sy, sz = uy * lz - uz * ly, uz * lx - ux * lz, ux * ly - uy * lx
    sg, cg = math.sin(sigma), math.cos(sigma)
    lift = (cg * lx + sg * sx) * dx + (cg * ly + sg * sy) * dy + (cg * lz + sg * sz) * dz
    side = (cg * sx - sg * lx) * dx + (cg * sy - sg * ly) * dy + (cg * sz - sg * lz) * dz
    return lift, side


@njit(cache=True, inline="always")
def _params_row(k, p, points_p, point, fsv, faults, cst):
    """Row ``k``'s plant parameters: its design point's row, the flight condition, each
    engine's thrust at the ambient pressure and mass flow, then the fault state
    (:func:`spaceplane_env.envs._kernels.faults_into_row`; ``tail`` all ones: the ascent
    has no engine cutoff)."""
    scale, fl_amp, fl_period, fl_phase, stuck, stuck_rad, rate_limit, lag, tail = faults
    i0 = point[k] - FIRST_POINT
    for j in range(p.shape[1]):
        p[k, j] = points_p[i0, j]
    p[k, P_MACH] = fsv[k, F_MACH]
    p[k, P_QBAR] = fsv[k, F_QBAR]
    p[k, P_VEL] = fsv[k, F_V]
    p[k, P_PA] = fsv[k, F_PA]
    thrust = cst[C_T_VAC] - fsv[k, F_PA] * cst[C_EXIT_AREA]
    for i in range(N_ENGINES):
        b = P_ENG + i * ENG_STRIDE
        p[k, b + E_THRUST] = thrust
        p[k, b + E_MDOT] = cst[C_MDOT]
    faults_into_row(
        k, p, scale, tail, fl_amp, fl_period, fl_phase, stuck, stuck_rad, rate_limit, lag
    )


@njit(cache=True, inline="always")
def _observe_row(k, x, fsv, flight, guide, action, readings, obs, lo, hi):
    """Row ``k``'s observation (the columns of ``ASCENT_OBSERVATION_NAMES``, then the
    previous action; the rates and angular acceleration as the sensors report them):
    non-finite entries read 0, every entry clipped to [lo, hi]."""
    cmd = flight[1]
    rates_meas, acc_meas = readings[0], readings[1]
    for i in range(3):
        obs[k, i] = _clip_obs(x[k, X_ALPHA + i], lo[i], hi[i])
        obs[k, 3 + i] = _clip_obs(rates_meas[k, i], lo[3 + i], hi[3 + i])
        obs[k, 6 + i] = _clip_obs(acc_meas[k, i], lo[6 + i], hi[6 + i])
        obs[k, 9 + i] = _clip_obs(cmd[k, i], lo[9 + i], hi[9 + i])
        obs[k, 12 + i] = _clip_obs(cmd[k, i] - x[k, X_ALPHA + i], lo[12 + i], hi[12 + i])
    h_ref = reference(fsv[k, F_MACH], guide[0], 0)
    obs[k, 15] = _clip_obs(fsv[k, F_MACH], lo[15], hi[15])
    obs[k, 16] = _clip_obs(fsv[k, F_QBAR] / 1e3, lo[16], hi[16])
    obs[k, 17] = _clip_obs((fsv[k, F_H] - h_ref) / 1e3, lo[17], hi[17])
    obs[k, 18] = _clip_obs(fsv[k, F_GAMMA], lo[18], hi[18])
    for j in range(6):
        obs[k, 19 + j] = _clip_obs(x[k, X_GIMBAL + j], lo[19 + j], hi[19 + j])
    for j in range(action.shape[1]):
        obs[k, 25 + j] = _clip_obs(action[k, j], lo[25 + j], hi[25 + j])


@njit(cache=True, inline="always")
def _lose(k, t, end, reward, cst):
    """Row ``k`` ends its flight lost on this step: the step's time, the loss penalty."""
    end[k] = END_LOST
    t[k] += cst[C_DT]
    reward[k] = -cst[C_LOSS_PENALTY]


@njit(cache=True, inline="always")
def _clip_obs(v, lo, hi):
    if not math.isfinite(v):
        v = 0.0
    return min(max(v, np.float64(lo)), np.float64(hi))


@njit(cache=True)
def observe_rows(rows, plant, trans, flight, guide, act, out, readings):
    """The observations of rows ``rows`` (after a reset: exact sensors) into ``out``'s obs."""
    x = plant[0]
    fsv = trans[2]
    action = act[2]  # ActionRows.action
    obs, _, lo, hi = out
    rates_meas, acc_meas = readings[0], readings[1]
    for k in rows:
        for i in range(3):
            rates_meas[k, i] = x[k, X_P + i]
            acc_meas[k, i] = flight[2][k, i]
        _observe_row(k, x, fsv, flight, guide, action, readings, obs, lo, hi)


@njit(cache=True)
def reset_rows(rows, plant, trans, flight, start, points_at):
    """Rows ``rows`` back to the ascent's start (``start``: the plant state, the translational
    state, its flight state, the first Mach rate and the first command [rad]), at the first
    design point, no action yet."""
    x, u, p, at, mt, mt_index, xo, aux = plant
    y, q, fsv, atm, aero = trans
    t, cmd, omega_dot, mach_rate, next_mach, point, end, switched, rec, n_rec, steps = flight
    x0, y0, fs0, mach_rate0, alpha0 = start
    for k in rows:
        for i in range(x.shape[1]):
            x[k, i] = x0[i]
            xo[k, i] = x0[i]
        for i in range(u.shape[1]):
            u[k, i] = 0.0
        for i in range(aux.shape[1]):
            aux[k, i] = 0.0
        for i in range(N_Y):
            y[k, i] = y0[i]
        for i in range(N_F):
            fsv[k, i] = fs0[i]
        t[k] = 0.0
        cmd[k, 0] = alpha0
        cmd[k, 1] = 0.0
        cmd[k, 2] = 0.0
        for i in range(3):
            omega_dot[k, i] = 0.0
        mach_rate[k] = mach_rate0
        next_mach[k] = int(math.floor(fs0[F_MACH])) + 1
        point[k] = FIRST_POINT
        mt_index[k] = 0
        for i in range(at.shape[1]):
            for j in range(at.shape[2]):
                at[k, i, j] = points_at[0, i, j]
        end[k] = END_FLYING
        switched[k] = False
        n_rec[k] = 0
        steps[k] = 0


@njit(cache=True, nogil=True)
def step_rows(a_in, active, plant, points, trans, flight, faults, guide, cst, act, out,
              readings, sensor_faults, slosh, b0, b1):  # fmt: skip
    """One control step of the flying rows b0 <= k < b1 with ``active[k]`` (without the GIL:
    the vector env splits large batches between threads).

    Bundles (plain tuples, in these orders):

    - ``plant``: x (n, n_x), u (n, 7), p (n, N_PARAM), at (n, n_alpha, AT_COLS), mt (the
      rigid vehicle's one mass table, or with slosh one per design point), mt_index (n,) the
      row of ``mt`` each vehicle reads, xo, aux: the plant's batch arrays
      (``_kernels.PlantRows``).
    - ``points``: the design points' parameter rows (16, N_PARAM) and aerodynamic tables (16,
      n_alpha, AT_COLS), Mach 5 to 20.
    - ``trans``: y (n, 7) translational state, q (n, N_Q) its inputs, fsv (n, N_F) its flight
      state, the atmosphere and the CL/CD table (:mod:`spaceplane_env.trajectory.eom`).
    - ``flight``: t (n,) [s], cmd (n, 3) the guidance's command [rad], omega_dot (n, 3),
      mach_rate (n,) dM/dt over the last step, next_mach (n,) int64 the next integer Mach to
      record,
      point (n,) int64 the design point flown, end (n,) int64 (END_*), switched (n,) bool
      (the point changed this step), rec (n, MAX_RECORDS, 4) the records, n_rec (n,),
      steps (n,) int64.
    - ``faults``: the fault interface's thrust scale, fluctuation amplitude, period and phase,
      stuck flags and angles, rate limit and lag, and a (n, 3) array of ones (the engines'
      cutoff factor of the attitude envs' parameter sync; the ascent has no cutoff).
    - ``guide``: the guidance's profile and constants
      (:class:`~spaceplane_env.trajectory.guidance.ProfileGuidance` ``.profile`` and
      ``.constants``; its compiled :func:`~spaceplane_env.trajectory.guidance.command`).
    - ``cst``: the constants row (slots C_*).
    - ``act``: ``_kernels.ActionRows`` as a tuple: mode (MODE_*), ac (n, N_AC) the
      assignment's constants of the design point flown, action (n, n_action) the clipped
      action and eta (n, 3) the moment fractions, written here (``_kernels._pre_row``).
    - ``out``: obs (n, n_obs) float32, reward (n,), and the observation bounds lo, hi.
    - ``readings``: the rate gyro's and the angular acceleration sensor's readings (n, 3)
      each, in the layout of ``_kernels.Readings`` (its first two entries are read).
    - ``sensor_faults``: ``_kernels.SensorFaultRows`` as a tuple: delay, bias and noise on
      the readings (the arithmetic of the attitude envs', ``_kernels._corrupt_row``).

    ``a_in`` (n, n_action) float64: finite actions (clipped to [-1, 1] here); with
    MODE_EXTERNAL the plant command ``u`` is already written. ``slosh``: None for rigid
    vehicles, True with slosh states (numba drops the branches of a None argument, so a rigid
    batch never compiles the plant's slosh code).
    """
    x, u, p, at, mt, mt_index, xo, aux = plant
    nx = x.shape[1]
    WS = np.zeros(ws_size(nx))
    K, H, D, Ws = ws_views(WS, nx)
    if slosh is None:
        W = None
    else:
        W = Ws
    y_new = np.empty(N_Y)
    fs_new = np.empty(N_F)
    ws_trans = np.empty((N_WS_ROWS, N_Y))
    for k in range(b0, b1):
        if active[k]:
            _step_row(k, a_in, active, plant, points, trans, flight, faults, guide, cst, act,
                      out, readings, sensor_faults, K, H, D, W, y_new, fs_new,
                      ws_trans)  # fmt: skip
    return keep_alive(WS)


@njit(cache=True, inline="always")
def _step_row(k, a_in, active, plant, points, trans, flight, faults, guide, cst, act, out,
              readings, sensor_faults, K, H, D, W, y_new, fs_new, ws_trans):  # fmt: skip
    x, u, p, at, mt, mt_index, xo, aux = plant
    points_p, points_at = points
    y, q, fsv, atm, aero = trans
    t, cmd, omega_dot, mach_rate, next_mach, point, end, switched, rec, n_rec, steps = flight
    action = act[2]  # ActionRows.action
    obs, reward, lo, hi = out
    dt = cst[C_DT]
    switched[k] = False
    _params_row(k, p, points_p, point, fsv, faults, cst)
    _pre_row(k, a_in, active, act, u)  # the clipped action and the plant command
    # the engines' summed thrust factor over the step (fault scale times fluctuation), at its
    # midpoint, as the plant applies it
    tm = x[k, X_TIME] + 0.5 * dt
    factors = 0.0
    scale_sum = 0.0
    for i in range(N_ENGINES):
        b = P_ENG + i * ENG_STRIDE
        s = p[k, b + E_SCALE]
        phase = p[k, b + E_FLUCT_OMEGA] * tm + p[k, b + E_FLUCT_PHASE]
        factors += s * (1.0 + p[k, b + E_FLUCT_AMP] * math.sin(phase))
        scale_sum += s
    advance_row(x, u, p, at, mt, mt_index[k], xo, aux, k, K, H, D, W)
    for i in range(x.shape[1]):
        x[k, i] = xo[k, i]
    steps[k] += 1
    lost = aux[k, A_STATUS] != 0.0
    for i in range(3):
        # written so that NaN fails both tests
        if not (abs(x[k, X_ALPHA + i] - cmd[k, i]) <= cst[C_LOSS_ANGLE]):
            lost = True
        if not (abs(x[k, X_P + i]) <= cst[C_LOSS_RATE]):
            lost = True
    if not lost:
        for i in range(3):
            omega_dot[k, i] = aux[k, A_OMEGA_DOT + i]
    # the sensors: exact, then their faults (a lost step's angular acceleration is the last
    # valid one)
    rates_meas, acc_meas = readings[0], readings[1]
    history = sensor_faults[1]  # SensorFaultRows.history: every step's exact readings
    slot = steps[k] % history.shape[1]
    for i in range(3):
        rates_meas[k, i] = x[k, X_P + i]
        acc_meas[k, i] = omega_dot[k, i]
        history[k, slot, 0, i] = rates_meas[k, i]
        history[k, slot, 1, i] = acc_meas[k, i]
    if sensor_faults[0]:  # SensorFaultRows.corrupt
        _corrupt_row(k, True, steps, sensor_faults, readings)
    if lost:
        _lose(k, t, end, reward, cst)
        _observe_row(k, x, fsv, flight, guide, action, readings, obs, lo, hi)
        return
    q[k, Q_ALPHA] = x[k, X_ALPHA]
    q[k, Q_SIGMA] = x[k, X_SIGMA]
    q[k, Q_T_VAC] = factors * cst[C_T_VAC]
    q[k, Q_EXIT_AREA] = scale_sum * cst[C_EXIT_AREA]
    q[k, Q_MDOT] = factors * cst[C_MDOT]
    yk = y[k]
    advance_ws(yk, q[k], atm, aero, dt, 1, y_new, ws_trans)
    for i in range(N_Y):
        if not math.isfinite(y_new[i]):  # an invalid translational state: no flight left
            _lose(k, t, end, reward, cst)
            _observe_row(k, x, fsv, flight, guide, action, readings, obs, lo, hi)
            return
    d_lift, d_side = velocity_turn(yk, y_new, x[k, X_SIGMA], cst[C_OMEGA], dt)
    x[k, X_ALPHA] -= d_lift
    x[k, X_BETA] += d_side
    flight_state(y_new, q[k], atm, aero, fs_new)
    m0, m1 = fsv[k, F_MACH], fs_new[F_MACH]
    h0, h1 = fsv[k, F_H], fs_new[F_H]
    m = next_mach[k]
    while m <= min(m1, cst[C_MACH_END]) + 1e-12 and n_rec[k] < rec.shape[1]:
        f = (m - m0) / (m1 - m0)
        r = n_rec[k]
        rec[k, r, R_MACH] = float(m)
        rec[k, r, R_TIME] = t[k] + f * dt
        rec[k, r, R_ALT] = h0 + f * (h1 - h0)
        rec[k, r, R_REF_ALT] = reference(float(m), guide[0], 0)
        n_rec[k] = r + 1
        m += 1
        next_mach[k] = m
    mach_rate[k] = (m1 - m0) / dt
    for i in range(N_Y):
        yk[i] = y_new[i]
    for i in range(N_F):
        fsv[k, i] = fs_new[i]
    t[k] += dt
    if m1 >= cst[C_MACH_END]:
        end[k] = END_MACH
    elif x[k, X_USED_OX] >= cst[C_OX_KG] - 1e-3 or x[k, X_USED_FUEL] >= cst[C_FUEL_KG] - 1e-3:
        end[k] = END_DEPLETED
    new_point = int(min(max(np.rint(m1), FIRST_POINT), FIRST_POINT + points_p.shape[0] - 1))
    if new_point != point[k]:
        point[k] = new_point
        i0 = new_point - FIRST_POINT
        for i in range(at.shape[1]):
            for j in range(at.shape[2]):
                at[k, i, j] = points_at[i0, i, j]
        if mt.shape[0] > 1:  # slosh: the point's modes (one table per point)
            mt_index[k] = i0
        switched[k] = True
    tr = 0.0
    for i in range(3):
        e = (cmd[k, i] - x[k, X_ALPHA + i]) / cst[C_ANGLE_SCALE]
        tr += e * e
    eff = 0.0
    na = action.shape[1]
    for j in range(na):
        eff += action[k, j] * action[k, j]
    reward[k] = -(math.tanh(tr) + cst[C_EFFORT_WEIGHT] * (eff / na))
    if end[k] == END_FLYING:
        climb = fs_new[F_V] * math.sin(fs_new[F_GAMMA])
        cmd[k, 0] = command(
            cmd[k, 0], True, dt, m1, fs_new[F_H], climb, mach_rate[k], guide[0], guide[1]
        )
        cmd[k, 1] = 0.0
        cmd[k, 2] = 0.0
    _observe_row(k, x, fsv, flight, guide, action, readings, obs, lo, hi)
