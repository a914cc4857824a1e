"""The ball advanced outside the diagram, between the simulator's stops, on the paddle's log.

The ball does not act on the arm: between two camera captures the arm follows a reference that
changes only at a capture. So `StrikeSimulation` simulates the robot alone from one capture to
the next, with no Python in its steps, and `IntervalBall` then applies the ball's periodic
updates at the plant steps in between: `pingpong.ball.BallPeriod.step` on the paddle's pose and
spatial velocity at each step's start, which come from the plant's logged state through the
plant's own kinematics. At each step's end it asks whether the run ends there (its
`StopTest`). A rally's two robots (`pingpong.rally.RallySimulation`) are the same: the ball
acts on neither, and it flies toward one paddle at a time, chosen by its velocity along y.

Periods in which the paddle cannot reach the ball are flown in one compiled call
(`_quiet_periods`: ``BallPeriod.free_flight``'s flight, with the paddle's reach bound); the
others, near the paddle, step by step in Python.

The order of a discrete-time simulation, kept here: the updates due at a step's start (the
ball's and the camera's capture) read the state as it was at that time; a logger's sample at
t_n holds the state after the updates of the steps before t_n; the stop test runs after every
step, the partial steps that end at a capture included.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Protocol

import numba
import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialVelocity
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import RigidBody
from pydrake.systems.framework import Context
from pydrake.systems.primitives import VectorLogSink

from pingpong.ball import BallEvent, BallParams, BallPeriod, free_flight_kernel
from pingpong.robot import PaddleBound, clear_kernel, paddle_bound, paddle_clear

__all__ = ["IntervalBall", "StopTest"]

_NO_PADDLE = lambda v_y: None  # noqa: E731  (a `PaddleReader` of no paddle)
#: Paddle i's (p_ref (3,) [m] in W, x_ref [q, v]) for `paddle_clear` in an interval, or None.
Reference = Callable[[int], tuple[np.ndarray, np.ndarray] | None]
_ZERO3 = np.zeros(3)
_EYE3 = np.eye(3)

class StopTest(Protocol):
    """Whether the run ends at a step's end, and when only the ball's height along y can end it."""

    def __call__(self, t: float, events: list[BallEvent], x_ball: np.ndarray) -> str | None:
        """The reason the run ends at time t [s] with these events and state (9,), or None."""

    def passed_below(self, events: list[BallEvent]) -> float | None:
        """The y below which alone the run ends, with these events (None: not only then).

        y_pass [m] if the run ends at a step's end exactly when the ball's y < y_pass.
        """


@numba.njit(cache=True, nogil=True)
def _quiet_periods(xd: np.ndarray, data: np.ndarray, times: np.ndarray, n: int, t_stop: float,
                   y_pass: float, n_sub: int, h: float, phys: tuple, period: float,
                   reach: float, center0: np.ndarray, axes_W: np.ndarray,
                   prismatic_q: np.ndarray, prismatic_v: np.ndarray, revolute_q: np.ndarray,
                   revolute_v: np.ndarray, revolute_r: np.ndarray, radius: float,
                   p_ref: np.ndarray, x_ref: np.ndarray, toward: int, zero3: np.ndarray,
                   eye3: np.ndarray, states: np.ndarray) -> tuple[int, np.ndarray]:
    """The periods from sample n on that `IntervalBall._apply` would fly clear of the paddle.

    Applies them while the period's step ends at a plant sample before t_stop, the ball
    moves, `clear_kernel` holds, the flight is uneventful and leaves y >= y_pass (the stop
    test passes); records each state before its period in the rows of ``states``. Returns
    the first sample not applied and the state then. With two paddles (``toward`` 0 or 1,
    the one the bound is of; -1: one paddle) it stops where the ball would fly toward the
    other (its velocity along y of W > 0 for paddle 1).
    """
    x = xd.copy()
    start = n
    while n + 1 < times.shape[0] and times[n + 1] < t_stop and x[9] > 0.5:
        if toward >= 0 and (x[4] > 0.0) != (toward == 1):
            break
        if not clear_kernel(x[0:3], x[3:6], data[:, n], center0, axes_W, prismatic_q,
                            prismatic_v, revolute_q, revolute_v, revolute_r, radius, period,
                            reach, p_ref, x_ref):
            break
        nxt = free_flight_kernel(x, n_sub, h, phys, 0, zero3, zero3, eye3, zero3)
        if nxt.shape[0] == 0 or not nxt[1] >= y_pass:
            break
        for i in range(9):  # (elementwise: a slice assignment compiles numba's error message)
            states[n - start, i] = x[i]
        x = nxt
        n += 1
    return n, x


@dataclasses.dataclass
class _Paddle:
    """One robot's paddle as the ball sees it: its plant, body, state log and place in W."""

    plant: MultibodyPlant
    body: RigidBody
    log: VectorLogSink
    X_WF: RigidTransform | None  # the plant's world frame F in W (None: F is W)
    scratch: Context
    bound: PaddleBound | None  # (in W)

    def reference(self, x_ref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(p_WP (3,) [m] in W of the paddle's origin at the plant's state x_ref, x_ref)."""
        self.plant.SetPositionsAndVelocities(self.scratch, x_ref)
        p = np.array(self.plant.EvalBodyPoseInWorld(self.scratch, self.body).translation())
        if self.X_WF is not None:
            p = self.X_WF.rotation().matrix() @ p + self.X_WF.translation()
        return p, x_ref

    def reading(self, x_plant: np.ndarray) -> tuple[RigidTransform, SpatialVelocity]:
        """X_WP and V_WP at the plant's state x_plant (what `PaddleSelector` gives)."""
        self.plant.SetPositionsAndVelocities(self.scratch, x_plant)
        X_FP = self.plant.EvalBodyPoseInWorld(self.scratch, self.body)
        V_FP_F = self.plant.EvalBodySpatialVelocityInWorld(self.scratch, self.body)
        if self.X_WF is None:
            return X_FP, V_FP_F
        return self.X_WF @ X_FP, V_FP_F.Rotate(self.X_WF.rotation())


class IntervalBall:
    """One ball advanced after each of the simulator's intervals (see the module docstring).

    Args:
        plant: The robot's plant (finalized); its state is logged by ``state_log``.
        paddle: The paddle body.
        params: Ball coefficients.
        time_step: The plant's step [s] (the ball's period).
        state_log: The logger of the plant's state [q, v], sampled every plant step.
        second: A second robot's paddle (a rally): its plant (built in its own frame F), paddle
            body, state log (sampled at the same steps) and X_WF. The ball flies toward it
            while its velocity along y of W is > 0 (`pingpong.ball.BallSystem`'s choice), and
            toward the first otherwise.
    """

    def __init__(self, plant: MultibodyPlant, paddle: RigidBody, params: BallParams,
                 time_step: float, state_log: VectorLogSink,
                 second: tuple[MultibodyPlant, RigidBody, VectorLogSink, RigidTransform]
                 | None = None) -> None:
        self.period = BallPeriod(params, time_step)
        self._paddles = [_new_paddle(plant, paddle, state_log, None)]
        if second is not None:
            self._paddles.append(_new_paddle(*second))
        self._reach = float(params.radius + params.paddle_radius)  # m
        self.reset(np.zeros(9))

    def reset(self, x0: np.ndarray) -> None:
        """Start a ball at time 0 in state x0 (9,) [p_WB m, v_WB_W m/s, w_WB rad/s]."""
        self._xd = np.concatenate([np.asarray(x0, float), [1.0]])
        self.events: list[BallEvent] = []
        self.states: list[np.ndarray] = []  # the state (9,) at each plant sample time
        self._n = 0  # the plant samples whose period is applied
        self.t_end: float | None = None  # the time the run ended at (a stop test's)
        self.reason: str | None = None
        self._t = 0.0  # the last step end tested [s]

    @property
    def state(self) -> np.ndarray:
        """The ball's state now [p_WB m, v_WB_W m/s, w_WB rad/s], shape (9,)."""
        return self._xd[0:9].copy()

    def start(self, stop: StopTest) -> bool:
        """The monitor's test at time 0 (the simulator's initialisation): whether it ends."""
        self.states.append(self.state)
        return self._ended(0.0, stop)

    def advance(self, root: Context, t_stop: float, stop: StopTest) -> bool:
        """Apply the periods that start before t_stop [s]; test each step's end up to it.

        Call after the simulator reached t_stop. Returns whether the run ended (at `t_end`,
        for `reason`), in which case the simulator ran past the end by at most this interval.
        """
        logs = [paddle.log.FindLog(root) for paddle in self._paddles]
        times = logs[0].sample_times()
        data = [log.data() for log in logs] if times.size > self._n else None
        reference = self._references(data)
        self._quiet(times, data, t_stop, stop, reference)
        ends = [float(t) for t in times[self._n:] if self._t < t < t_stop]
        for tau in (*ends, t_stop):
            while self._n < times.size and times[self._n] < tau:
                self._apply(float(times[self._n]), [d[:, self._n] for d in data], reference)
            if self._n < times.size and times[self._n] == tau and len(self.states) == self._n:
                self.states.append(self.state)  # the sample at tau, before its period
            if self._ended(tau, stop):
                return True
        return False

    def _references(self, data: list[np.ndarray] | None) -> Reference:
        """Paddle i's reference for this interval, computed when first asked for.

        (`_Paddle.reference` at the next sample's plant state; None without a sample or a
        bound.)
        """
        n, cache = self._n, {}

        def reference(i: int) -> tuple[np.ndarray, np.ndarray] | None:
            if i not in cache:
                paddle = self._paddles[i]
                cache[i] = (None if data is None or paddle.bound is None
                            else paddle.reference(data[i][:, n].copy()))
            return cache[i]

        return reference

    def _toward(self, v_y: float) -> int:
        """The paddle the ball flies toward at velocity v_y [m/s] along y of W."""
        return 1 if v_y > 0.0 and len(self._paddles) > 1 else 0

    def _quiet(self, times: np.ndarray, data: list[np.ndarray] | None, t_stop: float,
               stop: StopTest, reference: Reference) -> None:
        """`_quiet_periods` from the next sample, where the stop test allows."""
        y_pass = stop.passed_below(self.events)
        i = self._toward(float(self._xd[4]))
        bound = self._paddles[i].bound
        if bound is None or y_pass is None or data is None or self._n + 1 >= times.size:
            return
        recorded = len(self.states) - self._n  # (1: sample n's state, at a stop there)
        period = self.period
        states = np.empty((times.size - self._n, 9))
        n, xd = _quiet_periods(
            self._xd, data[i], times, self._n, t_stop, y_pass, period.n_sub, period.h,
            period.coefficients, period.time_step, self._reach, bound.center0, bound.axes_W,
            bound.prismatic_q, bound.prismatic_v, bound.revolute_q, bound.revolute_v,
            bound.revolute_r, bound.radius, *reference(i), i if len(self._paddles) > 1 else -1,
            _ZERO3, _EYE3, states)
        if n > self._n:
            self.states.extend(states[recorded:n - self._n])
            self._n, self._xd, self._t = n, xd, float(times[n])

    def _apply(self, t: float, x_plants: list[np.ndarray], reference: Reference) -> None:
        """The period from plant sample t [s] with the plants' states x_plants [q, v] there.

        A moving ball the paddle it flies toward cannot reach in the period
        (`pingpong.robot.paddle_clear`) is flown without the paddle's pose:
        `BallPeriod.free_flight` gives `BallPeriod.step`'s state then (the paddle's tests only
        decide whether it may touch). Otherwise, or where that flight is not uneventful, the period
        is `BallPeriod.step` on the paddle's pose and velocity from the plant's kinematics
        (computed when first asked for).
        """
        if len(self.states) == self._n:
            self.states.append(self.state)
        self._n += 1
        xd = self._xd
        i = self._toward(float(xd[4]))
        bound = self._paddles[i].bound
        if (xd[9] > 0.5 and bound is not None
                and paddle_clear(bound, xd, x_plants[i], self.period.time_step, self._reach,
                                 reference(i))):
            x_next = self.period.free_flight(xd, _NO_PADDLE)
            if x_next.shape[0]:
                self._xd = x_next
                return
        readings: dict[int, tuple[RigidTransform, SpatialVelocity]] = {}

        def paddle(v_y: float) -> tuple[RigidTransform, SpatialVelocity]:
            k = self._toward(v_y)
            if k not in readings:
                readings[k] = self._paddles[k].reading(x_plants[k])
            return readings[k]

        self._xd, events = self.period.step(xd, t, paddle)
        self.events.extend(events)

    def _ended(self, t: float, stop: StopTest) -> bool:
        self._t = t
        reason = stop(t, self.events, self._xd[0:9])
        if reason is None:
            return False
        self.t_end, self.reason = t, reason
        return True


def _new_paddle(plant: MultibodyPlant, body: RigidBody, log: VectorLogSink,
                X_WF: RigidTransform | None) -> _Paddle:
    """A `_Paddle` with its scratch context and its bound expressed in W."""
    bound = paddle_bound(plant, body)
    if bound is not None and X_WF is not None:
        bound = bound.placed(X_WF.rotation().matrix(), X_WF.translation())
    return _Paddle(plant, body, log, X_WF, plant.CreateDefaultContext(), bound)
