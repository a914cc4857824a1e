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

from pingpong.ball import BallParams, paddle_rebound, rebound_kernel

__all__ = ["FACE_RULES", "paddle_motion", "paddle_motion_lm", "racket_law"]

FACE_RULES = ("mirror", "along_normal")
_MAX_FACE_TURN = math.radians(35.0)  # rad, largest turn of along_normal's face from the mirror


def _speed_along(v_in: np.ndarray, v_out: np.ndarray, n: np.ndarray, eps: float) -> float:
    """The racket law's paddle speed along a face normal n [m/s] (no friction)."""
    return float((v_out @ n + eps * (v_in @ n)) / (1.0 + eps))


def racket_law(v_in: np.ndarray, v_out: np.ndarray, eps: float) -> tuple[np.ndarray, float]:
    """Mirror-law paddle normal n (unit, (3,)) and paddle speed along n [m/s]."""
    dv = v_out - v_in
    n = dv / np.linalg.norm(dv)
    return n, _speed_along(v_in, v_out, n, eps)


@numba.njit(cache=True, nogil=True)
def _rebound_velocity(v_in: np.ndarray, w_in: np.ndarray, n: np.ndarray, v_P: np.ndarray,
                      ball: tuple[float, float, float]) -> np.ndarray:
    """The ball's velocity after the paddle rebound [m/s]; ball = (e, mu, radius)."""
    return rebound_kernel(v_in, w_in, n, v_P, ball[0], ball[1], ball[2])[0]


@numba.njit("float64[::1](float64[::1], float64[::1], float64[::1], float64[::1], float64[::1], "
            "UniTuple(float64, 3), float64)", cache=True, nogil=True)
def _mirror_kernel(v_in: np.ndarray, w_in: np.ndarray, n: np.ndarray, v_out: np.ndarray,
                   v_P: np.ndarray, ball: tuple[float, float, float], h: float) -> np.ndarray:
    """`_mirror_velocity`'s Gauss-Newton on v_P (3,) [m/s]."""
    Jp = np.empty((3, 3))
    for _ in range(6):
        f0 = _rebound_velocity(v_in, w_in, n, v_P, ball) - v_out
        if np.max(np.abs(f0)) < 1e-4:
            break
        for k in range(3):
            dv = v_P.copy()
            dv[k] += h
            Jp[:, k] = (_rebound_velocity(v_in, w_in, n, dv, ball) - v_out - f0) / h
        v_P = v_P - np.linalg.lstsq(Jp, f0)[0]  # (SVD: never singular)
    return v_P


@numba.njit(cache=True, nogil=True)
def _along_residual(x: np.ndarray, v_in: np.ndarray, w_in: np.ndarray, v_out: np.ndarray,
                    ball: tuple[float, float, float]) -> np.ndarray:
    """Rebound minus v_out (3) and |n|^2 - 1 of x = (n, s), the paddle moving at s n / |n|."""
    n = x[:3] / math.sqrt(x[0] ** 2 + x[1] ** 2 + x[2] ** 2)
    f = np.empty(4)
    f[:3] = _rebound_velocity(v_in, w_in, n, x[3] * n, ball) - v_out
    f[3] = x[0] ** 2 + x[1] ** 2 + x[2] ** 2 - 1.0
    return f


@numba.njit("Tuple((boolean, float64[::1], float64[::1]))(float64[::1], float64[::1], "
            "float64[::1], float64[::1], float64, UniTuple(float64, 3), float64, float64)",
            cache=True, nogil=True)
def _along_kernel(v_in: np.ndarray, w_in: np.ndarray, v_out: np.ndarray, n0: np.ndarray,
                  s0: float, ball: tuple[float, float, float], h: float, cos_max: float
                  ) -> tuple[bool, np.ndarray, np.ndarray]:
    """`_along_normal`'s Gauss-Newton: (found within the turn bound, n (3,), v_P (3,))."""
    x = np.array([n0[0], n0[1], n0[2], s0])
    J = np.empty((4, 4))
    for _ in range(12):
        f0 = _along_residual(x, v_in, w_in, v_out, ball)
        if np.max(np.abs(f0)) < 1e-5:
            n = x[:3] / math.sqrt(x[0] ** 2 + x[1] ** 2 + x[2] ** 2)
            return n[0] * n0[0] + n[1] * n0[1] + n[2] * n0[2] >= cos_max, n, x[3] * n
        for k in range(4):
            xk = x.copy()
            xk[k] += h
            J[:, k] = (_along_residual(xk, v_in, w_in, v_out, ball) - f0) / h
        x = x - np.linalg.lstsq(J, f0)[0]
    return False, n0, s0 * n0


