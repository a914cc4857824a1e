from ._demonstrations import (
    DEMO_RATE_HZ,
    DEMONSTRATIONS_FILE,
    Demonstration,
    DemonstrationError,
    generate_demonstrations,
    load_demonstrations,
    robot_demonstrations,
    save_demonstrations,
    save_joint_demonstrations,
    strokes_refusal,
)
from ._strike_model import (
    approach,
    attach_style_faces,
    demonstration_face,
    learn_strike_model,
    load_strike_model,
    style_faces,
)

__all__ = [
    "DEMONSTRATIONS_FILE",
    "DEMO_RATE_HZ",
    "Demonstration",
    "DemonstrationError",
    "approach",
    "attach_style_faces",
    "demonstration_face",
    "generate_demonstrations",
    "learn_strike_model",
    "load_demonstrations",
    "load_strike_model",
    "robot_demonstrations",
    "save_demonstrations",
    "save_joint_demonstrations",
    "strokes_refusal",
    "style_faces",
]
