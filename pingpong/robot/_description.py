"""What the rest of the pipeline needs to know about a robot, in one object.

A `RobotDescription` holds the robot section it came from and the geometry the planner and the
evaluation derive from it, all at the nominal stance (a stepping base's axes at zero): the
ready pose and posture, the comfortable striking point of each face, and the striking
workspace. `humanoid()` is the project's humanoid; its workspace is the result of an IK sweep
(`pingpong.robot.sweep_workspace`, both faces, normal toward +y of W): x -0.40 ... 0.80 m on the
plane y = -1.52 m at heights 0.08-0.60 m, and planes y = -1.75 ... -1.35 m. Any other arm's
geometry is derived by `describe_robot` (module `_derive`), cached per model file.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np
from pydrake.math import RigidTransform

from ._lean import LeanGeometry, lean_geometry
from ._model import (
    PAPER_STRIKING_POINTS_R,
    READY_N_FOREHAND_W,
    READY_P_WP,
    Face,
    p_W_from_R,
)
from ._spec import RobotSpec, SteppingParams

__all__ = ["RobotDescription", "StrikingWorkspace", "humanoid"]


@dataclass(frozen=True)
class StrikingWorkspace:
    """The box of striking points (ball centres) the robot reaches from its nominal stance.

    Attributes:
        y_W: The virtual hitting plane y = y_W of W on which ``x_W`` and ``z_W`` hold [m].
        x_W: Lateral range (min, max) of the striking point in W [m].
        z_W: Height range (min, max) of the ball centre above the table surface [m].
        y_range: Range (min, max) of y in W over which the box holds [m].

    """

    y_W: float
    x_W: tuple[float, float]
    z_W: tuple[float, float]
    y_range: tuple[float, float] = (np.nan, np.nan)

    @property
    def x_centre(self) -> float:
        """Centre x_c of the lateral range [m]."""
        return 0.5 * (self.x_W[0] + self.x_W[1])

    @property
    def half_width(self) -> float:
        """Half of the lateral range: reachable where |x - x_c| <= it [m]."""
        return 0.5 * (self.x_W[1] - self.x_W[0])

    def margin(self, p_W: np.ndarray) -> np.ndarray:
        """Signed distance of points inside the 3-D box to its nearest face [m] (< 0 outside).

        Args:
            p_W: Points, shape (..., 3) [m], W (nominal stance).

        Returns:
            Margins, shape (...,) [m].

        """
        p = np.asarray(p_W, dtype=float)
        lo = np.array([self.x_W[0], self.y_range[0], self.z_W[0]])
        hi = np.array([self.x_W[1], self.y_range[1], self.z_W[1]])
        return np.minimum(p - lo, hi - p).min(axis=-1)

    def describe(self) -> str:
        """The box in words, with its numbers (for summaries and messages)."""
        return (f"|x - {self.x_centre:.3f}| <= {self.half_width:.3f} m and "
                f"{self.z_W[0]:.3f} <= z <= {self.z_W[1]:.3f} m")


@dataclass(frozen=True)
class RobotDescription:
    """A robot as the pipeline sees it (geometry at the nominal stance).

    Attributes:
        name: A short name for reports.
        spec: The robot section (model, placement, paddle mount, base).
        ready_p_WP: Blade centre of the ready pose, shape (3,) [m], W.
        ready_n_forehand_W: Forehand-face normal at the ready pose, unit, shape (3,), W.
        posture: The IK's posture target (the ready posture's neighbourhood), shape (7,) [rad].
        seeds: Further seeds of the full IK, each shape (7,) [rad].
        comfort: Per face, the comfortable striking point (ball centre), shape (3,) [m], W.
        workspace: The striking box.
        key: Identifies the model file and section (the derivation cache's key; "humanoid").

    """

    name: str
    spec: RobotSpec
    ready_p_WP: np.ndarray = field(repr=False)
    ready_n_forehand_W: np.ndarray = field(repr=False)
    posture: np.ndarray = field(repr=False)
    seeds: tuple[np.ndarray, ...] = field(repr=False)
    comfort: dict[Face, np.ndarray] = field(repr=False)
    workspace: StrikingWorkspace
    key: str = "humanoid"

    @property
    def model_url(self) -> str:
        """The robot's model file (``package://`` URL or path)."""
        return self.spec.model

    @property
    def X_WR(self) -> RigidTransform:
        """Pose of the robot's base frame in W at the nominal stance."""
        return self.spec.X_WB.GetDeterministicValue()

    @property
    def stepping(self) -> SteppingParams | None:
        """The stepping base's limits, or None for a fixed base."""
        return self.spec.stepping if self.spec.base == "stepping" else None

    @functools.cached_property
    def lean(self) -> LeanGeometry | None:
        """The stepping base's lean, or None (a fixed base, or the lean off); read once."""
        return lean_geometry(self.spec)

    @property
    def reaction_time(self) -> float:
        """Time after the first prediction before the base may move [s] (0 when fixed)."""
        step = self.stepping
        return 0.0 if step is None else step.reaction_time


def humanoid(spec: RobotSpec | None = None) -> RobotDescription:
    """The project's humanoid: torso with a seven-DoF arm, the project's paddle (``models/``).

    Args:
        spec: Its robot section (only ``base`` and ``stepping`` may differ from the defaults);
            the default: a fixed base.

    """
    from ._kinematics import HUMANOID_SEEDS, Q_READY

    return RobotDescription(
        name="humanoid" if spec is None or spec.base == "fixed" else f"humanoid ({spec.base})",
        spec=spec or RobotSpec(),
        ready_p_WP=READY_P_WP.copy(),
        ready_n_forehand_W=READY_N_FOREHAND_W.copy(),
        posture=Q_READY.copy(),
        seeds=HUMANOID_SEEDS,
        # The paper's demonstrated striking points (Zhao et al. 2014, sec. 5.2): the forehand
        # point in front of the right shoulder, the backhand point in front of the chest.
        comfort={Face.FOREHAND: p_W_from_R(PAPER_STRIKING_POINTS_R["forehand"]),
                 Face.BACKHAND: p_W_from_R(PAPER_STRIKING_POINTS_R["backhand"])},
        workspace=StrikingWorkspace(y_W=-1.52, x_W=(-0.40, 0.80), z_W=(0.08, 0.60),
                                    y_range=(-1.75, -1.35)),
    )
