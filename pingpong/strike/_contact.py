"""The paddle's face normal and velocity at contact that give a required outgoing ball velocity.

With paddle friction, a required outgoing velocity v_out leaves two degrees of freedom: for any
face normal n (within what the friction can do) some paddle velocity v_P makes
`pingpong.ball.paddle_rebound` return v_out. Two rules pick one (``striking.face_rule``):

- ``mirror``: n by the racket (mirror) law, n = (v_out - v_in)/|v_out - v_in|, and v_P solved
  with the friction. Without spin the paddle then slides along with the ball's tangential
  velocity; against spin it brushes: a topspin ball of 190 rad/s arriving at 3.9 m/s needs the
  paddle to move down at about 3 m/s, a stroke unlike any demonstration.
- ``along_normal``: the paddle moves along its face normal, v_P = s n (no brushing), and n and
  s are solved so that the rebound gives v_out. Against topspin the face closes (about 10 deg
  for the ball above) instead; without spin and friction it is the mirror law. Where no such
  solution is found (the friction slides, or the face would turn more than 35 deg from the
  mirror normal) the mirror rule is used.

All vectors are in W: velocities [m/s], spins [rad/s], normals unit (3,) toward the outgoing
ball.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from scipy.optimize import least_squares

from pingpong._compilation import inner
from pingpong.ball import BallParams, contact_tuple, paddle_rebound, rebound_kernel, solve_kernel

__all__ = ["COS_MAX_FACE_TURN", "FACE_RULES", "check_face_rule", "kernel_ball", "kernel_vector",
           "paddle_motion", "paddle_motion_lm", "racket_law", "spin_update_kernel"]

_BALL = "UniTuple(float64, 5)"  # `kernel_ball`'s
_V = "float64[::1]"

FACE_RULES = ("mirror", "along_normal")
_MAX_FACE_TURN = math.radians(35.0)  # rad, largest turn of along_normal's face from the mirror
COS_MAX_FACE_TURN = math.cos(_MAX_FACE_TURN)  # its cosine (the kernels' bound on n . n0)


def _speed_along(v_in: np.ndarray, v_out: np.ndarray, n: np.ndarray, eps: float) -> float:
    """The racket law's paddle speed along a face normal n [m/s] (no friction)."""
    return float((v_out @ n + eps * (v_in @ n)) / (1.0 + eps))


def racket_law(v_in: np.ndarray, v_out: np.ndarray, eps: float) -> tuple[np.ndarray, float]:
    """Mirror-law paddle normal n (unit, (3,)) and paddle speed along n [m/s]."""
    dv = v_out - v_in
    n = dv / np.linalg.norm(dv)
    return n, _speed_along(v_in, v_out, n, eps)


@inner(f"boolean({_V})")
def _finite(x: np.ndarray) -> bool:
    """Whether every entry of x is finite."""
    for v in x:
        if not math.isfinite(v):
            return False
    return True


@inner(f"UniTuple(float64, 3)({_V}, {_V}, float64, float64, float64, float64, float64, float64, "
       f"{_BALL})")
def _rebound_scalar(v: np.ndarray, w: np.ndarray, n0: float, n1: float, n2: float, p0: float,
                    p1: float, p2: float, ball: tuple) -> tuple[float, float, float]:
    """`pingpong.ball.rebound_kernel`'s v' [m/s] for the face n and the paddle velocity p.

    ball = (e0, e1 [s/m], mu, grip, radius [m]) (`kernel_ball`).
    """
    v_new = rebound_kernel(v, w, np.array([n0, n1, n2]), np.array([p0, p1, p2]),
                           (ball[0], ball[1], ball[2], ball[3]), ball[4])[0]
    return v_new[0], v_new[1], v_new[2]


@inner(f"{_V}({_V}, {_V}, {_V}, {_V}, {_V}, {_BALL}, float64)")
def mirror_kernel(v_in: np.ndarray, w_in: np.ndarray, n: np.ndarray, v_out: np.ndarray,
                  v_P: np.ndarray, ball: tuple, h: float) -> np.ndarray:
    """The mirror face's paddle velocity (3,) [m/s]: Gauss-Newton from v_P (`paddle_motion`).

    Six steps at most, to 1e-4 m/s, on the rebound of the face n (3,) that gives v_out (3,);
    v_in, w_in (3,) [m/s, rad/s]; ball = `kernel_ball`'s; h the Jacobian's step [m/s].
    """
    Jp = np.empty((3, 3))
    f0 = np.empty(3)
    for _ in range(6):
        r = _rebound_scalar(v_in, w_in, n[0], n[1], n[2], v_P[0], v_P[1], v_P[2], ball)
        for i in range(3):
            f0[i] = r[i] - v_out[i]
        if np.max(np.abs(f0)) < 1e-4:
            break
        for k in range(3):
            p0, p1, p2 = v_P[0], v_P[1], v_P[2]
            if k == 0:
                p0 += h
            elif k == 1:
                p1 += h
            else:
                p2 += h
            r = _rebound_scalar(v_in, w_in, n[0], n[1], n[2], p0, p1, p2, ball)
            for i in range(3):
                Jp[i, k] = (r[i] - v_out[i] - f0[i]) / h
        step = solve_kernel(Jp, f0)
        if not _finite(step):  # (a singular Jacobian: the last iterate stays)
            break
        v_P = v_P - step
    return v_P


