"""The arm as a compiled serial chain: paddle forward kinematics and Jacobian (numba).

Read once from the plant (`ArmChain.from_plant`): the pose of the first arm joint's parent
frame F_0 in W (the base axes at zero: the nominal-stance frame), each revolute joint's axis,
and the fixed pose from each joint's child frame M_j to the next joint's parent frame F_j+1
(the last: to the paddle frame P). Then X_WP(q) = X_WF0 R(a_0, q_0) X_M0F1 ... R(a_6, q_6)
X_M6P, with R(a, q) the rotation by q about a (Rodrigues), and the Jacobian of the paddle's
spatial velocity in W, column j = [w_j; w_j x (p_WP - p_WJj)] with w_j the axis in W. The
construction checks both against Drake's at sample postures (a model whose arm joints are not
one serial chain to the paddle fails there). It is the kinematics of the compiled refinement
(`pingpong.robot._dls`, which says what that saves) and of the clearance bounds; elsewhere
Drake's kinematics are used.
"""

from __future__ import annotations

import dataclasses

import numba
import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame, JacobianWrtVariable, Joint
from pydrake.systems.framework import Context

from pingpong._compilation import inner
from pingpong.exceptions import ModelError

__all__ = ["ArmChain", "chain_kinematics", "chain_positions", "joint_frames"]

_CHECK_TOLERANCE = 1e-9  # m and -, FK and Jacobian against Drake's


@inner("void(float64[:, ::1], float64[::1], float64[:, ::1], float64[::1], float64, "
       "float64[:, ::1], float64[::1])")
def _advance(R: np.ndarray, p: np.ndarray, M: np.ndarray, axis: np.ndarray, angle: float,
             link_R: np.ndarray, link_p: np.ndarray) -> None:
    """One joint in place: M := R R(axis, angle), p := p + M X_MF.p, R := M X_MF.R.

    R(axis, angle) is the rotation about the unit axis (Rodrigues); each product entry is
    ``A[r, 0] B[0, c] + A[r, 1] B[1, c] + A[r, 2] B[2, c]``, summed left to right. R and M
    are (3, 3), p (3,) [m], link_R (3, 3) and link_p (3,) [m] the fixed pose to the next frame.
    """
    x, y, z = axis[0], axis[1], axis[2]
    c, s = np.cos(angle), np.sin(angle)
    t = 1.0 - c
    g00, g01, g02 = c + t * x * x, t * x * y - s * z, t * x * z + s * y
    g10, g11, g12 = t * x * y + s * z, c + t * y * y, t * y * z - s * x
    g20, g21, g22 = t * x * z - s * y, t * y * z + s * x, c + t * z * z
    for r in range(3):
        a0, a1, a2 = R[r, 0], R[r, 1], R[r, 2]
        m0 = a0 * g00 + a1 * g10 + a2 * g20
        m1 = a0 * g01 + a1 * g11 + a2 * g21
        m2 = a0 * g02 + a1 * g12 + a2 * g22
        M[r, 0], M[r, 1], M[r, 2] = m0, m1, m2
        p[r] = p[r] + (m0 * link_p[0] + m1 * link_p[1] + m2 * link_p[2])
        for col in range(3):
            R[r, col] = m0 * link_R[0, col] + m1 * link_R[1, col] + m2 * link_R[2, col]


@numba.njit("Tuple((float64[:, ::1], float64[::1], float64[:, ::1]))(float64[:, ::1], "
            "float64[::1], float64[:, ::1], float64[:, :, ::1], float64[:, ::1], float64[::1])",
            cache=True, nogil=True)
