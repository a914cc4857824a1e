from ._meshcat import (
    BALL_PATH,
    CAMERA_P_WC,
    CAMERA_P_WT,
    add_ball_frames,
    draw_paddle_path,
    draw_stance,
    draw_targets,
    record_swing_html,
    set_default_camera,
    start_meshcat,
)

__all__ = [
    "BALL_PATH",
    "CAMERA_P_WC",
    "CAMERA_P_WT",
    "add_ball_frames",
    "draw_paddle_path",
    "draw_stance",
    "draw_targets",
    "record_swing_html",
    "set_default_camera",
    "start_meshcat",
]
