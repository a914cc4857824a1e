"""Paddle kinematics of the arm: forward kinematics, Drake IK, DLS refinement, trajectory IK.

Notation: q the seven joint angles in ``ARM_JOINT_NAMES`` order [rad]; ``X_WP`` the paddle pose
in W; ``n_W`` the requested outward normal of the striking face in W (unit); the face is
``Face.FOREHAND`` (red, +z of P) or ``Face.BACKHAND`` (black, -z of P). The roll of the paddle
about its normal is left free: only the blade centre and the face normal are constrained.

Solvers: the full problem (position and normal constraints, joint limits, minimum distance to
the table and the robot's own torso, posture and continuity costs) is solved by Drake's
``InverseKinematics`` with SNOPT when the pydrake build has it, else IPOPT.
Along a trajectory (`pingpong.robot.solve_knots`), each knot is first refined by damped least
squares (a compiled kernel on the arm's chain read from the plant, `pingpong.robot._chain`,
which the construction checks against the plant's kinematics); the full solver is called only
for the first knot and for a knot where the refinement does not converge, leaves the joint
limits or violates the minimum distance. A pose whose wrist lies out of the arm's reach, or
whose blade alone comes too near the table or the robot (`pingpong.robot._reach`), is reported
unreachable unsolved; the seeds share one program, a seed equal to an earlier one skipped.
"""

from __future__ import annotations

import logging

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import DiagramBuilder

from pingpong.exceptions import UnreachablePoseError

from ._blade import BladeClash
from ._bounds import compiled_bounds
from ._chain import ArmChain
from ._clearance import CLEAR_SLACK
from ._dls import dls_loop
from ._ik_options import IkOptions, select_solver, solver_options
from ._ik_program import FullIkRuns, distinct_seeds, full_ik_program
from ._lean import lean_geometry
from ._model import Face, add_arm_and_table, face_normal_sign, joint_limits
from ._reach import pose_exclusion
from ._spec import RobotSpec

__all__ = [
    "HUMANOID_SEEDS",
    "Q_READY",
    "ArmKinematics",
]

_LOGGER = logging.getLogger(__name__)

Q_READY: np.ndarray = np.array([-0.9, -0.2, 0.6, -1.1, -0.3, 1.0, 0.3])
"""The humanoid's ready posture (upper arm forward and out, elbow bent): its IK posture target."""
HUMANOID_SEEDS = (np.array([-1.5, 0.0, 1.2, -0.3, 1.5, -1.3, 0.0]),)
_ZERO3 = np.zeros(3)


def _unit(v: np.ndarray, name: str) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    norm = np.linalg.norm(v)
    if v.shape != (3,) or not np.isfinite(norm) or norm < 1e-9:
        raise ValueError(f"{name} must be a nonzero 3-vector, got {v!r}")
    return v / norm


