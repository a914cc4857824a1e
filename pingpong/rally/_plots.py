"""Figures of rallies (matplotlib, Agg): rally lengths, and the landing points of the returns."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from pingpong.evaluation import save_figure, table_figure  # noqa: E402

__all__ = ["plot_landing_points", "plot_rally_lengths", "write_rally_plots"]

_COLOURS = {"near": "tab:blue", "far": "tab:orange"}


def plot_rally_lengths(records: list[dict], path: Path, title: str = "") -> Path:
    """Histogram of the returns per rally, with the median and the mean.

    Args:
        records: Per-rally JSON records (``hits``).
        path: Output PNG.
        title: Figure title.

    Returns:
        The written path.
    """
    hits = np.array([r["hits"] for r in records], dtype=float)
    fig, ax = plt.subplots(figsize=(6.0, 3.8))
    bins = np.arange(0, max(hits.max(initial=0) + 2, 2)) - 0.5
    if len(bins) > 60:
        bins = 40
    ax.hist(hits, bins=bins, color="tab:green", alpha=0.8, edgecolor="k")
    for value, style, name in ((np.median(hits), "-", "median"), (hits.mean(), "--", "mean")):
        ax.axvline(value, color="k", ls=style, label=f"{name} {value:.1f}")
    ax.set_xlabel("returns in the rally")
    ax.set_ylabel("rallies")
    ax.set_title(title or f"rally length ({len(records)} rallies)")
    ax.legend(fontsize=8)
    return save_figure(fig, path)


def plot_landing_points(records: list[dict], path: Path, title: str = "") -> Path:
    """Top view of the table: where each robot's returns landed, and their targets.

    Args:
        records: Per-rally JSON records (``contacts`` with ``by``, ``landing_W``,
            ``target_W``).
        path: Output PNG.
        title: Figure title.

    Returns:
        The written path.
    """
    fig, ax = table_figure()
    contacts = [c for r in records for c in r["contacts"]]
    for side, colour in _COLOURS.items():
        mine = [c for c in contacts if c["by"] == side]
        pts = np.array([c["landing_W"] for c in mine if c["landing_W"] is not None])
        targets = np.array([c["target_W"] for c in mine if c["target_W"] is not None])
        errors = [c["landing_error_m"] for c in mine if c["landing_error_m"] is not None]
        med = f", median error {100 * np.median(errors):.1f} cm" if errors else ""
        if pts.size:
            ax.scatter(pts[:, 0], pts[:, 1], s=10, c=colour, alpha=0.6,
                       label=f"{side} robot's returns ({len(pts)}{med})")
        if targets.size:
            ax.scatter(targets[:, 0], targets[:, 1], marker="*", s=120, c="gold",
                       edgecolor=colour, zorder=5)
    ax.scatter([], [], marker="*", s=120, c="gold", edgecolor="k", label="targets")
    ax.text(0.0, -1.45, "near robot", ha="center", va="top")
    ax.text(0.0, 1.45, "far robot", ha="center", va="bottom")
    ax.set_title(title or "landing points of the returns")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.09), fontsize=7, ncol=2)
    return save_figure(fig, path)


def write_rally_plots(out_dir: Path, records: list[dict], method: str) -> list[Path]:
    """``rally_lengths_<method>.png`` and ``rally_landing_<method>.png`` in ``out_dir``."""
    return [plot_rally_lengths(records, out_dir / f"rally_lengths_{method}.png",
                               f"{method}: returns per rally ({len(records)} rallies)"),
            plot_landing_points(records, out_dir / f"rally_landing_{method}.png",
                                f"{method}: landing points of the returns")]
