"""The plant with slosh states on: wiring of the slosh package's coupled kernel into the plant."""

import numpy as np
import pytest

from spaceplane_env.dynamics import Plant, equations
from spaceplane_env.dynamics import params as fault
from spaceplane_env.dynamics.layout import N_RIGID, P_AERO_ON, X_P, X_R, X_SLOSH
from spaceplane_env.dynamics.slosh import ModeArrays, RigidPart, rigid_part, slosh_angular_momentum


@pytest.fixture(scope="module")
def splant():
    return Plant.from_config(15.0, slosh=True)


def _h_system(plant, x):
    S = equations.slosh_workspace(plant.mass_table, plant.n_x)
    mm, mp, md = S[0], S[1], S[2]
    n = mm.size
    u = np.zeros(7)
    rc = np.zeros(3)
    rj = np.zeros((3, 3))
    mr = rigid_part(plant.mass(x), plant.com_b(x, u), plant.inertia_b(x, u), mm, mp, rc, rj)
    q = x[X_SLOSH : X_SLOSH + 2 * n].reshape(n, 2).copy()
    qd = x[X_SLOSH + 2 * n : X_SLOSH + 4 * n].reshape(n, 2).copy()
    h = np.zeros(3)
    slosh_angular_momentum(
        x[X_P : X_R + 1].copy(), RigidPart(mr, rc, rj), ModeArrays(mm, mp, md, None, None), q, qd, h
    )
    return h


def test_slosh_state_layout(splant):
    n = (splant.n_x - N_RIGID) // 4
    assert n == 9  # three tanks, three modes each
    assert splant.x_design.size == splant.n_x
    S = equations.slosh_workspace(splant.mass_table, splant.n_x)
    assert S[0].size == n and np.all(S[0] > 0) and np.all(S[3] > 0)


def test_slosh_free_motion_conserves_angular_momentum(splant):
    """No aero, no thrust: the vehicle with sloshing liquid keeps |H| about its COM."""
    P = splant.params.copy()
    P[P_AERO_ON] = 0.0
    for e in (1, 2, 3):
        fault.set_thrust_scale(P, e, 0.0)
    x0 = splant.x_design.copy()
    x0[X_P : X_R + 1] = (0.02, -0.01, 0.015)
    n = (splant.n_x - N_RIGID) // 4
    rng = np.random.default_rng(0)
    x0[X_SLOSH : X_SLOSH + 2 * n] = rng.normal(0.0, 0.02, 2 * n)
    XS, AUX = splant.rollout(x0, np.zeros((500, 7)), params=P)  # 20 s
    assert np.all(AUX[:, 0] == 0)
    saved = splant.params
    splant.params = P
    try:
        h0 = np.linalg.norm(_h_system(splant, XS[0]))
        h1 = np.linalg.norm(_h_system(splant, XS[-1]))
    finally:
        splant.params = saved
    assert abs(h1 / h0 - 1.0) < 1e-9
    # the liquid really moves
    assert (
        np.max(np.abs(XS[:, X_SLOSH : X_SLOSH + 2 * n] - XS[0, X_SLOSH : X_SLOSH + 2 * n])) > 1e-3
    )


def test_slosh_trimmed_run_stays_bounded(splant):
    tr = splant.trim()
    XS, AUX = splant.rollout(tr.x, np.tile(tr.u, (250, 1)))  # 10 s
    assert np.all(AUX[:, 0] == 0) and np.all(np.isfinite(XS))
    n = (splant.n_x - N_RIGID) // 4
    assert np.max(np.abs(XS[:, X_SLOSH : X_SLOSH + 2 * n])) < 0.1
    rigid = Plant.from_config(15.0)
    XR, _ = rigid.rollout(rigid.initial_state(), np.tile(tr.u, (250, 1)))
    assert np.max(np.abs(XS[:, :3] - XR[:, :3])) < 1e-2


def test_kernel_rigid_part_equals_slosh_rigid_part_bit_for_bit(splant):
    """The plant's flat, allocation-free rigid part (once per mass update) is the slosh
    package's rigid_part statement for statement: the same bits for random mass properties."""
    n = equations.slosh_n_modes(splant.n_x)
    rng = np.random.default_rng(3)
    o = 14 * n
    for _ in range(20):
        W = equations.slosh_buffer(splant.n_x)
        equations.slosh_load(splant.mass_table, W, n)
        H = np.zeros(equations.N_HELD)
        com = rng.normal(0.0, 1.0, 3)
        J = rng.normal(0.0, 1e5, (3, 3))
        J = J @ J.T + 1e7 * np.eye(3)
        H[equations.H_COM : equations.H_COM + 3] = com
        H[equations.H_J : equations.H_J + 9] = J.ravel()
        mass = 8e4 + rng.uniform(0.0, 1e4)
        equations._slosh_rigid_part(mass, H, W, n)
        rc, rj = np.empty(3), np.empty((3, 3))
        mm, mp = W[:n].copy(), W[n : 4 * n].reshape(n, 3).copy()
        mr = rigid_part(mass, com, J, mm, mp, rc, rj)
        assert mr == H[equations.H_RIGID_MASS]
        assert np.array_equal(W[o : o + 3], rc) and np.array_equal(W[o + 3 : o + 12], rj.ravel())
    H[equations.H_COM : equations.H_COM + 3] = 0.0
    with pytest.raises(ValueError, match="slosh masses must be smaller"):
        equations._slosh_rigid_part(float(np.sum(W[:n])), H, W, n)
