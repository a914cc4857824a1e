"""The scenario's ``robot:`` section (contract 6 of docs/design.md): which arm, where, and its base.

``RobotSpec`` is what a user writes; `pingpong.robot.describe_robot` turns it into the
`RobotDescription` the pipeline uses (model checks, derived ready pose and workspace). The
defaults are the project's humanoid on a fixed base.

Footwork (``base: stepping``): two actuated prismatic axes under the robot's base frame, one
across the table (x of W) and a shorter one along it (y of W). Their default limits are a human
player's side-step: 2 m/s and 10 m/s^2 across give the 1.60 m in 1.0 s from a standing start
that Letts measured sideways ("How to improve your footwork speed in table tennis",
About.com, 2008: 0.2 s accelerating, 0.6 s at 2 m/s, 0.2 s braking); force-plate studies of
the chasse step measure a mean lateral ground reaction force of 0.46 +- 0.29 body weights
(Yu et al., "Comparison of kinetic characteristics of footwork during stroke in table tennis:
cross-step and chasse step", JoVE 2021, doi:10.3791/62571), so 10 m/s^2 is near the upper end
of what players use. Along the table the axis is shorter and slower (half the speed and
acceleration). A gantry is the same mechanism with other limits.

The lean (``stepping.lean_range_deg``, off unless a scenario sets it): a model with the two
``lean_joints`` (the humanoid: the waist pitch and the shoulder girdle that pitches back by as
much) leans its trunk forward, so that the arm's mount moves level, h sin(theta) forward and
h (1 - cos(theta)) down (h the girdle's height above the waist), over the table for balls that
the step alone does not reach. Its speed and acceleration limits are our choice, not a
measurement: 2 rad/s and 10 rad/s^2 lean 30 deg in 0.46 s. Where the lean is off, the lean
joints are welded at zero.
"""

from __future__ import annotations

import copyreg
from dataclasses import dataclass, field

import numpy as np
from pydrake.common.schema import Rotation, Transform
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed

from pingpong._validation import Checked, param
from pingpong.exceptions import ScenarioError

__all__ = ["BASE_KINDS", "HUMANOID_URL", "PADDLE_URL", "RobotSpec", "SteppingParams"]

HUMANOID_URL = "package://pingpong_models/arm/humanoid_arm.urdf"
PADDLE_URL = "package://pingpong_models/paddle/paddle.urdf"
BASE_KINDS = ("fixed", "stepping")


def _load_transform(text: str) -> Transform:
    return yaml_load_typed(schema=Transform, data=text)


# Scenarios go to worker processes by pickle; a schema Transform pickles as its YAML.
copyreg.pickle(Transform, lambda X: (_load_transform, (yaml_dump_typed(X),)))


def _transform(translation: list[float], rpy_deg: list[float]) -> Transform:
    X = Transform()
    X.translation = translation
    X.rotation = Rotation()
    X.rotation.set_rpy_deg(rpy_deg)
    return X


def _humanoid_X_WB() -> Transform:
    """The humanoid's base R in W: 0.45 m right of the table centre line, 2 m behind its centre."""
    return _transform([0.45, -2.00, -0.15], [0.0, 0.0, 90.0])


def _humanoid_X_FH() -> Transform:
    """The humanoid's shakehand grip: the paddle's handle frame H in the hand."""
    return _transform([0.0, 0.017677669529663688, -0.017677669529663688], [90.0, 45.0, 90.0])


@dataclass
class SteppingParams(Checked):
    """Limits of a stepping base's two prismatic axes (sources in the module docstring).

    Offsets are of the base frame from its pose ``X_WB`` (the nominal stance), in W.
    """

    _error = ScenarioError

    # m, across (x of W)
    x_range: list[float] = param([-1.0, 1.0], length=2, ge=-3.0, le=3.0, unit="m")
    # m, along (y of W): back from and toward the table (the arm's IK scene holds the base at
    # the stance, so its distance constraints see the table where it is).
    y_range: list[float] = param([-0.3, 0.3], length=2, ge=-3.0, le=3.0, unit="m")
    v_max_x: float = param(2.0, gt=0.0, le=20.0, unit="m/s")  # across (Letts 2008)
    # m/s^2 across (Letts 2008; Yu et al. 2021)
    a_max_x: float = param(10.0, gt=0.0, le=200.0, unit="m/s^2")
    v_max_y: float = param(1.0, gt=0.0, le=20.0, unit="m/s")  # along
    a_max_y: float = param(5.0, gt=0.0, le=200.0, unit="m/s^2")  # along
    # kg moved by the axes besides the robot's own model (legs and hips)
    mass: float = param(18.0, ge=0.0, le=1000.0, unit="kg")
    # -, the axes' force limits are this times (mass + robot) times their acceleration limit.
    force_margin: float = param(2.0, ge=1.0, le=100.0)
    # deg, the lean's range ([0, 0]: no lean; the lean joints are then welded at zero).
    lean_range_deg: list[float] = param([0.0, 0.0], length=2, ge=-45.0, le=45.0, unit="deg")
    lean_v_max: float = param(2.0, gt=0.0, le=20.0, unit="rad/s")  # chosen, module docstring
    # rad/s^2 (chosen, module docstring)
    lean_a_max: float = param(10.0, gt=0.0, le=500.0, unit="rad/s^2")
    # The waist joint, then the girdle joint that the controller holds at minus the waist's.
    lean_joints: list[str] = param(["waist_pitch", "shoulder_girdle"])
    # s, the stance is reached this long before the impact
    settle_time: float = param(0.05, ge=0.0, le=1.0, unit="s")
    # s after the first prediction before the base can move
    reaction_time: float = param(0.05, ge=0.0, le=1.0, unit="s")

    def _check_more(self) -> None:
        """Each range holds the nominal stance (0); a lean names its two joints."""
        for name in ("x_range", "y_range", "lean_range_deg"):
            value = getattr(self, name)
            if not value[0] <= 0.0 <= value[1]:
                raise ScenarioError(f"SteppingParams.{name}: must hold 0 (the nominal stance) "
                                    f"as [min, max] with min <= 0 <= max, got {value}")
        if self.leans and len(self.lean_joints) != 2:
            raise ScenarioError(f"SteppingParams.lean_joints: needs the waist and the girdle "
                                f"joint, got {self.lean_joints}")

    @property
    def leans(self) -> bool:
        """Whether the lean is on (its range is not [0, 0])."""
        return self.lean_range_deg[0] < 0.0 or self.lean_range_deg[1] > 0.0

    @property
    def lean_range(self) -> tuple[float, float]:
        """The lean's range [rad]."""
        lo, hi = self.lean_range_deg
        return float(np.deg2rad(lo)), float(np.deg2rad(hi))


