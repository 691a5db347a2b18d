"""The coupled slosh solve of :mod:`.slosh` for up to ``LANES`` vehicles at once (SIMD lanes).

The plant's lockstep batches (:mod:`.lanes`) evaluate the coupled rigid-body + slosh system of
:func:`.slosh._coupled_core` for a group of vehicles in one pass: every quantity is a row of
``LANES`` columns, one per vehicle (structure of arrays), so each statement of the per-mode
loops is one vector operation across the vehicles. One lane body (:func:`_lanes_body`) holds
the solve; a compile-time switch selects its shared-plane form (all modes of a vehicle move in
one plane, fewer sums). A vehicle's result does not depend on its column or on the group size,
and equals the one-vehicle kernel to round-off (tests/test_plant_slosh_lanes.py).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .slosh import _coupled_core

# The lane kernel's flags: no "reassoc", so that the sums over the modes keep their order
# whichever way the compiler arranges the loops (vectorized across lanes, or one lane with the
# accumulators in registers): the same vehicle gives the same bits in every lane layout. No
# "contract" either: LLVM fuses multiply-adds differently in a loop's vector body and in its
# scalar remainder, so with it a vehicle's last bits depended on its column for some mode
# layouts. The price is a few per cent of a slosh batch's speed (docs/history.md).
_FAST_LANES = {"arcp", "nsz", "afn"}
# Fewer lanes than this run one at a time (see slosh_rhs_lanes).
LANES_VECTOR_MIN = 8

# Structure-of-arrays layout of slosh_rhs_lanes: LANES columns (vehicles), one row per quantity.
# 32 columns: a trip count of 16 or less counts as "tiny" to LLVM's loop vectorizer, which then
# refuses the run-time alias checks these loops need; the lane count itself is a run-time value
# (any 1 <= n_lanes <= LANES).
LANES = 32
(
    LR_TOT, LR_SAX, LR_SAY, LR_SAZ, LR_DQX, LR_DQY, LR_DQZ, LR_DVX, LR_DVY, LR_DVZ,
    LR_A00, LR_A01, LR_A02, LR_A11, LR_A12, LR_A22,
    LR_B00, LR_B01, LR_B02, LR_B10, LR_B11, LR_B12, LR_B20, LR_B21, LR_B22,
    LR_C00, LR_C01, LR_C02, LR_C11, LR_C12, LR_C22,
    LR_S0, LR_S1, LR_S2, LR_HX, LR_HY, LR_HZ, LR_R1X, LR_R1Y, LR_R1Z, LR_R2X, LR_R2Y, LR_R2Z,
    LR_SGX, LR_SGY, LR_SGZ, LR_SDX, LR_SDY, LR_SDZ, LR_FFX, LR_FFY, LR_FFZ,
    LR_OX, LR_OY, LR_OZ, LR_PX, LR_PY, LR_PZ, LR_BADC, LR_BADA,
    LR_WX, LR_WY, LR_WZ, LR_MX, LR_MY, LR_MZ, LR_FX, LR_FY, LR_FZ, LR_MR,
    LR_RCX, LR_RCY, LR_RCZ, LR_J00, LR_J01, LR_J02, LR_J11, LR_J12, LR_J22,
    LR_UX, LR_UY, LR_UZ, LR_MSUM, LR_SA0X, LR_SA0Y, LR_SA0Z, LR_Q1S, LR_Q2S, LR_V1S, LR_V2S,
) = range(90)  # fmt: skip
N_LANE_ROWS = 90


@njit(cache=True, inline="always")
def _ix(row, lane):
    return np.uint64(row * LANES + lane)


@njit(cache=True, fastmath=_FAST_LANES, error_model="numpy")
def slosh_rhs_lanes(n_modes, n_lanes, M, S, Q, A, T, shared):
    """The coupled kernel of :func:`_coupled_core` for ``n_lanes`` vehicles at once (SIMD across
    vehicles: the plant's batch drivers evaluate up to ``LANES`` vehicles in lockstep).

    Every array is flat, row-major with ``LANES`` columns, vehicle ``l`` in column ``l``
    (structure of arrays, so that each statement of the per-mode loops is one vector
    operation over the vehicles):
        M (14 n, LANES): the modes, row i = entry i of the flat layout of
            :func:`slosh_rhs_flat` (mass, position, directions, stiffness, damping; SI, body
            frame); S (4 n, LANES): q (2 n rows) [m] then qdot [m/s]; Q (2 n, LANES): q_ddot
            out [m/s^2]; A (N_LANE_ROWS, LANES): inputs in rows ``LR_WX`` .. ``LR_J22``
            (omega_b [rad/s], moment about sigma0 [N m], force [N], rigid mass [kg], rigid
            COM [m], rigid inertia xx xy xz yy yz zz [kg m^2]), omega_dot out in ``LR_OX`` ..
            ``LR_OZ`` [rad/s^2], ``LR_BADC`` / ``LR_BADA`` set to 1.0 where the mass matrix
            is singular (the caller raises: nothing is raised in here, so the loops stay
            branch-free), the other rows scratch; T: scratch of ``lane_scratch_size(n)``.
    A vehicle's result does not depend on its column or on ``n_lanes`` (the same
    statements, in the same order, run for every column); it equals :func:`_coupled_core`'s to
    round-off (the statements are the same, the compiler's fast-math contractions may differ).

    ``shared`` True: every lane's modes share one slosh plane (the same directions e1, e2 in
    every mode of a lane, bit for bit: :func:`modes_share_plane`), and the shared-plane form
    of the solve runs (:func:`_lanes_body`); ``LR_UX`` .. ``LR_UZ`` then hold the plane's
    normal, and :func:`lane_shared_sums` must have filled the modes' sums. A few lanes run
    its statements one lane at a time.
    """
    if n_lanes >= LANES_VECTOR_MIN:
        if shared:
            _lanes_body(n_modes, 0, n_lanes, M, S, Q, A, True)
        else:
            _lanes_body(n_modes, 0, n_lanes, M, S, Q, A, None)
    elif shared:
        for l in range(n_lanes):
            _lanes_body(n_modes, l, l + 1, M, S, Q, A, True)
    else:
        # a few lanes: each through _coupled_core on a contiguous copy of its column, the
        # same statements in the same order with the sums in registers (the vector loops
        # keep them in memory and pay run-time alias checks on every entry, which a few lanes
        # do not win back)
        for l in range(n_lanes):
            _lane_core_one(max(n_modes, 0), l, M, S, Q, A, T)


@njit(cache=True, fastmath=_FAST_LANES)
def lane_shared_sums(n_modes, n_lanes, M, A):
    """The sums of the shared-plane :func:`slosh_rhs_lanes` that depend on the modes only, into rows
    ``LR_MSUM`` (sum m [kg]) and ``LR_SA0X`` .. ``LR_SA0Z`` (sum m s, s the attachment points
    [kg m]) of A, lanes 0 <= l < n_lanes: once per set of modes (the plant: once per step)."""
    for l in range(n_lanes):
        A[_ix(LR_MSUM, l)] = 0.0
        A[_ix(LR_SA0X, l)] = 0.0
        A[_ix(LR_SA0Y, l)] = 0.0
        A[_ix(LR_SA0Z, l)] = 0.0
    for n in range(n_modes):
        p = n_modes + 3 * n
        for l in range(n_lanes):
            m = M[_ix(n, l)]
            A[_ix(LR_MSUM, l)] += m
            A[_ix(LR_SA0X, l)] += m * M[_ix(p, l)]
            A[_ix(LR_SA0Y, l)] += m * M[_ix(p + 1, l)]
            A[_ix(LR_SA0Z, l)] += m * M[_ix(p + 2, l)]


@njit(cache=True)
def modes_share_plane(n_modes, mode_dir):
    """Whether every mode of the flat directions ``mode_dir`` (n, 2, 3 in C order) moves in
    the first mode's two directions, bit for bit (the condition of the shared-plane kernel)."""
    for n in range(1, n_modes):
        for i in range(6):
            if mode_dir[6 * n + i] != mode_dir[i]:
                return False
    return True


