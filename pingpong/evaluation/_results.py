"""What one simulated ball produced: the record every metric, summary and plot reads."""

from dataclasses import dataclass, field

import numpy as np

__all__ = ["BallResult"]


@dataclass
class BallResult:
    """Outcome of one ball through the closed-loop strike simulation.

    Positions are in frame W (metres), times in seconds of simulated time from the ball's
    initial state. Optional fields are ``None`` when they do not apply (e.g. no hit).
    """

    id: str  # the ball's id (from the ball-state file, or generated)
    method: str  # one of pingpong.scenario.METHODS
    skipped_reason: str | None = None  # why the planner did not swing (None: it swung)
    face: str | None = None  # "forehand" or "backhand" at the final plan
    hit: bool = False  # the paddle touched the ball after exactly one bounce on the robot's half
    # A touch that is not a hit: "volley" (before the bounce) or "double_bounce" (after two).
    contact_fault: str | None = None
    t_hit_planned: float | None = None  # s, the impact time of the final (locked) plan
    t_contact: float | None = None  # s, when the paddle actually touched the ball
    p_WS_planned: list[float] | None = None  # m, predicted striking point of the final plan
    p_W_contact: list[float] | None = None  # m, ball centre at contact
    contact_offset_m: float | None = None  # m, ball centre to blade centre, in the blade plane
    returned: bool = False  # cleared the net and landed on the opponent's half
    net_cleared: bool = False  # crossed y = 0 above the net after the hit
    p_W_landing: list[float] | None = None  # m, first bounce after the hit
    landing_target: list[float] | None = None  # m, the return's target (the aim's)
    landing_error_m: float | None = None  # m, landing point to the target (x, y)
    planning_latency_s: list[float] = field(default_factory=list)  # wall-clock s, each plan
    n_plans: int = 0  # plans made (the first plus re-targets before the lock time)
    peak_torque_ratio: float = 0.0  # max over joints and time of |τ applied| / effort limit
    torque_over_limit: bool = False  # a commanded torque exceeded its limit (was saturated)
    style_coefficients: list[list[float]] | None = None  # eq. 13 coefficients (D, M), final plan
    pca_embedding: list[float] | None = None  # the final paddle path in the PDM's PCA space
    stance: list[float] | None = None  # m, the stepping base's offset (x, y of W), final plan
    base_travel_m: float | None = None  # m, path length of the stepping base during the ball
    peak_base_speed: float | None = None  # m/s, largest speed of the stepping base
    lean_deg: float | None = None  # deg, the lean of the final plan's stance (with a lean)
    # Camera samples up to the paddle's contact (all, without one) that the filter did not use:
    camera_dropouts: int = 0  # lost (non-finite)
    samples_gated: int = 0  # rejected by its gate (outliers, or far from the estimate)
    # Logs for plots and recordings (not written to the JSON summary).
    t_log: np.ndarray | None = None  # (T,) s
    p_WB_log: np.ndarray | None = None  # (T, 3) m, true ball
    p_WP_log: np.ndarray | None = None  # (T, 3) m, paddle centre
    # (K, 3) m, the final planned paddle path, in the nominal-stance frame (W - stance)
    p_WP_planned: np.ndarray | None = None
    base_log: np.ndarray | None = None  # (T, 2) m, the stepping base's offset (x, y of W)
