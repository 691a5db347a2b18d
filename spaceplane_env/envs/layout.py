"""The env's published array layouts: observation columns, allocation and reward rows.

Policies, wrappers and training code index observations through these names (the table of
:class:`spaceplane_env.envs.TVCAttitudeEnv` lists the same columns); the compiled step
(:mod:`spaceplane_env.envs._kernels`) reads and writes the same offsets.
"""

# Observation layout (see the class docstring of TVCAttitudeEnv for the table).
O_ANGLES = 0  # alpha, beta, sigma [rad]
O_RATES = 3  # p, q, r measured [rad/s]
O_OMEGA_DOT = 6  # angular acceleration measured [rad/s^2]
O_CMD = 9  # commanded alpha, beta, sigma [rad]
O_ERR = 12  # command - angle [rad] (sigma wrapped to [-pi, pi))
O_MACH = 15
O_QBAR = 16  # [Pa]
O_GIMBAL = 17  # actual gimbal angles eps_1, psi_1, ..., psi_3 [rad]
O_RCS = 23  # roll-thruster torque command / limit [-]
O_PREV = 24  # previous action (3, 7 or 10 entries, each in [-1, 1])
N_OBS_BASE = 24
# TVCAttitude-v1 appends, after the previous action: thrust_frac_1..3 (thrust over nominal, from
# the chamber-pressure sensors) and engine_cut_1..3 (1 for an engine commanded off)
N_OBS_V1 = 6

# Allocation constants per vehicle (thesis assignment, eq. 5.11 summed over engines).
AC_MMAX = 0  # 3: moment_max_b (x, y, z) [N m]
AC_DE = 3  # sum_i dM_y / d eps_i at zero command [N m / rad]
AC_M0Y = 4  # engines' pitch moment at zero command [N m]
AC_M0Z = 5  # engines' yaw moment at zero command [N m]
AC_DP = 6  # sum_i dM_z / d psi_i at zero command [N m / rad]
AC_LIM = 12  # 6: limits per u entry (eps_1, psi_1, ...) [rad]
AC_RCS = 18  # roll-thruster limit [N m]
N_AC = 19

# Reward / termination constants (one shared row).
RC_ANGLE_SCALE = 0  # [rad]
RC_W_TRACK = 1
RC_W_EFFORT = 2
RC_PENALTY = 3
RC_ERR_MAX = 4  # loss of control: |angle - command| [rad]
RC_RATE_MAX = 5  # loss of control: |p|, |q|, |r| [rad/s]
RC_N_EFFORT = 6  # the effort term's mean runs over the first this many actions (not the cutoffs)
N_RC = 7
