from ._balls import (
    balls_for,
)
from ._evaluate import (
    EvaluatedBall,
    ball_seed,
    evaluate,
    load_strike_model,
    run_ball,
)
from ._metrics import (
    Reachability,
    ball_metrics,
    reachability,
    summarize,
)
from ._plots import (
    plot_hit_map,
    plot_landing_map,
    plot_pca_styles,
    write_comparison_plots,
    write_evaluation_plots,
)
from ._results import (
    BallResult,
)
from ._simulate import (
    simulate_ball,
)

__all__ = [
    "BallResult",
    "EvaluatedBall",
    "Reachability",
    "ball_metrics",
    "ball_seed",
    "balls_for",
    "evaluate",
    "load_strike_model",
    "plot_hit_map",
    "plot_landing_map",
    "plot_pca_styles",
    "reachability",
    "run_ball",
    "simulate_ball",
    "summarize",
    "write_comparison_plots",
    "write_evaluation_plots",
]
