"""Figures of an evaluation (matplotlib, Agg): landing map, hit map per method, PCA styles.

Every figure reads the JSON records of ``pingpong evaluate`` (contract 3 plus the extra keys of
``pingpong.evaluation.ball_metrics``), so figures can be redrawn from saved files.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402

from pingpong._outputs import check_output_dir, write_json  # noqa: E402
from pingpong._outputs import save_figure as save_output_figure  # noqa: E402
from pingpong.ball import NET_HALF_LENGTH, TABLE_HALF_LENGTH, TABLE_HALF_WIDTH  # noqa: E402
from pingpong.robot import PAPER_STRIKING_POINTS_R, humanoid, p_W_from_R  # noqa: E402
from pingpong.scenario import METHODS, Scenario, ScenarioError  # noqa: E402

if TYPE_CHECKING:
    from sadmp import StyleAdaptiveDMP

__all__ = [
    "save_figure",
    "draw_table",
    "table_figure",
    "check_evaluation",
    "plot_hit_map",
    "plot_landing_map",
    "plot_pca_styles",
    "read_evaluations",
    "write_comparison_plots",
    "write_evaluation_plots",
]

_HIT, _MISS = "tab:green", "tab:red"


#: What every ball record of an evaluation JSON needs for the figures.
_RECORD_FLAGS = ("hit", "returned", "reachable")
_RECORD_POINTS = ("p_W_landing", "p_W_cross_true", "p_WS_planned")


def check_evaluation(data: object, source: str) -> dict:
    """Check that ``data`` is the JSON of ``pingpong evaluate`` before drawing it.

    Args:
        data: The parsed JSON.
        source: Where it came from (the file name, for the message).

    Returns:
        ``data``.

    Raises:
        ScenarioError: ``<source>: not an evaluation of pingpong evaluate (<why>)``.
    """
    def fail(why: str) -> ScenarioError:
        return ScenarioError(f"{source}: not an evaluation of pingpong evaluate ({why})")

    if not isinstance(data, dict) or not isinstance(data.get("summary"), dict):
        raise fail("no 'summary' object")
    if not isinstance(data.get("balls"), list) or not data["balls"]:
        raise fail("no 'balls' list of records")
    if not isinstance(data["summary"].get("method"), str):
        raise fail("the summary has no 'method'")
    for k, r in enumerate(data["balls"]):
        if not isinstance(r, dict) or not all(isinstance(r.get(f), bool) for f in _RECORD_FLAGS):
            raise fail(f"ball record #{k} lacks one of {', '.join(_RECORD_FLAGS)}")
        for name in _RECORD_POINTS:
            p = r.get(name)
            if p is not None and not (isinstance(p, list) and len(p) == 3 and all(
                    isinstance(v, int | float) and not isinstance(v, bool) for v in p)):
                raise fail(f"ball record #{k}: {name} is not 3 numbers, got {p!r}")
    return data


def read_evaluations(paths: list[Path]) -> list[dict]:
    """Read and check the JSON files of ``pingpong evaluate``, one per method.

    Args:
        paths: The files.

    Returns:
        Their contents, in order.

    Raises:
        ScenarioError: A file that cannot be read, is not an evaluation, or repeats a method.
    """
    evaluations, sources = [], {}
    for path in paths:
        try:
            data = json.loads(Path(path).read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
            raise ScenarioError(f"OUT.json: cannot read {str(path)!r}: {err}") from err
        method = check_evaluation(data, f"OUT.json: {str(path)!r}")["summary"]["method"]
        if method in sources:
            raise ScenarioError(f"OUT.json: {str(path)!r} evaluates method {method} like "
                                f"{str(sources[method])!r} (the figures take one file per "
                                "method)")
        sources[method] = path
        evaluations.append(data)
    return evaluations


def save_figure(fig: plt.Figure, path: Path, what: str = "--plots") -> Path:
    """Save (``pingpong._outputs``: atomically; its folder made if missing, not above) and close."""
    try:
        check_output_dir(Path(path).parent, what, create=True)
        return save_output_figure(fig, path, what, dpi=120, bbox_inches="tight")
    finally:
        plt.close(fig)


def draw_table(ax: plt.Axes) -> None:
    """The table's top view in W on a matplotlib axes (outline, centre line, net, labels).

    The view spans both robots' ends (x +-1.3 m, y +-2 m), at equal scale.
    """
    ax.add_patch(Rectangle((-TABLE_HALF_WIDTH, -TABLE_HALF_LENGTH), 2 * TABLE_HALF_WIDTH,
                           2 * TABLE_HALF_LENGTH, facecolor="#1f4e8c", alpha=0.15,
                           edgecolor="#1f4e8c", lw=2))
    ax.plot([0, 0], [-TABLE_HALF_LENGTH, TABLE_HALF_LENGTH], color="#1f4e8c", lw=0.6)
    ax.plot([-NET_HALF_LENGTH, NET_HALF_LENGTH], [0, 0], color="k", lw=3, label="net")
    ax.set_xlim(-1.3, 1.3)
    ax.set_ylim(-2.0, 2.0)
    ax.set_aspect("equal")
    ax.set_xlabel("x in W [m]")
    ax.set_ylabel("y in W [m]")


def table_figure(figsize: tuple[float, float] = (5.0, 7.5)) -> tuple[plt.Figure, plt.Axes]:
    """A new figure of ``figsize`` (inches) whose one axes shows the table (`draw_table`)."""
    fig, ax = plt.subplots(figsize=figsize)
    draw_table(ax)
    return fig, ax


def plot_landing_map(records: list[dict], target_W: list[float], path: Path,
                     title: str = "") -> Path:
    """Top view of the table with the landing points of the struck balls.

    Args:
        records: Per-ball JSON records (``p_W_landing``, ``returned``, ``hit``).
        target_W: The landing target p_W, (3,) m.
        path: Output PNG.
        title: Figure title.

    Returns:
        The written path.
    """
    fig, ax = table_figure()
    for returned, colour, label in ((True, _HIT, "returned"), (False, _MISS, "not returned")):
        pts = np.array([r["p_W_landing"] for r in records
                        if r.get("p_W_landing") is not None and r["returned"] == returned])
        if pts.size:
            ax.scatter(pts[:, 0], pts[:, 1], s=18, c=colour, alpha=0.8,
                       label=f"{label} ({len(pts)})")
    ax.scatter([target_W[0]], [target_W[1]], marker="*", s=250, c="gold", edgecolor="k",
               zorder=5, label="target")
    ax.text(0.0, -TABLE_HALF_LENGTH - 0.12, "robot", ha="center", va="top")
    ax.text(0.0, TABLE_HALF_LENGTH + 0.08, "opponent", ha="center", va="bottom")
    n_landed = sum(r.get("p_W_landing") is not None for r in records)
    ax.set_title(title or f"landing points ({n_landed} of {len(records)} balls landed)")
    ax.legend(loc="lower left", fontsize=8)
    return save_figure(fig, path)


def _striking_xz(record: dict) -> list[float] | None:
    """The ball's striking point for plots: the planned one, else the true crossing."""
    return record.get("p_WS_planned") or record.get("p_W_cross_true")


