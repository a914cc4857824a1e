"""Which of a model's joints are the arm's seven, and what is done with the others.

The arm joints are ``robot.arm_joints`` when given; else the revolute joints on the chain from
``robot.base_frame``'s link to ``robot.paddle_frame``'s link, root to tip, when there are
exactly seven (the lean joints aside). Fewer is an error; more asks for ``robot.arm_joints``.
Every other joint that moves (gripper fingers, mimic joints, an extra wrist joint, joints of
other branches) is locked: replaced by a weld at its default position clamped into its limits,
and logged. The model's own joints to the world (a URDF's ``world`` link, a MuJoCo body
without a joint) are removed: the robot's base is placed by ``robot.X_WB``. An arm joint with
no position limit (a continuous joint) is limited to +-2 pi, which reaches every angle, so that
the pipeline's seeds and splines stay finite (logged). ``robot.velocity_limits`` replaces an arm
joint's velocity limit (logged); an arm joint left without one is refused naming the joints:
the planner keeps every swing within 1.5 times the limits, so an arm without them is planned
at speeds its torques cannot track (docs/arms.md: the Kinova Gen3's MuJoCo file).
"""

from __future__ import annotations

import logging

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (
    Body,
    Joint,
    ModelInstanceIndex,
    PrismaticJoint,
    RevoluteJoint,
    WeldJoint,
)

from pingpong.exceptions import ModelError

from ._spec import RobotSpec

__all__ = ["choose_arm_joints", "free_from_world", "limit_continuous", "lock_joints",
           "set_velocity_limits"]

_LOG = logging.getLogger(__name__)


def _joints(plant: MultibodyPlant, arm: ModelInstanceIndex) -> list[Joint]:
    return [plant.get_joint(i) for i in plant.GetJointIndices(arm)]


def free_from_world(plant: MultibodyPlant, arm: ModelInstanceIndex) -> None:
    """Remove the model's own joints to the world (module docstring)."""
    world = plant.world_body().index()
    for joint in _joints(plant, arm):
        if joint.parent_body().index() == world:
            _LOG.info("robot.model: the model's joint %r (%s) from the world to %r is removed; "
                      "robot.X_WB places the base", joint.name(), joint.type_name(),
                      joint.child_body().name())
            plant.RemoveJoint(joint)


def _chain(plant: MultibodyPlant, arm: ModelInstanceIndex, base: Body, tip: Body
           ) -> list[Joint] | None:
    """The joints from ``base`` to ``tip``, root first (None: ``tip`` is not below ``base``)."""
    by_child = {int(j.child_body().index()): j for j in _joints(plant, arm)}
    chain, body = [], tip
    while body.index() != base.index():
        joint = by_child.get(int(body.index()))
        if joint is None:
            return None
        chain.append(joint)
        body = joint.parent_body()
    return chain[::-1]


def choose_arm_joints(plant: MultibodyPlant, arm: ModelInstanceIndex, spec: RobotSpec,
                      lean: list[Joint], base: Body, tip: Body) -> list[Joint]:
    """The seven arm joints (module docstring); the lean joints ``lean`` are not arm joints.

    Raises:
        ModelError: Named joints missing or not revolute, or no unambiguous seven.

    """
    joints = _joints(plant, arm)
    if spec.arm_joints:
        if len(spec.arm_joints) != 7:
            raise ModelError(f"robot.arm_joints: needs 7 joint names, got {spec.arm_joints}")
        by_name = {j.name(): j for j in joints}
        for name in spec.arm_joints:
            if name not in by_name:
                raise ModelError(f"robot.arm_joints: no joint {name!r} in {spec.model!r} "
                                 f"(joints: {', '.join(by_name)})")
            if not isinstance(by_name[name], RevoluteJoint):
                raise ModelError(f"robot.arm_joints: joint {name!r} is a "
                                 f"{by_name[name].type_name()} joint, a seven-DoF arm needs "
                                 "revolute ones")
        return [by_name[name] for name in spec.arm_joints]
    skip = {int(j.index()) for j in lean}
    chain = _chain(plant, arm, base, tip)
    if chain is None:
        raise ModelError(f"robot.paddle_frame: {spec.paddle_frame!r} does not hang from "
                         f"robot.base_frame {spec.base_frame!r} in {spec.model!r}")
    revolute = [j for j in chain if isinstance(j, RevoluteJoint) and int(j.index()) not in skip]
    names = ", ".join(j.name() for j in revolute) or "none"
    if len(revolute) < 7:
        raise ModelError(f"robot.model: a seven-DoF arm needs 7 revolute joints from "
                         f"{spec.base_frame!r} to {spec.paddle_frame!r}; {spec.model!r} has "
                         f"{len(revolute)} ({names})")
    if len(revolute) > 7:
        raise ModelError(f"robot.arm_joints: {spec.model!r} has {len(revolute)} revolute "
                         f"joints from {spec.base_frame!r} to {spec.paddle_frame!r} ({names}); "
                         "name the seven to move (the others are locked)")
    return revolute


