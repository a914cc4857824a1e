# ruff: noqa: E402  (the compilation note comes before the imports that compile)
from pingpong._compilation import note_compilation

note_compilation(__file__, "the striking point's choice, the footwork and the paths")

from ._aim import AIM_KINDS, AimParams, aim_against, aim_target
from ._footwork import (
    AxisMotion,
    BaseMotion,
    axis_motion,
    gentlest_motion,
    reach_interval,
    reachable_box,
)
from ._latency import PLANNING_MODES, LatencyParams
from ._methods import (
    METHOD_NAMES,
    METHODS,
    FixedFaceMethod,
    NearestDmpMethod,
    SadmpMethod,
    StrikeMethod,
    strike_method,
)
from ._params import (
    FollowThroughParams,
    KnotIkParams,
    PlannerParams,
    ReturnShootingParams,
)
from ._paths import (
    DmpPath,
    dmp_path,
)
from ._plan import (
    PlanOutcome,
    StrikePlan,
)
from ._planner import (
    StrikePlanner,
)
from ._record import (
    PlannerRecord,
)
from ._reference import PlanReference
from ._replan import keeps, misses_ball
from ._requirement import (
    FastRequirement,
    StrikeError,
    StrikeRequirement,
    StrikingParams,
    fast_requirement,
    solve_strike,
)
from ._stance import stance_motion
from ._strike_point import (
    ChoiceGeometry,
    StrikePoint,
    candidate_planes,
    choose_strike_point,
)
from ._system import (
    StrikeSystem,
)
from ._system_state import PlanningState

__all__ = [
    "PlanReference",
    "PlanningState",
    "AIM_KINDS",
    "AimParams",
    "LatencyParams",
    "PLANNING_MODES",
    "aim_against",
    "aim_target",
    "AxisMotion",
    "BaseMotion",
    "ChoiceGeometry",
    "StrikePoint",
    "axis_motion",
    "gentlest_motion",
    "candidate_planes",
    "choose_strike_point",
    "reach_interval",
    "reachable_box",
    "stance_motion",
    "DmpPath",
    "FastRequirement",
    "FixedFaceMethod",
    "FollowThroughParams",
    "KnotIkParams",
    "METHODS",
    "METHOD_NAMES",
    "NearestDmpMethod",
    "PlanOutcome",
    "PlannerParams",
    "PlannerRecord",
    "ReturnShootingParams",
    "SadmpMethod",
    "StrikeError",
    "StrikeMethod",
    "StrikePlan",
    "StrikePlanner",
    "StrikeRequirement",
    "StrikeSystem",
    "StrikingParams",
    "dmp_path",
    "fast_requirement",
    "keeps",
    "misses_ball",
    "solve_strike",
    "strike_method",
]
