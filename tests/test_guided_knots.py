"""The compiled knot loop gives the knots of the callable guide it describes, bit for bit.

The swing's guide written as a callable knot guide (`pingpong.robot.KnotGuide`, below: the
Python loop the kernel replaced) against the same guide as arrays (`swing_guide`, run by
`pingpong.robot._guided_knots`), on both shipped arms:
swings through the air and swings that dip to the table, with the default clearance and with
15 cm (Drake's distance query decides there), and swings whose knots jump aside (Drake's full IK
solves those knots, to the IK's tolerances or to the knots' own). Also the arrays'
shape checks. No timing asserted here.
"""

from __future__ import annotations

import numpy as np
import pytest

import sadmp
from pingpong.exceptions import UnreachablePoseError
from pingpong.robot import (
    ArmKinematics,
    Face,
    GuideArrays,
    IkOptions,
    KnotStart,
    solve_knots,
    trajectory_ik,
)
from pingpong.robot._dls import unit_rows
from pingpong.robot._trajectory import KnotRefinement
from pingpong.scenario import load_scenario
from pingpong.strike import KnotIkParams
from pingpong.strike._knots import swing_guide


class _CallableSwingGuide:
    """The swing's guide, knot by knot (the reference of `swing_guide`'s arrays)."""

    def __init__(self, times: np.ndarray, q_first: np.ndarray, q_hit: np.ndarray, t_hit: float,
                 ik: KnotIkParams) -> None:
        span = max(t_hit - times[0], 1e-6)
        self.times, self.q_hit, self.t_hit, self.ik = times, q_hit, t_hit, ik
        self.blend = q_first + np.outer(sadmp.minimum_jerk((times - times[0]) / span),
                                        q_hit - q_first)

    def __call__(self, k: int, q_knots: np.ndarray) -> KnotStart:
        q_prev = q_knots[k - 1]
        if self.times[k] <= self.t_hit + 1e-9:
            guess = self.blend[k] + (q_prev - self.blend[k - 1])
            pull = self.blend[k]
        else:
            guess = 2.0 * q_prev - q_knots[k - 2]
            pull = self.q_hit
        ik = self.ik
        near_hit = abs(self.times[k] - self.t_hit) <= ik.impact_window
        tolerances = ((ik.position_tol, ik.angle_tol) if near_hit
                      else (ik.approach_position_tol, ik.approach_angle_tol))
        return KnotStart(guess, pull, tolerances)


@pytest.fixture(scope="module", params=[("rally", 0.01), ("rally", 0.15),
                                        ("rally_industrial", 0.1)],
                ids=lambda p: f"{p[0]}-clearance{p[1]}")
def kin(request: pytest.FixtureRequest) -> ArmKinematics:
    """The humanoid with the default clearance and with 15 cm, the industrial arm with 10 cm.

    (With more clearance the bound settles fewer knots, so Drake's query decides more.)
    """
    scenario, clearance = request.param
    return ArmKinematics(IkOptions(min_distance=clearance), load_scenario(scenario).robot)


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


def test_compiled_knots_equal_the_guides(kin: ArmKinematics,
                                         monkeypatch: pytest.MonkeyPatch) -> None:
    """Same knots (bitwise), full solves and errors, over 36 random swings of three kinds.

    The swings reach the full IK's fallback, and with 10 cm clearance or more Drake's distance
    query.
    """
    queries = []
    drake_distance = kin.min_distance
    monkeypatch.setattr(kin, "min_distance", lambda q: queries.append(1) or drake_distance(q))
    ik = KnotIkParams()
    rng = np.random.default_rng(7)
    compared = full_total = 0
    for hit_z, jump in (((0.25, 0.5), 0.0), ((0.0, 0.12), 0.0), ((0.1, 0.4), 0.06)):
        refinement = KnotRefinement(limit_zone=ik.limit_zone, limit_gain=ik.limit_gain,
                                    max_iterations=kin.options.dls_max_iterations,
                                    check_limit_margin=jump > 0.0)
        for _ in range(12):
            times, p, n, q_hit, t_hit = _swing(kin, rng, hit_z, jump)
            kin.set_stance(rng.uniform(-0.3, 0.3, 2) if kin.layout.base.size else np.zeros(2))
            guide = _CallableSwingGuide(times, kin.posture, q_hit, t_hit, ik)
            arrays = swing_guide(times, kin.posture, q_hit, t_hit, ik)
            try:
                expected, full = solve_knots(kin, p, n, Face.FOREHAND, kin.posture, guide,
                                             refinement)
            except UnreachablePoseError as err:  # the compiled path raises the same
                with pytest.raises(UnreachablePoseError, match=f"knot_index={err.knot_index} "):
                    solve_knots(kin, p, n, Face.FOREHAND, kin.posture, arrays,
                                refinement)
                continue
            got, full_got = solve_knots(kin, p, n, Face.FOREHAND, kin.posture, arrays,
                                        refinement)
            np.testing.assert_array_equal(got, expected)
            assert full_got == full
            compared, full_total = compared + 1, full_total + full
    kin.set_stance(np.zeros(2))
    assert compared >= 5 and full_total > 0
    assert queries or kin.options.min_distance < 0.1


