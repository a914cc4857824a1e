# ruff: noqa: E402  (the compilation note comes before the imports that compile)
from pingpong._compilation import note_compilation

note_compilation(__file__, "the arm's chain, IK refinement, clearance bounds and splines")

from ._advice import UnreachableStrokeError, placement_advice
from ._assembly import (
    RobotHandles,
    RobotLayout,
    add_robot,
    filter_paddle_collisions,
    model_effort_limits,
    resolve_model,
)
from ._control import (
    ArmController,
    ControllerParams,
    add_arm_controller,
)
from ._derive import (
    cache_dir,
    check_placement,
    describe_robot,
)
from ._description import (
    RobotDescription,
    StrikingWorkspace,
    humanoid,
)
from ._dynamics import joint_torques
from ._guided_knots import GuideArrays
from ._ik_options import (
    IkOptions,
    select_solver,
)
from ._kinematics import (
    HUMANOID_SEEDS,
    Q_READY,
    ArmKinematics,
)
from ._lean import LeanGeometry, lean_geometry, lean_offset
from ._meshes import drake_mesh
from ._model import (
    ARM_JOINT_NAMES,
    ARM_URL,
    BLADE_RADIUS,
    MODELS_DIR,
    PACKAGE_XML,
    PADDLE_BODY_NAME,
    PAPER_STRIKING_FACES,
    PAPER_STRIKING_POINTS_R,
    READY_N_FOREHAND_W,
    READY_P_WP,
    TABLE_URL,
    X_WR,
    ArmScene,
    Face,
    JointLimits,
    add_arm,
    add_arm_and_table,
    add_table,
    face_normal_sign,
    joint_limits,
    make_parser,
    p_W_from_R,
    paper_striking_points_W,
)
from ._paddle_bound import PaddleBound, clear_kernel, paddle_bound, paddle_clear
from ._place import MOUNTS, Placement, ball_targets, place_robot
from ._sim import (
    ArmSimDiagram,
    ArmSimResult,
    build_arm_diagram,
    forehand_swing_targets,
    simulate_arm,
)
from ._spec import (
    BASE_KINDS,
    HUMANOID_URL,
    PADDLE_URL,
    RobotSpec,
    SteppingParams,
)
from ._spline import HermiteSpline
from ._strokes import (
    QD_FACTOR,
    STROKE_STYLES,
    designed_stroke,
    feasible_stroke,
    stroke_time_scale,
)
from ._sweep import (
    SWEEP_NORMAL_W,
    WorkspaceSweep,
    sweep_workspace,
)
from ._trajectory import (
    JointTrajectory,
    KnotRefinement,
    extrapolating_guide,
    joint_spline,
    solve_knots,
    trajectory_ik,
    with_paddle_velocity,
)

__all__ = [
    "joint_torques",
    "MOUNTS",
    "ball_targets",
    "drake_mesh",
    "Placement",
    "place_robot",
    "placement_advice",
    "UnreachableStrokeError",
    "BASE_KINDS",
    "HUMANOID_SEEDS",
    "HUMANOID_URL",
    "PADDLE_URL",
    "RobotHandles",
    "RobotLayout",
    "RobotSpec",
    "SWEEP_NORMAL_W",
    "QD_FACTOR",
    "STROKE_STYLES",
    "SteppingParams",
    "designed_stroke",
    "feasible_stroke",
    "stroke_time_scale",
    "WorkspaceSweep",
    "add_robot",
    "cache_dir",
    "check_placement",
    "describe_robot",
    "filter_paddle_collisions",
    "model_effort_limits",
    "resolve_model",
    "sweep_workspace",
    "RobotDescription",
    "StrikingWorkspace",
    "humanoid",
    "LeanGeometry",
    "lean_geometry",
    "lean_offset",
    "ARM_JOINT_NAMES",
    "ARM_URL",
    "ArmController",
    "ArmKinematics",
    "ArmScene",
    "ArmSimDiagram",
    "ArmSimResult",
    "BLADE_RADIUS",
    "ControllerParams",
    "Face",
    "GuideArrays",
    "IkOptions",
    "JointLimits",
    "HermiteSpline",
    "PaddleBound",
    "clear_kernel",
    "paddle_bound",
    "paddle_clear",
    "JointTrajectory",
    "KnotRefinement",
    "MODELS_DIR",
    "PACKAGE_XML",
    "PADDLE_BODY_NAME",
    "PAPER_STRIKING_FACES",
    "PAPER_STRIKING_POINTS_R",
    "Q_READY",
    "READY_N_FOREHAND_W",
    "READY_P_WP",
    "TABLE_URL",
    "X_WR",
    "add_arm",
    "add_arm_controller",
    "add_arm_and_table",
    "add_table",
    "build_arm_diagram",
    "extrapolating_guide",
    "face_normal_sign",
    "forehand_swing_targets",
    "joint_limits",
    "joint_spline",
    "make_parser",
    "p_W_from_R",
    "paper_striking_points_W",
    "select_solver",
    "simulate_arm",
    "solve_knots",
    "trajectory_ik",
    "with_paddle_velocity",
]
