import numpy as np
import pytest

from pingpong.exceptions import PingpongError, UnreachablePoseError
from pingpong.robot import (
    PAPER_STRIKING_FACES,
    Q_READY,
    ArmKinematics,
    Face,
    GuideArrays,
    IkOptions,
    KnotRefinement,
    face_normal_sign,
    paper_striking_points_W,
    trajectory_ik,
)
from pingpong.robot._ik_program import FullIkRuns, full_ik_program

N_FORWARD_W = np.array([0.0, 1.0, 0.0])


@pytest.fixture(scope="module")
def kin():
    return ArmKinematics()


def test_solver_is_snopt_when_the_build_has_it_else_ipopt(kin):
    """The IK uses SNOPT exactly when this pydrake build has it (available and enabled)."""
    from pydrake.solvers import SnoptSolver

    snopt = SnoptSolver()
    expected = "SNOPT" if snopt.available() and snopt.enabled() else "IPOPT"
    assert kin.solver_name == expected


@pytest.mark.parametrize("name", sorted(PAPER_STRIKING_FACES))
def test_fk_of_ik_at_paper_points(kin, name):
    """FK(IK(X)) is within 1 mm and 0.5 deg at each paper point, with the point's face forward."""
    p_WS = paper_striking_points_W()[name]
    face = PAPER_STRIKING_FACES[name]
    q = kin.solve_pose(p_WS, N_FORWARD_W, face)
    X_WP = kin.forward_kinematics(q)
    assert np.linalg.norm(X_WP.translation() - p_WS) < 1e-3
    n_face_W = face_normal_sign(face) * X_WP.rotation().col(2)
    angle_deg = np.degrees(np.arccos(np.clip(n_face_W @ N_FORWARD_W, -1, 1)))
    assert angle_deg < 0.5
    assert np.all(q >= kin.limits.lower) and np.all(q <= kin.limits.upper)
    assert kin.min_distance(q) >= kin.options.min_distance - 1e-4


def test_faces_differ(kin):
    """Forehand and backhand solutions at one point put opposite faces of the paddle forward."""
    p_WS = paper_striking_points_W()["new_1"]
    z_fore = kin.forward_kinematics(kin.solve_pose(p_WS, N_FORWARD_W, Face.FOREHAND)).rotation()
    z_back = kin.forward_kinematics(kin.solve_pose(p_WS, N_FORWARD_W, Face.BACKHAND)).rotation()
    assert z_fore.col(2) @ N_FORWARD_W > 0.99
    assert z_back.col(2) @ N_FORWARD_W < -0.99


def test_jacobian_matches_finite_differences(kin):
    """The paddle Jacobian's translational rows equal central differences of FK."""
    q = Q_READY + 0.1
    J = kin.paddle_jacobian(q)
    h = 1e-6
    J_fd = np.zeros((3, 7))
    for i in range(7):
        dq = np.zeros(7)
        dq[i] = h
        J_fd[:, i] = (
            kin.forward_kinematics(q + dq).translation()
            - kin.forward_kinematics(q - dq).translation()
        ) / (2 * h)
    np.testing.assert_allclose(J[3:], J_fd, atol=1e-7)


def test_dls_refinement_corrects_small_offsets(kin):
    """DLS brings a 2 cm-off configuration back onto the target within the IK tolerances."""
    p_WS = paper_striking_points_W()["forehand"]
    q0 = kin.solve_pose(p_WS, N_FORWARD_W, Face.FOREHAND)
    target = p_WS + np.array([0.02, -0.01, 0.01])
    q, ok = kin.refine_dls(q0, target, N_FORWARD_W, Face.FOREHAND)
    pos, ang = kin.residuals(q, target, N_FORWARD_W, Face.FOREHAND)
    assert ok
    assert pos < kin.options.position_tolerance and ang < kin.options.angle_tolerance
    assert kin.residuals(q0, target, N_FORWARD_W, Face.FOREHAND)[0] > 0.02


def test_unreachable_pose_names_knot_and_residual(kin):
    """A target 2 m away raises UnreachablePoseError naming the failing knot and its residual."""
    p_WS = paper_striking_points_W()["forehand"]
    times = np.array([0.0, 0.1, 0.2])
    p_WP = np.stack([p_WS, p_WS + [0, 0.01, 0], p_WS + [0, 2.0, 0]])
    with pytest.raises(UnreachablePoseError, match="knot_index=2") as info:
        trajectory_ik(kin, times, p_WP, N_FORWARD_W, Face.FOREHAND)
    assert info.value.knot_index == 2
    assert info.value.position_residual > 1.0
    assert isinstance(info.value, PingpongError)


def test_trajectory_spline_is_c2_and_hits_knots(kin):
    """The joint spline passes its knots and has continuous acceleration at interior breaks."""
    p_WS = paper_striking_points_W()["forehand"]
    times = np.linspace(0.0, 0.2, 11)
    p_WP = p_WS + np.outer(np.linspace(0, 1, 11), [-0.1, 0.05, 0.05])
    traj = trajectory_ik(kin, times, p_WP, N_FORWARD_W, Face.FOREHAND)
    for k in range(11):
        np.testing.assert_allclose(traj.q(times[k]), traj.q_knots[k], atol=1e-12)
        pos, ang = kin.residuals(traj.q_knots[k], p_WP[k], N_FORWARD_W, Face.FOREHAND)
        assert pos < 1e-3 and ang < np.radians(0.5)
    eps = 1e-9
    for tb in times[1:-1]:
        np.testing.assert_allclose(traj.qdd(tb - eps), traj.qdd(tb + eps), atol=1e-3)
    np.testing.assert_allclose(traj.qd(0.0), 0.0, atol=1e-12)
    assert traj.full_solves >= 1