def _ball(ball_params: BallParams) -> tuple[float, float, float]:
    """(paddle restitution, paddle friction, radius) for the kernels."""
    return (float(ball_params.paddle_restitution), float(ball_params.paddle_friction),
            float(ball_params.radius))


def _vec(a: np.ndarray) -> np.ndarray:
    return np.array(a, dtype=float, order="C").reshape(3)


def _mirror_velocity(v_in: np.ndarray, w_in: np.ndarray, n: np.ndarray, v_out: np.ndarray,
                     v_P: np.ndarray, ball_params: BallParams, h: float) -> np.ndarray:
    """Paddle velocity [m/s] whose rebound (with friction) gives v_out (a compiled kernel).

    Gauss-Newton from v_P, six steps at most, to 1e-4 m/s.
    """
    return _mirror_kernel(_vec(v_in), _vec(w_in), _vec(n), _vec(v_out), _vec(v_P),
                          _ball(ball_params), float(h))


def _along_normal(v_in: np.ndarray, w_in: np.ndarray, v_out: np.ndarray, n0: np.ndarray,
                  s0: float, ball_params: BallParams, h: float
                  ) -> tuple[np.ndarray, np.ndarray] | None:
    """A normal n and paddle velocity s n [m/s] whose rebound gives v_out, or None.

    Gauss-Newton on x = (n, s) (n kept unit by normalising; a fourth equation |n| = 1 fixes
    the scale), from the mirror law's (n0, s0); a compiled kernel.
    """
    found, n, v_P = _along_kernel(_vec(v_in), _vec(w_in), _vec(v_out), _vec(n0), float(s0),
                                  _ball(ball_params), float(h), math.cos(_MAX_FACE_TURN))
    return (n, v_P) if found else None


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
    if rule not in FACE_RULES:
        raise ValueError(f"striking.face_rule: must be one of {FACE_RULES}, got {rule!r}")
    n, speed = racket_law(v_in, v_out, ball_params.paddle_restitution)
    if ball_params.paddle_friction <= 0.0:
        return n, speed * n
    if rule == "along_normal":
        found = _along_normal(v_in, w_in, v_out, n, speed, ball_params, h)
        if found is not None:
            return found
    return n, _mirror_velocity(v_in, w_in, n, v_out, speed * n, ball_params, h)


def paddle_motion_lm(v_in: np.ndarray, w_in: np.ndarray, v_out: np.ndarray,
                     ball_params: BallParams, rule: str, v_P: np.ndarray | None
                     ) -> tuple[np.ndarray, float, np.ndarray]:
    """`solve_strike`'s face n (3,), racket-law speed along it [m/s] and paddle velocity [m/s].

    ``mirror``: the racket law's face, the paddle velocity by scipy least squares from v_P
    (the racket law's if None); ``along_normal``: `paddle_motion`'s face and velocity.
    """
    eps = ball_params.paddle_restitution
    friction = ball_params.paddle_friction > 0.0
    if rule == "mirror" or not friction:
        n, speed = racket_law(v_in, v_out, eps)
        start = speed * n if v_P is None else v_P
        return n, speed, _paddle_velocity_lm(v_in, w_in, n, v_out, start, ball_params, friction)
    n, v_P = paddle_motion(v_in, w_in, v_out, ball_params, rule)
    return n, _speed_along(v_in, v_out, n, eps), v_P


def _paddle_velocity_lm(v_in: np.ndarray, w_in: np.ndarray, n: np.ndarray, v_out: np.ndarray,
                        v_P: np.ndarray, ball_params: BallParams, friction: bool) -> np.ndarray:
    """`solve_strike`'s paddle velocity [m/s]: scipy least squares from v_P with friction."""
    if not friction:
        return v_P
    return least_squares(lambda vp: paddle_rebound(v_in, w_in, n, vp, ball_params)[0] - v_out,
                         v_P, method="lm", xtol=1e-12).x
