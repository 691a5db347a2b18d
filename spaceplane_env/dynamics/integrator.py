"""Fixed-step Dormand-Prince 5(4) integration of one vehicle: the plant's control step.

:func:`advance` runs ``P[P_NSUB]`` substeps of ``P[P_DT]`` seconds per control step with the
command held (zero-order hold). It uses the 5th-order solution; the embedded error estimate is
not needed at a fixed step, so 6 right-hand-side evaluations per substep
(:func:`.equations.rhs`). The actuator model (lag, rate limit, saturation, stuck gimbal)
advances once per substep and the gimbal angle is held over the substep. A vehicle whose state
is or becomes invalid (|beta| beyond the limit, non-finite) is frozen at its last valid state
and flagged in ``aux[A_STATUS]``.

Also here: the workspace of one vehicle (:func:`ws_size`, :func:`ws_views`), the per-row step
of a batch (:func:`advance_row`) and open-loop rollouts (:func:`rollout`). Batches of two or
more with slosh on run in lockstep instead (:mod:`.lanes`), equal to this path to round-off.
"""

import math

import numpy as np
from numba import carray, njit

from .equations import (
    _FAST,
    D_FSPEC,
    D_MASS,
    D_MOMENT,
    D_OOR,
    H_COM,
    H_FLUCT,
    H_INCL,
    N_DIAG,
    N_HELD,
    _trig_base,
    actuator_update,
    engine_directions,
    engine_forces,
    rhs,
    rhs_call,
    slosh_buffer_size,
    slosh_load,
    slosh_n_modes,
)
from .layout import (
    A_AERO_OOR,
    A_COM,
    A_FSPEC,
    A_GYRO,
    A_INCL,
    A_MASS,
    A_MOMENT,
    A_OMEGA_DOT,
    A_STATUS,
    N_GYRO_SAMPLES,
    P_BETA_LIMIT,
    P_DT,
    P_MASS_UPDATE,
    P_NSUB,
    P_SLOSH_ON,
    P_USED_FUEL_MAX,
    P_USED_OX_MAX,
    STATUS_BETA_SINGULAR,
    STATUS_NONFINITE,
    STATUS_OK,
    X_BETA,
    X_GIMBAL,
    X_P,
    X_TIME,
    X_USED_FUEL,
    X_USED_OX,
)
from .views import (
    at_ptr,
    row1,
    row2,
)

# Dormand-Prince 5(4) tableau (Dormand & Prince 1980), 5th-order weights.
A21 = 1.0 / 5.0
A31, A32 = 3.0 / 40.0, 9.0 / 40.0
A41, A42, A43 = 44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0
A51, A52, A53, A54 = 19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0
A61, A62, A63, A64, A65 = (
    9017.0 / 3168.0,
    -355.0 / 33.0,
    46732.0 / 5247.0,
    49.0 / 176.0,
    -5103.0 / 18656.0,
)
B1, B3, B4, B5, B6 = 35.0 / 384.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0
_A = np.array(
    [
        [0.0, 0.0, 0.0, 0.0, 0.0],
        [A21, 0.0, 0.0, 0.0, 0.0],
        [A31, A32, 0.0, 0.0, 0.0],
        [A41, A42, A43, 0.0, 0.0],
        [A51, A52, A53, A54, 0.0],
        [A61, A62, A63, A64, A65],
    ]
)


@njit(cache=True, fastmath=_FAST, inline="always")
def _dopri_update(xo, K, h, i):
    """Entry i of the 5th-order DOPRI solution at the end of a substep."""
    return xo[i] + h * (B1 * K[0, i] + B3 * K[2, i] + B4 * K[3, i] + B5 * K[4, i] + B6 * K[5, i])


@njit(cache=True)
def _state_status(x, P):
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return STATUS_NONFINITE
    if abs(x[X_BETA]) > P[P_BETA_LIMIT]:
        return STATUS_BETA_SINGULAR
    return STATUS_OK


