"""Evaluate a strike method on the balls of a scenario: simulate each ball, measure, summarise.

Balls run in worker processes (``jobs > 1``); each worker learns or loads the SADMP model once.
Ball ``i`` always gets the seed ``SeedSequence([random_seed, i])`` and results are put back in
ball order, so the output does not depend on the number of workers.
"""

from __future__ import annotations

import dataclasses
import functools
import logging
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from tqdm import tqdm

import sadmp
from pingpong._interrupts import deferred_signals, interrupt_of, signal_of
from pingpong.ball import STRIKE_PLANE_KEY
from pingpong.robot import describe_robot
from pingpong.scenario import METHODS, Scenario, ScenarioError, resolve_path

from ._executor import (
    InlineExecutor,
    apply_logger_levels,
    logger_levels,
    make_executor,
    usable_cpus,
)
from ._metrics import ball_metrics, reachability, summarize
from ._records import BallLog, EvaluationInterrupted, run_fingerprint
from ._results import BallResult

if TYPE_CHECKING:
    from sadmp import StyleAdaptiveDMP

    from ._simulate import StrikeSimulation

# No tqdm monitor thread: the garbage collector it can trigger would destroy Drake objects off
# the main thread, and Drake's Meshcat aborts the process when it is destroyed on another thread.
tqdm.monitor_interval = 0

__all__ = ["EvaluatedBall", "ball_seed", "capped_jobs", "evaluate", "load_strike_model",
           "run_ball"]

_LOGGER = logging.getLogger(__name__)

# Per process: the scenario and the model (learned once by a worker's initializer) and the
# StrikeSimulation reused for every ball (see _simulation).
_WORKER: dict = {}
#: A typical rally ball (the first of the bundled subset, rounded; frame W, SI units).
_WARM_UP_BALL = {"id": "warm-up", "pos_x": -0.03, "pos_y": 1.12, "pos_z": 0.48, "vel_x": 1.1,
                 "vel_y": -5.78, "vel_z": 1.61, "w_vel_x": 57.94, "w_vel_y": -0.37,
                 "w_vel_z": 3.31}


@dataclasses.dataclass
class EvaluatedBall:
    """One evaluated ball: the simulation's result and its JSON record."""

    result: BallResult
    record: dict


def ball_seed(random_seed: int, index: int) -> int:
    """The seed of ball ``index`` (independent of the worker that runs it).

    Args:
        random_seed: The scenario's seed.
        index: Position of the ball in the evaluated list.

    Returns:
        A 32-bit seed.
    """
    return int(np.random.SeedSequence([random_seed, index]).generate_state(1)[0])


def load_strike_model(scenario: Scenario) -> StyleAdaptiveDMP:
    """The scenario's SADMP model: loaded from ``scenario.model``, else learned.

    A saved model does not hold the faces of its styles (``style_faces_``); they are derived
    again from the demonstrations and the model's PDM labels. For an arm other than the
    humanoid, the shipped (humanoid) demonstrations are replaced by the arm's own
    (`pingpong.learning.robot_demonstrations`, generated once and cached).

    Args:
        scenario: Supplies ``model``, ``demonstrations``, ``robot`` and ``random_seed``.

    Returns:
        The fitted model.
    """
    from pingpong.learning import DEMONSTRATIONS_FILE, robot_demonstrations
    from pingpong.learning import load_strike_model as load

    model = resolve_path(scenario.model) if scenario.model else None
    demos = resolve_path(scenario.demonstrations)
    if demos == DEMONSTRATIONS_FILE and not scenario.robot.is_humanoid():
        # The shipped strokes are the humanoid's: another arm strokes with its own kinematics.
        demos = robot_demonstrations(describe_robot(scenario.robot))
    try:
        return load(demos, model, seed=scenario.random_seed)
    except sadmp.ModelFileError as err:
        raise ScenarioError(f"model: {err}") from err


