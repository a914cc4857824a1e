"""Plain-data form of a :class:`~sadmp.StyleAdaptiveDMP` (its ``to_dict``/``from_dict``)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ._schema import check_sadmp
from .generalize import RIDGES, LocalBlend, LocalMixture
from .pdm import PointDistributionModel
from .system import DMPSystem

if TYPE_CHECKING:
    from .sadmp import StyleAdaptiveDMP

__all__ = ["sadmp_from_dict", "sadmp_to_dict"]


def sadmp_to_dict(self: StyleAdaptiveDMP) -> dict:
    """Plain-data form of a fitted :class:`~sadmp.StyleAdaptiveDMP`."""
    system = self._fitted()
    return {
        "system": system.to_dict(),
        "n_styles": self.n_styles_,
        "n_kernels": list(system.kernels.n_kernels),
        "overlap": self.overlap,
        "learning": self.learning,
        "regularization": self.regularization,
        "n_points": self.n_points,
        "onset_fraction": self.onset_fraction,
        "seed": self.seed,
        "smoothing": self.smoothing,
        "nearest_scale": self.nearest_scale,
        "pdm": self.pdm_.to_dict(),
        "principal_weights": self.principal_weights_.tolist(),
        "principal_goals": self.principal_goals_.tolist(),
        "principal_durations": self.principal_durations_.tolist(),
        "principal_goal_velocities": self.principal_goal_velocities_.tolist(),
        "start": self.start_.tolist(),
        "default_method": self.default_method,
        "local_ridges": list(self.local_ridges),
        "local_frame": self.local_frame,
        "local_average": self.local_average,
        "local_space": self.local_space,
        **({} if self.local_ is None else {
            "demo_weights": self.demo_weights_.tolist(),
            "demo_goals": self.local_.goals.tolist(),
            "demo_starts": self.demo_starts_.tolist(),
            "demo_goal_velocities": self.demo_goal_velocities_.tolist(),
            "demo_trajectories": self.demo_trajectories_.tolist(),
            "goal_scale": self.goal_scale_.tolist(),
            **_blend_to_dict(self.local_)}),
    }


def _blend_to_dict(blend: LocalBlend | LocalMixture) -> dict:
    """The bandwidth h (None: ∞) and ridge ρ of a blend, or [h, ρ, π] of each member."""
    def h(b: LocalBlend) -> float | None:
        return None if np.isinf(b.bandwidth) else b.bandwidth
    if isinstance(blend, LocalMixture):
        spaces = {} if blend.spaces is None else {"local_member_spaces": list(blend.spaces)}
        return {"local_members": [[h(b), b.ridge, float(p)]
                                  for b, p in zip(blend.members, blend.weights, strict=True)],
                **spaces}
    return {"local_bandwidth": h(blend), "local_ridge": blend.ridge}


def _blend_from_dict(data: dict, goals: np.ndarray, scale: np.ndarray
                     ) -> LocalBlend | LocalMixture:
    """Inverse of :func:`_blend_to_dict`."""
    def blend(h: float | None, ridge: float) -> LocalBlend:
        return LocalBlend(goals, scale, np.inf if h is None else float(h), float(ridge))
    if "local_members" in data:
        members = data["local_members"]
        spaces = data.get("local_member_spaces")
        return LocalMixture([blend(h, r) for h, r, _ in members],
                            np.array([p for _, _, p in members], dtype=float),
                            None if spaces is None else tuple(spaces))
    return blend(data["local_bandwidth"], data["local_ridge"])


def sadmp_from_dict(cls: type[StyleAdaptiveDMP], data: dict) -> StyleAdaptiveDMP:
    """Inverse of :func:`sadmp_to_dict`.

    Raises:
        ModelFileError: if ``data`` is inconsistent — a missing field, a wrong type, a
            NaN or inf, or an array whose shape disagrees with ``n_styles``, the DoF and
            kernel counts of ``system`` or ``n_points`` — naming the field.
    """
    check_sadmp(data)
    system = DMPSystem.from_dict(data["system"])
    model = cls(data["n_styles"], data["n_kernels"], system.K, system.D,
                system.canonical.alpha, overlap=data["overlap"],
                final_velocity=system.final_velocity, learning=data["learning"],
                regularization=data["regularization"], n_points=data["n_points"],
                onset_fraction=data["onset_fraction"], seed=data["seed"],
                smoothing=data.get("smoothing"), nearest_scale=data.get("nearest_scale"),
                default_method=data.get("default_method", "sadmp"),
                local_ridges=data.get("local_ridges", RIDGES),
                local_frame=data.get("local_frame", "dmp"),
                local_average=data.get("local_average", False),
                local_space=data.get("local_space", "weights"))
    model.n_styles_ = int(data["n_styles"])
    model.system_ = system
    model.pdm_ = PointDistributionModel.from_dict(data["pdm"])
    model.principal_weights_ = np.array(data["principal_weights"], dtype=float)
    model.principal_goals_ = np.array(data["principal_goals"], dtype=float)
    model.principal_durations_ = np.array(data["principal_durations"], dtype=float)
    model.principal_goal_velocities_ = np.array(data["principal_goal_velocities"],
                                                dtype=float)
    model.start_ = np.array(data["start"], dtype=float)
    if "demo_weights" in data:
        model.demo_weights_ = np.array(data["demo_weights"], dtype=float)
        model.demo_goal_velocities_ = np.array(data["demo_goal_velocities"], dtype=float)
        model.goal_scale_ = np.array(data["goal_scale"], dtype=float)
        goals = np.array(data["demo_goals"], dtype=float)
        model.demo_starts_ = np.array(data.get("demo_starts", goals), dtype=float)
        if "demo_trajectories" in data:
            model.demo_trajectories_ = np.array(data["demo_trajectories"], dtype=float)
        model.local_ = _blend_from_dict(data, goals, model.goal_scale_)
    return model