@njit(cache=True)
def lane_scratch_size(n_modes):
    """Length of the scratch ``T`` of :func:`slosh_rhs_lanes`."""
    return 20 * n_modes + 15


@njit(cache=True, fastmath=_FAST_LANES, error_model="numpy")
def _lane_core_one(n, l, M, S, Q, A, T):
    """Lane ``l`` of :func:`slosh_rhs_lanes` through :func:`_coupled_core` on a contiguous copy
    in ``T``: modes (14 n), q, qdot (4 n), rigid COM and inertia (12), omega_dot (3), then
    q_ddot (2 n). The same bits as the vector path (tests/test_plant_slosh_lanes.py)."""
    for i in range(14 * n):
        T[i] = M[_ix(i, l)]
    for i in range(4 * n):
        T[14 * n + i] = S[_ix(i, l)]
    o = 18 * n
    T[o] = A[_ix(LR_RCX, l)]
    T[o + 1] = A[_ix(LR_RCY, l)]
    T[o + 2] = A[_ix(LR_RCZ, l)]
    T[o + 3] = A[_ix(LR_J00, l)]
    T[o + 4] = A[_ix(LR_J01, l)]
    T[o + 5] = A[_ix(LR_J02, l)]
    T[o + 6] = A[_ix(LR_J01, l)]
    T[o + 7] = A[_ix(LR_J11, l)]
    T[o + 8] = A[_ix(LR_J12, l)]
    T[o + 9] = A[_ix(LR_J02, l)]
    T[o + 10] = A[_ix(LR_J12, l)]
    T[o + 11] = A[_ix(LR_J22, l)]
    ow = o + 12
    _coupled_core(
        n, T, 0, T, n, T, 4 * n, T, 10 * n, T, 12 * n,
        A[_ix(LR_MR, l)], T, o, T, o + 3,
        (A[_ix(LR_WX, l)], A[_ix(LR_WY, l)], A[_ix(LR_WZ, l)]),
        (A[_ix(LR_MX, l)], A[_ix(LR_MY, l)], A[_ix(LR_MZ, l)]),
        (A[_ix(LR_FX, l)], A[_ix(LR_FY, l)], A[_ix(LR_FZ, l)]),
        T, 14 * n, T, 16 * n, T, ow, T, ow + 3,
    )  # fmt: skip
    A[_ix(LR_OX, l)] = T[ow]
    A[_ix(LR_OY, l)] = T[ow + 1]
    A[_ix(LR_OZ, l)] = T[ow + 2]
    A[_ix(LR_BADC, l)] = 0.0
    A[_ix(LR_BADA, l)] = 0.0
    for i in range(2 * n):
        Q[_ix(i, l)] = T[ow + 3 + i]