def run_ball(
    scenario: Scenario,
    model: StyleAdaptiveDMP,
    index: int,
    ball_id: str,
    state: dict,
    meshcat: object | None = None,
) -> EvaluatedBall:
    """Simulate one ball and measure it.

    Without Meshcat the ball runs on this process's `StrikeSimulation` (built on first use, and
    again only when the scenario or model changes), its context reset for the ball.

    Args:
        scenario: The scenario (its ``method`` is the one simulated).
        model: The fitted SADMP model.
        index: Position of the ball in the evaluated list (sets its seed).
        ball_id: The ball's id.
        state: Its initial state (rally-file record).
        meshcat: Optional Meshcat to draw into.

    Returns:
        The result and its JSON record.
    """
    from ._simulate import StrikeSimulation

    t0 = time.perf_counter()
    seed = ball_seed(scenario.random_seed, index)
    predictor = scenario.predictor
    if state.get(STRIKE_PLANE_KEY) is not None:  # this ball's own hitting plane
        predictor = dataclasses.replace(predictor, y_strike=float(state[STRIKE_PLANE_KEY]))
    ball_scenario = dataclasses.replace(scenario, predictor=predictor)
    # The process's diagram, reset for this ball; with Meshcat a diagram of its own.
    sim = (_simulation(scenario, model) if meshcat is None
           else StrikeSimulation(ball_scenario, model, meshcat))
    result = sim.run(ball_id, state, seed, predictor=predictor)
    wall = time.perf_counter() - t0
    reach = reachability(state, ball_scenario, sim.robot)
    return EvaluatedBall(result, ball_metrics(result, reach, wall))


def _init_worker(scenario: Scenario, levels: dict[str, int],
                 model: StyleAdaptiveDMP | None = None) -> None:
    """Worker initializer: the parent's log levels and model (None: load it); the diagram."""
    apply_logger_levels(levels)
    _WORKER["scenario"] = scenario
    _WORKER["model"] = model if model is not None else load_strike_model(scenario)
    _simulation(scenario, _WORKER["model"])  # one diagram per worker, reused for every ball


def _work(index: int, ball_id: str, state: dict) -> tuple[int, EvaluatedBall]:
    """Run one ball in a worker (on the worker's diagram)."""
    out = run_ball(_WORKER["scenario"], _WORKER["model"], index, ball_id, state)
    # Logs are large and not needed by metrics, summaries or plots: drop before pickling back.
    for name in ("t_log", "p_WB_log", "p_WP_log"):
        setattr(out.result, name, None)
    return index, out


def _simulation(scenario: Scenario, model: StyleAdaptiveDMP) -> StrikeSimulation:
    """This process's `StrikeSimulation` of ``scenario`` and ``model`` (built if they changed).

    The process's first diagram flies `_WARM_UP_BALL` once and drops its result: the first
    ball of a process loads the compiled kernels and warms the solvers (its plans took up to
    12 ms against 2 ms for the next ball's), as a real robot warms up before play. Every
    ball's result is the same with or without it (a ball's run starts from a reset context).
    """
    from ._simulate import StrikeSimulation

    sim = _WORKER.get("simulation")
    if sim is None or sim.model is not model or sim.scenario != scenario:
        sim = _WORKER["simulation"] = StrikeSimulation(scenario, model)
        if not _WORKER.get("warmed"):
            t0 = time.perf_counter()
            sim.run("warm-up", _WARM_UP_BALL, 0)
            _WORKER["warmed"] = True
            _LOGGER.debug("warm-up ball: %.2f s", time.perf_counter() - t0)
    return sim


