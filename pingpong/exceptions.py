"""Exception hierarchy of the pingpong package."""

from __future__ import annotations

__all__ = ["ModelError", "PingpongError", "ScenarioError", "UnreachablePoseError"]


class PingpongError(Exception):
    """Base class of every error raised by the pingpong package."""


class ScenarioError(PingpongError, ValueError):
    """A scenario file or field is invalid (the message names the field and the value)."""


class ModelError(PingpongError):
    """A model file is missing or does not have the expected structure."""


class UnreachablePoseError(PingpongError):
    """Inverse kinematics found no joint configuration for a requested paddle pose.

    Attributes:
        knot_index: Index of the failing knot in the requested trajectory (0 for a single pose).
        position_residual: Distance between the reached and the requested paddle centre [m].
        angle_residual: Angle between the reached and the requested face normal [rad].

    """

    def __init__(
        self, knot_index: int, position_residual: float, angle_residual: float, detail: str = ""
    ) -> None:
        self.knot_index = knot_index
        self.position_residual = position_residual
        self.angle_residual = angle_residual
        message = (
            f"paddle pose at knot_index={knot_index} is unreachable: position residual "
            f"{position_residual * 1e3:.2f} mm, normal angle residual "
            f"{angle_residual * 180.0 / 3.141592653589793:.2f} deg"
        )
        if detail:
            message += f" ({detail})"
        super().__init__(message)
