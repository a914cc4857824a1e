"""The knots of a trajectory: each meets its tolerances, clear of the table, net and torso.

`solve_knots` refines each knot by damped least squares from its guide's guess
(`pingpong.robot.GuideArrays`; the swing's guide `swing_guide`, or the default
`extrapolating_guide`) and solves a knot the refinement misses by Drake's full IK. On the
humanoid, swings through the air, swings that dip to the table (Drake's distance query
decides there, with 15 cm clearance) and swings whose knots jump aside (the full IK solves
those): every knot meets its position and normal tolerances and keeps the clearance.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pingpong.exceptions import UnreachablePoseError
from pingpong.robot import (
    ArmKinematics,
    Face,
    GuideArrays,
    IkOptions,
    solve_knots,
    trajectory_ik,
)
from pingpong.robot._trajectory import KnotRefinement
from pingpong.scenario import load_scenario
from pingpong.strike import KnotIkParams
from pingpong.strike._knots import (
    KnotJumpError,
    knot_speed_violation,
    solve_swing,
    swing_guide,
)


@pytest.fixture(scope="module", params=[0.01, 0.15], ids=lambda c: f"clearance{c}")
def kin(request: pytest.FixtureRequest) -> ArmKinematics:
    """The humanoid with the default clearance and with 15 cm.

    (With more clearance the bound settles fewer knots, so Drake's query decides more.)
    """
    return ArmKinematics(IkOptions(min_distance=request.param), load_scenario("rally").robot)


def _swing(kin: ArmKinematics, rng: np.random.Generator, hit_z: tuple[float, float],
           jump: float, K: int = 14
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
    """(times, blade centres, normals, q_hit, t_hit) of a random swing from the ready posture.

    The impact is up to 0.35 m nearer the net than the ready point, ``hit_z`` [m] above the
    table's surface; the knots from the fifth on jump ``jump`` [m] aside (more than a
    refinement of a few iterations follows).
    """
    start = kin.forward_kinematics(kin.posture).translation()
    hit = np.array([start[0] + rng.uniform(-0.3, 0.3), start[1] + rng.uniform(0.0, 0.35),
                    rng.uniform(*hit_z)])
    s = np.linspace(0.0, 1.0, K)[:, None]
    p = start + s * (hit - start) + np.sin(np.pi * s) * rng.uniform(-0.1, 0.1, 3)
    p[4:] += jump * np.array([1.0, 0.3, 0.2])
    n = np.array([0.0, 1.0, 0.3]) + rng.normal(scale=0.1, size=(K, 3))
    times = np.linspace(0.0, 0.02 * (K - 1), K)
    i_hit = K - 4
    q_hit, _ = kin.refine_dls(kin.posture, p[i_hit], n[i_hit], Face.FOREHAND, max_iterations=40)
    return times, p, n, q_hit, float(times[i_hit])


def _meets(kin: ArmKinematics, q: np.ndarray, p: np.ndarray, n: np.ndarray,
           tolerances: np.ndarray) -> None:
    """Knots 1.. of q (K, 7) meet their (position [m], angle [rad]) tolerances and are clear.

    (The position tolerance bounds each axis: sqrt(3) of it the distance; the full IK meets
    its constraints to its solver's feasibility tolerance, 1e-6.)
    """
    for k in range(1, len(q)):
        position, angle = kin.residuals(q[k], p[k], n[k], Face.FOREHAND)
        assert position <= np.sqrt(3.0) * tolerances[k, 0] + 1e-6, k
        assert angle <= tolerances[k, 1] + 1e-6, k
        assert kin.min_distance(q[k]) >= kin.options.min_distance - 1e-9, k


def test_swing_knots_meet_their_tolerances_and_keep_clear(kin: ArmKinematics,
                                                          monkeypatch: pytest.MonkeyPatch
                                                          ) -> None:
    """Over random swings of three kinds, refined or solved by the full IK, each knot meets
    the swing guide's tolerances (the IK's own, for the full IK) and keeps the clearance; a
    knot that cannot be reached is named. With 10 cm clearance or more Drake's distance query
    decides some knots.
    """
    queries = []
    drake_distance = kin.min_distance
    monkeypatch.setattr(kin, "min_distance", lambda q: queries.append(1) or drake_distance(q))
    ik = KnotIkParams()
    rng = np.random.default_rng(7)
    solved = full_total = 0
    for hit_z, jump in (((0.25, 0.5), 0.0), ((0.0, 0.12), 0.0), ((0.1, 0.4), 0.06)):
        refinement = KnotRefinement(limit_zone=ik.limit_zone, limit_gain=ik.limit_gain,
                                    max_iterations=kin.options.dls_max_iterations,
                                    check_limit_margin=jump > 0.0,
                                    full_at_knot_tolerances=True)
        for _ in range(6):
            times, p, n, q_hit, t_hit = _swing(kin, rng, hit_z, jump)
            arrays = swing_guide(times, kin.posture, q_hit, t_hit, ik)
            try:
                q, full = solve_knots(kin, p, n, Face.FOREHAND, kin.posture, arrays, refinement)
            except UnreachablePoseError as err:
                assert 1 <= err.knot_index < len(times)
                continue
            n_unit = n / np.linalg.norm(n, axis=1, keepdims=True)
            _meets(kin, q, p, n_unit, arrays.tolerances)
            solved, full_total = solved + 1, full_total + full
    assert solved >= 4 and full_total > 0
    assert queries or kin.options.min_distance < 0.1


def test_the_default_guide_meets_the_ik_tolerances(arm_kinematics: ArmKinematics) -> None:
    """`trajectory_ik` without a guide (`extrapolating_guide`): every knot within the IK's
    position and angle tolerances, clear; one normal for all knots (a read-only view) gives
    the knots of that normal repeated."""
    kin = arm_kinematics
    opts = kin.options
    rng = np.random.default_rng(12)
    for _ in range(20):
        times, p, n, _, _ = _swing(kin, rng, (0.25, 0.5), 0.0)
        p.setflags(write=False)
        try:
            traj = trajectory_ik(kin, times, p, n[-1], Face.FOREHAND, q_first=kin.posture)
        except UnreachablePoseError:
            continue
        n_all = np.tile(n[-1] / np.linalg.norm(n[-1]), (len(times), 1))
        _meets(kin, traj.q_knots, p, n_all,
               np.tile([opts.position_tolerance, opts.angle_tolerance], (len(times), 1)))
        again = trajectory_ik(kin, times, p, n_all, Face.FOREHAND, q_first=kin.posture)
        np.testing.assert_array_equal(again.q_knots, traj.q_knots)
        return
    pytest.fail("none of 20 swings reachable")


def test_second_starts_settle_knots_the_full_ik_solved(arm_kinematics: ArmKinematics) -> None:
    """A knot the refinement misses from its guess is refined from its second start first.

    Swings whose knots jump aside (the full IK solves some): with the solved knots as second
    starts no full solve is left, and each knot meets its tolerances; with second starts of
    NaN (none) the knots are those of no second starts.
    """
    kin, ik = arm_kinematics, KnotIkParams()
    rng = np.random.default_rng(3)
    refinement = KnotRefinement(limit_zone=ik.limit_zone, limit_gain=ik.limit_gain,
                                max_iterations=kin.options.dls_max_iterations,
                                check_limit_margin=False)
    settled = 0
    for _ in range(8):
        times, p, n, q_hit, t_hit = _swing(kin, rng, (0.1, 0.4), 0.06)
        arrays = swing_guide(times, kin.posture, q_hit, t_hit, ik)
        try:
            first, full = solve_knots(kin, p, n, Face.FOREHAND, kin.posture, arrays, refinement)
        except UnreachablePoseError:
            continue
        none = swing_guide(times, kin.posture, q_hit, t_hit, ik, np.full((len(times), 7), np.nan))
        same, full_same = solve_knots(kin, p, n, Face.FOREHAND, kin.posture, none, refinement)
        assert same.tobytes() == first.tobytes() and full_same == full
        if full == 0:
            continue
        retry = swing_guide(times, kin.posture, q_hit, t_hit, ik, first)
        got, full_got = solve_knots(kin, p, n, Face.FOREHAND, kin.posture, retry, refinement)
        assert full_got == 0
        for k in range(1, len(times)):
            position, angle = kin.residuals(got[k], p[k], n[k], Face.FOREHAND)
            assert position <= np.sqrt(3.0) * retry.tolerances[k, 0] + 1e-9
            assert angle <= retry.tolerances[k, 1] + 1e-6
            assert kin.is_clear(got[k])
        settled += full
    assert settled > 0


def test_guide_arrays_refuse_wrong_shapes() -> None:
    """Each mismatch is a ValueError naming GuideArrays."""
    K = 5
    with pytest.raises(ValueError, match="GuideArrays: retries must be"):
        GuideArrays(np.zeros(K), np.zeros((K, 7)), np.zeros((K, 7)), np.zeros((K, 2)),
                    np.zeros((K, 6)))
    with pytest.raises(ValueError, match="GuideArrays: bases and pulls"):
        GuideArrays(np.zeros(K), np.zeros((K, 6)), np.zeros((K, 7)), np.zeros((K, 2)))
    with pytest.raises(ValueError, match="GuideArrays: modes must be 0 or 1"):
        GuideArrays(np.full(K, 2), np.zeros((K, 7)), np.zeros((K, 7)), np.zeros((K, 2)))
    with pytest.raises(ValueError, match="GuideArrays: accepts must be"):
        GuideArrays(np.zeros(K), np.zeros((K, 7)), np.zeros((K, 7)), np.zeros((K, 2)),
                    accepts=np.zeros((K, 3)))



class _AbandonedError(Exception):
    """Raised by a `GuideArrays.before_full` of the tests."""


def _abandon(_: np.ndarray) -> None:
    raise _AbandonedError


def test_before_full_sees_the_settled_knots_and_may_abandon(arm_kinematics: ArmKinematics,
                                                            monkeypatch: pytest.MonkeyPatch
                                                            ) -> None:
    """`GuideArrays.before_full` is called before each knot the full IK solves, with the
    knots settled before it (the knots are those of no check); what it raises abandons the
    knots there, before the full IK is called."""
    kin, ik = arm_kinematics, KnotIkParams()
    rng = np.random.default_rng(3)
    refinement = KnotRefinement(limit_zone=ik.limit_zone, limit_gain=ik.limit_gain,
                                max_iterations=kin.options.dls_max_iterations,
                                check_limit_margin=False)
    seen: list[np.ndarray] = []
    for _ in range(8):
        times, p, n, q_hit, t_hit = _swing(kin, rng, (0.1, 0.4), 0.06)
        guide = swing_guide(times, kin.posture, q_hit, t_hit, ik)
        seen.clear()
        checked = dataclasses.replace(guide, before_full=lambda q: seen.append(q.copy()))
        try:
            q, full = solve_knots(kin, p, n, Face.FOREHAND, kin.posture, checked, refinement)
        except UnreachablePoseError:
            continue
        if full > 0:
            break
    else:
        pytest.fail("no swing of 8 needed the full IK")
    plain, _ = solve_knots(kin, p, n, Face.FOREHAND, kin.posture, guide, refinement)
    assert q.tobytes() == plain.tobytes() and len(seen) == full
    for before in seen:
        np.testing.assert_array_equal(before, q[:len(before)])
    full_calls = []
    solve_pose = kin.solve_pose
    monkeypatch.setattr(kin, "solve_pose",
                        lambda *a, **k: full_calls.append(1) or solve_pose(*a, **k))
    with pytest.raises(_AbandonedError):
        solve_knots(kin, p, n, Face.FOREHAND, kin.posture,
                    dataclasses.replace(guide, before_full=_abandon), refinement)
    assert not full_calls


def test_a_candidate_swing_is_abandoned_once_its_knots_jump(arm_kinematics: ArmKinematics
                                                            ) -> None:
    """`solve_swing` with ``abandon_jumps`` gives the knots of the plain solve, or raises
    `KnotJumpError` (before a full IK) where the plain swing's knots jump anyway; on swings
    whose knots jump aside (the full IK solves some) both happen."""
    kin, ik = arm_kinematics, KnotIkParams()
    outcomes = set()
    for seed in (1, 3):
        rng = np.random.default_rng(seed)
        for _ in range(8):
            times, p, n, q_hit, t_hit = _swing(kin, rng, (0.1, 0.4), 0.06)
            args = (kin, times, p, n, Face.FOREHAND, kin.posture, np.zeros(7), q_hit, t_hit, ik)
            try:
                plain = solve_swing(*args)
            except UnreachablePoseError:
                continue
            jumps = knot_speed_violation(plain, kin.limits.velocity, ik.knot_speed_factor)
            try:
                checked = solve_swing(*args, abandon_jumps=True)
            except KnotJumpError as err:
                assert jumps is not None and str(err).startswith("ik_jump: joint")
                outcomes.add("abandoned")
                continue
            assert checked.q_knots.tobytes() == plain.q_knots.tobytes()
            outcomes.add("solved")
    assert outcomes == {"abandoned", "solved"}