@njit(cache=True, inline="always")
def substep_actuators(xo, u, P, H, xt, first):
    """The actuator model's advance at a substep's start (``xt``: scratch for the old angles),
    then the engine directions and forces in ``H`` where they changed: with the gimbal angles,
    with a fluctuating thrust, and once a tank runs dry."""
    changed = first
    if not changed:
        for i in range(6):
            xt[i] = xo[X_GIMBAL + i]
    actuator_update(xo, u, P)
    if not changed:
        for i in range(6):
            if xt[i] != xo[X_GIMBAL + i]:
                changed = True
    # directions and (steady) engine forces change only with the gimbal angles
    if changed:
        engine_directions(xo, P, H)
        engine_forces(xo, P, H)
    elif H[H_FLUCT] != 0.0 or xo[X_USED_OX] >= P[P_USED_OX_MAX]:
        engine_forces(xo, P, H)
    elif xo[X_USED_FUEL] >= P[P_USED_FUEL_MAX]:
        engine_forces(xo, P, H)


@njit(cache=True, inline="always")
def gyro_sample(aux, s, xo):
    """The body rates after substep ``s`` into the gyro slots of ``aux`` (layout A_GYRO)."""
    if s < N_GYRO_SAMPLES:
        for i in range(3):
            aux[A_GYRO + 3 * s + i] = xo[X_P + i]


@njit(cache=True, inline="always")
def gyro_fill(aux, done, xo):
    """The gyro slots from ``done`` on (substeps that did not run: the step ran fewer
    substeps than there are slots, or an invalid state stopped it) repeat the rates of
    ``xo``, the state the step ends with."""
    for s in range(done, N_GYRO_SAMPLES):
        for i in range(3):
            aux[A_GYRO + 3 * s + i] = xo[X_P + i]


@njit(cache=True, inline="always")
def write_aux(aux, status, K, H, D):
    """The end-of-step diagnostics: status, specific force, angular acceleration (``K[0]``),
    moment, COM, mass, liquid inclination and the aero table's out-of-range flag."""
    aux[A_STATUS] = status
    for i in range(3):
        aux[A_FSPEC + i] = D[D_FSPEC + i]
        aux[A_OMEGA_DOT + i] = K[0, X_P + i]
        aux[A_MOMENT + i] = D[D_MOMENT + i]
        aux[A_COM + i] = H[H_COM + i]
    aux[A_MASS] = D[D_MASS]
    aux[A_INCL] = H[H_INCL]
    aux[A_AERO_OOR] = D[D_OOR]


@njit(cache=True, fastmath=_FAST)
def advance(x, u, P, AT, MT, xo, aux, K, H, D, W0):
    """One control step of one vehicle: ``P[P_NSUB]`` DOPRI5 substeps with ``u`` held.

    ``K`` (7, n_x), ``H`` (N_HELD,) and ``D`` (N_DIAG,) are workspaces, ``W0`` a flat slosh
    workspace (``slosh_buffer(n_x)``). Writes the new state to ``xo`` and the end-of-step
    diagnostics to ``aux``. A vehicle whose state is or becomes invalid (|beta| beyond the
    limit, non-finite) is frozen at its last valid state and flagged. This is the one-vehicle
    path (single plant steps, rollouts, the env's rows); batches of two or more with slosh on
    run in lockstep (:func:`_advance_lanes`), equal to it to round-off.
    """
    _advance_one(x, u, P, AT, MT, xo, aux, K, H, D, W0)


