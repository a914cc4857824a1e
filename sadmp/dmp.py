"""A single-trajectory DMP (paper §3, eq. 1–6) with a step API for goal changes."""

from __future__ import annotations

import numpy as np

from ._checks import as_demo, as_vector, finite_vector, positive
from ._learner import Learner
from ._schema import check_dmp
from .derivatives import derivatives
from .exceptions import InvalidDemonstrationError, InvalidParameterError, NotFittedError
from .system import DMPSystem, Rollout, forcing_fade
from .transformation import discretize, quintic, step

__all__ = ["DMP", "DMPRunner", "check_not_degenerate"]


def check_not_degenerate(x0: np.ndarray, goal: np.ndarray, what: str) -> None:
    """Raise if the start equals the goal in every DoF (there is no movement to scale)."""
    if np.array_equal(x0, goal):
        raise InvalidParameterError(
            f"{what}: start {x0.tolist()} equals goal {goal.tolist()} in every DoF"
        )


class DMP(Learner):
    """Multi-DoF discrete DMP; all DoFs share one canonical system.

    Args:
        n_kernels, K, D, alpha, overlap, final_velocity, learning, regularization,
        lms_iterations, smoothing: The equations' and the learning's options, as
            :class:`sadmp.StyleAdaptiveDMP` takes them (defaults: 30 kernels a DoF, K = 156.25,
            critical damping, u(τ) = 0.01, overlap 0.8, the paper's form, least squares with
            ridge 1e-8, finite-difference derivatives).
    """

    weights_: np.ndarray | None = None
    start_: np.ndarray | None = None
    goal_: np.ndarray | None = None
    goal_velocity_: np.ndarray | None = None
    duration_: float | None = None

    # -- learning ---------------------------------------------------------------------------
    def fit(self, t: object, x: object) -> DMP:
        """Learn the weights from one demonstration.

        Args:
            t: Time stamps (T,) in seconds, strictly increasing, any (non-uniform) spacing.
            x: Samples (T, D) (or (T,) for one DoF).

        Returns:
            ``self``.
        """
        t_arr, x_arr = as_demo(t, x)
        if np.array_equal(x_arr[0], x_arr[-1]):
            raise InvalidDemonstrationError(
                f"demonstration: start {x_arr[0].tolist()} equals goal {x_arr[-1].tolist()}"
            )
        self.system_ = self._create_system(x_arr.shape[1])
        self.weights_ = self._learn_weights(t_arr, x_arr)
        t0 = t_arr - t_arr[0]
        _, xd, _ = derivatives(t0, x_arr, self.smoothing)
        self.start_, self.goal_ = x_arr[0].copy(), x_arr[-1].copy()
        self.goal_velocity_ = xd[-1].copy()
        self.duration_ = float(t0[-1])
        return self

    def _fitted(self) -> DMPSystem:
        if self.system_ is None or self.weights_ is None:
            raise NotFittedError("DMP is not fitted: call fit(t, x) first")
        return self.system_

    @property
    def n_dims(self) -> int:
        """Number of DoFs D."""
        return self._fitted().n_dims

    # -- generation -------------------------------------------------------------------------
    def rollout(
        self,
        x0: object | None = None,
        goal: object | None = None,
        duration: float | None = None,
        dt: float = 0.002,
        *,
        v0: object | None = None,
        goal_velocity: object | None = None,
        extra_time: float = 0.0,
    ) -> Rollout:
        """Generate a trajectory (the paper's generalisation: g = g_new, x₀ = x_start, t = 0).

        Args:
            x0: Start (D,), default the demonstration's start.
            goal: Goal (D,), default the demonstration's goal.
            duration: τ in seconds, default the demonstration's duration.
            dt: Grid step in seconds (the grid is t_i = i·dt, i = 0..round(τ/dt)).
            v0: Start velocity (D,) in units/s, default 0.
            goal_velocity: Velocity at t = τ (final-velocity form only), default the
                demonstration's final velocity.
            extra_time: Integrate this much longer after τ, in seconds.

        Returns:
            :class:`~sadmp.system.Rollout` with arrays (T, D).

        Raises:
            InvalidParameterError: on a wrong shape, or a NaN or inf in ``x0``, ``goal``,
                ``v0``, ``goal_velocity``, ``duration`` or ``dt``, naming the argument.
        """
        system = self._fitted()
        d = system.n_dims
        x0 = self.start_ if x0 is None else as_vector(x0, d, "x0")
        goal = self.goal_ if goal is None else as_vector(goal, d, "goal")
        tau = self.duration_ if duration is None else positive(duration, "duration")
        if not self.final_velocity:
            check_not_degenerate(x0, goal, "rollout")
            if goal_velocity is not None:
                raise InvalidParameterError(
                    "goal_velocity needs the final-velocity form (DMP(final_velocity=True))"
                )
        gd = self.goal_velocity_ if goal_velocity is None else as_vector(
            goal_velocity, d, "goal_velocity")
        v0 = None if v0 is None else as_vector(v0, d, "v0")
        return system.rollout(self.weights_, x0, goal, tau, dt, v0=v0, goal_velocity=gd,
                              extra_time=extra_time)

    def start(
        self,
        x0: object | None = None,
        goal: object | None = None,
        duration: float | None = None,
        *,
        v0: object | None = None,
        goal_velocity: object | None = None,
    ) -> DMPRunner:
        """Begin a step-by-step execution that accepts goal changes (see :class:`DMPRunner`)."""
        system = self._fitted()
        d = system.n_dims
        return DMPRunner(
            system,
            self.weights_,
            self.start_ if x0 is None else as_vector(x0, d, "x0"),
            self.goal_ if goal is None else as_vector(goal, d, "goal"),
            self.duration_ if duration is None else positive(duration, "duration"),
            v0=None if v0 is None else as_vector(v0, d, "v0"),
            goal_velocity=self.goal_velocity_ if goal_velocity is None
            else as_vector(goal_velocity, d, "goal_velocity"),
        )

    # -- persistence ------------------------------------------------------------------------
    def to_dict(self) -> dict:
        """Plain-data form of the fitted model."""
        system = self._fitted()
        return {
            "system": system.to_dict(),
            "n_kernels": list(system.kernels.n_kernels),
            "overlap": self.overlap,
            "learning": self.learning,
            "regularization": self.regularization,
            "smoothing": self.smoothing,
            "weights": self.weights_.tolist(),
            "start": self.start_.tolist(),
            "goal": self.goal_.tolist(),
            "goal_velocity": self.goal_velocity_.tolist(),
            "duration": self.duration_,
        }

    @classmethod
    def from_dict(cls, data: dict) -> DMP:
        """Inverse of :meth:`to_dict`.

        Raises:
            ModelFileError: if ``data`` is inconsistent — a missing field, a wrong type, a
                NaN or inf, or an array whose shape disagrees with the DoF and kernel counts
                of ``system`` — naming the field.
        """
        check_dmp(data)
        system = DMPSystem.from_dict(data["system"])
        dmp = cls(data["n_kernels"], system.K, system.D, system.canonical.alpha,
                  overlap=data["overlap"], final_velocity=system.final_velocity,
                  learning=data["learning"], regularization=data["regularization"],
                  smoothing=data.get("smoothing"))
        dmp.system_ = system
        dmp.weights_ = np.array(data["weights"], dtype=float)
        dmp.start_ = np.array(data["start"], dtype=float)
        dmp.goal_ = np.array(data["goal"], dtype=float)
        dmp.goal_velocity_ = np.array(data["goal_velocity"], dtype=float)
        dmp.duration_ = float(data["duration"])
        return dmp


