"""Meshcat overlays of one simulated ball: its trail, prediction, paddle path and stance."""

from __future__ import annotations

import numpy as np
from pydrake.geometry import Meshcat, Rgba

import pingpong.ball as ballmod
from pingpong.robot import RobotDescription
from pingpong.strike import PlannerRecord

from ._results import BallResult

__all__ = ["draw_ball"]


def draw_ball(meshcat: Meshcat, result: BallResult, record: PlannerRecord,
          robot: RobotDescription) -> None:
    """Overlay the ball's trail, the predicted path, striking point, paddle path and stance."""
    if result.p_WB_log is not None and len(result.p_WB_log) > 1:
        meshcat.SetLine("/overlays/ball_trail", result.p_WB_log[::5].T, 2.0,
                        Rgba(1.0, 0.55, 0.1, 1.0))
    from pingpong.viz import draw_paddle_path, draw_stance, draw_targets, set_default_camera

    set_default_camera(meshcat)
    if result.stance is not None:
        p_floor = robot.X_WR.translation().copy()
        p_floor[2] = -0.76  # the floor (the table surface is 0.76 m above it)
        draw_stance(meshcat, p_floor, np.asarray(result.stance))
        meshcat.SetCameraPose(np.array([1.2, -4.3, 1.6]), np.array([-0.2, -1.9, -0.3]))
    preds = record.predictions
    if preds:
        pred = preds[-1][1]
        draw_targets(meshcat, pred.p_WS[None], path="/overlays/striking_point")
    if preds and record.last_estimate is not None:
        t_est, x_est = record.last_estimate
        _, states, _ = ballmod.simulate(x_est, max(preds[-1][1].t_S - t_est, 0.01), 0.005)
        meshcat.SetLine("/overlays/predicted_ball_path", states[:, 0:3].T, 2.0,
                        Rgba(0.2, 0.4, 1.0, 1.0))
    if result.p_WP_planned is not None and len(result.p_WP_planned) > 1:
        stance = np.zeros(3) if result.stance is None else np.array([*result.stance, 0.0])
        if result.lean_deg is not None and robot.lean is not None:  # the mount with the trunk
            stance = stance + robot.lean.offset_W(float(np.deg2rad(result.lean_deg)))
        draw_paddle_path(meshcat, result.p_WP_planned + stance)