class ArmKinematics:
    """Kinematics of the arm in its scene (table and torso for the distance constraints).

    Poses are in the nominal-stance frame: W shifted by where the stance b and the lean put
    the arm's mount (`set_stance`, `mount_offset_W`; zero for a fixed base), so forward
    kinematics and Jacobians do not depend on them. The IK scene holds a stepping robot's base
    axes at b and its lean joints at the lean, so the distance constraints see the table and
    the trunk where they are relative to the arm.

    Args:
        options: IK tolerances and weights.
        robot: The robot section (None: the humanoid).
        posture: The posture cost's target and first seed, shape (7,) [rad] (None:
            ``Q_READY``, the humanoid's).
        seeds: Further seeds of the full IK, each shape (7,) [rad] (None: the humanoid's).

    """

    def __init__(self, options: IkOptions | None = None, robot: RobotSpec | None = None,
                 posture: np.ndarray | None = None,
                 seeds: tuple[np.ndarray, ...] | None = None) -> None:
        self.options = options or IkOptions()
        self.posture = Q_READY if posture is None else np.asarray(posture, dtype=float)
        self.seeds = HUMANOID_SEEDS if seeds is None else tuple(seeds)
        builder = DiagramBuilder()
        self.scene = add_arm_and_table(builder, time_step=0.0, robot=robot)
        self.plant = self.scene.plant
        self.layout = self.scene.layout
        self._stance = np.zeros(2)
        self._lean = 0.0
        self.lean = lean_geometry(robot) if robot is not None else None
        self._diagram = builder.Build()
        self._context = self._diagram.CreateDefaultContext()
        self._plant_context = self.plant.GetMyMutableContextFromRoot(self._context)
        self._sg_context = self.scene.scene_graph.GetMyContextFromRoot(self._context)
        self.paddle_frame = self.scene.paddle.body_frame()
        self.world_frame = self.plant.world_frame()
        self.limits = joint_limits(self.plant, self.scene.robot)
        self.solver = select_solver()
        self._solver_options = solver_options(self.solver, self.options)
        _LOGGER.info("arm IK solver: %s", self.solver.solver_id().name())
        self.chain = ArmChain.from_plant(
            self.plant, self._plant_context, self.scene.robot.arm_joints, self.paddle_frame,
            self._set_q, [self.limits.lower + f * (self.limits.upper - self.limits.lower)
                          for f in (0.3, 0.8)])  # (the chain is read at q = 0)
        self.clearance, self.reach, self.blade = compiled_bounds(
            self.scene, self._context, self.chain, (self.limits.lower, self.limits.upper),
            self.posture, self.lean, self._at)
        self._placements: tuple[np.ndarray, np.ndarray] | None = None  # (at first use)
        # Compile (or load) the refinement's kernels now, not inside the first plan.
        self.refine_dls(self.posture, self.chain.p0, np.array([0.0, 0.0, 1.0]), Face.FOREHAND,
                        max_iterations=1)

    @property
    def solver_name(self) -> str:
        """Name of the nonlinear solver in use ("SNOPT" or "IPOPT")."""
        return self.solver.solver_id().name()

    @property
    def stance(self) -> np.ndarray:
        """The stepping base's offset (x, y of W) the IK scene holds, shape (2,) [m]."""
        return self._stance.copy()

    lean_angle = property(lambda self: self._lean, doc="The lean the IK scene holds [rad].")

    @property
    def upright_blade(self) -> BladeClash | None:
        """The compiled blade test; None while leaning (it holds upright only) or without one."""
        return self.blade if self._lean == 0.0 else None

    @property
    def placements(self) -> tuple[np.ndarray, np.ndarray] | None:
        """`ClearanceBound.placements` at the scene's stance and lean (None: no bound)."""
        if self._placements is None and self.clearance is not None:
            self._placements = self.clearance.placements(self._stance, self._lean)
        return self._placements

    @property
    def mount_offset_W(self) -> np.ndarray:
        """Where the stance and the lean put the arm's mount, shape (3,) [m], W."""
        out = np.array([*self._stance, 0.0])
        return out if self._lean == 0.0 else out + self.lean.offset_W(self._lean)

    def set_stance(self, stance: np.ndarray, lean: float = 0.0) -> None:
        """Hold the base at ``stance`` (x, y of W), shape (2,) [m], leaning ``lean`` [rad]."""
        self._stance = np.asarray(stance, dtype=float).reshape(2).copy()
        if lean != 0.0 and self.lean is None:
            raise ValueError(f"lean: the robot has no lean, got {lean} rad")
        self._lean = float(lean)
        self._placements = None

    def _full(self, q: np.ndarray, at_stance: bool = True) -> np.ndarray:
        """The plant positions: the arm's q (7,), the base and lean at the stance (or zero)."""
        return self._at(q, self._stance, self._lean) if at_stance else self._at(q, np.zeros(2))

    def _at(self, q: np.ndarray, stance: np.ndarray, lean: float = 0.0) -> np.ndarray:
        """Plant positions: arm q (7,), base at ``stance`` (2,) [m], lean ``lean`` [rad]."""
        if not self.layout.base.size:
            return q
        full = np.zeros(self.layout.n)
        full[self.layout.arm] = q
        full[self.layout.base] = stance
        if self.layout.lean.size:
            full[self.layout.lean] = (lean, -lean)
        return full

    def _set_q(self, q: np.ndarray, at_stance: bool = False) -> None:
        """Set the arm's q (7,); the base axes at zero (kinematics) or at the stance (distances)."""
        q = np.asarray(q, dtype=float)
        if q.shape != (7,):
            raise ValueError(f"q must have shape (7,), got {q.shape}")
        self.plant.SetPositions(self._plant_context, self._full(q, at_stance))

    def forward_kinematics(self, q: np.ndarray) -> RigidTransform:
        """Paddle pose X_WP for joint angles q.

        Args:
            q: Joint angles, shape (7,) [rad].

        Returns:
            X_WP.

        """
        self._set_q(q)  # (the base at zero: the nominal-stance frame, exactly)
        return self.plant.CalcRelativeTransform(self._plant_context, self.world_frame,
                                                self.paddle_frame)

    def paddle_jacobian(self, q: np.ndarray) -> np.ndarray:
        """Spatial-velocity Jacobian of the blade centre in W.

        Args:
            q: Joint angles, shape (7,) [rad].

        Returns:
            J, shape (6, 7): rows 0-2 map q-dot to w_WP_W [rad/s], rows 3-5 to v_WP_W [m/s].

        """
        self._set_q(q)
        return self._jacobian_here()

    def _jacobian_here(self) -> np.ndarray:
        """`paddle_jacobian` at the positions the plant context holds, shape (6, 7)."""
        J = self.plant.CalcJacobianSpatialVelocity(
            self._plant_context,
            JacobianWrtVariable.kV,
            self.paddle_frame,
            _ZERO3,
            self.world_frame,
            self.world_frame,
        )
        return J[:, self.layout.arm] if self.layout.base.size else J

    def min_distance(self, q: np.ndarray, max_distance: float = 0.2) -> float:
        """Smallest signed distance between the arm and the table, net or torso.

        Args:
            q: Joint angles, shape (7,) [rad].
            max_distance: Pairs farther apart than this are not reported [m].

        Returns:
            The smallest distance [m], or ``max_distance`` if no pair is closer.

        """
        self._set_q(q, at_stance=True)
        query = self.scene.scene_graph.get_query_output_port().Eval(self._sg_context)
        pairs = query.ComputeSignedDistancePairwiseClosestPoints(max_distance)
        return min([max_distance] + [pair.distance for pair in pairs])

    def is_clear(self, q: np.ndarray) -> bool:
        """Whether the arm keeps ``options.min_distance`` from the table, net and torso at q.

        Drake's distance query (`min_distance`) decides, unless the compiled lower bound
        (`pingpong.robot._clearance`) already shows the margin.

        Args:
            q: Joint angles, shape (7,) [rad].

        Returns:
            ``min_distance(q) >= options.min_distance``.

        """
        bound, least = self.clearance, self.options.min_distance + CLEAR_SLACK
        if bound is not None and bound.bound(self.chain, q, self.placements) >= least:
            return True
        return self.min_distance(q) >= self.options.min_distance

    def residuals(
        self, q: np.ndarray, p_WP: np.ndarray, n_W: np.ndarray, face: Face
    ) -> tuple[float, float]:
        """Position and normal-angle residuals of q against a paddle target.

        Args:
            q: Joint angles, shape (7,) [rad].
            p_WP: Target blade centre in W, shape (3,) [m].
            n_W: Target outward normal of ``face`` in W, shape (3,).
            face: The striking face.

        Returns:
            (distance of the blade centre from the target [m], angle of the normal [rad]).

        """
        X_WP = self.forward_kinematics(q)
        a, b = face_normal_sign(face) * X_WP.rotation().col(2), _unit(n_W, "n_W")
        return (float(np.linalg.norm(X_WP.translation() - p_WP)),
                float(np.arctan2(np.linalg.norm(np.cross(a, b)), np.dot(a, b))))

    def solve_pose(
        self,
        p_WP: np.ndarray,
        n_W: np.ndarray,
        face: Face,
        q_seed: np.ndarray | None = None,
        q_previous: np.ndarray | None = None,
        knot_index: int = 0,
        tolerances: tuple[float, float] | None = None,
        max_seeds: int | None = None,
    ) -> np.ndarray:
        """Solve the full IK for one paddle pose.

        Args:
            p_WP: Target blade centre in W, shape (3,) [m].
            n_W: Target outward normal of the striking face in W, shape (3,) (normalised here).
            face: The striking face.
            q_seed: Initial guess, shape (7,) [rad]; ``Q_READY`` if None.
            q_previous: If given, a continuity cost pulls q toward it, shape (7,) [rad].
            knot_index: Reported in the exception if the pose is unreachable.
            tolerances: (half-width of the blade-centre box [m], normal angle [rad]) of the
                constraints, and the polish then stops at ``dls_polish`` times them; None: the
                options' ``position_tolerance`` and ``angle_tolerance``.
            max_seeds: Try at most this many of the seeds (``q_seed``, the posture, then the
                robot's seeds; None: all).

        Returns:
            q, shape (7,) [rad].

        Raises:
            UnreachablePoseError: If no seed gives a feasible solution, or the pose is
                excluded unsolved (`pose_exclusion`: the position residual is then how far).

        """
        opts = self.options
        p_WP = np.asarray(p_WP, dtype=float)
        n_W = _unit(n_W, "n_W")
        tol, tol_angle = ((opts.position_tolerance, opts.angle_tolerance) if tolerances is None
                          else (float(tolerances[0]), float(tolerances[1])))
        polish = (None if tolerances is None
                  else (opts.dls_polish * tol, opts.dls_polish * tol_angle))
        excluded = pose_exclusion(self.reach, self.upright_blade, p_WP, n_W,
                                  face_normal_sign(face), self._stance, (tol, tol_angle),
                                  opts.min_distance)
        if excluded is not None:
            raise UnreachablePoseError(knot_index, excluded[0], 0.0, excluded[1])
        seeds = distinct_seeds([self.posture if q_seed is None else np.asarray(q_seed, float),
                                self.posture, *self.seeds])[:max_seeds]
        runs = FullIkRuns(self, lambda clear: full_ik_program(
            self, self._plant_context, p_WP, n_W, face, q_previous, (tol, tol_angle), clear),
            lambda prog, seed: self.solver.Solve(prog, self._full(seed), self._solver_options))
        best: tuple[float, float] = (np.inf, np.inf)
        for seed in seeds:
            success, q = runs.run(seed)
            res = self.residuals(q, p_WP, n_W, face)
            if success:
                # Polish to the tight DLS tolerance, so that consecutive knots (some from the
                # full solver, most from DLS) carry no tolerance-sized jitter; not into a clash.
                q_polished, ok = self.refine_dls(q, p_WP, n_W, face, stop_tolerances=polish)
                return q_polished if ok and self.is_clear(q_polished) else q
            if res[0] + res[1] * opts.dls_rotation_length < best[0] + best[1] * 0.1:
                best = res
        raise UnreachablePoseError(knot_index, best[0], best[1], f"solver {self.solver_name}")

    def refine_dls(
        self,
        q: np.ndarray,
        p_WP: np.ndarray,
        n_W: np.ndarray,
        face: Face,
        *,
        stop_tolerances: tuple[float, float] | None = None,
        q_pull: np.ndarray | None = None,
        limit_zone: float = 0.0,
        limit_gain: float = 0.0,
        max_iterations: int | None = None,
        clamp_iterations: int | None = None,
    ) -> tuple[np.ndarray, bool]:
        """Refine q toward a paddle target by damped least squares (no collision check).

        The rotation rows of the Jacobian are projected onto the plane normal to the current
        face normal, so the roll about the normal stays free. The null space pulls toward
        ``q_pull`` (the ready posture by default) and, with ``limit_gain`` > 0, pushes the
        joints out of the band ``limit_zone`` wide inside their limits.

        Args:
            q: Initial joint angles, shape (7,) [rad].
            p_WP: Target blade centre in W, shape (3,) [m].
            n_W: Target outward normal of the striking face in W, shape (3,).
            face: The striking face.
            stop_tolerances: (position [m], angle [rad]) at which to stop and report success;
                by default it polishes to ``dls_polish`` × the IK tolerances and then reports
                whether the IK tolerances are met.
            q_pull: Null-space posture target, shape (7,) [rad] (default ``Q_READY``).
            limit_zone: Width of the band inside each joint limit that is pushed out of [rad].
            limit_gain: Fraction of the intrusion into that band removed per iteration [-].
            max_iterations: Iteration cap (default ``dls_max_iterations`` + 1).
            clamp_iterations: Iterations holding the joints at a limit a step pushes beyond,
                after the plain ones fall short (default ``dls_clamp_iterations``).

        Returns:
            (q, shape (7,) [rad], whether the tolerances were met within the joint limits).

        """
        opts, n_W = self.options, _unit(n_W, "n_W")
        sign, lo, hi = face_normal_sign(face), self.limits.lower, self.limits.upper
        q = np.clip(np.asarray(q, dtype=float), lo, hi)
        stop_p, stop_a = ((opts.dls_polish * opts.position_tolerance,
                           opts.dls_polish * opts.angle_tolerance)
                          if stop_tolerances is None else stop_tolerances)
        target = self.posture if q_pull is None else q_pull
        n_iter = opts.dls_max_iterations + 1 if max_iterations is None else max_iterations
        args = (p_WP, n_W, sign, (stop_p, stop_a), target,
                (self.limits.lower, self.limits.upper, limit_zone),
                (limit_gain, opts.dls_posture_gain, opts.dls_rotation_length,
                 opts.dls_damping**2))
        q, done, e_p, angle = dls_loop(self.chain.arrays, q, *args, n_iter, (
            opts.dls_clamp_iterations if clamp_iterations is None else clamp_iterations))
        if done:
            return q, True
        if stop_tolerances is not None:
            return q, False
        return q, bool(np.max(np.abs(e_p)) <= opts.position_tolerance
                       and angle <= opts.angle_tolerance)

