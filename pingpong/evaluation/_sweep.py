"""A parameter sweep: methods x scenario overrides, every ball of every cell in ONE worker pool.

A cell is one method with one value per overridden field (``camera.sigma=0.004``); the grid
is every method with every combination of the values. All the cells' balls are tasks of one
executor (``local`` processes or ``ray`` actors), ordered cell by cell so that a worker
rebuilds its simulation only when it moves on to the next cell. Ball ``i`` of a cell gets the
seed it gets in a plain ``pingpong evaluate`` of that cell (``ball_seed(random_seed, i)``) and
the cell's strike model is the one that evaluation would load, so each cell's JSON equals that
evaluation's, wall-clock fields and ``jobs`` aside. A cell's ``wall_time_s`` is the time from
the start of the sweep until its last ball finished.
"""

from __future__ import annotations

import dataclasses
import itertools
import logging
import re
import time
import typing
from collections.abc import Sequence
from typing import TYPE_CHECKING

from tqdm import tqdm

from pingpong._interrupts import (
    Interrupted,
    JsonLinesLog,
    deferred_signals,
    interrupt_of,
    signal_of,
)
from pingpong._validation import renamed
from pingpong.exceptions import PingpongError
from pingpong.robot import describe_robot
from pingpong.scenario import METHODS, Scenario, ScenarioError

from ._balls import balls_for
from ._evaluate import EvaluatedBall, capped_jobs, load_strike_model, run_ball
from ._executor import (
    InlineExecutor,
    apply_logger_levels,
    logger_levels,
    make_executor,
)
from ._metrics import summarize
from ._records import ball_line_of, result_from_line, run_fingerprint

if TYPE_CHECKING:
    from sadmp import StyleAdaptiveDMP

__all__ = ["SweepCell", "apply_override", "parse_overrides", "run_sweep", "sweep_cells"]

_LOGGER = logging.getLogger(__name__)
#: Per process: the cells' scenarios, the index of each cell's model, the models.
_SWEEP: dict = {}
_INDEXED = re.compile(r"^(\w+)\[(\d+)\]$")  # a list component: landing_target[1]


@dataclasses.dataclass
class SweepCell:
    """One cell of the grid.

    Attributes:
        method: Its strike method.
        overrides: Dotted field path -> value, in the order given.
        scenario: The scenario with the method and the overrides applied (validated).
        balls: Its ``(id, state)`` pairs.
    """

    method: str
    overrides: dict[str, object]
    scenario: Scenario
    balls: list[tuple[str, dict]]

    @property
    def label(self) -> str:
        """``camera.sigma=0.004 camera.latency=0`` (``-`` without overrides)."""
        return " ".join(f"{k}={v}" for k, v in self.overrides.items()) or "-"

    @property
    def file_name(self) -> str:
        """The cell's JSON file name: ``<method>[__<path>=<value>...].json``."""
        parts = [self.method, *(f"{k}={v}" for k, v in self.overrides.items())]
        return re.sub(r"[^\w.=+-]", "_", "__".join(parts)) + ".json"


def _field_type(obj: object, name: str, path: str) -> object:
    """The annotated type of field ``name`` of dataclass ``obj``; ScenarioError if unknown."""
    if not dataclasses.is_dataclass(obj):
        raise ScenarioError(f"{path}: unknown field ({path.rsplit('.', 1)[0]} has no fields)")
    hints = typing.get_type_hints(type(obj))
    known = [f.name for f in dataclasses.fields(obj)]
    if name not in known:
        where = path.rsplit(".", 1)[0] if "." in path else "scenario"
        raise ScenarioError(f"{path}: unknown field (fields of {where}: {', '.join(known)})")
    return hints[name]


