"""State estimation: linear and SDC Kalman filters, augmented models for unknown constant
inputs, and the weighing and vibration-measurement tools of thesis ch. 5."""

from .accelerometer import Accelerometer, VibrationObserver
from .acquisition import Acquisition, LoadCellSimulator
from .augment import augment_constant_inputs
from .filters import (
    PREFILTER_TAPS,
    THESIS_BANDPASS,
    Integrator,
    OffsetRemover,
    StateSpaceFilter,
    bandpass_design,
    fir_prefilter,
)
from .kalman import KalmanFilter, SDCKalmanFilter, dlqe, predict, update
from .metrics import (
    WeighingMetrics,
    band_entry_time,
    cycle_amplitude,
    cycle_frequency,
    final_error,
    overshoot,
    weighing_metrics,
)
from .weighing import (
    ESTIMATORS,
    QD_THESIS,
    MinMaxEstimator,
    compare_estimators,
    estimate_weight,
    minmax_step,
    qa,
    weight_filter,
)

__all__ = [
    "ESTIMATORS", "PREFILTER_TAPS", "QD_THESIS", "THESIS_BANDPASS",
    "Accelerometer", "Acquisition", "Integrator", "KalmanFilter", "LoadCellSimulator",
    "MinMaxEstimator", "OffsetRemover", "SDCKalmanFilter", "StateSpaceFilter",
    "VibrationObserver", "WeighingMetrics",
    "augment_constant_inputs", "band_entry_time", "bandpass_design", "compare_estimators",
    "cycle_amplitude", "cycle_frequency", "dlqe",
    "estimate_weight", "final_error", "fir_prefilter", "minmax_step", "overshoot", "predict",
    "qa", "update", "weighing_metrics", "weight_filter",
]
