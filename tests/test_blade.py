import numpy as np
import pytest

from pingpong.exceptions import UnreachablePoseError
from pingpong.robot import ArmKinematics, Face, RobotSpec
from pingpong.robot._blade import BLADE_SLACK

Z = np.array([0.0, 0.0, 1.0])
X = np.array([1.0, 0.0, 0.0])


@pytest.fixture(scope="module")
def kin():
    """The stepping humanoid's kinematics: its torso moves with the stance, the table not."""
    return ArmKinematics(robot=RobotSpec(base="stepping"))


def test_the_humanoid_blade_is_checked_against_the_torso_and_the_table(kin):
    """The round blade (a cylinder on P's z axis) is found, with the fixed geometries."""
    blade = kin.blade
    assert blade is not None
    assert blade.dims[0] == pytest.approx(0.075) and blade.offset == 0.0
    assert blade.in_W.any() and not blade.in_W.all()  # the table's, and the robot's own


def test_the_bound_is_exact_for_a_blade_level_with_the_table_top(kin):
    """Flat over the table (top face at z = 0), the blade's lower face is at height - 5 mm; on
    edge, its rim is at height - 75 mm; inside it, the distance is 0."""
    p = np.array([0.0, 0.6, 0.05])  # over the far half of the table, 0.6 m from the net
    assert kin.blade.distance_bound(p, Z, np.zeros(2)) == pytest.approx(0.045, abs=1e-9)
    p_edge = np.array([0.0, 0.6, 0.1])
    assert kin.blade.distance_bound(p_edge, X, np.zeros(2)) == pytest.approx(0.025, abs=1e-9)
    assert kin.blade.distance_bound(np.array([0.0, 0.6, -0.01]), Z, np.zeros(2)) == 0.0


def test_the_stance_moves_the_table_not_the_torso(kin):
    """Stepping 0.3 m toward the table (+y) brings it 0.3 m nearer in the nominal-stance frame."""
    p = np.array([0.0, -1.37 - 0.1, 0.05])  # beyond the table's near edge (y = -1.37)
    far = kin.blade.distance_bound(p, X, np.zeros(2))
    near = kin.blade.distance_bound(p, X, np.array([0.0, 0.3]))
    assert near < far
    assert near == 0.0  # the blade now over the table, below its top


def _names(inspector, pair) -> set[str]:
    return {inspector.GetName(g).split("::")[1] for g in (pair.id_A, pair.id_B)}


def test_no_posture_drake_accepts_is_ruled_out(kin):
    """At random postures and stances the bound is at least Drake's distance of the blade from
    the fixed geometries, less a small part of the slack (Drake's cylinder distance is
    approximate): the test never excludes a pose a posture reaches."""
    rng = np.random.default_rng(3)
    lo, hi = kin.limits.lower, kin.limits.upper
    scene = kin.scene.scene_graph
    inspector = scene.model_inspector()
    fixed = {"trunk", "legs", "head", "top", "net"}
    context = scene.GetMyContextFromRoot(kin._context)
    worst = -np.inf
    for _ in range(400):
        q = lo + rng.random(7) * (hi - lo)
        stance = rng.uniform(-0.3, 0.3, 2)
        kin.set_stance(stance)
        R, p, _ = kin.chain.kinematics(q)
        kin.min_distance(q)  # (sets the plant's positions at the stance)
        query = scene.get_query_output_port().Eval(context)
        drake = [pair.distance for pair in query.ComputeSignedDistancePairwiseClosestPoints(0.1)
                 if "blade" in _names(inspector, pair) and _names(inspector, pair) & fixed]
        if drake:  # (the bound is the nearest fixed geometry's)
            worst = max(worst, min(drake) - kin.blade.distance_bound(p, R[:, 2], stance))
    kin.set_stance(np.zeros(2))
    assert worst > -np.inf
    assert worst <= 0.25 * BLADE_SLACK


def test_a_blade_inside_the_torso_is_not_solved(kin):
    """A pose in the arm's reach with the blade inside the trunk raises without running the
    solver."""
    runs = []
    solver = kin.solver

    class Counting:
        def __getattr__(self, name):
            return getattr(solver, name)

        def Solve(self, *args):
            runs.append(1)
            return solver.Solve(*args)

    kin.solver = Counting()
    try:
        p = np.array([0.05, -1.9, 0.2])  # (the trunk: x within 0.1 m of 0, z 0.14 +- 0.29 m)
        assert kin.reach.gap(p, X, 1.0) < 0.0
        with pytest.raises(UnreachablePoseError, match="closer to the table or the robot"):
            kin.solve_pose(p, X, Face.FOREHAND)
    finally:
        kin.solver = solver
    assert not runs
