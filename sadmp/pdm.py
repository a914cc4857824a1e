"""Point Distribution Model of demonstrations (Roduit et al. 2007; paper §4.1, Figure 3).

Steps: crop each demonstration to the onset of motion and translate it to a common start;
resample it by cubic spline to the same number of points in normalised time; stack all
coordinates into one vector per demonstration; PCA; seeded k-means on the first two principal
components; the principal trajectory of a cluster is the mean of its members in trajectory
space (its duration the members' mean duration).
"""

from __future__ import annotations

import logging
from collections.abc import Sequence

import numpy as np
from scipy.interpolate import CubicSpline
from sklearn.cluster import KMeans
from sklearn.decomposition import PCA

from ._checks import as_demo
from ._schema import check_pdm
from .exceptions import EmptyStyleError, InvalidDemonstrationError, InvalidParameterError

__all__ = ["PointDistributionModel", "crop_to_onset"]

_log = logging.getLogger(__name__)


def crop_to_onset(t: np.ndarray, x: np.ndarray, onset_fraction: float) -> tuple[np.ndarray,
                                                                               np.ndarray]:
    """Drop the still lead-in of a demonstration.

    Keeps from the last sample before the speed first exceeds ``onset_fraction`` × peak
    speed, and returns (t − t_onset, x) from that sample on.
    """
    if onset_fraction <= 0.0:
        return t - t[0], x
    speed = np.linalg.norm(np.gradient(x, t, axis=0), axis=1)
    moving = np.flatnonzero(speed > onset_fraction * speed.max())
    i0 = max(int(moving[0]) - 1, 0) if moving.size else 0
    i0 = min(i0, len(t) - 2)
    return t[i0:] - t[i0], x[i0:]


