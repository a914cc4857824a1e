"""The knots of a trajectory refined in one compiled loop, for a guide given as arrays.

`solve_knots` runs `pingpong.robot._dls.knots_kernel` on a `GuideArrays`: knot after knot,
the guess from the knots before (a base path plus the previous knot's offset from it, or the
extrapolation of the previous two), the damped least squares to the knot's tolerances, the
clearance bound. The kernel returns to Python only at a knot it cannot settle: Drake's distance
query then decides a knot the bound does not show clear, and Drake's full IK solves a knot whose
refinement failed (or that is not clear), to the IK's tolerances or to the knot's own
(`KnotRefinement.full_at_knot_tolerances`) — unless the guide gives the knot a second start
(``retries``, e.g. the plan in force at that time) from which the refinement settles it, and
after the guide's check of the knots settled so far (``before_full``), which may abandon them.
`extrapolating_guide` is the default guide: the linear extrapolation of the previous two knots,
pulled toward the arm's posture, polished to ``IkOptions.dls_polish`` x the IK tolerances and
accepted within the IK tolerances.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from pingpong.exceptions import UnreachablePoseError

from ._dls import knots_kernel
from ._model import Face, face_normal_sign

if TYPE_CHECKING:
    from ._kinematics import ArmKinematics
    from ._trajectory import KnotRefinement

__all__ = ["GuideArrays", "KnotStart", "extrapolating_guide", "guided_knots", "refine_knot"]

# Iterations holding the joints at a limit a step pushes beyond, after the plain ones of a
# refinement from a knot's second start fall short (a second start is a posture the full IK
# found, often with a joint at its limit, where plain steps stall).
RETRY_CLAMP_ITERATIONS = 12

_NO_BOUND = (np.zeros((4, 3, 3)), np.zeros((4, 3)), np.zeros(0, dtype=np.int64),
             np.zeros(0, dtype=np.int64), np.zeros((0, 3, 3)), np.zeros((0, 3)), np.zeros((0, 3)),
             np.zeros((0, 2), dtype=np.int64))


@dataclasses.dataclass(frozen=True)
class KnotStart:
    """Where the refinement of one knot starts, and what it aims at.

    Attributes:
        q_guess: Initial joint angles of the refinement, shape (7,) [rad].
        q_pull: Null-space posture target, shape (7,) [rad] (None: ``Q_READY``).
        stop_tolerances: (position [m], angle [rad]) at which the refinement stops and the knot
            is accepted; None polishes to ``IkOptions.dls_polish`` × the IK tolerances.

    """

    q_guess: np.ndarray
    q_pull: np.ndarray | None = None
    stop_tolerances: tuple[float, float] | None = None



@dataclasses.dataclass(frozen=True)
class GuideArrays:
    """A knot guide as arrays: knot k's guess, pull and stop tolerances.

    Attributes:
        modes: 0: the guess is ``bases[k] + (q[k-1] - bases[k-1])``; 1: ``2 q[k-1] - q[k-2]``
            (``q[0]`` for k = 1), shape (K,).
        bases: The base path of mode 0, shape (K, 7) [rad].
        pulls: Null-space posture targets, shape (K, 7) [rad].
        tolerances: Stop tolerances (position [m], angle [rad]), shape (K, 2).
        retries: A second start of each knot's refinement, tried where the first fails
            before the full IK is, shape (K, 7) [rad]; a row of NaN (or None: every row)
            has none.
        accepts: A refinement that stops short of ``tolerances`` (its iterations spent) is
            still accepted within these (position [m], angle [rad]), shape (K, 2) (None:
            ``tolerances``).
        before_full: Called with the knots settled so far, shape (k, 7) [rad], before knot k
            goes to Drake's full IK; it may raise to abandon the knots there (e.g. the caller
            rejects knots that already jump between IK branches, and the full IK of the rest
            would be spent for nothing). None: no check.

    """

    modes: np.ndarray
    bases: np.ndarray
    pulls: np.ndarray
    tolerances: np.ndarray
    retries: np.ndarray | None = None
    accepts: np.ndarray | None = None
    before_full: Callable[[np.ndarray], None] | None = None

    def __post_init__(self) -> None:
        for name, dtype in (("modes", np.int64), ("bases", float), ("pulls", float),
                            ("tolerances", float)):
            object.__setattr__(self, name, np.array(getattr(self, name), dtype, order="C"))
        K = self.modes.shape[0]
        if (self.bases.shape != (K, 7) or self.pulls.shape != (K, 7)
                or self.tolerances.shape != (K, 2)):
            raise ValueError(f"GuideArrays: bases and pulls must be ({K}, 7) and tolerances "
                             f"({K}, 2), got {self.bases.shape}, {self.pulls.shape}, "
                             f"{self.tolerances.shape}")
        if self.retries is not None:
            object.__setattr__(self, "retries", np.array(self.retries, float, order="C"))
            if self.retries.shape != (K, 7):
                raise ValueError(f"GuideArrays: retries must be ({K}, 7), got "
                                 f"{self.retries.shape}")
        accepts = self.tolerances if self.accepts is None else self.accepts
        object.__setattr__(self, "accepts", np.array(accepts, float, order="C"))
        if self.accepts.shape != (K, 2):
            raise ValueError(f"GuideArrays: accepts must be ({K}, 2), got {self.accepts.shape}")
        if not np.all((self.modes == 0) | (self.modes == 1)):
            raise ValueError(f"GuideArrays: modes must be 0 or 1, got {self.modes}")


def extrapolating_guide(kin: ArmKinematics, K: int) -> GuideArrays:
    """The default guide of K knots (module docstring)."""
    opts = kin.options
    return GuideArrays(np.ones(K, dtype=np.int64), np.zeros((K, 7)), np.tile(kin.posture, (K, 1)),
                       np.tile([opts.dls_polish * opts.position_tolerance,
                                opts.dls_polish * opts.angle_tolerance], (K, 1)),
                       accepts=np.tile([opts.position_tolerance, opts.angle_tolerance], (K, 1)))


def guided_knots(kin: ArmKinematics, p_WP: np.ndarray, n_W: np.ndarray, face: Face,
                 q_first: np.ndarray, guide: GuideArrays, refinement: KnotRefinement
                 ) -> tuple[np.ndarray, int]:
    """`solve_knots` with refinement (module docstring); same arguments and returns."""
    opts, limits = kin.options, kin.limits
    K = p_WP.shape[0]
    if guide.modes.shape[0] != K:
        raise ValueError(f"GuideArrays: {guide.modes.shape[0]} knots for {K} targets")
    q_knots = np.zeros((K, 7))
    q_knots[0] = q_first
    # (Copies: the kernels take writable arrays, and the targets may be read-only views. The
    # norms along rows round as each row's ``np.linalg.norm`` does.)
    n_rows = np.array(n_W, dtype=float, order="C").reshape(K, 3)
    n_unit = n_rows / np.linalg.norm(n_rows, axis=1, keepdims=True)
    bound = kin.clearance
    clearance = (bound is not None,
                 *(_NO_BOUND if bound is None else (*kin.placements, bound.kinds, bound.carriers,
                                                    bound.R_CG, bound.p_CG, bound.dims,
                                                    bound.pairs)))
    n_iter = (opts.dls_max_iterations + 1 if refinement.max_iterations is None
              else refinement.max_iterations)
    args = ((np.array(p_WP, dtype=float, order="C"), n_unit, float(face_normal_sign(face))),
            (guide.modes, guide.bases, guide.pulls, guide.tolerances, guide.accepts),
            (np.array(limits.lower, dtype=float, order="C"),
             np.array(limits.upper, dtype=float, order="C"), float(refinement.limit_zone)),
            (float(refinement.limit_gain), float(opts.dls_posture_gain),
             float(opts.dls_rotation_length), float(opts.dls_damping**2)),
            (int(n_iter), int(opts.dls_clamp_iterations if refinement.clamp_iterations is None
                              else refinement.clamp_iterations)),
            (bool(refinement.check_limit_margin), float(opts.dls_limit_margin),
             float(opts.min_distance)))
    full, k = 0, 1
    while k < K:
        k, why, q = knots_kernel(kin.chain.arrays, clearance, q_knots, k, *args)
        if k == K:
            break
        if why == 2 and kin.min_distance(q) >= opts.min_distance:
            q_knots[k] = q
        elif (retried := _retried(kin, p_WP[k], n_W[k], face, guide, k, refinement)) is not None:
            q_knots[k] = retried
        elif not refinement.full_ik:
            raise UnreachablePoseError(k, *kin.residuals(q, p_WP[k], n_W[k], face),
                                       "the refinement misses it; no full IK in this try")
        else:
            if guide.before_full is not None:
                guide.before_full(q_knots[:k])
            q_prev = q_knots[k - 1]
            tolerances = (tuple(guide.tolerances[k]) if refinement.full_at_knot_tolerances
                          else None)
            q_knots[k] = kin.solve_pose(p_WP[k], n_W[k], face, q_seed=q_prev,
                                        q_previous=q_prev, knot_index=k, tolerances=tolerances,
                                        max_seeds=refinement.full_seeds)
            full += 1
        k += 1
    return q_knots, full


def refine_knot(kin: ArmKinematics, start: KnotStart, p_WP: np.ndarray, n_W: np.ndarray,
                face: Face, refinement: KnotRefinement, clamp_iterations: int | None = None
                ) -> np.ndarray | None:
    """One knot by damped least squares from ``start``, or None where the full IK must solve it.

    None where the refinement misses, leaves the limit margin (if checked) or comes nearer the
    table, net or torso than the minimum distance. ``clamp_iterations``: those of
    `ArmKinematics.refine_dls` (None: the options').
    """
    q, ok = kin.refine_dls(start.q_guess, p_WP, n_W, face,
                           stop_tolerances=start.stop_tolerances, q_pull=start.q_pull,
                           limit_zone=refinement.limit_zone, limit_gain=refinement.limit_gain,
                           max_iterations=refinement.max_iterations,
                           clamp_iterations=clamp_iterations)
    if ok and refinement.check_limit_margin:
        margin = kin.options.dls_limit_margin
        ok = bool(np.all(q >= kin.limits.lower + margin)
                  and np.all(q <= kin.limits.upper - margin))
    ok = ok and kin.is_clear(q)
    return q if ok else None


def _retried(kin: ArmKinematics, p_WP: np.ndarray, n_W: np.ndarray, face: Face,
             guide: GuideArrays, k: int, refinement: KnotRefinement) -> np.ndarray | None:
    """Knot k refined from the guide's second start, or None (none, or it does not settle).

    `refine_knot` with the knot's tolerances and pull and `RETRY_CLAMP_ITERATIONS`.
    """
    if guide.retries is None or not np.all(np.isfinite(guide.retries[k])):
        return None
    start = KnotStart(guide.retries[k], guide.pulls[k],
                      (float(guide.tolerances[k, 0]), float(guide.tolerances[k, 1])))
    return refine_knot(kin, start, p_WP, n_W, face, refinement, RETRY_CLAMP_ITERATIONS)
