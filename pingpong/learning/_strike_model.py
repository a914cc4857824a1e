"""The SADMP strike model: the approach parts of the demonstrations, PDM styles and their faces.

The model is a two-style `sadmp.StyleAdaptiveDMP` of the blade centre p_WP (D = 3, frame W) in
its final-velocity form; ``style_faces_`` holds the paddle face of each principal style, derived
from the demonstrations' orientations (the paper's styles are forehand and backhand).
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from pydrake.common.eigen_geometry import Quaternion
from pydrake.math import RotationMatrix
from scipy.interpolate import CubicSpline

import sadmp
from pingpong.robot import Face

from ._demonstrations import Demonstration, DemonstrationError, load_demonstrations

__all__ = [
    "approach",
    "attach_style_faces",
    "demonstration_face",
    "learn_strike_model",
    "load_strike_model",
    "style_faces",
]

_LOG = logging.getLogger(__name__)


def approach(demo: Demonstration) -> tuple[np.ndarray, np.ndarray]:
    """The approach part of a demonstration: from the start up to the impact.

    The 125 Hz samples before the impact plus one sample at ``t_impact``, interpolated by a
    cubic spline through all samples (so the goal is the striking point and the end velocity
    the impact velocity).

    Args:
        demo: A demonstration.

    Returns:
        (t (T,) [s], p_WP (T, 3) [m]).

    """
    spline = CubicSpline(demo.t, demo.p_WP, axis=0)
    keep = demo.t < demo.t_impact - 1e-6
    t = np.concatenate([demo.t[keep], [demo.t_impact]])
    return t, spline(t)


def demonstration_face(demo: Demonstration) -> Face:
    """The face that hit in a demonstration, from its orientation at the impact.

    The face whose outward normal (+z of P for the forehand face, -z for the backhand face)
    points toward the opponent (+y of W) at the sample nearest the impact.

    Args:
        demo: A demonstration.

    Returns:
        The face.

    """
    k = int(np.argmin(np.abs(demo.t - demo.t_impact)))
    R_WP = RotationMatrix(Quaternion(demo.quat_WP[k] / np.linalg.norm(demo.quat_WP[k])))
    z_P_W = R_WP.matrix()[:, 2]
    return Face.FOREHAND if z_P_W[1] > 0.0 else Face.BACKHAND


def style_faces(labels: np.ndarray, demos: Sequence[Demonstration]) -> list[Face]:
    """The face of each PDM style: the majority face of its member demonstrations.

    Args:
        labels: PDM style of each demonstration, shape (n,).
        demos: The demonstrations, in the same order.

    Returns:
        One face per style, in style order.

    Raises:
        DemonstrationError: If a style has no member.

    """
    labels = np.asarray(labels, dtype=int)
    faces = np.array([demonstration_face(d) is Face.FOREHAND for d in demos])
    out = []
    for k in range(int(labels.max()) + 1):
        members = faces[labels == k]
        if members.size == 0:
            raise DemonstrationError(f"style {k} has no member demonstration (labels={labels})")
        out.append(Face.FOREHAND if members.mean() >= 0.5 else Face.BACKHAND)
    return out


def learn_strike_model(demos: Sequence[Demonstration], seed: int = 0,
                       n_kernels: int = 15) -> sadmp.StyleAdaptiveDMP:
    """Learn the two-style SADMP of the blade centre from the approach parts of demonstrations.

    PDM clusters the approaches without labels; each style's DMP ends at its striking point
    with its impact velocity (final-velocity form). The face of each style is derived from the
    demonstrations' orientations (`style_faces`) and stored on the model as ``style_faces_``
    (list of `Face`, one per style, in ``principal_goals`` order).

    Args:
        demos: The demonstrations.
        seed: Seed of the PDM's k-means.
        n_kernels: Kernels N per DoF.

    Returns:
        The fitted model (D = 3: x, y, z of p_WP in W).

    """
    model = sadmp.StyleAdaptiveDMP(n_styles=2, n_kernels=n_kernels, final_velocity=True, seed=seed)
    model.fit([approach(d) for d in demos])
    model.style_faces_ = style_faces(model.pdm_.labels_, demos)
    _LOG.info("strike model: goals %s, faces %s", np.round(model.principal_goals, 3).tolist(),
              [f.value for f in model.style_faces_])
    return model


def attach_style_faces(model: sadmp.StyleAdaptiveDMP, demos: Sequence[Demonstration]
                       ) -> sadmp.StyleAdaptiveDMP:
    """Set ``model.style_faces_`` of a model loaded with ``sadmp.load_model``.

    ``sadmp``'s files do not hold the faces; they hold the PDM labels of the demonstrations
    the model was fitted on, which with those demonstrations give the faces again.

    Args:
        model: A fitted model (e.g. loaded from a file).
        demos: The demonstrations it was fitted on, in the same order.

    Returns:
        The same model, with ``style_faces_`` set.

    Raises:
        DemonstrationError: The number of demonstrations differs from the model's labels.

    """
    labels = np.asarray(model.pdm_.labels_)
    if labels.size != len(demos):
        raise DemonstrationError(f"demos: {len(demos)} demonstrations for a model fitted on "
                                 f"{labels.size}")
    model.style_faces_ = style_faces(labels, demos)
    return model


def load_strike_model(demonstrations: str | Path, model: str | Path | None = None,
                      seed: int = 0) -> sadmp.StyleAdaptiveDMP:
    """The strike model: loaded from a saved file, else learned from the demonstrations.

    A saved model does not hold the faces of its styles (``style_faces_``); they are derived
    again from the demonstrations and the model's PDM labels.

    Args:
        demonstrations: The demonstrations file (JSON of `save_demonstrations`).
        model: A file of `sadmp.save_model`, or None to learn the model.
        seed: Seed of the PDM's k-means when learning.

    Returns:
        The fitted model with ``style_faces_``.

    Raises:
        DemonstrationError: The demonstrations file is unreadable, or does not match the model.
        sadmp.ModelFileError: The model file is unreadable or not a ``StyleAdaptiveDMP``.

    """
    demos = load_demonstrations(demonstrations)
    if model is None:
        return learn_strike_model(demos, seed=seed)
    loaded = sadmp.load_model(model)
    if not isinstance(loaded, sadmp.StyleAdaptiveDMP):
        raise sadmp.ModelFileError(f"model: {str(model)!r} is not a saved StyleAdaptiveDMP "
                                   f"(it holds a {type(loaded).__name__})")
    if getattr(loaded, "style_faces_", None) is None:
        attach_style_faces(loaded, demos)
    return loaded