def _weld_pose(joint: Joint, q: float) -> RigidTransform:
    """X_FM of a revolute or prismatic joint at position ``q``."""
    if isinstance(joint, RevoluteJoint):
        return RigidTransform(AngleAxis(q, joint.revolute_axis()), np.zeros(3))
    return RigidTransform(q * joint.translation_axis())


def lock_joints(plant: MultibodyPlant, arm: ModelInstanceIndex, keep: list[Joint],
                model: str) -> list[str]:
    """Weld every moving joint of ``arm`` not in ``keep`` at its default position; their names.

    Raises:
        ModelError: A joint to lock is neither revolute nor prismatic (names it).

    """
    kept = {int(j.index()) for j in keep}
    locked = []
    for joint in _joints(plant, arm):
        if joint.num_positions() == 0 or int(joint.index()) in kept:
            continue
        if not isinstance(joint, RevoluteJoint | PrismaticJoint):
            raise ModelError(f"robot.model: cannot lock the {joint.type_name()} joint "
                             f"{joint.name()!r} of {model!r} (only revolute and prismatic "
                             "joints are locked); name the arm's joints in robot.arm_joints")
        q = float(np.clip(joint.default_positions()[0], joint.position_lower_limits()[0],
                          joint.position_upper_limits()[0]))
        name, parent, child = joint.name(), joint.frame_on_parent(), joint.frame_on_child()
        X_FM = _weld_pose(joint, q)
        for actuator in [plant.get_joint_actuator(i) for i in plant.GetJointActuatorIndices()]:
            if actuator.joint().index() == joint.index():
                plant.RemoveJointActuator(actuator)
        plant.RemoveJoint(joint)
        plant.AddJoint(WeldJoint(name, parent, child, X_FM))
        locked.append(f"{name}={q:g}")
    if locked:
        _LOG.info("robot.model %s: joints locked at their default positions (not arm joints): "
                  "%s", model, ", ".join(locked))
    return locked


def limit_continuous(joints: list[Joint], model: str) -> None:
    """Give arm joints without a position limit the range +-2 pi (module docstring)."""
    for joint in joints:
        lo, hi = joint.position_lower_limits()[0], joint.position_upper_limits()[0]
        if np.isfinite(lo) and np.isfinite(hi):
            continue
        lo, hi = max(lo, -2.0 * np.pi), min(hi, 2.0 * np.pi)
        joint.set_position_limits([lo], [hi])
        _LOG.info("robot.model %s: joint %r has no position limit; limited to [%.3f, %.3f] rad",
                  model, joint.name(), lo, hi)


def set_velocity_limits(joints: list[Joint], spec: RobotSpec) -> None:
    """Apply ``robot.velocity_limits`` to the arm joints; refuse an arm joint without a limit.

    Raises:
        ModelError: A named joint is not an arm joint, or an arm joint has no finite velocity
            limit in the model and none in ``robot.velocity_limits`` (names them all).

    """
    by_name = {j.name(): j for j in joints}
    for name, limit in spec.velocity_limits.items():
        if name not in by_name:
            raise ModelError(f"robot.velocity_limits: {name!r} is not an arm joint of "
                             f"{spec.model!r} (arm joints: {', '.join(by_name)})")
        old = float(by_name[name].velocity_upper_limits()[0])
        by_name[name].set_velocity_limits([-float(limit)], [float(limit)])
        _LOG.info("robot.model %s: joint %r velocity limit %g rad/s (robot.velocity_limits; "
                  "the model's: %g)", spec.model, name, limit, old)
    missing = [j.name() for j in joints
               if not 0.0 < j.velocity_upper_limits()[0] < np.inf
               or not -np.inf < j.velocity_lower_limits()[0] < 0.0]
    if missing:
        raise ModelError(
            f"robot.velocity_limits: {spec.model!r} gives no velocity limit for the arm "
            f"joint(s) {', '.join(missing)}; give each its maximum speed in rad/s from the "
            f"arm's data sheet, e.g. velocity_limits: {{{missing[0]}: 1.4}} (strokes are "
            "planned within these limits)")
