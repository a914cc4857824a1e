"""What a rally produced, its JSON record, and the summary over rallies (contract 7)."""

from __future__ import annotations

import dataclasses
import statistics
from collections import Counter

import numpy as np

from pingpong.evaluation import json_vector

from ._referee import END_REASONS, SIDES, Hit, Referee

__all__ = ["RallyResult", "rally_record", "rally_summary"]


@dataclasses.dataclass
class RallyResult:
    """One rally.

    Attributes:
        id: The serve's id.
        hits: Returns that cleared the net and landed on the other half.
        ended_by: ``near``, ``far``, ``serve`` (the robot at fault) or None (no fault).
        end_reason: One of `pingpong.rally.END_REASONS`.
        end_detail: What the last receiver's planner did (its plans, its last failure).
        contacts: Every paddle contact, in order.
        chances: Balls that bounced legally on the near and the far robot's half.
        simulated_time_s: Simulated time of the rally [s].
        wall_time_s: Wall-clock time of its simulation [s].
        t_log: Times of the ball's log (T,) [s] (not written to the JSON).
        p_WB_log: The ball's positions (T, 3) [m] in W (not written to the JSON).
    """

    id: str
    hits: int
    ended_by: str | None
    end_reason: str
    end_detail: str
    contacts: list[Hit]
    chances: tuple[int, int]
    simulated_time_s: float
    wall_time_s: float
    t_log: np.ndarray | None = None
    p_WB_log: np.ndarray | None = None

    @classmethod
    def from_referee(cls, rally_id: str, referee: Referee, wall_time_s: float,
                     simulated_time_s: float, t_log: np.ndarray | None = None,
                     p_WB_log: np.ndarray | None = None) -> RallyResult:
        """The result of a finished rally from its referee."""
        ended_by, reason = referee.ended or (None, "timeout")
        return cls(str(rally_id), referee.returns, ended_by, reason, referee.detail,
                   list(referee.hits),
                   (referee.chances[0], referee.chances[1]), float(simulated_time_s),
                   float(wall_time_s), t_log, p_WB_log)


def rally_record(result: RallyResult) -> dict:
    """The JSON record of a rally: counts, who ended it and why, and every contact."""
    return {
        "id": result.id,
        "hits": int(result.hits),
        "ended_by": result.ended_by,
        "end_reason": result.end_reason,
        "end_detail": result.end_detail,
        "returns_near": sum(h.returned and h.by == 0 for h in result.contacts),
        "returns_far": sum(h.returned and h.by == 1 for h in result.contacts),
        "chances_near": int(result.chances[0]),
        "chances_far": int(result.chances[1]),
        "simulated_time_s": round(result.simulated_time_s, 4),
        "wall_time_s": round(result.wall_time_s, 3),
        "contacts": [{
            "by": SIDES[h.by],
            "t_s": round(h.t, 5),
            "p_W_contact": json_vector(h.p_W_contact),
            "target_W": json_vector(h.target_W),
            "landing_W": json_vector(h.landing_W),
            "returned": bool(h.returned),
            "landing_error_m": None if h.landing_error_m is None else round(h.landing_error_m,
                                                                            5),
            "planning_latency_median_s": (round(statistics.median(h.planning_latency_s), 6)
                                          if h.planning_latency_s else None),
        } for h in result.contacts],
    }


def _stat(values: list[float], fn) -> float | None:
    return round(float(fn(values)), 5) if values else None


def rally_summary(records: list[dict]) -> dict:
    """Rally length (median, mean, max), returns per robot, landing error, how rallies end.

    The hit and return rates are over the chances: every ball that bounced legally on a
    robot's half (the serve's included) is one chance for that robot to strike it.
    """
    hits = [r["hits"] for r in records]
    contacts = [c for r in records for c in r["contacts"]]
    errors = [c["landing_error_m"] for c in contacts if c["landing_error_m"] is not None]
    chances = sum(r["chances_near"] + r["chances_far"] for r in records)
    latencies = [c["planning_latency_median_s"] for c in contacts
                 if c["planning_latency_median_s"] is not None]
    reasons = Counter(r["end_reason"] for r in records)
    return {
        "rallies": len(records),
        "hits_median": _stat(hits, statistics.median),
        "hits_mean": _stat(hits, statistics.mean),
        "hits_max": max(hits) if hits else 0,
        "hits_min": min(hits) if hits else 0,
        "landing_error_median_m": _stat(errors, statistics.median),
        "landing_error_p90_m": _stat(errors, lambda v: np.percentile(v, 90)),
        "returns_near": sum(r["returns_near"] for r in records),
        "returns_far": sum(r["returns_far"] for r in records),
        "chances": chances,
        "hit_rate": round(len(contacts) / chances, 5) if chances else None,
        "return_rate": round(sum(hits) / chances, 5) if chances else None,
        "end_reasons": {k: reasons[k] for k in END_REASONS if reasons[k]},
        "ended_by": dict(Counter(str(r["ended_by"]) for r in records)),
        "planning_latency_median_s": _stat(latencies, statistics.median),
        "simulated_time_s": round(sum(r["simulated_time_s"] for r in records), 3),
        "wall_time_s": round(sum(r["wall_time_s"] for r in records), 3),
    }