class DMPRunner:
    """Step-by-step DMP execution; the goal may change at any step.

    Each :meth:`step` is exact for an input linear over the step (same discretisation as
    rollouts), so stepping with a fixed goal reproduces :meth:`DMP.rollout` to rounding.

    Goal change semantics: the paper's form keeps x₀ and replaces g (the (g − x₀)u term keeps
    the acceleration bounded, "smooth scaling"); the final-velocity form re-plans its
    fifth-order target polynomial from the target's current state to the new goal and goal
    velocity over the remaining time (Mülling et al. 2013), so the position stays continuous.

    Args:
        system: The equations and kernels.
        weights: Shape (D, N).
        x0: Start (D,).
        goal: Goal (D,).
        duration: τ in seconds.
        v0: Start velocity (D,), default 0.
        goal_velocity: Final velocity at τ (final-velocity form), default 0.
    """

    def __init__(
        self,
        system: DMPSystem,
        weights: np.ndarray,
        x0: np.ndarray,
        goal: np.ndarray,
        duration: float,
        *,
        v0: np.ndarray | None = None,
        goal_velocity: np.ndarray | None = None,
    ) -> None:
        d = system.n_dims
        self.system = system
        self.weights = finite_vector(np.asarray(weights, dtype=float), "weights")
        self.x0 = as_vector(x0, d, "x0").copy()
        self.goal = as_vector(goal, d, "goal").copy()
        self.tau = positive(duration, "duration")
        self.t = 0.0
        self.x = self.x0.copy()
        self.xd = np.zeros(d) if v0 is None else as_vector(v0, d, "v0").copy()
        self.goal_velocity = (np.zeros(d) if goal_velocity is None
                              else as_vector(goal_velocity, d, "goal_velocity").copy())
        self._steps = 0
        self._t_target = 0.0
        if system.final_velocity:
            z = np.zeros_like(self.x0)
            self._target = quintic(self.x0, self.xd, z, self.goal, self.goal_velocity, z,
                                   self.tau)
        elif not system.final_velocity:
            check_not_degenerate(self.x0, self.goal, "DMPRunner")

    def _forcing(self, t: float) -> np.ndarray:
        u = self.system.canonical.phase(np.array([t]), self.tau)
        return self.system.kernels.forcing(u, self.weights)[0] * forcing_fade(t, self.tau)

    def _target_state(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        p, v, a = self._target.evaluate(np.array([t - self._t_target]))
        return p[0], v[0], a[0]

    def set_goal(self, goal: object, goal_velocity: object | None = None) -> None:
        """Change the goal (and, final-velocity form, the goal velocity) from now on."""
        d = self.x0.shape[0]
        new_goal = as_vector(goal, d, "goal")
        new_gd = self.goal_velocity if goal_velocity is None else as_vector(
            goal_velocity, d, "goal_velocity")
        if self.system.final_velocity:
            remaining = self.tau - self.t
            if remaining > 1e-9:
                p, v, a = self._target_state(self.t)
                self._target = quintic(p, v, a, new_goal, new_gd, np.zeros(d), remaining)
                self._t_target = self.t
            else:  # past τ: the target moves on from the new goal at the new velocity
                self._target = quintic(new_goal, new_gd, np.zeros(d), new_goal, new_gd,
                                       np.zeros(d), 1e-9)
                self._t_target = self.t
        self.goal, self.goal_velocity = new_goal, new_gd

    def step(
        self, dt: float, goal: object | None = None, goal_velocity: object | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Advance by ``dt`` seconds, optionally changing the goal first.

        Returns:
            (x, ẋ, ẍ) at the new time, each (D,).
        """
        dt = positive(dt, "dt")
        if goal is not None or goal_velocity is not None:
            self.set_goal(self.goal if goal is None else goal, goal_velocity)
        disc = discretize(self.system.K, self.system.D, self.tau, dt)
        t0, t1 = self.t, self._steps_time(dt)
        f0, f1 = self._forcing(t0), self._forcing(t1)
        if self.system.final_velocity:
            p, v, _ = self._target_state(t0)
            e, ed = step(disc, self.x - p, self.xd - v, f0, f1)
            p1, v1, a1 = self._target_state(t1)
            self.x, self.xd = p1 + e, v1 + ed
            r1, e1, ed1, acc_offset = f1, e, ed, a1
        else:
            u0, u1 = (self.system.canonical.phase(np.array([s]), self.tau)[0] for s in (t0, t1))
            r0 = f0 - u0 * (self.goal - self.x0)
            r1 = f1 - u1 * (self.goal - self.x0)
            e, ed = step(disc, self.x - self.goal, self.xd, r0, r1)
            self.x, self.xd = self.goal + e, ed
            e1, ed1, acc_offset = e, ed, 0.0
        self.t = t1
        K, D, tau = self.system.K, self.system.D, self.tau
        xdd = (K * (r1 - e1) - D * tau * ed1) / tau**2 + acc_offset
        return self.x.copy(), self.xd.copy(), xdd

    def _steps_time(self, dt: float) -> float:
        # Keep an integer step count so that t = n·dt exactly for a constant dt.
        self._steps += 1
        return self._steps * dt if abs(self.t - (self._steps - 1) * dt) < 1e-12 else self.t + dt
