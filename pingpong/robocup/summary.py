"""JSON-ready records of one grid point and of one method: scores and their spread.

Per point the score k of n trials is reported with its binomial standard deviation at the
observed rate, √(n p̂ (1 − p̂)), p̂ = k/n (0 when every trial agrees), the count of each trial
outcome, and the distribution (min, median, max and every trial's value) of the kick margin at
the goal line and of the path's clearance to the ball. Per method: the mean score in percent,
its standard error √(Σᵢ p̂ᵢ(1 − p̂ᵢ)/n)/N · 100 (trial noise only, the grid points fixed), the
spread of the scores over the points and a histogram of the scores.
"""

from __future__ import annotations

import math

import numpy as np

from .simulate import Outcome
from .trials import TRIAL_OUTCOMES, Trials

__all__ = ["method_summary", "point_record", "rounded"]


def rounded(v: float) -> float:
    """``v`` as a float rounded to 1e-6."""
    return float(round(float(v), 6))


def _stats(values: np.ndarray) -> dict[str, float] | None:
    v = values[np.isfinite(values)]
    if v.size == 0:
        return None
    return {"min": rounded(v.min()), "median": rounded(np.median(v)), "max": rounded(v.max())}


def _listed(values: np.ndarray) -> list[float | None]:
    return [rounded(v) if math.isfinite(v) else None for v in values.tolist()]


def point_record(out: Outcome, trials: Trials) -> dict:
    """The record of one grid point: commanded-run check, score, spread and every trial.

    Args:
        out: Check of the commanded (noise-free) run.
        trials: The executed trials.

    Returns:
        A JSON-ready dict; lengths in m, angles in degrees, speeds in m/s.
    """
    n = len(trials.outcome)
    k = trials.score
    names, counts = np.unique(trials.outcome, return_counts=True)
    return {
        "score": k,
        "score_std": rounded(math.sqrt(n * (k / n) * (1 - k / n))),
        "trials": {str(a): int(c) for a, c in zip(names, counts, strict=True)},
        "kick_margin_m": _stats(trials.kick_margin),
        "trial_min_clearance_m": _stats(trials.min_clearance),
        "trial_outcomes": trials.outcome.tolist(),
        "trial_kick_margins_m": _listed(trials.kick_margin),
        "trial_min_clearances_m": _listed(trials.min_clearance),
        "reason": out.reason, "min_clearance_m": rounded(out.min_clearance),
        "position_error_m": rounded(out.position_error),
        "heading_error_deg": rounded(out.heading_error_deg),
        "final_speed_m_s": rounded(out.final_speed), "peak_speed_m_s": rounded(out.peak_speed),
    }


def method_summary(per_point: dict[str, dict], shots: int) -> dict:
    """The summary of one method over its grid points.

    Args:
        per_point: :func:`point_record` by grid point name.
        shots: Trials per point.

    Returns:
        A JSON-ready dict: ``mean_score_percent``, ``standard_error_percent``,
        ``score_std_over_points`` (goals), ``mean_score_std`` (mean binomial std, goals),
        ``n_points``, ``n_graded_points`` (0 < score < shots), ``n_zero_points``,
        ``n_full_points``, ``score_histogram`` (points per score 0 … shots),
        ``trial_outcomes`` (totals), ``n_failed_runs`` (commanded runs failing the check) and
        ``points``.
    """
    scores = np.array([v["score"] for v in per_point.values()])
    rate = scores / shots
    totals = {o: sum(v["trials"].get(o, 0) for v in per_point.values()) for o in TRIAL_OUTCOMES}
    return {
        "mean_score_percent": rounded(100.0 * rate.mean()),
        "standard_error_percent": rounded(
            100.0 * math.sqrt(float(np.sum(rate * (1 - rate))) / shots) / len(scores)),
        "score_std_over_points": rounded(scores.std()),
        "mean_score_std": rounded(np.mean([v["score_std"] for v in per_point.values()])),
        "n_points": len(scores),
        "n_graded_points": int(np.count_nonzero((scores > 0) & (scores < shots))),
        "n_zero_points": int(np.count_nonzero(scores == 0)),
        "n_full_points": int(np.count_nonzero(scores == shots)),
        "score_histogram": np.bincount(scores, minlength=shots + 1).tolist(),
        "trial_outcomes": {o: c for o, c in totals.items() if c},
        "n_failed_runs": sum(v["reason"] != "ok" for v in per_point.values()),
        "points": per_point,
    }
