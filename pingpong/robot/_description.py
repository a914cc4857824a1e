"""What the rest of the pipeline needs to know about a robot, in one object.

A `RobotDescription` names the robot's model and placement and carries the geometry that the
planner and the evaluation derive from it: the ready pose and the striking workspace on the
virtual hitting plane. `humanoid()` is the project's humanoid arm; its workspace is the result
of an IK sweep of that arm (both faces, paddle normal toward +y of W) on the plane
y = -1.52 m of W at heights 0.1-0.55 m.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pydrake.math import RigidTransform

from ._model import (
    ARM_JOINT_NAMES,
    ARM_URL,
    PADDLE_BODY_NAME,
    READY_N_FOREHAND_W,
    READY_P_WP,
    X_WR,
)

__all__ = ["RobotDescription", "StrikingWorkspace", "humanoid"]


@dataclass(frozen=True)
class StrikingWorkspace:
    """The box of striking points (ball centres) the robot reaches on a hitting plane.

    Attributes:
        y_W: The plane y = y_W of W on which the box was swept [m].
        x_W: Lateral range (min, max) of the striking point in W [m].
        z_W: Height range (min, max) of the ball centre above the table surface [m].

    """

    y_W: float
    x_W: tuple[float, float]
    z_W: tuple[float, float]

    @property
    def x_centre(self) -> float:
        """Centre x_c of the lateral range [m]."""
        return 0.5 * (self.x_W[0] + self.x_W[1])

    @property
    def half_width(self) -> float:
        """Half of the lateral range: reachable where |x - x_c| <= it [m]."""
        return 0.5 * (self.x_W[1] - self.x_W[0])

    def describe(self) -> str:
        """The box in words, with its numbers (for summaries and messages)."""
        return (f"|x - {self.x_centre:.3f}| <= {self.half_width:.3f} m and "
                f"{self.z_W[0]:.3f} <= z <= {self.z_W[1]:.3f} m")


@dataclass(frozen=True)
class RobotDescription:
    """A robot as the pipeline sees it.

    Attributes:
        name: A short name for reports.
        model_url: The robot's model file (``package://`` URL or path).
        X_WR: Pose of the robot base frame R in W.
        arm_joints: The seven arm joints, root to tip (the order of q, v and tau).
        paddle_body: The body whose frame is the paddle frame P.
        ready_p_WP: Blade centre of the ready pose, shape (3,) [m], W.
        ready_n_forehand_W: Forehand-face normal at the ready pose, unit, shape (3,), W.
        workspace: The striking box on the hitting plane.

    """

    name: str
    model_url: str
    X_WR: RigidTransform
    arm_joints: tuple[str, ...]
    paddle_body: str
    ready_p_WP: np.ndarray = field(repr=False)
    ready_n_forehand_W: np.ndarray = field(repr=False)
    workspace: StrikingWorkspace


def humanoid() -> RobotDescription:
    """The project's humanoid: torso with a seven-DoF arm and paddle (``models/arm``)."""
    return RobotDescription(
        name="humanoid",
        model_url=ARM_URL,
        X_WR=X_WR,
        arm_joints=ARM_JOINT_NAMES,
        paddle_body=PADDLE_BODY_NAME,
        ready_p_WP=READY_P_WP.copy(),
        ready_n_forehand_W=READY_N_FOREHAND_W.copy(),
        workspace=StrikingWorkspace(y_W=-1.52, x_W=(-0.40, 0.80), z_W=(0.08, 0.60)),
    )