@njit(cache=True, fastmath=_FAST)
def _advance_one(x, u, P, AT, MT, xo, aux, K, H, D, W0):
    """:func:`advance` (kept apart so that the lockstep driver's slosh-off rows call it)."""
    n = x.shape[0]
    for i in range(n):
        xo[i] = x[i]
    # slosh on: the vehicle's modes go into the caller's buffer (one name for it throughout:
    # a second, conditionally assigned one defeats numba's reference-count pruning)
    W = W0
    if P[P_SLOSH_ON] != 0.0:
        if W is None:
            raise ValueError("advance: a vehicle with slosh on needs the slosh workspace W0")
        else:
            if W.size < slosh_buffer_size(n):
                raise ValueError("advance: slosh workspace W0 smaller than slosh_buffer(n_x)")
            slosh_load(MT, W, slosh_n_modes(n))
    status = _state_status(xo, P)
    H[H_INCL] = 0.0
    h = P[P_DT]
    nsub = int(P[P_NSUB])
    xt = K[6]
    blim = P[P_BETA_LIMIT]
    # mass-update mode: 0 every evaluation, 1 every substep, 2 once per control step
    upd_sub = P[P_MASS_UPDATE] <= 1.0
    # sine and cosine of alpha and beta at the step's start: every later evaluation in the step
    # is near it (see _sincos_near)
    _trig_base(xo, H)
    n_gyro = 0
    if status == STATUS_OK:
        for _s in range(nsub):
            bmax = 0.0
            substep_actuators(xo, u, P, H, xt, _s == 0)
            # one RHS call site (inlined once): stage st evaluates at xo + h sum_j a_stj k_j;
            # the gimbal angles are held over the substep (zero derivative), so their stage
            # values stay the copies made at stage 0
            for st in range(6):
                if st == 0:
                    for i in range(n):
                        xt[i] = xo[i]
                else:
                    for i in range(X_GIMBAL):
                        acc = 0.0
                        for j in range(st):
                            acc += _A[st, j] * K[j, i]
                        xt[i] = xo[i] + h * acc
                    for i in range(X_TIME, n):
                        acc = 0.0
                        for j in range(st):
                            acc += _A[st, j] * K[j, i]
                        xt[i] = xo[i] + h * acc
                    bmax = max(bmax, abs(xt[X_BETA]))
                upd = st == 0 and (upd_sub or _s == 0)
                rhs(xt, u, P, AT, MT, H, upd, K, st, D, W, False, False)
            for i in range(X_GIMBAL):
                xt[i] = _dopri_update(xo, K, h, i)
            for i in range(X_TIME, n):
                xt[i] = _dopri_update(xo, K, h, i)
            st = _state_status(xt, P)
            if st == STATUS_OK and bmax > blim:
                # an intermediate stage crossed the singular region: the step is meaningless
                st = STATUS_BETA_SINGULAR
            if st != STATUS_OK:
                status = st
                break
            for i in range(n):
                xo[i] = xt[i]
            gyro_sample(aux, _s, xo)
            n_gyro = _s + 1
    gyro_fill(aux, min(n_gyro, N_GYRO_SAMPLES), xo)
    # end-of-step diagnostics (the INDI sensor's angular acceleration, the specific force);
    # the gimbal angles last moved at the start of a substep, where the directions in H were
    # recomputed, so they are current unless no substep ran
    if status != STATUS_OK or nsub == 0:
        engine_directions(xo, P, H)
    engine_forces(xo, P, H)
    # np.int64(0), np.bool_(True): run-time values, not literals, so that this call and the
    # Python API's (evaluate) share one compiled rhs_call (each literal gets its own)
    rhs_call(xo, u, P, AT, MT, H, upd_sub or status != STATUS_OK, K, np.int64(0), D, W)
    write_aux(aux, status, K, H, D)


@njit(cache=True)
def advance_row(X, U, P, AT, MT, m, XO, AUX, b, K, H, D, W):
    """:func:`advance` of vehicle ``b`` of the batch arrays, with mass-table row ``m``."""
    _advance_one(
        row1(X, b),
        row1(U, b),
        row1(P, b),
        row2(AT, b),
        row1(MT, m),
        row1(XO, b),
        row1(AUX, b),
        K,
        H,
        D,
        W,
    )


@njit(cache=True)
def ws_size(n):
    return 7 * n + N_HELD + N_DIAG + slosh_buffer_size(n)


@njit(cache=True, inline="always")
def ws_views(WS, n):
    """K (7, n), H, D and the slosh buffer W over the flat workspace ``WS``, as arrays without a
    memory-info owner (see :func:`row1`): numba then takes no atomic reference counts on them
    in the stage loop (about 9 per RHS evaluation otherwise). ``WS`` must outlive them."""
    o = 7 * n
    K = carray(at_ptr(WS, 0), (7, n))
    H = carray(at_ptr(WS, o), N_HELD)
    o += N_HELD
    D = carray(at_ptr(WS, o), N_DIAG)
    o += N_DIAG
    W = carray(at_ptr(WS, o), WS.size - o)
    return K, H, D, W


@njit(cache=True)
def keep_alive(a):
    """A use of ``a`` after the loops that work on its owner-less views (numba frees an array
    after its last use)."""
    return a.size


@njit(cache=True)
def rollout(x0, U, P, AT, MT, XS, AUXS):
    """Open-loop run of one vehicle: ``U`` (n_steps, 7) commands, states into ``XS`` (n+1, n_x)."""
    n = x0.shape[0]
    WS = np.zeros(ws_size(n))
    K, H, D, W = ws_views(WS, n)
    for i in range(n):
        XS[0, i] = x0[i]
    for k in range(U.shape[0]):
        advance(XS[k], U[k], P, AT, MT, XS[k + 1], AUXS[k], K, H, D, W)
    return keep_alive(WS)
