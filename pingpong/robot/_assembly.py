"""A robot description's model in a plant: the arm, its mount or stepping base, the paddle.

`add_robot` parses the description's model, places its base frame at X_WB (welded, or on two
actuated prismatic axes for ``base: stepping``), welds the project's paddle (its handle frame
H) to the named frame at X_FH, and gives every arm joint without a transmission an actuator at
the model's effort limit (read from the file: Drake keeps no effort limit on a joint). The
lean joints (``robot.stepping.lean_joints``) are actuated the same way where the lean is on,
and welded at zero elsewhere. The positions of a plant that holds one robot (and no other
moving body) are laid out by `RobotLayout`: the base axes (if any), the lean joints (if on)
and the seven arm joints, in the plant's order.
"""

from __future__ import annotations

import dataclasses
import functools
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from pathlib import Path

import numpy as np
from pydrake.geometry import Box, CollisionFilterDeclaration, SceneGraph
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import PackageMap, Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (
    Body,
    Joint,
    ModelInstanceIndex,
    PrismaticJoint,
    RevoluteJoint,
    SpatialInertia,
    UnitInertia,
    WeldJoint,
)

from pingpong._validation import renamed
from pingpong.exceptions import ModelError

from . import _joints
from ._import import model_kind, prepare_model
from ._meshes import resolve_uri
from ._self_collision import filter_near_links
from ._spec import PADDLE_URL, RobotSpec

__all__ = ["RobotHandles", "RobotLayout", "add_robot", "filter_paddle_collisions",
           "model_effort_limits", "resolve_model"]

_FLOOR_Z = -0.76  # m, the floor in W (the table surface is 0.76 m above it)
_STEP_AXES = (("step_x", np.array([1.0, 0.0, 0.0])), ("step_y", np.array([0.0, 1.0, 0.0])))