class PointDistributionModel:
    """Cluster demonstrations into styles and compute their principal trajectories.

    Args:
        n_styles: Number of clusters M ≥ 1 (default 2).
        n_points: Points per resampled trajectory (default 200).
        n_components: PCA components kept (default 2; clustering uses the first two).
        onset_fraction: Crop samples before the speed exceeds this fraction of the peak speed
            (default 0.02; 0 disables cropping).
        seed: Seed of k-means (default 0).
        n_init: k-means restarts (default 4).

    Attributes (after :meth:`fit`):
        labels_: Style of each demonstration, shape (n,); styles are numbered in the order of
            their mean first principal component.
        embedding_: PCA coordinates of the demonstrations, shape (n, n_components).
        explained_variance_ratio_: Shape (n_components,).
        common_start_: The common start, shape (D,).
        principal_trajectories_: One ``(t, x)`` per style, t (n_points,), x (n_points, D).
    """

    def __init__(
        self,
        n_styles: int = 2,
        n_points: int = 200,
        n_components: int = 2,
        onset_fraction: float = 0.02,
        seed: int = 0,
        n_init: int = 4,
    ) -> None:
        if int(n_styles) != n_styles or n_styles < 1:
            raise InvalidParameterError(f"n_styles must be an integer >= 1, got {n_styles!r}")
        if int(n_points) != n_points or n_points < 4:
            raise InvalidParameterError(f"n_points must be an integer >= 4, got {n_points!r}")
        if int(n_components) != n_components or n_components < 2:
            raise InvalidParameterError(
                f"n_components must be an integer >= 2, got {n_components!r}")
        if not 0.0 <= onset_fraction < 1.0:
            raise InvalidParameterError(f"onset_fraction must be in [0, 1), got {onset_fraction}")
        self.n_styles = int(n_styles)
        self.n_points = int(n_points)
        self.n_components = int(n_components)
        self.onset_fraction = float(onset_fraction)
        self.seed = int(seed)
        self.n_init = int(n_init)

    def _prepare(self, demos: Sequence[tuple[object, object]]) -> tuple[np.ndarray, np.ndarray,
                                                                        np.ndarray]:
        """Validate, crop and resample demos.

        Returns shapes (n, P, D) (not yet translated), durations (n,), starts (n, D).
        """
        if len(demos) == 0:
            raise InvalidDemonstrationError("no demonstrations given")
        s = np.linspace(0.0, 1.0, self.n_points)
        out, durations, dims = [], [], None
        for i, demo in enumerate(demos):
            if len(demo) != 2:
                raise InvalidDemonstrationError(f"demonstration {i}: expected a (t, x) pair")
            t, x = as_demo(demo[0], demo[1], f"demonstration {i}")
            if dims is None:
                dims = x.shape[1]
            elif x.shape[1] != dims:
                raise InvalidDemonstrationError(
                    f"demonstration {i} has {x.shape[1]} DoFs, demonstration 0 has {dims}")
            t, x = crop_to_onset(t, x, self.onset_fraction)
            out.append(CubicSpline(t / t[-1], x, axis=0)(s))
            durations.append(t[-1])
        arr = np.stack(out)
        return arr, np.array(durations), arr[:, 0, :].copy()

    def fit(self, demos: Sequence[tuple[object, object]]) -> PointDistributionModel:
        """Cluster ``demos`` (a list of ``(t, x)``, t (T,), x (T, D)) into styles."""
        trajs, durations, starts = self._prepare(demos)
        n = trajs.shape[0]
        if n < self.n_styles:
            raise EmptyStyleError(
                f"{n} demonstrations cannot fill n_styles={self.n_styles} styles")
        self.common_start_ = starts.mean(axis=0)
        shapes = trajs - starts[:, None, :] + self.common_start_
        X = shapes.reshape(n, -1)
        n_comp = min(self.n_components, n, X.shape[1])
        self.pca_ = PCA(n_components=n_comp, random_state=self.seed).fit(X)
        emb = self.pca_.transform(X)
        if n_comp < 2:
            raise InvalidDemonstrationError(f"PCA needs at least 2 demonstrations, got {n}")
        km = KMeans(n_clusters=self.n_styles, n_init=self.n_init, random_state=self.seed)
        raw = km.fit_predict(emb[:, :2])
        counts = np.bincount(raw, minlength=self.n_styles)
        if np.any(counts == 0):
            empty = int(np.flatnonzero(counts == 0)[0])
            raise EmptyStyleError(f"style {empty} has no member demonstration")
        order = np.argsort([emb[raw == k, 0].mean() for k in range(self.n_styles)])
        relabel = np.empty(self.n_styles, dtype=int)
        relabel[order] = np.arange(self.n_styles)
        self.labels_ = relabel[raw]
        self.embedding_ = emb
        self.explained_variance_ratio_ = self.pca_.explained_variance_ratio_.copy()
        self.pca_mean_ = self.pca_.mean_.copy()
        self.pca_components_ = self.pca_.components_.copy()
        self.principal_trajectories_ = []
        for k in range(self.n_styles):
            members = self.labels_ == k
            mean_x = shapes[members].mean(axis=0)
            mean_t = np.linspace(0.0, float(durations[members].mean()), self.n_points)
            self.principal_trajectories_.append((mean_t, mean_x))
        _log.info(
            "PDM: %d demonstrations, %d styles (sizes %s), first two components explain %.2f %%",
            n, self.n_styles, np.bincount(self.labels_).tolist(),
            100 * self.explained_variance_ratio_[:2].sum())
        return self

    def transform(self, demos: Sequence[tuple[object, object]]) -> np.ndarray:
        """PCA coordinates, shape (n, n_components), of trajectories.

        They are cropped, resampled and translated to the common start as in :meth:`fit`
        (e.g. reproduced trajectories for the paper's Figure 9).
        """
        if not hasattr(self, "pca_components_"):
            from .exceptions import NotFittedError

            raise NotFittedError("PointDistributionModel is not fitted: call fit(demos) first")
        trajs, _, starts = self._prepare(demos)
        shapes = trajs - starts[:, None, :] + self.common_start_
        if shapes.shape[1:] != (self.n_points, self.common_start_.shape[0]):
            raise InvalidDemonstrationError("trajectories do not match the fitted DoFs")
        return (shapes.reshape(shapes.shape[0], -1) - self.pca_mean_) @ self.pca_components_.T

    def to_dict(self) -> dict:
        """Plain-data form of the fitted model (what :meth:`transform` needs, and the results)."""
        return {
            "n_styles": self.n_styles, "n_points": self.n_points,
            "n_components": self.n_components, "onset_fraction": self.onset_fraction,
            "seed": self.seed, "n_init": self.n_init,
            "labels": self.labels_.tolist(), "embedding": self.embedding_.tolist(),
            "explained_variance_ratio": self.explained_variance_ratio_.tolist(),
            "common_start": self.common_start_.tolist(), "pca_mean": self.pca_mean_.tolist(),
            "pca_components": self.pca_components_.tolist(),
            "principal_trajectories": [[t.tolist(), x.tolist()]
                                       for t, x in self.principal_trajectories_],
        }

    @classmethod
    def from_dict(cls, data: dict) -> PointDistributionModel:
        """Inverse of :meth:`to_dict`.

        Raises:
            ModelFileError: on a missing field, a wrong type, a NaN or inf or inconsistent
                array shapes, naming the field.
        """
        check_pdm(data)
        pdm = cls(data["n_styles"], data["n_points"], data["n_components"],
                  data["onset_fraction"], data["seed"], data["n_init"])
        pdm.labels_ = np.array(data["labels"], dtype=int)
        pdm.embedding_ = np.array(data["embedding"], dtype=float)
        pdm.explained_variance_ratio_ = np.array(data["explained_variance_ratio"], dtype=float)
        pdm.common_start_ = np.array(data["common_start"], dtype=float)
        pdm.pca_mean_ = np.array(data["pca_mean"], dtype=float)
        pdm.pca_components_ = np.array(data["pca_components"], dtype=float)
        pdm.principal_trajectories_ = [(np.array(t, dtype=float), np.array(x, dtype=float))
                                       for t, x in data["principal_trajectories"]]
        return pdm
