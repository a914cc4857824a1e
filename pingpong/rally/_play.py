"""Play the rallies of a set of serves, in this process or on a pool of workers.

Each worker builds its `RallySimulation` once and resets it per rally; rally ``index`` is
seeded by ``pingpong.evaluation.ball_seed(random_seed, index)``, so a rally's outcome does not
depend on the worker or the order (`play` with ``jobs=1`` and ``jobs=2`` give the same
records, wall-clock fields aside). With a log, each finished rally's record is streamed to it
(``pingpong._interrupts.JsonLinesLog``); resuming skips the rallies it holds, so an interrupted
and resumed run gives the records of an uninterrupted one.
"""

from __future__ import annotations

import dataclasses
import logging
import time

from tqdm import tqdm

import pingpong._interrupts as interrupts
from pingpong.evaluation import (
    InlineExecutor,
    apply_logger_levels,
    ball_seed,
    capped_jobs,
    load_strike_model,
    logger_levels,
    make_executor,
    run_fingerprint,
)
from pingpong.exceptions import ScenarioError
from pingpong.scenario import Scenario
from sadmp import StyleAdaptiveDMP

from ._results import RallyResult, rally_record, rally_summary
from ._simulation import RallySimulation, opponent_scenario

__all__ = ["load_rally_models", "play"]

_LOG = logging.getLogger(__name__)
_WORKER: dict[str, object] = {}


def load_rally_models(scenario: Scenario) -> tuple[StyleAdaptiveDMP, StyleAdaptiveDMP]:
    """The near and the far robot's strike models (one model when they are the same robot)."""
    near = load_strike_model(scenario)
    far_scenario = opponent_scenario(scenario)
    far = near if far_scenario.robot == scenario.robot else load_strike_model(far_scenario)
    return near, far


def _init_worker(scenario: Scenario, models: tuple[StyleAdaptiveDMP, StyleAdaptiveDMP],
                 levels: dict[str, int]) -> None:
    """Worker initializer: log levels, then the worker's diagram."""
    apply_logger_levels(levels)
    _WORKER["simulation"] = RallySimulation(scenario, models)


def _run(sim: RallySimulation, index: int, rally_id: str, serve: dict) -> RallyResult:
    """Rally ``index`` of the serves, seeded by its index."""
    return sim.run(rally_id, serve, ball_seed(sim.scenario.random_seed, index))


def _work(index: int, rally_id: str, serve: dict) -> tuple[int, dict]:
    """One rally on the worker's diagram; its JSON record."""
    sim: RallySimulation = _WORKER["simulation"]  # type: ignore[assignment]
    return index, rally_record(_run(sim, index, rally_id, serve))