@inner(f"void(float64, float64, float64, float64, {_V}, {_V}, {_V}, {_BALL}, {_V})")
def _along_residual(x0: float, x1: float, x2: float, x3: float, v_in: np.ndarray,
                    w_in: np.ndarray, v_out: np.ndarray, ball: tuple,
                    f: np.ndarray) -> None:
    """Write the rebound minus v_out [m/s] and |n|^2 - 1 of x = (n, s) into f (4,).

    The paddle moves at s n / |n|; ball = `kernel_ball`'s.
    """
    norm = math.sqrt(x0 ** 2 + x1 ** 2 + x2 ** 2)
    n0, n1, n2 = x0 / norm, x1 / norm, x2 / norm
    r = _rebound_scalar(v_in, w_in, n0, n1, n2, x3 * n0, x3 * n1, x3 * n2, ball)
    for i in range(3):
        f[i] = r[i] - v_out[i]
    f[3] = x0 ** 2 + x1 ** 2 + x2 ** 2 - 1.0


@inner(f"Tuple((boolean, {_V}, {_V}))({_V}, {_V}, {_V}, {_V}, float64, {_BALL}, float64, "
       "float64)")
def along_kernel(v_in: np.ndarray, w_in: np.ndarray, v_out: np.ndarray, n0: np.ndarray,
                 s0: float, ball: tuple, h: float, cos_max: float
                 ) -> tuple[bool, np.ndarray, np.ndarray]:
    """The along-normal face: Gauss-Newton on x = (n, s) from the mirror law's (n0, s0).

    v_in, w_in, v_out (3,) [m/s, rad/s, m/s]; ball = `kernel_ball`'s; h the Jacobian's
    step; cos_max the cosine of the largest turn from n0. Returns (found within the turn
    bound, n (3,), v_P (3,) [m/s]); not found: (False, n0, s0 n0).
    """
    x = np.array([n0[0], n0[1], n0[2], s0])
    J = np.empty((4, 4))
    f0 = np.empty(4)
    fk = np.empty(4)
    for _ in range(12):
        _along_residual(x[0], x[1], x[2], x[3], v_in, w_in, v_out, ball, f0)
        if np.max(np.abs(f0)) < 1e-5:
            n = x[:3] / math.sqrt(x[0] ** 2 + x[1] ** 2 + x[2] ** 2)
            return n[0] * n0[0] + n[1] * n0[1] + n[2] * n0[2] >= cos_max, n, x[3] * n
        for k in range(4):
            xk = x.copy()
            xk[k] += h
            _along_residual(xk[0], xk[1], xk[2], xk[3], v_in, w_in, v_out, ball, fk)
            for i in range(4):
                J[i, k] = (fk[i] - f0[i]) / h
        step = solve_kernel(J, f0)
        if not _finite(step):  # (a singular Jacobian: not found)
            break
        x = x - step
    return False, n0, s0 * n0


@numba.njit("Tuple((float64[::1], float64[::1], float64[::1], boolean))(float64[::1], "
            "float64[::1], float64[::1], float64[::1], UniTuple(float64, 5), boolean, float64, "
            "float64)", cache=True, nogil=True)
