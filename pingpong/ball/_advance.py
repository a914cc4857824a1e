"""Ball physics: flight with drag and Magnus lift, table, net and paddle rebounds.

The state of a ball is a vector ``x = [p_WB (3), v_WB_W (3), w_WB (3)]`` of shape (9,), in
metres, m/s and rad/s, frame W (origin at the centre of the table surface, x across, y along the
length toward the opponent, z up). Batched functions take states of shape (N, 9).

Flight: ``a = g - k_d |v| v + k_m w x v`` (spin is constant in flight). Rebounds are impulse
models of the Nakashima et al. (2010) type: normal restitution and Coulomb friction at the contact
point, capped by the rolling condition of a thin spherical shell (I = 2/3 m r^2), so neither a
table nor a paddle rebound can add energy (in the frame of the rebounding surface).
"""

from __future__ import annotations

import math

import numpy as np

from . import _table as table
from ._records_check import check_flight_input
from ._spin_source import DEEPMIND_MUJOCO, convert_deepmind_spin, spin_source
from ._step_kernel import NET, paddle_contact_row, step_rows_kernel
from ._table import (
    STATE_KEYS,
    BallEvent,
    BallModelError,
    BallParams,
    PaddleMotion,
    RolloutResult,
)


def advance(
    X: np.ndarray,
    h: float,
    params: BallParams,
    alive: np.ndarray,
    t0: float = 0.0,
    events: list[BallEvent] | None = None,
    paddle: PaddleMotion | None = None,
    paddle_dt0: float = 0.0,
) -> np.ndarray:
    """Advance ball states by one (sub-)step with table, net, floor and paddle contacts.

    Each moving row is one `pingpong.ball._step_kernel.step_row` (compiled): table bounces
    located inside the step (only inside the table rectangle, at z = radius), a ball crossing
    the net plane below its top stopped (net event), a ball reaching the floor stopped. With
    ``paddle`` (only for N = 1) the swept ball-versus-blade-plane test
    (`pingpong.ball._step_kernel.paddle_contact_row`) finds the crossing time inside the step,
    so a fast paddle cannot pass through the ball.

    Args:
        X: States, shape (N, 9); not modified.
        h: Step, s.
        params: Coefficients.
        alive: Flags of moving balls, shape (N,) bool; updated in place (net/floor stop a ball).
        t0: Time at the step start, s (for event time stamps).
        events: If given, events are appended (with the row index of the ball).
        paddle: Paddle motion at ``t0 - paddle_dt0`` (constant spatial velocity over the step).
        paddle_dt0: Time since the paddle pose was sampled, s.

    Returns:
        States after the step, shape (N, 9).

    """
    phys = table.ball_phys(params)
    X = np.ascontiguousarray(X, dtype=float)
    moving = np.ascontiguousarray(alive, dtype=bool)
    Xn, ev = step_rows_kernel(X, float(h), moving, phys)
    if events is not None:
        for row in np.flatnonzero(~np.isnan(ev[:, 0]) | (ev[:, 4] > 0.0)):
            _record(events, ev[row], Xn[row], t0, int(row))
    alive[:] = moving
    if paddle is not None and alive[0]:
        contact = np.empty(7)
        xn = Xn[0:1].copy()
        if paddle_contact_row(X[0:1], xn, float(h), float(paddle_dt0), _c(paddle.p_WP),
                              _c(paddle.v_WP_W), _c(paddle.R_WP), _c(paddle.w_WP_W), phys,
                              contact):
            Xn[0] = xn[0]
            if events is not None:
                events.append(BallEvent("paddle", t0 + float(contact[0]), contact[4:7].copy(),
                                        contact[1:3].copy(),
                                        "forehand" if contact[3] > 0.0 else "backhand"))
    return Xn


def _c(a: np.ndarray) -> np.ndarray:
    """A float64 C-contiguous array (the kernels' layout)."""
    return np.ascontiguousarray(a, dtype=float)


def _record(events: list[BallEvent], ev: np.ndarray, xn: np.ndarray, t0: float,
            row: int) -> None:
    """Append the events of one row's step (`step_row`'s ``ev`` (6,), its end state xn (9,))."""
    if not np.isnan(ev[0]):
        events.append(BallEvent("table", t0 + float(ev[0]), ev[1:4].copy(), row=row))
    if ev[4] > 0.0:
        kind = "net" if ev[4] == NET else "floor"
        events.append(BallEvent(kind, t0 + float(ev[5]), xn[0:3].copy(), row=row))


