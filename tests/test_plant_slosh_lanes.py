"""Slosh on in lockstep: the vectorized coupled kernel (SIMD across vehicles) and the batch
drivers that run up to ``LANES`` vehicles' DOPRI stages together.

The lane kernel must give every vehicle the result it would get alone (bit for bit, whatever its
column and the number of lanes), equal the one-vehicle kernel to round-off, and leave batches
bit-identical across sizes, orderings and thread counts."""

from __future__ import annotations

from types import SimpleNamespace

import numba
import numpy as np
import pytest

from spaceplane_env.dynamics import Plant, batch, equations, integrator, lanes
from spaceplane_env.dynamics import slosh as SL
from spaceplane_env.dynamics import slosh_lanes as SLL
from spaceplane_env.dynamics.layout import A_STATUS, N_AUX, X_BETA, X_P, X_SLOSH
from spaceplane_env.mass.slosh import slosh_modes

N_MODES = 9


def _lane_problem(seed, n_lanes=SLL.LANES):
    """Random vehicles (9 modes of 3 LO2-like tanks, perturbed per lane) in the lane layout,
    with the per-vehicle arrays of slosh_coupled_rhs beside them."""
    rng = np.random.default_rng(seed)
    tank = SimpleNamespace(length=5.2, radius=2.0, density=1080.0, position=(-23.14, 0.0, 1.31))
    used = 0.3 * 1080.0 * np.pi * 4.0 * 5.2
    modes = SL.pack_modes([slosh_modes(tank, used, (15.0, 0.0, -1.0))] * 3)
    n = modes[0].size
    L = SLL.LANES
    M = np.zeros((14 * n, L))
    S = np.zeros((4 * n, L))
    A = np.zeros((SLL.N_LANE_ROWS, L))
    cases = []
    for lane in range(n_lanes):
        mm = modes[0] * rng.uniform(0.8, 1.2, n)
        mp = modes[1] + rng.normal(0.0, 0.1, (n, 3))
        md = modes[2].copy()
        mk = modes[3] * rng.uniform(0.8, 1.2, (n, 2))
        mc = modes[4] * rng.uniform(0.0, 2.0, (n, 2))
        q = rng.normal(0.0, 0.02, (n, 2))
        qd = rng.normal(0.0, 0.02, (n, 2))
        w = rng.normal(0.0, 0.05, 3)
        mo = rng.normal(0.0, 1e5, 3)
        f = np.array([2.3e6, 0.0, -1.0e5]) + rng.normal(0.0, 1e5, 3)
        mr = 1.2e5 * rng.uniform(0.9, 1.1)
        rc = np.array([-24.0, 0.0, 1.3]) + rng.normal(0.0, 0.2, 3)
        g = rng.normal(0.0, 1e4, (3, 3))
        rj = np.diag([4.0e5, 5.0e6, 5.0e6]) + 0.5 * (g + g.T)
        M[:, lane] = np.concatenate([mm, mp.ravel(), md.ravel(), mk.ravel(), mc.ravel()])
        S[: 2 * n, lane] = q.ravel()
        S[2 * n :, lane] = qd.ravel()
        A[SLL.LR_WX : SLL.LR_WZ + 1, lane] = w
        A[SLL.LR_MX : SLL.LR_MZ + 1, lane] = mo
        A[SLL.LR_FX : SLL.LR_FZ + 1, lane] = f
        A[SLL.LR_MR, lane] = mr
        A[SLL.LR_RCX : SLL.LR_RCZ + 1, lane] = rc
        A[SLL.LR_J00 : SLL.LR_J22 + 1, lane] = rj[[0, 0, 0, 1, 1, 2], [0, 1, 2, 1, 2, 2]]
        cases.append((w, mo, f, SL.RigidPart(mr, rc, rj), SL.ModeArrays(mm, mp, md, mk, mc), q, qd))
    return n, M, S, A, cases


def run_lanes(n, M, S, A, n_lanes):
    Mf, Sf, Af = M.ravel().copy(), S.ravel().copy(), A.ravel().copy()
    Qf = np.zeros(2 * n * SLL.LANES)
    SLL.slosh_rhs_lanes(n, n_lanes, Mf, Sf, Qf, Af, np.empty(SLL.lane_scratch_size(n)), False)
    A2 = Af.reshape(SLL.N_LANE_ROWS, SLL.LANES)
    return A2[SLL.LR_OX : SLL.LR_OZ + 1, :n_lanes].copy(), Qf.reshape(2 * n, SLL.LANES)[:, :n_lanes]


