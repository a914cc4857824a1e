"""A swing whose knots jump between IK branches is tried again on another impact posture."""

from __future__ import annotations

import numpy as np

from pingpong.robot import ArmKinematics, Face, face_normal_sign, humanoid
from pingpong.strike import PlannerParams
from pingpong.strike._knots import knot_speed_violation, solve_swing, swing_on_branch

# A forehand approach to a closed face (the face tilted 5 deg toward the table, against
# topspin), from a traced rally ball: knot times [s], blade centres [m] and normals, W.
_KNOTS = np.array([
    [0.480, 0.120, -1.620, 0.400, -0.62, 0.31, 0.72],
    [0.499, 0.121, -1.619, 0.396, -0.62, 0.31, 0.72],
    [0.519, 0.127, -1.617, 0.392, -0.62, 0.32, 0.72],
    [0.538, 0.143, -1.612, 0.388, -0.62, 0.33, 0.72],
    [0.558, 0.168, -1.604, 0.386, -0.61, 0.36, 0.71],
    [0.578, 0.199, -1.594, 0.385, -0.60, 0.40, 0.69],
    [0.597, 0.234, -1.583, 0.387, -0.59, 0.45, 0.67],
    [0.617, 0.269, -1.570, 0.391, -0.57, 0.51, 0.64],
    [0.636, 0.298, -1.557, 0.399, -0.55, 0.58, 0.60],
    [0.656, 0.319, -1.545, 0.409, -0.52, 0.65, 0.56],
    [0.675, 0.330, -1.535, 0.421, -0.48, 0.72, 0.50],
    [0.695, 0.332, -1.527, 0.434, -0.43, 0.79, 0.43],
    [0.715, 0.327, -1.522, 0.448, -0.38, 0.85, 0.36],
    [0.734, 0.320, -1.518, 0.459, -0.32, 0.90, 0.29],
    [0.754, 0.313, -1.518, 0.469, -0.26, 0.94, 0.21],
    [0.773, 0.304, -1.524, 0.476, -0.21, 0.97, 0.14],
    [0.793, 0.291, -1.533, 0.479, -0.16, 0.98, 0.08],
    [0.812, 0.277, -1.543, 0.480, -0.12, 0.99, 0.03],
    [0.832, 0.262, -1.551, 0.479, -0.08, 1.00, -0.02],
    [0.852, 0.248, -1.554, 0.476, -0.05, 1.00, -0.05],
    [0.871, 0.236, -1.547, 0.473, -0.04, 1.00, -0.07],
    [0.891, 0.228, -1.531, 0.469, -0.03, 1.00, -0.09],
    [0.910, 0.223, -1.506, 0.465, -0.02, 1.00, -0.09],
    [0.930, 0.221, -1.474, 0.461, -0.02, 1.00, -0.09],
])
# An impact posture on the branch where the approach meets the wrist-pitch limit [deg].
_Q_HIT_SEED_DEG = [-122.0, -70.0, 115.0, -84.0, 33.0, 103.0, 76.0]


def test_a_jumping_swing_is_replanned_onto_a_branch_without_a_jump(
        arm_kinematics: ArmKinematics) -> None:
    """The retry's swing has no knot jump and still meets the impact pose."""
    kin, ik = arm_kinematics, PlannerParams().ik
    t, p = _KNOTS[:, 0], _KNOTS[:, 1:4]
    n = _KNOTS[:, 4:7] / np.linalg.norm(_KNOTS[:, 4:7], axis=1, keepdims=True)
    robot = humanoid()
    q_ready = kin.solve_pose(robot.ready_p_WP, robot.ready_n_forehand_W, Face.FOREHAND)
    seed = np.radians(_Q_HIT_SEED_DEG)
    q_hit = kin.solve_pose(p[-1], n[-1], Face.FOREHAND, q_seed=seed, q_previous=seed)
    swing = solve_swing(kin, t, p, n, Face.FOREHAND, q_ready, np.zeros(7), q_hit, t[-1], ik)
    assert knot_speed_violation(swing, kin.limits.velocity, ik.knot_speed_factor) is not None

    retry = swing_on_branch(kin, swing, (t, p, n), Face.FOREHAND, np.zeros(7), t[-1], ik)
    assert retry is not None
    q_new, swing_new = retry
    assert knot_speed_violation(swing_new, kin.limits.velocity, ik.knot_speed_factor) is None
    X_WP = kin.forward_kinematics(swing_new.q(t[-1]))
    assert np.linalg.norm(X_WP.translation() - p[-1]) < 1e-3
    n_face = face_normal_sign(Face.FOREHAND) * X_WP.rotation().col(2)
    assert np.degrees(np.arccos(np.clip(n_face @ n[-1], -1.0, 1.0))) < 1.0
    np.testing.assert_allclose(swing_new.q_knots[0], q_ready)


def test_no_retry_without_a_jump(arm_kinematics: ArmKinematics) -> None:
    """A swing that does not jump is not re-planned (None)."""
    kin, ik = arm_kinematics, PlannerParams().ik
    t, p = _KNOTS[:, 0], _KNOTS[:, 1:4]
    n = _KNOTS[:, 4:7] / np.linalg.norm(_KNOTS[:, 4:7], axis=1, keepdims=True)
    robot = humanoid()
    q_ready = kin.solve_pose(robot.ready_p_WP, robot.ready_n_forehand_W, Face.FOREHAND)
    seed = np.radians([-65.0, -64.0, 84.0, -97.0, -61.0, 57.0, 35.0])  # the other branch
    q_hit = kin.solve_pose(p[-1], n[-1], Face.FOREHAND, q_seed=seed, q_previous=seed)
    swing = solve_swing(kin, t, p, n, Face.FOREHAND, q_ready, np.zeros(7), q_hit, t[-1], ik)
    assert knot_speed_violation(swing, kin.limits.velocity, ik.knot_speed_factor) is None
    assert swing_on_branch(kin, swing, (t, p, n), Face.FOREHAND, np.zeros(7), t[-1], ik) is None
