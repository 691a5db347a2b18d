"""Compiled plant kernel: rotational EOM, kinematics, moments, actuators and the DOPRI5 step.

All functions are numba ``@njit(cache=True)`` and touch only flat float64 arrays whose layouts are
named in :mod:`spaceplane_env.dynamics.layout`. The per-vehicle inputs are

- ``x``  state (n_x,), ``u`` control (7,),
- ``P``  parameter row (N_PARAM,),
- ``AT`` aero table (n_alpha_max, AT_COLS): alpha knots, values and slopes of a cubic Hermite
  (PCHIP) interpolant of each coefficient at the vehicle's design Mach number,
- ``MT`` mass-model table row (flat): ``[n_params, n_table, mass params, mass table, slosh
  block]`` (see :func:`update_mass_properties` and :func:`slosh_workspace`).

Equations (thesis numbering):

- Euler equations with the full inertia tensor (5.14, 5.17): omega_dot = J^-1 (M - omega x J omega).
- Single-point kinematics of the aerodynamic angles (5.22): the trajectory frame (velocity
  vector) does not rotate at a fixed design point, so the angle rates follow from the body rates
  alone; singular at beta = +-90 deg (flagged through ``aux[A_STATUS]``).
- Aerodynamic moment about the current COM (5.2-5.7): body-axis moment coefficients about the
  moment reference point plus (r_mrp - r_com) x F_aero (the physical lever arm from the COM to the
  point where the force acts).
- Thrust of each engine along its gimbal direction with exact trigonometry (5.8):
  F = T (cos psi cos eps, sin psi cos eps, -sin eps); moment (r_engine - r_com) x F (5.12-5.13).
- Roll thrusters: a torque about X_B, saturated at the RCS limit. Gravity acts at the COM: no
  moment.
- Slosh on (``P[P_SLOSH_ON]``): the slosh package's coupled rigid-body + spring-mass kernel
  replaces the Euler equations; the slosh states follow the 15 rigid-body entries.

Integration: fixed-step Dormand-Prince 5(4) (the 5th-order solution; the embedded error estimate
is not needed at a fixed step, so 6 RHS evaluations per substep), ``P[P_NSUB]`` substeps of
``P[P_DT]`` seconds per control step with the command held (zero-order hold); the actuator model
(lag, rate limit, saturation, stuck gimbal) advances once per substep and the gimbal angle is held
over the substep.
"""

import math
import os

import numba
import numpy as np
from numba import carray, njit, prange, types
from numba.core import cgutils
from numba.core.errors import TypingError
from numba.extending import intrinsic

from spaceplane_env.aero.kernel import hermite_basis, kernel_coefficients, knot_interval
from spaceplane_env.mass.tables import vehicle_mass_properties

from .layout import (
    A_AERO_OOR,
    A_COM,
    A_FSPEC,
    A_INCL,
    A_MASS,
    A_MOMENT,
    A_OMEGA_DOT,
    A_STATUS,
    E_EPS0,
    E_EPS_MAX,
    E_FLUCT_AMP,
    E_FLUCT_OMEGA,
    E_FLUCT_PHASE,
    E_MDOT,
    E_POS,
    E_PSI0,
    E_SCALE,
    E_STUCK,
    E_STUCK_EPS,
    E_THRUST,
    ENG_STRIDE,
    N_AERO_COEF,
    N_ENGINES,
    N_RIGID,
    P_AERO_ON,
    P_BETA_LIMIT,
    P_BREF,
    P_COM,
    P_CREF,
    P_DT,
    P_ENG,
    P_INCL_MODE,
    P_J,
    P_LAG_GAIN,
    P_MASS_FULL,
    P_MASS_MODE,
    P_MASS_UPDATE,
    P_MDIST,
    P_MRP,
    P_N_ALPHA,
    P_NSUB,
    P_OF,
    P_QBAR,
    P_RATE_LIMIT,
    P_RCS_MAX,
    P_SLOSH_ON,
    P_SREF,
    P_USED_FUEL_MAX,
    P_USED_OX_MAX,
    STATUS_BETA_SINGULAR,
    STATUS_NONFINITE,
    STATUS_OK,
    U_RCS_X,
    X_ALPHA,
    X_BETA,
    X_GIMBAL,
    X_P,
    X_Q,
    X_R,
    X_SIGMA,
    X_SLOSH,
    X_TIME,
    X_USED_FUEL,
    X_USED_OX,
)
from .slosh import (
    _FAST_LANES,
    LANES,
    LANES_VECTOR_MIN,
    LR_BADA,
    LR_BADC,
    LR_FX,
    LR_FY,
    LR_FZ,
    LR_J00,
    LR_J01,
    LR_J02,
    LR_J11,
    LR_J12,
    LR_J22,
    LR_MR,
    LR_MX,
    LR_MY,
    LR_MZ,
    LR_OX,
    LR_OY,
    LR_OZ,
    LR_RCX,
    LR_RCY,
    LR_RCZ,
    LR_WX,
    LR_WY,
    LR_WZ,
    N_LANE_ROWS,
    _ix,
    lane_scratch_size,
    lane_shared_sums,
    modes_share_plane,
    slosh_rhs_flat,
    slosh_rhs_lanes,
    slosh_rhs_lanes_shared,
)

# Threading layer of the parallel batch drivers, chosen before any parallel launch unless the user
# picked one (NUMBA_THREADING_LAYER or numba.config); it applies to the whole process's numba
# code and does not support nested parallel launches. workqueue sleeps between launches: it
# neither collapses under load (OpenMP's default spin-wait does, on a loaded machine) nor breaks
# fork(). OpenMP with OMP_WAIT_POLICY=PASSIVE sleeps too and launches faster on an idle machine,
# but GNU OpenMP is not fork-safe: a process that forks after a parallel launch
# (multiprocessing's default on Linux, the campaign's worker pool) aborts its children ("fork()
# called from a process already using GNU OpenMP"). Set both variables before starting Python
# to opt in where nothing forks; docs/history.md has the measured launch costs.
if "NUMBA_THREADING_LAYER" not in os.environ and numba.config.THREADING_LAYER == "default":
    numba.config.THREADING_LAYER = "workqueue"

# Fast-math flags that keep IEEE NaN / inf semantics (the status checks rely on them).
_FAST = {"contract", "arcp", "nsz", "reassoc", "afn"}

# Held quantities (workspace row H): mass properties and engine thrust directions.
H_COM = 0  # 3
H_JINV = 3  # 9, row-major
H_J = 12  # 9, row-major
H_INCL = 21
H_DIR = 22  # 3 per engine: unit thrust direction, body frame
H_MOUT = H_DIR + 3 * N_ENGINES  # 10: scratch output of the mass-model evaluator
H_FT = H_MOUT + 10  # 3: total thrust force, body frame [N]
H_MT0 = H_FT + 3  # 3: sum of r_engine x F_engine about the body origin [N m]
H_MDOT = H_MT0 + 3  # total mass flow [kg/s]
H_FLUCT = H_MDOT + 1  # 1.0 when some engine's thrust fluctuates (recompute at every stage)
H_RIGID_MASS = H_FLUCT + 1  # slosh on: mass of the vehicle without the slosh masses [kg]
H_TRIG = H_RIGID_MASS + 1  # 6: alpha0, sin, cos, beta0, sin, cos at the substep's start
# 6: slosh on, deferred (the lockstep path): moment about the COM and force [N m, N, body]
H_LOADS = H_TRIG + 6
N_HELD = H_LOADS + 6

# Diagnostics row D written by every RHS evaluation.
D_FSPEC = 0  # 3 specific force [m/s^2]
D_MOMENT = 3  # 3 total moment about the COM [N m]
D_MASS = 6
D_OOR = 7
D_F_AERO = 8  # 3 aero force, body frame [N]
D_M_AERO = 11  # 3 aero moment about the COM [N m]
D_F_THRUST = 14  # 3 total thrust force [N]
D_M_THRUST = 17  # 3 thrust moment about the COM [N m]
D_M_RCS = 20  # roll-thruster torque about X_B [N m]
N_DIAG = 21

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


@intrinsic
def _row_ptr(typingctx, arr, i):
    """Pointer to ``arr[i, 0, ...]`` of a C-contiguous array (no reference count taken)."""
    if not isinstance(arr, types.Array) or arr.layout != "C" or arr.ndim < 2:
        raise TypingError("plant kernel batch arrays must be C-contiguous, 2-D or more")

    def codegen(context, builder, sig, args):
        ary = context.make_array(sig.args[0])(context, builder, args[0])
        idx = context.cast(builder, args[1], sig.args[1], types.intp)
        shape = cgutils.unpack_tuple(builder, ary.shape)
        stride = shape[1]
        for k in range(2, len(shape)):
            stride = builder.mul(stride, shape[k])
        return builder.gep(ary.data, [builder.mul(idx, stride)])

    return types.CPointer(arr.dtype)(arr, i), codegen


@intrinsic
def _at_ptr(typingctx, arr, off):
    """Pointer to element ``off`` of a C-contiguous 1-D array (no reference count taken)."""
    if not isinstance(arr, types.Array) or arr.layout != "C" or arr.ndim != 1:
        raise TypingError("_at_ptr needs a C-contiguous 1-D array")

    def codegen(context, builder, sig, args):
        ary = context.make_array(sig.args[0])(context, builder, args[0])
        idx = context.cast(builder, args[1], sig.args[1], types.intp)
        return builder.gep(ary.data, [idx])

    return types.CPointer(arr.dtype)(arr, off), codegen


# Rows of the batch arrays as arrays without a memory-info owner. numba reference-counts every
# array view it makes (an atomic increment and decrement); per vehicle and step the seven row
# views of shared batch arrays cost more than a tenth of the step on one thread and, on the
# shared cache lines, far more with two. The parents outlive these rows (the caller holds them).
@njit(cache=True, inline="always")
def _row1(A, i):
    return carray(_row_ptr(A, i), A.shape[1])


@njit(cache=True, inline="always")
def _row2(A, i):
    return carray(_row_ptr(A, i), (A.shape[1], A.shape[2]))


# Angle-addition sine and cosine near a base angle whose sine and cosine are known. Within a
# 0.01 s substep alpha and beta move by |d| << 0.05 rad, where the Taylor series below (to d^9)
# is exact to far below one ulp; the result differs from libm by ~1 ulp. It replaces 20 of the
# 24 sincos calls per control step (a fifth of the rigid kernel's time); larger |d|, and a base
# that is not finite, fall back to libm.
TRIG_MAX_D = 0.05


@njit(cache=True, fastmath=_FAST, inline="always")
def _sincos_near(a, a0, s0, c0):
    if abs(a - a0) < TRIG_MAX_D:
        return _taylor_near(a, a0, s0, c0)
    return math.sin(a), math.cos(a)