def spin_update_kernel(v_in: np.ndarray, w_in: np.ndarray, v_out: np.ndarray, w_out: np.ndarray,
                       ball: tuple, along: bool, h: float, cos_max: float
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """One spin update of the fast requirement: the face, its rebound's spin, and settled?

    The face n (3,) unit and the paddle velocity v_P (3,) [m/s] whose rebound gives v_out (3,)
    [m/s] (`paddle_motion`'s): the racket law (numpy's norm and dot: BLAS ddot), then without
    friction its v_P, else `along_kernel` (``along``) and, where it finds none,
    `mirror_kernel`; the spin w_new (3,) [rad/s] that `pingpong.ball.rebound_kernel` gives
    with them, and whether w_new is within ``np.allclose(w_new, w_out, atol=0.5)`` of the
    spin w_out (3,) [rad/s] shot with. v_in, w_in (3,) [m/s, rad/s]; ball = `kernel_ball`'s;
    h the Jacobians' step [m/s]; cos_max the cosine of along_normal's largest face turn.
    Returns (n, v_P, w_new, settled).
    """
    dv = v_out - v_in
    n = dv / math.sqrt(np.dot(dv, dv))
    speed = 0.0
    for _ in range(4):  # the restitution at the normal impact speed |v_in . n - speed|
        eps = min(max(ball[0] - ball[1] * abs(np.dot(v_in, n) - speed), 0.0), 1.0)
        speed = (np.dot(v_out, n) + eps * np.dot(v_in, n)) / (1.0 + eps)
    v_P = speed * n
    if ball[2] > 0.0:
        found = False
        if along:
            found, n_along, v_along = along_kernel(v_in, w_in, v_out, n, speed, ball, h, cos_max)
            if found:
                n, v_P = n_along, v_along
        if not found:
            v_P = mirror_kernel(v_in, w_in, n, v_out, speed * n, ball, h)
    w_new = rebound_kernel(v_in, w_in, n, v_P, (ball[0], ball[1], ball[2], ball[3]), ball[4])[1]
    settled = True
    for i in range(3):
        a, b = w_new[i], w_out[i]
        settled = settled and ((abs(a - b) <= 0.5 + 1e-5 * abs(b) and math.isfinite(b))
                               or a == b)
    return n, v_P, w_new, settled


def kernel_ball(ball_params: BallParams) -> tuple[float, float, float, float, float]:
    """The kernels' ``ball``: the paddle's `pingpong.ball.contact_tuple` and the radius [m].

    (restitution e0, its slope e1 [s/m], friction mu, grip, radius [m]).
    """
    return (*contact_tuple(ball_params, "paddle"), float(ball_params.radius))


def kernel_vector(a: np.ndarray) -> np.ndarray:
    """A 3-vector as the kernels take it: a float64 C-contiguous (writable) copy, shape (3,)."""
    return np.array(a, dtype=float, order="C").reshape(3)


def check_face_rule(rule: str) -> None:
    """ValueError naming ``striking.face_rule`` unless it is one of `FACE_RULES`."""
    if rule not in FACE_RULES:
        raise ValueError(f"striking.face_rule: must be one of {FACE_RULES}, got {rule!r}")


def paddle_motion(v_in: np.ndarray, w_in: np.ndarray, v_out: np.ndarray,
                  ball_params: BallParams, rule: str, h: float = 1e-4
                  ) -> tuple[np.ndarray, np.ndarray]:
    """The face normal and the paddle velocity at contact that give v_out (module docstring).

    Args:
        v_in: Incoming ball velocity, shape (3,) [m/s], W.
        w_in: Incoming spin, shape (3,) [rad/s].
        v_out: Required outgoing velocity, shape (3,) [m/s].
        ball_params: Paddle restitution, friction, ball radius.
        rule: ``mirror`` or ``along_normal``.
        h: Finite-difference step of the Jacobians [m/s].

    Returns:
        (n (3,) unit, v_P (3,) [m/s]).

    Raises:
        ValueError: An unknown rule.

    """
    check_face_rule(rule)
    n, v_P, _, _ = spin_update_kernel(kernel_vector(v_in), kernel_vector(w_in),
                                      kernel_vector(v_out), np.zeros(3), kernel_ball(ball_params),
                                      rule == "along_normal", float(h), COS_MAX_FACE_TURN)
    return n, v_P


def paddle_motion_lm(v_in: np.ndarray, w_in: np.ndarray, v_out: np.ndarray,
                     ball_params: BallParams, rule: str, v_P: np.ndarray | None
                     ) -> tuple[np.ndarray, float, np.ndarray]:
    """`solve_strike`'s face n (3,), racket-law speed along it [m/s] and paddle velocity [m/s].

    ``mirror``: the racket law's face, the paddle velocity by scipy least squares from v_P
    (the racket law's if None); ``along_normal``: `paddle_motion`'s face and velocity.
    """
    eps = ball_params.paddle_restitution
    friction = (ball_params.paddle_friction > 0.0
                or ball_params.paddle_restitution_slope > 0.0)  # (the law is then approximate)
    if rule == "mirror" or not friction:
        n, speed = racket_law(v_in, v_out, eps)
        start = speed * n if v_P is None else v_P
        return n, speed, _paddle_velocity_lm(v_in, w_in, n, v_out, start, ball_params, friction)
    n, v_P = paddle_motion(v_in, w_in, v_out, ball_params, rule)
    return n, _speed_along(v_in, v_out, n, eps), v_P


def _paddle_velocity_lm(v_in: np.ndarray, w_in: np.ndarray, n: np.ndarray, v_out: np.ndarray,
                        v_P: np.ndarray, ball_params: BallParams, friction: bool) -> np.ndarray:
    """`solve_strike`'s paddle velocity [m/s]: scipy least squares from v_P.

    Only with ``friction`` (the rebound is not the racket law's: friction, or a restitution
    falling with the impact speed); else v_P.
    """
    if not friction:
        return v_P
    return least_squares(lambda vp: paddle_rebound(v_in, w_in, n, vp, ball_params)[0] - v_out,
                         v_P, method="lm", xtol=1e-12).x
