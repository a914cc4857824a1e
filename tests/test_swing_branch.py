"""A swing whose knots jump between IK branches is tried again: on another impact posture, then
with the approach's knots solved to their own tolerances."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import pingpong.strike._knots as knots_module
from pingpong.exceptions import UnreachablePoseError
from pingpong.robot import ArmKinematics, Face, JointTrajectory, face_normal_sign, humanoid
from pingpong.strike import PlannerParams
from pingpong.strike._knot_jumps import largest_jump
from pingpong.strike._knots import (
    knot_speed_violation,
    solve_hit,
    solve_swing,
    strike_swing,
    swing_guide,
    swing_on_branch,
)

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


def _jumping_swing(kin: ArmKinematics):
    """`_KNOTS` from the ready posture to an impact posture where the approach meets the
    wrist-pitch limit (a swing that jumps): (ik options, t, p, n, q_ready, q_hit)."""
    ik = PlannerParams().ik
    t, p = _KNOTS[:, 0], _KNOTS[:, 1:4]
    n = _KNOTS[:, 4:7] / np.linalg.norm(_KNOTS[:, 4:7], axis=1, keepdims=True)
    robot = humanoid()
    q_ready = kin.solve_pose(robot.ready_p_WP, robot.ready_n_forehand_W, Face.FOREHAND)
    seed = np.radians(_Q_HIT_SEED_DEG)
    q_hit = kin.solve_pose(p[-1], n[-1], Face.FOREHAND, q_seed=seed, q_previous=seed)
    return ik, t, p, n, q_ready, q_hit


def test_a_jumping_swing_is_replanned_onto_a_branch_without_a_jump(
        arm_kinematics: ArmKinematics) -> None:
    """The retry's swing has no knot jump and still meets the impact pose."""
    kin = arm_kinematics
    ik, t, p, n, q_ready, q_hit = _jumping_swing(kin)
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


def test_an_improving_attempt_keeps_to_the_cheap_tries(arm_kinematics: ArmKinematics,
                                                        monkeypatch: pytest.MonkeyPatch) -> None:
    """``improving`` (a plan in force meets the ball): the jumping swing is not retried on
    another branch (a reason, no swing); otherwise the retry gives a swing without a jump."""
    kin = arm_kinematics
    ik, t, p, n, q_ready, q_hit = _jumping_swing(kin)
    retries = []
    monkeypatch.setattr(knots_module, "swing_on_branch",
                        lambda *a: retries.append(1) or swing_on_branch(*a))
    args = (kin, (t, p, n), Face.FOREHAND, q_ready, np.zeros(7), q_hit, t[-1], ik)
    assert isinstance(strike_swing(*args, at_knot_tolerances=False, improving=True), str)
    assert not retries
    retried = strike_swing(*args, at_knot_tolerances=False)
    assert retries and not isinstance(retried, str)
    assert knot_speed_violation(retried[1], kin.limits.velocity, ik.knot_speed_factor) is None


def _swing_on_the_other_branch(kin: ArmKinematics):
    """`_KNOTS` solved from the ready posture to an impact posture on the other branch:
    (ik options, t, p, n, q_ready, q_hit, the swing), a swing that does not jump."""
    ik = PlannerParams().ik
    t, p = _KNOTS[:, 0], _KNOTS[:, 1:4]
    n = _KNOTS[:, 4:7] / np.linalg.norm(_KNOTS[:, 4:7], axis=1, keepdims=True)
    robot = humanoid()
    q_ready = kin.solve_pose(robot.ready_p_WP, robot.ready_n_forehand_W, Face.FOREHAND)
    seed = np.radians([-65.0, -64.0, 84.0, -97.0, -61.0, 57.0, 35.0])  # the other branch
    q_hit = kin.solve_pose(p[-1], n[-1], Face.FOREHAND, q_seed=seed, q_previous=seed)
    swing = solve_swing(kin, t, p, n, Face.FOREHAND, q_ready, np.zeros(7), q_hit, t[-1], ik)
    return ik, t, p, n, q_ready, q_hit, swing


def test_no_retry_without_a_jump(arm_kinematics: ArmKinematics) -> None:
    """A swing that does not jump is not re-planned (None)."""
    kin = arm_kinematics
    ik, t, p, n, q_ready, q_hit, swing = _swing_on_the_other_branch(kin)
    assert knot_speed_violation(swing, kin.limits.velocity, ik.knot_speed_factor) is None
    assert swing_on_branch(kin, swing, (t, p, n), Face.FOREHAND, np.zeros(7), t[-1], ik) is None


