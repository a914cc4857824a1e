from ._camera import (
    CameraError,
    CameraMeasurements,
    CameraParams,
    measure,
    sample_camera,
)
from ._estimator import (
    BallEstimator,
    EstimatorParams,
    propagate_state,
)
from ._predictor import (
    PlaneCrossing,
    PredictorParams,
    StrikePrediction,
    cross_plane,
    fly_to_planes,
    predict_strike,
)

__all__ = [
    "BallEstimator",
    "CameraError",
    "CameraMeasurements",
    "CameraParams",
    "EstimatorParams",
    "PlaneCrossing",
    "PredictorParams",
    "StrikePrediction",
    "cross_plane",
    "fly_to_planes",
    "measure",
    "predict_strike",
    "propagate_state",
    "sample_camera",
]