def test_lane_kernel_equals_the_one_vehicle_kernel_to_round_off():
    n, M, S, A, cases = _lane_problem(0)
    wd_l, qdd_l = run_lanes(n, M, S, A, SLL.LANES)
    err_w = err_q = 0.0
    for lane, c in enumerate(cases):
        wd = np.empty(3)
        qdd = np.empty((n, 2))
        SL.slosh_coupled_rhs(*c, wd, qdd)
        err_w = max(err_w, np.max(np.abs(wd_l[:, lane] - wd)) / np.max(np.abs(wd)))
        err_q = max(err_q, np.max(np.abs(qdd_l[:, lane] - qdd.ravel())) / np.max(np.abs(qdd)))
    # measured (22:39 UTC): 1.2e-14 (omega_dot) and 5.0e-16 (q_ddot), relative to the largest
    # entry
    assert err_w < 1e-13 and err_q < 1e-13, (err_w, err_q)


def test_lane_result_independent_of_column_and_lane_count():
    """The plant's bit-for-bit guarantees rest on this: the vectorized body and the remainder
    loop (lane counts that are not a multiple of the vector width) compute the same bits."""
    n, M, S, A, _ = _lane_problem(1)
    ref_w, ref_q = run_lanes(n, M, S, A, SLL.LANES)
    for nl in (1, 3, 8, 13, 31):
        w, q = run_lanes(n, M, S, A, nl)
        assert np.array_equal(w, ref_w[:, :nl]) and np.array_equal(q, ref_q[:, :nl]), nl
    perm = np.random.default_rng(2).permutation(SLL.LANES)
    w, q = run_lanes(n, M[:, perm], S[:, perm], A[:, perm], SLL.LANES)
    assert np.array_equal(w, ref_w[:, perm]) and np.array_equal(q, ref_q[:, perm])


def test_lane_kernel_flags_a_singular_mass_matrix_and_lets_nan_through():
    n, M, S, A, _ = _lane_problem(3, n_lanes=8)
    A[SLL.LR_MR, 1] = 0.0  # C = sum m u u^T has rank <= 3 only with the rigid mass
    M[:n, 1] = 0.0
    S[0, 2] = np.nan
    Af = A.ravel().copy()
    Q, T = np.zeros(2 * n * SLL.LANES), np.empty(SLL.lane_scratch_size(n))
    SLL.slosh_rhs_lanes(n, 8, M.ravel().copy(), S.ravel().copy(), Q, Af, T, False)
    A2 = Af.reshape(SLL.N_LANE_ROWS, SLL.LANES)
    assert A2[SLL.LR_BADC, 1] == 1.0
    ok = [0, 2, 3, 4, 5, 6, 7]
    assert np.all(A2[SLL.LR_BADC, ok] == 0.0) and np.all(A2[SLL.LR_BADA, ok] == 0.0)
    assert np.all(np.isnan(A2[SLL.LR_OX : SLL.LR_OZ + 1, 2]))
    assert np.all(np.isfinite(A2[SLL.LR_OX : SLL.LR_OZ + 1, [0, 3, 4, 5, 6, 7]]))
    # fewer lanes than the vector path takes: the one-lane path raises as slosh_coupled_rhs does
    with pytest.raises(ValueError, match="singular"):
        SLL.slosh_rhs_lanes(n, 4, M.ravel().copy(), S.ravel().copy(), Q, A.ravel().copy(), T, False)


@pytest.fixture(scope="module")
def sp():
    return Plant.from_config(15.0, slosh=True)


def _batch(plant, n, seed):
    rng = np.random.default_rng(seed)
    X = np.tile(plant.initial_state(), (n, 1))
    X[:, X_P] += rng.normal(0.0, 0.01, n)
    X[:, X_BETA] += rng.normal(0.0, 0.005, n)
    X[:, X_SLOSH : X_SLOSH + 2 * N_MODES] += rng.normal(0.0, 0.01, (n, 2 * N_MODES))
    U = np.tile(plant.trim().u, (n, 1))
    U[:, :6] += rng.normal(0.0, 0.005, (n, 6))
    return X, U


def _steps(plant, X, U, k, **kw):
    for _ in range(k):
        X, aux = plant.step_batch(X, U, **kw)
    return X, aux


def test_slosh_batches_bit_identical_across_sizes_orders_and_threads(sp):
    n = 70  # two full lane groups and a remainder of 6
    X, U = _batch(sp, n, 0)
    Xs, As = _steps(sp, X, U, 5, parallel=False)
    old = numba.get_num_threads()
    try:
        numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
        Xt, At = _steps(sp, X, U, 5, parallel=True)
    finally:
        numba.set_num_threads(old)
    assert np.array_equal(Xs, Xt) and np.array_equal(As, At)
    perm = np.random.default_rng(1).permutation(n)
    Xp, Ap = _steps(sp, X[perm], U[perm], 5, parallel=False)
    assert np.array_equal(Xp, Xs[perm]) and np.array_equal(Ap, As[perm])
    for rows in ([0, 1], [33, 5, 69], list(range(9))):
        xb, ab = _steps(sp, X[rows], U[rows], 5)
        assert np.array_equal(xb, Xs[rows]) and np.array_equal(ab, As[rows])