# The forehand approach of a fast topspin serve (real serve 11614: 3.8 m/s, 190 rad/s of topspin
# at the striking point) at the forehand's comfortable point, in the nominal-stance frame: the
# face closed and turned toward the middle. On the ready posture's branch the wrist-pitch joint
# reaches its limit 0.12-0.16 s before the impact, where the blade swings out widest.
_SERVE_KNOTS = np.array([
    [0.316, 0.120, -1.620, 0.400, -0.62, 0.31, 0.72],
    [0.336, 0.121, -1.619, 0.396, -0.62, 0.31, 0.72],
    [0.355, 0.127, -1.617, 0.392, -0.62, 0.32, 0.72],
    [0.375, 0.143, -1.611, 0.388, -0.62, 0.33, 0.71],
    [0.395, 0.169, -1.602, 0.385, -0.61, 0.35, 0.71],
    [0.414, 0.202, -1.590, 0.384, -0.61, 0.39, 0.69],
    [0.434, 0.239, -1.576, 0.385, -0.60, 0.43, 0.67],
    [0.453, 0.275, -1.560, 0.388, -0.59, 0.49, 0.64],
    [0.473, 0.306, -1.544, 0.394, -0.58, 0.55, 0.60],
    [0.492, 0.330, -1.529, 0.402, -0.56, 0.62, 0.56],
    [0.512, 0.343, -1.515, 0.413, -0.53, 0.68, 0.50],
    [0.532, 0.346, -1.504, 0.425, -0.50, 0.75, 0.44],
    [0.551, 0.343, -1.495, 0.437, -0.46, 0.80, 0.38],
    [0.571, 0.338, -1.489, 0.448, -0.42, 0.85, 0.31],
    [0.590, 0.332, -1.488, 0.457, -0.37, 0.89, 0.24],
    [0.610, 0.323, -1.492, 0.463, -0.33, 0.93, 0.18],
    [0.629, 0.311, -1.502, 0.466, -0.29, 0.95, 0.12],
    [0.649, 0.296, -1.513, 0.467, -0.26, 0.96, 0.07],
    [0.668, 0.280, -1.523, 0.466, -0.23, 0.97, 0.03],
    [0.688, 0.264, -1.530, 0.464, -0.21, 0.98, 0.00],
    [0.708, 0.250, -1.528, 0.462, -0.19, 0.98, -0.02],
    [0.727, 0.238, -1.517, 0.460, -0.18, 0.98, -0.03],
    [0.747, 0.230, -1.499, 0.458, -0.18, 0.98, -0.03],
    [0.766, 0.224, -1.474, 0.456, -0.18, 0.98, -0.04],  # the impact
    [0.786, 0.221, -1.455, 0.453, -0.19, 0.98, -0.02],
    [0.820, 0.219, -1.468, 0.450, -0.29, 0.95, 0.11],
    [0.853, 0.219, -1.510, 0.450, -0.40, 0.87, 0.28],
    [0.886, 0.219, -1.524, 0.450, -0.43, 0.84, 0.33],
])
_SERVE_HIT = 23


def _serve_swing(kin: ArmKinematics):
    """The serve's knots from the ready posture to its impact posture (`solve_hit`):
    (ik options, t, p, n, t_hit, q_ready, q_hit)."""
    ik = PlannerParams().ik
    t, p = _SERVE_KNOTS[:, 0], _SERVE_KNOTS[:, 1:4]
    n = _SERVE_KNOTS[:, 4:7] / np.linalg.norm(_SERVE_KNOTS[:, 4:7], axis=1, keepdims=True)
    robot, t_hit = humanoid(), t[_SERVE_HIT]
    q_ready = kin.solve_pose(robot.ready_p_WP, robot.ready_n_forehand_W, Face.FOREHAND)
    q_hit = solve_hit(kin, q_ready, p[_SERVE_HIT], n[_SERVE_HIT], Face.FOREHAND, None, ik)
    return ik, t, p, n, t_hit, q_ready, q_hit


def test_a_swing_where_the_wrist_limit_binds_keeps_the_approach_slack(
        arm_kinematics: ArmKinematics) -> None:
    """Where the IK's tolerances leave only a jump, the swing comes within the knots' own.

    Solved to the IK's tolerances, the knot after the wrist's limit lies on another branch (a
    joint jumps); `strike_swing` returns a swing without a jump whose every knot meets its
    own tolerance (the approach's away from the impact, the tight ones near it).
    """
    kin = arm_kinematics
    ik, t, p, n, t_hit, q_ready, q_hit = _serve_swing(kin)
    plain = solve_swing(kin, t, p, n, Face.FOREHAND, q_ready, np.zeros(7), q_hit, t_hit, ik)
    assert knot_speed_violation(plain, kin.limits.velocity, ik.knot_speed_factor) is not None

    out = strike_swing(kin, (t, p, n), Face.FOREHAND, q_ready, np.zeros(7), q_hit, t_hit, ik)
    assert not isinstance(out, str), out
    swing = out[1]
    assert knot_speed_violation(swing, kin.limits.velocity, ik.knot_speed_factor) is None
    np.testing.assert_allclose(swing.q_knots[0], q_ready)
    tolerances = swing_guide(t, q_ready, out[0], t_hit, ik).tolerances
    for k in range(1, len(t)):
        X_WP = kin.forward_kinematics(swing.q_knots[k])
        n_face = face_normal_sign(Face.FOREHAND) * X_WP.rotation().col(2)
        angle = np.arccos(np.clip(n_face @ n[k], -1.0, 1.0))
        assert np.max(np.abs(X_WP.translation() - p[k])) <= tolerances[k, 0] + 1e-6, k
        assert angle <= tolerances[k, 1] + 1e-6, k


