"""Where a plant's paddle can be, bounded from its coordinates alone (no kinematics).

The paddle's chain from the world: prismatic axes (a stepping base), then revolute joints (the
lean and the arm), with welds anywhere. The first revolute joint's parent body has its origin
at c = c_0 + sum_i a_i q_i (the prismatic axes a_i in W, their coordinates q_i); from there each
joint adds at most the lengths of its two fixed offsets, so the paddle's origin P stays within
``radius`` = the sum of those lengths of c, at any joint angles. Its velocity is at most
sum_i |q-dot_i| |a_i| + sum_j |theta-dot_j| r_j, where r_j, the lengths from revolute joint j
on, bounds P's distance from the axis j turns it about.

Where P is known at one state q_ref (p_ref, from the plant's kinematics), P at q lies within
sum_i |a_i| |q_i - q_ref,i| + sum_j r_j |theta_j - theta_ref,j| of p_ref: move the prismatic
coordinates (a translation), then each revolute joint in turn (an arc of radius at most r_j).
Near a reference state this is far tighter than ``radius``.

`paddle_clear` uses the bound to tell, from the plant's state alone, that a ball is too far for
the paddle to touch it within a period: `pingpong.evaluation`'s ball then needs no paddle pose.
"""

from __future__ import annotations

import dataclasses
import math

import numba
import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import RigidBody

__all__ = ["PaddleBound", "clear_kernel", "paddle_bound", "paddle_clear"]

#: Clearance beyond the bound's terms [m] (the ball's own tests use 1 mm; this is 1 cm more).
CLEAR_MARGIN = 0.011


@dataclasses.dataclass(frozen=True)
class PaddleBound:
    """The bound of a plant's paddle (module docstring).

    Attributes:
        center0: c_0, the centre at zero prismatic coordinates, shape (3,) [m] in W.
        axes_W: The prismatic axes a_i in W, shape (k, 3).
        prismatic_q: Their coordinates' indices in the plant's state [q, v], shape (k,).
        prismatic_v: Their velocities' indices in it, shape (k,).
        revolute_q: The revolute joints' coordinates' indices in it, shape (m,).
        revolute_v: Their velocities' indices in it, shape (m,).
        revolute_r: The most the paddle's origin is from each revolute joint's origin, shape
            (m,) [m].
        radius: The most the paddle's origin is from the centre [m].
    """

    center0: np.ndarray
    axes_W: np.ndarray
    prismatic_q: np.ndarray
    prismatic_v: np.ndarray
    revolute_q: np.ndarray
    revolute_v: np.ndarray
    revolute_r: np.ndarray
    radius: float

    def placed(self, R_WF: np.ndarray, p_WF: np.ndarray) -> PaddleBound:
        """The bound of the same plant placed at X_WF = (R_WF (3, 3), p_WF (3,) [m]) in W.

        (Its centre and axes expressed in W; a rigid motion keeps the lengths.)
        """
        R = np.asarray(R_WF, float)
        return dataclasses.replace(
            self, center0=R @ self.center0 + np.asarray(p_WF, float),
            axes_W=np.ascontiguousarray((R @ self.axes_W.T).T).reshape(-1, 3))


def _chain(plant: MultibodyPlant, body: RigidBody) -> list:
    """The joints from the world to ``body``, world first."""
    parent_joint = {}
    for index in plant.GetJointIndices():
        joint = plant.get_joint(index)
        parent_joint[int(joint.child_body().index())] = joint
    chain, current = [], body
    while int(current.index()) != int(plant.world_body().index()):
        joint = parent_joint[int(current.index())]
        chain.append(joint)
        current = joint.parent_body()
    return chain[::-1]


def paddle_bound(plant: MultibodyPlant, paddle: RigidBody) -> PaddleBound | None:
    """The bound of ``paddle``'s origin in a finalized plant, or None where there is none.

    None: a joint on the chain that is neither weld, prismatic nor revolute, or a prismatic
    joint after a revolute one (the centre would not move linearly).
    """
    chain = _chain(plant, paddle)
    kinds = [joint.type_name() for joint in chain]
    if any(kind not in ("weld", "prismatic", "revolute") for kind in kinds):
        return None
    revolute = [i for i, kind in enumerate(kinds) if kind == "revolute"]
    first = revolute[0] if revolute else len(chain)
    if any(kind == "prismatic" for kind in kinds[first:]):
        return None
    n_q = plant.num_positions()
    prismatic = [joint for joint in chain[:first] if joint.type_name() == "prismatic"]
    centre_body = chain[first].parent_body() if revolute else paddle
    context = plant.CreateDefaultContext()

    def centre(q_prismatic: np.ndarray) -> np.ndarray:
        for joint, value in zip(prismatic, q_prismatic, strict=True):
            joint.set_translation(context, float(value))
        return np.array(plant.EvalBodyPoseInWorld(context, centre_body).translation())

    c0 = centre(np.zeros(len(prismatic)))
    axes = np.array([centre(np.eye(len(prismatic))[i]) - c0 for i in range(len(prismatic))]
                    ).reshape(-1, 3)
    lengths = [(float(np.linalg.norm(j.frame_on_parent().GetFixedPoseInBodyFrame().translation())),
                float(np.linalg.norm(j.frame_on_child().GetFixedPoseInBodyFrame().translation())))
               for j in chain[first:]]
    radius = float(sum(a + b for a, b in lengths))
    # From joint i's origin: its child-side offset and every later joint's two.
    tails = [lengths[k][1] + sum(a + b for a, b in lengths[k + 1:]) for k in range(len(lengths))]
    return PaddleBound(
        c0, axes,
        np.array([j.position_start() for j in prismatic], dtype=np.int64),
        np.array([n_q + j.velocity_start() for j in prismatic], dtype=np.int64),
        np.array([chain[i].position_start() for i in revolute], dtype=np.int64),
        np.array([n_q + chain[i].velocity_start() for i in revolute], dtype=np.int64),
        np.array([tails[i - first] for i in revolute]), radius)