@njit(cache=True, fastmath=_FAST_LANES, error_model="numpy", inline="always")
def _lanes_qddot(n_modes, l0, l1, M, S, Q, A):
    """The last pass of both lane bodies: q_ddot = b2 / m + e . (sigma_ddot - omega_dot x r)
    per mode, from omega_dot (``LR_OX`` ..) and sigma_ddot (``LR_PX`` ..) in A and the
    generalized forces b2 that Q holds."""
    for n in range(n_modes):
        p = n_modes + 3 * n
        d = 4 * n_modes + 6 * n
        j = 2 * n
        for l in range(l0, l1):
            ox = A[_ix(LR_OX, l)]
            oy = A[_ix(LR_OY, l)]
            oz = A[_ix(LR_OZ, l)]
            q1 = S[_ix(j, l)]
            q2 = S[_ix(j + 1, l)]
            e1x = M[_ix(d, l)]
            e1y = M[_ix(d + 1, l)]
            e1z = M[_ix(d + 2, l)]
            e2x = M[_ix(d + 3, l)]
            e2y = M[_ix(d + 4, l)]
            e2z = M[_ix(d + 5, l)]
            rx = M[_ix(p, l)] + q1 * e1x + q2 * e2x - A[_ix(LR_SGX, l)]
            ry = M[_ix(p + 1, l)] + q1 * e1y + q2 * e2y - A[_ix(LR_SGY, l)]
            rz = M[_ix(p + 2, l)] + q1 * e1z + q2 * e2z - A[_ix(LR_SGZ, l)]
            px = A[_ix(LR_PX, l)] - (oy * rz - oz * ry)
            py = A[_ix(LR_PY, l)] - (oz * rx - ox * rz)
            pz = A[_ix(LR_PZ, l)] - (ox * ry - oy * rx)
            inv = 1.0 / M[_ix(n, l)]
            Q[_ix(j, l)] = Q[_ix(j, l)] * inv + (e1x * px + e1y * py + e1z * pz)
            Q[_ix(j + 1, l)] = Q[_ix(j + 1, l)] * inv + (e2x * px + e2y * py + e2z * pz)


