"""Both methods on the SSL shooting grid: SADMP (eq. 13 per DoF) and the nearest-goal DMP.

Same demonstrations, same fitted model, same rollout code path, same trial seeds: the only
difference is ``method="sadmp"`` or ``method="nearest"`` in :meth:`sadmp.StyleAdaptiveDMP.
rollout`. The nearest baseline picks the principal goal with the smallest Euclidean distance in
(x, y, W) goal space (m and rad together, sadmp's definition). At every grid point the
commanded run is checked (:func:`~.simulate.check_path`) and then executed ``shots`` times with
seeded execution noise (:mod:`~.trials`); the score is the number of goals.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from pingpong._interrupts import Interrupted, deferred_signals, signal_of
from sadmp import StyleAdaptiveDMP

from .config import ExperimentParams
from .demos import Demonstration, filter_demos
from .field import GridPoint, grid_point, grid_points, shooting_pose, start_pose
from .simulate import check_path, settle
from .summary import method_summary, point_record, rounded
from .trials import run_trials

__all__ = ["METHODS", "ExperimentResult", "fit_model", "run_experiment"]

_log = logging.getLogger(__name__)

#: The two compared methods, sadmp's rollout ``method`` names (a vocabulary, not a setting).
METHODS: tuple[str, ...] = ("sadmp", "nearest")


@dataclass
class ExperimentResult:
    """Everything the JSON summary and the figures need.

    Attributes:
        summary: JSON-ready summary (see :func:`run_experiment`).
        params: The parameters of the run.
        paths: ``paths[method][name]`` = commanded poses (T, 3) of the run to that ball, m and
            rad.
        model: The fitted model.
        demos: The demonstrations used.
    """

    summary: dict
    params: ExperimentParams = dataclasses.field(default_factory=ExperimentParams)
    paths: dict[str, dict[str, np.ndarray]] = dataclasses.field(default_factory=dict)
    model: StyleAdaptiveDMP | None = None
    demos: list[Demonstration] = dataclasses.field(default_factory=list)


def fit_model(demos: Sequence[Demonstration],
              params: ExperimentParams | None = None) -> StyleAdaptiveDMP:
    """Filter, then PDM → shared-kernel DMPs on (x, y, W) (the style labels are not given).

    Args:
        demos: The demonstrations.
        params: ``seed`` (k-means), ``n_styles``, ``n_kernels`` and ``filter_cutoff_hz`` are
            used (default :class:`~.config.ExperimentParams`()).
    """
    p = params or ExperimentParams()
    return StyleAdaptiveDMP(n_styles=p.n_styles, n_kernels=p.n_kernels, seed=p.seed).fit(
        [(d.t, d.x) for d in filter_demos(list(demos), p.filter_cutoff_hz)])


def experiment_points(params: ExperimentParams | None = None) -> list[GridPoint]:
    """The grid points of the run: all 53 or the reduced grid.

    Raises:
        GridError: A reduced-grid name is not a grid point.
    """
    p = params or ExperimentParams()
    if p.grid == "full":
        return grid_points(field=p.field)
    return [grid_point(n, p.field) for n in p.reduced_grid]


def _run_method(model: StyleAdaptiveDMP, method: str, points: list[GridPoint],
                params: ExperimentParams, result: ExperimentResult,
                progress: Callable[[int], None] | None, per_point: dict[str, dict],
                on_point: Callable[[str, str, dict], None] | None) -> dict:
    """Roll out, check, execute the trials and summarise one method.

    ``per_point`` holds the records of points already run (they are not run again) and gets
    each new one, which is also handed to ``on_point(method, name, record)``.
    """
    f, ex = params.field, params.execution
    goals = np.stack([shooting_pose(p.position, f) for p in points])
    roll = model.rollout(goals, x0=start_pose(f), dt=params.dt, method=method,
                         extra_time=params.extra_time)
    tau = float(roll.t[-1])
    for i, p in enumerate(points):
        t, pose, vel = settle(roll.t, roll.x[i], roll.xd[i], goals[i], ex)
        result.paths[method][p.name] = pose
        if p.name not in per_point:
            out = check_path(pose, vel, p.position, params.tolerances, f)
            rng = np.random.default_rng([params.seed, i])
            trials = run_trials(t, pose, vel, tau, p.position, rng, params.shots, out.reason,
                                ex, f)
            record = point_record(out, trials)
            with deferred_signals():  # logged and counted as one step
                if on_point is not None:
                    on_point(method, p.name, record)
                per_point[p.name] = record
        if progress is not None:
            progress(1)
    info = method_summary({p.name: per_point[p.name] for p in points}, params.shots)
    _log.info("%s: mean score %.1f %%", method, info["mean_score_percent"])
    return info


def _style_coordinates(model: StyleAdaptiveDMP, params: ExperimentParams) -> dict:
    """Figure 9: the reproduced trajectories of both methods in the PDM's first two PCs."""
    tau = float(model.principal_durations_.mean())
    names = list(params.figure9_goals)
    goals = np.stack([shooting_pose(grid_point(n, params.field).position, params.field)
                      for n in names])
    style: dict[str, dict[str, list[float]]] = {}
    for method in METHODS:
        roll = model.rollout(goals, x0=start_pose(params.field), duration=tau, dt=params.dt,
                             method=method)
        emb = model.pdm_.transform([(roll.t, roll.x[i]) for i in range(len(names))])
        style[method] = {n: [rounded(emb[i, 0]), rounded(emb[i, 1])]
                         for i, n in enumerate(names)}
    return style