def test_full_ik_at_the_knots_tolerances_in_both_loops(arm_kinematics: ArmKinematics) -> None:
    """With `KnotRefinement.full_at_knot_tolerances` both loops give the same knots, and every
    knot the full IK solves meets its own (the guide's) tolerances, not the IK's.

    (Swings whose knots jump aside, so that the full IK solves some; at most 6 swings.)
    """
    kin, ik = arm_kinematics, KnotIkParams()
    rng = np.random.default_rng(3)
    refinement = KnotRefinement(limit_zone=ik.limit_zone, limit_gain=ik.limit_gain,
                                max_iterations=kin.options.dls_max_iterations,
                                check_limit_margin=True, full_at_knot_tolerances=True)
    full_total = 0
    for _ in range(6):
        times, p, n, q_hit, t_hit = _swing(kin, rng, (0.1, 0.4), 0.06)
        guide = _CallableSwingGuide(times, kin.posture, q_hit, t_hit, ik)
        arrays = swing_guide(times, kin.posture, q_hit, t_hit, ik)
        try:
            expected, full = solve_knots(kin, p, n, Face.FOREHAND, kin.posture, guide,
                                         refinement)
        except UnreachablePoseError:
            continue
        got, full_got = solve_knots(kin, p, n, Face.FOREHAND, kin.posture, arrays, refinement)
        np.testing.assert_array_equal(got, expected)
        assert full_got == full
        for k in range(1, len(times)):
            position, angle = kin.residuals(got[k], p[k], n[k], Face.FOREHAND)
            assert position <= np.sqrt(3.0) * arrays.tolerances[k, 0] + 1e-9
            assert angle <= arrays.tolerances[k, 1] + 1e-6
        full_total += full
        if full_total >= 3:
            break
    assert full_total > 0


def test_second_starts_settle_knots_the_full_ik_solved(arm_kinematics: ArmKinematics) -> None:
    """A knot the refinement misses from its guess is refined from its second start first.

    Swings whose knots jump aside (the full IK solves some): with the solved knots as second
    starts no full solve is left, and each knot meets its tolerances; with second starts of
    NaN (none) the knots are the bits of no second starts.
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


def test_unit_rows_are_numpys_unit_vectors() -> None:
    """The compiled row normalisation has the bits of ``v / np.linalg.norm(v)`` per row."""
    rng = np.random.default_rng(9)
    for scale in (1e-3, 1.0, 40.0):
        n = rng.normal(size=(5000, 3)) * scale
        expected = np.array([v / np.linalg.norm(v) for v in n])
        assert unit_rows(n).tobytes() == expected.tobytes()


def test_read_only_targets_and_one_normal_for_all_knots(kin: ArmKinematics) -> None:
    """`trajectory_ik` broadcasts one normal (a read-only view) over the knots: same knots.

    (The first of 20 random swings that the arm reaches.)
    """
    ik = KnotIkParams()
    rng = np.random.default_rng(12)
    refinement = KnotRefinement(limit_zone=ik.limit_zone, limit_gain=ik.limit_gain)
    for _ in range(20):
        times, p, n, q_hit, t_hit = _swing(kin, rng, (0.25, 0.5), 0.0)
        p.setflags(write=False)
        guide = _CallableSwingGuide(times, kin.posture, q_hit, t_hit, ik)
        arrays = swing_guide(times, kin.posture, q_hit, t_hit, ik)
        kwargs = {"q_first": kin.posture, "refinement": refinement}
        try:
            expected = trajectory_ik(kin, times, p, n[-1], Face.FOREHAND, guide=guide, **kwargs)
        except UnreachablePoseError:
            continue
        got = trajectory_ik(kin, times, p, n[-1], Face.FOREHAND, guide=arrays, **kwargs)
        assert got.q_knots.tobytes() == expected.q_knots.tobytes()
        return
    pytest.fail("none of 20 swings reachable")
