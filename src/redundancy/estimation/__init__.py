"""Attitude, heave and heave prediction from an IMU.

* :class:`ComplementaryFilter`: roll and pitch from gyro and accelerometer (thesis eq. 4.2-4.4),
  with gyro-bias estimation and Euler kinematics for use in a seaway.
* :func:`vertical_acceleration`, :func:`world_acceleration`: world-frame acceleration from
  specific force and attitude.
* :class:`SpringDamperHeave`: the thesis spring-damper heave estimator (sec. 4.2), the baseline.
* :class:`HighPassHeave`: double integration with a Butterworth high-pass.
* :class:`HeaveEstimator`: Kalman filter on an adaptive wave model with a bias state (the best).
* :class:`HeavePredictor`: heave (or pitch) over a horizon from an on-line autoregressive model.
* :class:`MotionReferenceUnit`: roll, pitch, yaw rate, heave, surge and sway (and velocities,
  delayed heave, forecasts with variances) from a six-axis IMU, told only the IMU grade.
* :mod:`.signals`: continuous-spectrum 6-DOF test signals and the tune/held-out grid.
* :func:`wiener_bound`, :func:`causal_bound`, :func:`prediction_bound`: the physical limits
  of heave estimation and prediction from a noisy accelerometer (``bounds``);
  :func:`line_fit_reference`: the efficient real-time estimate of a regular wave on a given
  record, the per-record reference.

Every estimator has a streaming ``update`` and a batch ``run`` that give the same numbers;
non-finite samples (dropouts) are bridged and flagged instead of entering the state.
"""

from .baseline import HighPassHeave, SpringDamperHeave
from .bounds import (
    causal_bound,
    fixed_lag_bound,
    heave_spectrum,
    line_fit_reference,
    prediction_bound,
    wiener_bound,
)
from .complementary import (
    ComplementaryFilter,
    accelerometer_attitude,
    vertical_acceleration,
    world_acceleration,
)
from .heave import HeaveEstimator, wave_component
from .mru import Forecast, MotionEstimate, MotionEstimates, MotionReferenceUnit
from .predictor import HeavePredictor

__all__ = [
    "ComplementaryFilter",
    "Forecast",
    "HeaveEstimator",
    "HeavePredictor",
    "HighPassHeave",
    "MotionEstimate",
    "MotionEstimates",
    "MotionReferenceUnit",
    "SpringDamperHeave",
    "accelerometer_attitude",
    "causal_bound",
    "fixed_lag_bound",
    "heave_spectrum",
    "line_fit_reference",
    "prediction_bound",
    "vertical_acceleration",
    "wave_component",
    "wiener_bound",
    "world_acceleration",
]
