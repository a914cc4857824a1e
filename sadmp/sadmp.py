"""Style-Adaptive DMP (the paper's SADMP, §4): PDM → shared-kernel DMPs → goal-to-style."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Unpack

import numpy as np

from . import stretch
from ._checks import as_demo, as_vector, candidates, finite_vector, goal_velocity_like, positive
from ._learner import Learner, LearnerOptions
from ._local import both_rollout, fit_local
from ._sadmp_dict import sadmp_from_dict, sadmp_to_dict
from .canonical import DEFAULT_ALPHA
from .derivatives import derivatives
from .dmp import check_not_degenerate
from .exceptions import InvalidParameterError, NotFittedError
from .generalize import (
    BANDWIDTHS,
    FRAMES,
    RIDGES,
    LocalBlend,
    LocalMixture,
    blended_weights,
    choose_n_styles,
    goal_scale,
    line_weights,
    scaled_coefficients,
)
from .pdm import PointDistributionModel, crop_to_onset
from .style import blend, style_coefficients
from .system import DEFAULT_K, DMPSystem, Rollout

__all__ = ["StyleAdaptiveDMP", "METHODS"]

#: Ways to choose the weights for a new goal: eq. 13 (``"sadmp"``), the paper's baseline of
#: the nearest principal goal (``"nearest"``), and two options of :mod:`sadmp.generalize`:
#: eq. 9–13 with one scaled distance (``"scaled"``), the blend of all demonstrations (``"local"``).
METHODS = ("sadmp", "nearest", "scaled", "local")

#: The options of :meth:`StyleAdaptiveDMP.generalizing`: the ones that generalized best to
#: held-out demonstrations in ``tests/benchmarks/bench_generalize.py`` (docs/generalization.md).
GENERALIZING = {"default_method": "local", "onset_fraction": 0.0, "local_frame": "line",
                "local_average": True, "local_space": "both"}


class StyleAdaptiveDMP(Learner):
    """Learn M styles from many demonstrations and blend them by the goal (eq. 13).

    Args:
        n_styles: M ≥ 2, number of styles (clusters) (default 2), or ``"auto"``: M in
            2..``max_styles`` by the silhouette criterion (:func:`sadmp.generalize.
            choose_n_styles`).
        n_kernels: N per DoF: an int, or one int per DoF (§4.2.1: DoFs may differ; every
            style of a DoF shares its kernels) (default 30).
        K: Spring constant (default 156.25).
        D: Damping (default ``None``: critical, 2√K).
        alpha: α of u(t) = exp(−α t/τ), τ the duration (default −ln 0.01).
        overlap: Kernel value at the neighbouring centre (default 0.8).
        final_velocity: Moving-target form arriving with a given velocity (default False).
        learning: ``"lstsq"`` (default) or ``"lms"`` (the paper's eq. 8).
        regularization: Ridge λ, relative (default 1e-8).
        lms_iterations: Iteration cap of ``learning="lms"`` (default 200000).
        n_points: PDM resampling points per trajectory (default 200).
        onset_fraction: PDM crop threshold (default 0.02).
        seed: Seed of the PDM's k-means (default 0).
        smoothing: Derivatives of the principal trajectories: ``None`` finite differences
            (default), ``"auto"`` or a penalty for a smoothing spline (noisy data).
        nearest_scale: Per-DoF divisors of the distance used by the ``"nearest"`` baseline,
            for DoFs in different units (default ``None``: plain Euclidean).
        default_method: The ``method`` of :meth:`rollout` and :meth:`weights_for` when none
            is given, one of :data:`METHODS` (default ``"sadmp"``, eq. 13).
        max_styles: Largest M of ``n_styles="auto"`` (default 6).
        local_ridges: Candidates for ρ of the ``"local"`` blend, chosen by leave-one-out
            with its bandwidth h among ``local_bandwidths`` (:class:`sadmp.generalize.
            LocalBlend`) (defaults :data:`sadmp.generalize.RIDGES`, ``BANDWIDTHS``).
        local_frame: How ``"local"`` moves the blended demonstrations to a new start and
            goal, one of :data:`sadmp.generalize.FRAMES`: ``"dmp"`` (default) or ``"line"``.
        local_average: ``"local"`` averages the (h, ρ) candidates by their leave-one-out
            errors (:class:`sadmp.generalize.LocalMixture`), not the best alone (default False).
        local_space: Where ``"local"`` blends (:data:`sadmp.stretch.SPACES`): DMP weights
            (``"weights"``, default), stretched demonstrations (``"trajectory"``) or both,
            averaged by their leave-one-out errors (``"both"``).

    Attributes (after :meth:`fit`):
        pdm_: The fitted :class:`~sadmp.pdm.PointDistributionModel`.
        principal_goals: g_k, shape (M, D).
        principal_weights_: w_k, shape (M, D, N).
        principal_durations_: shape (M,), seconds.
        principal_goal_velocities_: final velocities of the principal trajectories (M, D).
        start_: the common start x₀, shape (D,).
        n_styles_: M as fitted (the chosen one for ``n_styles="auto"``).
        demo_weights_: w_j of every demonstration on the same kernels, (n, D, N).
        demo_goal_velocities_: final velocities of the demonstrations, (n, D).
        demo_trajectories_: the demonstrations on normalised time, (n, n_points, D).
        local_: The ``"local"`` blend (goals g_j of the demonstrations and its bandwidth).
        goal_scale_: Per-DoF spread of the demonstrations' goals, (D,) (``"scaled"``).
    """

    def __init__(
        self,
        n_styles: int | str = 2,
        n_kernels: int | Sequence[int] = 30,
        K: float = DEFAULT_K,
        D: float | None = None,
        alpha: float = DEFAULT_ALPHA,
        *,
        n_points: int = 200,
        onset_fraction: float = 0.02,
        seed: int = 0,
        nearest_scale: Sequence[float] | None = None,
        default_method: str = "sadmp",
        max_styles: int = 6,
        local_ridges: Sequence[float] = RIDGES,
        local_bandwidths: Sequence[float] = BANDWIDTHS,
        local_frame: str = "dmp",
        local_average: bool = False,
        local_space: str = "weights",
        **options: Unpack[LearnerOptions],
    ) -> None:
        if n_styles != "auto" and (isinstance(n_styles, str) or int(n_styles) != n_styles
                                   or n_styles < 2):
            raise InvalidParameterError(
                f"n_styles must be an integer >= 2 or 'auto', got {n_styles!r}")
        if default_method not in METHODS:
            raise InvalidParameterError(
                f"default_method must be one of {METHODS}, got {default_method!r}")
        for name, value, known in (("local_frame", local_frame, FRAMES),
                                   ("local_space", local_space, stretch.SPACES)):
            if value not in known:
                raise InvalidParameterError(f"{name} must be one of {known}, got {value!r}")
        self.local_frame, self.local_space = local_frame, local_space
        self.local_average = bool(local_average)
        super().__init__(n_kernels, K, D, alpha, **options)
        self.n_styles = n_styles if n_styles == "auto" else int(n_styles)
        self.default_method = default_method
        self.max_styles = int(max_styles)
        self.local_ridges = candidates(local_ridges, "local_ridges")
        self.local_bandwidths = candidates(local_bandwidths, "local_bandwidths", allow_inf=True)
        self.n_points = n_points
        self.onset_fraction = onset_fraction
        self.seed = seed
        self.nearest_scale = None if nearest_scale is None else [float(v) for v in nearest_scale]
        if self.nearest_scale is not None and not all(v > 0 for v in self.nearest_scale):
            raise InvalidParameterError(f"nearest_scale must be > 0, got {nearest_scale!r}")
        self.local_: LocalBlend | LocalMixture | None = None

    @classmethod
    def generalizing(cls, **overrides: object) -> StyleAdaptiveDMP:
        """An unfitted model with the options that generalize best (:data:`GENERALIZING`).

        Every demonstration blended by the goal (``default_method="local"``, averaged over
        its leave-one-out candidates), stretched on normalised time (:mod:`sadmp.stretch`);
        :meth:`rollout` uses them unless told otherwise; ``method="sadmp"`` is still eq. 13.

        Args:
            **overrides: Any constructor argument, replacing the default or the option.
        """
        return cls(**{**GENERALIZING, **overrides})

    # -- learning ---------------------------------------------------------------------------
    def fit(self, demos: Sequence[tuple[object, object]]) -> StyleAdaptiveDMP:
        """PDM-cluster ``demos`` (list of ``(t, x)``, t (T,), x (T, D)) and learn each style.

        Returns:
            ``self``.
        """
        m = self.n_styles
        if m == "auto":
            pre = PointDistributionModel(2, self.n_points, 2, self.onset_fraction,
                                         self.seed).fit(demos)
            m = choose_n_styles(pre.embedding_, self.max_styles, self.seed)
        self.n_styles_ = int(m)
        self.pdm_ = PointDistributionModel(self.n_styles_, self.n_points, 2,
                                           self.onset_fraction, self.seed).fit(demos)
        n_dims = self.pdm_.common_start_.shape[0]
        self.system_ = self._create_system(n_dims)
        (self.principal_weights_, self.principal_goals_, self.principal_durations_,
         self.principal_goal_velocities_) = self._learn(self.pdm_.principal_trajectories_)
        self.start_ = self.pdm_.common_start_.copy()
        cropped = [crop_to_onset(*as_demo(t, x), self.onset_fraction) for t, x in demos]
        self.demo_weights_, goals, tau, self.demo_goal_velocities_ = self._learn(cropped)
        self.demo_starts_ = np.stack([x[0] for _, x in cropped])
        self.demo_trajectories_ = stretch.on_normalised_time(cropped, self.n_points)
        self.goal_scale_ = goal_scale(goals)
        self.local_ = None
        self._local_data = (goals, cropped, tau)  # the "local" blend is chosen when first used
        if self.default_method == "local":
            self._local()
        return self

    def _local(self) -> LocalBlend | LocalMixture:
        """The ``"local"`` blend (h, ρ by leave-one-out, or their average), found once."""
        if self.local_ is None:
            self.local_ = fit_local(self)
        return self.local_

    def _line(self) -> np.ndarray | None:
        """f_line's weights for ``local_frame="line"`` (:func:`~sadmp.generalize.line_weights`)."""
        if self.local_frame != "line":
            return None
        if self.__dict__.get("_line_weights") is None:
            self._line_weights = line_weights(self._fitted())
        return self._line_weights

    def _learn(self, trajectories: Sequence[tuple[np.ndarray, np.ndarray]]
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Weights (n, D, N), goals (n, D), durations (n,), final velocities (n, D)."""
        weights, goals, durations, goal_vel = [], [], [], []
        for t, x in trajectories:
            weights.append(self._learn_weights(t, x))
            goals.append(x[-1])
            durations.append(t[-1] - t[0])
            goal_vel.append(derivatives(t - t[0], x, self.smoothing)[1][-1])
        return np.stack(weights), np.stack(goals), np.array(durations), np.stack(goal_vel)

    def _fitted(self) -> DMPSystem:
        if self.system_ is None:
            raise NotFittedError("StyleAdaptiveDMP is not fitted: call fit(demos) first")
        return self.system_

    @property
    def principal_goals(self) -> np.ndarray:
        """Goals g_k of the principal trajectories, shape (M, D)."""
        self._fitted()
        return self.principal_goals_

    @property
    def n_dims(self) -> int:
        """D, the number of DoFs."""
        return self._fitted().n_dims

    # -- goal to style ----------------------------------------------------------------------
    def style_coefficients(self, goal: object) -> np.ndarray:
        """Eq. 13 coefficients per DoF, shape (D, M) (or (B, D, M) for goals (B, D)).

        The last single goal's coefficients are remembered (a planner asks for the weights
        and then for the coefficients of the same goal); a fresh copy is returned each time.
        """
        self._fitted()
        g = np.asarray(goal, dtype=float)
        G = np.asarray(self.principal_goals_)
        if g.ndim != 1:
            return style_coefficients(G, g)
        key = (g.tobytes(), G.dtype.str, G.shape, G.tobytes())
        last = self.__dict__.get("_last_coefficients")
        if last is None or last[0] != key:
            last = (key, style_coefficients(G, g))
            self._last_coefficients = last
        return last[1].copy()

    def blend_weights(self, goal: object) -> np.ndarray:
        """w_new of eq. 13, shape (D, N) (or (B, D, N) for goals (B, D))."""
        return blend(self.style_coefficients(goal), self.principal_weights_)

    def nearest_style(self, goal: object) -> np.ndarray:
        """Index of the principal goal nearest (Euclidean) to ``goal`` (D,) or goals (B, D)."""
        self._fitted()
        g = np.atleast_2d(finite_vector(np.asarray(goal, dtype=float), "goal"))
        diff = g[:, None, :] - self.principal_goals_[None]
        if self.nearest_scale is not None:
            diff = diff / np.asarray(self.nearest_scale)
        dist = np.linalg.norm(diff, axis=2)
        k = np.argmin(dist, axis=1)
        return k[0] if np.ndim(goal) == 1 else k

    def nearest_weights(self, goal: object) -> np.ndarray:
        """The paper's baseline: w_k of the nearest principal goal, (D, N) or (B, D, N)."""
        return self.principal_weights_[self.nearest_style(goal)]

    def scaled_coefficients(self, goal: object) -> np.ndarray:
        """``method="scaled"``: eq. 9–13 with one scaled distance over all DoFs, (D, M).

        See :func:`sadmp.generalize.scaled_coefficients`; (B, D, M) for goals (B, D).
        """
        self._fitted()
        return scaled_coefficients(self.principal_goals_, np.asarray(goal, dtype=float),
                                   self.goal_scale_)

    def local_coefficients(self, goal: object) -> np.ndarray:
        """``method="local"``: coefficients c_j of every demonstration, (n,) or (B, n).

        See :class:`sadmp.generalize.LocalBlend`: w_new = Σ_j c_j w_j.
        """
        self._fitted()
        return self._local().coefficients(np.asarray(goal, dtype=float))

    def weights_for(self, goal: object, method: str | None = None, x0: object | None = None
                    ) -> np.ndarray:
        """Weights for ``goal`` by ``method`` (one of :data:`METHODS`; None: the default).

        ``x0`` (default the common start) matters only to ``"local"`` with ``local_frame=
        "line"``. (``local_space="trajectory"`` rolls out no weights: these are the DMP's.)
        """
        method = self.default_method if method is None else method
        if method == "sadmp":
            return self.blend_weights(goal)
        if method == "nearest":
            return self.nearest_weights(goal)
        if method == "scaled":
            return blend(self.scaled_coefficients(goal), self.principal_weights_)
        if method == "local":
            x0 = self.start_ if x0 is None else np.asarray(x0, dtype=float)
            return blended_weights(self.local_coefficients(goal), x0, goal, self.demo_weights_,
                                   self.local_.goals, self.demo_starts_, self._line())
        raise InvalidParameterError(f"method must be one of {METHODS}, got {method!r}")

    def _coefficient_blend(self, goal: np.ndarray, values: np.ndarray, method: str) -> np.ndarray:
        """Blend per-style values (M, D) with the same rule as the weights."""
        if method == "nearest":
            return values[self.nearest_style(goal)]
        if method == "local":
            return np.einsum("...j,jd->...d", self.local_coefficients(goal),
                             self.demo_goal_velocities_)
        coeff = (self.scaled_coefficients(goal) if method == "scaled"
                 else self.style_coefficients(goal))
        return np.einsum("...dm,md->...d", coeff, values)

    # -- generation -------------------------------------------------------------------------
    def rollout(self, goal: object, x0: object | None = None, duration: float | None = None,
                dt: float = 0.002, *, method: str | None = None, v0: object | None = None,
                goal_velocity: object | None = None, extra_time: float = 0.0) -> Rollout:
        """A trajectory to ``goal`` (D,) in the blended style (or a batch for goals (B, D)).

        Args:
            goal: New goal g_new, shape (D,), or a batch (B, D).
            x0: Start (D,), default the common start of the demonstrations.
            duration: τ in seconds, default the mean principal duration.
            dt: Grid step in seconds.
            method: One of :data:`METHODS`: ``"sadmp"`` (eq. 13), ``"nearest"`` (the paper's
                baseline), ``"scaled"`` or ``"local"``; None: ``default_method``.
            v0: Start velocity in units/s (default 0).
            goal_velocity: Final-velocity form: velocity at τ, (D,) or (B, D); default the
                final velocities blended by the same coefficients as the weights.
            extra_time: Integrate this much longer after τ, in seconds.

        Returns:
            :class:`~sadmp.system.Rollout`, arrays (T, D) or (B, T, D).

        Raises:
            InvalidParameterError: on a wrong shape, or a NaN or inf in any argument, naming it.
        """
        system = self._fitted()
        d = system.n_dims
        g = np.asarray(goal, dtype=float)
        if g.ndim not in (1, 2) or g.shape[-1] != d:
            raise InvalidParameterError(f"goal must have shape ({d},) or (B, {d}), "
                                        f"got shape {g.shape}")
        finite_vector(g, "goal")
        x0 = self.start_ if x0 is None else as_vector(x0, d, "x0")
        tau = (float(self.principal_durations_.mean()) if duration is None
               else positive(duration, "duration"))
        method = self.default_method if method is None else method
        if method == "local" and self.local_space != "weights":
            if v0 is not None or goal_velocity is not None:
                raise InvalidParameterError("v0 and goal_velocity need local_space='weights'")
            if self.local_space == "trajectory":
                x = stretch.stretched_blend(self.local_coefficients(g), x0, g,
                                            self.demo_trajectories_)
                return stretch.stretched_rollout(x, tau, dt, extra_time)
            return both_rollout(self, g, x0, tau, dt, extra_time)
        w = self.weights_for(g, method, x0)
        if system.final_velocity:
            gd = (self._coefficient_blend(g, self.principal_goal_velocities_, method)
                  if goal_velocity is None else goal_velocity_like(goal_velocity, g))
        else:
            if goal_velocity is not None:
                raise InvalidParameterError("goal_velocity needs final_velocity=True")
            same = np.all(np.atleast_2d(g) == x0, axis=1)
            if np.any(same):
                check_not_degenerate(x0, np.atleast_2d(g)[int(np.argmax(same))], "rollout")
            gd = None
        v0 = None if v0 is None else as_vector(v0, d, "v0")
        return system.rollout(w, x0, g, tau, dt, v0=v0, goal_velocity=gd,
                              extra_time=extra_time)

    # -- persistence ------------------------------------------------------------------------
    def to_dict(self) -> dict:
        """Plain-data form of the fitted model."""
        return sadmp_to_dict(self)

    @classmethod
    def from_dict(cls, data: dict) -> StyleAdaptiveDMP:
        """Inverse of :meth:`to_dict`.

        Raises:
            ModelFileError: if ``data`` is inconsistent (:func:`sadmp._sadmp_dict.
                sadmp_from_dict`), naming the field.
        """
        return sadmp_from_dict(cls, data)