@njit(cache=True, inline="always")
def _taylor_near(a, a0, s0, c0):
    """The series branch of :func:`_sincos_near` (the lane passes select libm's values where
    |a - a0| >= TRIG_MAX_D themselves); inlined, it takes its caller's fast-math flags."""
    d = a - a0
    d2 = d * d
    sd = d * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0 * (1.0 - d2 / 42.0 * (1.0 - d2 / 72.0))))
    cd = 1.0 - d2 / 2.0 * (1.0 - d2 / 12.0 * (1.0 - d2 / 30.0 * (1.0 - d2 / 56.0)))
    return s0 * cd + c0 * sd, c0 * cd - s0 * sd


@njit(cache=True, inline="always")
def _aero_body_force(f1, f2, f3, sa, ca, sb, cb):
    """F_B = C_A,B^T F_A (eqs. 5.5, B.1) of the aerodynamic-frame force (f1, f2, f3)."""
    return (
        cb * ca * f1 - sb * ca * f2 - sa * f3,
        sb * f1 + cb * f2,
        cb * sa * f1 - sb * sa * f2 + ca * f3,
    )


@njit(cache=True, inline="always")
def _angle_rates(sa, ca, sb, cb, p, q, r):
    """alpha_dot, beta_dot, sigma_dot of the single-point kinematics (5.22)."""
    cpr = ca * p + sa * r
    return q - sb / cb * cpr, sa * p - ca * r, -cpr / cb


@njit(cache=True, inline="always")
def _trig_base(x, H):
    """Base angles of :func:`_sincos_near` at state ``x`` into ``H[H_TRIG:]``."""
    a = x[X_ALPHA]
    b = x[X_BETA]
    H[H_TRIG] = a
    H[H_TRIG + 1] = math.sin(a)
    H[H_TRIG + 2] = math.cos(a)
    H[H_TRIG + 3] = b
    H[H_TRIG + 4] = math.sin(b)
    H[H_TRIG + 5] = math.cos(b)


@njit(cache=True)
def invert_inertia(J, Jinv):
    """Inverse of the symmetric 3x3 inertia tensor ``J`` (row-major, 9) into ``Jinv`` (5.18)."""
    a, b, c = J[0], J[1], J[2]
    d, e, f = J[4], J[5], J[8]
    # cofactors of the symmetric matrix [[a b c] [b d e] [c e f]]
    c00 = d * f - e * e
    c01 = c * e - b * f
    c02 = b * e - c * d
    c11 = a * f - c * c
    c12 = b * c - a * e
    c22 = a * d - b * b
    det = a * c00 + b * c01 + c * c02
    inv = 1.0 / det
    Jinv[0] = c00 * inv
    Jinv[1] = c01 * inv
    Jinv[2] = c02 * inv
    Jinv[3] = c01 * inv
    Jinv[4] = c11 * inv
    Jinv[5] = c12 * inv
    Jinv[6] = c02 * inv
    Jinv[7] = c12 * inv
    Jinv[8] = c22 * inv


@njit(cache=True)
def update_mass_properties(x, P, MT, fx, fy, fz, H):
    """COM, inertia tensor and its inverse for the current propellant state into ``H``.

    Mass mode 0: constant COM and inertia from the parameter row (tests, simple studies).
    Mass mode 1: the mass model's compiled table evaluator; ``MT`` is
    ``[n_params, n_table, params..., table..., slosh block]`` (:class:`~spaceplane_env.mass.
    MassTables` arrays; the slosh block is described at :func:`slosh_workspace`).
    The liquid's free-surface inclination comes from the specific force (fx, fy, fz) [m/s^2]
    (``atan2(f_x, -f_z)``, clipped to +-pi/2; kept from the last evaluation when the X-Z
    component vanishes) or, in inclination mode 1, equals alpha (thesis 5.6).
    """
    if P[P_INCL_MODE] == 1.0:
        incl = x[X_ALPHA]
    elif fx * fx + fz * fz > 1.0e-24:
        incl = math.atan2(fx, -fz)
    else:
        incl = H[H_INCL]
    half_pi = 0.5 * math.pi
    if incl > half_pi:
        incl = half_pi
    elif incl < -half_pi:
        incl = -half_pi
    H[H_INCL] = incl
    if P[P_MASS_MODE] == 1.0:
        npar = int(MT[0])
        ntab = int(MT[1])
        out = H[H_MOUT : H_MOUT + 10]
        vehicle_mass_properties(
            x[X_USED_OX],
            x[X_USED_FUEL],
            incl,
            MT[2 : 2 + npar],
            MT[2 + npar : 2 + npar + ntab],
            out,
        )
        H[H_COM] = out[1]
        H[H_COM + 1] = out[2]
        H[H_COM + 2] = out[3]
        jxx = out[4]
        jyy = out[5]
        jzz = out[6]
        jxy = out[7]
        jxz = out[8]
        jyz = out[9]
    else:
        H[H_COM] = P[P_COM]
        H[H_COM + 1] = P[P_COM + 1]
        H[H_COM + 2] = P[P_COM + 2]
        jxx = P[P_J]
        jyy = P[P_J + 1]
        jzz = P[P_J + 2]
        jxy = P[P_J + 3]
        jxz = P[P_J + 4]
        jyz = P[P_J + 5]
    H[H_J + 0] = jxx
    H[H_J + 1] = jxy
    H[H_J + 2] = jxz
    H[H_J + 3] = jxy
    H[H_J + 4] = jyy
    H[H_J + 5] = jyz
    H[H_J + 6] = jxz
    H[H_J + 7] = jyz
    H[H_J + 8] = jzz
    invert_inertia(H[H_J : H_J + 9], H[H_JINV : H_JINV + 9])


@njit(cache=True)
def engine_directions(x, P, H):
    """Unit thrust direction of each engine (eq. 5.8) from its gimbal zero plus gimbal angle;
    flags in ``H[H_FLUCT]`` whether any engine's thrust fluctuates (time-dependent thrust)."""
    fl = 0.0
    for i in range(N_ENGINES):
        e = P_ENG + i * ENG_STRIDE
        eps = P[e + E_EPS0] + x[X_GIMBAL + 2 * i]
        psi = P[e + E_PSI0] + x[X_GIMBAL + 2 * i + 1]
        ce = math.cos(eps)
        H[H_DIR + 3 * i] = math.cos(psi) * ce
        H[H_DIR + 3 * i + 1] = math.sin(psi) * ce
        H[H_DIR + 3 * i + 2] = -math.sin(eps)
        if P[e + E_FLUCT_OMEGA] != 0.0 and P[e + E_FLUCT_AMP] != 0.0:
            fl = 1.0
    H[H_FLUCT] = fl


@njit(cache=True)
def engine_forces(x, P, H):
    """Total thrust force F_T, its moment about the body origin sum(r_i x F_i) and the total mass
    flow at time x[X_TIME] into H (the moment about the COM is then M0 - r_com x F_T)."""
    t = x[X_TIME]
    fx = 0.0
    fy = 0.0
    fz = 0.0
    mx = 0.0
    my = 0.0
    mz = 0.0
    mdot = 0.0
    starved = x[X_USED_OX] >= P[P_USED_OX_MAX] or x[X_USED_FUEL] >= P[P_USED_FUEL_MAX]
    if not starved:
        for i in range(N_ENGINES):
            e = P_ENG + i * ENG_STRIDE
            k = P[e + E_SCALE]
            w = P[e + E_FLUCT_OMEGA]
            if w != 0.0:
                k *= 1.0 + P[e + E_FLUCT_AMP] * math.sin(w * t + P[e + E_FLUCT_PHASE])
            tn = P[e + E_THRUST] * k
            gx = tn * H[H_DIR + 3 * i]
            gy = tn * H[H_DIR + 3 * i + 1]
            gz = tn * H[H_DIR + 3 * i + 2]
            rx = P[e + E_POS]
            ry = P[e + E_POS + 1]
            rz = P[e + E_POS + 2]
            fx += gx
            fy += gy
            fz += gz
            mx += ry * gz - rz * gy
            my += rz * gx - rx * gz
            mz += rx * gy - ry * gx
            mdot += P[e + E_MDOT] * k
    H[H_FT] = fx
    H[H_FT + 1] = fy
    H[H_FT + 2] = fz
    H[H_MT0] = mx
    H[H_MT0 + 1] = my
    H[H_MT0 + 2] = mz
    H[H_MDOT] = mdot


# The slosh workspace is one flat float64 buffer W (one array through the hot loop: a tuple of
# 21 arrays passed down every RHS call cost the rigid kernel ~half its time in numba's atomic
# reference counting): the modes (14 n, the mass table's slosh block, :func:`slosh_load`), the
# rigid part's COM (3) and inertia (9) that the coupled kernel reads at 14 n, then scratch for
# the vehicle's COM (3) and inertia (9). Views of it are made only where slosh is on.
_SLOSH_EXTRA = 24


@njit(cache=True)
def slosh_n_modes(n_x):
    """Number of slosh modes of a state of ``n_x`` entries (0: slosh off)."""
    n = (n_x - N_RIGID) // 4
    return n if n > 0 else 0


@njit(cache=True)
def slosh_buffer_size(n_x):
    """Length of the flat slosh workspace for a state of ``n_x`` entries."""
    return 14 * slosh_n_modes(n_x) + _SLOSH_EXTRA


@njit(cache=True)
def slosh_buffer(n_x):
    """Zeroed flat slosh workspace W for a state of ``n_x`` entries (fill with
    :func:`slosh_load`); reused across vehicles and steps."""
    return np.zeros(slosh_buffer_size(n_x))


@njit(cache=True)
def slosh_views(W, n):
    """Views of buffer ``W`` for ``n`` modes: mode mass (n,), position (n, 3), directions
    (n, 2, 3), stiffness (n, 2), damping (n, 2) (body frame, SI), the rigid part's COM (3,) and
    inertia (3, 3), and the vehicle COM (3,) and inertia (3, 3) scratch."""
    mm = W[0:n]
    mp = W[n : 4 * n].reshape((n, 3))
    md = W[4 * n : 10 * n].reshape((n, 2, 3))
    mk = W[10 * n : 12 * n].reshape((n, 2))
    mc = W[12 * n : 14 * n].reshape((n, 2))
    o = 14 * n
    rc = W[o : o + 3]
    rj = W[o + 3 : o + 12].reshape((3, 3))
    com = W[o + 12 : o + 15]
    jt = W[o + 15 : o + 24].reshape((3, 3))
    return (mm, mp, md, mk, mc, rc, rj, com, jt)


@njit(cache=True)
def slosh_load(MT, W, n):
    """Copies the slosh block of the mass-table row ``MT`` into the mode part of buffer ``W``.

    The slosh block (after the mass tables) is ``[n, mode_mass (n), mode_pos_b (n, 3),
    mode_dir_b (n, 2, 3), mode_k (n, 2), mode_c (n, 2)]`` (``slosh.pack_modes`` arrays,
    C order), the layout of the first 14 n entries of :func:`slosh_views`.
    """
    if n > 0:
        o = 2 + int(MT[0]) + int(MT[1]) + 1
        for i in range(14 * n):
            W[i] = MT[o + i]