def state_from_record(state: dict, params: BallParams | None = None) -> np.ndarray:
    """Convert one ball-state record to a state vector in the project's flight model.

    A record whose ``spin_source`` is ``deepmind_mujoco`` (the default) has its spin converted
    so that it keeps its recorded flight (`pingpong.ball.convert_deepmind_spin`); a
    ``measured`` spin is used as is.

    Args:
        state: Dict with the keys of `STATE_KEYS` (m, m/s, rad/s, frame W), optionally
            ``spin_source``.
        params: The ball model the spin is converted for (defaults if None).

    Returns:
        State [p, v, w], shape (9,).

    Raises:
        BallModelError: A key is missing, a value is not a finite number, or the spin source
            is neither of the two.

    """
    x = np.empty(9)
    for i, key in enumerate(STATE_KEYS):
        if key not in state:
            raise BallModelError(f"ball state is missing field {key!r} (id {state.get('id')!r})")
        try:
            x[i] = float(state[key])
        except (TypeError, ValueError) as err:
            raise BallModelError(
                f"ball state field {key!r} is not a number: {state[key]!r}"
            ) from err
        if not math.isfinite(x[i]):
            raise BallModelError(f"ball state field {key!r} is not finite: {state[key]!r}")
    if spin_source(state) == DEEPMIND_MUJOCO:
        return convert_deepmind_spin(x, params or BallParams())
    return x


def simulate(
    x0: np.ndarray,
    duration: float,
    dt: float,
    params: BallParams | None = None,
    until_event: bool = False,
) -> tuple[np.ndarray, np.ndarray, list[BallEvent]]:
    """Simulate one ball (no paddle) on the integer time grid t_i = i dt.

    Args:
        x0: Initial state, shape (9,).
        duration: Simulated time, s (>= 0).
        dt: Output step, s (> 0); each step uses ceil(dt / max_substep) RK4 sub-steps.
        params: Coefficients (defaults if None).
        until_event: Stop after the step of the first event (a table bounce, the net or the
            floor): T is then that step's index + 1; the states and events up to it are the
            same bits as without.

    Returns:
        (t (T,), states (T, 9), events), with T = round(duration / dt) + 1 (or fewer, with
        ``until_event``).

    Raises:
        BallModelError: Invalid state (shape, finiteness), duration, dt, coefficients, or more
            than ``MAX_STEPS`` steps.

    """
    params = params or BallParams()
    params.validate()
    check_flight_input(x0, duration, dt)
    n_steps = int(round(duration / dt))
    n_sub = max(1, int(math.ceil(dt / params.max_substep - 1e-9)))
    h = dt / n_sub
    t = np.arange(n_steps + 1) * dt
    states = np.empty((n_steps + 1, 9))
    X = np.asarray(x0, float).reshape(1, 9).copy()
    states[0] = X[0]
    alive = np.ones(1, dtype=bool)
    events: list[BallEvent] = []
    for i in range(n_steps):
        for j in range(n_sub):
            X = advance(X, h, params, alive, t0=i * dt + j * h, events=events)
        states[i + 1] = X[0]
        if until_event and events:
            return t[:i + 2], states[:i + 2], events
    return t, states, events


def rollout(
    state: dict, duration: float, dt: float, params: BallParams | None = None
) -> RolloutResult:
    """Fly one recorded ball state with no robot in the scene (contract 5).

    Args:
        state: One record of the rally file format (keys pos_*, vel_*, w_vel_*; frame W).
        duration: Simulated time, s.
        dt: Output step, s; the grid is t_i = i dt for i = 0..round(duration / dt).
        params: Coefficients (defaults if None).

    Returns:
        `RolloutResult` (t (T,), p (T, 3) m in W, bounces [(t, p (3,))]); unpacks as a tuple.

    """
    t, states, events = simulate(state_from_record(state, params), duration, dt, params)
    bounces = [(e.t, e.p_WB) for e in events if e.kind == "table"]
    return RolloutResult(t, states[:, 0:3].copy(), bounces)
