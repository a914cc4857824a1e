"""The compiled chain (the refinement's kinematics) is Drake's kinematics of the arm.

The chain's paddle pose and Jacobian against the plant's, for both shipped arms, to 1e-12;
a joint list that is not the serial chain is refused.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from pingpong.exceptions import ModelError
from pingpong.robot import ArmKinematics, Face, face_normal_sign
from pingpong.robot._chain import ArmChain
from pingpong.scenario import load_scenario


@pytest.fixture(scope="module", params=["rally", "rally_industrial"])
def kin(request: pytest.FixtureRequest) -> ArmKinematics:
    return ArmKinematics(robot=load_scenario(request.param).robot)


def test_chain_matches_drakes_pose_and_jacobian(kin: ArmKinematics) -> None:
    """Within 1e-12 at postures all over the joint ranges."""
    rng = np.random.default_rng(1)
    for _ in range(100):
        q = rng.uniform(kin.limits.lower, kin.limits.upper)
        X_WP = kin.forward_kinematics(q)
        R, p, J = kin.chain.kinematics(q)
        np.testing.assert_allclose(R, X_WP.rotation().matrix(), rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(p, X_WP.translation(), rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(J, kin.paddle_jacobian(q), rtol=0.0, atol=1e-12)


def test_chain_positions_are_its_poses_translations(kin: ArmKinematics) -> None:
    """`ArmChain.paddle_positions` of a batch: each row the chain's p_WP to the bit (and so
    Drake's to 1e-12); one posture as a (7,) row works too."""
    rng = np.random.default_rng(2)
    Q = rng.uniform(kin.limits.lower, kin.limits.upper, size=(50, 7))
    P = kin.chain.paddle_positions(Q)
    assert P.shape == (50, 3)
    for q, p in zip(Q, P, strict=True):
        np.testing.assert_array_equal(p, kin.chain.kinematics(q)[1])
        np.testing.assert_allclose(p, kin.forward_kinematics(q).translation(), rtol=0.0,
                                   atol=1e-12)
    np.testing.assert_array_equal(kin.chain.paddle_positions(Q[3]), P[3:4])


def test_joints_out_of_chain_order_are_refused(kin: ArmKinematics) -> None:
    """Two arm joints swapped are not a serial chain to the paddle: ModelError names it."""
    joints = list(kin.scene.robot.arm_joints)
    joints[2], joints[3] = joints[3], joints[2]
    q = kin.limits.lower + 0.3 * (kin.limits.upper - kin.limits.lower)
    with pytest.raises(ModelError, match="robot.arm_joints: .* not one serial chain"):
        ArmChain.from_plant(kin.plant, kin._plant_context, joints, kin.paddle_frame,
                            kin._set_q, [q])


def _reference_refine(kin: ArmKinematics, q: np.ndarray, p_WP: np.ndarray, n_W: np.ndarray,
                      face: Face, n_iter: int, q_pull: np.ndarray) -> tuple[np.ndarray, bool]:
    """The damped least squares on Drake's kinematics in numpy (posture pull, no limit push)."""
    opts, lo, hi = kin.options, kin.limits.lower, kin.limits.upper
    stop = (opts.dls_polish * opts.position_tolerance, opts.dls_polish * opts.angle_tolerance)
    damping = opts.dls_damping**2 * np.eye(6)
    for _ in range(n_iter):
        X = kin.forward_kinematics(q)
        n_now = face_normal_sign(face) * X.rotation().col(2)
        e_p = p_WP - X.translation()
        axis = np.cross(n_now, n_W)
        sin_a = float(np.linalg.norm(axis))
        angle = math.atan2(sin_a, float(n_now @ n_W))
        if np.max(np.abs(e_p)) <= stop[0] and angle <= stop[1]:
            return q, True
        e = np.concatenate([opts.dls_rotation_length * axis * (angle / sin_a), e_p])
        J = kin.paddle_jacobian(q)
        A = np.vstack([opts.dls_rotation_length * (np.eye(3) - np.outer(n_now, n_now)) @ J[:3],
                       J[3:]])
        pinv = A.T @ np.linalg.inv(A @ A.T + damping)
        null = opts.dls_posture_gain * (q_pull - q)
        q = np.clip(q + pinv @ e + (np.eye(7) - pinv @ A) @ null, lo, hi)
    return q, False