def evaluate(
    scenario: Scenario,
    balls: list[tuple[str, dict]],
    method: str | None = None,
    jobs: int = 1,
    progress: bool = True,
    scenario_name: str = "",
    model: StyleAdaptiveDMP | None = None,
    meshcat: object | None = None,
    after_ball: Callable[[int, EvaluatedBall], None] | None = None,
    log_path: str | Path | None = None,
    resume: bool = False,
    executor: str = "local",
) -> tuple[dict, list[EvaluatedBall]]:
    """Simulate every ball with one strike method and summarise (contract 3).

    The model is learned or loaded here first, so a bad model file fails before any ball runs.
    With ``log_path`` each ball's record is appended to that JSON-lines file as it finishes
    (``pingpong.evaluation.BallLog``); ``resume`` skips the balls it already holds, and the
    result is the same as an uninterrupted run's, wall-clock fields aside.

    Args:
        scenario: The scenario.
        balls: ``(id, state)`` pairs (see ``pingpong.ball.balls_for``).
        method: Strike method replacing ``scenario.method`` (None: keep it).
        jobs: Worker processes (1: run in this process); more than the usable CPUs are capped,
            with a warning. The summary records ``jobs`` (used) and ``jobs_requested``.
        progress: Show a tqdm progress bar on stderr.
        scenario_name: Name written into the summary.
        model: A fitted model to use in this process (``jobs == 1``); None: learned/loaded.
        meshcat: A Meshcat to draw every ball into (forces ``jobs == 1``).
        after_ball: Called in this process after each ball with its index and result (e.g. to
            save that ball's Meshcat recording); forces ``jobs == 1``.
        log_path: The per-ball JSON-lines log (None: none).
        resume: Continue the run recorded in ``log_path``.
        executor: Kind of worker pool for ``jobs > 1`` (``pingpong.evaluation.EXECUTORS``).

    Returns:
        (summary dict, per-ball results in ball order).

    Raises:
        ScenarioError: Unknown method, jobs < 1, no balls, a model that does not load, or a
            log of another run to resume.
        EvaluationInterrupted: Ctrl-C (KeyboardInterrupt) or SIGTERM (``Terminated``, see
            ``pingpong._outputs.interrupts``); it carries the summary of the finished balls
            and the signal. Every worker has been stopped.
    """
    scenario = _with_method(scenario, method)
    # Local processes are capped at this machine's CPUs; Ray caps its actors at the cluster's.
    used = capped_jobs(jobs, cap=executor != "ray")
    if not balls:
        raise ScenarioError("balls: no balls to evaluate, got 0")
    t0 = time.perf_counter()
    info = {"scenario_name": scenario_name, "method": scenario.method,
            "seed": scenario.random_seed, "jobs": used, "jobs_requested": jobs, "n": len(balls),
            "robot": describe_robot(scenario.robot),
            "strike_point": scenario.predictor.strike_point}
    model = model if model is not None else load_strike_model(scenario)
    log = None if log_path is None else BallLog(log_path, {
        "scenario": scenario_name, "method": scenario.method, "seed": scenario.random_seed,
        "fingerprint": run_fingerprint(scenario, balls)}, resume)
    done = {i: EvaluatedBall(result, record)
            for i, (record, result) in (log.results() if log else {}).items()}
    todo = [(i, ball_id, state) for i, (ball_id, state) in enumerate(balls) if i not in done]
    inline = used == 1 or len(todo) <= 1 or meshcat is not None or after_ball is not None
    runner = (InlineExecutor(functools.partial(_run_here, scenario, model, meshcat)) if inline
              else make_executor(executor, used, _init_worker,
                                 (scenario, logger_levels(), model), _work))
    bar = tqdm(total=len(balls), initial=len(done), desc=f"{scenario.method} balls",
               unit="ball", disable=not progress)
    try:
        with runner, bar:
            for i, evaluated in runner.run(todo):
                with deferred_signals():  # logged and counted as one step
                    if log is not None:
                        log.append(i, evaluated.record, evaluated.result)
                    done[i] = evaluated
                if after_ball is not None:
                    after_ball(i, evaluated)
                bar.update()
    except (KeyboardInterrupt, SystemError) as err:  # Ctrl-C, or SIGTERM (Terminated)
        stop = interrupt_of(err)
        if stop is None:
            raise
        finished = [done[i] for i in sorted(done)]
        raise EvaluationInterrupted(_summary(finished, info, t0, True), finished,
                                    signal_of(stop)) from None
    finally:
        if log is not None:
            log.close()
    finished = [done[i] for i in sorted(done)]
    summary = _summary(finished, info, t0, False)
    _LOGGER.info("evaluated %d balls in %.1f s", len(finished), summary["wall_time_s"])
    return summary, finished


def _with_method(scenario: Scenario, method: str | None) -> Scenario:
    """The scenario with ``method`` (checked) replacing its own; unchanged for None."""
    if method is None:
        return scenario
    if method not in METHODS:
        raise ScenarioError(f"method: must be one of {', '.join(METHODS)}, got {method!r}")
    return dataclasses.replace(scenario, method=method)


def capped_jobs(jobs: int, cap: bool = True) -> int:
    """``jobs`` (>= 1) capped at the usable CPUs (if ``cap``), with a warning when capped."""
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ScenarioError(f"jobs: must be an integer >= 1, got {jobs!r}")
    if not cap:
        return jobs
    cpus = usable_cpus()
    if jobs > cpus:
        _LOGGER.warning("--jobs %d is more than the %d usable CPUs: running %d worker "
                        "processes", jobs, cpus, cpus)
    return min(jobs, cpus)


def _run_here(scenario: Scenario, model: StyleAdaptiveDMP, meshcat: object | None,
              index: int, ball_id: str, state: dict) -> tuple[int, EvaluatedBall]:
    """Run one ball in this process."""
    return index, run_ball(scenario, model, index, ball_id, state, meshcat)


def _summary(done: list[EvaluatedBall], info: dict, t0: float, interrupted: bool) -> dict:
    """The summary of the finished balls, with what ran and whether it was interrupted."""
    summary = summarize([e.record for e in done], [e.result for e in done],
                        scenario_name=info["scenario_name"], method=info["method"],
                        seed=info["seed"], jobs=info["jobs"],
                        wall_time_s=time.perf_counter() - t0, robot=info["robot"],
                        strike_point=info["strike_point"])
    summary.update(jobs_requested=info["jobs_requested"], balls_requested=info["n"],
                   interrupted=interrupted)
    return summary