@njit(cache=True)
def slosh_workspace(MT, n_x):
    """Slosh arrays of one vehicle, unpacked from the end of its mass-table row ``MT``.

    The state holds ``q.ravel()`` then ``qdot.ravel()`` after index N_RIGID, so
    n = (n_x - N_RIGID) / 4 modes (layout of the block at :func:`slosh_load`). Returns the
    :func:`slosh_views` tuple (n = 0: slosh off): mode mass, position, directions, stiffness,
    damping, then the rigid-part and scratch arrays.
    """
    n = slosh_n_modes(n_x)
    W = slosh_buffer(n_x)
    slosh_load(MT, W, n)
    return slosh_views(W, n)


@njit(cache=True, inline="always")
def _add_point_inertia_flat(J, o, m, r0, r1, r2):
    """slosh._add_point_inertia on ``J[o : o + 9]`` (row-major) with the lever (r0, r1, r2)."""
    r = (r0, r1, r2)
    rr = r0 * r0 + r1 * r1 + r2 * r2
    for a in range(3):
        for b in range(3):
            J[o + 3 * a + b] += m * ((rr if a == b else 0.0) - r[a] * r[b])


@njit(cache=True, fastmath=False)
def _slosh_rigid_part(mass, H, W, n):
    """Rigid part (vehicle without the slosh masses at their attachment points) into W, H:
    :func:`~spaceplane_env.dynamics.slosh.rigid_part`'s arithmetic, statement for statement,
    on the flat buffer (no views, no allocation: once per mass update of every vehicle).
    ``fastmath=False`` explicitly: a callee without it inherits its first caller's fast-math
    flags (numba), and its bits would then depend on which caller compiled it first."""
    o = 14 * n
    m_r = mass
    for k in range(n):
        m_r -= W[k]
    if m_r <= 0.0:
        raise ValueError("rigid_part: slosh masses must be smaller than total_mass")
    for a in range(3):
        s = mass * H[H_COM + a]
        for k in range(n):
            s -= W[k] * W[n + 3 * k + a]
        W[o + a] = s / m_r
    for i in range(9):
        W[o + 3 + i] = H[H_J + i]
    for k in range(n):
        p = n + 3 * k
        _add_point_inertia_flat(
            W, o + 3, -W[k], W[p] - H[H_COM], W[p + 1] - H[H_COM + 1], W[p + 2] - H[H_COM + 2]
        )
    _add_point_inertia_flat(
        W, o + 3, -m_r, W[o] - H[H_COM], W[o + 1] - H[H_COM + 1], W[o + 2] - H[H_COM + 2]
    )
    H[H_RIGID_MASS] = m_r


@njit(cache=True)
def _slosh_accel(x, mx, my, mz, fx, fy, fz, H, W, n, K, kr):
    """omega_dot and the slosh state derivatives from the coupled kernel into ``K[kr]``.

    The flat entry point reads the modes from ``W[0 : 14 n]`` (:func:`slosh_load`) and the rigid
    part from ``W[14 n : 14 n + 12]`` (rc, rj of :func:`slosh_views`, written by
    :func:`_slosh_rigid_part`), q and qdot from the state: no views, no copies."""
    slosh_rhs_flat(
        W,
        n,
        H[H_RIGID_MASS],
        14 * n,
        x[X_P],
        x[X_Q],
        x[X_R],
        mx,
        my,
        mz,
        fx,
        fy,
        fz,
        x,
        X_SLOSH,
        K[kr],
        X_P,
    )


@njit(cache=True, fastmath=_FAST, inline="always")
def rhs(x, u, P, AT, MT, H, update_mass, K, kr, D, W, diag, defer):
    """State derivative ``K[kr]`` at ``x`` with the engines' directions held in ``H``.

    ``defer`` (slosh on, the lockstep path): the angular and slosh accelerations are left to the
    caller, who evaluates the coupled slosh kernel for many vehicles at once; the moment about
    the COM and the force it needs go into ``H[H_LOADS : H_LOADS + 6]`` instead, and every
    other entry of ``K[kr]`` (and ``D``) is written as usual.

    ``update_mass`` recomputes the mass properties in ``H`` from this evaluation's specific force
    (always done in mass-update mode 0, "stage"). The thrust is recomputed here only when it
    fluctuates in time; otherwise the values that ``engine_forces`` put in ``H`` at the start of
    the substep hold (they depend on the gimbal angles and the scale only). Writes diagnostics
    into ``D`` when ``diag`` (the stage loop needs none of them).
    """
    alpha = x[X_ALPHA]
    beta = x[X_BETA]
    p = x[X_P]
    q = x[X_Q]
    r = x[X_R]
    mass = P[P_MASS_FULL] - x[X_USED_OX] - x[X_USED_FUEL]
    sa, ca = _sincos_near(alpha, H[H_TRIG], H[H_TRIG + 1], H[H_TRIG + 2])
    sb, cb = _sincos_near(beta, H[H_TRIG + 3], H[H_TRIG + 4], H[H_TRIG + 5])

    # aerodynamic force (body frame) and moment about the moment reference point
    fax = 0.0
    fay = 0.0
    faz = 0.0
    max_ = 0.0
    may = 0.0
    maz = 0.0
    oor = 0.0
    if P[P_AERO_ON] != 0.0:
        # the aero package's evaluator (alpha clamped to the table and flagged, never
        # extrapolated); forces in the aerodynamic frame, F_A = -(D, S, L) (eq. 5.4)
        oor, c_d, c_s, c_l, c_roll, c_pitch, c_yaw = kernel_coefficients(
            alpha, beta, AT, int(P[P_N_ALPHA])
        )
        qs = P[P_QBAR] * P[P_SREF]
        f1 = -qs * c_d
        f2 = -qs * c_s
        f3 = -qs * c_l
        # body frame, F_B = C_A,B^T F_A (eqs. 5.5, B.1)
        fax, fay, faz = _aero_body_force(f1, f2, f3, sa, ca, sb, cb)
        max_ = qs * P[P_BREF] * c_roll
        may = qs * P[P_CREF] * c_pitch
        maz = qs * P[P_BREF] * c_yaw

    if H[H_FLUCT] != 0.0:
        engine_forces(x, P, H)
    ftx = H[H_FT]
    fty = H[H_FT + 1]
    ftz = H[H_FT + 2]
    if update_mass or P[P_MASS_UPDATE] == 0.0:
        # the thrust force does not depend on the COM, so the specific force comes first
        update_mass_properties(
            x, P, MT, (fax + ftx) / mass, (fay + fty) / mass, (faz + ftz) / mass, H
        )
        if W is not None and P[P_SLOSH_ON] != 0.0:
            _slosh_rigid_part(mass, H, W, slosh_n_modes(x.shape[0]))
    cx = H[H_COM]
    cy = H[H_COM + 1]
    cz = H[H_COM + 2]
    # thrust moment about the COM (eqs. 5.12-5.13): sum r_i x F_i - r_com x F_T
    mtx = H[H_MT0] - (cy * ftz - cz * fty)
    mty = H[H_MT0 + 1] - (cz * ftx - cx * ftz)
    mtz = H[H_MT0 + 2] - (cx * fty - cy * ftx)

    # aero moment transferred from the moment reference point to the COM (eqs. 5.6-5.7)
    rax = P[P_MRP] - cx
    ray = P[P_MRP + 1] - cy
    raz = P[P_MRP + 2] - cz
    max_ += ray * faz - raz * fay
    may += raz * fax - rax * faz
    maz += rax * fay - ray * fax

    m_rcs = u[U_RCS_X]
    lim = P[P_RCS_MAX]
    if m_rcs > lim:
        m_rcs = lim
    elif m_rcs < -lim:
        m_rcs = -lim

    mx = max_ + mtx + m_rcs + P[P_MDIST]
    my = may + mty + P[P_MDIST + 1]
    mz = maz + mtz + P[P_MDIST + 2]

    if W is not None and P[P_SLOSH_ON] != 0.0 and defer:
        H[H_LOADS] = mx
        H[H_LOADS + 1] = my
        H[H_LOADS + 2] = mz
        H[H_LOADS + 3] = fax + ftx
        H[H_LOADS + 4] = fay + fty
        H[H_LOADS + 5] = faz + ftz
    elif W is not None and P[P_SLOSH_ON] != 0.0:
        # coupled rigid body + slosh masses (the slosh package's kernel) replaces Euler's
        # equation; the moment is about the q = 0 COM (the mass model's COM)
        _slosh_accel(
            x, mx, my, mz, fax + ftx, fay + fty, faz + ftz, H, W, slosh_n_modes(x.shape[0]), K, kr
        )
    else:
        # Euler equations (5.14) with the full tensor
        hx = H[H_J] * p + H[H_J + 1] * q + H[H_J + 2] * r
        hy = H[H_J + 3] * p + H[H_J + 4] * q + H[H_J + 5] * r
        hz = H[H_J + 6] * p + H[H_J + 7] * q + H[H_J + 8] * r
        gx = mx - (q * hz - r * hy)
        gy = my - (r * hx - p * hz)
        gz = mz - (p * hy - q * hx)
        K[kr, X_P] = H[H_JINV] * gx + H[H_JINV + 1] * gy + H[H_JINV + 2] * gz
        K[kr, X_Q] = H[H_JINV + 3] * gx + H[H_JINV + 4] * gy + H[H_JINV + 5] * gz
        K[kr, X_R] = H[H_JINV + 6] * gx + H[H_JINV + 7] * gy + H[H_JINV + 8] * gz

    # single-point kinematics (5.22)
    K[kr, X_ALPHA], K[kr, X_BETA], K[kr, X_SIGMA] = _angle_rates(sa, ca, sb, cb, p, q, r)

    of = P[P_OF]
    mdot = H[H_MDOT]
    K[kr, X_USED_OX] = mdot * of / (1.0 + of)
    K[kr, X_USED_FUEL] = mdot / (1.0 + of)
    for i in range(X_GIMBAL, X_TIME):
        K[kr, i] = 0.0
    K[kr, X_TIME] = 1.0

    if not diag:
        return
    D[D_FSPEC] = (fax + ftx) / mass
    D[D_FSPEC + 1] = (fay + fty) / mass
    D[D_FSPEC + 2] = (faz + ftz) / mass
    D[D_MOMENT] = mx
    D[D_MOMENT + 1] = my
    D[D_MOMENT + 2] = mz
    D[D_MASS] = mass
    D[D_OOR] = oor
    D[D_F_AERO] = fax
    D[D_F_AERO + 1] = fay
    D[D_F_AERO + 2] = faz
    D[D_M_AERO] = max_
    D[D_M_AERO + 1] = may
    D[D_M_AERO + 2] = maz
    D[D_F_THRUST] = ftx
    D[D_F_THRUST + 1] = fty
    D[D_F_THRUST + 2] = ftz
    D[D_M_THRUST] = mtx
    D[D_M_THRUST + 1] = mty
    D[D_M_THRUST + 2] = mtz
    D[D_M_RCS] = m_rcs


