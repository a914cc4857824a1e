"""Where returns are aimed: every rule's target stays on the opponent's half, within margins."""

from __future__ import annotations

import numpy as np
import pytest

from pingpong.ball import TABLE_HALF_LENGTH, TABLE_HALF_WIDTH
from pingpong.exceptions import ScenarioError
from pingpong.strike import AIM_KINDS, AimParams, aim_target

_FIXED = [0.0, 0.8, 0.0]


@pytest.mark.parametrize("kind", AIM_KINDS)
def test_every_target_keeps_the_margins(kind: str) -> None:
    params = AimParams(kind=kind, margin=0.12, side_x=TABLE_HALF_WIDTH - 0.12,
                       region_min=[-0.6, 0.2], region_max=[0.6, 1.2]).validate()
    rng = np.random.default_rng(0)
    for opp_x in np.linspace(-0.8, 0.8, 9):
        x, y, z = aim_target(params, _FIXED, rng, opp_x, opp_x)
        assert abs(x) <= TABLE_HALF_WIDTH - 0.12 + 1e-12
        assert 0.12 - 1e-12 <= y <= TABLE_HALF_LENGTH - 0.12 + 1e-12
        assert z == 0.0


def test_random_targets_are_seeded_and_fill_the_region() -> None:
    params = AimParams(kind="random", region_min=[-0.4, 0.4], region_max=[0.3, 1.0])
    draw = [aim_target(params, _FIXED, np.random.default_rng(5), 0.0, 0.0) for _ in range(2)]
    np.testing.assert_array_equal(draw[0], draw[1])
    rng = np.random.default_rng(1)
    pts = np.array([aim_target(params, _FIXED, rng, 0.0, 0.0) for _ in range(400)])
    assert pts[:, 0].min() >= -0.4 and pts[:, 0].max() <= 0.3
    assert pts[:, 1].min() >= 0.4 and pts[:, 1].max() <= 1.0
    assert np.ptp(pts[:, 0]) > 0.6 and np.ptp(pts[:, 1]) > 0.5  # not one point


def test_rules_follow_the_opponent() -> None:
    rng = np.random.default_rng(0)
    fore = AimParams(kind="forehand", side_x=0.4)
    assert aim_target(fore, _FIXED, rng, -0.3, 0.5)[0] == pytest.approx(-0.4)
    away = AimParams(kind="away", side_x=0.4)
    assert aim_target(away, _FIXED, rng, 0.0, 0.5)[0] == pytest.approx(-0.4)
    assert aim_target(away, _FIXED, rng, 0.0, -0.5)[0] == pytest.approx(0.4)
    np.testing.assert_array_equal(aim_target(AimParams(), _FIXED, rng, 0.0, 0.0), _FIXED)


@pytest.mark.parametrize(("changes", "message"), [
    ({"kind": "lob"}, r"AimParams\.kind: must be one of fixed, random, forehand, away, got 'lob'"),
    ({"margin": 0.6}, r"AimParams\.margin: must be in \[0, 0.5\) m, got 0.6"),
    ({"side_x": 0.9}, r"AimParams\.side_x: must be in \[0, 0.662\] m .*got 0.9"),
    ({"region_max": [0.5, 1.5]}, r"AimParams\.region_max: .*got \[0.5, 1.5\]"),
    ({"region_min": [0.2, 0.5], "region_max": [0.1, 0.9]},
     r"AimParams\.region_min: must not exceed AimParams\.region_max"),
])
def test_bad_aim_fields_are_named(changes: dict, message: str) -> None:
    with pytest.raises(ScenarioError, match=message):
        AimParams(**changes)
