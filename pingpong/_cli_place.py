"""``pingpong place``: the robot's base pose and paddle mount that cover the most rally balls."""

from __future__ import annotations

import argparse
from pathlib import Path

from pingpong._cli_common import add_scenario_args, integer
from pingpong._names import SCENARIO_FILE
from pingpong._resources import data_path
from pingpong.exceptions import ScenarioError

__all__ = ["DEFAULT_BALLS", "add_place_parser", "cmd_place"]

#: The bundled rally balls (scenarios/data/README.md).
DEFAULT_BALLS = data_path("scenarios", "data", "rallies_subset.json")


def add_place_parser(sub: argparse._SubParsersAction) -> None:
    """The ``place`` subcommand and its arguments, on the ``pingpong`` parser's subparsers."""
    pp = sub.add_parser("place", help="search the robot's base pose and paddle mount",
                        description="Search robot.X_WB and robot.X_FH of the scenario's robot "
                                    "that cover the most rally balls (--count of --balls, "
                                    "default the first 100 bundled ones) within the joint, "
                                    "velocity and torque limits, and print the robot: section "
                                    "to paste, with the coverage reached (seeded).")
    add_scenario_args(pp, None, "rally balls searched over (default 100)", method=False)
    pp.add_argument("--balls", type=Path, metavar="STATES.json",
                    help=f"ball states (default: the bundled {DEFAULT_BALLS.name})")
    pp.add_argument("--seed", type=integer(0, 2**32 - 1), default=0,
                    help="seed of the reach map's joint samples (default 0)")
    pp.add_argument("--samples", type=integer(100), default=20000, metavar="N",
                    help="joint samples of the reach map (default 20000)")
    pp.add_argument("--no-stroke-check", action="store_true",
                    help="print the best placement of the coverage proxy without checking "
                         "that the arm's designed strokes are feasible there (by default "
                         "the best placements are checked in turn, about 30 s each)")


def cmd_place(args: argparse.Namespace) -> int:
    """``pingpong place``: print the placement found.

    The scenario is read as ``resolve_scenario`` reads it (a YAML file, or a name in
    --scenario-file), but its robot is not derived: its placement may reach nothing yet.

    Args:
        args: The parsed command line.
    """
    from pingpong.evaluation import balls_for
    from pingpong.learning import strokes_refusal
    from pingpong.robot import place_robot
    from pingpong.scenario import load_scenario, scenario_names

    file, name = Path(args.scenario_file or SCENARIO_FILE), args.scenario_name
    if args.scenario.endswith((".yaml", ".yml")) or Path(args.scenario).is_file():
        file = Path(args.scenario)
    else:
        name = name or args.scenario
    for path, option in ((file, "SCENARIO"), (args.balls, "--balls")):
        if path is not None and not Path(path).is_file():
            raise ScenarioError(f"{option}: file not found, got {str(path)!r}")
    scenario = load_scenario(name or scenario_names(file)[0], file, describe=False)
    balls = Path(args.balls).absolute() if args.balls else DEFAULT_BALLS
    states = [s for _, s in balls_for(scenario, override_file=balls, count=args.count or 100)]
    placement = place_robot(scenario.robot, states, scenario.ball, seed=args.seed,
                            n_samples=args.samples,
                            accept=None if args.no_stroke_check else strokes_refusal)
    print(f"# covers {placement.covered} of {placement.legal} legal balls "
          f"({100 * placement.coverage:.0f} %) of {placement.balls} in {balls.name}")
    print(placement.yaml(), end="")
    return 0