def test_single_vehicle_equals_its_row_of_a_batch_to_round_off(sp):
    """A batch of one, Plant.step and rollout take the one-vehicle path (same bits as each
    other); a batch row the lockstep path."""
    n = 4
    X, U = _batch(sp, n, 6)
    Xs, _ = _steps(sp, X, U, 5, parallel=False)
    for b in range(n):
        x1, _ = _steps(sp, X[b : b + 1], U[b : b + 1], 5)
        x = X[b]
        for _ in range(5):
            x = sp.step(x, U[b])
        XS, _ = sp.rollout(X[b], np.tile(U[b], (5, 1)))
        assert np.array_equal(x1[0], x) and np.array_equal(XS[-1], x)
        # measured (23:13 UTC): 9.7e-17 at most
        assert np.max(np.abs(x - Xs[b])) < 1e-12


@pytest.mark.parametrize("mass_update", ["stage", "substep", "step"])
def test_lockstep_equals_one_vehicle_at_a_time_to_round_off(mass_update):
    """The lockstep path against _advance_one (rhs with slosh_rhs_flat, the arithmetic before
    the lanes), 25 control steps (1 s) of open-loop flight from perturbed states."""
    plant = Plant.from_config(15.0, slosh=True, mass_update=mass_update)
    n = 12
    X, U = _batch(plant, n, 4)
    nx = plant.n_x
    AT, MT = plant._tables(1)
    Kw, H, D, W = (
        np.zeros((7, nx)),
        np.zeros(equations.N_HELD),
        np.zeros(equations.N_DIAG),
        equations.slosh_buffer(nx),
    )
    Xl = X.copy()
    Xo = X.copy()
    aux = np.empty(N_AUX)
    err = 0.0
    for _ in range(25):
        Xl, _ = plant.step_batch(Xl, U, parallel=False)
        for b in range(n):
            xo = np.empty(nx)
            integrator._advance_one(Xo[b], U[b], plant.params, AT[0], MT[0], xo, aux, Kw, H, D, W)
            assert aux[A_STATUS] == 0
            Xo[b] = xo
        scale = np.maximum(np.abs(Xo), 1e-3)
        err = max(err, float(np.max(np.abs(Xl - Xo) / scale)))
    # measured (22:39 UTC): 1.0e-13 at most (entries below 1e-3 compared absolutely; the
    # largest absolute difference 4.4e-16)
    assert err < 1e-9, err


def test_frozen_vehicle_in_a_lane_group_leaves_the_others_unchanged(sp):
    n = 9
    X, U = _batch(sp, n, 5)
    ref, aref = _steps(sp, X, U, 3, parallel=False)
    Xb = X.copy()
    Xb[4, X_P] = np.nan
    out, aux = _steps(sp, Xb, U, 3, parallel=False)
    keep = np.arange(n) != 4
    assert np.array_equal(out[keep], ref[keep]) and np.array_equal(aux[keep], aref[keep])
    assert aux[4, A_STATUS] != 0
    assert np.array_equal(out[4], Xb[4], equal_nan=True)  # frozen, not overwritten


def _run_lanes_shared(n, M, S, A, n_lanes):
    Mf, Sf, Af = M.ravel().copy(), S.ravel().copy(), A.ravel().copy()
    Qf = np.zeros(2 * n * SLL.LANES)
    SLL.lane_shared_sums(n, n_lanes, Mf, Af)
    SLL.slosh_rhs_lanes(n, n_lanes, Mf, Sf, Qf, Af, np.empty(SLL.lane_scratch_size(n)), True)
    A2 = Af.reshape(SLL.N_LANE_ROWS, SLL.LANES)
    return A2[SLL.LR_OX : SLL.LR_OZ + 1, :n_lanes].copy(), Qf.reshape(2 * n, SLL.LANES)[:, :n_lanes]


def test_shared_plane_kernel_equals_the_general_one_to_round_off():
    """Every mode of the test vehicles moves in the same two directions (one settled-liquid
    plane): the shared-plane kernel's 18 sums give what the general kernel's 33 give."""
    n, M, S, A, _ = _lane_problem(7)
    for lane in range(SLL.LANES):
        assert SLL.modes_share_plane(n, M[4 * n : 10 * n, lane].copy())
    ref_w, ref_q = run_lanes(n, M, S, A, SLL.LANES)
    w, q = _run_lanes_shared(n, M, S, A, SLL.LANES)
    err_w = np.max(np.abs(w - ref_w)) / np.max(np.abs(ref_w))
    err_q = np.max(np.abs(q - ref_q)) / np.max(np.abs(ref_q))
    # measured (05:20 UTC): 1.3e-15 and 2.4e-16 relative to the largest entry
    assert err_w < 1e-13 and err_q < 1e-13, (err_w, err_q)


