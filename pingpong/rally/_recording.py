"""A Meshcat recording of a whole rally: both robots and the ball in one animation.

A Meshcat scene holds one animation, and each `MeshcatVisualizer` records its own. The near
robot's visualiser records the animation (its plant, the table and the ball); the far robot's
visualiser only loads its geometry under ``/drake/far_robot`` (posed at X_WF) and its plant's
state is logged at the animation's rate. After the rally, `add_far_frames` writes the far
robot's body poses into the near visualiser's animation, frame by frame.
"""

from __future__ import annotations

import numpy as np
from pydrake.geometry import MeshcatAnimation, SceneGraph
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import BodyIndex
from pydrake.systems.framework import Context
from pydrake.systems.primitives import VectorLogSink

__all__ = ["FAR_PATH", "add_far_frames"]

FAR_PATH = "/drake/far_robot"  # the far robot's Meshcat path (its transform: X_WF)


def _geometry_frames(plant: MultibodyPlant, scene_graph: SceneGraph) -> list[tuple[int, str]]:
    """(body index, Meshcat path) of every body of the plant with a geometry frame."""
    inspector = scene_graph.model_inspector()
    out = []
    for i in range(plant.num_bodies()):
        frame_id = plant.GetBodyFrameIdIfExists(BodyIndex(i))
        if frame_id is None or frame_id == inspector.world_frame_id():
            continue
        out.append((i, f"{FAR_PATH}/{inspector.GetName(frame_id).replace('::', '/')}"))
    return out


def add_far_frames(animation: MeshcatAnimation, plant: MultibodyPlant,
                   scene_graph: SceneGraph, log: VectorLogSink, root: Context) -> int:
    """Write the far robot's logged motion into an animation.

    Args:
        animation: The near visualiser's recording (``get_mutable_recording()``).
        plant: The far robot's plant (its world is the frame F of ``FAR_PATH``).
        scene_graph: Its scene graph (the frames' names).
        log: The logger of the far plant's state, sampled at the animation's rate.
        root: The diagram's root context holding the log.

    Returns:
        The number of frames written.
    """
    data = log.FindLog(root)
    context = plant.CreateDefaultContext()
    frames = _geometry_frames(plant, scene_graph)
    n = plant.num_positions()
    times, states = data.sample_times(), data.data().T
    for t, x in zip(times, states, strict=True):
        plant.SetPositions(context, np.asarray(x[:n]))
        frame = animation.frame(float(t))
        for i, path in frames:
            X_FB = plant.EvalBodyPoseInWorld(context, plant.get_body(BodyIndex(i)))
            animation.SetTransform(frame, path, X_FB)
    return len(times)