def play(scenario: Scenario, serves: list[tuple[str, dict]], *, max_hits: int | None = None,
         method: str | None = None, jobs: int = 1, executor: str = "local",
         progress: bool = True, meshcat: object | None = None,
         after_rally: object | None = None, log_path: str | None = None,
         resume: bool = False) -> tuple[dict, list[dict]]:
    """Play one rally per serve and summarise them (contract 7).

    Args:
        scenario: The scenario (the near robot's; the far one by ``rally``).
        serves: ``(id, state)`` pairs, each state a rally-file record coming to the near robot.
        max_hits: Replaces ``rally.max_hits`` (None: keep it).
        method: Strike method of both robots, replacing ``scenario.method`` (None: keep it).
        jobs: Workers (1: this process); local processes above the usable CPUs are capped.
        executor: ``local`` or ``ray`` (``pingpong.evaluation.EXECUTORS``) for ``jobs > 1``.
        progress: Show a progress bar (rallies) on stderr.
        meshcat: A Meshcat to record every rally into (forces one job).
        after_rally: Called as ``after_rally(index, result)`` in this process after each rally
            (e.g. to save its recording); forces one job.
        log_path: The JSON-lines log each finished rally is streamed to (None: none).
        resume: Continue the run recorded in ``log_path`` (it must be of the same run).

    Returns:
        (summary, per-rally records in serve order).

    Raises:
        ScenarioError: No serves, jobs < 1, a bad max_hits or method.
        pingpong._interrupts.Interrupted: Ctrl-C or SIGTERM; its ``partial`` is ``{"summary":
            ..., "rallies": [...]}`` of the finished rallies (``"interrupted": true``).
    """
    if not serves:
        raise ScenarioError("serves: no serve to play, got 0")
    if method is not None:
        scenario = dataclasses.replace(scenario, method=method)
    if max_hits is not None:
        scenario = dataclasses.replace(scenario, rally=dataclasses.replace(
            scenario.rally, max_hits=max_hits))
    scenario.validate()
    used = capped_jobs(jobs, cap=executor != "ray")
    t0 = time.perf_counter()
    models = load_rally_models(scenario)
    log = None if log_path is None else interrupts.JsonLinesLog(log_path, {
        "format": "pingpong-rally-log", "method": scenario.method, "seed": scenario.random_seed,
        "fingerprint": run_fingerprint(scenario, serves)}, resume, "--json")
    records = {int(i): line["record"] for i, line in (log.previous if log else {}).items()}
    tasks = [(i, str(rally_id), serve) for i, (rally_id, serve) in enumerate(serves)
             if i not in records]
    inline = used == 1 or len(tasks) == 1 or meshcat is not None or after_rally is not None
    if inline:
        sim = RallySimulation(scenario, models, meshcat)  # type: ignore[arg-type]

        def here(i: int, rally_id: str, serve: dict) -> tuple[int, dict]:
            result = _run(sim, i, rally_id, serve)
            if after_rally is not None:
                after_rally(i, result)  # type: ignore[operator]
            return i, rally_record(result)

        runner = InlineExecutor(here)
    else:
        runner = make_executor(executor, used, _init_worker, (scenario, models, logger_levels()),
                               _work)
    try:
        _run_all(runner, tasks, records, log, progress, f"{scenario.method} rallies", len(serves))
    except (KeyboardInterrupt, SystemError) as err:  # Ctrl-C, or SIGTERM (Terminated)
        stop = interrupts.interrupt_of(err)
        if stop is None:
            raise
        ordered = [records[i] for i in sorted(records)]
        summary = _summary(ordered, scenario, used, t0, len(serves), True)
        raise interrupts.Interrupted(f"interrupted after {len(ordered)} of {len(serves)} rallies",
                                  {"summary": summary, "rallies": ordered},
                                  interrupts.signal_of(stop)) from None
    finally:
        if log is not None:
            log.close()
    ordered = [records[i] for i in sorted(records)]
    summary = _summary(ordered, scenario, used, t0, len(serves), False)
    _LOG.info("played %d rallies in %.1f s", len(ordered), summary["wall_time_total_s"])
    return summary, ordered


def _run_all(runner: object, tasks: list[tuple], records: dict[int, dict],
             log: interrupts.JsonLinesLog | None, progress: bool, desc: str, total: int) -> None:
    """Run the tasks; each finished rally into ``records`` and the log (flushed at once)."""
    with runner, tqdm(total=total, initial=len(records), desc=desc, unit="rally",
                      disable=not progress) as bar:
        for i, record in runner.run(tasks):
            with interrupts.deferred_signals():  # logged and counted as one step
                if log is not None:
                    log.write({"index": i, "record": record})
                records[i] = record
            bar.set_postfix(returns=record["hits"])
            bar.update()


def _summary(ordered: list[dict], scenario: Scenario, jobs: int, t0: float, requested: int,
             interrupted: bool) -> dict:
    """The summary of the finished rallies, with what ran and whether it was interrupted."""
    summary = rally_summary(ordered)
    summary.update(method=scenario.method, seed=scenario.random_seed, jobs=jobs,
                   max_hits=scenario.rally.max_hits, rallies_requested=requested,
                   interrupted=interrupted,
                   wall_time_total_s=round(time.perf_counter() - t0, 3))
    return summary