@njit(cache=True, fastmath=_FAST_LANES, error_model="numpy", inline="always")
def _lanes_body(n_modes, l0, l1, M, S, Q, A, shared):
    """:func:`slosh_rhs_lanes` for lanes l0 <= l < l1.

    ``shared`` None: the general kernel. ``shared`` True (a compile-time switch: numba prunes
    the other branches) for vehicles whose modes all move in one plane: every mode has the
    same two directions e1, e2 (bit for bit), so one normal u = e1 x e2. Then w = r x u gives
    sum m w = S x u, so B = [S]x - (S x u) u^T and C = m_r I + (sum m) u u^T follow from the
    sums S and the mode mass: 18 of the 33 per-mode sums remain (and no normal per mode); the
    first pass sums m q and m qdot per direction (E sum m q = e1 sum m q_1 + e2 sum m q_2) and
    takes the mode mass and sum m s from ``LR_MSUM`` .. ``LR_SA0Z`` (:func:`lane_shared_sums`,
    once per set of modes). The same arithmetic otherwise; equal to the general kernel to
    round-off."""
    # numba wraps negative indices with a select per access, which keeps the loop vectorizer
    # out; unsigned indices (_ix) have none. error_model="numpy": a division by zero gives inf
    # instead of a branch to a raise.
    n_modes = max(n_modes, 0)
    if shared is None:
        for l in range(l0, l1):
            A[_ix(LR_TOT, l)] = A[_ix(LR_MR, l)]
            A[_ix(LR_SAX, l)] = 0.0
            A[_ix(LR_SAY, l)] = 0.0
            A[_ix(LR_SAZ, l)] = 0.0
            A[_ix(LR_DQX, l)] = 0.0
            A[_ix(LR_DQY, l)] = 0.0
            A[_ix(LR_DQZ, l)] = 0.0
            A[_ix(LR_DVX, l)] = 0.0
            A[_ix(LR_DVY, l)] = 0.0
            A[_ix(LR_DVZ, l)] = 0.0
        for n in range(n_modes):
            p = n_modes + 3 * n
            d = 4 * n_modes + 6 * n
            j = 2 * n
            jd = 2 * n_modes + 2 * n
            for l in range(l0, l1):
                m = M[_ix(n, l)]
                A[_ix(LR_TOT, l)] += m
                q1 = m * S[_ix(j, l)]
                q2 = m * S[_ix(j + 1, l)]
                v1 = m * S[_ix(jd, l)]
                v2 = m * S[_ix(jd + 1, l)]
                A[_ix(LR_SAX, l)] += m * M[_ix(p, l)]
                A[_ix(LR_SAY, l)] += m * M[_ix(p + 1, l)]
                A[_ix(LR_SAZ, l)] += m * M[_ix(p + 2, l)]
                A[_ix(LR_DQX, l)] += q1 * M[_ix(d, l)] + q2 * M[_ix(d + 3, l)]
                A[_ix(LR_DQY, l)] += q1 * M[_ix(d + 1, l)] + q2 * M[_ix(d + 4, l)]
                A[_ix(LR_DQZ, l)] += q1 * M[_ix(d + 2, l)] + q2 * M[_ix(d + 5, l)]
                A[_ix(LR_DVX, l)] += v1 * M[_ix(d, l)] + v2 * M[_ix(d + 3, l)]
                A[_ix(LR_DVY, l)] += v1 * M[_ix(d + 1, l)] + v2 * M[_ix(d + 4, l)]
                A[_ix(LR_DVZ, l)] += v1 * M[_ix(d + 2, l)] + v2 * M[_ix(d + 5, l)]
    else:
        for l in range(l0, l1):
            A[_ix(LR_Q1S, l)] = 0.0
            A[_ix(LR_Q2S, l)] = 0.0
            A[_ix(LR_V1S, l)] = 0.0
            A[_ix(LR_V2S, l)] = 0.0
        for n in range(n_modes):
            j = 2 * n
            jd = 2 * n_modes + 2 * n
            for l in range(l0, l1):
                m = M[_ix(n, l)]
                A[_ix(LR_Q1S, l)] += m * S[_ix(j, l)]
                A[_ix(LR_Q2S, l)] += m * S[_ix(j + 1, l)]
                A[_ix(LR_V1S, l)] += m * S[_ix(jd, l)]
                A[_ix(LR_V2S, l)] += m * S[_ix(jd + 1, l)]
        d = 4 * n_modes
        for l in range(l0, l1):
            e1x = M[_ix(d, l)]
            e1y = M[_ix(d + 1, l)]
            e1z = M[_ix(d + 2, l)]
            e2x = M[_ix(d + 3, l)]
            e2y = M[_ix(d + 4, l)]
            e2z = M[_ix(d + 5, l)]
            q1 = A[_ix(LR_Q1S, l)]
            q2 = A[_ix(LR_Q2S, l)]
            v1 = A[_ix(LR_V1S, l)]
            v2 = A[_ix(LR_V2S, l)]
            A[_ix(LR_DQX, l)] = q1 * e1x + q2 * e2x
            A[_ix(LR_DQY, l)] = q1 * e1y + q2 * e2y
            A[_ix(LR_DQZ, l)] = q1 * e1z + q2 * e2z
            A[_ix(LR_DVX, l)] = v1 * e1x + v2 * e2x
            A[_ix(LR_DVY, l)] = v1 * e1y + v2 * e2y
            A[_ix(LR_DVZ, l)] = v1 * e1z + v2 * e2z
            A[_ix(LR_TOT, l)] = A[_ix(LR_MR, l)] + A[_ix(LR_MSUM, l)]
            A[_ix(LR_SAX, l)] = A[_ix(LR_SA0X, l)]
            A[_ix(LR_SAY, l)] = A[_ix(LR_SA0Y, l)]
            A[_ix(LR_SAZ, l)] = A[_ix(LR_SA0Z, l)]
    for l in range(l0, l1):
        inv_m = 1.0 / A[_ix(LR_TOT, l)]
        mr = A[_ix(LR_MR, l)]
        A[_ix(LR_SGX, l)] = (mr * A[_ix(LR_RCX, l)] + A[_ix(LR_SAX, l)] + A[_ix(LR_DQX, l)]) * inv_m
        A[_ix(LR_SGY, l)] = (mr * A[_ix(LR_RCY, l)] + A[_ix(LR_SAY, l)] + A[_ix(LR_DQY, l)]) * inv_m
        A[_ix(LR_SGZ, l)] = (mr * A[_ix(LR_RCZ, l)] + A[_ix(LR_SAZ, l)] + A[_ix(LR_DQZ, l)]) * inv_m
        A[_ix(LR_SDX, l)] = A[_ix(LR_DVX, l)] * inv_m
        A[_ix(LR_SDY, l)] = A[_ix(LR_DVY, l)] * inv_m
        A[_ix(LR_SDZ, l)] = A[_ix(LR_DVZ, l)] * inv_m
        A[_ix(LR_FFX, l)] = A[_ix(LR_FX, l)] * inv_m
        A[_ix(LR_FFY, l)] = A[_ix(LR_FY, l)] * inv_m
        A[_ix(LR_FFZ, l)] = A[_ix(LR_FZ, l)] * inv_m
        for k in range(LR_A00, LR_C00):
            A[_ix(k, l)] = 0.0
        A[_ix(LR_C00, l)] = mr
        A[_ix(LR_C01, l)] = 0.0
        A[_ix(LR_C02, l)] = 0.0
        A[_ix(LR_C11, l)] = mr
        A[_ix(LR_C12, l)] = 0.0
        A[_ix(LR_C22, l)] = mr
        for k in range(LR_S0, LR_SGX):
            A[_ix(k, l)] = 0.0
        if shared is not None:
            d = 4 * n_modes
            e1x = M[_ix(d, l)]
            e1y = M[_ix(d + 1, l)]
            e1z = M[_ix(d + 2, l)]
            e2x = M[_ix(d + 3, l)]
            e2y = M[_ix(d + 4, l)]
            e2z = M[_ix(d + 5, l)]
            A[_ix(LR_UX, l)] = e1y * e2z - e1z * e2y
            A[_ix(LR_UY, l)] = e1z * e2x - e1x * e2z
            A[_ix(LR_UZ, l)] = e1x * e2y - e1y * e2x
    for n in range(n_modes):
        p = n_modes + 3 * n
        d = 4 * n_modes + 6 * n
        j = 2 * n
        jd = 2 * n_modes + 2 * n
        k0 = 10 * n_modes + 2 * n
        c0 = 12 * n_modes + 2 * n
        for l in range(l0, l1):
            wx = A[_ix(LR_WX, l)]
            wy = A[_ix(LR_WY, l)]
            wz = A[_ix(LR_WZ, l)]
            sgx = A[_ix(LR_SGX, l)]
            sgy = A[_ix(LR_SGY, l)]
            sgz = A[_ix(LR_SGZ, l)]
            m = M[_ix(n, l)]
            q1 = S[_ix(j, l)]
            q2 = S[_ix(j + 1, l)]
            u1 = S[_ix(jd, l)]
            u2 = S[_ix(jd + 1, l)]
            e1x = M[_ix(d, l)]
            e1y = M[_ix(d + 1, l)]
            e1z = M[_ix(d + 2, l)]
            e2x = M[_ix(d + 3, l)]
            e2y = M[_ix(d + 4, l)]
            e2z = M[_ix(d + 5, l)]
            rx = M[_ix(p, l)] + q1 * e1x + q2 * e2x - sgx
            ry = M[_ix(p + 1, l)] + q1 * e1y + q2 * e2y - sgy
            rz = M[_ix(p + 2, l)] + q1 * e1z + q2 * e2z - sgz
            vx = u1 * e1x + u2 * e2x
            vy = u1 * e1y + u2 * e2y
            vz = u1 * e1z + u2 * e2z
            if shared is None:
                nx = e1y * e2z - e1z * e2y
                ny = e1z * e2x - e1x * e2z
                nz = e1x * e2y - e1y * e2x
            else:
                nx = A[_ix(LR_UX, l)]
                ny = A[_ix(LR_UY, l)]
                nz = A[_ix(LR_UZ, l)]
            wvx = ry * nz - rz * ny
            wvy = rz * nx - rx * nz
            wvz = rx * ny - ry * nx
            gx = m * wvx
            gy = m * wvy
            gz = m * wvz
            A[_ix(LR_A00, l)] += gx * wvx
            A[_ix(LR_A01, l)] += gx * wvy
            A[_ix(LR_A02, l)] += gx * wvz
            A[_ix(LR_A11, l)] += gy * wvy
            A[_ix(LR_A12, l)] += gy * wvz
            A[_ix(LR_A22, l)] += gz * wvz
            if shared is None:
                A[_ix(LR_B00, l)] -= gx * nx
                A[_ix(LR_B01, l)] -= gx * ny
                A[_ix(LR_B02, l)] -= gx * nz
                A[_ix(LR_B10, l)] -= gy * nx
                A[_ix(LR_B11, l)] -= gy * ny
                A[_ix(LR_B12, l)] -= gy * nz
                A[_ix(LR_B20, l)] -= gz * nx
                A[_ix(LR_B21, l)] -= gz * ny
                A[_ix(LR_B22, l)] -= gz * nz
                mnx = m * nx
                mny = m * ny
                mnz = m * nz
                A[_ix(LR_C00, l)] += mnx * nx
                A[_ix(LR_C01, l)] += mnx * ny
                A[_ix(LR_C02, l)] += mnx * nz
                A[_ix(LR_C11, l)] += mny * ny
                A[_ix(LR_C12, l)] += mny * nz
                A[_ix(LR_C22, l)] += mnz * nz
            A[_ix(LR_S0, l)] += m * rx
            A[_ix(LR_S1, l)] += m * ry
            A[_ix(LR_S2, l)] += m * rz
            px = wy * rz - wz * ry
            py = wz * rx - wx * rz
            pz = wx * ry - wy * rx
            A[_ix(LR_HX, l)] += m * (ry * pz - rz * py)
            A[_ix(LR_HY, l)] += m * (rz * px - rx * pz)
            A[_ix(LR_HZ, l)] += m * (rx * py - ry * px)
            tx = 2.0 * (vx - A[_ix(LR_SDX, l)]) + px
            ty = 2.0 * (vy - A[_ix(LR_SDY, l)]) + py
            tz = 2.0 * (vz - A[_ix(LR_SDZ, l)]) + pz
            ax = A[_ix(LR_FFX, l)] + (wy * tz - wz * ty)
            ay = A[_ix(LR_FFY, l)] + (wz * tx - wx * tz)
            az = A[_ix(LR_FFZ, l)] + (wx * ty - wy * tx)
            f1 = -M[_ix(k0, l)] * q1 - M[_ix(c0, l)] * u1
            f1 -= m * (e1x * ax + e1y * ay + e1z * az)
            f2 = -M[_ix(k0 + 1, l)] * q2 - M[_ix(c0 + 1, l)] * u2
            f2 -= m * (e2x * ax + e2y * ay + e2z * az)
            Q[_ix(j, l)] = f1
            Q[_ix(j + 1, l)] = f2
            ex = f1 * e1x + f2 * e2x
            ey = f1 * e1y + f2 * e2y
            ez = f1 * e1z + f2 * e2z
            A[_ix(LR_R2X, l)] += ex
            A[_ix(LR_R2Y, l)] += ey
            A[_ix(LR_R2Z, l)] += ez
            m2 = 2.0 * m
            ex += m2 * (wy * vz - wz * vy)
            ey += m2 * (wz * vx - wx * vz)
            ez += m2 * (wx * vy - wy * vx)
            A[_ix(LR_R1X, l)] -= ry * ez - rz * ey
            A[_ix(LR_R1Y, l)] -= rz * ex - rx * ez
            A[_ix(LR_R1Z, l)] -= rx * ey - ry * ex
    for l in range(l0, l1):
        wx = A[_ix(LR_WX, l)]
        wy = A[_ix(LR_WY, l)]
        wz = A[_ix(LR_WZ, l)]
        mr = A[_ix(LR_MR, l)]
        inv_m = 1.0 / A[_ix(LR_TOT, l)]
        sgx = A[_ix(LR_SGX, l)]
        sgy = A[_ix(LR_SGY, l)]
        sgz = A[_ix(LR_SGZ, l)]
        dx = A[_ix(LR_RCX, l)] - sgx
        dy = A[_ix(LR_RCY, l)] - sgy
        dz = A[_ix(LR_RCZ, l)] - sgz
        dd = dx * dx + dy * dy + dz * dz
        j00 = A[_ix(LR_J00, l)] + mr * (dd - dx * dx)
        j01 = A[_ix(LR_J01, l)] - mr * dx * dy
        j02 = A[_ix(LR_J02, l)] - mr * dx * dz
        j11 = A[_ix(LR_J11, l)] + mr * (dd - dy * dy)
        j12 = A[_ix(LR_J12, l)] - mr * dy * dz
        j22 = A[_ix(LR_J22, l)] + mr * (dd - dz * dz)
        hx = A[_ix(LR_HX, l)] + (j00 * wx + j01 * wy + j02 * wz)
        hy = A[_ix(LR_HY, l)] + (j01 * wx + j11 * wy + j12 * wz)
        hz = A[_ix(LR_HZ, l)] + (j02 * wx + j12 * wy + j22 * wz)
        a00 = A[_ix(LR_A00, l)] + j00
        a01 = A[_ix(LR_A01, l)] + j01
        a02 = A[_ix(LR_A02, l)] + j02
        a11 = A[_ix(LR_A11, l)] + j11
        a12 = A[_ix(LR_A12, l)] + j12
        a22 = A[_ix(LR_A22, l)] + j22
        s0 = A[_ix(LR_S0, l)]
        s1 = A[_ix(LR_S1, l)]
        s2 = A[_ix(LR_S2, l)]
        if shared is None:
            b00 = A[_ix(LR_B00, l)]
            b01 = A[_ix(LR_B01, l)] - s2
            b02 = A[_ix(LR_B02, l)] + s1
            b10 = A[_ix(LR_B10, l)] + s2
            b11 = A[_ix(LR_B11, l)]
            b12 = A[_ix(LR_B12, l)] - s0
            b20 = A[_ix(LR_B20, l)] - s1
            b21 = A[_ix(LR_B21, l)] + s0
            b22 = A[_ix(LR_B22, l)]
        else:
            ux = A[_ix(LR_UX, l)]
            uy = A[_ix(LR_UY, l)]
            uz = A[_ix(LR_UZ, l)]
            # sum m w = S x u
            gx = s1 * uz - s2 * uy
            gy = s2 * ux - s0 * uz
            gz = s0 * uy - s1 * ux
            b00 = -gx * ux
            b01 = -gx * uy - s2
            b02 = -gx * uz + s1
            b10 = -gy * ux + s2
            b11 = -gy * uy
            b12 = -gy * uz - s0
            b20 = -gz * ux - s1
            b21 = -gz * uy + s0
            b22 = -gz * uz
        fx = A[_ix(LR_FX, l)]
        fy = A[_ix(LR_FY, l)]
        fz = A[_ix(LR_FZ, l)]
        shx = -A[_ix(LR_DQX, l)] * inv_m
        shy = -A[_ix(LR_DQY, l)] * inv_m
        shz = -A[_ix(LR_DQZ, l)] * inv_m
        r1x = A[_ix(LR_R1X, l)] + (A[_ix(LR_MX, l)] + (shy * fz - shz * fy) - (wy * hz - wz * hy))
        r1y = A[_ix(LR_R1Y, l)] + (A[_ix(LR_MY, l)] + (shz * fx - shx * fz) - (wz * hx - wx * hz))
        r1z = A[_ix(LR_R1Z, l)] + (A[_ix(LR_MZ, l)] + (shx * fy - shy * fx) - (wx * hy - wy * hx))
        r2x = A[_ix(LR_R2X, l)]
        r2y = A[_ix(LR_R2Y, l)]
        r2z = A[_ix(LR_R2Z, l)]
        if shared is None:
            c00 = A[_ix(LR_C00, l)]
            c01 = A[_ix(LR_C01, l)]
            c02 = A[_ix(LR_C02, l)]
            c11 = A[_ix(LR_C11, l)]
            c12 = A[_ix(LR_C12, l)]
            c22 = A[_ix(LR_C22, l)]
        else:
            ms = A[_ix(LR_MSUM, l)]
            mux = ms * ux
            muy = ms * uy
            muz = ms * uz
            c00 = mr + mux * ux
            c01 = mux * uy
            c02 = mux * uz
            c11 = mr + muy * uy
            c12 = muy * uz
            c22 = mr + muz * uz
        i00 = c11 * c22 - c12 * c12
        i01 = c02 * c12 - c01 * c22
        i02 = c01 * c12 - c02 * c11
        i11 = c00 * c22 - c02 * c02
        i12 = c01 * c02 - c00 * c12
        i22 = c00 * c11 - c01 * c01
        det_c = c00 * i00 + c01 * i01 + c02 * i02
        k = 1.0 / det_c
        i00 *= k
        i01 *= k
        i02 *= k
        i11 *= k
        i12 *= k
        i22 *= k
        x00 = b00 * i00 + b01 * i01 + b02 * i02
        x01 = b00 * i01 + b01 * i11 + b02 * i12
        x02 = b00 * i02 + b01 * i12 + b02 * i22
        x10 = b10 * i00 + b11 * i01 + b12 * i02
        x11 = b10 * i01 + b11 * i11 + b12 * i12
        x12 = b10 * i02 + b11 * i12 + b12 * i22
        x20 = b20 * i00 + b21 * i01 + b22 * i02
        x21 = b20 * i01 + b21 * i11 + b22 * i12
        x22 = b20 * i02 + b21 * i12 + b22 * i22
        a00 -= x00 * b00 + x01 * b01 + x02 * b02
        a01 -= x00 * b10 + x01 * b11 + x02 * b12
        a02 -= x00 * b20 + x01 * b21 + x02 * b22
        a11 -= x10 * b10 + x11 * b11 + x12 * b12
        a12 -= x10 * b20 + x11 * b21 + x12 * b22
        a22 -= x20 * b20 + x21 * b21 + x22 * b22
        g0 = r1x - (x00 * r2x + x01 * r2y + x02 * r2z)
        g1 = r1y - (x10 * r2x + x11 * r2y + x12 * r2z)
        g2 = r1z - (x20 * r2x + x21 * r2y + x22 * r2z)
        y00 = a11 * a22 - a12 * a12
        y01 = a02 * a12 - a01 * a22
        y02 = a01 * a12 - a02 * a11
        y11 = a00 * a22 - a02 * a02
        y12 = a01 * a02 - a00 * a12
        y22 = a00 * a11 - a01 * a01
        det_a = a00 * y00 + a01 * y01 + a02 * y02
        A[_ix(LR_BADC, l)] = 1.0 if det_c <= 0.0 else 0.0
        A[_ix(LR_BADA, l)] = 1.0 if det_a <= 0.0 else 0.0
        k = 1.0 / det_a
        ox = (y00 * g0 + y01 * g1 + y02 * g2) * k
        oy = (y01 * g0 + y11 * g1 + y12 * g2) * k
        oz = (y02 * g0 + y12 * g1 + y22 * g2) * k
        A[_ix(LR_OX, l)] = ox
        A[_ix(LR_OY, l)] = oy
        A[_ix(LR_OZ, l)] = oz
        tx = r2x - (b00 * ox + b10 * oy + b20 * oz)
        ty = r2y - (b01 * ox + b11 * oy + b21 * oz)
        tz = r2z - (b02 * ox + b12 * oy + b22 * oz)
        A[_ix(LR_PX, l)] = i00 * tx + i01 * ty + i02 * tz
        A[_ix(LR_PY, l)] = i01 * tx + i11 * ty + i12 * tz
        A[_ix(LR_PZ, l)] = i02 * tx + i12 * ty + i22 * tz
    _lanes_qddot(n_modes, l0, l1, M, S, Q, A)
