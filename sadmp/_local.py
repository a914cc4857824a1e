"""Fitting and rolling out the ``"local"`` blend of a :class:`~sadmp.StyleAdaptiveDMP`."""

from __future__ import annotations

from functools import partial
from typing import TYPE_CHECKING

import numpy as np

from . import stretch
from .exceptions import NotFittedError
from .generalize import LocalBlend, LocalMixture, blended_weights, loo_rollout_error
from .system import Rollout

if TYPE_CHECKING:
    from .sadmp import StyleAdaptiveDMP

__all__ = ["both_rollout", "fit_local"]


def fit_local(model: StyleAdaptiveDMP) -> LocalBlend | LocalMixture:
    """The blend of ``model.local_space``: (h, ρ) by leave-one-out, or their average.

    ``"trajectory"`` and ``"weights"`` take their leave-one-out error from
    :func:`sadmp.stretch.loo_stretched_error` and :func:`sadmp.generalize.loo_rollout_error`;
    ``"both"`` averages (or chooses among) the candidates of both
    (:func:`sadmp.stretch.fit_spaces`).

    Raises:
        NotFittedError: if the model holds no per-demonstration data.
    """
    data = model.__dict__.get("_local_data")
    if data is None:
        raise NotFittedError("this model holds no per-demonstration weights "
                             "(method='local' needs a model fitted by this version)")
    goals, cropped, tau = data
    blend = partial(blended_weights, weights=model.demo_weights_, goals=goals,
                    starts=model.demo_starts_, line=model._line())
    errors = {"trajectory": stretch.loo_stretched_error(model.demo_trajectories_),
              "weights": loo_rollout_error(model.system_, cropped, tau, blend,
                                           model.demo_goal_velocities_)}
    if model.local_space == "both":
        return stretch.fit_spaces(goals, errors, model.local_ridges, model.local_bandwidths,
                                  model.local_average)
    return LocalBlend.fit(goals, errors[model.local_space], model.local_ridges,
                          model.local_bandwidths, model.local_average)


def both_rollout(model: StyleAdaptiveDMP, g: np.ndarray, x0: np.ndarray, tau: float,
                 dt: float, extra_time: float) -> Rollout:
    """``local_space="both"``: Σ over the spaces of share × the rollout of its part.

    The trajectory part is :func:`sadmp.stretch.stretched_rollout` of its coefficients; the
    weights part the DMP rolled out with :func:`sadmp.generalize.blended_weights` of its
    coefficients (and, in the final-velocity form, the final velocities blended alike).
    """
    system, parts = model._fitted(), []
    for space in ("trajectory", "weights"):
        share, part = model._local().part(space)
        if part is None:
            continue
        c = part.coefficients(g)
        if space == "trajectory":
            x = stretch.stretched_blend(c, x0, g, model.demo_trajectories_)
            parts.append((share, stretch.stretched_rollout(x, tau, dt, extra_time)))
            continue
        w = blended_weights(c, x0, g, model.demo_weights_, part.goals, model.demo_starts_,
                            model._line())
        gd = c @ model.demo_goal_velocities_ if system.final_velocity else None
        parts.append((share, system.rollout(w, x0, g, tau, dt, goal_velocity=gd,
                                            extra_time=extra_time)))
    return stretch.combine(parts)
