import dataclasses

import numpy as np
import pytest

from pingpong.exceptions import UnreachablePoseError
from pingpong.robot import ArmKinematics, Face, IkOptions, paper_striking_points_W
from pingpong.robot._reach import ReachBound

N_FORWARD_W = np.array([0.0, 1.0, 0.0])


@pytest.fixture(scope="module")
def kin():
    return ArmKinematics()


class _CountingSolver:
    """The kinematics' solver, counting its runs."""

    def __init__(self, solver):
        self.solver, self.runs = solver, 0

    def __getattr__(self, name):
        return getattr(self.solver, name)

    def Solve(self, *args):
        self.runs += 1
        return self.solver.Solve(*args)


def test_the_humanoid_has_a_shoulder_wrist_and_elbow_reach(kin):
    """The bound finds the humanoid's elbow (joint 3) and an upper + forearm reach."""
    reach = kin.reach
    assert reach is not None and reach.elbow == 3
    assert 0.0 < reach.r_min < reach.r_max
    assert reach.r_max == pytest.approx(0.58, abs=1e-9)  # the arm stretched: 0.30 + 0.28 m


def test_no_pose_the_arm_reaches_is_out_of_reach(kin):
    """At random postures within the joint limits the paddle's own pose is never excluded."""
    rng = np.random.default_rng(1)
    lo, hi = kin.limits.lower, kin.limits.upper
    worst = -np.inf
    for _ in range(3000):
        R, p, _ = kin.chain.kinematics(lo + rng.random(7) * (hi - lo))
        worst = max(worst, kin.reach.gap(p, R[:, 2], 1.0), kin.reach.gap(p, -R[:, 2], -1.0))
    assert worst <= 1e-6


def test_the_gap_grows_with_the_distance_past_the_reach(kin):
    """A blade centre moved straight away from the shoulder leaves the reach by that distance."""
    reach = kin.reach
    u = np.array([0.0, 1.0, 0.0])
    p = reach.shoulder + 3.0 * u
    gap = reach.gap(p, u, 1.0)  # the wrist circle lies in the plane at 3 m, radius 0.2 m
    assert gap == pytest.approx(np.hypot(3.0, 0.2) - reach.r_max, abs=1e-12)
    assert reach.gap(p + u, u, 1.0) == pytest.approx(np.hypot(4.0, 0.2) - reach.r_max, abs=1e-12)


def test_a_pose_out_of_reach_is_not_solved(kin):
    """A target 2 m away raises UnreachablePoseError without a single run of the solver."""
    counting = _CountingSolver(kin.solver)
    kin.solver = counting
    try:
        p = paper_striking_points_W()["forehand"] + [0.0, 2.0, 0.0]
        with pytest.raises(UnreachablePoseError, match="out of the arm's reach") as info:
            kin.solve_pose(p, N_FORWARD_W, Face.FOREHAND, knot_index=4)
    finally:
        kin.solver = counting.solver
    assert counting.runs == 0
    assert info.value.knot_index == 4 and info.value.position_residual > 1.0


def test_a_seed_equal_to_an_earlier_one_is_not_run_again():
    """Without a seed the posture seeds first and second: a failing pose runs once per distinct
    seed (the posture and the humanoid's one further seed), not three times."""
    capped = ArmKinematics(options=IkOptions(major_iterations=1))
    counting = _CountingSolver(capped.solver)
    capped.solver = counting
    with pytest.raises(UnreachablePoseError):
        capped.solve_pose(paper_striking_points_W()["forehand"], N_FORWARD_W, Face.FOREHAND)
    assert counting.runs == 1 + len(capped.seeds)


def test_max_seeds_caps_the_seeds_run():
    """``max_seeds=1``: a failing pose runs the solver from its warm start only, once."""
    capped = ArmKinematics(options=IkOptions(major_iterations=1))
    counting = _CountingSolver(capped.solver)
    capped.solver = counting
    seed = capped.posture + 0.1
    with pytest.raises(UnreachablePoseError):
        capped.solve_pose(paper_striking_points_W()["forehand"], N_FORWARD_W, Face.FOREHAND,
                          q_seed=seed, max_seeds=1)
    assert counting.runs == 1
    with pytest.raises(UnreachablePoseError):
        capped.solve_pose(paper_striking_points_W()["forehand"], N_FORWARD_W, Face.FOREHAND,
                          q_seed=seed)
    assert counting.runs == 1 + 2 + len(capped.seeds)  # the seed, the posture, the rest


def test_a_chain_without_a_spherical_wrist_gets_no_bound(kin):
    """Offsetting the last joint from the wrist's other axes leaves no wrist point: no bound."""
    chain = kin.chain
    link_p = chain.link_p.copy()
    link_p[5] += [0.0, 0.0, 0.03]  # (across both the fifth and the sixth axis)
    bent = dataclasses.replace(chain, link_p=link_p)
    lo, hi = kin.limits.lower, kin.limits.upper
    assert ReachBound.from_chain(chain, lo, hi, [kin.posture]) is not None
    assert ReachBound.from_chain(bent, lo, hi, [kin.posture]) is None