def _pdm_summary(model: StyleAdaptiveDMP, demos: Sequence[Demonstration]) -> dict:
    pdm = model.pdm_
    return {
        "explained_variance_ratio": [rounded(v) for v in pdm.explained_variance_ratio_],
        "first_two_percent": rounded(100 * pdm.explained_variance_ratio_[:2].sum()),
        "labels": pdm.labels_.tolist(), "demo_balls": [d.ball for d in demos],
        "embedding": np.round(pdm.embedding_[:, :2], 6).tolist(),
    }


def run_experiment(demos: Sequence[Demonstration], params: ExperimentParams | None = None,
                   progress: Callable[[int], None] | None = None,
                   model: StyleAdaptiveDMP | None = None,
                   done: dict[str, dict[str, dict]] | None = None,
                   on_point: Callable[[str, str, dict], None] | None = None) -> ExperimentResult:
    """Fit once, run both methods to every grid point, execute the trials, and summarise.

    Args:
        demos: The demonstrations (20 for the paper's set-up).
        params: Everything else (default :class:`~.config.ExperimentParams`()). Grid point i
            draws its trials from ``default_rng([params.seed, i])`` for both methods.
        progress: Called with 1 after each (method, point) run.
        model: ``fit_model(demos, params)`` if already computed (default: fitted here).
        done: ``done[method][point]``: records of points already run (``--resume``); they are
            not run again, and the result is that of a run without them.
        on_point: Called as ``on_point(method, point, record)`` as each point finishes.

    Returns:
        :class:`ExperimentResult`; ``summary`` holds the parameters, per method the mean
        score in percent and its spread (see :func:`~.summary.method_summary`) and per point
        the score (0 … shots), its binomial standard deviation, the trial outcomes and their
        kick margins and clearances, the commanded run's check; plus the PDM's explained
        variance and the Figure 9 style coordinates.

    Raises:
        GridError: A reduced-grid or Figure 9 name is not a grid point.
        pingpong._interrupts.Interrupted: Ctrl-C or SIGTERM; its ``partial`` is the summary of
            the points that finished (``"interrupted": true``, no figure data).
    """
    params = params or ExperimentParams()
    points = experiment_points(params)
    model = model if model is not None else fit_model(demos, params)
    result = ExperimentResult({}, params, {m: {} for m in METHODS}, model, list(demos))
    finished = {m: dict((done or {}).get(m, {})) for m in METHODS}
    try:
        methods = {m: _run_method(model, m, points, params, result, progress, finished[m],
                                  on_point) for m in METHODS}
    except KeyboardInterrupt as stop:  # Ctrl-C, or SIGTERM (pingpong._interrupts.Terminated)
        n = sum(map(len, finished.values()))
        partial = {"seed": params.seed, "shots": params.shots, "grid": params.grid,
                   "params": dataclasses.asdict(params), "interrupted": True,
                   "methods": {m: method_summary(finished[m], params.shots)
                               for m in METHODS if finished[m]}}
        raise Interrupted(f"interrupted after {n} of {len(points) * len(METHODS)} runs",
                          partial, signal_of(stop)) from None
    result.summary = {
        "seed": params.seed, "shots": params.shots, "grid": params.grid,
        "params": dataclasses.asdict(params),
        "duration_s": rounded(float(model.principal_durations_.mean())),
        "principal_goals": np.round(model.principal_goals, 6).tolist(),
        "methods": methods,
        "pdm": _pdm_summary(model, demos),
        "style_coordinates": _style_coordinates(model, params),
        "interrupted": False,
    }
    return result