def test_a_swing_without_a_jump_is_kept_as_solved(arm_kinematics: ArmKinematics) -> None:
    """`strike_swing` returns the first solve's knots where they do not jump (no retry): the
    cheap try's (``clamp_first``), and without it the plain solve's."""
    kin = arm_kinematics
    ik, t, p, n, q_ready, q_hit, swing = _swing_on_the_other_branch(kin)
    args = (kin, t, p, n, Face.FOREHAND, q_ready, np.zeros(7), q_hit, t[-1])
    cheap = solve_swing(*args, ik, clamp=True)
    for params, expected in ((ik, cheap), (dataclasses.replace(ik, clamp_first=0), swing)):
        out = strike_swing(kin, (t, p, n), Face.FOREHAND, q_ready, np.zeros(7), q_hit, t[-1],
                           params)
        assert not isinstance(out, str)
        np.testing.assert_array_equal(out[0], q_hit)
        np.testing.assert_array_equal(out[1].q_knots, expected.q_knots)


def test_the_cheap_try_holds_the_wrist_at_its_limit_without_the_full_ik(
        arm_kinematics: ArmKinematics, monkeypatch: pytest.MonkeyPatch) -> None:
    """Where the wrist-pitch limit stalls the plain refinement (the serve's approach: knots go
    to Drake's full IK), the cheap try reaches every knot with no full IK; with the clamp
    off, the same knot raises (no full IK in the try) instead of solving it."""
    kin = arm_kinematics
    ik, t, p, n, t_hit, q_ready, q_hit = _serve_swing(kin)
    args = (kin, t, p, n, Face.FOREHAND, q_ready, np.zeros(7), q_hit, t_hit)
    plain = solve_swing(*args, ik)
    assert plain.full_solves > 0
    calls = []
    solve_pose = kin.solve_pose
    monkeypatch.setattr(kin, "solve_pose", lambda *a, **k: calls.append(1) or solve_pose(*a, **k))
    cheap = solve_swing(*args, ik, clamp=True)
    assert not calls and cheap.full_solves == 0
    guide = swing_guide(t, q_ready, q_hit, t_hit, ik)
    for k in range(1, len(t)):
        R, p_k, _ = kin.chain.kinematics(cheap.q_knots[k])
        angle = np.arccos(np.clip(face_normal_sign(Face.FOREHAND) * R[:, 2] @ n[k], -1.0, 1.0))
        assert np.max(np.abs(p_k - p[k])) <= guide.tolerances[k, 0] + 1e-9, k
        assert angle <= guide.tolerances[k, 1] + 1e-9, k
        assert np.all(cheap.q_knots[k] >= kin.limits.lower - 1e-12), k
        assert np.all(cheap.q_knots[k] <= kin.limits.upper + 1e-12), k
    with pytest.raises(UnreachablePoseError, match="no full IK in this try"):
        solve_swing(*args, dataclasses.replace(ik, clamp_first=0), clamp=True)


def _numpy_jump(times: np.ndarray, q: np.ndarray, limits: np.ndarray, factor: float
                ) -> tuple[int, int, float] | None:
    """The jump as numpy computes it (the definition the compiled `_jump` replaced)."""
    speed = np.abs(np.diff(q, axis=0)) / np.diff(times)[:, None]
    ratio = speed / limits
    if not np.max(ratio) > factor:
        return None
    k, j = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
    return int(k), int(j), float(speed[k, j])


def test_the_compiled_jump_is_numpys() -> None:
    """The same knot, joint and speed (to the bit) as numpy's elementwise definition, or none
    with it, on random knots: with and without a jump, with exact ties (the first wins, as
    ``np.argmax``) and with a NaN knot (no jump, as ``np.max``)."""
    rng = np.random.default_rng(7)
    limits = rng.uniform(2.0, 5.0, 7)
    found = 0
    for i in range(2000):
        K = int(rng.integers(2, 40))
        times = np.cumsum(rng.uniform(0.005, 0.03, K))
        q = np.cumsum(rng.normal(size=(K, 7)) * 0.05, axis=0)
        lim = limits
        if i % 3 == 0:
            q[rng.integers(K), rng.integers(7)] += 1.0
        if i % 50 == 0 and K > 2:  # two equal largest ratios
            times, q, lim = np.arange(K) * 0.01, np.zeros((K, 7)), np.ones(7)
            q[1, 1], q[2:, 3] = 1.0, 2.0
        if i % 97 == 0:
            q[-1, 2] = np.nan
        traj = JointTrajectory(times, q, None)
        expected = _numpy_jump(times, q, lim, 2.0)
        assert largest_jump(traj, lim, 2.0) == expected, i
        found += expected is not None
    assert 500 < found < 2000
