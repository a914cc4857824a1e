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
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from pingpong.exceptions import PingpongError

__all__ = [
    "BallEvent",
    "BallModelError",
    "BallParams",
    "FLOOR_Z",
    "NET_HALF_LENGTH",
    "NET_HEIGHT",
    "PaddleMotion",
    "RolloutResult",
    "STATE_KEYS",
    "TABLE_HALF_LENGTH",
    "TABLE_HALF_WIDTH",
    "advance",
    "flight_derivative",
    "flight_jacobian",
    "impulse_rebound",
    "kinetic_energy",
    "paddle_rebound",
    "rk4_step",
    "rollout",
    "simulate",
    "state_from_record",
    "table_rebound",
]

TABLE_HALF_WIDTH: float = 0.7625  # m, half of 1.525 m (ITTF), along x
TABLE_HALF_LENGTH: float = 1.37  # m, half of 2.74 m (ITTF), along y
NET_HALF_LENGTH: float = 0.915  # m, half of the 1.83 m net (ITTF), along x, in the plane y = 0
NET_HEIGHT: float = 0.1525  # m above the table surface (ITTF)
FLOOR_Z: float = -0.76  # m, floor below the table surface (table height 0.76 m, ITTF)

#: Keys of one ball-state record (format of the DeepMind rally file), in state-vector order.
STATE_KEYS: tuple[str, ...] = (
    "pos_x", "pos_y", "pos_z", "vel_x", "vel_y", "vel_z", "w_vel_x", "w_vel_y", "w_vel_z",
)

# Thin spherical shell: I = 2/3 m r^2, so a tangential impulse j (per unit mass) changes the
# contact-point slip velocity by (1 + m r^2 / I) j = 2.5 j.
_SLIP_GAIN: float = 2.5
_SPIN_GAIN: float = 1.5  # m r^2 / I for the thin shell


class BallModelError(PingpongError, ValueError):
    """A ball-model input is invalid (the message names the field and its value)."""


