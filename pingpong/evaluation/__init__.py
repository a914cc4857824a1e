# ruff: noqa: E402  (the compilation note comes before the imports that compile)
from pingpong._compilation import note_compilation

note_compilation(__file__, "the ball's quiet periods between the simulator's stops")

from ._balls import (
    balls_for,
)
from ._evaluate import (
    EvaluatedBall,
    ball_seed,
    capped_jobs,
    evaluate,
    load_strike_model,
    run_ball,
)
from ._executor import (
    EXECUTORS,
    Executor,
    InlineExecutor,
    ProcessExecutor,
    WorkerError,
    apply_logger_levels,
    check_executor,
    logger_levels,
    make_executor,
    usable_cpus,
)
from ._interval import IntervalBall, StopTest
from ._loop import Player, add_player
from ._metrics import (
    Reachability,
    ball_metrics,
    json_vector,
    reachability,
    summarize,
)
from ._playback import ReferencePlayback
from ._plots import (
    check_evaluation,
    draw_table,
    plot_hit_map,
    plot_landing_map,
    plot_pca_styles,
    read_evaluations,
    save_figure,
    table_figure,
    write_comparison_plots,
    write_evaluation_plots,
)
from ._ray import (
    RayExecutor,
    check_ray,
)
from ._records import (
    BallLog,
    EvaluationInterrupted,
    ball_line,
    check_output_dir,
    check_output_file,
    log_path_for,
    run_fingerprint,
    summary_lines,
    write_json_atomic,
)
from ._results import (
    BallResult,
)
from ._simulate import (
    RunEnd,
    StrikeSimulation,
    simulate_ball,
)
from ._sweep import (
    SweepCell,
    apply_override,
    parse_overrides,
    run_sweep,
    sweep_cells,
)
from ._sweep_report import (
    plot_sweep,
    sweep_table,
    write_sweep,
)

__all__ = [
    "json_vector",
    "save_figure",
    "capped_jobs",
    "apply_logger_levels",
    "logger_levels",
    "draw_table",
    "table_figure",
    "Player",
    "add_player",
    "EXECUTORS",
    "BallLog",
    "BallResult",
    "EvaluatedBall",
    "EvaluationInterrupted",
    "Executor",
    "InlineExecutor",
    "ProcessExecutor",
    "RayExecutor",
    "WorkerError",
    "Reachability",
    "StrikeSimulation",
    "IntervalBall",
    "ReferencePlayback",
    "RunEnd",
    "StopTest",
    "SweepCell",
    "apply_override",
    "ball_line",
    "ball_metrics",
    "check_executor",
    "check_ray",
    "check_evaluation",
    "check_output_dir",
    "check_output_file",
    "ball_seed",
    "balls_for",
    "evaluate",
    "load_strike_model",
    "log_path_for",
    "make_executor",
    "parse_overrides",
    "plot_sweep",
    "plot_hit_map",
    "plot_landing_map",
    "plot_pca_styles",
    "reachability",
    "read_evaluations",
    "run_ball",
    "run_fingerprint",
    "run_sweep",
    "simulate_ball",
    "summarize",
    "summary_lines",
    "sweep_cells",
    "sweep_table",
    "usable_cpus",
    "write_comparison_plots",
    "write_evaluation_plots",
    "write_json_atomic",
    "write_sweep",
]
