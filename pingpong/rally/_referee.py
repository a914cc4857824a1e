"""The umpire of a rally: it follows the ball's events and says who ended the rally and why.

Two robots: ``near`` (index 0, at y < 0 of W) and ``far`` (index 1, at y > 0). The serve comes
to the near robot after its bounce on the server's (far) half. Rules (ITTF, as far as two
robots need them):

- a robot must let the ball bounce once on its half before it strikes it (else ``volley``);
- a return must land on the other half first: into the net is ``net``, onto the striker's own
  half ``own_half``, past the table ``out``;
- the receiver misses when the ball bounces twice on its half (``double_bounce``) or reaches
  the floor after its bounce (``miss``);
- the rally stops without a fault at ``max_hits`` returns that landed (``max_hits``) or when
  its simulated time runs out (``timeout``).

``ended_by`` is the robot at fault (``near`` or ``far``), ``serve`` for a serve that was not
legal by our physics, or None (``max_hits``, ``timeout``).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from pingpong.ball import BallEvent

__all__ = ["END_REASONS", "FAR", "NEAR", "SIDES", "Hit", "Referee"]

NEAR, FAR = 0, 1
SIDES = ("near", "far")
END_REASONS = ("volley", "net", "own_half", "out", "double_bounce", "miss", "max_hits",
               "timeout")


def _side(p_WB: np.ndarray) -> int:
    """The half (NEAR, FAR) a point of W is over."""
    return NEAR if p_WB[1] < 0.0 else FAR


@dataclasses.dataclass
class Hit:
    """One paddle contact of a rally.

    Attributes:
        by: The striking robot (NEAR or FAR).
        t: Contact time [s].
        p_W_contact: Ball centre at the contact (3,) [m], W.
        target_W: The striker's landing target (3,) [m], W (set by the rally).
        landing_W: The first bounce after the contact (3,) [m], W, if on the other half.
        returned: The ball landed on the other half.
        planning_latency_s: Wall-clock time of each plan of this strike [s].
    """

    by: int
    t: float
    p_W_contact: np.ndarray
    target_W: np.ndarray | None = None
    landing_W: np.ndarray | None = None
    returned: bool = False
    planning_latency_s: tuple[float, ...] = ()

    @property
    def landing_error_m(self) -> float | None:
        """Horizontal distance from the landing to the target [m] (None: no landing)."""
        if self.landing_W is None or self.target_W is None:
            return None
        return float(np.hypot(*(self.landing_W[:2] - self.target_W[:2])))


class Referee:
    """Follows one rally's ball events (`update` with the ball system's event list).

    Args:
        max_hits: Returns that landed after which the rally stops.
    """

    def __init__(self, max_hits: int) -> None:
        self.max_hits = max_hits
        self.receiver = NEAR  # whom the ball in flight goes to
        self.bounces = 0  # on the receiver's half since the last contact (or the serve)
        self.striker: int | None = None  # who struck the ball in flight (None: the server)
        self.hits: list[Hit] = []
        self.chances = [0, 0]  # balls that bounced legally on each robot's half
        self.ended: tuple[str | None, str] | None = None  # (ended_by, reason)
        self.detail = ""  # what the last receiver's planner said (set by the rally)
        self._seen = 0

    @property
    def returns(self) -> int:
        """Returns that landed on the other half."""
        return sum(h.returned for h in self.hits)

    def update(self, events: list[BallEvent]) -> list[Hit]:
        """Take the events not seen yet; return the new contacts (in order).

        Args:
            events: Every event of the ball so far (the ball system's list).

        Returns:
            The contacts among the new events.
        """
        new: list[Hit] = []
        for event in events[self._seen:]:
            if self.ended is not None:
                break
            hit = self._on_event(event)
            if hit is not None:
                new.append(hit)
        self._seen = len(events)
        return new

    def stop(self, reason: str) -> None:
        """End the rally without a fault (``timeout``), unless it has ended."""
        if self.ended is None:
            self.ended = (None, reason)

    def _end(self, who: int | None, reason: str) -> None:
        self.ended = ("serve" if who is None else SIDES[who], reason)

    def _on_event(self, event: BallEvent) -> Hit | None:
        p = np.asarray(event.p_WB, float)
        if event.kind == "paddle":
            return self._on_contact(event.t, p)
        if event.kind == "table":
            self._on_bounce(_side(p), p)
        elif event.kind == "net":
            self._end(self.receiver if self.bounces else self.striker, "miss" if self.bounces
                      else "net")
        elif event.kind == "floor":
            self._end(self.receiver if self.bounces else self.striker, "miss" if self.bounces
                      else "out")
        return None

    def _on_contact(self, t: float, p: np.ndarray) -> Hit | None:
        by = _side(p)
        if by != self.receiver or self.bounces == 0:
            self._end(by, "volley")
            return None
        hit = Hit(by, float(t), p.copy())
        self.hits.append(hit)
        self.striker, self.receiver, self.bounces = by, 1 - by, 0
        return hit

    def _on_bounce(self, side: int, p: np.ndarray) -> None:
        if side != self.receiver:
            if self.striker is not None:  # (a serve bounces on the server's half first)
                self._end(self.striker, "own_half")
            return
        self.bounces += 1
        if self.bounces == 2:
            self._end(self.receiver, "double_bounce")
            return
        if self.striker is not None:
            self.hits[-1].landing_W = p.copy()
            self.hits[-1].returned = True
            if self.returns >= self.max_hits:
                self.stop("max_hits")  # (the receiver gets no chance at this ball)
                return
        self.chances[self.receiver] += 1