def plot_hit_map(evaluations: dict[str, list[dict]], y_strike: float, path: Path) -> Path:
    """The striking plane per method (like the paper's Figure 8), hit or missed balls.

    Args:
        evaluations: Method -> per-ball JSON records.
        y_strike: The hitting plane y = y_strike in W, m.
        path: Output PNG.

    Returns:
        The written path.
    """
    methods = [m for m in METHODS if m in evaluations] or list(evaluations)
    fig, axes = plt.subplots(1, len(methods), figsize=(4.2 * len(methods), 4.0), sharey=True,
                             squeeze=False)
    paper = np.array([p_W_from_R(p) for p in PAPER_STRIKING_POINTS_R.values()])
    box = humanoid().workspace
    for ax, method in zip(axes[0], methods, strict=True):
        records = evaluations[method]
        ax.add_patch(Rectangle((box.x_W[0], box.z_W[0]), box.x_W[1] - box.x_W[0],
                               box.z_W[1] - box.z_W[0],
                               fill=False, ls="--", color="0.4", label="reachable box"))
        for hit, colour, label in ((True, _HIT, "hit"), (False, _MISS, "miss")):
            true = np.array([r["p_W_cross_true"] for r in records
                             if r["hit"] == hit and r.get("p_W_cross_true") is not None])
            if true.size:
                ax.scatter(true[:, 0], true[:, 2], s=22, c=colour, alpha=0.75,
                           label=f"{label} ({len(true)}), true crossing")
            planned = np.array([r["p_WS_planned"] for r in records
                                if r["hit"] == hit and r.get("p_WS_planned") is not None])
            if planned.size:
                ax.scatter(planned[:, 0], planned[:, 2], s=14, marker="x", c=colour,
                           alpha=0.6, lw=0.8)
        ax.scatter(paper[:, 0], paper[:, 2], marker="*", s=90, c="gold", edgecolor="k",
                   zorder=5, label="paper's points")
        reach = [r for r in records if r["reachable"]]
        rate = np.mean([r["hit"] for r in reach]) if reach else float("nan")
        ax.set_title(f"{method}: hit {100 * rate:.1f} % of {len(reach)} reachable\n"
                     f"{sum(r['hit'] for r in records)} of {len(records)} balls hit",
                     fontsize=10)
        ax.set_xlabel("x in W [m]")
        ax.set_xlim(-1.0, 1.0)
        ax.set_ylim(-0.05, 0.9)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("z above the table [m]")
    axes[0][0].legend(loc="upper left", fontsize=7)
    fig.suptitle(f"striking plane y = {y_strike} m: true crossing (o), planned point (x)",
                 y=1.06)
    return save_figure(fig, path)


