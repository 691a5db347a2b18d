"""Index layouts of the plant's flat arrays: state, control, parameter row, auxiliary outputs.

Everything the compiled kernel touches is a flat float64 array; these module-level integer
constants name the slots. Numba reads them as compile-time constants.

State vector ``x`` (all SI, body frame B of Appendix B: X forward, Y right wing, Z down)::

    0  alpha      angle of attack [rad]
    1  beta       sideslip angle [rad]
    2  sigma      bank angle [rad]
    3  p          roll rate about X_B [rad/s]
    4  q          pitch rate about Y_B [rad/s]
    5  r          yaw rate about Z_B [rad/s]
    6  used_ox    oxidizer mass expelled since the mass model's full state [kg]
    7  used_fuel  fuel mass expelled [kg]
    8..13         actual gimbal angles eps_1, psi_1, eps_2, psi_2, eps_3, psi_3 [rad]
                  (relative to each engine's gimbal zero; equal to the clipped command with the
                  ideal actuator, the lagged / rate-limited one otherwise)
    14 t          time since the start of the run [s] (drives the thrust-fluctuation fault)
    15..          slosh states (when slosh is on; their layout belongs to the slosh model)

Control vector ``u`` (7,)::

    0..5  gimbal commands eps_1, psi_1, eps_2, psi_2, eps_3, psi_3 [rad]
          engine 1 = upper, engines 2 and 3 = lower (mirrored in y), thesis numbering
    6     roll-thruster torque command about X_B [N m] (saturated at the RCS limit)

Auxiliary output row ``aux`` written by every step (state at the end of the step)::

    0      status: 0 ok, 1 |beta| beyond BETA_LIMIT (kinematics singular), 2 non-finite state
    1..3   specific force f_b = (thrust + aero force) / mass, body frame [m/s^2]
    4..6   angular acceleration omega_dot_b [rad/s^2]
    7..9   total external moment about the COM, body frame [N m]
    10     vehicle mass [kg]
    11..13 COM position, body frame [m]
    14     propellant inclination used by the mass model [rad]
    15     out-of-range flag of the aero table (1 when alpha was clamped at the table's end)
"""

# --- state -------------------------------------------------------------------------------------
X_ALPHA = 0
X_BETA = 1
X_SIGMA = 2
X_P = 3
X_Q = 4
X_R = 5
X_USED_OX = 6
X_USED_FUEL = 7
X_GIMBAL = 8  # 6 entries: eps_1, psi_1, eps_2, psi_2, eps_3, psi_3
X_TIME = 14
N_RIGID = 15  # slosh states start here
X_SLOSH = N_RIGID

# --- control -----------------------------------------------------------------------------------
N_ENGINES = 3
U_GIMBAL = 0  # 6 entries
U_RCS_X = 6
N_CONTROL = 7

# --- auxiliary outputs -------------------------------------------------------------------------
A_STATUS = 0
A_FSPEC = 1
A_OMEGA_DOT = 4
A_MOMENT = 7
A_MASS = 10
A_COM = 11
A_INCL = 14
A_AERO_OOR = 15
# the body rates at the end of each integration substep (what a rate gyro sampled at the
# integration step reads; TVCAttitude-v1's angular-acceleration sensor differentiates them):
# substep s in entries A_GYRO + 3 s .. + 2; substeps that did not run (an invalid state
# froze the vehicle, or fewer than N_GYRO_SAMPLES substeps) repeat the last valid rates
A_GYRO = 16
N_GYRO_SAMPLES = 8
N_AUX = A_GYRO + 3 * N_GYRO_SAMPLES

STATUS_OK = 0
STATUS_BETA_SINGULAR = 1
STATUS_NONFINITE = 2

# --- aero table (per vehicle: shape (n_alpha_max, AT_COLS)) ------------------------------------
# column 0: alpha knot [rad]; then per coefficient j: value at 1 + 2 j, d/dalpha at 2 + 2 j.
# Coefficients at fixed control-surface deflections (Table A.1), as
# spaceplane_env.aero.AeroDatabase.kernel_arrays builds them: forces in the aerodynamic frame,
# moments in the body frame about the moment reference point; CS, Cl, Cn are linear in beta
# (CS = CS0 + CS_beta beta, ...).
AC_CD = 0
AC_CL = 1
AC_CM = 2
AC_CS_BETA = 3
AC_CL_BETA = 4  # rolling moment derivative dCl/dbeta [1/rad]
AC_CN_BETA = 5
AC_CS0 = 6  # zero-sideslip side force, rolling and yawing moments (asymmetric deflections)
AC_CL0 = 7
AC_CN0 = 8
N_AERO_COEF = 9  # = the aero package's KERNEL_COEFFICIENTS (its kernel_arrays table is ours)
AT_COLS = 1 + 2 * N_AERO_COEF

