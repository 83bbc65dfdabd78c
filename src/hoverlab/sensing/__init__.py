"""Sensing and estimation: sensors with rate, noise, bias and latency; Kalman and complementary filters."""

from ._estimators import ComplementaryFilter as ComplementaryFilter, KalmanFilter as KalmanFilter
from ._estimators import PerfectEstimator as PerfectEstimator
from ._sensors import Accelerometer as Accelerometer, Gyro as Gyro, MotionCapture as MotionCapture
from ._sensors import Sensor as Sensor
