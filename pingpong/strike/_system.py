"""Camera, ball estimator and strike planner as one Drake LeafSystem with a periodic update.

Input port ``ball_state`` (9,): the true ball state [p_WB m, v_WB_W m/s, w_WB rad/s].
Output port ``reference`` (21,): the joint reference [q rad, q-dot rad/s, q-double-dot rad/s^2]
of the current plan (the ready posture before the first plan).

Every camera period (offset by a seeded phase) the update samples the ball's position with the
camera's noise, outliers and dropouts (`pingpong.perception.CameraParams`; the sample reaches the
estimator after the camera latency), feeds the `BallEstimator`, and — every ``replan_period``,
while the planned impact is more than ``lock_time`` away — predicts the striking point and
re-plans when it moved by more than ``replan_tolerance``. The plan is held in an abstract state
(so the output's cache follows it); the camera's generator, the estimator and the records are
Python objects owned by this system: one system simulates one ball, deterministically.
"""

from __future__ import annotations

import collections
import dataclasses
import logging
import time

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, Context, LeafSystem, State

from pingpong.exceptions import PingpongError
from pingpong.perception import (
    BallEstimator,
    CameraParams,
    EstimatorParams,
    StrikePrediction,
    predict_strike,
)
from sadmp import SADMPError

from ._planner import StrikePlan, StrikePlanner

__all__ = ["PlannerRecord", "StrikeSystem"]

_LOG = logging.getLogger(__name__)


@dataclasses.dataclass
class PlannerRecord:
    """What the planner did during one ball.

    Attributes:
        latencies_s: Wall-clock time of each plan, estimate to joint spline [s].
        n_plans: Plans made (accepted plans).
        reason: The last reason no plan was made (None once a plan exists and no attempt
            failed after it).
        first_plan_reason: The reason of the first failed attempt before any plan, or None.
        plans: Every accepted plan, in order.
        predictions: (time [s], prediction) of every prediction made.
        last_estimate: (time [s], ball estimate (9,)) behind the last prediction, or None.

    """

    latencies_s: list[float] = dataclasses.field(default_factory=list)
    n_plans: int = 0
    reason: str | None = None
    first_plan_reason: str | None = None
    plans: list[StrikePlan] = dataclasses.field(default_factory=list)
    predictions: list[tuple[float, StrikePrediction]] = dataclasses.field(default_factory=list)
    last_estimate: tuple[float, np.ndarray] | None = None


class StrikeSystem(LeafSystem):
    """The robot's perception and planning loop (see the module docstring).

    Args:
        planner: The strike planner (model, kinematics, parameters).
        camera: Camera parameters.
        estimator: Estimator parameters.
        seed: Seed of the camera's phase, noise, outliers and dropouts.

    """

    def __init__(
        self,
        planner: StrikePlanner,
        camera: CameraParams,
        estimator: EstimatorParams,
        seed: int,
    ) -> None:
        super().__init__()
        camera.validate()
        self.planner = planner
        self.camera = camera
        self.rng = np.random.default_rng(seed)
        self.estimator = BallEstimator(planner.ball_params, estimator)
        self.record = PlannerRecord()
        self._queue: collections.deque[tuple[float, float, np.ndarray]] = collections.deque()
        self._last_plan_time = -np.inf
        self._ready = np.concatenate([planner.q_ready, np.zeros(14)])
        period = 1.0 / camera.rate_hz
        phase = float(self.rng.uniform(0.0, period))
        self._ball_port = self.DeclareVectorInputPort("ball_state", 9)
        self._plan_index = self.DeclareAbstractState(AbstractValue.Make(_PlanHolder(None)))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, phase, self._update)
        self.DeclareVectorOutputPort("reference", 21, self._calc_reference,
                                     {self.time_ticket(), self.all_state_ticket()})

    def current_plan(self, context: Context) -> StrikePlan | None:
        """The plan held in a context (None before the first plan)."""
        return context.get_abstract_state(self._plan_index).get_value().plan

    def _calc_reference(self, context: Context, output: BasicVector) -> None:
        plan = self.current_plan(context)
        t = context.get_time()
        output.SetFromVector(self._ready if plan is None else plan.reference(t))

    def _measure(self, t: float, p_WB: np.ndarray) -> None:
        """One camera sample (the draws of `pingpong.perception.measure`), queued until due."""
        cam = self.camera
        z = p_WB + self.rng.normal(0.0, cam.sigma, 3)
        if self.rng.random() < cam.outlier_prob:
            z = z + self.rng.normal(0.0, cam.outlier_sigma, 3)
        if self.rng.random() < cam.dropout_prob:
            z = np.full(3, np.nan)
        self._queue.append((t + cam.latency, t, z))

    def _update(self, context: Context, state: State) -> None:
        t = context.get_time()
        x_true = self._ball_port.Eval(context)
        self._measure(t, np.asarray(x_true[0:3]))
        fresh = False
        while self._queue and self._queue[0][0] <= t + 1e-9:
            _, t_cap, z = self._queue.popleft()
            fresh |= self.estimator.update(t_cap, z)
        est = self.estimator
        if not (fresh and est.initialized and est.t is not None):
            return
        p = self.planner.params
        plan = self.current_plan(context)
        if plan is not None and plan.t_hit - t < p.lock_time:
            return  # locked (or already past the hit)
        if t - self._last_plan_time < p.replan_period - 1e-9:
            return
        if est.x[4] >= 0.0 or est.x[1] < self.planner.predictor.y_strike:
            return  # the ball moves away from the robot, or has passed the hitting plane
        t0 = time.perf_counter()
        pred = predict_strike(est.x, est.P, est.t, self.planner.ball_params,
                              self.planner.predictor, bounced_before=est.n_bounces > 0)
        self._last_plan_time = t
        if pred is None:
            self._fail("no_crossing: the predicted ball does not cross the hitting plane "
                       "after a bounce")
            return
        self.record.predictions.append((t, pred))
        self.record.last_estimate = (float(est.t), est.x)
        if plan is not None and (
            np.linalg.norm(pred.p_WS - plan.p_WS) < p.replan_tolerance
            and abs(pred.t_S - plan.t_hit) * 1.0 < p.replan_tolerance
        ):
            return
        reference = self._ready if plan is None else plan.reference(t)
        try:
            out = self.planner.plan_from_prediction(t, pred, reference, plan)
        except (PingpongError, SADMPError, ValueError, ArithmeticError, RuntimeError,
                np.linalg.LinAlgError) as err:  # a bug must not end the simulation
            _LOG.warning("planner failed at t=%.4f s: %r", t, err, exc_info=True)
            self._fail(f"planner_error: {err!r}")
            return
        latency = time.perf_counter() - t0
        if out.plan is None:
            self._fail(out.reason)
            return
        self.record.latencies_s.append(latency)
        self.record.n_plans += 1
        self.record.plans.append(out.plan)
        self.record.reason = None
        state.get_mutable_abstract_state(self._plan_index).set_value(_PlanHolder(out.plan))

    def _fail(self, reason: str | None) -> None:
        self.record.reason = reason
        if self.record.n_plans == 0 and self.record.first_plan_reason is None:
            self.record.first_plan_reason = reason
        _LOG.debug("no plan: %s", reason)


@dataclasses.dataclass(frozen=True)
class _PlanHolder:
    """Immutable wrapper of the current plan for the abstract state (copies share it)."""

    plan: StrikePlan | None

    def __copy__(self) -> _PlanHolder:
        return self

    def __deepcopy__(self, memo: dict) -> _PlanHolder:
        return self
