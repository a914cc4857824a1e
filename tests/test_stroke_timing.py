"""Designed strokes follow the arm's own velocity limits (`pingpong.robot.stroke_time_scale`).

An arm whose nominal designed stroke is within ``QD_FACTOR`` times its joint velocity limits
(the project's humanoid) keeps the design's timing; a slower arm gets the same path in space,
slowed until it is within them.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pingpong.robot import (
    QD_FACTOR,
    ArmKinematics,
    Face,
    designed_stroke,
    humanoid,
    stroke_time_scale,
    trajectory_ik,
)


@pytest.fixture(scope="module")
def arm():
    """The humanoid's description, kinematics and ready posture."""
    robot = humanoid()
    kin = ArmKinematics(robot=robot.spec, posture=robot.posture, seeds=robot.seeds)
    q_ready = kin.solve_pose(robot.ready_p_WP, robot.ready_n_forehand_W, Face.FOREHAND)
    return robot, kin, q_ready


def test_a_slowed_stroke_is_the_same_path_later_and_slower(arm) -> None:
    """With time scale s the nominal stroke's knots are the same points at s times the times,
    and its impact s times later."""
    robot = arm[0]
    t1, p1, n1, ti1 = designed_stroke("forehand", None, robot, 1.0)
    t3, p3, n3, ti3 = designed_stroke("forehand", None, robot, 2.5)
    assert ti3 == pytest.approx(2.5 * ti1)
    for k, t in enumerate(t1):  # the 2.5 s grid holds every point of the first at 2.5 t
        j = int(np.argmin(np.abs(t3 - 2.5 * t)))
        if abs(t3[j] - 2.5 * t) < 1e-9:
            np.testing.assert_allclose(p3[j], p1[k], atol=1e-9)
            np.testing.assert_allclose(n3[j], n1[k], atol=1e-9)


def test_a_fast_arm_keeps_the_designed_timing(arm) -> None:
    """The humanoid's nominal strokes are within its limits: time scale 1 for both styles."""
    robot, kin, q_ready = arm
    for style, face in (("forehand", Face.FOREHAND), ("backhand", Face.BACKHAND)):
        assert stroke_time_scale(kin, style, face, q_ready, robot) == 1.0


def test_a_slow_arm_gets_a_slower_stroke_within_its_limits(arm) -> None:
    """With velocity limits a third of the humanoid's, the forehand is slowed (scale > 1.5)
    and the slowed nominal stroke is within ``QD_FACTOR`` times those limits."""
    robot, kin, q_ready = arm
    slow = dataclasses.replace(robot, key="slow humanoid")
    fast_limits = kin.limits
    kin.limits = dataclasses.replace(fast_limits, velocity=fast_limits.velocity / 3.0)
    try:
        scale = stroke_time_scale(kin, "forehand", Face.FOREHAND, q_ready, slow)
        times, p, n, _ = designed_stroke("forehand", None, slow, scale)
        traj = trajectory_ik(kin, times, p, n, Face.FOREHAND, q_seed=q_ready)
        qd = np.array([traj.qd(t) for t in np.linspace(times[0], times[-1], 200)])
        assert scale > 1.5
        assert np.all(np.abs(qd) <= QD_FACTOR * kin.limits.velocity)
    finally:
        kin.limits = fast_limits


def test_an_arm_too_slow_for_any_stroke_is_told_so(arm) -> None:
    """With velocity limits a thirtieth of the humanoid's, even the strokes slowed the most
    (``MAX_TIME_SCALE``) are beyond ``QD_FACTOR`` times them: the error says how far, and that
    the arm is too slow if those limits are its real ones (not only where to move it)."""
    from pingpong.robot import UnreachableStrokeError, feasible_stroke
    from pingpong.robot._strokes import MAX_TIME_SCALE

    robot, kin, q_ready = arm
    slow = dataclasses.replace(robot, key="very slow humanoid")
    fast_limits = kin.limits
    kin.limits = dataclasses.replace(fast_limits, velocity=fast_limits.velocity / 30.0)
    try:
        with pytest.raises(UnreachableStrokeError) as err:
            feasible_stroke(kin, "forehand", Face.FOREHAND, q_ready, np.random.default_rng(0),
                            slow, max_draws=3)
    finally:
        kin.limits = fast_limits
    text = str(err.value)
    assert f"slowed {MAX_TIME_SCALE:.2f} x" in text and "too slow for the designed strokes" in text
