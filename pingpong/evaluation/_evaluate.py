"""Evaluate a strike method on the balls of a scenario: simulate each ball, measure, summarise.

Balls run in worker processes (``jobs > 1``); each worker learns or loads the SADMP model once.
Ball ``i`` always gets the seed ``SeedSequence([random_seed, i])`` and results are put back in
ball order, so the output does not depend on the number of workers.
"""

from __future__ import annotations

import dataclasses
import logging
import multiprocessing
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import TYPE_CHECKING

import numpy as np
from tqdm import tqdm

import sadmp
from pingpong.ball import STRIKE_PLANE_KEY
from pingpong.scenario import METHODS, Scenario, ScenarioError, resolve_path

from ._metrics import ball_metrics, reachability, summarize
from ._results import BallResult

if TYPE_CHECKING:
    from sadmp import StyleAdaptiveDMP

__all__ = ["EvaluatedBall", "ball_seed", "evaluate", "load_strike_model", "run_ball"]

_LOGGER = logging.getLogger(__name__)

# Per worker process: the scenario and the model (learned once by the initializer).
_WORKER: dict = {}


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
    again from the demonstrations and the model's PDM labels.

    Args:
        scenario: Supplies ``model``, ``demonstrations`` and ``random_seed``.

    Returns:
        The fitted model.
    """
    from pingpong.learning import load_strike_model as load

    model = resolve_path(scenario.model) if scenario.model else None
    try:
        return load(resolve_path(scenario.demonstrations), model, seed=scenario.random_seed)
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
    from ._simulate import simulate_ball

    if state.get(STRIKE_PLANE_KEY) is not None:  # this ball's own hitting plane
        scenario = dataclasses.replace(scenario, predictor=dataclasses.replace(
            scenario.predictor, y_strike=float(state[STRIKE_PLANE_KEY])))
    t0 = time.perf_counter()
    result = simulate_ball(scenario, state, model, ball_id=ball_id,
                           ball_seed=ball_seed(scenario.random_seed, index), meshcat=meshcat)
    wall = time.perf_counter() - t0
    reach = reachability(state, scenario)
    return EvaluatedBall(result, ball_metrics(result, reach, wall))


def _logger_levels() -> dict[str, int]:
    """Levels set on the ``pingpong`` loggers of this process (handed to workers)."""
    names = ["pingpong"] + [n for n in logging.root.manager.loggerDict if n.startswith("pingpong.")]
    return {n: logging.getLogger(n).level for n in names if logging.getLogger(n).level}


def _init_worker(scenario: Scenario, levels: dict[str, int]) -> None:
    """Worker initializer: the parent's log levels; keep the scenario, learn/load the model."""
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    for name, level in levels.items():
        logging.getLogger(name).setLevel(level)
    _WORKER["scenario"] = scenario
    _WORKER["model"] = load_strike_model(scenario)


def _work(index: int, ball_id: str, state: dict) -> tuple[int, EvaluatedBall]:
    """Run one ball in a worker."""
    out = run_ball(_WORKER["scenario"], _WORKER["model"], index, ball_id, state)
    # Logs are large and not needed by metrics, summaries or plots: drop before pickling back.
    for name in ("t_log", "p_WB_log", "p_WP_log"):
        setattr(out.result, name, None)
    return index, out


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
) -> tuple[dict, list[EvaluatedBall]]:
    """Simulate every ball with one strike method and summarise (contract 3).

    Args:
        scenario: The scenario.
        balls: ``(id, state)`` pairs (see ``pingpong.ball.balls_for``).
        method: Strike method replacing ``scenario.method`` (None: keep it).
        jobs: Worker processes (1: run in this process).
        progress: Show a tqdm progress bar on stderr.
        scenario_name: Name written into the summary.
        model: A fitted model to use in this process (``jobs == 1``); None: learned/loaded.
        meshcat: A Meshcat to draw every ball into (forces ``jobs == 1``).
        after_ball: Called in this process after each ball with its index and result (e.g. to
            save that ball's Meshcat recording); forces ``jobs == 1``.

    Returns:
        (summary dict, per-ball results in ball order).

    Raises:
        ScenarioError: Unknown method or jobs < 1.
    """
    if method is not None:
        if method not in METHODS:
            raise ScenarioError(f"method: {method!r} is not one of {METHODS}")
        scenario = dataclasses.replace(scenario, method=method)
    if jobs < 1:
        raise ScenarioError(f"jobs: must be >= 1, got {jobs}")
    t0 = time.perf_counter()
    out: list[EvaluatedBall | None] = [None] * len(balls)
    bar = tqdm(total=len(balls), desc=f"{scenario.method} balls", unit="ball",
               disable=not progress)
    with bar:
        if jobs == 1 or len(balls) <= 1 or meshcat is not None or after_ball is not None:
            model = model if model is not None else load_strike_model(scenario)
            for i, (ball_id, state) in enumerate(balls):
                out[i] = run_ball(scenario, model, i, ball_id, state, meshcat)
                if after_ball is not None:
                    after_ball(i, out[i])
                bar.update()
        else:
            context = multiprocessing.get_context("spawn")
            with ProcessPoolExecutor(max_workers=min(jobs, len(balls)), mp_context=context,
                                     initializer=_init_worker,
                                     initargs=(scenario, _logger_levels())) as pool:
                futures = [pool.submit(_work, i, ball_id, state)
                           for i, (ball_id, state) in enumerate(balls)]
                for future in as_completed(futures):
                    i, evaluated = future.result()
                    out[i] = evaluated
                    bar.update()
    done = [e for e in out if e is not None]
    summary = summarize([e.record for e in done], [e.result for e in done],
                        scenario_name=scenario_name, method=scenario.method,
                        seed=scenario.random_seed, jobs=jobs,
                        wall_time_s=time.perf_counter() - t0)
    _LOGGER.info("evaluated %d balls in %.1f s", len(done), summary["wall_time_s"])
    return summary, done
