"""The Python API checks its inputs as they are made, with the scenario reader's rules.

Each row builds an object or calls a function with one bad input; the error names the class's
field (or the argument) and the value. The command-line side of the same rules is the table of
``tests/test_errors.py``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from pydrake.common.schema import Transform

from pingpong.ball import BallModelError, BallParams, Launcher, PaperPoints, RallyFile, simulate
from pingpong.perception import CameraParams, EstimatorParams, PredictorParams
from pingpong.robot import ControllerParams, IkOptions, RobotSpec, SteppingParams
from pingpong.scenario import Scenario, ScenarioError, load_scenario, replace
from pingpong.strike import AimParams, LatencyParams, PlannerParams, StrikingParams

_STATE = np.array([0.1, 1.2, 0.3, -0.2, -5.0, 1.0, 0.0, 0.0, 0.0])


def _pose(translation: list[float]) -> Transform:
    X = Transform()
    X.translation = translation
    return X


# (call, error class, text the message holds)
CASES: list[tuple[str, Callable[[], object], type[Exception], str]] = [
    ("negative mass", lambda: BallParams(mass=-1), BallModelError,
     "BallParams.mass: must be in (0, 1] kg, got -1.0 kg"),
    ("nan radius", lambda: BallParams(radius=math.nan), BallModelError,
     "BallParams.radius: must be finite, got nan m"),
    ("text for a number", lambda: BallParams(k_drag="0.1"), BallModelError,
     "BallParams.k_drag: expected a number, got '0.1'"),
    ("bool for a number", lambda: CameraParams(sigma=True), ValueError,
     "CameraParams.sigma: expected a number, got True"),
    ("replace checks too", lambda: dataclasses.replace(BallParams(), k_drag=-1.0),
     BallModelError, "BallParams.k_drag: must be in [0, 10] 1/m"),
    ("camera rate", lambda: CameraParams(rate_hz=1e9), ValueError,
     "CameraParams.rate_hz: must be in (0, 10000] Hz, got 1000000000.0 Hz"),
    ("estimator integer", lambda: EstimatorParams(max_rejections=2.5), ValueError,
     "EstimatorParams.max_rejections: expected an integer, got 2.5"),
    ("predictor choice", lambda: PredictorParams(strike_point="everywhere"), ScenarioError,
     "PredictorParams.strike_point: must be one of plane, flight, got 'everywhere'"),
    ("predictor order", lambda: PredictorParams(step=0.4, horizon=0.3), ScenarioError,
     "PredictorParams.step: must be <= PredictorParams.horizon (0.3 s), got 0.4 s"),
    ("launcher length", lambda: Launcher(p_min=[0.0, 1.3]), ScenarioError,
     "Launcher.p_min: needs 3 numbers, got [0.0, 1.3] m"),
    ("launcher order", lambda: Launcher(bounce_min=[0.5, -0.6], bounce_max=[0.4, -0.5]),
     ScenarioError, "Launcher.bounce_min: must be <= Launcher.bounce_max ([0.4, -0.5] m) in "
                    "every component"),
    ("launcher absurd count", lambda: Launcher(count=10**12), ScenarioError,
     "Launcher.count: must be in [1, 100000], got 1000000000000"),
    ("paper points spin", lambda: PaperPoints(spin_max=-1.0), ScenarioError,
     "PaperPoints.spin_max: must be in [0, 1000] rad/s"),
    ("rally file first", lambda: RallyFile(first=-1), ScenarioError,
     "RallyFile.first: must be >= 0, got -1"),
    ("planner component", lambda: PlannerParams(landing_target=[0.0, 2.0, 0.0]), ScenarioError,
     "PlannerParams.landing_target[1]: must be in (0, 1.37] m"),
    ("striking order", lambda: StrikingParams(min_net_margin=0.3), ValueError,
     "StrikingParams.min_net_margin: must be <= StrikingParams.low_net_clearance (0.25 m)"),
    ("striking tries", lambda: StrikingParams(low_net_clearance=0.5), ValueError,
     "StrikingParams.low_net_clearance: must be <= StrikingParams.net_clearance (0.25 m)"),
    ("aim choice", lambda: AimParams(kind="lob"), ScenarioError,
     "AimParams.kind: must be one of fixed, random, forehand, away, got 'lob'"),
    ("latency range", lambda: LatencyParams(actuation=1.0), ScenarioError,
     "LatencyParams.actuation: must be in [0, 0.2] s, got 1.0 s"),
    ("controller gain", lambda: ControllerParams(kp=math.inf), ScenarioError,
     "ControllerParams.kp: must be finite, got inf 1/s^2"),
    ("ik integer", lambda: IkOptions(major_iterations=1.5), ScenarioError,
     "IkOptions.major_iterations: expected an integer, got 1.5"),
    ("stepping names", lambda: SteppingParams(lean_joints="waist"), ScenarioError,
     "SteppingParams.lean_joints: expected a list of names, got 'waist'"),
    ("robot base", lambda: RobotSpec(base="walking"), ScenarioError,
     "RobotSpec.base: must be one of fixed, stepping, got 'walking'"),
    ("robot nan pose", lambda: RobotSpec(X_WB=_pose([math.nan, -2.0, -0.15])), ScenarioError,
     "RobotSpec.X_WB.translation: must be finite, got [nan, -2.0, -0.15] m"),
    ("robot inf pose", lambda: RobotSpec(X_FH=_pose([0.0, math.inf, 0.0])), ScenarioError,
     "RobotSpec.X_FH.translation: must be finite"),
    ("scenario method", lambda: Scenario(method="blend"), ScenarioError,
     "method: must be one of"),
    ("scenario replace", lambda: replace(Scenario(), random_seed=-1), ScenarioError,
     "random_seed: must be in [0, 4294967295], got -1"),
    ("simulate nan state", lambda: simulate(np.full(9, math.nan), 0.1, 0.001), BallModelError,
     "x0[0] (pos_x): must be finite, got nan"),
    ("simulate shape", lambda: simulate(np.zeros(8), 0.1, 0.001), BallModelError,
     "x0: must be a state of shape (9,)"),
    ("simulate absurd size", lambda: simulate(_STATE, 1e9, 0.001), BallModelError,
     "more than 10,000,000"),
]


@pytest.mark.parametrize(("call", "error", "text"), [c[1:] for c in CASES],
                         ids=[c[0] for c in CASES])
def test_a_bad_input_is_refused_where_it_is_made(call: Callable[[], object],
                                                 error: type[Exception], text: str) -> None:
    """The call raises ``error`` whose message holds ``text`` (the field and the value)."""
    with pytest.raises(error) as info:
        call()
    assert text in str(info.value), str(info.value)


def test_the_defaults_and_the_shipped_scenarios_pass_the_same_rules() -> None:
    """Every parameter class builds with its defaults, an int given for a float field becomes a
    float, and a changed object is checked again by validate()."""
    for cls in (BallParams, CameraParams, EstimatorParams, PredictorParams, Launcher,
                PaperPoints, RallyFile, PlannerParams, StrikingParams, AimParams, LatencyParams,
                ControllerParams, IkOptions, SteppingParams, RobotSpec, Scenario):
        made = cls()
        assert made.validate() is made
    assert isinstance(BallParams(mass=1).mass, float)
    params = BallParams()
    params.radius = -0.02
    with pytest.raises(BallModelError, match="BallParams.radius"):
        params.validate()
    scenario = load_scenario("rally")
    scenario.planner.ik.impact_window = 0.0
    with pytest.raises(ScenarioError, match=r"^planner\.ik\.impact_window: must be > 0 s"):
        scenario.validate()


def test_a_scenario_file_is_parsed_once_and_its_repeated_keys_are_named(
        tmp_path: Path) -> None:
    """A key given twice at any depth is refused naming its path and both lines; a scenario
    name given twice too."""
    path = tmp_path / "twice.yaml"
    path.write_text("a:\n  planner:\n    ik:\n      impact_window: 0.04\n"
                    "      impact_window: 0.05\n")
    with pytest.raises(ScenarioError, match=r"a\.planner\.ik\.impact_window: given twice "
                                            r"\(lines 4 and 5\)"):
        load_scenario("a", path)
    path.write_text("a: {}\nb: {}\na: {method: sadmp}\n")
    with pytest.raises(ScenarioError, match=r"a: given twice \(lines 1 and 3\)"):
        load_scenario("b", path)
