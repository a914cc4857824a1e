"""The full IK's program for one paddle pose (`ArmKinematics.solve_pose`).

Drake's ``InverseKinematics`` on the arm's scene: the blade centre within the position tolerance
of the target, the face normal within the angle tolerance, the minimum distance to the table,
net and torso, the base axes and the lean joints held where the stance puts them, a posture
cost and (optionally) a continuity cost. Every seed solves the same program; only the initial
guess differs.

With ``ik.lazy_clearance`` (the default) a seed is first solved without the distance
constraint, which takes about a third of a run's time (the signed distances and their
gradients at every iterate) and seldom binds; only a solution that breaks the clearance
(`ArmKinematics.is_clear`) is solved again from the same seed with it (`FullIkRuns`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.systems.framework import Context

from ._model import Face, face_normal_sign

if TYPE_CHECKING:
    from ._kinematics import ArmKinematics

__all__ = ["FullIkRuns", "distinct_seeds", "full_ik_program"]


def full_ik_program(kin: ArmKinematics, plant_context: Context, p_WP: np.ndarray,
                    n_W: np.ndarray, face: Face, q_previous: np.ndarray | None,
                    tolerances: tuple[float, float] | None = None, clearance: bool = True
                    ) -> tuple[InverseKinematics, np.ndarray]:
    """The program (module docstring): its IK and the arm's seven decision variables.

    Args:
        kin: The arm's kinematics (its plant, frames, layout, options, posture and stance).
        plant_context: Its plant's context.
        p_WP: Target blade centre, shape (3,) [m], nominal-stance frame.
        n_W: Target outward normal of the striking face, unit, shape (3,).
        face: The striking face.
        q_previous: The continuity cost's target, shape (7,) [rad], or None.
        tolerances: (half-width of the blade-centre box [m], normal angle [rad]); None: the
            options' ``position_tolerance`` and ``angle_tolerance``.
        clearance: Include the minimum-distance constraint.

    """
    opts = kin.options
    ik = InverseKinematics(kin.plant, plant_context, with_joint_limits=True)
    q_var = ik.q()
    target = p_WP + kin.mount_offset_W if kin.layout.base.size else p_WP
    tol, tol_angle = ((opts.position_tolerance, opts.angle_tolerance) if tolerances is None
                      else tolerances)
    ik.AddPositionConstraint(kin.paddle_frame, np.zeros(3), kin.world_frame,
                             target - tol, target + tol)
    ik.AddAngleBetweenVectorsConstraint(kin.world_frame, n_W, kin.paddle_frame,
                                        np.array([0.0, 0.0, face_normal_sign(face)]),
                                        0.0, tol_angle)
    if clearance:
        ik.AddMinimumDistanceLowerBoundConstraint(opts.min_distance,
                                                  opts.influence_distance_offset)
    prog = ik.get_mutable_prog()
    q_arm = q_var
    if kin.layout.base.size:  # the base axes held at the stance
        q_arm = q_var[kin.layout.arm]
        stance = kin.stance
        prog.AddBoundingBoxConstraint(stance, stance, q_var[kin.layout.base])
        if kin.layout.lean.size:  # and the lean at its angle
            lean = np.array([kin.lean_angle, -kin.lean_angle])
            prog.AddBoundingBoxConstraint(lean, lean, q_var[kin.layout.lean])
    prog.AddQuadraticErrorCost(opts.posture_weight * np.eye(7), kin.posture, q_arm)
    if q_previous is not None:
        prog.AddQuadraticErrorCost(opts.continuity_weight * np.eye(7),
                                   np.asarray(q_previous), q_arm)
    return ik, q_arm


def distinct_seeds(seeds: list[np.ndarray]) -> list[np.ndarray]:
    """The seeds in order, each once (a repeated seed would fail again), shapes (7,) [rad]."""
    out: list[np.ndarray] = []
    for seed in seeds:
        if not any(np.array_equal(seed, s) for s in out):
            out.append(seed)
    return out


class FullIkRuns:
    """The full IK's runs of one pose from its seeds (module docstring, ``lazy_clearance``).

    Args:
        kin: The arm's kinematics.
        build: ``build(clearance)``: the program (`full_ik_program`) with or without the
            distance constraint.
        solve: ``solve(program, seed)``: one run of the solver from the arm's seed (7,) [rad].
    """

    def __init__(self, kin: ArmKinematics,
                 build: Callable[[bool], tuple[InverseKinematics, np.ndarray]],
                 solve: Callable[[object, np.ndarray], object]) -> None:
        self._kin, self._build, self._solve = kin, build, solve
        self._lazy = kin.options.lazy_clearance
        self._programs = {not self._lazy: build(not self._lazy)}

    def run(self, seed: np.ndarray) -> tuple[bool, np.ndarray]:
        """(success, q (7,) [rad] clipped to the joint limits) of one seed."""
        success, q = self._run(not self._lazy, seed)
        if success and self._lazy and not self._kin.is_clear(q):  # the clearance binds
            success, q = self._run(True, seed)
        return success, q

    def _run(self, clearance: bool, seed: np.ndarray) -> tuple[bool, np.ndarray]:
        if clearance not in self._programs:
            self._programs[clearance] = self._build(clearance)
        ik, q_arm = self._programs[clearance]
        result = self._solve(ik.prog(), seed)
        limits = self._kin.limits
        return result.is_success(), np.clip(result.GetSolution(q_arm), limits.lower,
                                            limits.upper)