@njit(cache=True, fastmath=_FAST, inline="always")
def _dopri_update(xo, K, h, i):
    """Entry i of the 5th-order DOPRI solution at the end of a substep."""
    return xo[i] + h * (B1 * K[0, i] + B3 * K[2, i] + B4 * K[3, i] + B5 * K[4, i] + B6 * K[5, i])


@njit(cache=True)
def rhs_call(x, u, P, AT, MT, H, update_mass, K, kr, D, W):
    """``rhs`` behind a call (not inlined): for the evaluations outside the stage loop."""
    rhs(x, u, P, AT, MT, H, update_mass, K, kr, D, W, True, False)


@njit(cache=True)
def gimbal_target(u, P, i, k):
    """Commanded angle k (0 elevation, 1 azimuth) of engine i after saturation or stuck override."""
    e = P_ENG + i * ENG_STRIDE
    if P[e + E_STUCK] != 0.0:
        return P[e + E_STUCK_EPS + k]
    lim = P[e + E_EPS_MAX + k]
    c = u[2 * i + k]
    if c > lim:
        return lim
    if c < -lim:
        return -lim
    return c


@njit(cache=True)
def actuator_update(x, u, P):
    """Advance the gimbal angles x[8:14] by one substep: lag, rate limit, saturation, stuck."""
    gain = P[P_LAG_GAIN]
    rate = P[P_RATE_LIMIT] * P[P_DT]
    for i in range(N_ENGINES):
        e = P_ENG + i * ENG_STRIDE
        for k in range(2):
            j = X_GIMBAL + 2 * i + k
            target = gimbal_target(u, P, i, k)
            if P[e + E_STUCK] != 0.0:
                x[j] = target
                continue
            cur = x[j]
            new = cur + gain * (target - cur)
            if rate > 0.0:
                dlt = new - cur
                if dlt > rate:
                    new = cur + rate
                elif dlt < -rate:
                    new = cur - rate
            lim = P[e + E_EPS_MAX + k]
            if new > lim:
                new = lim
            elif new < -lim:
                new = -lim
            x[j] = new


@njit(cache=True)
def _state_status(x, P):
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return STATUS_NONFINITE
    if abs(x[X_BETA]) > P[P_BETA_LIMIT]:
        return STATUS_BETA_SINGULAR
    return STATUS_OK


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
    if status == STATUS_OK:
        for _s in range(nsub):
            bmax = 0.0
            changed = _s == 0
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
    # end-of-step diagnostics (the INDI sensor's angular acceleration, the specific force);
    # the gimbal angles last moved at the start of a substep, where the directions in H were
    # recomputed, so they are current unless no substep ran
    if status != STATUS_OK or nsub == 0:
        engine_directions(xo, P, H)
    engine_forces(xo, P, H)
    # np.int64(0), np.bool_(True): run-time values, not literals, so that this call and the
    # Python API's (evaluate) share one compiled rhs_call (each literal gets its own)
    rhs_call(xo, u, P, AT, MT, H, upd_sub or status != STATUS_OK, K, np.int64(0), D, W)
    aux[A_STATUS] = status
    for i in range(3):
        aux[A_FSPEC + i] = D[D_FSPEC + i]
        aux[A_OMEGA_DOT + i] = K[0, X_P + i]
        aux[A_MOMENT + i] = D[D_MOMENT + i]
        aux[A_COM + i] = H[H_COM + i]
    aux[A_MASS] = D[D_MASS]
    aux[A_INCL] = H[H_INCL]
    aux[A_AERO_OOR] = D[D_OOR]