def test_bad_inputs_raise_clear_errors(kin):
    """Malformed inputs raise ValueError naming the argument."""
    with pytest.raises(ValueError, match="q must have shape"):
        kin.forward_kinematics(np.zeros(6))
    with pytest.raises(ValueError, match="n_W"):
        kin.solve_pose(np.zeros(3), np.zeros(3), Face.FOREHAND)
    with pytest.raises(ValueError, match="times"):
        trajectory_ik(kin, np.array([0.0, 0.0]), np.zeros((2, 3)), N_FORWARD_W, Face.FOREHAND)


def test_trajectory_with_a_given_first_knot_and_a_guide(kin):
    """With q_first the first knot is kept exactly (no full solve for it); each later knot
    starts from the one before (the guide's mode 0 on a constant base path), the guide's
    tolerances are met, and the spline starts at qd_start."""
    p_WS = paper_striking_points_W()["forehand"]
    q_first = kin.solve_pose(p_WS, N_FORWARD_W, Face.FOREHAND)
    times = np.linspace(0.0, 0.2, 6)
    p_WP = p_WS + np.outer(np.linspace(0, 1, 6), [-0.05, 0.02, 0.03])
    guide = GuideArrays(np.zeros(6, dtype=np.int64), np.tile(q_first, (6, 1)),
                        np.tile(q_first, (6, 1)), np.tile([1e-3, 1e-2], (6, 1)))

    qd0 = np.full(7, 0.1)
    traj = trajectory_ik(kin, times, p_WP, N_FORWARD_W, Face.FOREHAND, qd_start=qd0,
                                q_first=q_first, guide=guide,
                                refinement=KnotRefinement(limit_zone=0.3, limit_gain=0.5))
    np.testing.assert_array_equal(traj.q_knots[0], q_first)
    np.testing.assert_allclose(traj.qd(0.0), qd0, atol=1e-12)
    for k in range(1, 6):
        pos, ang = kin.residuals(traj.q_knots[k], p_WP[k], N_FORWARD_W, Face.FOREHAND)
        assert pos < 1e-3 * np.sqrt(3) and ang < 1e-2
    assert traj.full_solves == 0


def test_the_iteration_cap_reaches_the_solver(kin):
    """`ik.major_iterations` bounds the full solver: one iteration cannot solve a cold paper
    point that the default cap solves, and the pose is reported unreachable."""
    from pingpong.robot import IkOptions

    p_WS = paper_striking_points_W()["forehand"]
    kin.solve_pose(p_WS, N_FORWARD_W, Face.FOREHAND)
    capped = ArmKinematics(options=IkOptions(major_iterations=1))
    with pytest.raises(UnreachablePoseError):
        capped.solve_pose(p_WS, N_FORWARD_W, Face.FOREHAND)


# A backhand knot of a rally_fixed ball: the knot's seed, solved without the distance
# constraint, swings the arm into the torso; with it the arm keeps clear.
_TIGHT_P = np.array([-0.19977441770643628, -1.6932473772501933, 0.216841056301658])
_TIGHT_N = np.array([0.4988508601007079, 0.7240925467487879, 0.4762749238828754])
_TIGHT_SEED = np.array([-2.0175522326457025, 0.6856522951008186, 1.803401267992284,
                        -1.3199347848440635, 1.1548029294785973, 1.0653743551178518,
                        0.4219593746281106])


@pytest.mark.parametrize("lazy", [True, False])
def test_the_full_ik_keeps_the_clearance_where_it_binds(lazy: bool) -> None:
    """Where the program without the distance constraint leaves the clearance, the solution
    (lazy: solved again with the constraint; eager: always with it) keeps ``min_distance``
    and meets the pose's tolerances; its polish, which here would clash, is not taken."""
    kin = ArmKinematics(IkOptions(lazy_clearance=lazy))
    ik, q_arm = full_ik_program(kin, kin._plant_context, _TIGHT_P, _TIGHT_N, Face.BACKHAND,
                                _TIGHT_SEED, clearance=False)
    free = kin.solver.Solve(ik.prog(), _TIGHT_SEED, kin._solver_options)
    assert free.is_success() and not kin.is_clear(free.GetSolution(q_arm))
    q = kin.solve_pose(_TIGHT_P, _TIGHT_N, Face.BACKHAND, q_seed=_TIGHT_SEED,
                       q_previous=_TIGHT_SEED)
    assert kin.min_distance(q) >= kin.options.min_distance - 1e-6  # (the solver's feasibility)
    pos, ang = kin.residuals(q, _TIGHT_P, _TIGHT_N, Face.BACKHAND)
    assert pos <= kin.options.position_tolerance * np.sqrt(3) * (1 + 1e-3)  # (feasibility)
    assert ang <= kin.options.angle_tolerance * (1 + 1e-3)


def test_the_lazy_full_ik_runs_once_where_the_clearance_does_not_bind(arm_kinematics) -> None:
    """A pose in the open (a paper striking point) takes one run, without the constraint."""
    runs: list[bool] = []
    original = FullIkRuns._run

    def counted(self: FullIkRuns, clearance: bool, seed: np.ndarray) -> tuple:
        runs.append(clearance)
        return original(self, clearance, seed)

    name, point = next(iter(paper_striking_points_W().items()))
    FullIkRuns._run = counted
    try:
        q = arm_kinematics.solve_pose(point, N_FORWARD_W, PAPER_STRIKING_FACES[name])
    finally:
        FullIkRuns._run = original
    assert runs == [False]
    assert arm_kinematics.is_clear(q)
