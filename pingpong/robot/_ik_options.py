"""Options of the paddle IK and the choice of its nonlinear solver."""

from __future__ import annotations

import dataclasses

from pydrake.solvers import IpoptSolver, SnoptSolver, SolverInterface, SolverOptions

from pingpong._validation import Checked, param
from pingpong.exceptions import ScenarioError

__all__ = ["IkOptions", "select_solver", "solver_options"]


def select_solver() -> SolverInterface:
    """Return SNOPT if this pydrake build has it, else IPOPT.

    Returns:
        A solver instance; ``.solver_id().name()`` tells which.

    """
    snopt = SnoptSolver()
    if snopt.available() and snopt.enabled():
        return snopt
    ipopt = IpoptSolver()
    if ipopt.available():
        return ipopt
    raise RuntimeError("neither SNOPT nor IPOPT is available in this pydrake build")


def solver_options(solver: SolverInterface, options: IkOptions) -> SolverOptions:
    """The full solver's options from `IkOptions`.

    The iteration cap (``major_iterations``) and, for SNOPT, the optimality tolerance
    (``optimality_tolerance``), as Drake solver options.
    """
    out = SolverOptions()
    if solver.solver_id() == SnoptSolver.id():
        out.SetOption(solver.solver_id(), "Major iterations limit", int(options.major_iterations))
        if options.optimality_tolerance > 0.0:
            out.SetOption(solver.solver_id(), "Major optimality tolerance",
                          float(options.optimality_tolerance))
    else:
        out.SetOption(solver.solver_id(), "max_iter", int(options.major_iterations))
    return out


@dataclasses.dataclass
class IkOptions(Checked):
    """Tolerances and weights of the paddle IK.

    Attributes:
        position_tolerance: Half-width of the box around the blade-centre target [m].
        angle_tolerance: Largest angle between the face normal and its target [rad].
        min_distance: Smallest signed distance between the arm and the table or torso [m].
        influence_distance_offset: Drake's influence offset of the distance constraint [m].
        posture_weight: Weight of the quadratic cost to ``Q_READY`` [1/rad^2].
        continuity_weight: Weight of the quadratic cost to the previous knot [1/rad^2].
        dls_damping: Damping lambda of the damped least squares step [-].
        dls_max_iterations: Iteration cap of one refinement.
        dls_rotation_length: Length scaling rotation errors against position errors [m].
        dls_posture_gain: Fraction of the way to ``Q_READY`` moved in the null space per
            iteration [-].
        dls_polish: The refinement iterates until the residuals are this fraction of the
            tolerances (smooth knot sequences) [-].
        dls_limit_margin: A refined knot closer than this to a joint limit is re-solved by the
            full solver [rad].
        dls_clamp_iterations: A refinement that ends short of its tolerances continues this
            many iterations with the joints that sit at a limit and are pushed beyond it held
            there (the rest of the arm solves the task); 0 (the default) turns this off, and
            such a knot goes to the full solver. Changes the knots where it acts.
        major_iterations: Iteration cap of one full-solver run (SNOPT's major iterations,
            IPOPT's ``max_iter``). Over 20 rally balls every successful SNOPT run stayed
            below it, while the runs that fail (the next seed is tried, or the pose is
            unreachable) ran on for up to 0.3 s each at the solver's own cap; a cap of 100
            already stops a cold solve of a paper striking point short of its tolerance.
        optimality_tolerance: SNOPT's "Major optimality tolerance" (IPOPT keeps its own);
            0 (the default) leaves SNOPT's own (documented as 1e-6). The constraints (blade
            box, normal angle, distance) are met to the feasibility tolerance either way and
            the solution is polished by the refinement: a looser tolerance minimises only the
            posture and continuity costs less finely. It saves little and moves outcomes
            (README, "Benchmarks": `tests/benchmarks/bench_ik_tolerance.py`).
        lazy_clearance: Solve each seed without the minimum-distance constraint first, and
            with it only where that solution breaks the clearance (`pingpong.robot.
            _ik_program`); False: always with it. Either way a solution keeps
            ``min_distance``; lazy, a call took a third less time over 30 rally balls
            (`tests/benchmarks/bench_full_ik.py`), and its solutions differ within the
            tolerances.
    """

    _error = ScenarioError

    position_tolerance: float = param(2e-4, gt=0.0, le=0.01, unit="m")
    angle_tolerance: float = param(1e-3, gt=0.0, le=0.1, unit="rad")
    min_distance: float = param(0.01, ge=0.0, le=0.2, unit="m")
    influence_distance_offset: float = param(0.05, gt=0.0, le=1.0, unit="m")
    posture_weight: float = param(0.01, ge=0.0, unit="1/rad^2")
    continuity_weight: float = param(1.0, ge=0.0, unit="1/rad^2")
    dls_damping: float = param(1e-3, gt=0.0, le=1.0)
    dls_max_iterations: int = param(12, ge=1, le=1000)
    dls_rotation_length: float = param(0.1, gt=0.0, le=10.0, unit="m")
    dls_posture_gain: float = param(0.05, ge=0.0, le=1.0)
    dls_polish: float = param(0.02, gt=0.0, le=1.0)
    dls_limit_margin: float = param(0.05, ge=0.0, le=1.0, unit="rad")
    dls_clamp_iterations: int = param(0, ge=0)
    major_iterations: int = param(300, ge=1, le=100000)
    optimality_tolerance: float = param(0.0, ge=0.0, le=0.1)
    lazy_clearance: bool = param(True)