_F1 = "Array(float64, 1, 'A', readonly=True)"  # (any layout; writable arrays pass too)
_I1 = "Array(int64, 1, 'A', readonly=True)"
_CLEAR_SIGNATURE = (f"boolean({_F1}, {_F1}, {_F1}, {_F1}, Array(float64, 2, 'A', readonly=True), "
                    f"{_I1}, {_I1}, {_I1}, {_I1}, {_F1}, float64, float64, float64, {_F1}, {_F1})")


# (One signature of any layout: the plant's state is a column of the log, strided, in
# `pingpong.evaluation`'s kernel and contiguous elsewhere; each layout compiled a copy.)
@numba.njit(_CLEAR_SIGNATURE, cache=True, nogil=True)
def clear_kernel(p_WB: np.ndarray, v_WB: np.ndarray, x: np.ndarray, center0: np.ndarray,
                 axes_W: np.ndarray, prismatic_q: np.ndarray, prismatic_v: np.ndarray,
                 revolute_q: np.ndarray, revolute_v: np.ndarray, revolute_r: np.ndarray,
                 radius: float, period: float, reach: float, p_ref: np.ndarray,
                 x_ref: np.ndarray) -> bool:
    """`paddle_clear` of the ball's p_WB, v_WB (3,) and the plant's state x, compiled.

    ``x_ref`` of shape (0,): no reference state (``p_ref`` is not read).
    """
    c0, c1, c2 = center0[0], center0[1], center0[2]
    speed = 0.0
    moved = 0.0  # the most P moved from p_ref [m]
    referenced = x_ref.shape[0] > 0
    for i in range(prismatic_q.shape[0]):  # (per component: no array expression to compile)
        a0, a1, a2, q = axes_W[i, 0], axes_W[i, 1], axes_W[i, 2], x[prismatic_q[i]]
        c0, c1, c2 = c0 + a0 * q, c1 + a1 * q, c2 + a2 * q
        length = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
        speed += abs(x[prismatic_v[i]]) * length
        if referenced:
            moved += abs(x[prismatic_q[i]] - x_ref[prismatic_q[i]]) * length
    for i in range(revolute_v.shape[0]):
        speed += abs(x[revolute_v[i]]) * revolute_r[i]
        if referenced:
            moved += abs(x[revolute_q[i]] - x_ref[revolute_q[i]]) * revolute_r[i]
    speed += math.sqrt(v_WB[0] * v_WB[0] + v_WB[1] * v_WB[1] + v_WB[2] * v_WB[2])
    d0, d1, d2 = p_WB[0] - c0, p_WB[1] - c1, p_WB[2] - c2
    gap = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2) - radius
    if referenced:
        d0, d1, d2 = p_WB[0] - p_ref[0], p_WB[1] - p_ref[1], p_WB[2] - p_ref[2]
        gap_ref = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2) - moved
        if gap_ref > gap:  # (False for NaN: a NaN there leaves the first bound)
            gap = gap_ref
    # (> is False for NaN: a NaN anywhere else is not clear)
    return gap > (reach + CLEAR_MARGIN + 2.0 * speed * period + 1000.0 * period * period)


_NO_REFERENCE = np.zeros(0)
_NO_POINT = np.zeros(3)


def paddle_clear(bound: PaddleBound, x_ball: np.ndarray, x_plant: np.ndarray, period: float,
                 reach: float, reference: tuple[np.ndarray, np.ndarray] | None = None) -> bool:
    """Whether the paddle cannot come within ``reach`` of the ball during a period.

    True only when the ball's centre is farther from the paddle's origin than ``reach`` plus
    1 cm throughout, with the ball's acceleration up to 1000 m/s^2 and both moving at their
    bounded speeds (twice the distance each, for the sub-steps' own tests). The origin's place
    is bounded by the centre and ``radius``, and, given ``reference``, by the distance from
    p_ref it can have moved since x_ref (the module docstring); the tighter of the two counts.

    Args:
        bound: The paddle's bound.
        x_ball: The ball's state at the period's start, shape (9,) or (10,) [m, m/s, ...].
        x_plant: The plant's state [q, v] there.
        period: The period [s].
        reach: The ball's radius plus the blade's [m].
        reference: (p_ref (3,) [m] in W, x_ref [q, v]): the paddle's origin at another state
            of the plant, from its kinematics; None: none.
    """
    p_ref, x_ref = (_NO_POINT, _NO_REFERENCE) if reference is None else reference
    return bool(clear_kernel(x_ball[0:3], x_ball[3:6], x_plant, bound.center0, bound.axes_W,
                             bound.prismatic_q, bound.prismatic_v, bound.revolute_q,
                             bound.revolute_v, bound.revolute_r, bound.radius, period, reach,
                             np.asarray(p_ref, float), np.asarray(x_ref, float)))
