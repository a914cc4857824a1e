"""Style-Adaptive Dynamic Movement Primitives (SADMP).

A reference implementation of Zhao, Xiong, Fang, Dai, "Generating a Style-adaptive Trajectory
from Multiple Demonstrations", Int. J. Adv. Robotic Systems 11:103, 2014,
DOI 10.5772/58723. numpy, scipy and scikit-learn only.

Glossary (the paper's symbols, and where they live):

=========  ===============================================================================
x, v       position and scaled velocity v = τẋ of one DoF (eq. 1–2) — :mod:`.system`
τ          temporal scaling factor = the movement duration in seconds
u          phase, τu̇ = −αu, u(t) = exp(−αt/τ) (eq. 3) — :mod:`.canonical`
α          canonical-system constant (default −ln 0.01: u(τ) = 0.01)
g, x₀      goal and start position
K, D       spring and damping constants (default K = 156.25, D = 2√K: critically damped)
f(u)       forcing term Σ wᵢψᵢ(u)u / Σψᵢ(u) (eq. 4) — :mod:`.kernels`
ψᵢ         Gaussian kernels exp(−hᵢ(u − cᵢ)²) (eq. 5), shared by every style of a DoF
f_target   learning target (eq. 6) — :meth:`.system.DMPSystem.forcing_target`
w_k        weights of the k-th principal trajectory, by least squares or LMS (eq. 7–8) —
           :mod:`.learning`
g_k, M     principal goals and number of styles; goal-to-style blend (eq. 9–13) —
           :mod:`.style`
PDM        Point Distribution Model: crop, resample, PCA, k-means (§4.1) — :mod:`.pdm`
(beyond)   options that generalize better (scaled metric, style count, local blend) —
           :mod:`.generalize`, :mod:`.stretch`; :meth:`StyleAdaptiveDMP.generalizing`
=========  ===============================================================================

Beyond the paper: a moving-target / final-velocity form (Kober et al. 2010, ICRA,
DOI 10.1109/ROBOT.2010.5509672; Mülling et al. 2013, IJRR, DOI 10.1177/0278364912472380),
a unit-quaternion orientation DMP (Koutras & Doulgeri 2020), exact (not Euler) integration,
batched rollouts, and save/load.
"""

from .canonical import DEFAULT_ALPHA, CanonicalSystem, time_grid
from .dmp import DMP, DMPRunner
from .exceptions import (
    EmptyStyleError,
    InvalidDemonstrationError,
    InvalidParameterError,
    ModelFileError,
    NotFittedError,
    SADMPError,
)
from .interpolation import minimum_jerk, slerp
from .io import load_model, save_model
from .kernels import GaussianKernels, KernelBank
from .learning import LMSReport, batch_lms, least_squares
from .pdm import PointDistributionModel
from .quaternion import QuaternionDMP, QuaternionRollout
from .sadmp import GENERALIZING, METHODS, StyleAdaptiveDMP
from .style import blend, style_coefficients
from .system import DEFAULT_K, DMPSystem, Rollout
from .transformation import QuinticCoefficients, quintic

__all__ = [
    "DEFAULT_ALPHA",
    "DEFAULT_K",
    "DMP",
    "DMPRunner",
    "DMPSystem",
    "CanonicalSystem",
    "EmptyStyleError",
    "GENERALIZING",
    "GaussianKernels",
    "InvalidDemonstrationError",
    "InvalidParameterError",
    "KernelBank",
    "LMSReport",
    "METHODS",
    "ModelFileError",
    "NotFittedError",
    "PointDistributionModel",
    "QuinticCoefficients",
    "QuaternionDMP",
    "QuaternionRollout",
    "Rollout",
    "SADMPError",
    "StyleAdaptiveDMP",
    "batch_lms",
    "blend",
    "least_squares",
    "load_model",
    "minimum_jerk",
    "quintic",
    "save_model",
    "slerp",
    "style_coefficients",
    "time_grid",
]
