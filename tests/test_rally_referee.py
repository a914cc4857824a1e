"""The rally's umpire on scripted ball events: who ends a rally, why, and what counts."""

from __future__ import annotations

import numpy as np
import pytest

from pingpong.ball import BallEvent
from pingpong.rally import FAR, NEAR, Referee


def _ev(kind: str, t: float, x: float, y: float, z: float = 0.02) -> BallEvent:
    return BallEvent(kind, t, np.array([x, y, z]))


def _exchange(n: int) -> list[BallEvent]:
    """A serve (far bounce, near bounce) and n returns that each land on the other half."""
    events = [_ev("table", 0.1, 0.0, 0.5), _ev("table", 0.4, 0.1, -0.6)]
    for k in range(n):
        y = -1.4 if k % 2 == 0 else 1.4  # the striker stands at its end
        events += [_ev("paddle", 0.7 + k, 0.2, y, 0.3),
                   _ev("table", 1.0 + k, 0.05 * k, 0.8 if k % 2 == 0 else -0.8)]
    return events


def test_returns_that_land_count_and_max_hits_stops_without_a_fault() -> None:
    ref = Referee(max_hits=3)
    hits = ref.update(_exchange(3))
    assert [h.by for h in hits] == [NEAR, FAR, NEAR]
    assert ref.returns == 3 and all(h.returned for h in hits)
    assert ref.ended == (None, "max_hits")
    # Chances: the serve (near) and the first two returns; the third lands as the rally stops.
    assert ref.chances == [2, 1]
    np.testing.assert_allclose(hits[1].landing_W, [0.05, -0.8, 0.02])


def test_a_second_bounce_on_the_receivers_half_is_the_receivers_miss() -> None:
    ref = Referee(max_hits=10)
    ref.update([*_exchange(1), _ev("table", 2.0, 0.0, 1.2)])
    assert ref.ended == ("far", "double_bounce")
    assert ref.returns == 1


@pytest.mark.parametrize(("last", "ended"), [
    (("net", 1.9, 0.0, 0.0, 0.1), ("far", "net")),  # the far robot's return into the net
    (("floor", 1.9, 0.0, -3.0, -0.76), ("far", "out")),  # past the table, no bounce
    (("table", 1.9, 0.0, 0.6), ("far", "own_half")),  # onto the striker's own half
])
def test_a_return_that_does_not_reach_the_other_half_is_the_strikers_fault(
        last: tuple, ended: tuple) -> None:
    ref = Referee(max_hits=10)
    ref.update([*_exchange(1), _ev("paddle", 1.7, 0.1, 1.4, 0.3), _ev(*last)])
    assert ref.ended == ended
    assert ref.returns == 1  # the near robot's return counted, the far one's did not


def test_striking_before_the_bounce_is_a_volley_and_the_floor_after_it_a_miss() -> None:
    volley = Referee(max_hits=10)
    volley.update([_ev("table", 0.1, 0.0, 0.5), _ev("paddle", 0.3, 0.0, -1.3, 0.3)])
    assert volley.ended == ("near", "volley")
    miss = Referee(max_hits=10)
    miss.update([_ev("table", 0.1, 0.0, 0.5), _ev("table", 0.4, 0.0, -0.6),
                 _ev("floor", 1.0, 0.0, -2.5, -0.76)])
    assert miss.ended == ("near", "miss") and miss.chances == [1, 0]


def test_events_are_read_once_and_nothing_after_the_end() -> None:
    ref = Referee(max_hits=10)
    events = _exchange(1)
    assert len(ref.update(events[:3])) == 1
    assert ref.update(events) == []  # the same contact is not reported twice
    events += [_ev("table", 2.0, 0.0, 1.2), _ev("paddle", 2.2, 0.0, 1.4, 0.3)]
    assert ref.update(events) == [] and ref.ended == ("far", "double_bounce")
    ref.stop("timeout")
    assert ref.ended == ("far", "double_bounce")
