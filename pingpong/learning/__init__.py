from ._demonstrations import (
    DEMO_RATE_HZ,
    DEMONSTRATIONS_FILE,
    Demonstration,
    DemonstrationError,
    approach,
    attach_style_faces,
    demonstration_face,
    generate_demonstrations,
    learn_strike_model,
    load_demonstrations,
    save_demonstrations,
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
    "save_demonstrations",
    "style_faces",
]