def _parse_value(kind: object, text: str, path: str) -> object:
    """``text`` as a value of type ``kind`` (number, integer, boolean, string)."""
    try:
        if kind is bool:
            if text.lower() not in ("true", "false"):
                raise ValueError
            return text.lower() == "true"
        if kind is int:
            return int(text)
        if kind is float:
            return float(text)
        if kind is str:
            return text
    except ValueError:
        want = {bool: "true or false", int: "an integer", float: "a number"}[kind]
        raise ScenarioError(f"{path}: expected {want}, got {text!r}") from None
    raise ScenarioError(f"{path}: cannot be swept (a {getattr(kind, '__name__', kind)}; give "
                        "a number, integer, boolean or string field, or one component of a "
                        f"list as {path}[i]), got {text!r}")


def _with_value(obj: object, names: list[str], text: str, path: str) -> object:
    """A copy of dataclass ``obj`` with the field at ``names`` set from ``text``."""
    name, index = names[0], None
    if match := _INDEXED.match(name):
        name, index = match[1], int(match[2])
    kind = _field_type(obj, name, path)
    value = getattr(obj, name)
    where = ".".join(path.split(".")[:-len(names)])  # the path of obj
    if len(names) > 1:
        return _replaced(obj, where, name, _with_value(value, names[1:], text, path))
    if index is None:
        return _replaced(obj, where, name, _parse_value(kind, text, path))
    if not isinstance(value, list) or typing.get_origin(kind) is not list:
        raise ScenarioError(f"{path}: {name} is not a list, got {text!r}")
    if index >= len(value):
        raise ScenarioError(f"{path}: index {index} is out of range ({name} has {len(value)} "
                            f"components), got {text!r}")
    items = list(value)
    items[index] = _parse_value(float, text, path)
    return _replaced(obj, where, name, items)


def _replaced(obj: object, where: str, name: str, value: object) -> object:
    """A copy of ``obj`` (at path ``where``) with field ``name`` set, checked as it is made."""
    try:
        return dataclasses.replace(obj, **{name: value})
    except (ValueError, TypeError) as err:
        raise ScenarioError(renamed(err, type(obj), where)) from err


def apply_override(scenario: Scenario, path: str, text: str) -> Scenario:
    """``scenario`` with the field at dotted ``path`` set from ``text``, not validated."""
    return _with_value(scenario, path.split("."), text.strip(), path)


def parse_overrides(specs: Sequence[str], scenario: Scenario) -> dict[str, list[str]]:
    """``["camera.sigma=0.001,0.004", ...]`` -> ``{"camera.sigma": ["0.001", "0.004"]}``.

    Every value is applied to ``scenario`` alone and validated, so a bad path or value fails
    here, before anything runs.

    Raises:
        ScenarioError: Not ``KEY=V1,V2``, a repeated key, ``method`` (use the methods), an
            unknown field, or a value of the wrong type or out of its range (naming the field).
    """
    out: dict[str, list[str]] = {}
    for spec in specs:
        key, sep, values = spec.partition("=")
        key = key.strip()
        items = [v.strip() for v in values.split(",")]
        if not sep or not key or not all(items):
            raise ScenarioError(f"--set: expected FIELD=V1,V2,... (a dotted scenario field "
                                f"such as camera.sigma), got {spec!r}")
        if key in out:
            raise ScenarioError(f"--set: {key} is given twice, got {spec!r}")
        if key == "method":
            raise ScenarioError(f"--set: method: sweep the methods with --methods, got {spec!r}")
        for text in items:
            apply_override(scenario, key, text).validate()
        out[key] = items
    return out