# --- parameter row -----------------------------------------------------------------------------
P_MACH = 0
P_QBAR = 1  # dynamic pressure [Pa]
P_VEL = 2  # airspeed [m/s]
P_PA = 3  # ambient pressure [Pa] (thrust was evaluated at it)
P_SREF = 4  # [m^2]
P_BREF = 5  # [m]
P_CREF = 6  # [m]
P_MRP = 7  # 3 entries: moment reference point, body frame [m]
P_AERO_ON = 10  # 1.0 aero forces and moments on, 0.0 off
P_N_ALPHA = 11  # number of valid knots in the aero table
P_OF = 12  # oxidizer-to-fuel mass ratio of the engines' flow [-]
P_RCS_MAX = 13  # roll-thruster torque limit [N m]
P_RATE_LIMIT = 14  # gimbal rate limit [rad/s]; <= 0 means none
P_LAG_GAIN = 15  # 1 - exp(-dt / tau) of the first-order gimbal lag per substep; 1 = ideal
P_DT = 16  # integrator substep [s]
P_NSUB = 17  # substeps per control step
P_MASS_MODE = 18  # 0 constant COM / inertia (mass from used propellant); 1 mass-model tables
P_MASS_UPDATE = 19  # 0 mass properties at every RHS evaluation; 1 held over each substep
P_MASS_FULL = 20  # vehicle mass with zero propellant used [kg]
P_COM = 21  # 3 entries: COM for mass mode 0 [m]
P_J = 24  # 6 entries, inertia tensor entries J_xx, J_yy, J_zz, J_xy, J_xz, J_yz [kg m^2]
#             (tensor elements: J_xy = -int(x y dm), as in eq. 5.15), mass mode 0
P_MDIST = 30  # 3 entries: disturbance moment, body frame [N m]
P_SLOSH_ON = 33  # 1.0 slosh states active
P_INCL_MODE = 34  # 0 inclination from the specific force, 1 from alpha (the thesis's option)
P_BETA_LIMIT = 35  # |beta| above this sets STATUS_BETA_SINGULAR [rad]
P_USED_OX_MAX = 36  # oxidizer capacity [kg]: used mass saturates here (engines starve)
P_USED_FUEL_MAX = 37  # fuel capacity [kg]
P_ENG = 40  # engine blocks start here
ENG_STRIDE = 16
# fields inside an engine block
E_POS = 0  # 3 entries: engine gimbal point, body frame [m]
E_EPS0 = 3  # gimbal zero elevation [rad]
E_PSI0 = 4  # gimbal zero azimuth [rad]
E_THRUST = 5  # nominal thrust at the design point [N]
E_MDOT = 6  # nominal mass flow [kg/s]
E_SCALE = 7  # thrust (and mass-flow) scale: 1 nominal, 0 engine out
E_FLUCT_AMP = 8  # relative amplitude of the sinusoidal thrust fluctuation [-]
E_FLUCT_OMEGA = 9  # angular frequency 2 pi / period [rad/s]; 0 means no fluctuation
E_FLUCT_PHASE = 10  # [rad]
E_STUCK = 11  # 1.0: gimbal stuck at (E_STUCK_EPS, E_STUCK_PSI), commands ignored
E_STUCK_EPS = 12  # [rad], relative to gimbal zero
E_STUCK_PSI = 13
E_EPS_MAX = 14  # gimbal limit in elevation, symmetric [rad]
E_PSI_MAX = 15  # gimbal limit in azimuth [rad]
N_PARAM = P_ENG + N_ENGINES * ENG_STRIDE

STATE_NAMES = (
    "alpha",
    "beta",
    "sigma",
    "p",
    "q",
    "r",
    "used_ox",
    "used_fuel",
    "eps_1",
    "psi_1",
    "eps_2",
    "psi_2",
    "eps_3",
    "psi_3",
    "t",
)
CONTROL_NAMES = ("eps_1", "psi_1", "eps_2", "psi_2", "eps_3", "psi_3", "m_rcs_x")


def engine_slot(engine: int, field: int) -> int:
    """Index in the parameter row of ``field`` of engine ``engine`` (1-based, thesis numbering)."""
    if engine not in (1, 2, 3):
        raise ValueError(f"engine must be 1, 2 or 3 (thesis numbering), got {engine!r}")
    return P_ENG + (engine - 1) * ENG_STRIDE + field
