"""Meshcat views of the arm and table: live view, overlays, and self-contained HTML recordings."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
from pydrake.geometry import (
    Box,
    Meshcat,
    MeshcatAnimation,
    MeshcatParams,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    Rgba,
    Role,
    Sphere,
)
from pydrake.math import RigidTransform
from pydrake.systems.framework import DiagramBuilder

from pingpong.robot import (
    ArmSimResult,
    JointTrajectory,
    add_arm_and_table,
    build_arm_diagram,
    simulate_arm,
)

_LOGGER = logging.getLogger(__name__)

CAMERA_P_WC = np.array([1.1, -0.55, 0.75])
"""Default camera position in W: ahead and to the right of the robot, above the table [m]."""
CAMERA_P_WT = np.array([0.05, -1.65, 0.2])
"""Default camera target in W: the robot's striking zone [m]."""


def start_meshcat(port: int | None = None) -> Meshcat:
    """Start a Meshcat server (its URL is logged and printed by Drake).

    Args:
        port: TCP port; None lets Drake pick in 7000-7099, 0 any free port.

    Returns:
        The Meshcat instance.
    """
    meshcat = Meshcat() if port is None else Meshcat(MeshcatParams(port=port))
    _LOGGER.info("Meshcat at %s", meshcat.web_url())
    return meshcat


def set_default_camera(meshcat: Meshcat) -> None:
    """Frame the table's robot half, the arm and the paddle.

    Args:
        meshcat: The Meshcat instance.
    """
    meshcat.SetCameraPose(CAMERA_P_WC, CAMERA_P_WT)


def draw_paddle_path(
    meshcat: Meshcat,
    p_WP: np.ndarray,
    path: str = "/overlays/planned_paddle_path",
    rgba: Rgba | None = None,
    line_width: float = 3.0,
) -> None:
    """Draw a planned blade-centre path as a polyline.

    Args:
        meshcat: The Meshcat instance.
        p_WP: Points in W, shape (N, 3) [m].
        path: Meshcat path of the line.
        rgba: Colour; green if None.
        line_width: Width in pixels.
    """
    p_WP = np.asarray(p_WP, dtype=float)
    if p_WP.ndim != 2 or p_WP.shape[1] != 3:
        raise ValueError(f"p_WP must have shape (N, 3), got {p_WP.shape}")
    meshcat.SetLine(path, p_WP.T, line_width, rgba or Rgba(0.1, 0.8, 0.2, 1.0))


def draw_stance(meshcat: Meshcat, p_W_floor: np.ndarray, stance: np.ndarray,
                path: str = "/overlays/stance") -> None:
    """Draw a stepping base's chosen stance: a footprint on the floor and the step to it.

    Args:
        meshcat: The Meshcat instance.
        p_W_floor: The base's nominal point on the floor, shape (3,) [m], W.
        stance: The stance offset (x, y of W), shape (2,) [m].
        path: Meshcat folder of the marker.
    """
    start = np.asarray(p_W_floor, dtype=float)
    end = start + np.array([stance[0], stance[1], 0.0])
    meshcat.SetObject(f"{path}/footprint", Box(0.62, 0.52, 0.004), Rgba(0.1, 0.8, 0.3, 0.6))
    meshcat.SetTransform(f"{path}/footprint", RigidTransform(end + [0.0, 0.0, 0.003]))
    meshcat.SetLine(f"{path}/step", np.stack([start, end], axis=1) + [[0.0], [0.0], [0.01]],
                    3.0, Rgba(0.1, 0.8, 0.3, 1.0))


