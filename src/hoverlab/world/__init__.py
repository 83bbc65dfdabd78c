"""The world around the plant: constant wind, gusts, impulses (forces in N, world frame).

Model mismatch is the other half of "the world": give the loop a plant whose parameters differ from
the nominal ones the controllers were built with (``PlanarQuadrotorParams.replace(mass=...)``).
"""

from ._disturbances import ConstantWind as ConstantWind, Disturbance as Disturbance, Gusts as Gusts
from ._disturbances import Impulse as Impulse, SumOfDisturbances as SumOfDisturbances