@njit(cache=True)
def advance_row(X, U, P, AT, MT, m, XO, AUX, b, K, H, D, W):
    """:func:`advance` of vehicle ``b`` of the batch arrays, with mass-table row ``m``."""
    _advance_one(
        _row1(X, b),
        _row1(U, b),
        _row1(P, b),
        _row2(AT, b),
        _row1(MT, m),
        _row1(XO, b),
        _row1(AUX, b),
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
    memory-info owner (see :func:`_row1`): numba then takes no atomic reference counts on them
    in the stage loop (about 9 per RHS evaluation otherwise). ``WS`` must outlive them."""
    o = 7 * n
    K = carray(_at_ptr(WS, 0), (7, n))
    H = carray(_at_ptr(WS, o), N_HELD)
    o += N_HELD
    D = carray(_at_ptr(WS, o), N_DIAG)
    o += N_DIAG
    W = carray(_at_ptr(WS, o), WS.size - o)
    return K, H, D, W


@njit(cache=True)
def keep_alive(a):
    """A use of ``a`` after the loops that work on its owner-less views (numba frees an array
    after its last use)."""
    return a.size


@njit(cache=True, inline="always")
def _lane_views(WS, lane, wsz, n):
    """:func:`ws_views` of lane ``lane``'s slice ``WS[lane * wsz : (lane + 1) * wsz]``."""
    o = lane * wsz
    K = carray(_at_ptr(WS, o), (7, n))
    o += 7 * n
    H = carray(_at_ptr(WS, o), N_HELD)
    o += N_HELD
    D = carray(_at_ptr(WS, o), N_DIAG)
    o += N_DIAG
    W = carray(_at_ptr(WS, o), (lane + 1) * wsz - o)
    return K, H, D, W


# Lockstep batches with slosh on. The coupled slosh kernel is most of a slosh vehicle's step on
# one vehicle at a time (docs/plant.md has the profile). Up to
# LANES vehicles therefore run their DOPRI stages together: each stage evaluates the rest of the
# RHS (aero, thrust, mass properties, moments) vehicle by vehicle exactly as rhs does, the
# coupled kernel once for all of them (slosh.slosh_rhs_lanes, vectorized across vehicles), then
# each vehicle's kinematics. A vehicle's result does not depend on which lane it runs in or on
# its companions, so batches stay bit-identical across sizes (two or more), orders, chunkings
# and thread counts. They equal the one-vehicle path (advance: single steps, batches of one,
# rollouts, the env's rows; rhs with slosh_rhs_flat) to round-off.


@njit(cache=True, fastmath=_FAST, inline="always")
def _lane_load(x, u, P, AT, MT, H, upd, K, kr, D, diag, W, nm, lane, LA):
    """:func:`rhs` of vehicle ``x`` with the slosh deferred (``K[kr]`` but the angular
    acceleration, ``D`` when ``diag``), and the lane kernel's inputs of lane ``lane`` into
    ``LA`` (the slosh states are already in the lane layout)."""
    rhs(x, u, P, AT, MT, H, upd, K, kr, D, W, diag, True)
    LA[_ix(LR_WX, lane)] = x[X_P]
    LA[_ix(LR_WY, lane)] = x[X_Q]
    LA[_ix(LR_WZ, lane)] = x[X_R]
    LA[_ix(LR_MX, lane)] = H[H_LOADS]
    LA[_ix(LR_MY, lane)] = H[H_LOADS + 1]
    LA[_ix(LR_MZ, lane)] = H[H_LOADS + 2]
    LA[_ix(LR_FX, lane)] = H[H_LOADS + 3]
    LA[_ix(LR_FY, lane)] = H[H_LOADS + 4]
    LA[_ix(LR_FZ, lane)] = H[H_LOADS + 5]
    # rigid part (slosh masses removed), written into W by the last mass update
    _lane_rigid_part(H, W, nm, lane, LA)


@njit(cache=True, fastmath=_FAST, inline="always")
def _lane_store(K, kr, lane, LA):
    """The lane kernel's angular acceleration of lane ``lane`` into ``K[kr]``."""
    if LA[_ix(LR_BADC, lane)] != 0.0:
        raise ValueError("slosh mass matrix is singular (check rigid_mass and mode_mass)")
    if LA[_ix(LR_BADA, lane)] != 0.0:
        raise ValueError("slosh mass matrix is singular (check masses and inertia)")
    K[kr, X_P] = LA[_ix(LR_OX, lane)]
    K[kr, X_Q] = LA[_ix(LR_OY, lane)]
    K[kr, X_R] = LA[_ix(LR_OZ, lane)]


# Lane arrays (flat, LANES columns; see slosh.slosh_rhs_lanes): the modes LM, the stage's slosh
# state LS (q then qdot, 4 n rows) which the kernel reads, the substep's starting slosh state
# XS, the six stages' slosh derivatives KS (6 x 4 n rows: dq/dt = qdot, then q_ddot, which the
# kernel writes in place), the kernel's other inputs and outputs LA and the lanes' substep
# lengths HL. The slosh states live in this layout for the whole step,
# so their stage sums and DOPRI update run vectorized across the vehicles.
_LS_LM, _LS_LS, _LS_XS, _LS_KS, _LS_LA, _LS_HL, _LS_T, _LS_LB = 0, 1, 2, 3, 4, 5, 6, 7
# The element-wise lane loops below run without "reassoc" (slosh._FAST_LANES): with it, the
# compiler hoists products such as h * a_21 out of whichever loop is inner, so a vehicle's bits
# would depend on the loop order, i.e. on how many lanes its group has; and without "contract"
# (fused multiply-adds differ between a loop's vector body and its scalar remainder). numba's
# cache of this module does not see a change of those flags in slosh.py: clear it.


@njit(cache=True, fastmath=_FAST_LANES, inline="always")
def _lanes_stage_state(st, r, l0, l1, LS, XS, KS, HL):
    """LS = XS + h sum_j a_stj KS_j for stage st >= 1 in lanes l0 <= l < l1 (the DOPRI
    tableau) over the ``r`` state rows, one vector operation per row. The gimbal rows are held
    over the substep (zero derivative, LS = XS already): skipped."""
    for i in range(r):
        if X_GIMBAL <= i < X_TIME:
            continue
        if st == 1:
            for l in range(l0, l1):
                LS[_ix(i, l)] = XS[_ix(i, l)] + HL[l] * (A21 * KS[_ix(i, l)])
        elif st == 2:
            for l in range(l0, l1):
                acc = A31 * KS[_ix(i, l)] + A32 * KS[_ix(r + i, l)]
                LS[_ix(i, l)] = XS[_ix(i, l)] + HL[l] * acc
        elif st == 3:
            for l in range(l0, l1):
                acc = A41 * KS[_ix(i, l)] + A42 * KS[_ix(r + i, l)]
                acc += A43 * KS[_ix(2 * r + i, l)]
                LS[_ix(i, l)] = XS[_ix(i, l)] + HL[l] * acc
        elif st == 4:
            for l in range(l0, l1):
                acc = A51 * KS[_ix(i, l)] + A52 * KS[_ix(r + i, l)]
                acc += A53 * KS[_ix(2 * r + i, l)] + A54 * KS[_ix(3 * r + i, l)]
                LS[_ix(i, l)] = XS[_ix(i, l)] + HL[l] * acc
        else:
            for l in range(l0, l1):
                acc = A61 * KS[_ix(i, l)] + A62 * KS[_ix(r + i, l)]
                acc += A63 * KS[_ix(2 * r + i, l)] + A64 * KS[_ix(3 * r + i, l)]
                acc += A65 * KS[_ix(4 * r + i, l)]
                LS[_ix(i, l)] = XS[_ix(i, l)] + HL[l] * acc


@njit(cache=True, fastmath=_FAST_LANES, inline="always")
def _lanes_dopri_update(r, l0, l1, LS, XS, KS, HL):
    """LS = the 5th-order DOPRI solution of the ``r`` state rows at the substep's end (lanes
    l0 <= l < l1; the held gimbal rows skipped, as in _lanes_stage_state)."""
    for i in range(r):
        if X_GIMBAL <= i < X_TIME:
            continue
        for l in range(l0, l1):
            acc = B1 * KS[_ix(i, l)] + B3 * KS[_ix(2 * r + i, l)] + B4 * KS[_ix(3 * r + i, l)]
            acc += B5 * KS[_ix(4 * r + i, l)] + B6 * KS[_ix(5 * r + i, l)]
            LS[_ix(i, l)] = XS[_ix(i, l)] + HL[l] * acc


@njit(cache=True, fastmath=_FAST_LANES, inline="always")
def _lanes_copy(dst, d0, src, s0, rows, l0, l1):
    """Rows [s0, s0 + rows) of the lane array ``src`` into rows [d0, d0 + rows) of ``dst``."""
    for i in range(rows):
        for l in range(l0, l1):
            dst[_ix(d0 + i, l)] = src[_ix(s0 + i, l)]


# Drivers of the three element-wise lane loops: compiled apart with _FAST_LANES (inlined into a
# caller they would take its flags); groups smaller than LANES_VECTOR_MIN lane by lane, where
# the one-lane loops disappear (see slosh.slosh_rhs_lanes).
@njit(cache=True, fastmath=_FAST_LANES)
def _lanes_stage(st, r, nl, LS, XS, KS, HL):
    if nl >= LANES_VECTOR_MIN:
        _lanes_stage_state(st, r, 0, nl, LS, XS, KS, HL)
    else:
        for l in range(nl):
            _lanes_stage_state(st, r, l, l + 1, LS, XS, KS, HL)


@njit(cache=True, fastmath=_FAST_LANES)
def _lanes_update(r, nl, LS, XS, KS, HL):
    if nl >= LANES_VECTOR_MIN:
        _lanes_dopri_update(r, 0, nl, LS, XS, KS, HL)
    else:
        for l in range(nl):
            _lanes_dopri_update(r, l, l + 1, LS, XS, KS, HL)


@njit(cache=True, fastmath=_FAST_LANES)
def _lanes_copy_rows(dst, d0, src, s0, rows, nl):
    if nl >= LANES_VECTOR_MIN:
        _lanes_copy(dst, d0, src, s0, rows, 0, nl)
    else:
        for l in range(nl):
            _lanes_copy(dst, d0, src, s0, rows, l, l + 1)


# Rows of the lanes' rigid-body block LB (flat, LANES columns like the slosh lane arrays): what
# rhs reads from P, u and H, copied once per step or substep, and the values the vectorized
# stage passes hand each other. The aero table's interval around each lane's alpha is cached
# here too (alpha moves little within a step): the values and slopes at both knots of every
# coefficient, so the Hermite runs vectorized; the scalar pass re-reads the table only when
# alpha leaves the interval.
(
    LB_MFULL, LB_QS, LB_QSB, LB_QSC, LB_MRPX, LB_MRPY, LB_MRPZ, LB_RCS, LB_MDX, LB_MDY, LB_MDZ,
    LB_OF, LB_A0, LB_SA0, LB_CA0, LB_B0, LB_SB0, LB_CB0,
    LB_FTX, LB_FTY, LB_FTZ, LB_M0X, LB_M0Y, LB_M0Z, LB_MDOT, LB_COMX, LB_COMY, LB_COMZ,
    LB_FARA, LB_SA, LB_CA, LB_FARB, LB_SB, LB_CB,
    LB_FAX, LB_FAY, LB_FAZ, LB_MAX, LB_MAY, LB_MAZ, LB_MASS, LB_BMAX,
    LB_TLO, LB_THI, LB_AMIN, LB_AMAX,
) = range(46)  # fmt: skip
LB_TAB = 46  # 4 per coefficient: value and slope at the interval's lower, then upper knot
N_LB = LB_TAB + 4 * N_AERO_COEF


@njit(cache=True, fastmath=_FAST_LANES, inline="always")
def _lb_hermite(LB, j, l, h00, h10, h01, h11):
    """Coefficient j of the aero table on lane l's cached interval (aero.kernel._h)."""
    t = LB_TAB + 4 * j
    return (
        h00 * LB[_ix(t, l)]
        + h10 * LB[_ix(t + 1, l)]
        + h01 * LB[_ix(t + 2, l)]
        + h11 * LB[_ix(t + 3, l)]
    )


@njit(cache=True, fastmath=_FAST_LANES, error_model="numpy", inline="always")
def _lanes_forces_body(l0, l1, LS, LB, LA):
    """First part of :func:`rhs` for lanes l0 <= l < l1 at the stage state LS: sine and cosine
    of alpha and beta, the aero coefficients (kernel_coefficients on the cached interval), the
    aero force and moment about the reference point, the mass, the total force (into LA for
    the slosh kernel) and the largest |beta| of the substep's stages."""
    for l in range(l0, l1):
        alpha = LS[_ix(X_ALPHA, l)]
        beta = LS[_ix(X_BETA, l)]
        sa, ca = _taylor_near(alpha, LB[_ix(LB_A0, l)], LB[_ix(LB_SA0, l)], LB[_ix(LB_CA0, l)])
        sb, cb = _taylor_near(beta, LB[_ix(LB_B0, l)], LB[_ix(LB_SB0, l)], LB[_ix(LB_CB0, l)])
        s_far = LB[_ix(LB_SA, l)]
        c_far = LB[_ix(LB_CA, l)]
        if LB[_ix(LB_FARA, l)] != 0.0:
            sa = s_far
            ca = c_far
        s_far = LB[_ix(LB_SB, l)]
        c_far = LB[_ix(LB_CB, l)]
        if LB[_ix(LB_FARB, l)] != 0.0:
            sb = s_far
            cb = c_far
        LB[_ix(LB_SA, l)] = sa
        LB[_ix(LB_CA, l)] = ca
        LB[_ix(LB_SB, l)] = sb
        LB[_ix(LB_CB, l)] = cb
        a = alpha
        a_min = LB[_ix(LB_AMIN, l)]
        a_max = LB[_ix(LB_AMAX, l)]
        if a < a_min:
            a = a_min
        elif a > a_max:
            a = a_max
        h00, h10, h01, h11 = hermite_basis(a, LB[_ix(LB_TLO, l)], LB[_ix(LB_THI, l)])
        c_d = _lb_hermite(LB, 0, l, h00, h10, h01, h11)
        c_l = _lb_hermite(LB, 1, l, h00, h10, h01, h11)
        c_pitch = _lb_hermite(LB, 2, l, h00, h10, h01, h11)
        c_s = _lb_hermite(LB, 6, l, h00, h10, h01, h11)
        c_s += _lb_hermite(LB, 3, l, h00, h10, h01, h11) * beta
        c_roll = _lb_hermite(LB, 7, l, h00, h10, h01, h11)
        c_roll += _lb_hermite(LB, 4, l, h00, h10, h01, h11) * beta
        c_yaw = _lb_hermite(LB, 8, l, h00, h10, h01, h11)
        c_yaw += _lb_hermite(LB, 5, l, h00, h10, h01, h11) * beta
        qs = LB[_ix(LB_QS, l)]
        f1 = -qs * c_d
        f2 = -qs * c_s
        f3 = -qs * c_l
        fax, fay, faz = _aero_body_force(f1, f2, f3, sa, ca, sb, cb)
        LB[_ix(LB_FAX, l)] = fax
        LB[_ix(LB_FAY, l)] = fay
        LB[_ix(LB_FAZ, l)] = faz
        LB[_ix(LB_MAX, l)] = LB[_ix(LB_QSB, l)] * c_roll
        LB[_ix(LB_MAY, l)] = LB[_ix(LB_QSC, l)] * c_pitch
        LB[_ix(LB_MAZ, l)] = LB[_ix(LB_QSB, l)] * c_yaw
        LB[_ix(LB_MASS, l)] = LB[_ix(LB_MFULL, l)] - LS[_ix(X_USED_OX, l)] - LS[_ix(X_USED_FUEL, l)]
        LA[_ix(LR_FX, l)] = fax + LB[_ix(LB_FTX, l)]
        LA[_ix(LR_FY, l)] = fay + LB[_ix(LB_FTY, l)]
        LA[_ix(LR_FZ, l)] = faz + LB[_ix(LB_FTZ, l)]
        b_abs = abs(beta)
        b_max = LB[_ix(LB_BMAX, l)]
        LB[_ix(LB_BMAX, l)] = b_abs if b_abs > b_max else b_max


@njit(cache=True, fastmath=_FAST_LANES, error_model="numpy", inline="always")
def _lanes_moments_body(l0, l1, o, LS, LB, LA, KS):
    """Second part of :func:`rhs` for lanes l0 <= l < l1 (after any mass update): thrust and
    aero moments about the COM and the roll thrusters (into LA for the slosh kernel), the
    kinematics and the propellant flow into stage rows ``o`` of KS."""
    for l in range(l0, l1):
        cx = LB[_ix(LB_COMX, l)]
        cy = LB[_ix(LB_COMY, l)]
        cz = LB[_ix(LB_COMZ, l)]
        ftx = LB[_ix(LB_FTX, l)]
        fty = LB[_ix(LB_FTY, l)]
        ftz = LB[_ix(LB_FTZ, l)]
        mtx = LB[_ix(LB_M0X, l)] - (cy * ftz - cz * fty)
        mty = LB[_ix(LB_M0Y, l)] - (cz * ftx - cx * ftz)
        mtz = LB[_ix(LB_M0Z, l)] - (cx * fty - cy * ftx)
        fax = LB[_ix(LB_FAX, l)]
        fay = LB[_ix(LB_FAY, l)]
        faz = LB[_ix(LB_FAZ, l)]
        rax = LB[_ix(LB_MRPX, l)] - cx
        ray = LB[_ix(LB_MRPY, l)] - cy
        raz = LB[_ix(LB_MRPZ, l)] - cz
        max_ = LB[_ix(LB_MAX, l)] + (ray * faz - raz * fay)
        may = LB[_ix(LB_MAY, l)] + (raz * fax - rax * faz)
        maz = LB[_ix(LB_MAZ, l)] + (rax * fay - ray * fax)
        LA[_ix(LR_MX, l)] = max_ + mtx + LB[_ix(LB_RCS, l)] + LB[_ix(LB_MDX, l)]
        LA[_ix(LR_MY, l)] = may + mty + LB[_ix(LB_MDY, l)]
        LA[_ix(LR_MZ, l)] = maz + mtz + LB[_ix(LB_MDZ, l)]
        p = LS[_ix(X_P, l)]
        q = LS[_ix(X_Q, l)]
        r = LS[_ix(X_R, l)]
        LA[_ix(LR_WX, l)] = p
        LA[_ix(LR_WY, l)] = q
        LA[_ix(LR_WZ, l)] = r
        sa = LB[_ix(LB_SA, l)]
        ca = LB[_ix(LB_CA, l)]
        sb = LB[_ix(LB_SB, l)]
        cb = LB[_ix(LB_CB, l)]
        a_dot, b_dot, s_dot = _angle_rates(sa, ca, sb, cb, p, q, r)
        KS[_ix(o + X_ALPHA, l)] = a_dot
        KS[_ix(o + X_BETA, l)] = b_dot
        KS[_ix(o + X_SIGMA, l)] = s_dot
        of = LB[_ix(LB_OF, l)]
        mdot = LB[_ix(LB_MDOT, l)]
        KS[_ix(o + X_USED_OX, l)] = mdot * of / (1.0 + of)
        KS[_ix(o + X_USED_FUEL, l)] = mdot / (1.0 + of)


@njit(cache=True, fastmath=_FAST_LANES, error_model="numpy", inline="always")
def _lanes_slosh_out_body(l0, l1, o, nm, LS, LA, KS):
    """The slosh kernel's angular acceleration and dq/dt = qdot into stage rows ``o`` of KS."""
    for l in range(l0, l1):
        KS[_ix(o + X_P, l)] = LA[_ix(LR_OX, l)]
        KS[_ix(o + X_Q, l)] = LA[_ix(LR_OY, l)]
        KS[_ix(o + X_R, l)] = LA[_ix(LR_OZ, l)]
    for i in range(2 * nm):
        for l in range(l0, l1):
            KS[_ix(o + N_RIGID + i, l)] = LS[_ix(N_RIGID + 2 * nm + i, l)]


# Drivers of the vectorized rhs parts (compiled apart with _FAST_LANES, as the loops above).
@njit(cache=True, fastmath=_FAST_LANES, error_model="numpy")
def _lanes_forces(nl, LS, LB, LA):
    if nl >= LANES_VECTOR_MIN:
        _lanes_forces_body(0, nl, LS, LB, LA)
    else:
        for l in range(nl):
            _lanes_forces_body(l, l + 1, LS, LB, LA)


@njit(cache=True, fastmath=_FAST_LANES, error_model="numpy")
def _lanes_moments(nl, o, LS, LB, LA, KS):
    if nl >= LANES_VECTOR_MIN:
        _lanes_moments_body(0, nl, o, LS, LB, LA, KS)
    else:
        for l in range(nl):
            _lanes_moments_body(l, l + 1, o, LS, LB, LA, KS)


@njit(cache=True, fastmath=_FAST_LANES, error_model="numpy")
def _lanes_slosh_out(nl, o, nm, LS, LA, KS):
    if nl >= LANES_VECTOR_MIN:
        _lanes_slosh_out_body(0, nl, o, nm, LS, LA, KS)
    else:
        for l in range(nl):
            _lanes_slosh_out_body(l, l + 1, o, nm, LS, LA, KS)


@njit(cache=True)
def _lb_thrust(H, LB, l):
    """The held thrust force, its moment about the body origin and the mass flow of lane l."""
    LB[_ix(LB_FTX, l)] = H[H_FT]
    LB[_ix(LB_FTY, l)] = H[H_FT + 1]
    LB[_ix(LB_FTZ, l)] = H[H_FT + 2]
    LB[_ix(LB_M0X, l)] = H[H_MT0]
    LB[_ix(LB_M0Y, l)] = H[H_MT0 + 1]
    LB[_ix(LB_M0Z, l)] = H[H_MT0 + 2]
    LB[_ix(LB_MDOT, l)] = H[H_MDOT]


@njit(cache=True)
def _lb_interval(T, na, a, LB, l):
    """The aero table's interval holding alpha ``a`` (already clamped; kernel_coefficients'
    bisection) into lane l's cache."""
    lo, hi = knot_interval(T, na, a)
    LB[_ix(LB_TLO, l)] = T[lo, 0]
    LB[_ix(LB_THI, l)] = T[hi, 0]
    for j in range(N_AERO_COEF):
        col = 1 + 2 * j
        t = LB_TAB + 4 * j
        LB[_ix(t, l)] = T[lo, col]
        LB[_ix(t + 1, l)] = T[lo, col + 1]
        LB[_ix(t + 2, l)] = T[hi, col]
        LB[_ix(t + 3, l)] = T[hi, col + 1]


@njit(cache=True)
def _lb_init(p, u, H, T, LB, l):
    """Lane l's per-step constants from its parameter row ``p``, command ``u``, held ``H``
    (trig base) and aero table ``T``; LB is zero."""
    qs = p[P_QBAR] * p[P_SREF]
    LB[_ix(LB_MFULL, l)] = p[P_MASS_FULL]
    for k in range(3):
        LB[_ix(LB_MRPX + k, l)] = p[P_MRP + k]
        LB[_ix(LB_MDX + k, l)] = p[P_MDIST + k]
    m_rcs = u[U_RCS_X]
    lim = p[P_RCS_MAX]
    if m_rcs > lim:
        m_rcs = lim
    elif m_rcs < -lim:
        m_rcs = -lim
    LB[_ix(LB_RCS, l)] = m_rcs
    LB[_ix(LB_OF, l)] = p[P_OF]
    for k in range(6):
        LB[_ix(LB_A0 + k, l)] = H[H_TRIG + k]
    LB[_ix(LB_BMAX, l)] = 0.0
    if p[P_AERO_ON] != 0.0:
        LB[_ix(LB_QS, l)] = qs
        LB[_ix(LB_QSB, l)] = qs * p[P_BREF]
        LB[_ix(LB_QSC, l)] = qs * p[P_CREF]
        na = int(p[P_N_ALPHA])
        LB[_ix(LB_AMIN, l)] = T[0, 0]
        LB[_ix(LB_AMAX, l)] = T[na - 1, 0]
        # no interval yet: the first stage's check fails and bisects
        LB[_ix(LB_TLO, l)] = np.nan
        LB[_ix(LB_THI, l)] = np.nan
    else:
        # aero off: zero coefficients on a finite dummy interval (the table may be empty)
        LB[_ix(LB_QS, l)] = 0.0
        LB[_ix(LB_QSB, l)] = 0.0
        LB[_ix(LB_QSC, l)] = 0.0
        LB[_ix(LB_AMIN, l)] = -1.0
        LB[_ix(LB_AMAX, l)] = 1.0
        LB[_ix(LB_TLO, l)] = -1.0
        LB[_ix(LB_THI, l)] = 1.0
        for i in range(4 * N_AERO_COEF):
            LB[_ix(LB_TAB + i, l)] = 0.0


@njit(cache=True)
def _lanes_pre(P, AT, rows, nl, act, LS, LB, WS, wsz, n):
    """The scalar part of a stage's rhs, lane by lane: libm's sine and cosine where the stage
    angle is too far from the step's base for the series, the aero table interval where alpha
    left the cached one, and a fluctuating thrust at the stage time."""
    for l in range(nl):
        if act[l] == 0:
            continue
        b = rows[l]
        alpha = LS[_ix(X_ALPHA, l)]
        beta = LS[_ix(X_BETA, l)]
        if abs(alpha - LB[_ix(LB_A0, l)]) < TRIG_MAX_D:
            LB[_ix(LB_FARA, l)] = 0.0
        else:
            LB[_ix(LB_FARA, l)] = 1.0
            LB[_ix(LB_SA, l)] = math.sin(alpha)
            LB[_ix(LB_CA, l)] = math.cos(alpha)
        if abs(beta - LB[_ix(LB_B0, l)]) < TRIG_MAX_D:
            LB[_ix(LB_FARB, l)] = 0.0
        else:
            LB[_ix(LB_FARB, l)] = 1.0
            LB[_ix(LB_SB, l)] = math.sin(beta)
            LB[_ix(LB_CB, l)] = math.cos(beta)
        if P[b, P_AERO_ON] != 0.0:
            a = alpha
            if a < LB[_ix(LB_AMIN, l)]:
                a = LB[_ix(LB_AMIN, l)]
            elif a > LB[_ix(LB_AMAX, l)]:
                a = LB[_ix(LB_AMAX, l)]
            if not (LB[_ix(LB_TLO, l)] <= a < LB[_ix(LB_THI, l)]):
                _lb_interval(_row2(AT, b), int(P[b, P_N_ALPHA]), a, LB, l)
        K, H, D, W = _lane_views(WS, l, wsz, n)
        if H[H_FLUCT] != 0.0:
            xt = K[6]
            xt[X_TIME] = LS[_ix(X_TIME, l)]
            xt[X_USED_OX] = LS[_ix(X_USED_OX, l)]
            xt[X_USED_FUEL] = LS[_ix(X_USED_FUEL, l)]
            engine_forces(xt, _row1(P, b), H)
            _lb_thrust(H, LB, l)


@njit(cache=True)
def _lanes_mass(P, MT, rows, mrow, nl, act, upd, LS, LB, LA, WS, wsz, n, nm):
    """Mass properties of the lanes with ``upd`` from the stage's specific force (rhs's mass
    update), their COM into LB and the rigid part into LA."""
    for l in range(nl):
        if act[l] == 0 or upd[l] == 0:
            continue
        K, H, D, W = _lane_views(WS, l, wsz, n)
        xt = K[6]
        xt[X_ALPHA] = LS[_ix(X_ALPHA, l)]
        xt[X_USED_OX] = LS[_ix(X_USED_OX, l)]
        xt[X_USED_FUEL] = LS[_ix(X_USED_FUEL, l)]
        mass = LB[_ix(LB_MASS, l)]
        fx = LA[_ix(LR_FX, l)] / mass
        fy = LA[_ix(LR_FY, l)] / mass
        fz = LA[_ix(LR_FZ, l)] / mass
        update_mass_properties(xt, _row1(P, rows[l]), _row1(MT, mrow[l]), fx, fy, fz, H)
        _slosh_rigid_part(mass, H, W, nm)
        LB[_ix(LB_COMX, l)] = H[H_COM]
        LB[_ix(LB_COMY, l)] = H[H_COM + 1]
        LB[_ix(LB_COMZ, l)] = H[H_COM + 2]
        _lane_rigid_part(H, W, nm, l, LA)


@njit(cache=True, inline="always")
def _lane_rigid_part(H, W, nm, lane, LA):
    """The rigid part (slosh masses removed) of the last mass update, from H and W, into
    lane ``lane`` of LA."""
    o = 14 * nm
    LA[_ix(LR_MR, lane)] = H[H_RIGID_MASS]
    LA[_ix(LR_RCX, lane)] = W[o]
    LA[_ix(LR_RCY, lane)] = W[o + 1]
    LA[_ix(LR_RCZ, lane)] = W[o + 2]
    LA[_ix(LR_J00, lane)] = W[o + 3]
    LA[_ix(LR_J01, lane)] = W[o + 4]
    LA[_ix(LR_J02, lane)] = W[o + 5]
    LA[_ix(LR_J11, lane)] = W[o + 7]
    LA[_ix(LR_J12, lane)] = W[o + 8]
    LA[_ix(LR_J22, lane)] = W[o + 11]


@njit(cache=True)
def _lanes_check(LA, act, nl):
    """The singular-mass-matrix flags of the slosh kernel, raised for active lanes."""
    for l in range(nl):
        if act[l] == 0:
            continue
        if LA[_ix(LR_BADC, l)] != 0.0:
            raise ValueError("slosh mass matrix is singular (check rigid_mass and mode_mass)")
        if LA[_ix(LR_BADA, l)] != 0.0:
            raise ValueError("slosh mass matrix is singular (check masses and inertia)")


@njit(cache=True)
def _lane_status(LS, n, l, limit):
    """:func:`_state_status` of lane l's end-of-substep state in LS (rigid entries and the beta
    limit first, then the slosh entries); no fast-math (see _state_status)."""
    for i in range(N_RIGID):
        if not math.isfinite(LS[_ix(i, l)]):
            return STATUS_NONFINITE
    if abs(LS[_ix(X_BETA, l)]) > limit:
        return STATUS_BETA_SINGULAR
    for i in range(N_RIGID, n):
        if not math.isfinite(LS[_ix(i, l)]):
            return STATUS_NONFINITE
    return STATUS_OK


@njit(cache=True, fastmath=_FAST, inline="always")
def _lanes_rhs_final(X, U, P, AT, MT, XO, rows, mrow, nl, act, upd, WS, wsz, ls, shared):
    """The end-of-step RHS evaluation of lanes 0 <= l < nl at ``XO[rows[l]]`` (whose slosh
    states LS holds): :func:`rhs` lane by lane with the diagnostics into D, the coupled kernel
    for all lanes; only ``K[0]``'s angular acceleration, D and H are read after it. ``ls``:
    the lane arrays (``_LS_*``)."""
    LM, LS, LA = ls[_LS_LM], ls[_LS_LS], ls[_LS_LA]
    n = X.shape[1]
    nm = slosh_n_modes(n)
    r = 4 * nm
    for l in range(nl):
        if act[l] == 0:
            continue
        K, H, D, W = _lane_views(WS, l, wsz, n)
        b = rows[l]
        x = _row1(XO, b)
        _lane_load(
            x, _row1(U, b), _row1(P, b), _row2(AT, b), _row1(MT, mrow[l]), H, upd[l] != 0,
            K, 0, D, True, W, nm, l, LA,
        )  # fmt: skip
    S = carray(_at_ptr(LS, N_RIGID * LANES), r * LANES)
    Q = carray(_at_ptr(ls[_LS_KS], (N_RIGID + 2 * nm) * LANES), 2 * nm * LANES)
    if shared:
        slosh_rhs_lanes_shared(nm, nl, LM, S, Q, LA)
    else:
        slosh_rhs_lanes(nm, nl, LM, S, Q, LA, ls[_LS_T])
    for l in range(nl):
        if act[l] == 0:
            continue
        K, H, D, W = _lane_views(WS, l, wsz, n)
        _lane_store(K, 0, l, LA)


@njit(cache=True, fastmath=_FAST)
def _advance_lanes(X, U, P, AT, MT, XO, AUX, rows, mrow, nl, WS, wsz, ls, ints, shared):
    """:func:`advance` of the vehicles ``rows[:nl]`` (mass-table rows ``mrow``) in lockstep:
    the whole state (rigid and slosh) lives in the lane layout through the step, so the DOPRI
    stage sums and update, most of the right-hand side (:func:`_lanes_forces`,
    :func:`_lanes_moments`) and the coupled slosh kernel run vectorized across the vehicles;
    what branches per vehicle (actuators, engine forces, mass properties, the aero table's
    interval, libm's trigonometry far from the step's base) runs lane by lane in between.
    ``ints`` (4, LANES) int64 scratch (status, substeps, active, mass update); ``shared``: every
    lane's slosh modes share one plane (the coupled kernel's shared-plane variant)."""
    LM, LS, XS, KS, LA, HL, LB = (
        ls[_LS_LM], ls[_LS_LS], ls[_LS_XS], ls[_LS_KS], ls[_LS_LA], ls[_LS_HL], ls[_LS_LB],
    )  # fmt: skip
    n = X.shape[1]
    nm = slosh_n_modes(n)
    status = ints[0]
    nsub = ints[1]
    act = ints[2]
    upd = ints[3]
    ns_max = 0
    S = carray(_at_ptr(LS, N_RIGID * LANES), 4 * nm * LANES)
    # Copies into the lane layout run row by row across the lanes (contiguous stores): lane
    # by lane, the compiler vectorizes them with scatters, which cost more than the stage
    # arithmetic. The gimbal angles are held over a substep and time runs at 1: their
    # derivatives are the same in every stage.
    LA[:] = 0.0
    LB[:] = 0.0
    for st in range(6):
        for i in range(X_GIMBAL, X_TIME + 1):
            v = 1.0 if i == X_TIME else 0.0
            for l in range(LANES):
                KS[_ix(st * n + i, l)] = v
    for i in range(n):
        for l in range(nl):
            v = X[rows[l], i]
            XS[_ix(i, l)] = v
            LS[_ix(i, l)] = v
    wo = 7 * n + N_HELD + N_DIAG  # W's offset in a lane's workspace (_lane_views)
    for l in range(nl):
        K, H, D, W = _lane_views(WS, l, wsz, n)
        b = rows[l]
        x = _row1(X, b)
        xo = _row1(XO, b)
        p = _row1(P, b)
        for i in range(n):
            xo[i] = x[i]
        slosh_load(_row1(MT, mrow[l]), W, nm)
        # a lane that never runs a stage still enters the lane kernel: finite inputs
        LA[_ix(LR_MR, l)] = 1.0
        LA[_ix(LR_J00, l)] = 1.0
        LA[_ix(LR_J11, l)] = 1.0
        LA[_ix(LR_J22, l)] = 1.0
        HL[l] = p[P_DT]
        status[l] = _state_status(xo, p)
        H[H_INCL] = 0.0
        _trig_base(xo, H)
        _lb_init(p, _row1(U, b), H, _row2(AT, b), LB, l)
        nsub[l] = int(p[P_NSUB])
        if status[l] == STATUS_OK and nsub[l] > ns_max:
            ns_max = nsub[l]
    for i in range(14 * nm):
        for l in range(nl):
            LM[_ix(i, l)] = WS[l * wsz + wo + i]
    if shared:
        lane_shared_sums(nm, nl, LM, LA)
    for s in range(ns_max):
        for l in range(nl):
            act[l] = 1 if (status[l] == STATUS_OK and s < nsub[l]) else 0
            if act[l] == 0:
                continue
            K, H, D, W = _lane_views(WS, l, wsz, n)
            b = rows[l]
            xo = _row1(XO, b)
            p = _row1(P, b)
            xt = K[6]
            changed = s == 0
            if not changed:
                for i in range(6):
                    xt[i] = xo[X_GIMBAL + i]
            actuator_update(xo, _row1(U, b), p)
            if not changed:
                for i in range(6):
                    if xt[i] != xo[X_GIMBAL + i]:
                        changed = True
            if changed:
                engine_directions(xo, p, H)
                engine_forces(xo, p, H)
            elif H[H_FLUCT] != 0.0 or xo[X_USED_OX] >= p[P_USED_OX_MAX]:
                engine_forces(xo, p, H)
            elif xo[X_USED_FUEL] >= p[P_USED_FUEL_MAX]:
                engine_forces(xo, p, H)
            _lb_thrust(H, LB, l)
            LB[_ix(LB_BMAX, l)] = 0.0
        for i in range(X_GIMBAL, X_TIME):
            for l in range(nl):
                if act[l] != 0:
                    v = XO[rows[l], i]
                    XS[_ix(i, l)] = v
                    LS[_ix(i, l)] = v
        for st in range(6):
            for l in range(nl):
                if act[l] == 0:
                    continue
                mode = P[rows[l], P_MASS_UPDATE]
                upd[l] = 1 if (mode == 0.0 or (st == 0 and (mode <= 1.0 or s == 0))) else 0
            if st > 0:
                _lanes_stage(st, n, nl, LS, XS, KS, HL)
            _lanes_pre(P, AT, rows, nl, act, LS, LB, WS, wsz, n)
            _lanes_forces(nl, LS, LB, LA)
            _lanes_mass(P, MT, rows, mrow, nl, act, upd, LS, LB, LA, WS, wsz, n, nm)
            o = st * n
            _lanes_moments(nl, o, LS, LB, LA, KS)
            Q = carray(_at_ptr(KS, (o + N_RIGID + 2 * nm) * LANES), 2 * nm * LANES)
            if shared:
                slosh_rhs_lanes_shared(nm, nl, LM, S, Q, LA)
            else:
                slosh_rhs_lanes(nm, nl, LM, S, Q, LA, ls[_LS_T])
            _lanes_check(LA, act, nl)
            _lanes_slosh_out(nl, o, nm, LS, LA, KS)
        _lanes_update(n, nl, LS, XS, KS, HL)
        for l in range(nl):
            if act[l] == 0:
                continue
            b = rows[l]
            lim = P[b, P_BETA_LIMIT]
            sn = _lane_status(LS, n, l, lim)
            if sn == STATUS_OK and LB[_ix(LB_BMAX, l)] > lim:
                # an intermediate stage crossed the singular region: the step is meaningless
                sn = STATUS_BETA_SINGULAR
            if sn != STATUS_OK:
                status[l] = sn
                continue
            xo = _row1(XO, b)
            for i in range(N_RIGID):
                xo[i] = LS[_ix(i, l)]
        # lanes that did not run or failed keep their state: back into LS (rare), then LS is
        # the next substep's start for every lane
        for l in range(nl):
            if act[l] == 0 or status[l] != STATUS_OK:
                for i in range(n):
                    LS[_ix(i, l)] = XS[_ix(i, l)]
        _lanes_copy_rows(XS, 0, LS, 0, n, LANES)
    # end-of-step diagnostics, as in advance
    for l in range(nl):
        K, H, D, W = _lane_views(WS, l, wsz, n)
        xo = _row1(XO, rows[l])
        p = _row1(P, rows[l])
        for i in range(4 * nm):
            xo[X_SLOSH + i] = XS[_ix(N_RIGID + i, l)]
        if status[l] != STATUS_OK or nsub[l] == 0:
            engine_directions(xo, p, H)
        engine_forces(xo, p, H)
        act[l] = 1
        upd[l] = 1 if (p[P_MASS_UPDATE] <= 1.0 or status[l] != STATUS_OK) else 0
    _lanes_rhs_final(X, U, P, AT, MT, XO, rows, mrow, nl, act, upd, WS, wsz, ls, shared)
    for l in range(nl):
        K, H, D, W = _lane_views(WS, l, wsz, n)
        aux = _row1(AUX, rows[l])
        aux[A_STATUS] = status[l]
        for i in range(3):
            aux[A_FSPEC + i] = D[D_FSPEC + i]
            aux[A_OMEGA_DOT + i] = K[0, X_P + i]
            aux[A_MOMENT + i] = D[D_MOMENT + i]
            aux[A_COM + i] = H[H_COM + i]
        aux[A_MASS] = D[D_MASS]
        aux[A_INCL] = H[H_INCL]
        aux[A_AERO_OOR] = D[D_OOR]


@njit(cache=True)
def _mt_shares_plane(MT, m, nm):
    """Whether the slosh modes of mass-table row ``m`` all share one plane
    (:func:`~spaceplane_env.dynamics.slosh.modes_share_plane` on its direction block)."""
    o = 2 + int(MT[m, 0]) + int(MT[m, 1]) + 1 + 4 * nm
    return modes_share_plane(nm, MT[m, o : o + 6 * nm])


@njit(cache=True)
def run_lanes(X, U, P, AT, MT, MT_index, XO, AUX, b0, b1):
    """Vehicles b0 <= b < b1 with slosh states: those with slosh on in lockstep groups of up
    to LANES (:func:`_advance_lanes`), any with slosh off one by one (:func:`_advance_one`)."""
    n = X.shape[1]
    nm = slosh_n_modes(n)
    wsz = ws_size(n)
    nl_max = max(min(LANES, b1 - b0), 1)
    # one allocation for the lane arrays and the lanes' workspaces (a small batch steps in a
    # few microseconds; a dozen allocations per call showed in its time)
    r = n * LANES
    # sizes of the lane arrays in _LS_* order but T, then LB
    sizes = (14 * nm * LANES, r, r, 6 * r, N_LANE_ROWS * LANES, LANES, N_LB * LANES)
    n_t = lane_scratch_size(nm)
    n_lane = n_t
    for k in sizes:
        n_lane += k
    # zeroed: rows a lane never writes (frozen lanes) must not hold denormal or NaN garbage
    # that the vector loops would then compute on
    BUF = np.zeros(n_lane + nl_max * wsz)
    o = 0
    LM = carray(_at_ptr(BUF, o), sizes[0])
    o += sizes[0]
    LS = carray(_at_ptr(BUF, o), sizes[1])
    o += sizes[1]
    XS = carray(_at_ptr(BUF, o), sizes[2])
    o += sizes[2]
    KS = carray(_at_ptr(BUF, o), sizes[3])
    o += sizes[3]
    LA = carray(_at_ptr(BUF, o), sizes[4])
    o += sizes[4]
    HL = carray(_at_ptr(BUF, o), sizes[5])
    o += sizes[5]
    LB = carray(_at_ptr(BUF, o), sizes[6])
    o += sizes[6]
    T = carray(_at_ptr(BUF, o), n_t)
    o += n_t
    WS = carray(_at_ptr(BUF, o), nl_max * wsz)
    ls = (LM, LS, XS, KS, LA, HL, T, LB)
    IBUF = np.empty(8 * LANES + 2, np.int64)
    # two queues: vehicles whose slosh modes share one plane (queue 0) run the shared-plane
    # kernel, the others (queue 1) the general one; a vehicle's arithmetic depends on itself
    # only, not on its group. The calls pass run-time values for both queues: numba compiles a
    # callee once per argument types, and constant arguments are typed as literals (a compile
    # of the whole lockstep step for each).
    rows_q = carray(_at_ptr(IBUF, 0), (2, LANES))
    mrow_q = carray(_at_ptr(IBUF, 2 * LANES), (2, LANES))
    ints = carray(_at_ptr(IBUF, 4 * LANES), (4, LANES))
    cnt = carray(_at_ptr(IBUF, 8 * LANES), 2)
    cnt[0] = 0
    cnt[1] = 0
    m_last = -1
    q_last = 0
    # owner-less views of the batch arrays too: the lockstep loops pass them down at every
    # stage, and numba counts references on every array that has an owner
    Xv = carray(_row_ptr(X, 0), X.shape)
    Uv = carray(_row_ptr(U, 0), U.shape)
    Pv = carray(_row_ptr(P, 0), P.shape)
    ATv = carray(_row_ptr(AT, 0), AT.shape)
    MTv = carray(_row_ptr(MT, 0), MT.shape)
    XOv = carray(_row_ptr(XO, 0), XO.shape)
    AUXv = carray(_row_ptr(AUX, 0), AUX.shape)
    for b in range(b0, b1):
        m = b if MT_index is None else MT_index[b]
        if P[b, P_SLOSH_ON] == 0.0:
            # one at a time in the first lane's workspace (free between groups)
            K, H, D, W = _lane_views(WS, 0, wsz, n)
            _advance_one(
                _row1(X, b), _row1(U, b), _row1(P, b), _row2(AT, b), _row1(MT, m),
                _row1(XO, b), _row1(AUX, b), K, H, D, W,
            )  # fmt: skip
            continue
        if m != m_last:
            # the modes are constant per mass-table row (usually one row for the whole batch)
            m_last = m
            q_last = 0 if _mt_shares_plane(MT, m, nm) else 1
        q = q_last
        rows_q[q, cnt[q]] = b
        mrow_q[q, cnt[q]] = m
        cnt[q] += 1
        if cnt[q] == LANES:
            _advance_lanes(
                Xv, Uv, Pv, ATv, MTv, XOv, AUXv, rows_q[q], mrow_q[q], cnt[q], WS, wsz, ls,
                ints, q == 0,
            )  # fmt: skip
            cnt[q] = 0
    for q in range(2):
        if cnt[q] > 0:
            _advance_lanes(
                Xv, Uv, Pv, ATv, MTv, XOv, AUXv, rows_q[q], mrow_q[q], cnt[q], WS, wsz, ls,
                ints, q == 0,
            )  # fmt: skip
    keep_alive(IBUF)
    return keep_alive(BUF)


@njit(cache=True)
def _run_chunk(X, U, P, AT, MT, MT_index, XO, AUX, b0, b1):
    """Vehicles b0 <= b < b1 of the batch, one workspace for all (``MT_index`` None: vehicle b
    uses mass-table row b)."""
    n = X.shape[1]
    # lockstep only from two vehicles: a lone one is faster alone (the lane layout's copies
    # cost more than they save for one vehicle). The choice depends on the whole batch's size,
    # not on the rows of this chunk, so that thread counts do not change any result.
    if slosh_n_modes(n) > 0 and X.shape[0] > 1:
        return run_lanes(X, U, P, AT, MT, MT_index, XO, AUX, b0, b1)
    WS = np.zeros(ws_size(n))
    K, H, D, W = ws_views(WS, n)
    for b in range(b0, b1):
        if MT_index is None:
            m = b
        else:
            m = MT_index[b]
        advance_row(X, U, P, AT, MT, m, XO, AUX, b, K, H, D, W)
    return keep_alive(WS)


@njit(cache=True)
def step_batch_serial(X, U, P, AT, MT, XO, AUX):
    """Advance every vehicle of the batch by one control step, one after the other.

    Batch arrays are C-contiguous: X, XO (nb, n_x), U (nb, 7), P (nb, N_PARAM), AT (nb,
    n_alpha, AT_COLS), MT (nb, n_mt), AUX (nb, N_AUX)."""
    _run_chunk(X, U, P, AT, MT, None, XO, AUX, 0, X.shape[0])


# Parallel drivers: the batch is cut into contiguous chunks, each with its own workspaces
# (allocated once per chunk, not per vehicle): at least 16 chunks (one per vehicle below that),
# about 32 vehicles each in large batches. The chunk count must not depend on the thread count
# (numba.get_num_threads() in compiled code defeats the on-disk cache); vehicles are independent,
# so the result does not depend on the chunking.
PAR_MIN_CHUNKS = 16
PAR_CHUNK = 32


@njit(cache=True)
def _n_chunks(nb):
    nc = nb // PAR_CHUNK
    if nc < PAR_MIN_CHUNKS:
        nc = PAR_MIN_CHUNKS
    return nb if nc > nb else nc


@njit(cache=True, parallel=True)
def step_batch_parallel(X, U, P, AT, MT, XO, AUX):
    """Advance every vehicle of the batch by one control step, in parallel over the batch."""
    nb = X.shape[0]
    nc = _n_chunks(nb)
    for c in prange(nc):
        _run_chunk(X, U, P, AT, MT, None, XO, AUX, c * nb // nc, (c + 1) * nb // nc)


@njit(cache=True)
def step_batch_indexed_serial(X, U, P, AT, MT, MT_index, XO, AUX):
    """As :func:`step_batch_serial`, with vehicle b's mass-table row ``MT[MT_index[b]]``: a
    few distinct tables (~2 MB each) shared by a large batch."""
    _run_chunk(X, U, P, AT, MT, MT_index, XO, AUX, 0, X.shape[0])


@njit(cache=True, parallel=True)
def step_batch_indexed_parallel(X, U, P, AT, MT, MT_index, XO, AUX):
    """As :func:`step_batch_parallel`, with vehicle b's mass-table row ``MT[MT_index[b]]``."""
    nb = X.shape[0]
    nc = _n_chunks(nb)
    for c in prange(nc):
        _run_chunk(X, U, P, AT, MT, MT_index, XO, AUX, c * nb // nc, (c + 1) * nb // nc)


@njit(cache=True, nogil=True)
def step_rows_indexed(X, U, P, AT, MT, MT_index, XO, AUX, b0, b1):
    """As :func:`step_batch_indexed_serial` for vehicles b0 <= b < b1 only, without the GIL: the
    row-range driver of :func:`step_batch_threads` (one call per thread)."""
    _run_chunk(X, U, P, AT, MT, MT_index, XO, AUX, b0, b1)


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


@njit(cache=True)
def evaluate(x, u, P, AT, MT, apply_actuator, dx, D, H, slosh):
    """Model evaluation for the Python API: derivative ``dx``, diagnostics ``D``, held ``H``.

    ``apply_actuator`` replaces the gimbal angles by their saturated / stuck targets first (the
    ideal actuator's applied angles); otherwise the state's gimbal angles act. ``slosh``: None
    for a rigid vehicle (then the slosh code is not compiled), True with slosh states.
    """
    xa = x.copy()
    H[H_INCL] = 0.0
    if apply_actuator:
        for i in range(N_ENGINES):
            for k in range(2):
                xa[X_GIMBAL + 2 * i + k] = gimbal_target(u, P, i, k)
    engine_directions(xa, P, H)
    engine_forces(xa, P, H)
    n = x.shape[0]
    if slosh is None:
        if P[P_SLOSH_ON] != 0.0:
            raise ValueError("evaluate: a vehicle with slosh on needs slosh=True")
        W = None
    else:
        W = slosh_buffer(n)
        slosh_load(MT, W, slosh_n_modes(n))
    K = dx.reshape((1, n))
    _trig_base(xa, H)
    rhs_call(xa, u, P, AT, MT, H, np.bool_(True), K, np.int64(0), D, W)  # see _advance_one