def sweep_cells(scenario: Scenario, methods: Sequence[str], overrides: dict[str, list[str]],
                count: int | None = None) -> list[SweepCell]:
    """The grid: every method with every combination of the override values.

    Args:
        scenario: The base scenario.
        methods: Strike methods (each one of ``METHODS``).
        overrides: Dotted field path -> values (from :func:`parse_overrides`).
        count: Balls per cell (None: the scenario's ``balls.count``).

    Returns:
        The cells, method by method, the last override changing fastest.

    Raises:
        ScenarioError: An unknown or repeated method, an invalid combination, or a cell
            without balls.
    """
    for method in methods:
        if method not in METHODS:
            raise ScenarioError(f"--methods: must be some of {', '.join(METHODS)}, "
                                f"got {method!r}")
    if not methods or len(set(methods)) < len(methods):
        raise ScenarioError(f"--methods: give each method once, got {','.join(methods)!r}")
    cells = []
    for method, values in itertools.product(methods, itertools.product(*overrides.values())):
        cell = dataclasses.replace(scenario, method=method)
        for key, text in zip(overrides, values, strict=True):
            cell = apply_override(cell, key, text)
        balls = balls_for(cell.validate(), count=count)
        if not balls:
            raise ScenarioError(f"balls: the scenario gives no ball for {method} "
                                f"{' '.join(values)}, got 0")
        cells.append(SweepCell(method, dict(zip(overrides, values, strict=True)), cell, balls))
    return cells


def _model_key(scenario: Scenario) -> tuple:
    """What decides a scenario's strike model (see ``load_strike_model``)."""
    return scenario.demonstrations, scenario.model, scenario.random_seed


def _init_sweep_worker(scenarios: list[Scenario], model_of: list[int],
                       models: list[StyleAdaptiveDMP], levels: dict[str, int]) -> None:
    """Worker initializer: the parent's log levels, the cells and their (parent's) models."""
    apply_logger_levels(levels)
    _SWEEP.update(scenarios=scenarios, model_of=model_of, models=models)


def _sweep_work(cell: int, index: int, ball_id: str,
                state: dict) -> tuple[int, int, EvaluatedBall]:
    """Run ball ``index`` of ``cell`` on this worker's simulation (rebuilt on a new cell)."""
    model = _SWEEP["models"][_SWEEP["model_of"][cell]]
    out = run_ball(_SWEEP["scenarios"][cell], model, index, ball_id, state)
    for name in ("t_log", "p_WB_log", "p_WP_log"):  # large, not needed: not sent back
        setattr(out.result, name, None)
    return cell, index, out


def _executor(cells: list[SweepCell], jobs: int, executor: str, options: dict) -> object:
    """The one pool of the sweep (this process for one job), its workers given every cell."""
    keys = list(dict.fromkeys(_model_key(c.scenario) for c in cells))
    models = [load_strike_model(next(c.scenario for c in cells if _model_key(c.scenario) == k))
              for k in keys]  # loaded once here: a bad model file fails before any ball runs
    initargs = ([c.scenario for c in cells], [keys.index(_model_key(c.scenario)) for c in cells],
                models, logger_levels())
    if jobs == 1:
        return InlineExecutor(_sweep_work, _init_sweep_worker, initargs)
    return make_executor(executor, jobs, _init_sweep_worker, initargs, _sweep_work, **options)


