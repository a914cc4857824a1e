"""Camera, ball estimator and strike planner as one Drake LeafSystem, its state in the Context.

At every camera capture time t_k = phase + k / rate_hz the system samples the true ball position
with the camera's noise, outliers and dropouts (`pingpong.perception.sample_camera`; the sample
reaches the estimator after the camera latency), feeds the `BallEstimator`, and — every
``replan_period``, while the planned impact is more than ``lock_time`` away — predicts the
striking point and re-plans when it moved by more than ``replan_tolerance`` (and its new
impact is not inside the lock window either: then the swing in force stays).

Everything that changes lives in the Context (Drake: "a System may not maintain state in any
place other than a State object"), so one diagram serves every ball:

- abstract state ``camera``: the camera's numpy generator, its phase, the index k of the next
  capture and the queue of samples not yet delivered;
- abstract state ``estimator``: the `BallEstimator`;
- abstract state ``planning``: the current `StrikePlan` (None before the first) and the time of
  the last prediction (for ``replan_period``);
- abstract state ``record``: the `PlannerRecord` of the ball;
- abstract parameter ``predictor``: the `PredictorParams` (the hitting plane may differ per ball).

`StrikeSystem.start_ball` seeds the generator (the phase is its first draw, then the samples'
noise, in capture order) and resets the rest. The values are immutable: an update builds new
ones from copies, so Drake's copies of the state (at every step, and when cloning a context)
may share them.

Capture timing: Drake's periodic events have their phase fixed when the system is built, the
phase here is drawn per ball. The loop that runs the simulation stops at each
`next_capture_time` and calls `capture` there with the ball's position, so the camera samples
exactly at t_k (`pingpong.evaluation.add_player`: the system sits beside the diagram, in a
context of its own, and its ``reference`` output is played back to the controller).
"""

from __future__ import annotations

import logging
import math
import time

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, Context, LeafSystem, State

from pingpong.exceptions import PingpongError
from pingpong.perception import (
    BallEstimator,
    CameraParams,
    EstimatorParams,
    PredictorParams,
    StrikePrediction,
)
from pingpong.robot import Face, RobotLayout
from sadmp import SADMPError

from ._footwork import base_state
from ._latency import LatencyParams
from ._plan import StrikePlan
from ._planner import StrikePlanner
from ._record import PlannerRecord
from ._reference import PlanReference
from ._replan import keeps
from ._strike_point import predict_on_estimate
from ._system_state import (
    CameraState,
    EstimateState,
    PlanningState,
)

__all__ = ["StrikeSystem"]

_LOG = logging.getLogger(__name__)
_PLANNER_ERRORS = (PingpongError, SADMPError, ValueError, ArithmeticError, RuntimeError,
                   np.linalg.LinAlgError)