@dataclass
class RobotSpec(Checked):
    """A robot: a seven-DoF arm model, its placement, its paddle mount and its base."""

    _error = ScenarioError

    model: str = param(HUMANOID_URL)  # URDF, SDFormat or MuJoCo XML file, or a package:// URL
    base_frame: str = param("base")  # the model's frame placed at X_WB
    X_WB: Transform = field(default_factory=_humanoid_X_WB)  # pydrake.common.schema.Transform
    # The seven arm joints, root to tip; empty: the revolute joints from base_frame to
    # paddle_frame, if seven (the other moving joints are locked at their defaults).
    arm_joints: list[str] = param([])
    paddle_frame: str = param("hand")  # the model's frame the project's paddle is welded to
    X_FH: Transform = field(default_factory=_humanoid_X_FH)  # the paddle's handle H in it
    base: str = param("fixed", choices=BASE_KINDS)  # fixed | stepping
    stepping: SteppingParams = field(default_factory=SteppingParams)
    # package name -> folder, for the model's package://NAME/... URIs (in a scenario YAML, a
    # relative folder is relative to the YAML file's folder); unnamed packages fall back to
    # the model's folder and the folders above it.
    packages: dict[str, str] = field(default_factory=dict)
    # Replace the model's non-physical inertias (logged) instead of refusing them.
    fix_inertia: bool = param(False)
    # arm joint name -> velocity limit [rad/s], replacing the model's (logged); required for
    # an arm joint whose model gives none (a MuJoCo XML never does): the manufacturer's
    # published joint speeds (docs/arms.md).
    velocity_limits: dict[str, float] = field(default_factory=dict)

    def _check_more(self) -> None:
        """Packages and velocity limits well-formed; X_WB and X_FH finite, fixed poses."""
        for name, folder in self.packages.items():
            if not (isinstance(name, str) and isinstance(folder, str) and name and folder):
                raise ScenarioError(f"RobotSpec.packages: needs a package name and a folder, "
                                    f"got {name!r}: {folder!r}")
        for name, limit in self.velocity_limits.items():
            if not (isinstance(name, str) and name and isinstance(limit, int | float)
                    and not isinstance(limit, bool) and np.isfinite(limit) and limit > 0.0):
                raise ScenarioError(f"RobotSpec.velocity_limits.{name}: needs a finite speed "
                                    f"> 0 rad/s, got {limit!r}")
        for name in ("X_WB", "X_FH"):
            X = getattr(self, name)
            if not np.all(np.isfinite(np.asarray(X.translation, dtype=float))):
                raise ScenarioError(f"RobotSpec.{name}.translation: must be finite, got "
                                    f"{np.asarray(X.translation).tolist()} m")
            try:
                finite = bool(np.isfinite(X.GetDeterministicValue().GetAsMatrix34()).all())
            except (RuntimeError, ValueError) as err:  # NaN, or a random rotation
                raise ScenarioError(f"RobotSpec.{name}.rotation: must be a fixed, finite "
                                    f"rotation ({err})") from err
            if not finite:
                raise ScenarioError(f"RobotSpec.{name}.rotation: must be finite, got "
                                    f"{X.rotation!r}")

    def is_humanoid(self) -> bool:
        """Whether this is the project's humanoid (model, mount and grip as shipped)."""
        default = RobotSpec()
        return (self.model in (HUMANOID_URL, "") and self.base_frame == default.base_frame
                and self.paddle_frame == default.paddle_frame
                and self.arm_joints in ([], list(_HUMANOID_JOINTS))
                and self.X_WB.GetDeterministicValue().IsExactlyEqualTo(
                    default.X_WB.GetDeterministicValue())
                and self.X_FH.GetDeterministicValue().IsExactlyEqualTo(
                    default.X_FH.GetDeterministicValue()))


_HUMANOID_JOINTS = ("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "wrist_yaw",
                    "wrist_pitch", "wrist_roll")
