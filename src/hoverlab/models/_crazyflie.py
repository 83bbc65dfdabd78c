"""Crazyflie 2.x numbers, each with its source, shared by the planar and the 3D presets."""

#: kg, Crazyflie 2.0 with battery. Förster, "System Identification of the Crazyflie 2.0 Nano
#: Quadrocopter", ETH Zurich, 2015, Table 2.
MASS = 0.027
#: kg*m^2, diagonal of the inertia tensor (Förster 2015, eq. 3.7, rounded).
IXX, IYY, IZZ = 1.395e-5, 1.436e-5, 2.173e-5
#: m, distance from the centre of mass to each rotor axis (Förster 2015, Table 2).
ARM = 0.046
#: m, rotor drag torque per unit thrust, k_M / k_F (Förster 2015, sec. 3.3).
TORQUE_PER_THRUST = 0.005964
#: N, maximum thrust of one motor: Bitcraze quotes ~60 g of total thrust for the 7x16 mm motors
#: (Crazyflie 2.1 datasheet), i.e. 0.147 N per motor; thrust-to-weight about 2.2. Förster's PWM
#: curve (hoverlab.crazyflie.PWM_TO_THRUST) gives 0.160 N at full PWM on a full battery.
ROTOR_THRUST_MAX = 0.147
#: m/s^2, standard gravity.
GRAVITY = 9.81