class StrikeSystem(LeafSystem):
    """The robot's perception and planning loop (see the module docstring for its state).

    .. pydrake_system::

        name: StrikeSystem
        input_ports:
        - ball_state
        output_ports:
        - reference

    ``ball_state`` (9,): the true ball state [p_WB m, v_WB_W m/s, w_WB rad/s] (the camera reads
    p_WB). ``reference`` (21,): the joint reference [q rad, q-dot rad/s, q-double-dot rad/s^2] of
    the current plan at the context's time (the ready posture, at rest, before the first plan).

    Args:
        planner: The strike planner (model, kinematics, parameters); its ``predictor`` is the
            default of the ``predictor`` parameter.
        camera: Camera parameters.
        estimator: Estimator parameters.
        seed: Seed of the camera in a default context (each ball's: `start_ball`).
        layout: Where the arm joints and base axes sit in the plant's positions: the
            ``reference`` is then [q, q-dot, q-double-dot] of all of them (3 n); None: the
            arm's own (21,).
        latency: The planning latency and the actuation delay (none if None): a plan made at
            a capture t is computed for, and takes effect at, t + planning + actuation; the
            ``reference`` leads the plan by ``actuation`` (the diagram delays it that much).

    """

    def __init__(
        self,
        planner: StrikePlanner,
        camera: CameraParams,
        estimator: EstimatorParams,
        seed: int = 0,
        layout: RobotLayout | None = None,
        latency: LatencyParams | None = None,
    ) -> None:
        super().__init__()
        camera.validate()
        self.latency = (latency or LatencyParams()).validate()
        self.planner = planner
        self.camera = camera
        self.estimator_params = estimator
        self.period = 1.0 / camera.rate_hz  # s between captures
        self._ready = np.concatenate([planner.q_ready, np.zeros(14)])
        self.layout = layout
        self._reference = PlanReference(self._ready, layout, self.latency.actuation)
        self._predictor_index = self.DeclareAbstractParameter(
            AbstractValue.Make(planner.predictor))
        self._camera_index = self.DeclareAbstractState(AbstractValue.Make(self._new_camera(seed)))
        self._estimator_index = self.DeclareAbstractState(
            AbstractValue.Make(EstimateState(self._new_estimator())))
        self._planning_index = self.DeclareAbstractState(
            AbstractValue.Make(PlanningState(None, -math.inf)))
        self._record_index = self.DeclareAbstractState(AbstractValue.Make(PlannerRecord()))
        self.DeclareVectorOutputPort(
            "reference", self._reference.ready_out.size, self._calc_reference,
            {self.time_ticket(), self.abstract_state_ticket(self._planning_index)})

    # -- per-ball set-up and read-out ------------------------------------------------------
    def start_ball(self, context: Context, seed: int, target: np.ndarray | None = None
                   ) -> None:
        """Reset this system's state in its context for a new ball seeded by ``seed``.

        The camera's generator is ``numpy.random.default_rng(seed)``; its first draw is the
        phase of the captures in [0, 1 / rate_hz) s. The estimator, plan and record restart.

        Args:
            context: This system's context (e.g. from ``GetMyMutableContextFromRoot``).
            seed: The ball's seed.
            target: The ball's landing target (3,) [m] in W (None: the planner's).
        """
        context.SetAbstractState(self._camera_index, self._new_camera(seed))
        context.SetAbstractState(self._estimator_index, EstimateState(self._new_estimator()))
        context.SetAbstractState(self._planning_index, PlanningState(
            None, -math.inf, target=None if target is None else np.array(target, float)))
        context.SetAbstractState(self._record_index, PlannerRecord())

    def next_ball(self, context: Context, target: np.ndarray | None = None) -> None:
        """Start tracking the next ball of a rally at the context's time.

        The camera runs on (samples captured before now are dropped); the estimator and the
        record restart; the arm keeps following the last plan (its return to the ready
        posture) until the next plan swings, and the base starts the next stance from where
        it stands.

        Args:
            context: This system's context.
            target: The next ball's landing target (3,) [m] in W (None: the planner's).
        """
        t = context.get_time()
        cam = self._camera(context)
        context.SetAbstractState(self._camera_index, cam.replaced(
            queue=tuple(q for q in cam.queue if q[1] >= t)))
        planning = self._planning(context).promoted(t + self.latency.actuation)
        context.SetAbstractState(self._estimator_index, EstimateState(self._new_estimator()))
        context.SetAbstractState(self._planning_index, PlanningState(
            None, -math.inf, hold=planning.plan or planning.hold,
            target=None if target is None else np.array(target, float)))
        context.SetAbstractState(self._record_index, PlannerRecord())

    def target(self, context: Context) -> np.ndarray:
        """The current ball's landing target (3,) [m] in W."""
        target = self._planning(context).target
        return np.array(self.planner.params.landing_target if target is None else target,
                        float)

    def set_predictor(self, context: Context, predictor: PredictorParams) -> None:
        """Set the predictor parameters (e.g. a ball's own hitting plane) in its context."""
        context.get_mutable_abstract_parameter(self._predictor_index).set_value(predictor)

    def predictor(self, context: Context) -> PredictorParams:
        """The predictor parameters in a context."""
        return context.get_abstract_parameter(self._predictor_index).get_value()

    def next_capture_time(self, context: Context) -> float:
        """The first capture time after the context's time [s].

        A capture due at the context's time itself is taken at the start of the next step; stop
        a simulator at each of these times (``AdvanceTo``) to sample exactly at t_k.
        """
        return self._camera(context).next_time(context.get_time(), self.period)

    def current_plan(self, context: Context) -> StrikePlan | None:
        """The latest plan in a context, in effect or pending (None before the first plan)."""
        planning = self._planning(context)
        return planning.plan if planning.pending is None else planning.pending[1]

    def _planning(self, context: Context) -> PlanningState:
        return context.get_abstract_state(self._planning_index).get_value()

    def record(self, context: Context) -> PlannerRecord:
        """The planner's record of the ball in a context."""
        return context.get_abstract_state(self._record_index).get_value()

    def estimator(self, context: Context) -> BallEstimator:
        """The ball filter in a context (read only: the state's copies share it)."""
        return context.get_abstract_state(self._estimator_index).get_value().estimator

    # -- internals -------------------------------------------------------------------------
    def _new_camera(self, seed: int) -> CameraState:
        rng = np.random.default_rng(seed)
        phase = float(rng.uniform(0.0, self.period))
        return CameraState(rng, phase, 0, ())

    def _new_estimator(self) -> BallEstimator:
        return BallEstimator(self.planner.ball_params, self.estimator_params)

    def _camera(self, context: Context) -> CameraState:
        return context.get_abstract_state(self._camera_index).get_value()

    def reference_at(self, context: Context, times: np.ndarray) -> np.ndarray:
        """The ``reference`` output at each of ``times`` (K,) [s] with the context's state.

        What the port gives at those times while the state stays as it is, shape (K, size).
        """
        return self._reference.many(self._planning(context), times)

    def _calc_reference(self, context: Context, output: BasicVector) -> None:
        """The reference at the context's time."""
        output.SetFromVector(self._reference(self._planning(context), context.get_time()))

    def capture(self, context: Context, p_WB: np.ndarray) -> None:
        """The step at a stop of the loop: promote a due plan, take a due capture.

        The simulation's loop calls this at its start and at each `next_capture_time` it
        stops at; a due capture samples the ball, delivers the due samples and maybe
        re-plans. The context's ball filter is updated in place (the state it writes is the
        one it reads, so no copy of the filter is kept for the state before).

        Args:
            context: This system's context.
            p_WB: The true ball position (3,) [m] in W at the context's time.
        """
        state = context.get_mutable_state()
        cam = self._camera(context)
        t = context.get_time()
        planning = self._planning(context)
        promoted = planning.promoted(t + self.latency.actuation)
        if promoted is not planning:
            state.get_mutable_abstract_state(self._planning_index).set_value(promoted)
        if not cam.due(t, self.period):
            return
        cam, delivered = cam.captured(t, np.asarray(p_WB), self.camera, self.period)
        state.get_mutable_abstract_state(self._camera_index).set_value(cam)
        if not delivered:
            return
        est = self.estimator(context)
        fresh = False
        for _, t_capture, z in delivered:
            fresh |= est.update(t_capture, z)
        state.get_mutable_abstract_state(self._estimator_index).set_value(EstimateState(est))
        if fresh and est.initialized and est.t is not None:
            self._maybe_plan(context, state, t, est, promoted)

    def _maybe_plan(self, context: Context, state: State, t: float, est: BallEstimator,
                    planning: PlanningState) -> None:
        """Predict and re-plan unless busy, locked, too soon, or the ball does not come.

        ``planning`` is the state of this step (its due plan promoted). The plan is made for
        t_plan = t + latency.planning + latency.actuation: it starts from the reference in
        effect then, and takes effect then (or, ``measured``, when the wall-clock planning
        time has passed, if later).
        """
        p, lat = self.planner.params, self.latency
        if planning.pending is not None:
            return  # the planner still computes the last plan
        t_plan = t + lat.planning + lat.actuation
        plan = planning.plan
        if plan is not None and plan.t_hit - t_plan < p.lock_time:
            return  # locked (or already past the hit)
        if t - planning.t_last < p.replan_period - 1e-9:
            return
        predictor = self.predictor(context)
        if est.x[4] >= 0.0 or (predictor.strike_point != "flight"
                               and est.x[1] < predictor.y_strike):
            return  # the ball moves away from the robot, or has passed the hitting plane
        t0, t_last = time.perf_counter(), planning.t_last
        planning = planning.replaced(t_last=t, t_first=min(planning.t_first, t))
        stepping = self.planner.robot.stepping is not None and self.layout is not None
        reference, base_ref = self._reference.arm_and_base(planning, t_plan)
        base = base_state(base_ref) if stepping else np.zeros(4)
        record = self.record(context)
        pred, planning = self._predict(state, planning, predictor, est, base, t, record)
        if pred is None:
            return
        record = record.predicted(t, pred, float(est.t), est.x)
        if plan is not None and keeps(plan, pred, t_plan, p):
            self._set_record(state, record)
            return
        choice = planning.choice
        try:
            out = self.planner.plan_from_prediction(
                t_plan, pred, reference, plan, base if stepping else None,
                None if choice is None else choice.face, target=planning.target,
                postures=planning.postures,
                defer_cold=pred.t_S - t_plan - self.period >= p.min_swing_time)
        except _PLANNER_ERRORS as err:  # a bug must not end the simulation
            _LOG.warning("planner failed at t=%.4f s: %r", t, err, exc_info=True)
            self._fail(state, record, f"planner_error: {err!r}")
            return
        latency = time.perf_counter() - t0
        if out.posture is not None:  # the plan follows at the next attempt
            self._keep_posture(state, planning, t_last, out.posture, record, latency)
            return
        planning = planning.replaced(postures=())  # (used by this attempt only)
        state.get_mutable_abstract_state(self._planning_index).set_value(planning)
        if out.plan is None:
            self._fail(state, record, out.reason)
            return
        hold = planning.hold
        if hold is not None and plan is None and out.plan.t_start < hold.t_end + hold.return_time:
            _LOG.warning("t=%.3f s: the swing starts at %.3f s, before the return to the ready "
                         "posture ends (%.3f s)", t, out.plan.t_start,
                         hold.t_end + hold.return_time)
        self._set_record(state, record.planned(out.plan, latency))
        t_effect = t_plan if lat.planning_mode == "fixed" else max(
            t_plan, t + lat.actuation + latency)
        planning = (planning.replaced(plan=out.plan)
                    if t_effect <= t + lat.actuation + 1e-12
                    else planning.replaced(pending=(t_effect, out.plan)))
        state.get_mutable_abstract_state(self._planning_index).set_value(planning)

    def _predict(self, state: State, planning: PlanningState, predictor: PredictorParams,
                 est: BallEstimator, base: np.ndarray, t: float, record: PlannerRecord
                 ) -> tuple[StrikePrediction | None, PlanningState]:
        """The striking point's prediction (`predict_on_estimate`) and the state to keep.

        Stores the state (its prediction time, the flight's choice) and, when there is no
        prediction, the record's reason.
        """
        pred, choice, reason = predict_on_estimate(self.planner, predictor, est, base,
                                                   planning.t_first, planning.choice)
        if choice is not planning.choice:
            planning = planning.replaced(choice=choice)
        state.get_mutable_abstract_state(self._planning_index).set_value(planning)
        if pred is None:
            self._fail(state, record, reason)
        return pred, planning

    def _keep_posture(self, state: State, planning: PlanningState, t_last: float, posture:
                      tuple[Face, np.ndarray], record: PlannerRecord, latency: float) -> None:
        """Keep a posture solved ahead of its plan; ``t_last`` stays (not a replan_period)."""
        self._set_record(state, record.posture_solved(latency))
        state.get_mutable_abstract_state(self._planning_index).set_value(planning.replaced(
            t_last=t_last,
            postures=(*(x for x in planning.postures if x[0] is not posture[0]), posture)))

    def _set_record(self, state: State, record: PlannerRecord) -> None:
        state.get_mutable_abstract_state(self._record_index).set_value(record)

    def _fail(self, state: State, record: PlannerRecord, reason: str | None) -> None:
        _LOG.debug("no plan: %s", reason)
        self._set_record(state, record.failed(reason))
