"""State estimation: linear and SDC Kalman filters."""

from .kalman import KalmanFilter, SDCKalmanFilter, dlqe, predict, update

__all__ = ["predict", "update", "KalmanFilter", "SDCKalmanFilter", "dlqe"]
