"""The strike planner: striking-point prediction -> requirement -> paddle path -> joint spline.

One plan (`StrikePlanner.plan_from_prediction`, for a `pingpong.perception.predict_strike`
prediction: the striking point p_WS, the time t_S, the incoming velocity and spin):

1. `fast_requirement`: the outgoing velocity to the scenario's landing target by shooting
   (warm-started from the previous plan), the racket law's paddle normal n_W and the paddle
   velocity v_WP_W; `solve_strike` (robust, slow) is the fallback when it finds no flight.
2. The face and the DMP weights by the strike method (`pingpong.strike.METHODS`).
3. The blade-centre goal p_WP* = p_WS - r_ball n_W (the ball touches the face at t_S) and the
   paddle path (`pingpong.strike.dmp_path` and the knots of ``_paths``): a re-plan keeps the
   swing's start and phase and stays continuous in position and velocity.
4. The joint angles at the impact and at the knots (the first knot is the current reference q
   itself), a C2 cubic joint spline through the impact at v_WP_W, and a joint-space quintic
   back to the ready posture. Knots that need a joint beyond ``knot_speed_factor`` times
   its limit give a swing in joint space, from now (`_slow_retry`). Before the swing starts
   (``swing_time`` before t_S) the arm holds the ready posture.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

import sadmp
from pingpong.ball import BallParams
from pingpong.exceptions import PingpongError, UnreachablePoseError
from pingpong.perception import PredictorParams, StrikePrediction
from pingpong.robot import (
    ArmKinematics,
    Face,
    JointTrajectory,
    RobotDescription,
    face_normal_sign,
    humanoid,
    with_paddle_velocity,
)
from sadmp import SADMPError, StyleAdaptiveDMP

from ._footwork import BaseMotion, lean_slack
from ._joint_swing import from_now, is_slow_arm, slow_arm_swing, slowest_return
from ._knots import solve_hit, strike_swing
from ._methods import StrikeMethod, strike_method
from ._params import PlannerParams
from ._paths import (
    DmpPath,
    approach_knots,
    dmp_path,
    follow_through_knots,
    normal_knots,
    replan_correction,
)
from ._plan import PlanOutcome, StrikePlan
from ._replan import misses_ball
from ._requirement import (
    FastRequirement,
    StrikeError,
    StrikingParams,
    fast_requirement,
    solve_strike,
)
from ._stance import stance_motion
from ._strike_point import ChoiceGeometry

__all__ = ["StrikePlanner"]

#: The failures `StrikePlanner.plan_from_prediction` tries again at ``low_net_clearance``.
_RETRIED = ("no_return", "unreachable", "ik_jump")


class StrikePlanner:
    """Plans and re-plans strikes for one ball (holds the warm starts between plans).

    Args:
        model: Strike model from `pingpong.learning.learn_strike_model`.
        kinematics: The arm's kinematics (shared; made if None).
        method: A name of `pingpong.strike.METHODS`, or a `StrikeMethod`.
        planner: Planner parameters (validated here).
        ball_params: Ball coefficients.
        predictor: Predictor parameters.
        striking: Return-planning parameters.
        robot: The robot (ready pose, comfortable points, stepping base); the humanoid if None.
            ``kinematics`` must be of the same robot.

    Raises:
        PingpongError: The model has no style faces, or an unknown method.
        ScenarioError: An invalid planner parameter.
    """

    def __init__(
        self,
        model: StyleAdaptiveDMP,
        kinematics: ArmKinematics | None = None,
        method: str | StrikeMethod = "sadmp",
        planner: PlannerParams | None = None,
        ball_params: BallParams | None = None,
        predictor: PredictorParams | None = None,
        striking: StrikingParams | None = None,
        robot: RobotDescription | None = None,
    ) -> None:
        if not hasattr(model, "style_faces_"):
            raise PingpongError("model.style_faces_: missing; learn the model with "
                                "pingpong.learning.learn_strike_model, or after "
                                "sadmp.load_model call demonstrations.attach_style_faces")
        self.model = model
        self.robot = robot or humanoid()
        self.kin = kinematics or ArmKinematics(robot=self.robot.spec, posture=self.robot.posture,
                                               seeds=self.robot.seeds)
        self.method: StrikeMethod = strike_method(method)
        self.params = (planner or PlannerParams()).validate()
        self.ball_params = ball_params or BallParams()
        self.predictor = predictor or PredictorParams()
        self.striking = striking or StrikingParams()
        low = dataclasses.replace(self.striking, net_clearance=self.striking.low_net_clearance)
        self._tries = (self.striking,) + ((low,) if low != self.striking else ())
        self.kin.set_stance(np.zeros(2))  # (a shared kinematics may hold another plan's stance)
        self.q_ready = self.kin.solve_pose(self.robot.ready_p_WP, self.robot.ready_n_forehand_W,
                                           Face.FOREHAND)
        self._X_ready = self.kin.forward_kinematics(self.q_ready)  # (the stance does not move it)
        # An arm too slow for the designed strokes swings in joint space where the path jumps.
        self.slow_arm = is_slow_arm(self.kin, self.q_ready, self.robot)
        self._choice_geometries: dict[float, ChoiceGeometry] = {}

    def choice_geometry(self, dy: float) -> ChoiceGeometry:
        """The robot and the method's faces for `choose_strike_point`, planes dy [m] apart.

        Built once per spacing (the robot and the method do not change).
        """
        geometry = self._choice_geometries.get(dy)
        if geometry is None:
            geometry = ChoiceGeometry.of(self.robot, self.method.faces(), dy)
            self._choice_geometries[dy] = geometry
        return geometry

    def _requirement(self, pred: StrikePrediction, previous: StrikePlan | None,
                     target: np.ndarray | None, striking: StrikingParams) -> FastRequirement:
        """The fast requirement (warm, then cold), else the slow solver's refined by it.

        A warm start from the previous plan's outgoing velocity can lead the shooting off the
        table where its drag-free guess does not (0.3-0.5 ms, against 10-20 ms for the slow
        solver). ``target``: the landing target (3,) [m] in W (None: ``planner.landing_target``);
        ``striking``: the return's parameters. A slow arm (`is_slow_arm`) takes the return of
        the slowest paddle among it and shorter ones (`slowest_return`).
        """
        p = self.params
        target = p.landing_target if target is None else target
        args = (pred.p_WS, pred.v_in, pred.w_in, target, self.ball_params, striking)
        req = None
        for guess in ([] if previous is None else [previous.v_out_guess]) + [None]:
            try:
                req = fast_requirement(*args, guess, p.shooting)
                break
            except StrikeError:
                pass
        if req is None:
            slow = solve_strike(pred.p_WS, pred.v_in, target, pred.w_in, self.ball_params,
                                striking)
            req = fast_requirement(*args, slow.v_out, p.shooting)
        if self.slow_arm:
            req = slowest_return(req, pred, target, self.ball_params, striking, p.shooting)
        return req

    def _knots(self, t_now: float, t_S: float, t_start: float, tau: float, goal: np.ndarray,
               req: FastRequirement, path: DmpPath, face: Face, reference: np.ndarray | None
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Knot times (K,) [s], blade centres (K, 3) [m] and face normals (K, 3) of a swing.

        With ``reference`` (a re-plan mid-swing) the knots start now, corrected onto the
        reference's paddle position and velocity; else at the swing start.
        """
        p = self.params
        t_app, p_app = approach_knots(path, max(t_now, t_start), t_S, p.knot_dt)
        if reference is None:
            axis_first = self._X_ready.rotation().col(2)
        else:  # (the compiled chain's pose and Jacobian: Drake's to 1e-12, without its calls)
            R_first, p_ref, J = self.kin.chain.kinematics(reference[:7])
            p_app = p_app + replan_correction(t_app, p_app, path, p_ref,
                                              J[3:] @ reference[7:14])
            axis_first = R_first[:, 2]
        p_app[-1] = goal
        T_f = p.follow_through
        t_ft, p_ft = follow_through_knots(goal, req.v_WP_W, T_f, p.knot_dt, p.follow)
        n_ready = face_normal_sign(face) * self.robot.ready_n_forehand_W
        n_first = face_normal_sign(face) * axis_first
        n_knots = normal_knots(n_first, req.paddle_normal_W, n_ready,
                               (t_app - t_start) / tau, t_ft / T_f, p.follow.normal_return)
        return np.concatenate([t_app, t_S + t_ft]), np.vstack([p_app, p_ft]), n_knots

    def _joints(self, knots: tuple[np.ndarray, np.ndarray, np.ndarray], t_S: float,
                goal: np.ndarray, req: FastRequirement, face: Face, previous: StrikePlan | None,
                reference: np.ndarray | None, last_resort: bool, improving: bool,
                q_hit_near: np.ndarray | None) -> tuple[np.ndarray, JointTrajectory] | str:
        """The impact posture and the swing's joint knots, or why there are none.

        ``knots``: the swing's times (K,) [s], blade centres (K, 3) [m] and normals (K, 3);
        ``goal`` (3,) [m]: the blade centre at t_S, passed at ``req``'s paddle velocity
        (`pingpong.robot.with_paddle_velocity`); ``reference`` (21,): the arm reference a
        started swing continues from (None: the ready posture, at rest). Knots that jump
        between IK branches are tried on another impact posture and, with ``last_resort``, at
        their own tolerances (`strike_swing`); a knot the refinement misses is refined again
        from the previous plan's posture at its time (same face) before the full IK.
        ``improving`` (the plan in force meets the ball): the cheap tries only. ``q_hit_near``:
        an impact posture of this face from an earlier attempt (None: the previous plan's).
        """
        p = self.params
        q_first = self.q_ready if reference is None else reference[:7]
        qd_first = np.zeros(7) if reference is None else reference[7:14]
        try:
            q_hit = solve_hit(self.kin, self.q_ready, goal, req.paddle_normal_W, face,
                              q_hit_near, p.ik, improving)
        except UnreachablePoseError as err:
            return f"unreachable: {err}"
        swing = strike_swing(self.kin, knots, face, q_first, qd_first, q_hit, t_S, p.ik,
                             at_knot_tolerances=last_resort, improving=improving,
                             retries=None if previous is None else previous.swing_at(knots[0],
                                                                                     face))
        if isinstance(swing, str):
            return swing
        return swing[0], with_paddle_velocity(self.kin, swing[1], t_S, req.v_WP_W)

    def _slow_retry(self, swing: tuple[np.ndarray, JointTrajectory] | str,
                    timing: tuple[float, float], reference: np.ndarray, goal: np.ndarray,
                    req: FastRequirement, face: Face, q_hit_near: np.ndarray | None,
                    improving: bool) -> tuple[np.ndarray, JointTrajectory] | str:
        """The path's swing, or one in joint space where it jumps (`slow_arm_swing`)."""
        if not (isinstance(swing, str) and swing.startswith("ik_jump")):
            return swing
        return slow_arm_swing(self.kin, self.q_ready, timing, reference, goal, req, face,
                              q_hit_near, self.params, improving) or swing

    def _stance_goal(self, t_now: float, pred: StrikePrediction, base: np.ndarray | None,
                     face: Face | None, req: FastRequirement
                     ) -> tuple[BaseMotion | None, np.ndarray]:
        """The stance's move (None: no stepping base) and the blade centre's goal (3,) [m].

        The goal is in the nominal-stance frame; the IK scene is set to the stance and lean.
        """
        motion = None
        if self.robot.stepping is not None and base is not None:
            motion = self.stance(t_now, pred, base, face)
        offset = np.zeros(3) if motion is None else motion.offset_W
        self.kin.set_stance(np.zeros(2) if motion is None else motion.stance,
                            0.0 if motion is None else motion.lean_angle)
        return motion, pred.p_WS - offset - self.ball_params.radius * req.paddle_normal_W

    def _cold_posture(self, goal: np.ndarray, req: FastRequirement, face: Face
                      ) -> dict[str, object]:
        """An outcome's ``posture`` (`solve_hit`'s from the ready posture) or its ``reason``."""
        try:
            q_hit = solve_hit(self.kin, self.q_ready, goal, req.paddle_normal_W, face, None,
                              self.params.ik)
        except UnreachablePoseError as err:
            return {"reason": f"unreachable: {err}"}
        return {"reason": "posture: the impact posture solved; the plan follows",
                "posture": (face, q_hit)}

    def stance(self, t_now: float, pred: StrikePrediction, base: np.ndarray,
               face: Face | None) -> BaseMotion:
        """The stepping base's move for a strike (`pingpong.strike.stance_motion`).

        It brings the comfortable point of ``face`` (the method's face of the striking point
        if None) to p_WS, as far as the base reaches by ``settle_time`` before t_S.
        """
        step = self.robot.stepping
        if face is None:
            face = self.method.face(self.model, pred.p_WS)
        desired = pred.p_WS[:2] - self.robot.comfort[face][:2]
        slack = lean_slack(self.robot.workspace.y_range[1], self.robot.comfort[face][1])
        return stance_motion(step, t_now, base, desired, pred.t_S - step.settle_time,
                             self.robot.lean, slack)

    def plan_from_prediction(
        self,
        t_now: float,
        pred: StrikePrediction,
        reference: np.ndarray,
        previous: StrikePlan | None = None,
        base: np.ndarray | None = None,
        face: Face | None = None,
        *,
        target: np.ndarray | None = None,
        postures: tuple[tuple[Face, np.ndarray], ...] = (),
        defer_cold: bool = False,
    ) -> PlanOutcome:
        """Plan (or re-plan) a strike for a striking-point prediction.

        With a stepping base the stance is planned too (`stance`), and the arm's swing is
        planned in the nominal-stance frame (W shifted by the stance).

        Args:
            t_now: Current time [s].
            pred: The striking point, time and incoming ball velocity/spin (W).
            reference: Current arm reference [q, q-dot, q-double-dot], shape (21,).
            previous: The plan being executed (its swing start is kept once the swing has
                started), or None.
            base: Current base reference [b (2) m, b-dot (2) m/s] and, with a lean,
                [theta rad, theta-dot rad/s] after them (a stepping base; None: the base
                stays at the nominal stance).
            face: The face the stance is chosen for (e.g. by `choose_strike_point`).
            target: The landing target (3,) [m] in W (None: ``planner.landing_target``).
            postures: Impact postures (face, q (7,) [rad]) of earlier attempts of this ball
                (`PlanOutcome.posture`); the impact posture starts from the face's (unless the
                previous plan is of that face).
            defer_cold: An attempt whose impact posture would be solved cold (no previous
                plan of the face, no posture of it) solves only that posture and returns it
                (`PlanOutcome.posture`, no plan): the next attempt plans from it. A real
                loop's planner then spends one camera period on Drake's full IK and the
                next on the plan.

        Returns:
            The outcome (a plan, or why there is none: ``too_late``, ``no_return``,
            ``dmp_failed``, ``unreachable``, ``ik_jump``, ``torque``: a slow arm's joint-space
            swing beyond its effort limits); its latency covers this call. ``no_return``,
            ``unreachable`` and ``ik_jump`` are tried again at ``low_net_clearance``. A swing
            not yet started whose knots jump or do not reach, while the plan in force misses
            the ball (`misses_ball`), is tried last with its knots at their own tolerances
            (`strike_swing`); while it meets the ball, an attempt only improves it with the
            cheap tries (a knot's full IK from its warm start, no other IK branch): a real
            loop's planner must not spend camera periods on an improvement.
        """
        t0 = time.perf_counter()
        remaining = pred.t_S - t_now
        started = previous is not None and previous.swing_start[0] < t_now
        if remaining < self.params.min_swing_time and not started:
            return PlanOutcome(None, f"too_late: {remaining:.3f} s to impact < min_swing_time "
                                     f"{self.params.min_swing_time} s",
                               time.perf_counter() - t0, pred)
        for striking in self._tries:  # (the second: at low_net_clearance)
            outcome = self._plan_for(striking, t0, t_now, pred, reference, previous, base,
                                     face, target, postures, defer_cold)
            if outcome.plan is not None or not (outcome.reason or "").startswith(_RETRIED):
                break
        return outcome

    def _plan_for(self, striking: StrikingParams, t0: float, t_now: float,
                  pred: StrikePrediction, reference: np.ndarray, previous: StrikePlan | None,
                  base: np.ndarray | None, face: Face | None, target: np.ndarray | None,
                  postures: tuple[tuple[Face, np.ndarray], ...], defer_cold: bool
                  ) -> PlanOutcome:
        """`plan_from_prediction` with the return's parameters ``striking``, from time t0 [s]."""

        def done(plan: StrikePlan | None, reason: str | None = None) -> PlanOutcome:
            return PlanOutcome(plan, reason, time.perf_counter() - t0, pred)

        p = self.params
        started = previous is not None and previous.swing_start[0] < t_now
        try:
            req = self._requirement(pred, previous, target, striking)
        except StrikeError as err:
            return done(None, f"no_return: {err}")
        motion, goal = self._stance_goal(t_now, pred, base, face, req)
        # (A joint-space swing in force keeps its face: it cannot turn the paddle over now.)
        rejoin = started and previous.joint_space
        face = previous.face if rejoin else self.method.face(self.model, goal)
        q_hit_near = (previous.q_hit if previous is not None and previous.face is face
                      else next((q for f, q in postures if f is face), None))
        if defer_cold and q_hit_near is None:
            fields = self._cold_posture(goal, req, face)  # (before the latency is taken)
            return dataclasses.replace(done(None), **fields)
        t_start, x_start = (previous.swing_start if started else
                            (max(t_now, pred.t_S - p.swing_time), self._X_ready.translation()))
        q_first = reference[:7] if started else self.q_ready
        # The last resort only from the ready posture for a plan missing the ball (or none).
        misses = misses_ball(previous, pred, self.ball_params.paddle_radius)
        times = None  # (the path's knot times: none for a swing re-planned in joint space)
        if rejoin:  # (... as it is in force: a switch to the path would brake it mid-swing)
            swing: tuple | str = "ik_jump: the plan in force swings in joint space"
        else:
            tau = pred.t_S - t_start
            try:
                path = dmp_path(self.model, self.method, goal, req.v_WP_W, x_start, tau, face,
                                p.dmp_dt, t_start)
            except (SADMPError, ValueError) as err:  # a degenerate request
                return done(None, f"dmp_failed: {err}")
            times, p_knots, n_knots = self._knots(t_now, pred.t_S, t_start, tau, goal, req,
                                                  path, face, reference if started else None)
            swing = self._joints((times, p_knots, n_knots), pred.t_S, goal, req, face, previous,
                                 reference if started else None, not started and misses,
                                 not misses, q_hit_near)
        if self.slow_arm or rejoin or misses:  # (else the path's plan in force meets the ball)
            swing = self._slow_retry(swing, (t_now, pred.t_S), reference, goal, req, face,
                                     q_hit_near, not misses)
        if isinstance(swing, str):
            return done(None, swing)
        q_hit, traj = swing
        if joint_space := traj.times is not times:  # (a joint-space swing: from now)
            times, p_knots, (t_start, x_start) = from_now(self.kin, traj)
        qdd_end, zero = traj.spline.EvalDerivative(times[-1], 2).ravel(), np.zeros(7)
        return done(StrikePlan(
            t_start=float(times[0]), t_hit=float(pred.t_S), t_end=float(times[-1]),
            spline=traj.spline, q_hold=q_first.copy(),
            return_coefficients=sadmp.quintic(traj.q_knots[-1], zero, qdd_end, self.q_ready,
                                              zero, zero, p.return_time),
            return_time=p.return_time, q_ready=self.q_ready.copy(), p_WS=pred.p_WS.copy(),
            p_WP_target=goal, v_WP_W=req.v_WP_W.copy(), n_W=req.paddle_normal_W.copy(),
            face=face, p_WP_path=p_knots, t_knots=times, swing_start=(t_start, x_start),
            style_coefficients=self.model.style_coefficients(goal), v_out_guess=req.v_out,
            q_hit=q_hit, base=motion, joint_space=joint_space))
