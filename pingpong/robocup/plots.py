"""Figures of the SSL shooting experiment (paper Figures 7b, 8 and 9).

Demonstrations, score maps and style coordinates in PCA space.
"""

from __future__ import annotations

import logging
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Circle, Rectangle  # noqa: E402

from .experiment import FIGURE9_GOALS, METHODS, ExperimentResult  # noqa: E402
from .field import (  # noqa: E402
    BALL_RADIUS,
    GOAL_WIDTH,
    REGION,
    ROBOT_RADIUS,
    TARGET,
    grid_point,
    grid_points,
    start_pose,
)

__all__ = ["plot_demos", "plot_pca", "plot_score_maps"]

_log = logging.getLogger(__name__)
_TITLES = {"sadmp": "SADMP (eq. 13 per DoF)", "nearest": "DMP, nearest demonstrated goal"}


def _field(ax: plt.Axes, names: bool = True, y_max: float | None = None) -> None:
    x0, x1, y0, y1 = REGION
    ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, facecolor="#e8f3e8", edgecolor="0.4"))
    ax.add_patch(Rectangle((-GOAL_WIDTH / 2, -0.18), GOAL_WIDTH, 0.18, facecolor="0.85",
                           edgecolor="k", lw=1.5))
    ax.plot(*TARGET, marker="*", ms=14, color="gold", mec="k", zorder=5)
    ax.annotate("target", TARGET, (0.12, -0.12), fontsize=8)
    for p in grid_points(include_start=True):
        if names:
            ax.annotate(p.name, p.position, (4, 4), textcoords="offset points", fontsize=6,
                        color="0.45")
    s = start_pose()
    ax.add_patch(Circle(s[:2], ROBOT_RADIUS, fill=False, ec="k", lw=1.2))
    ax.arrow(s[0], s[1], 0.15 * np.cos(s[2]), 0.15 * np.sin(s[2]), width=0.008, color="k")
    ax.annotate("start E5", s[:2], (8, 8), textcoords="offset points", fontsize=8)
    ax.set_aspect("equal")
    ax.set_xlim(x0 - 0.05, x1 + 0.05)
    ax.set_ylim(-0.22, max(y1, y_max or 0.0) + 0.1)
    ax.set_xlabel("x [m] (along the goal line)")
    ax.set_ylabel("y [m] (into the field)")


def plot_score_maps(result: ExperimentResult, path: str | Path) -> Path:
    """Figure 8: trajectories to every grid point, end dots coloured by score (0 blue … red).

    Balls are drawn to scale (orange); a black ring marks runs that touched the ball.

    Returns:
        The written PNG path.
    """
    shots = result.summary["shots"]
    fig, axes = plt.subplots(1, 2, figsize=(15, 6.6), constrained_layout=True)
    cmap = plt.get_cmap("coolwarm")
    y_max = max(float(p[:, 1].max()) for runs in result.paths.values() for p in runs.values())
    for ax, method in zip(axes, METHODS, strict=True):
        _field(ax, y_max=y_max)
        info = result.summary["methods"][method]
        for name, pose in result.paths[method].items():
            rec = info["points"][name]
            ball = grid_point(name).position
            bad = rec["reason"] != "ok"
            ax.plot(pose[:, 0], pose[:, 1], lw=0.9 if bad else 0.6,
                    color="crimson" if bad else "0.35", alpha=0.9 if bad else 0.5)
            ax.add_patch(Circle(ball, BALL_RADIUS, color="orange", zorder=4))
            ax.scatter(pose[-1, 0], pose[-1, 1], c=[rec["score"]], cmap=cmap, vmin=0,
                       vmax=shots, s=28, zorder=6, edgecolors="k", linewidths=0.4)
            if rec["reason"] == "touched_ball":
                ax.add_patch(Circle(ball, 0.06, fill=False, ec="k", lw=1.0, zorder=6))
        for name in ("B1", "H4"):
            ax.add_patch(Circle(grid_point(name).position, 0.045, fill=False, ec="tab:green",
                                lw=2, zorder=6))
        ax.set_title(f"{_TITLES[method]}\nmean score {info['mean_score_percent']:.1f} %, "
                     f"{info['n_failed_runs']} failed runs (red paths)", fontsize=10)
    fig.suptitle("Generalisation to the 53 ball positions (cf. Figure 8). Orange: balls; green "
                 "rings: demonstrated balls B1, H4; black rings: ball touched; shaded: the "
                 "quarter-field region (paths may leave it)", fontsize=9)
    sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(0, shots))
    fig.colorbar(sm, ax=axes, shrink=0.7, label=f"score (goals out of {shots} kicks)")
    return _save(fig, path)


