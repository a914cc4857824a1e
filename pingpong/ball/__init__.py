# ruff: noqa: E402  (the compilation note comes before the imports that compile)
from pingpong._compilation import note_compilation

note_compilation(__file__, "the ball's flight, bounces and shooting")

from ._advance import (
    advance,
    rollout,
    simulate,
    state_from_record,
)
from ._data import (
    DEFAULT_SUBSET,
    BallDataError,
    load_ball_states,
)
from ._flight import (
    rk4_step,
)
from ._kernels import rebound_kernel, solve_kernel
from ._period import BallPeriod, PaddleReader, free_flight
from ._planes import planes_kernel, planes_rows_kernel
from ._rebound import (
    impulse_rebound,
    kinetic_energy,
    paddle_rebound,
    table_rebound,
)
from ._shoot_kernel import CONVERGED as SHOOT_CONVERGED
from ._shoot_kernel import NOT_CONVERGED as SHOOT_NOT_CONVERGED
from ._shoot_kernel import shoot_events_kernel
from ._shooting import (
    FlightEvents,
    ShootingError,
    ShootingOptions,
    ShootingResult,
    ballistic_velocity,
    events_residual,
    fly_to_events,
    shoot,
    shoot_events,
    shoot_kernel_options,
    shoot_position,
)
from ._sources import (
    PAPER_NEW_POINTS,
    STRIKE_PLANE_KEY,
    GeneratedBall,
    Launcher,
    PaperPoints,
    RallyFile,
    file_balls,
    launcher_balls,
    paper_point_balls,
    record_from_state,
    shoot_velocity,
)
from ._sources import BallSource as _FileSources
from ._spin_source import (
    SPIN_SOURCES,
    convert_deepmind_spin,
    deepmind_params,
    spin_source,
)
from ._step_kernel import free_flight_kernel
from ._strokes import Strokes, stroke_balls
from ._system import (
    BallSystem,
    PaddleSelector,
    connect_paddle,
)
from ._table import (
    FLOOR_Z,
    NET_HALF_LENGTH,
    NET_HEIGHT,
    STATE_KEYS,
    TABLE_HALF_LENGTH,
    TABLE_HALF_WIDTH,
    BallEvent,
    BallModelError,
    BallParams,
    PaddleMotion,
    RolloutResult,
    ball_phys,
    contact_tuple,
    flight_tuple,
)

#: A scenario's ball source (a tagged union in YAML: ``balls: !Strokes {count: 60}``).
BallSource = _FileSources | Strokes

__all__ = [
    "FLOOR_Z",
    "RolloutResult",
    "impulse_rebound",
    "BallDataError",
    "BallEvent",
    "BallModelError",
    "BallParams",
    "BallPeriod",
    "free_flight",
    "free_flight_kernel",
    "BallSource",
    "BallSystem",
    "PaddleReader",
    "DEFAULT_SUBSET",
    "FlightEvents",
    "GeneratedBall",
    "Launcher",
    "NET_HALF_LENGTH",
    "NET_HEIGHT",
    "PAPER_NEW_POINTS",
    "PaddleMotion",
    "PaddleSelector",
    "PaperPoints",
    "RallyFile",
    "STATE_KEYS",
    "ShootingError",
    "ShootingOptions",
    "ShootingResult",
    "SHOOT_CONVERGED",
    "SHOOT_NOT_CONVERGED",
    "STRIKE_PLANE_KEY",
    "Strokes",
    "TABLE_HALF_LENGTH",
    "TABLE_HALF_WIDTH",
    "SPIN_SOURCES",
    "advance",
    "convert_deepmind_spin",
    "deepmind_params",
    "spin_source",
    "ball_phys",
    "contact_tuple",
    "flight_tuple",
    "ballistic_velocity",
    "connect_paddle",
    "events_residual",
    "file_balls",
    "fly_to_events",
    "kinetic_energy",
    "launcher_balls",
    "load_ball_states",
    "paddle_rebound",
    "planes_kernel",
    "planes_rows_kernel",
    "rebound_kernel",
    "paper_point_balls",
    "record_from_state",
    "rk4_step",
    "rollout",
    "shoot",
    "shoot_events",
    "shoot_events_kernel",
    "shoot_kernel_options",
    "shoot_position",
    "shoot_velocity",
    "simulate",
    "solve_kernel",
    "stroke_balls",
    "state_from_record",
    "table_rebound",
]
