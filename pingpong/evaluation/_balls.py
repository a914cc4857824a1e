"""The balls of a scenario: its tagged ball source turned into ``(id, state)`` pairs."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from pingpong import ball
from pingpong.exceptions import ScenarioError
from pingpong.robot import paper_striking_points_W
from pingpong.scenario import Scenario, resolve_path

__all__ = ["balls_for"]


def balls_for(
    scenario: Scenario, override_file: str | Path | None = None, count: int | None = None
) -> list[tuple[str, dict]]:
    """The balls of a scenario.

    Args:
        scenario: The scenario (its ``balls`` source).
        override_file: A rally-format file that replaces the scenario's ball source (contract 3
            ``--balls``); read from its first record, ``incoming_only`` as in the scenario.
        count: Number of balls, replacing the source's ``count`` (None: keep it).

    Returns:
        ``(id, state)`` pairs in a deterministic order.

    Raises:
        ScenarioError: A generated source has no count, or its ranges give no valid flight.
    """
    source = scenario.balls
    n = source.count if count is None else count
    if n < 0:
        raise ScenarioError(f"count: must be >= 0, got {n}")
    incoming_only = source.incoming_only if isinstance(source, ball.RallyFile) else True
    if override_file is not None:
        return ball.file_balls(override_file, n, 0, incoming_only)
    if isinstance(source, ball.RallyFile):
        return ball.file_balls(resolve_path(source.file), n, source.first, source.incoming_only)
    if n == 0:
        raise ScenarioError(f"balls.count: !{type(source).__name__} needs a count > 0")
    if isinstance(source, ball.Launcher):
        generated = ball.launcher_balls(_with_count(source, n), scenario.ball, scenario.random_seed)
        return [(b.id, b.state) for b in generated]
    if isinstance(source, ball.PaperPoints):
        generated = ball.paper_point_balls(_with_count(source, n), paper_striking_points_W(),
                                      scenario.ball, scenario.random_seed)
        # Each ball is struck at its paper point: its hitting plane is the point's y.
        key = ball.STRIKE_PLANE_KEY
        return [(b.id, {**b.state, key: float(b.p_W_target[1])}) for b in generated]
    if isinstance(source, ball.Strokes):
        generated = ball.stroke_balls(_with_count(source, n), scenario.ball, scenario.random_seed)
        return [(b.id, b.state) for b in generated]
    raise ScenarioError(f"balls: {type(source).__name__} is not a known ball source")


def _with_count(source: ball.Launcher | ball.PaperPoints | ball.Strokes,
                n: int) -> ball.Launcher | ball.PaperPoints | ball.Strokes:
    return dataclasses.replace(source, count=n)