def plot_pca(result: ExperimentResult, path: str | Path) -> Path:
    """Figure 9: demonstrations and reproduced trajectories in the PDM's first two components.

    The demonstrations are coloured by their PDM cluster; the reproduced trajectories of both
    methods for the goals C1 … G4 are connected in that order.

    Returns:
        The written PNG path.
    """
    pdm = result.summary["pdm"]
    emb = np.asarray(pdm["embedding"])
    labels = np.asarray(pdm["labels"])
    fig, ax = plt.subplots(figsize=(9, 6.5), constrained_layout=True)
    for k, marker in zip(range(labels.max() + 1), ("o", "s"), strict=False):
        m = labels == k
        balls = sorted({b for b, keep in zip(pdm["demo_balls"], m, strict=True) if keep})
        ax.scatter(emb[m, 0], emb[m, 1], marker=marker, s=50, alpha=0.6,
                   label=f"demonstrations, cluster {k} (balls {', '.join(balls)})")
    styles = {"sadmp": ("tab:red", "-o"), "nearest": ("tab:blue", "--^")}
    for method in METHODS:
        c = np.array([result.summary["style_coordinates"][method][n] for n in FIGURE9_GOALS])
        color, fmt = styles[method]
        ax.plot(c[:, 0], c[:, 1], fmt, color=color, label=_TITLES[method], ms=6)
        for name, (px, py) in zip(FIGURE9_GOALS, c, strict=True):
            ax.annotate(name, (px, py), (4, 5 if method == "sadmp" else -11),
                        textcoords="offset points", fontsize=8, color=color)
    ev = 100 * np.asarray(pdm["explained_variance_ratio"])
    ax.set_xlabel(f"PC1 ({ev[0]:.2f} % of the variance)")
    ax.set_ylabel(f"PC2 ({ev[1]:.2f} % of the variance)")
    ax.set_title("Reproduced trajectories in the PDM's PCA space (cf. Figure 9)\n"
                 f"first two components: {pdm['first_two_percent']:.2f} % of the variance",
                 fontsize=10)
    ax.legend(fontsize=8, loc="best")
    ax.grid(alpha=0.3)
    return _save(fig, path)


def plot_demos(result: ExperimentResult, path: str | Path) -> Path:
    """Figure 7b: the (synthetic) demonstrations in the plane and their headings over time.

    Returns:
        The written PNG path.
    """
    fig, (ax, axw) = plt.subplots(1, 2, figsize=(14, 5.5), constrained_layout=True,
                                  gridspec_kw={"width_ratios": [1.4, 1]})
    _field(ax, names=False)
    colors = {"B1": "tab:purple", "H4": "tab:green"}
    for d in result.demos:
        ax.plot(d.x[:, 0], d.x[:, 1], color=colors.get(d.ball, "k"), lw=0.8)
        axw.plot(d.t, np.degrees(d.x[:, 2]), color=colors.get(d.ball, "k"), lw=0.8)
    for name, color in colors.items():
        ax.add_patch(Circle(grid_point(name).position, BALL_RADIUS, color="orange", zorder=4))
        ax.plot([], [], color=color, label=f"ball at {name}")
    ax.legend(fontsize=8)
    ax.set_title("Synthetic demonstrations (10 per ball, 60 Hz, seeded)", fontsize=10)
    axw.set_xlabel("t [s]")
    axw.set_ylabel("heading W [deg]")
    axw.set_title("Heading (unwrapped)", fontsize=10)
    axw.grid(alpha=0.3)
    return _save(fig, path)


def _save(fig: plt.Figure, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    _log.info("wrote %s", path)
    return path
