"""Row layout of the engine's structure-of-arrays buffers: ``B[row, vehicle]``, the vehicle index innermost.

One buffer holds, for each vehicle, its state, the true rotor thrusts, the policy's action, the inner loops'
memory (held setpoints, integrators), its physical parameters and the per-vehicle actuation trims, and the
outputs of the last step (cost, status). ``G`` holds what all vehicles share (controller gains, the nominal
vehicle the controllers believe in, cost weights). Module-level integers are compile-time constants for Numba.
"""

from __future__ import annotations

# ---------------------------------------------------------------------------------------------- planar
P_X = 0  #: [y, z, theta, vy, vz, omega] (m, m, rad, m/s, m/s, rad/s)
P_U = 6  #: true rotor thrusts [f1, f2] after the actuator, N
P_ACT = 8  #: the policy's normalized action, 2 entries in [-1, 1]
P_SP = 10  #: held attitude setpoint [F (N), theta (rad)]
P_RC = 12  #: held rotor command [f1, f2] (N), before the motor gain
P_PI = 14  #: position-loop integrals [y, z] (m/s^2)
P_RI = 16  #: rate-loop integral (rad/s^2)
P_MASS, P_INERTIA, P_ARM, P_GRAV, P_FMAX, P_GAIN = 17, 18, 19, 20, 21, 22  #: true vehicle (kg, kg m^2, m, m/s^2, N, 1)
P_FEXT = 23  #: world force [fy, fz], N
P_UREF = 25  #: true hover rotor thrust, N (the cost's input reference)
P_HOVER_CMD, P_ROTOR_SCALE = 26, 27  #: motor level: command = hover_cmd + a * rotor_scale (N)
P_F_HOVER, P_F_SPREAD = 28, 29  #: attitude level: F = f_hover + a0 * f_spread (N)
P_TPA = 30  #: position loop: thrust per unit acceleration, kg (trimmed mass)
P_COST, P_STATUS = 31, 32  #: last step's integrated cost and status (0 ok, 1 diverged)
P_ROWS = 33

# planar shared constants G[...]
PG_KP_ATT, PG_KP_RATE, PG_KI_RATE = 0, 1, 2
PG_INERTIA, PG_ARM, PG_FMAX = 3, 4, 5  #: nominal inertia, arm, per-rotor limit (controllers' belief)
PG_KP, PG_KI, PG_KD = 6, 8, 10  #: position PID gains [y, z] each
PG_ACC_LO, PG_ACC_HI = 12, 14  #: acceleration limits [y, z], m/s^2
PG_TILT_MAX, PG_TILT_RANGE, PG_WP_RANGE = 16, 17, 18  #: position-loop tilt limit, attitude action range (rad), m
PG_LAG, PG_GRAV, PG_THRUST_MAX = 19, 20, 21  #: actuator lag factor, nominal g, nominal total thrust limit (N)
PG_Q, PG_R = 22, 28  #: cost weights diag Q (6) and R (2)
PG_DIV = 30  #: divergence bound on |x|
PG_ROWS = 31
P_NREF = 4  #: reference rows per substep: [y, z, vy, vz]

# --------------------------------------------------------------------------------------------- 3D
Q_X = 0  #: [px, py, pz, vx, vy, vz, qw, qx, qy, qz, wx, wy, wz]
Q_U = 13  #: true rotor thrusts f1..f4, N
Q_ACT = 17  #: normalized action, up to 4 entries
Q_SP = 21  #: held setpoint [F (N), roll, pitch, yaw (rad)]
Q_RC = 25  #: held rotor command f1..f4 (N)
Q_PI = 29  #: position integrals [x, y, z]
Q_RI = 32  #: rate integrals [x, y, z]
Q_MASS, Q_IXX, Q_IYY, Q_IZZ, Q_ARM, Q_KT, Q_GRAV, Q_FMAX, Q_GAIN = 35, 36, 37, 38, 39, 40, 41, 42, 43
Q_FEXT = 44  #: world force [fx, fy, fz], N
Q_UREF = 47
Q_HOVER_CMD, Q_ROTOR_SCALE, Q_F_HOVER, Q_F_SPREAD, Q_TPA = 48, 49, 50, 51, 52
Q_COST, Q_STATUS = 53, 54
Q_ROWS = 55

QG_KP_ATT, QG_KP_RATE, QG_KI_RATE = 0, 3, 6  #: 3 each (roll, pitch, yaw)
QG_INERTIA = 9  #: nominal [ixx, iyy, izz]
QG_ARM, QG_KT, QG_FMAX = 12, 13, 14
QG_KP, QG_KI, QG_KD = 15, 18, 21  #: position PID gains [x, y, z] each
QG_ACC_LO, QG_ACC_HI = 24, 27
QG_TILT_MAX, QG_TILT_RANGE, QG_WP_RANGE, QG_YAW_RANGE = 30, 31, 32, 33
QG_LAG, QG_GRAV, QG_THRUST_MAX = 34, 35, 36
QG_Q, QG_R = 37, 49  #: diag Q (12, error state) and R (4)
QG_DIV = 53
QG_ROWS = 54
Q_NREF = 6  #: reference rows per substep: [x, y, z, vx, vy, vz]
