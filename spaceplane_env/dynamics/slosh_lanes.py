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

from .slosh import (
    _coupled_core,
    close_system,
    mode_lever,
    mode_qddot,
    mode_terms,
    solve_coupled,
)
from .vec3 import add_sym, cross3, sub_outer

# The lane kernel's flags: no "reassoc", so that the sums over the modes keep their order
# whichever way the compiler arranges the loops (vectorized across lanes, or one lane with the
# accumulators in registers): the same vehicle gives the same bits in every lane layout. No
# "contract" either: LLVM fuses multiply-adds differently in a loop's vector body and in its
# scalar remainder, so with it a vehicle's last bits depended on its column for some mode
# layouts. The price is a few per cent of a slosh batch's speed (docs/history.md).
_FAST_LANES = {"arcp", "nsz", "afn"}
# Fewer lanes than this run one at a time (see slosh_rhs_lanes; the general form only).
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
    normal, and :func:`lane_shared_sums` must have filled the modes' sums. It runs as one
    vector pass for any number of lanes; the general form runs fewer than
    ``LANES_VECTOR_MIN`` lanes one at a time through :func:`_coupled_core`.
    """
    if shared:
        # every group size through one copy of the shared-plane body (a copy per call site
        # costs a third of the lockstep compile; the one-lane loops would gain little here)
        _lanes_body(n_modes, 0, n_lanes, M, S, Q, A, True)
    elif n_lanes >= LANES_VECTOR_MIN:
        _lanes_body(n_modes, 0, n_lanes, M, S, Q, A, None)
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
        for r in range(LR_MSUM, LR_SA0Z + 1):
            A[_ix(r, l)] = 0.0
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
        lane3(A, LR_WX, l),
        lane3(A, LR_MX, l),
        lane3(A, LR_FX, l),
        T, 14 * n, T, 16 * n, T, ow, T, ow + 3,
    )  # fmt: skip
    A[_ix(LR_OX, l)] = T[ow]
    A[_ix(LR_OY, l)] = T[ow + 1]
    A[_ix(LR_OZ, l)] = T[ow + 2]
    A[_ix(LR_BADC, l)] = 0.0
    A[_ix(LR_BADA, l)] = 0.0
    for i in range(2 * n):
        Q[_ix(i, l)] = T[ow + 3 + i]


@njit(cache=True, inline="always")
def lane3(A, r0, l):
    """Rows r0, r0 + 1, r0 + 2 of lane ``l`` of the lane array ``A``, as a 3-tuple."""
    return A[_ix(r0, l)], A[_ix(r0 + 1, l)], A[_ix(r0 + 2, l)]


@njit(cache=True, inline="always")
def lane_put3(A, r0, l, v):
    """Rows r0, r0 + 1, r0 + 2 of lane ``l`` of the lane array ``A`` = the 3-tuple v."""
    A[_ix(r0, l)] = v[0]
    A[_ix(r0 + 1, l)] = v[1]
    A[_ix(r0 + 2, l)] = v[2]


@njit(cache=True, inline="always")
def lane6(A, r0, l):
    """Rows r0 .. r0 + 5 of lane ``l`` (a symmetric block: xx, xy, xz, yy, yz, zz)."""
    return (*lane3(A, r0, l), *lane3(A, r0 + 3, l))


@njit(cache=True, inline="always")
def lane9(A, r0, l):
    """Rows r0 .. r0 + 8 of lane ``l`` (a 3x3 block, row-major)."""
    return (*lane3(A, r0, l), *lane3(A, r0 + 3, l), *lane3(A, r0 + 6, l))


@njit(cache=True, inline="always")
def _lanes_add3(A, r0, l, v):
    """Rows r0 .. r0 + 2 of lane l += the 3-tuple v."""
    A[_ix(r0, l)] += v[0]
    A[_ix(r0 + 1, l)] += v[1]
    A[_ix(r0 + 2, l)] += v[2]


@njit(cache=True, inline="always")
def _lanes_add_sym(A, r0, l, g, w):
    """Rows r0 .. r0 + 5 of lane l (a symmetric block: xx, xy, xz, yy, yz, zz) += g w^T."""
    _lanes_add3(A, r0, l, (g[0] * w[0], g[0] * w[1], g[0] * w[2]))
    A[_ix(r0 + 3, l)] += g[1] * w[1]
    A[_ix(r0 + 4, l)] += g[1] * w[2]
    A[_ix(r0 + 5, l)] += g[2] * w[2]


@njit(cache=True, inline="always")
def _lanes_sub_outer(A, r0, l, g, u):
    """Rows r0 .. r0 + 8 of lane l (a 3x3 block, row-major) -= g u^T."""
    _lanes_add3(A, r0, l, (-(g[0] * u[0]), -(g[0] * u[1]), -(g[0] * u[2])))
    _lanes_add3(A, r0 + 3, l, (-(g[1] * u[0]), -(g[1] * u[1]), -(g[1] * u[2])))
    _lanes_add3(A, r0 + 6, l, (-(g[2] * u[0]), -(g[2] * u[1]), -(g[2] * u[2])))


@njit(cache=True, inline="always")
def _lane_mode_at(M, S, p, d, j, l, sg):
    """Mode n of lane ``l`` (position at row p of M, directions at row d, displacements at row j
    of S): (q_1, q_2), e_1, e_2 and its lever (:func:`.slosh.mode_lever`)."""
    q = (S[_ix(j, l)], S[_ix(j + 1, l)])
    e1 = lane3(M, d, l)
    e2 = lane3(M, d + 3, l)
    return q, e1, e2, mode_lever(lane3(M, p, l), e1, e2, q[0], q[1], sg)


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
            _, e1, e2, r = _lane_mode_at(M, S, p, d, j, l, lane3(A, LR_SGX, l))
            Q[_ix(j, l)], Q[_ix(j + 1, l)] = mode_qddot(
                (Q[_ix(j, l)], Q[_ix(j + 1, l)]),
                M[_ix(n, l)],
                e1,
                e2,
                r,
                lane3(A, LR_OX, l),
                lane3(A, LR_PX, l),
            )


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
            for r in range(LR_SAX, LR_DVZ + 1):
                A[_ix(r, l)] = 0.0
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
            e1x, e1y, e1z = lane3(M, d, l)
            e2x, e2y, e2z = lane3(M, d + 3, l)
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
            u = cross3(lane3(M, d, l), lane3(M, d + 3, l))
            A[_ix(LR_UX, l)] = u[0]
            A[_ix(LR_UY, l)] = u[1]
            A[_ix(LR_UZ, l)] = u[2]
    for n in range(n_modes):
        p = n_modes + 3 * n
        d = 4 * n_modes + 6 * n
        j = 2 * n
        jd = 2 * n_modes + 2 * n
        k0 = 10 * n_modes + 2 * n
        c0 = 12 * n_modes + 2 * n
        for l in range(l0, l1):
            m = M[_ix(n, l)]
            q, e1, e2, r = _lane_mode_at(M, S, p, d, j, l, lane3(A, LR_SGX, l))
            if shared is None:
                u = cross3(e1, e2)
            else:
                u = lane3(A, LR_UX, l)
            kq = (M[_ix(k0, l)], M[_ix(k0 + 1, l)])
            cq = (M[_ix(c0, l)], M[_ix(c0 + 1, l)])
            sd = lane3(A, LR_SDX, l)
            ff = lane3(A, LR_FFX, l)
            qd = (S[_ix(jd, l)], S[_ix(jd + 1, l)])
            w, dh, b2, eb, mr1 = mode_terms(
                m, q, qd, e1, e2, r, u, lane3(A, LR_WX, l), sd, ff, kq, cq
            )
            g = (m * w[0], m * w[1], m * w[2])
            _lanes_add_sym(A, LR_A00, l, g, w)
            if shared is None:
                _lanes_sub_outer(A, LR_B00, l, g, u)
                _lanes_add_sym(A, LR_C00, l, (m * u[0], m * u[1], m * u[2]), u)
            _lanes_add3(A, LR_S0, l, (m * r[0], m * r[1], m * r[2]))
            _lanes_add3(A, LR_HX, l, dh)
            Q[_ix(j, l)] = b2[0]
            Q[_ix(j + 1, l)] = b2[1]
            _lanes_add3(A, LR_R2X, l, eb)
            _lanes_add3(A, LR_R1X, l, (-mr1[0], -mr1[1], -mr1[2]))
    for l in range(l0, l1):
        omega = lane3(A, LR_WX, l)
        mr = A[_ix(LR_MR, l)]
        inv_m = 1.0 / A[_ix(LR_TOT, l)]
        s = lane3(A, LR_S0, l)
        if shared is None:
            b = lane9(A, LR_B00, l)
            c = lane6(A, LR_C00, l)
        else:
            # sum m w = S x u: B = -(S x u) u^T (+ [S]x), C = m_r I + (sum m) u u^T (adding 0.0
            # changes no bit under nsz)
            u = lane3(A, LR_UX, l)
            g = cross3(s, u)
            b = sub_outer((0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0), g, u)
            ms = A[_ix(LR_MSUM, l)]
            c = add_sym((mr, 0.0, 0.0, mr, 0.0, mr), (ms * u[0], ms * u[1], ms * u[2]), u)
        rigid = (mr, lane3(A, LR_RCX, l), lane6(A, LR_J00, l), lane3(A, LR_SGX, l), omega)
        sums = (lane3(A, LR_HX, l), lane6(A, LR_A00, l), b, s, lane3(A, LR_DQX, l), inv_m)
        loads = (lane3(A, LR_MX, l), lane3(A, LR_FX, l), lane3(A, LR_R1X, l))
        a, b, r1 = close_system(rigid, sums, loads)
        (ox, oy, oz), (sx, sy, sz), det_c, det_a = solve_coupled(a, b, c, r1, lane3(A, LR_R2X, l))
        A[_ix(LR_BADC, l)] = 1.0 if det_c <= 0.0 else 0.0
        A[_ix(LR_BADA, l)] = 1.0 if det_a <= 0.0 else 0.0
        A[_ix(LR_OX, l)] = ox
        A[_ix(LR_OY, l)] = oy
        A[_ix(LR_OZ, l)] = oz
        A[_ix(LR_PX, l)] = sx
        A[_ix(LR_PY, l)] = sy
        A[_ix(LR_PZ, l)] = sz
    _lanes_qddot(n_modes, l0, l1, M, S, Q, A)