@dataclass
class BallParams:
    """Physical coefficients of the ball, table and paddle (each a scenario parameter).

    Sources are in DESIGN.md, "Physics".
    """

    radius: float = 0.02  # m; 40 mm ball (ITTF)
    mass: float = 0.0027  # kg; 2.7 g (ITTF)
    gravity: float = 9.81  # m/s^2, acting along -z of W
    k_drag: float = 0.13  # 1/m; C_D 0.47, rho 1.18 (MPI-IS ball_models fit; DeepMind 0.134)
    k_magnus: float = 0.008  # dimensionless (a = k_m w x v); MPI-IS ball_models fit
    table_restitution: float = 0.97  # -, normal; real tracked balls 0.95-0.98 (MPI-IS, DeepMind)
    table_friction: float = 0.1  # -, sliding mu; DeepMind's system-identified table ~0.1
    paddle_restitution: float = 0.75  # -, normal; inverted rubber measured 0.69-0.77
    paddle_friction: float = 0.4  # -, sliding mu on rubber; assumption (grippy, often rolls)
    paddle_radius: float = 0.075  # m, radius of the blade disc around the origin of frame P
    max_substep: float = 0.001  # s, longest RK4 sub-step of the truth simulation

    def validate(self) -> None:
        """Raise `BallModelError` naming the first out-of-range coefficient."""
        positive = ("radius", "mass", "gravity", "paddle_radius", "max_substep")
        for name in positive:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise BallModelError(f"BallParams.{name} must be finite and > 0, got {value!r}")
        for name in ("k_drag", "k_magnus", "table_friction", "paddle_friction"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise BallModelError(f"BallParams.{name} must be finite and >= 0, got {value!r}")
        for name in ("table_restitution", "paddle_restitution"):
            value = getattr(self, name)
            if not (0.0 <= value <= 1.0):
                raise BallModelError(f"BallParams.{name} must be in [0, 1], got {value!r}")


@dataclass(frozen=True)
class BallEvent:
    """One contact event of the ball.

    Attributes:
        kind: "table", "net", "paddle" or "floor".
        t: Time of the event, s.
        p_WB: Ball centre at the event, shape (3,), m, frame W.
        offset_P: For "paddle": contact offset of the ball centre from the blade centre in the
            blade plane, shape (2,), m, frame P (x, y); otherwise None.
        face: For "paddle": "forehand" (+z side of P) or "backhand"; otherwise None.
        row: Index of the ball in a batched simulation (0 for a single ball).

    """

    kind: str
    t: float
    p_WB: np.ndarray
    offset_P: np.ndarray | None = None
    face: str | None = None
    row: int = 0


@dataclass(frozen=True)
class PaddleMotion:
    """Paddle pose and spatial velocity at the start of a step (held constant over the step).

    Attributes:
        p_WP: Origin of P (blade centre), shape (3,), m, frame W.
        R_WP: Rotation matrix of P in W, shape (3, 3); column 2 is the forehand normal.
        v_WP_W: Translational velocity of P's origin, shape (3,), m/s.
        w_WP_W: Angular velocity of P, shape (3,), rad/s.

    """

    p_WP: np.ndarray
    R_WP: np.ndarray
    v_WP_W: np.ndarray = field(default_factory=lambda: np.zeros(3))
    w_WP_W: np.ndarray = field(default_factory=lambda: np.zeros(3))


class RolloutResult(NamedTuple):
    """Result of `rollout`; unpacks as ``t, p, bounces``.

    Attributes:
        t: Time stamps t_i = i dt, shape (T,), s.
        p: Ball positions p_WB, shape (T, 3), m, frame W.
        bounces: Table bounces as a list of (time s, position (3,) m).

    """

    t: np.ndarray
    p: np.ndarray
    bounces: list[tuple[float, np.ndarray]]


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of arrays of shape (N, 3) (faster than np.cross for small N)."""
    out = np.empty_like(b)
    out[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    out[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    out[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return out


def flight_derivative(X: np.ndarray, params: BallParams) -> np.ndarray:
    """Time derivative of ball states in flight.

    Args:
        X: States, shape (N, 9).
        params: Coefficients.

    Returns:
        dX/dt, shape (N, 9): [v, g - k_d |v| v + k_m w x v, 0].

    """
    v = X[:, 3:6]
    speed = np.sqrt(np.einsum("ij,ij->i", v, v))[:, None]
    dX = np.zeros_like(X)
    dX[:, 0:3] = v
    dX[:, 3:6] = -params.k_drag * speed * v + params.k_magnus * _cross(X[:, 6:9], v)
    dX[:, 5] -= params.gravity
    return dX


def flight_jacobian(x: np.ndarray, params: BallParams) -> np.ndarray:
    """Jacobian of `flight_derivative` for one state.

    Args:
        x: State, shape (9,).
        params: Coefficients.

    Returns:
        d(dx/dt)/dx, shape (9, 9).

    """
    v = x[3:6]
    w = x[6:9]
    speed = max(float(np.linalg.norm(v)), 1e-9)
    A = np.zeros((9, 9))
    A[0:3, 3:6] = np.eye(3)
    A[3:6, 3:6] = -params.k_drag * (speed * np.eye(3) + np.outer(v, v) / speed) + (
        params.k_magnus * _skew(w)
    )
    A[3:6, 6:9] = -params.k_magnus * _skew(v)
    return A


def _skew(a: np.ndarray) -> np.ndarray:
    """Skew-symmetric matrix [a]x of shape (3, 3) with [a]x b = a x b."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def _skew_batch(w: np.ndarray) -> np.ndarray:
    """Skew matrices of rows, shape (N, 3, 3), from vectors of shape (N, 3)."""
    K = np.zeros((w.shape[0], 3, 3))
    K[:, 0, 1] = -w[:, 2]
    K[:, 0, 2] = w[:, 1]
    K[:, 1, 0] = w[:, 2]
    K[:, 1, 2] = -w[:, 0]
    K[:, 2, 0] = -w[:, 1]
    K[:, 2, 1] = w[:, 0]
    return K


def rk4_step(X: np.ndarray, h: float | np.ndarray, params: BallParams) -> np.ndarray:
    """One classical Runge-Kutta step of the flight dynamics.

    The spin is constant in flight, so only [p, v] are integrated (same result as RK4 on the
    full state, fewer operations).

    Args:
        X: States, shape (N, 9).
        h: Step, s; a scalar or an array of shape (N, 1) (one step per row).
        params: Coefficients.

    Returns:
        States after the step, shape (N, 9).

    """
    v1 = X[:, 3:6]
    K = _skew_batch(params.k_magnus * X[:, 6:9])
    kd = params.k_drag
    g = np.array([0.0, 0.0, -params.gravity])

    def acc(v: np.ndarray) -> np.ndarray:
        a = np.einsum("nij,nj->ni", K, v)
        a -= (kd * np.sqrt(np.einsum("ij,ij->i", v, v)))[:, None] * v
        a += g
        return a

    a1 = acc(v1)
    v2 = v1 + (0.5 * h) * a1
    a2 = acc(v2)
    v3 = v1 + (0.5 * h) * a2
    a3 = acc(v3)
    v4 = v1 + h * a3
    a4 = acc(v4)
    out = X.copy()
    out[:, 0:3] += (h / 6.0) * (v1 + 2.0 * (v2 + v3) + v4)
    out[:, 3:6] += (h / 6.0) * (a1 + 2.0 * (a2 + a3) + a4)
    return out


def impulse_rebound(
    v: np.ndarray,
    w: np.ndarray,
    n: np.ndarray,
    v_surface: np.ndarray,
    restitution: float,
    friction: float,
    radius: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Impulse rebound of a thin-shell ball on a surface, with a sliding/rolling switch.

    The normal impulse gives ``v_n' = -e v_n`` relative to the surface; the tangential impulse is
    Coulomb friction ``mu J_n`` against the slip of the contact point, capped at the impulse that
    makes the ball roll (slip zero), Nakashima et al. 2010 with I = 2/3 m r^2.

    Args:
        v: Ball velocities, shape (N, 3), m/s.
        w: Ball angular velocities, shape (N, 3), rad/s.
        n: Unit surface normals pointing from the surface to the ball centre, shape (N, 3).
        v_surface: Velocity of the surface point in contact, shape (N, 3), m/s.
        restitution: Normal restitution e in [0, 1].
        friction: Sliding friction coefficient mu >= 0.
        radius: Ball radius, m.

    Returns:
        (v', w'), each shape (N, 3).

    """
    v_rel = v - v_surface
    r = -radius * n  # contact point relative to the ball centre
    v_n = np.einsum("ij,ij->i", v_rel, n)[:, None]
    j_n = -(1.0 + restitution) * np.minimum(v_n, 0.0)  # normal impulse per unit mass, >= 0
    slip = v_rel + _cross(w, r)
    slip_t = slip - np.einsum("ij,ij->i", slip, n)[:, None] * n
    slip_speed = np.sqrt(np.einsum("ij,ij->i", slip_t, slip_t))[:, None]
    j_t_mag = np.minimum(friction * j_n, slip_speed / _SLIP_GAIN)
    with np.errstate(invalid="ignore", divide="ignore"):
        direction = np.where(slip_speed > 1e-12, slip_t / slip_speed, 0.0)
    j_t = -j_t_mag * direction
    v_new = v + j_n * n + j_t
    w_new = w + (_SPIN_GAIN / radius**2) * _cross(r, j_t)
    return v_new, w_new


def table_rebound(
    v: np.ndarray, w: np.ndarray, params: BallParams
) -> tuple[np.ndarray, np.ndarray]:
    """Rebound on the (static) table surface, normal +z.

    Args:
        v: Ball velocities, shape (N, 3), m/s.
        w: Ball angular velocities, shape (N, 3), rad/s.
        params: Coefficients (table_restitution, table_friction, radius).

    Returns:
        (v', w'), each shape (N, 3).

    """
    n = np.zeros_like(v)
    n[:, 2] = 1.0
    return impulse_rebound(
        v, w, n, np.zeros_like(v), params.table_restitution, params.table_friction, params.radius
    )


def paddle_rebound(
    v: np.ndarray,
    w: np.ndarray,
    n_W: np.ndarray,
    v_surface_W: np.ndarray,
    params: BallParams,
) -> tuple[np.ndarray, np.ndarray]:
    """Rebound on the paddle face, relative to the paddle's motion.

    Args:
        v: Ball velocity v_WB_W, shape (3,), m/s.
        w: Ball angular velocity w_WB, shape (3,), rad/s.
        n_W: Unit normal of the struck face pointing toward the ball, shape (3,).
        v_surface_W: Velocity of the paddle's material point in contact, shape (3,), m/s.
        params: Coefficients (paddle_restitution, paddle_friction, radius).

    Returns:
        (v', w'), each shape (3,).

    """
    v_new, w_new = impulse_rebound(
        np.asarray(v, float)[None],
        np.asarray(w, float)[None],
        np.asarray(n_W, float)[None],
        np.asarray(v_surface_W, float)[None],
        params.paddle_restitution,
        params.paddle_friction,
        params.radius,
    )
    return v_new[0], w_new[0]


def kinetic_energy(x: np.ndarray, params: BallParams, v_frame: np.ndarray | None = None) -> float:
    """Kinetic energy of the ball (translation + thin-shell rotation), J.

    Args:
        x: State, shape (9,).
        params: Coefficients (mass, radius).
        v_frame: Optional velocity of a translating frame to measure in, shape (3,), m/s.

    Returns:
        1/2 m |v - v_frame|^2 + 1/2 (2/3 m r^2) |w|^2.

    """
    v = x[3:6] - (0.0 if v_frame is None else v_frame)
    inertia = 2.0 / 3.0 * params.mass * params.radius**2
    return 0.5 * params.mass * float(v @ v) + 0.5 * inertia * float(x[6:9] @ x[6:9])


def _locate(
    X0: np.ndarray,
    h: float,
    g0: np.ndarray,
    g1: np.ndarray,
    fn,
    params: BallParams,
    iterations: int = 2,
) -> tuple[np.ndarray, np.ndarray]:
    """Locate the zero of a scalar state function inside a step (secant then Newton).

    Args:
        X0: States at the step start, shape (M, 9).
        h: Step, s.
        g0: Function values at the start, shape (M,).
        g1: Function values at the end, shape (M,).
        fn: Callable (X) -> (g (M,), dg/dt (M,)).
        params: Coefficients.
        iterations: Newton iterations after the secant guess.

    Returns:
        (tau (M, 1) s, states at tau (M, 9)).

    """
    tau = np.clip(h * g0 / (g0 - g1), 0.0, h)[:, None]
    Xc = rk4_step(X0, tau, params)
    for _ in range(iterations):
        g, dg = fn(Xc)
        with np.errstate(divide="ignore", invalid="ignore"):
            delta = np.where(np.abs(dg) > 1e-9, -g / dg, 0.0)
        tau = np.clip(tau + delta[:, None], 0.0, h)
        Xc = rk4_step(X0, tau, params)
    return tau, Xc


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

    Table bounces are located inside the step (only inside the table rectangle, at z = radius);
    a ball crossing the net plane below its top is stopped (net event); a ball reaching the floor
    is stopped. With ``paddle`` (only for N = 1) the swept ball-versus-blade-plane test finds the
    crossing time inside the step, so a fast paddle cannot pass through the ball.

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
    R = params.radius
    Xn = rk4_step(X, h, params)
    if not alive.all():
        Xn[~alive] = X[~alive]
    # Table bounce: centre crosses z = R downward inside the table rectangle.
    hit = alive & (X[:, 2] >= R) & (Xn[:, 2] < R)
    if np.any(hit):
        idx = np.flatnonzero(hit)
        tau, Xc = _locate(
            X[idx], h, X[idx, 2] - R, Xn[idx, 2] - R, lambda Y: (Y[:, 2] - R, Y[:, 5]), params
        )
        on_table = (np.abs(Xc[:, 0]) <= TABLE_HALF_WIDTH) & (np.abs(Xc[:, 1]) <= TABLE_HALF_LENGTH)
        if np.any(on_table):
            sel = idx[on_table]
            Xb = Xc[on_table].copy()
            Xb[:, 3:6], Xb[:, 6:9] = table_rebound(Xb[:, 3:6], Xb[:, 6:9], params)
            Xn[sel] = rk4_step(Xb, h - tau[on_table], params)
            if events is not None:
                for k in range(Xb.shape[0]):
                    events.append(BallEvent("table", t0 + float(tau[on_table][k, 0]),
                                            Xb[k, 0:3].copy(), row=int(sel[k])))
    # Net: centre crosses the plane y = 0 within the net's extent.
    cross = alive & (np.sign(X[:, 1]) != np.sign(Xn[:, 1])) & (X[:, 1] != 0.0)
    if np.any(cross):
        idx = np.flatnonzero(cross)
        frac = (X[idx, 1] / (X[idx, 1] - Xn[idx, 1]))[:, None]
        pc = X[idx, 0:3] + frac * (Xn[idx, 0:3] - X[idx, 0:3])
        # Linear interpolation is within g h^2 / 8 of the path; locate exactly if it matters.
        if np.any(np.abs(pc[:, 2] - (NET_HEIGHT + R)) < 0.2 * params.gravity * h * h + 1e-3):
            tau_net, Xnet = _locate(X[idx], h, X[idx, 1], Xn[idx, 1],
                                    lambda Y: (Y[:, 1], Y[:, 4]), params)
            frac = tau_net / h
            pc = Xnet[:, 0:3]
        in_net = (np.abs(pc[:, 0]) <= NET_HALF_LENGTH) & (pc[:, 2] < NET_HEIGHT + R) & (
            pc[:, 2] > -R
        )
        for k in np.flatnonzero(in_net):
            row = idx[k]
            Xn[row, 0:3] = pc[k]
            Xn[row, 3:9] = 0.0
            alive[row] = False
            if events is not None:
                events.append(
                    BallEvent("net", t0 + float(frac[k, 0]) * h, pc[k].copy(), row=int(row))
                )
    # Floor.
    floor = alive & (Xn[:, 2] < FLOOR_Z + R)
    for row in np.flatnonzero(floor) if floor.any() else ():
        Xn[row, 2] = FLOOR_Z + R
        Xn[row, 3:9] = 0.0
        alive[row] = False
        if events is not None:
            events.append(BallEvent("floor", t0 + h, Xn[row, 0:3].copy(), row=int(row)))
    if paddle is not None and alive[0]:
        Xn = _paddle_contact(X, Xn, h, params, t0, events, paddle, paddle_dt0)
    return Xn


def _paddle_pose_at(paddle: PaddleMotion, s: float) -> tuple[np.ndarray, np.ndarray]:
    """Paddle origin and rotation after time s of constant spatial velocity."""
    p = paddle.p_WP + paddle.v_WP_W * s
    w = paddle.w_WP_W
    angle = float(np.linalg.norm(w)) * s
    if angle < 1e-12:
        return p, paddle.R_WP
    k = _skew(w / np.linalg.norm(w))
    rot = np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)
    return p, rot @ paddle.R_WP


def _paddle_contact(
    X: np.ndarray,
    Xn: np.ndarray,
    h: float,
    params: BallParams,
    t0: float,
    events: list[BallEvent] | None,
    paddle: PaddleMotion,
    dt0: float,
) -> np.ndarray:
    """Swept ball-versus-blade test over one step; applies the rebound if the ball is struck."""
    R = params.radius

    def signed_distance(x: np.ndarray, s: float) -> float:
        p_WP, R_WP = _paddle_pose_at(paddle, dt0 + s)
        return float(R_WP[:, 2] @ (x[0:3] - p_WP))

    d0 = signed_distance(X[0], 0.0)
    d1 = signed_distance(Xn[0], h)
    if abs(d0) < R * (1.0 - 1e-9):
        return Xn  # already touching/overlapping at the start: no new contact
    side = 1.0 if d0 > 0.0 else -1.0
    g0 = side * d0 - R
    g1 = side * d1 - R
    if g1 >= 0.0:
        return Xn
    # Crossing time of the ball surface through the plane (relative motion is nearly linear).
    tau = h * g0 / (g0 - g1)
    for _ in range(2):
        xc = rk4_step(X, tau, params)[0]
        g = side * signed_distance(xc, tau) - R
        eps = 1e-7
        g_eps = side * signed_distance(rk4_step(X, tau + eps, params)[0], tau + eps) - R
        slope = (g_eps - g) / eps
        if abs(slope) > 1e-9:
            tau = min(max(tau - g / slope, 0.0), h)
    xc = rk4_step(X, tau, params)[0]
    p_WP, R_WP = _paddle_pose_at(paddle, dt0 + tau)
    q_P = R_WP.T @ (xc[0:3] - p_WP)
    if math.hypot(q_P[0], q_P[1]) > params.paddle_radius:
        return Xn
    n_W = side * R_WP[:, 2]
    p_contact = xc[0:3] - R * n_W
    v_surface = paddle.v_WP_W + np.cross(paddle.w_WP_W, p_contact - p_WP)
    xb = xc.copy()
    xb[3:6], xb[6:9] = paddle_rebound(xc[3:6], xc[6:9], n_W, v_surface, params)
    if events is not None:
        events.append(
            BallEvent("paddle", t0 + tau, xc[0:3].copy(), q_P[0:2].copy(),
                      "forehand" if side > 0 else "backhand")
        )
    out = Xn.copy()
    out[0] = rk4_step(xb[None], h - tau, params)[0]
    return out


def state_from_record(state: dict) -> np.ndarray:
    """Convert one ball-state record to a state vector.

    Args:
        state: Dict with the keys of `STATE_KEYS` (m, m/s, rad/s, frame W).

    Returns:
        State [p, v, w], shape (9,).

    Raises:
        BallModelError: A key is missing or a value is not a finite number.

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
    return x


def simulate(
    x0: np.ndarray,
    duration: float,
    dt: float,
    params: BallParams | None = None,
) -> tuple[np.ndarray, np.ndarray, list[BallEvent]]:
    """Simulate one ball (no paddle) on the integer time grid t_i = i dt.

    Args:
        x0: Initial state, shape (9,).
        duration: Simulated time, s (>= 0).
        dt: Output step, s (> 0); each step uses ceil(dt / max_substep) RK4 sub-steps.
        params: Coefficients (defaults if None).

    Returns:
        (t (T,), states (T, 9), events), with T = round(duration / dt) + 1.

    Raises:
        BallModelError: Invalid duration, dt or coefficients.

    """
    params = params or BallParams()
    params.validate()
    if not (math.isfinite(dt) and dt > 0.0):
        raise BallModelError(f"dt must be finite and > 0, got {dt!r}")
    if not (math.isfinite(duration) and duration >= 0.0):
        raise BallModelError(f"duration must be finite and >= 0, got {duration!r}")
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
    t, states, events = simulate(state_from_record(state), duration, dt, params)
    bounces = [(e.t, e.p_WB) for e in events if e.kind == "table"]
    return RolloutResult(t, states[:, 0:3].copy(), bounces)