def plot_pca_styles(model: StyleAdaptiveDMP, evaluations: dict[str, list[dict]],
                    path: Path) -> Path:
    """Reproduced strikes in the PDM's PCA space (like the paper's Figure 9).

    Args:
        model: The fitted SADMP model (``pdm_.embedding_`` and ``pdm_.labels_``).
        evaluations: Method -> per-ball JSON records (``pca_embedding``); sadmp and
            nearest_dmp are drawn if present, else whatever methods are given.
        path: Output PNG.

    Returns:
        The written path.
    """
    methods = [m for m in ("sadmp", "nearest_dmp") if m in evaluations] or list(evaluations)
    fig, axes = plt.subplots(1, len(methods), figsize=(5.2 * len(methods), 4.4), squeeze=False)
    emb = np.asarray(model.pdm_.embedding_)[:, 0:2]
    labels = np.asarray(model.pdm_.labels_)
    faces = [getattr(f, "value", str(f)) for f in getattr(model, "style_faces_", [])]
    xs = [p[0] for recs in evaluations.values() for r in recs
          if r.get("pca_embedding") is not None and (p := _striking_xz(r)) is not None]
    # Colour scale over the central 90 % (a few far-off balls would wash the others out).
    vmin, vmax = (float(np.percentile(xs, 5)), float(np.percentile(xs, 95))) if xs else (0, 1)
    scatter = None
    for ax, method in zip(axes[0], methods, strict=True):
        for k in np.unique(labels):
            name = faces[k] if k < len(faces) else f"style {k}"
            ax.scatter(emb[labels == k, 0], emb[labels == k, 1], s=50, marker="s",
                       facecolor="none", edgecolor=("tab:blue", "tab:orange", "tab:purple")[k % 3],
                       lw=1.5, label=f"demonstrations: {name}", zorder=3)
        pts = [(r["pca_embedding"], _striking_xz(r)) for r in evaluations[method]
               if r.get("pca_embedding") is not None and _striking_xz(r) is not None]
        if pts:
            e = np.array([p[0][0:2] for p in pts])
            x = np.array([p[1][0] for p in pts])
            order = np.argsort(x)
            scatter = ax.scatter(e[order, 0], e[order, 1], c=x[order], cmap="viridis",
                                 vmin=vmin, vmax=vmax, s=20, label="reproduced strikes",
                                 zorder=1)
        ax.set_title(f"{method}: {len(pts)} reproduced strikes")
        ax.set_xlabel("PC 1")
        ax.set_ylabel("PC 2")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    if scatter is not None:
        fig.colorbar(scatter, ax=axes[0].tolist(), label="striking point x in W [m]")
    fig.suptitle("strikes in the PDM's PCA space (forehand and backhand clusters)", y=1.02)
    return save_figure(fig, path)


def write_comparison_plots(out_dir: Path, evaluations: list[dict], scenario: Scenario,
                           model: StyleAdaptiveDMP | None = None) -> list[Path]:
    """The hit map per method and the PCA figure from several evaluation JSONs.

    Args:
        out_dir: Output directory.
        evaluations: Contract-3 JSON objects (``summary`` and ``balls``), one per method.
        scenario: Supplies ``predictor.y_strike`` and the model (if ``model`` is None).
        model: The fitted model for the PCA space (None: learned/loaded from the scenario).

    Returns:
        The written paths.
    """
    by_method = {e["summary"]["method"]: e["balls"] for e in evaluations}
    out = [plot_hit_map(by_method, scenario.predictor.y_strike, Path(out_dir) / "hit_map.png")]
    if any(r.get("pca_embedding") is not None for recs in by_method.values() for r in recs):
        if model is None:
            from ._evaluate import load_strike_model

            model = load_strike_model(scenario)
        out.append(plot_pca_styles(model, by_method, Path(out_dir) / "pca_styles.png"))
    return out


def write_evaluation_plots(out_dir: Path, summary: dict, records: list[dict],
                           scenario: Scenario) -> list[Path]:
    """Figures of one evaluation; the comparison figures include earlier methods in ``out_dir``.

    Writes ``evaluation_<method>.json`` (the contract-3 JSON) and ``landing_<method>.png``, then
    redraws ``hit_map.png`` and ``pca_styles.png`` from every ``evaluation_*.json`` in the
    directory of the same scenario, so evaluating each method into one directory compares them.

    Args:
        out_dir: Output directory.
        summary: The evaluation's summary.
        records: Its per-ball records.
        scenario: The scenario evaluated.

    Returns:
        The written paths.
    """
    out_dir = check_output_dir(out_dir, "--plots", create=True)
    method = summary["method"]
    own = write_json(out_dir / f"evaluation_{method}.json", {"summary": summary,
                                                             "balls": records}, "--plots", None)
    out = [own, plot_landing_map(records, scenario.planner.landing_target,
                                 out_dir / f"landing_{method}.png",
                                 f"{summary['scenario']} / {method}: landing points")]
    evaluations = []
    for path in sorted(out_dir.glob("evaluation_*.json")):
        data = json.loads(path.read_text(encoding="utf-8"))
        if data["summary"].get("scenario") == summary["scenario"]:
            evaluations.append(data)
    return out + write_comparison_plots(out_dir, evaluations, scenario)