def run_sweep(cells: list[SweepCell], jobs: int = 1, executor: str = "local",
              scenario_name: str = "", progress: bool = True, log_path: str | None = None,
              resume: bool = False, **options: object) -> list[dict]:
    """Evaluate every cell's balls in one pool; the JSON of each cell (as ``evaluate --json``).

    With ``log_path`` every finished ball is streamed to that JSON-lines log as
    ``{"ball": [cell, index], "record": ..., "planning_latency_s": ...}``; ``resume`` skips the
    balls it holds, and gives the cells of an uninterrupted sweep, wall-clock fields aside.

    Args:
        cells: The grid (:func:`sweep_cells`).
        jobs: Workers of the pool (1: this process); local processes are capped at the
            usable CPUs, Ray actors at the cluster's CPUs.
        executor: ``local`` or ``ray`` (``pingpong.evaluation.EXECUTORS``).
        scenario_name: Name written into every summary.
        progress: A tqdm progress bar over all the balls on stderr.
        log_path: The log of finished balls (None: none).
        resume: Continue the sweep recorded in ``log_path`` (it must be of the same grid).
        **options: Options of the executor (``ray``: ``address``).

    Returns:
        Per cell, ``{"summary": ..., "balls": [...], "sweep": {"method", "overrides"}}``.

    Raises:
        PingpongError: Bad jobs or executor, a model that does not load; a task's error.
        pingpong._interrupts.Interrupted: Ctrl-C or SIGTERM; its ``partial`` is the list of
            every cell's JSON with the finished balls (``"interrupted": true``).
    """
    used = capped_jobs(jobs, cap=executor == "local")
    t0 = time.perf_counter()
    log = None if log_path is None else JsonLinesLog(log_path, {
        "format": "pingpong-sweep-log", "cells": [c.file_name for c in cells],
        "fingerprints": [run_fingerprint(c.scenario, c.balls) for c in cells]}, resume,
        "--out", key="ball")
    done: list[dict[int, EvaluatedBall]] = [{} for _ in cells]
    for (c, i), line in (log.previous if log else {}).items():
        done[c][i] = EvaluatedBall(result_from_line(line), line["record"])
    walls = [0.0] * len(cells)
    tasks = [(c, i, ball_id, state) for c, cell in enumerate(cells)
             for i, (ball_id, state) in enumerate(cell.balls) if i not in done[c]]
    runner = _executor(cells, used, executor, options)
    bar = tqdm(total=sum(len(c.balls) for c in cells), initial=sum(map(len, done)),
               desc="sweep balls", unit="ball", disable=not progress)
    try:
        with runner, bar:
            for c, i, evaluated in runner.run(tasks):
                with deferred_signals():  # logged and counted as one step
                    if log is not None:
                        log.write({"ball": [c, i],
                                   **ball_line_of(evaluated.record, evaluated.result)})
                    done[c][i] = evaluated
                walls[c] = time.perf_counter() - t0
                bar.update()
    except (KeyboardInterrupt, SystemError) as err:  # Ctrl-C, or SIGTERM (Terminated)
        stop = interrupt_of(err)
        if stop is None:
            raise
        partial = _cell_results(cells, done, walls, used, jobs, scenario_name, True)
        raise Interrupted(f"interrupted after {sum(map(len, done))} of "
                          f"{sum(len(c.balls) for c in cells)} balls", partial,
                          signal_of(stop)) from None
    finally:
        if log is not None:
            log.close()
    _LOGGER.info("swept %d cells (%d balls) in %.1f s", len(cells), len(tasks),
                 time.perf_counter() - t0)
    return _cell_results(cells, done, walls, used, jobs, scenario_name, False)


def _cell_results(cells: list[SweepCell], done: list[dict[int, EvaluatedBall]],
                  walls: list[float], used: int, jobs: int, scenario_name: str,
                  interrupted: bool) -> list[dict]:
    """Every cell's JSON from its finished balls (all of them unless ``interrupted``)."""
    out = []
    for cell, balls, wall in zip(cells, done, walls, strict=True):
        finished = [balls[i] for i in sorted(balls)]
        if not interrupted and len(finished) != len(cell.balls):
            raise PingpongError(f"sweep: {cell.file_name} has {len(finished)} of "
                                f"{len(cell.balls)} balls")
        summary = summarize([e.record for e in finished], [e.result for e in finished],
                            scenario_name=scenario_name, method=cell.method,
                            seed=cell.scenario.random_seed, jobs=used, wall_time_s=wall,
                            robot=describe_robot(cell.scenario.robot),
                            strike_point=cell.scenario.predictor.strike_point)
        summary.update(jobs_requested=jobs, balls_requested=len(cell.balls),
                       interrupted=interrupted)
        out.append({"summary": summary, "balls": [e.record for e in finished],
                    "sweep": {"method": cell.method, "overrides": cell.overrides}})
    return out
