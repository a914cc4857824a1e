"""Both methods on the SSL shooting grid: SADMP (eq. 13 per DoF) and the nearest-goal DMP.

Same demonstrations, same fitted model, same rollout code path, same kick seeds: the only
difference is ``method="sadmp"`` or ``method="nearest"`` in :meth:`sadmp.StyleAdaptiveDMP.
rollout`. The nearest baseline picks the principal goal with the smallest Euclidean distance in
(x, y, W) goal space (m and rad together, sadmp's definition).
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from sadmp import StyleAdaptiveDMP

from .demos import Demonstration, filter_demos
from .field import REDUCED_GRID, grid_point, grid_points, shooting_pose, start_pose
from .simulate import Outcome, SimulationError, Tolerances, check_path, kick, settle

__all__ = ["FIGURE9_GOALS", "METHODS", "ExperimentResult", "fit_model", "run_experiment"]

_log = logging.getLogger(__name__)

METHODS: tuple[str, ...] = ("sadmp", "nearest")
#: Goals whose reproduced trajectories the paper's Figure 9 projects into PCA space.
FIGURE9_GOALS: tuple[str, ...] = ("C1", "C2", "D2", "E2", "E3", "F3", "G3", "G4")
#: Rollout step, s. The rollout ends at t = τ (the demonstrations end at rest); no DMP time is
#: added after τ, because sadmp's forcing term drifts there; the robot's controller settles.
DT: float = 0.005
EXTRA_TIME: float = 0.0


@dataclass
class ExperimentResult:
    """Everything the JSON summary and the figures need.

    Attributes:
        summary: JSON-ready summary (see :func:`run_experiment`).
        paths: ``paths[method][name]`` = poses (T, 3) of the run to that ball, m and rad.
        model: The fitted model.
        demos: The demonstrations used.
    """

    summary: dict
    paths: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)
    model: StyleAdaptiveDMP | None = None
    demos: list[Demonstration] = field(default_factory=list)


def fit_model(demos: Sequence[Demonstration], seed: int = 0,
              n_kernels: int = 30) -> StyleAdaptiveDMP:
    """Filter, then PDM → shared-kernel DMPs on (x, y, W) (the style labels are not given)."""
    return StyleAdaptiveDMP(n_styles=2, n_kernels=n_kernels, seed=seed).fit(
        [(d.t, d.x) for d in filter_demos(list(demos))])


def _r(v: float) -> float:
    return float(round(float(v), 6))


def run_experiment(
    demos: Sequence[Demonstration],
    seed: int = 0,
    shots: int = 10,
    grid: str = "full",
    tol: Tolerances | None = None,
    progress: Callable[[int], None] | None = None,
) -> ExperimentResult:
    """Fit once, run both methods to every grid point, kick, and summarise.

    Args:
        demos: The demonstrations (20 for the paper's set-up).
        seed: Seed of k-means and of every kick (grid point i uses ``default_rng([seed, i])``
            for both methods).
        shots: Kicks per grid point.
        grid: ``"full"`` (53 points) or ``"reduced"`` (:data:`~.field.REDUCED_GRID`).
        tol: Success-rule and kick parameters.
        progress: Called with 1 after each (method, point) run.

    Returns:
        :class:`ExperimentResult`; ``summary`` holds per method the mean score in percent and
        per point the score (0 … shots), the failure reason and the path metrics, plus the
        PDM's explained variance and the Figure 9 style coordinates.

    Raises:
        SimulationError: ``grid`` is not ``"full"`` or ``"reduced"``.
    """
    tol = tol or Tolerances()
    if grid == "full":
        points = grid_points()
    elif grid == "reduced":
        points = [grid_point(n) for n in REDUCED_GRID]
    else:
        raise SimulationError(f"grid must be 'full' or 'reduced', got {grid!r}")
    model = fit_model(demos, seed=seed)
    start = start_pose()
    goals = np.stack([shooting_pose(p.position) for p in points])
    result = ExperimentResult({}, {m: {} for m in METHODS}, model, list(demos))
    methods: dict[str, dict] = {}
    for method in METHODS:
        roll = model.rollout(goals, x0=start, dt=DT, method=method, extra_time=EXTRA_TIME)
        per_point: dict[str, dict] = {}
        for i, p in enumerate(points):
            _, pose, vel = settle(roll.t, roll.x[i], roll.xd[i], goals[i])
            out: Outcome = check_path(pose, vel, p.position, tol)
            rng = np.random.default_rng([seed, i])
            score = kick(pose[-1], p.position, rng, shots, tol) if out.success else 0
            per_point[p.name] = {
                "score": score, "reason": out.reason, "min_clearance_m": _r(out.min_clearance),
                "position_error_m": _r(out.position_error),
                "heading_error_deg": _r(out.heading_error_deg),
                "final_speed_m_s": _r(out.final_speed), "peak_speed_m_s": _r(out.peak_speed),
            }
            result.paths[method][p.name] = pose
            if progress is not None:
                progress(1)
        scores = [v["score"] for v in per_point.values()]
        methods[method] = {
            "mean_score_percent": _r(100.0 * np.mean(scores) / shots),
            "n_failed_runs": sum(v["reason"] != "ok" for v in per_point.values()),
            "points": per_point,
        }
        _log.info("%s: mean score %.1f %%", method, methods[method]["mean_score_percent"])
    pdm = model.pdm_
    style: dict[str, dict[str, list[float]]] = {}
    fig9 = [n for n in FIGURE9_GOALS]
    tau = float(model.principal_durations_.mean())
    g9 = np.stack([shooting_pose(grid_point(n).position) for n in fig9])
    for method in METHODS:
        roll = model.rollout(g9, x0=start, duration=tau, dt=DT, method=method)
        emb = pdm.transform([(roll.t, roll.x[i]) for i in range(len(fig9))])
        style[method] = {n: [_r(emb[i, 0]), _r(emb[i, 1])] for i, n in enumerate(fig9)}
    balls = [d.ball for d in demos]
    labels = pdm.labels_.tolist()
    result.summary = {
        "seed": seed, "shots": shots, "grid": grid,
        "tolerances": {k: getattr(tol, k) for k in tol.__dataclass_fields__},
        "duration_s": _r(tau), "principal_goals": np.round(model.principal_goals, 6).tolist(),
        "methods": methods,
        "pdm": {
            "explained_variance_ratio": [_r(v) for v in pdm.explained_variance_ratio_],
            "first_two_percent": _r(100 * pdm.explained_variance_ratio_[:2].sum()),
            "labels": labels, "demo_balls": balls,
            "embedding": np.round(pdm.embedding_[:, :2], 6).tolist(),
        },
        "style_coordinates": style,
    }
    return result