def test_shared_plane_kernel_independent_of_column_and_lane_count():
    n, M, S, A, _ = _lane_problem(8)
    ref_w, ref_q = _run_lanes_shared(n, M, S, A, SLL.LANES)
    for nl in (1, 3, 8, 13, 31):
        w, q = _run_lanes_shared(n, M, S, A, nl)
        assert np.array_equal(w, ref_w[:, :nl]) and np.array_equal(q, ref_q[:, :nl]), nl
    perm = np.random.default_rng(9).permutation(SLL.LANES)
    w, q = _run_lanes_shared(n, M[:, perm], S[:, perm], A[:, perm], SLL.LANES)
    assert np.array_equal(w, ref_w[:, perm]) and np.array_equal(q, ref_q[:, perm])


def test_modes_share_plane_needs_every_direction_bit_for_bit():
    n, M, _, _, _ = _lane_problem(10, n_lanes=1)
    d = M[4 * n : 10 * n, 0].copy()
    assert SLL.modes_share_plane(n, d)
    d[6 * 5 + 4] = np.nextafter(d[6 * 5 + 4], 2.0)  # mode 5's e2_y, one ulp
    assert not SLL.modes_share_plane(n, d)
    assert SLL.modes_share_plane(1, d[:6])


def _tilted_mass_table(plant, angle):
    """The plant's mass-table row with modes 3-5 (the second tank) turned by ``angle`` [rad]
    about body x: their directions no longer match the others (the general kernel's case)."""
    MT = plant._MT1.copy()
    nm = equations.slosh_n_modes(plant.n_x)
    o = 2 + int(MT[0, 0]) + int(MT[0, 1]) + 1 + 4 * nm
    c, s = np.cos(angle), np.sin(angle)
    R = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    for k in (3, 4, 5):
        d = MT[0, o + 6 * k : o + 6 * k + 6].reshape(2, 3)
        MT[0, o + 6 * k : o + 6 * k + 6] = (d @ R.T).ravel()
    return MT


def test_batches_mixing_shared_and_tilted_slosh_planes(sp):
    """Vehicles whose modes share a plane take the shared-plane kernel, the others the general
    one, each in its own lockstep groups: every row's result is independent of the batch (bit
    for bit) and equals the one-vehicle path to round-off."""
    MT = np.concatenate([sp._MT1, _tilted_mass_table(sp, 0.3)])
    nm = equations.slosh_n_modes(sp.n_x)
    assert lanes._mt_shares_plane(MT, 0, nm) and not lanes._mt_shares_plane(MT, 1, nm)
    n = 45
    X, U = _batch(sp, n, 11)
    IDX = (np.arange(n) % 3 == 0).astype(np.int64)  # every third vehicle tilted
    P = sp.batch_params(n)
    AT = sp._tables(n)[0]

    def run(rows, k=4):
        Xr = X[rows].copy()
        XO, AUX = np.empty_like(Xr), np.empty((len(rows), N_AUX))
        for _ in range(k):
            batch.step_batch_indexed_serial(Xr, U[rows], P[rows], AT[rows], MT, IDX[rows], XO, AUX)
            Xr = XO.copy()
        return Xr, AUX

    ref, aref = run(np.arange(n))
    assert np.all(aref[:, A_STATUS] == 0)
    perm = np.random.default_rng(12).permutation(n)
    Xp, Ap = run(perm)
    assert np.array_equal(Xp, ref[perm]) and np.array_equal(Ap, aref[perm])
    for rows in ([0, 1], [3, 6, 9, 1], list(range(20, 45))):
        xb, ab = run(np.array(rows))
        assert np.array_equal(xb, ref[rows]) and np.array_equal(ab, aref[rows])
    nx = sp.n_x
    Kw, H, D, W = (
        np.zeros((7, nx)),
        np.zeros(equations.N_HELD),
        np.zeros(equations.N_DIAG),
        equations.slosh_buffer(nx),
    )
    aux = np.empty(N_AUX)
    for b in (0, 1, 2, 3):
        x = X[b].copy()
        for _ in range(4):
            xo = np.empty(nx)
            integrator._advance_one(x, U[b], P[b], AT[b], MT[IDX[b]], xo, aux, Kw, H, D, W)
            x = xo
        scale = np.maximum(np.abs(x), 1e-3)
        # measured (05:20 UTC): 3e-14 at most
        assert np.max(np.abs(x - ref[b]) / scale) < 1e-9