@dataclasses.dataclass(frozen=True)
class RobotLayout:
    """Where the robot's coordinates sit in its plant's positions q (and velocities v).

    Attributes:
        n: Number of plant positions (= velocities).
        arm: Indices of the seven arm joints in q, root to tip, shape (7,).
        base: Indices of the base axes (x, y of W) in q, shape (0,) or (2,).
        lean: Indices of the lean joints (waist, girdle) in q, shape (0,) or (2,).

    """

    n: int
    arm: np.ndarray
    base: np.ndarray
    lean: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0, dtype=int))

    def compose(self, arm_ref: np.ndarray, base_ref: np.ndarray | None) -> np.ndarray:
        """The plant reference [q, v, v-dot] (3n,) from the arm's (21,) and the base's.

        ``base_ref`` is [b (2), b-dot (2), b-double-dot (2)] and, with a lean, the lean's
        [theta, theta-dot, theta-double-dot] after them, shape (6,) or (9,) (None: at rest at
        the nominal stance). The girdle joint is held at minus the waist's angle.
        """
        arm, base, waist, girdle = self._scatter
        out = np.zeros(3 * self.n)
        out[arm] = arm_ref
        if base_ref is not None and self.base.size:
            out[base] = base_ref[0:6]
            if self.lean.size and len(base_ref) > 6:
                out[waist] = base_ref[6:9]
                out[girdle] = -base_ref[6:9]
        return out

    def reference_indices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Where `compose` puts the arm's (21,), the base's (6,) and the lean's (3,) entries.

        Indices into the plant reference (3 n,), int64: arm, base, waist, girdle (the last
        two point at entries of q's first row where there is no lean: unused then).
        """
        return self._scatter

    @functools.cached_property
    def _scatter(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Where `compose` puts the arm's (21,), the base's (6,) and the lean's (3,) entries."""
        rows = np.arange(3)[:, None] * self.n
        lean = self.lean if self.lean.size else np.zeros(2, dtype=int)
        return tuple(np.ascontiguousarray(x.ravel(), dtype=np.int64) for x in (
            rows + self.arm, rows + self.base, rows + lean[0], rows + lean[1]))

    def lean_state(self, x: np.ndarray) -> np.ndarray:
        """The lean's [theta, theta-dot] (..., 2) of plant states (..., 2n) (zeros: no lean)."""
        x = np.asarray(x)
        if not self.lean.size:
            return np.zeros(x.shape[:-1] + (2,))
        return np.stack([x[..., self.lean[0]], x[..., self.n + self.lean[0]]], axis=-1)

    def split(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The arm's [q, v] (..., 14) and the base's [p, v] (..., 4) of plant states (..., 2n)."""
        x = np.asarray(x)
        arm = np.concatenate([x[..., self.arm], x[..., self.n + self.arm]], axis=-1)
        base = np.concatenate([x[..., self.base], x[..., self.n + self.base]], axis=-1)
        return arm, base


@dataclasses.dataclass
class RobotHandles:
    """The robot's parts in a plant.

    Attributes:
        arm: The model's instance.
        paddle_instance: The paddle's instance.
        paddle: The paddle body (frame P).
        arm_joints: The seven arm joints, root to tip.
        base_joints: The stepping base's prismatic axes (x, y), or none.
        lean_joints: The lean's waist and girdle joints, or none (the lean is off).
        effort: Effort limits of the arm joints [N m] and the axes [N], by joint name.
        spec: The robot section it was built from.
        stepping: Whether the base is on the stepping axes (else welded at X_WB).

    """

    arm: ModelInstanceIndex
    paddle_instance: ModelInstanceIndex
    paddle: Body
    arm_joints: list[Joint]
    base_joints: list[Joint]
    lean_joints: list[Joint]
    effort: dict[str, float]
    spec: RobotSpec
    stepping: bool

    def layout(self, plant: MultibodyPlant) -> RobotLayout:
        """The position layout in a finalised plant."""
        arm = np.array([j.position_start() for j in self.arm_joints], dtype=int)
        base = np.array([j.position_start() for j in self.base_joints], dtype=int)
        lean = np.array([j.position_start() for j in self.lean_joints], dtype=int)
        return RobotLayout(plant.num_positions(), arm, base, lean)


class _KnownPackages(Mapping):
    """The parser's packages as a mapping name -> folder, looked up on use.

    (A remote package such as ``drake_models`` is downloaded only if a model refers to it.)
    """

    def __init__(self, package_map: PackageMap):
        self._map = package_map

    def __contains__(self, name: object) -> bool:
        return isinstance(name, str) and self._map.Contains(name)

    def __getitem__(self, name: str) -> str:
        return self._map.GetPath(name)

    def __iter__(self):
        return iter(self._map.GetPackageNames())

    def __len__(self) -> int:
        return self._map.size()


def resolve_model(parser: Parser, model: str | RobotSpec) -> Path:
    """The file to parse for a model path or ``package://`` URL; ModelError naming the field.

    Given the robot section, the file is prepared for Drake (`pingpong.robot._import`: meshes
    resolved and converted, inertias checked); given only the model, it is the file itself.
    """
    spec = model if isinstance(model, RobotSpec) else None
    model = spec.model if spec is not None else model
    packages = {} if spec is None else spec.packages
    known = _KnownPackages(parser.package_map())
    path = resolve_uri(model, Path.cwd(), packages, known) if model.startswith(
        "package://") else Path(model)
    if not path.is_file():
        raise ModelError(f"robot.model: file not found, got {model!r}")
    model_kind(path, model)
    if spec is None:
        return path
    return prepare_model(path, model, packages, known, spec.fix_inertia)


def model_effort_limits(path: Path) -> dict[str, float]:
    """Effort limit of every joint that the model file gives one (URDF or SDFormat) [N m]."""
    root = ET.parse(path).getroot()
    out: dict[str, float] = {}
    for joint in root.iter("joint"):
        name = joint.get("name")
        urdf = joint.find("limit")
        sdf = joint.find("axis/limit/effort")
        text = urdf.get("effort") if urdf is not None else (sdf.text if sdf is not None else None)
        if name and text:
            out[name] = float(text)
    return out


def _lean_joints(plant: MultibodyPlant, arm: ModelInstanceIndex, spec: RobotSpec, on: bool
                 ) -> list[Joint]:
    """The lean's [waist, girdle] joints where it is on (checked); else weld them at zero.

    Raises:
        ModelError: The lean is on and a lean joint is missing or not revolute, or the lean's
            range exceeds the joints' limits (the girdle's range is minus the waist's).

    """
    step = spec.stepping
    found = {n: plant.GetJointByName(n, arm) for n in step.lean_joints
             if plant.HasJointNamed(n, arm)}
    if not on:
        for name, joint in found.items():
            if joint.num_positions() > 0:
                parent, child = joint.frame_on_parent(), joint.frame_on_child()
                plant.RemoveJoint(joint)
                plant.AddJoint(WeldJoint(name, parent, child, RigidTransform()))
        return []
    for name in step.lean_joints:
        if name not in found:
            names = ", ".join(plant.get_joint(i).name() for i in plant.GetJointIndices(arm))
            raise ModelError(f"robot.stepping.lean_joints: no joint {name!r} in "
                             f"{spec.model!r} (joints: {names})")
        if not isinstance(found[name], RevoluteJoint):
            raise ModelError(f"robot.stepping.lean_joints: joint {name!r} is a "
                             f"{found[name].type_name()} joint, the lean needs revolute ones")
    waist, girdle = (found[n] for n in step.lean_joints)
    lo, hi = step.lean_range
    if not (waist.position_lower_limit() <= lo and hi <= waist.position_upper_limit()
            and girdle.position_lower_limit() <= -hi and -lo <= girdle.position_upper_limit()):
        raise ModelError(
            f"robot.stepping.lean_range_deg: {step.lean_range_deg} deg exceeds the limits of "
            f"{waist.name()!r} [{np.rad2deg(waist.position_lower_limit()):.1f}, "
            f"{np.rad2deg(waist.position_upper_limit()):.1f}] deg or of {girdle.name()!r} "
            f"(minus the lean) [{np.rad2deg(girdle.position_lower_limit()):.1f}, "
            f"{np.rad2deg(girdle.position_upper_limit()):.1f}] deg")
    return [waist, girdle]


def _check_lean_chain(lean: list[Joint], arm_joints: list[Joint]) -> None:
    """The lean's joints must carry the arm: waist, then the girdle, then the arm's first joint.

    Raises:
        ModelError: They do not (the message names ``robot.stepping.lean_joints``).

    """
    if not lean:
        return
    waist, girdle = lean
    chain = ((waist, girdle), (girdle, arm_joints[0]))
    for upper, lower in chain:
        if lower.parent_body().index() != upper.child_body().index():
            raise ModelError(
                f"robot.stepping.lean_joints: [waist, girdle] must carry the arm in turn, but "
                f"joint {lower.name()!r} hangs from {lower.parent_body().name()!r}, not from "
                f"{upper.name()!r}'s child {upper.child_body().name()!r}")


def _frame(plant: MultibodyPlant, arm: ModelInstanceIndex, field: str, name: str):
    """The model's frame ``name``; ModelError naming the field and listing the frames."""
    if not plant.HasFrameNamed(name, arm):
        frames = [plant.get_frame(i).name() for i in plant.GetFrameIndices(arm)]
        raise ModelError(f"robot.{field}: no frame {name!r} in the model (frames: "
                         f"{', '.join(f for f in frames if not f.startswith('__'))})")
    return plant.GetFrameByName(name, arm)


def _add_stepping_base(plant: MultibodyPlant, spec: RobotSpec, robot_mass: float
                       ) -> tuple[list[Joint], Body, dict[str, float]]:
    """Two prismatic axes (world -> x carriage -> y carriage); returns them, the top, efforts."""
    step = spec.stepping
    instance = plant.AddModelInstance("stepping_base")
    parent, joints, effort = plant.world_body(), [], {}
    ranges = (step.x_range, step.y_range)
    limits = ((step.v_max_x, step.a_max_x), (step.v_max_y, step.a_max_y))
    total = step.mass + robot_mass
    for k, (name, axis) in enumerate(_STEP_AXES):
        mass = step.mass if k == 1 else 1.0  # the x carriage is a light rail slider
        body = plant.AddRigidBody(f"{name}_carriage", instance, SpatialInertia(
            mass, np.zeros(3), UnitInertia.SolidBox(0.3, 0.3, 0.1)))
        joint = plant.AddJoint(PrismaticJoint(
            name, parent.body_frame(), body.body_frame(), axis, ranges[k][0], ranges[k][1]))
        joint.set_velocity_limits([-limits[k][0]], [limits[k][0]])
        joint.set_acceleration_limits([-limits[k][1]], [limits[k][1]])
        effort[name] = step.force_margin * total * limits[k][1]
        plant.AddJointActuator(f"{name}_motor", joint, effort[name])
        joints.append(joint)
        parent = body
    return joints, parent, effort


def _draw_plate(plant: MultibodyPlant, body: Body, X_WB: RigidTransform) -> None:
    """A base plate on the floor under the robot's base frame (illustration only)."""
    p = np.array([X_WB.translation()[0], X_WB.translation()[1], _FLOOR_Z + 0.01])
    plant.RegisterVisualGeometry(body, RigidTransform(p), Box(0.6, 0.5, 0.02), "stepping_plate",
                                 np.array([0.25, 0.35, 0.6, 1.0]))


def add_robot(plant: MultibodyPlant, parser: Parser, spec: RobotSpec, *,
              stepping: bool | None = None) -> RobotHandles:
    """Add a robot to an unfinalised plant (see the module docstring).

    Args:
        plant: The plant.
        parser: A parser that knows the ``pingpong_models`` package.
        spec: The robot section.
        stepping: Override ``spec.base == "stepping"`` (False: welded at X_WB, e.g. to check
            the placement at the nominal stance).

    Returns:
        The handles.

    Raises:
        ModelError: A missing file, too few revolute joints, an unknown frame or joint; the
            message names the ``robot.<field>``.

    """
    try:
        spec.validate()
    except ValueError as err:
        raise ModelError(renamed(err, RobotSpec, "robot")) from err
    path = resolve_model(parser, spec)
    try:
        (arm,) = parser.AddModels(str(path))
    except RuntimeError as err:
        raise ModelError(f"robot.model: cannot parse {spec.model!r}: {err}") from err
    base_frame = _frame(plant, arm, "base_frame", spec.base_frame)
    paddle_frame = _frame(plant, arm, "paddle_frame", spec.paddle_frame)
    stepping = spec.base == "stepping" if stepping is None else stepping
    _joints.free_from_world(plant, arm)
    lean_joints = _lean_joints(plant, arm, spec, stepping and spec.stepping.leans)
    arm_joints = _joints.choose_arm_joints(plant, arm, spec, lean_joints, base_frame.body(),
                                   paddle_frame.body())
    _check_lean_chain(lean_joints, arm_joints)
    _joints.lock_joints(plant, arm, arm_joints + lean_joints, spec.model)
    _joints.limit_continuous(arm_joints, spec.model)
    _joints.set_velocity_limits(arm_joints, spec)
    X_WB = spec.X_WB.GetDeterministicValue()
    effort = _arm_actuators(plant, arm, arm_joints + lean_joints, model_effort_limits(path),
                            spec.model)
    base_joints: list[Joint] = []
    if stepping:
        mass = sum(plant.get_body(i).default_mass() for i in plant.GetBodyIndices(arm))
        base_joints, top, base_effort = _add_stepping_base(plant, spec, mass)
        effort.update(base_effort)
        plant.WeldFrames(top.body_frame(), base_frame, X_WB)
        if plant.geometry_source_is_registered():
            _draw_plate(plant, top, X_WB)
    else:
        plant.WeldFrames(plant.world_frame(), base_frame, X_WB)
    (paddle_instance,) = parser.AddModels(url=PADDLE_URL)
    plant.WeldFrames(paddle_frame, plant.GetFrameByName("handle", paddle_instance),
                     spec.X_FH.GetDeterministicValue())
    paddle = plant.GetBodyByName("paddle", paddle_instance)
    return RobotHandles(arm, paddle_instance, paddle, arm_joints, base_joints, lean_joints,
                        effort, spec, stepping)


def _arm_actuators(plant: MultibodyPlant, arm: ModelInstanceIndex, joints: list[Joint],
                   file_effort: dict[str, float], model: str) -> dict[str, float]:
    """Each arm joint's effort limit; joints without an actuator get one at the file's limit."""
    # (GetJointActuatorIndices(instance) is empty before Finalize: filter all of them.)
    actuated = {int(a.joint().index()): a for a in map(plant.get_joint_actuator,
                                                       plant.GetJointActuatorIndices())}
    effort = {}
    for joint in joints:
        if int(joint.index()) in actuated:
            effort[joint.name()] = actuated[int(joint.index())].effort_limit()
            continue
        limit = file_effort.get(joint.name(), 0.0)
        if not (np.isfinite(limit) and limit > 0.0):
            raise ModelError(f"robot.model: joint {joint.name()!r} of {model!r} has neither an "
                             f"actuator nor a positive effort limit, got {limit}")
        plant.AddJointActuator(f"{joint.name()}_motor", joint, limit)
        effort[joint.name()] = limit
    return effort


def filter_paddle_collisions(plant: MultibodyPlant, scene_graph: SceneGraph,
                             handles: RobotHandles) -> None:
    """No paddle collisions with the arm's moving links, none between near arm links."""
    moving = [handles.paddle] + [j.child_body() for j in handles.arm_joints]
    bodies = set()
    for body in moving:  # the moving links and what is welded to them
        bodies.update(plant.GetBodiesWeldedTo(body))
    arm_set = plant.CollectRegisteredGeometries([b for b in bodies if b != handles.paddle])
    paddle_set = plant.CollectRegisteredGeometries([handles.paddle])
    scene_graph.collision_filter_manager().Apply(
        CollisionFilterDeclaration().ExcludeBetween(paddle_set, arm_set))
    filter_near_links(plant, scene_graph, handles.arm_joints)