def draw_targets(
    meshcat: Meshcat,
    p_WS: np.ndarray,
    path: str = "/overlays/targets",
    radius: float = 0.02,
    rgba: Rgba | None = None,
) -> None:
    """Draw target points (e.g. striking points) as spheres.

    Args:
        meshcat: The Meshcat instance.
        p_WS: Points in W, shape (M, 3) [m].
        path: Meshcat folder of the spheres.
        radius: Sphere radius [m].
        rgba: Colour; yellow if None.
    """
    p_WS = np.atleast_2d(np.asarray(p_WS, dtype=float))
    if p_WS.shape[1] != 3:
        raise ValueError(f"p_WS must have shape (M, 3), got {p_WS.shape}")
    for i, p in enumerate(p_WS):
        meshcat.SetObject(f"{path}/{i}", Sphere(radius), rgba or Rgba(1.0, 0.85, 0.0, 1.0))
        meshcat.SetTransform(f"{path}/{i}", RigidTransform(p))


def record_swing_html(
    trajectory: JointTrajectory,
    html_path: Path,
    meshcat: Meshcat,
    planned_p_WP: np.ndarray | None = None,
    targets_W: np.ndarray | None = None,
    time_step: float = 1e-3,
) -> tuple[Path, ArmSimResult]:
    """Simulate a swing with Meshcat attached, record it and save one self-contained HTML file.

    Args:
        trajectory: The joint spline to track.
        html_path: Output file.
        meshcat: The Meshcat instance (its scene is what the HTML holds).
        planned_p_WP: Planned blade-centre path to overlay, shape (N, 3) [m].
        targets_W: Target points to overlay, shape (M, 3) [m].
        time_step: Plant step [s].

    Returns:
        (the written path, the simulation logs).
    """
    builder = DiagramBuilder()
    scene = add_arm_and_table(builder, time_step=time_step)
    visualizer = MeshcatVisualizer.AddToBuilder(
        builder,
        scene.scene_graph,
        meshcat,
        MeshcatVisualizerParams(role=Role.kIllustration, publish_period=1.0 / 60.0),
    )
    built = build_arm_diagram(trajectory, time_step, builder=builder, scene=scene)
    set_default_camera(meshcat)
    if planned_p_WP is not None:
        draw_paddle_path(meshcat, planned_p_WP)
    if targets_W is not None:
        draw_targets(meshcat, targets_W)
    visualizer.StartRecording()
    result = simulate_arm(trajectory, built=built)
    visualizer.StopRecording()
    visualizer.PublishRecording()
    html_path = Path(html_path)
    html_path.parent.mkdir(parents=True, exist_ok=True)
    html_path.write_text(meshcat.StaticHtml(), encoding="utf-8")
    _LOGGER.info("recording written to %s", html_path)
    return html_path, result


BALL_PATH = "/drake/ball"  # the ball's Meshcat path in a recording


def add_ball_frames(meshcat: Meshcat, animation: MeshcatAnimation, times: np.ndarray,
                    p_WB: np.ndarray, radius: float, rate_hz: float = 60.0) -> int:
    """Draw a logged ball into a recording: a sphere at ``BALL_PATH``, posed frame by frame.

    The simulation runs the ball outside the diagram; its logged states are drawn here, at
    the animation's frames (one every 1 / ``rate_hz`` s of the log).

    Args:
        meshcat: The Meshcat instance (the sphere's geometry is set there).
        animation: The visualiser's recording (``get_mutable_recording()``).
        times: The log's times, shape (T,) [s], increasing.
        p_WB: The ball's positions at those times, shape (T, 3) [m], W.
        radius: The ball's radius [m].
        rate_hz: The animation's frame rate [Hz].

    Returns:
        The number of frames written.
    """
    meshcat.SetObject(BALL_PATH, Sphere(radius), Rgba(1.0, 0.55, 0.1, 1.0))
    times = np.asarray(times, dtype=float)
    if times.size == 0:
        return 0
    frame_times = np.arange(times[0], times[-1] + 1e-12, 1.0 / rate_hz)
    rows = np.minimum(np.searchsorted(times, frame_times - 1e-12), times.size - 1)
    for t, i in zip(frame_times, rows, strict=True):
        animation.SetTransform(animation.frame(float(t)), BALL_PATH,
                               RigidTransform(np.asarray(p_WB[i], dtype=float)))
    return int(frame_times.size)