def chain_kinematics(R0: np.ndarray, p0: np.ndarray, axes: np.ndarray, link_R: np.ndarray,
                     link_p: np.ndarray, q: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Paddle pose and Jacobian of the chain at q.

    Args:
        R0: Rotation of X_WF0, shape (3, 3).
        p0: Translation of X_WF0, shape (3,) [m].
        axes: Joint axes in their frames, shape (n, 3) (unit).
        link_R: Rotations of X_MjFj+1 (the last X_MP), shape (n, 3, 3).
        link_p: Their translations, shape (n, 3) [m].
        q: Joint angles, shape (n,) [rad].

    Returns:
        (R_WP (3, 3), p_WP (3,) [m], J (6, n): rows 0-2 map q-dot to w_WP_W, rows 3-5 to
        v_WP_W).

    """
    n = q.shape[0]
    R = R0.copy()
    p = p0.copy()
    M = np.empty((3, 3))
    J = np.empty((6, n))
    origins = np.empty((n, 3))
    for j in range(n):
        a = axes[j]
        for r in range(3):
            J[r, j] = R[r, 0] * a[0] + R[r, 1] * a[1] + R[r, 2] * a[2]
            origins[j, r] = p[r]
        _advance(R, p, M, a, q[j], link_R[j], link_p[j])
    for j in range(n):
        r0, r1, r2 = p[0] - origins[j, 0], p[1] - origins[j, 1], p[2] - origins[j, 2]
        w0, w1, w2 = J[0, j], J[1, j], J[2, j]
        J[3, j] = w1 * r2 - w2 * r1
        J[4, j] = w2 * r0 - w0 * r2
        J[5, j] = w0 * r1 - w1 * r0
    return R, p, J


@numba.njit("float64[:, ::1](float64[:, ::1], float64[::1], float64[:, ::1], float64[:, :, ::1], "
            "float64[:, ::1], float64[:, ::1])", cache=True, nogil=True)
def chain_positions(R0: np.ndarray, p0: np.ndarray, axes: np.ndarray, link_R: np.ndarray,
                    link_p: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """The paddle's position p_WP at each row of Q (T, n) [rad], shape (T, 3) [m].

    The floats of `chain_kinematics`' p_WP (the chain's arrays as there), without the
    Jacobian.
    """
    out = np.empty((Q.shape[0], 3))
    R = np.empty((3, 3))
    p = np.empty(3)
    M = np.empty((3, 3))
    for i in range(Q.shape[0]):  # (elementwise copies: see `joint_frames`)
        for r in range(3):
            p[r] = p0[r]
            for c in range(3):
                R[r, c] = R0[r, c]
        for j in range(Q.shape[1]):
            _advance(R, p, M, axes[j], Q[i, j], link_R[j], link_p[j])
        for r in range(3):
            out[i, r] = p[r]
    return out


@numba.njit("Tuple((float64[:, :, ::1], float64[:, ::1]))(float64[:, ::1], float64[::1], "
            "float64[:, ::1], float64[:, :, ::1], float64[:, ::1], float64[::1])",
            cache=True, nogil=True)
def joint_frames(R0: np.ndarray, p0: np.ndarray, axes: np.ndarray, link_R: np.ndarray,
                 link_p: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each joint's child frame M_j in W at q: rotations (n, 3, 3) and origins (n, 3) [m].

    (The arguments are `chain_kinematics`'.) The kernels copy arrays element by element: an
    array assigned to a slice (``ps[j] = p``) compiles numba's shape-mismatch error message
    (string formatting) into the kernel and every kernel that calls it.
    """
    n = q.shape[0]
    Rs = np.empty((n, 3, 3))
    ps = np.empty((n, 3))
    R = R0.copy()
    p = p0.copy()
    for j in range(n):
        for r in range(3):
            ps[j, r] = p[r]
        _advance(R, p, Rs[j], axes[j], q[j], link_R[j], link_p[j])
    return Rs, ps


@dataclasses.dataclass(frozen=True)
class ArmChain:
    """The arm's chain (module docstring): arrays for `chain_kinematics`.

    Attributes:
        R0: Rotation of X_WF0, shape (3, 3).
        p0: Its translation, shape (3,) [m].
        axes: Joint axes, shape (7, 3).
        link_R: Rotations of the fixed poses between the joints and to the paddle, (7, 3, 3).
        link_p: Their translations, shape (7, 3) [m].

    """

    R0: np.ndarray
    p0: np.ndarray
    axes: np.ndarray
    link_R: np.ndarray
    link_p: np.ndarray

    @classmethod
    def from_plant(cls, plant: MultibodyPlant, context: Context, joints: list[Joint],
                   paddle_frame: Frame, set_positions, samples: list[np.ndarray]
                   ) -> ArmChain:
        """Read the chain from a plant and check it at ``samples`` (each (7,) [rad]).

        ``set_positions(q)`` sets the plant's positions in ``context`` for arm angles q (the
        base axes at zero). Raises ModelError if the chain does not reproduce Drake's paddle
        pose and Jacobian.
        """
        set_positions(np.zeros(len(joints)))
        world = plant.world_frame()
        X0 = plant.CalcRelativeTransform(context, world, joints[0].frame_on_parent())
        tips = [j.frame_on_parent() for j in joints[1:]] + [paddle_frame]
        links = [plant.CalcRelativeTransform(context, j.frame_on_child(), tip)
                 for j, tip in zip(joints, tips, strict=True)]
        chain = cls(*(np.array(a, dtype=float, order="C") for a in (
            X0.rotation().matrix(), X0.translation(), [j.revolute_axis() for j in joints],
            [x.rotation().matrix() for x in links], [x.translation() for x in links])))
        cols = [j.position_start() for j in joints]
        for q in samples:
            set_positions(q)
            X_WP = plant.CalcRelativeTransform(context, world, paddle_frame)
            J = plant.CalcJacobianSpatialVelocity(context, JacobianWrtVariable.kQDot,
                                                  paddle_frame, np.zeros(3), world, world)
            R, p, J_chain = chain.kinematics(q)
            error = max(np.max(np.abs(R - X_WP.rotation().matrix())),
                        np.max(np.abs(p - X_WP.translation())),
                        np.max(np.abs(J_chain - J[:, cols])))
            if not error <= _CHECK_TOLERANCE:
                raise ModelError(f"robot.arm_joints: {[j.name() for j in joints]} are not one "
                                 f"serial chain to the paddle (its kinematics differ from the "
                                 f"plant's by {error:.3g})")
        return chain

    @property
    def arrays(self) -> tuple[np.ndarray, ...]:
        """(R0, p0, axes, link_R, link_p): the chain as the kernels take it."""
        return self.R0, self.p0, self.axes, self.link_R, self.link_p

    def kinematics(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """`chain_kinematics` at q (7,) [rad]: (R_WP (3, 3), p_WP (3,) [m], J (6, 7))."""
        return chain_kinematics(*self.arrays, np.ascontiguousarray(q, dtype=float))

    def paddle_positions(self, Q: np.ndarray) -> np.ndarray:
        """p_WP (`chain_positions`) at each row of Q (T, 7) [rad], shape (T, 3) [m]."""
        return chain_positions(*self.arrays, np.ascontiguousarray(Q, dtype=float).reshape(
            -1, self.axes.shape[0]))
