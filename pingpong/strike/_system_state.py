"""The values a `StrikeSystem` keeps in its Context (immutable: copies of a state share them)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from pingpong._immutable import Immutable
from pingpong.perception import BallEstimator, CameraParams
from pingpong.robot import Face

from ._plan import StrikePlan
from ._strike_point import StrikePoint

__all__ = ["DRAW_CHUNK", "CameraDraws", "CameraState", "EstimateState", "PlanningState",
           "copy_generator"]


#: Captures whose random draws are taken from the generator at once.
DRAW_CHUNK = 32


@dataclasses.dataclass(frozen=True)
class CameraDraws:
    """The random draws of a run of captures, in `sample_camera`'s order for one sample each.

    Attributes:
        noise: The per-axis noise of each capture, shape (K, 1, 3) [m].
        outlier: Whether each is an outlier, shape (K, 1).
        error: Each one's outlier error, shape (1, 3) [m] for an outlier, (0, 3) otherwise.
        dropped: Whether each is dropped, shape (K, 1).
    """

    noise: np.ndarray
    outlier: np.ndarray
    error: tuple[np.ndarray, ...]
    dropped: np.ndarray

    @staticmethod
    def draw(rng: np.random.Generator, camera: CameraParams, count: int) -> CameraDraws:
        """The next ``count`` captures' draws from ``rng`` (advanced by them)."""
        noise, outlier, error, dropped = [], [], [], []
        for _ in range(count):  # (the calls and shapes of sample_camera, one sample)
            noise.append(rng.normal(0.0, camera.sigma, (1, 3)))
            outlier.append(rng.random(1) < camera.outlier_prob)
            error.append(rng.normal(0.0, camera.outlier_sigma, (int(outlier[-1].sum()), 3)))
            dropped.append(rng.random(1) < camera.dropout_prob)
        return CameraDraws(np.array(noise), np.array(outlier), tuple(error), np.array(dropped))

    def sample(self, k: int, t: float, p_WB: np.ndarray, camera: CameraParams
               ) -> tuple[float, np.ndarray]:
        """Capture k's (t_available [s], p_WB measured (3,) [m]) of the true p_WB at t [s].

        The arithmetic of `sample_camera`.
        """
        p = np.asarray(p_WB, float).reshape(1, 3)
        p = p + self.noise[k]
        outlier = self.outlier[k]
        p[outlier] += self.error[k]
        p[self.dropped[k]] = np.nan
        return float(t) + camera.latency, p[0]


@dataclasses.dataclass(frozen=True)
class CameraState(Immutable):
    """The camera's state: generator, phase [s], next capture index, undelivered samples.

    ``queue`` holds (t_available [s], t_capture [s], p_WB measured (3,) [m]) in capture order.
    ``draws`` holds the random draws of the captures to come, ``used`` of them taken; the
    generator continues after them.
    """

    rng: np.random.Generator
    phase: float
    index: int
    queue: tuple[tuple[float, float, np.ndarray], ...]
    draws: CameraDraws | None = None
    used: int = 0

    def next_time(self, t: float, period: float) -> float:
        """The first capture time after t [s] (captures every ``period`` [s])."""
        index = self.index
        while self.phase + index * period <= t:
            index += 1
        return self.phase + index * period

    def due(self, t: float, period: float) -> bool:
        """Whether the next capture is due at t [s] (it is taken at the first step from it)."""
        return t >= self.phase + self.index * period

    def captured(self, t: float, p_WB: np.ndarray, camera: CameraParams, period: float
                 ) -> tuple[CameraState, tuple[tuple[float, float, np.ndarray], ...]]:
        """The camera after its capture at t [s] of the true ball position p_WB (3,) [m].

        Returns:
            (the new state, with the samples not yet delivered; the samples delivered by t, as
            (t_available [s], t_capture [s], p_WB measured (3,) [m]) in capture order).
        """
        rng, draws, used = self.rng, self.draws, self.used
        if draws is None or used == len(draws.error):
            rng = copy_generator(rng)
            draws, used = CameraDraws.draw(rng, camera, DRAW_CHUNK), 0
        t_available, p_meas = draws.sample(used, t, p_WB, camera)
        queue = (*self.queue, (t_available, t, p_meas))
        n_due = 0
        while n_due < len(queue) and queue[n_due][0] <= t + 1e-9:
            n_due += 1
        index = self.index + 1
        while self.phase + index * period <= t:  # a step longer than the camera period
            index += 1
        return (CameraState(rng, self.phase, index, queue[n_due:], draws, used + 1),
                queue[:n_due])


@dataclasses.dataclass(frozen=True)
class EstimateState(Immutable):
    """The ball filter (never updated in place: an update works on a copy)."""

    estimator: BallEstimator


@dataclasses.dataclass(frozen=True)
class PlanningState(Immutable):
    """The plan being executed and what the next plans need.

    Attributes:
        plan: The plan in effect (None before the first of this ball).
        t_last: The last prediction's time [s].
        choice: The striking point chosen on the flight (``strike_point: flight``).
        t_first: The first prediction's time [s] (the stepping base reacts from then).
        hold: The previous ball's plan (a rally): the arm follows it, back to the ready
            posture, until this ball's first plan swings; the base starts from its stance.
        pending: A plan computed but not yet in effect, and the time it takes effect [s]
            (the planning latency and the actuation delay), or None.
        target: This ball's landing target (x, y, z) [m] in W (None: the planner's).
        postures: Impact postures (face, q (7,) [rad]) solved ahead of a plan
            (`pingpong.strike.PlanOutcome.posture`), for the next attempt only.
    """

    plan: StrikePlan | None
    t_last: float
    choice: StrikePoint | None = None
    t_first: float = math.inf
    hold: StrikePlan | None = None
    pending: tuple[float, StrikePlan] | None = None
    target: np.ndarray | None = None
    postures: tuple[tuple[Face, np.ndarray], ...] = ()

    def _due(self, t: float) -> bool:
        """A pending plan's time has come at t [s]."""
        return self.pending is not None and t >= self.pending[0] - 1e-12

    def active(self, t: float) -> StrikePlan | None:
        """The plan in effect at time t [s] (a pending plan once its time has come)."""
        return self.pending[1] if self._due(t) else self.plan

    def promoted(self, t: float) -> PlanningState:
        """This state with a pending plan whose time has come made the plan in effect."""
        if not self._due(t):
            return self
        return self.replaced(plan=self.pending[1], pending=None)

    def reference(self, t: float, ready: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The arm's [q, q-dot, q-double-dot] (21,) and the base's references at t [s].

        The base's is (6,), or (9,) with a lean (`StrikePlan.base_reference`). Before this
        ball's plan swings, the arm follows ``hold`` (if any: its return to the
        ready posture); the base follows the plan from its first instant. ``ready`` (21,) is
        the ready posture at rest.
        """
        plan = self.active(t)
        hold = self.hold
        if plan is None:
            if hold is None:
                return ready, np.zeros(6)
            return hold.reference(t), hold.base_reference(t)
        arm = (hold.reference(t) if hold is not None and t < plan.t_start
               else plan.reference(t))
        return arm, plan.base_reference(t)


def copy_generator(rng: np.random.Generator) -> np.random.Generator:
    """An independent generator continuing ``rng``'s stream (6x faster than a deep copy).

    The new bit generator is seeded with a constant (not from the OS's entropy, which takes
    more time than the rest of the copy), then given ``rng``'s state.
    """
    bit_generator = type(rng.bit_generator)(0)
    bit_generator.state = rng.bit_generator.state
    return np.random.Generator(bit_generator)
