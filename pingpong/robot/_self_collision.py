"""Collisions between an arm's own links that the simulation ignores.

Drake filters the collisions between a joint's parent and child links; a description found in
the wild (a URDF has no place for it; ROS keeps it in a separate SRDF) overlaps more: the
Franka Panda's collision meshes of ``panda_link5`` and ``panda_hand`` (two joints apart) touch
at 0.47 rad of joint 6, inside its limits, and the contact held joints 6 and 7 still against
their full torque through a swing. The planner does not model the arm's own links, so such a
contact is an obstacle no plan knows. `filter_near_links` excludes the collisions between the
arm's links (each with what is welded to it) at most two arm joints apart, as the joint
limits and the arm's design keep them apart; links farther apart still collide.
"""

from __future__ import annotations

from pydrake.geometry import CollisionFilterDeclaration, SceneGraph
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Joint

__all__ = ["NEAR_JOINTS", "filter_near_links"]

NEAR_JOINTS = 2  # arm joints between two links whose collisions are ignored, at most


def filter_near_links(plant: MultibodyPlant, scene_graph: SceneGraph, arm_joints: list[Joint]
                      ) -> None:
    """Exclude collisions between arm links at most `NEAR_JOINTS` joints apart (module doc).

    Args:
        plant: The finalised plant.
        scene_graph: Its scene graph.
        arm_joints: The seven arm joints, root to tip.

    """
    links = [arm_joints[0].parent_body()] + [j.child_body() for j in arm_joints]
    groups = [plant.CollectRegisteredGeometries(plant.GetBodiesWeldedTo(body)) for body in links]
    manager = scene_graph.collision_filter_manager()
    for i in range(len(groups)):
        for k in range(i + 1, min(i + NEAR_JOINTS, len(groups) - 1) + 1):
            manager.Apply(CollisionFilterDeclaration().ExcludeBetween(groups[i], groups[k]))
