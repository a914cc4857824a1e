"""Impulse rebounds (Nakashima et al. 2010 type) on the table and the paddle."""

from __future__ import annotations

import numpy as np

from ._kernels import rebound_kernel
from ._table import BallParams, contact_tuple


def impulse_rebound(
    v: np.ndarray,
    w: np.ndarray,
    n: np.ndarray,
    v_surface: np.ndarray,
    contact: tuple[float, float, float, float],
    radius: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Impulse rebound of a thin-shell ball on a surface (`pingpong.ball.rebound_kernel`).

    Normal restitution falling with the normal speed, Coulomb friction capped by the slip's
    tangential restitution (rolling for grip 0), I = 2/3 m r^2 (Nakashima et al. 2010 type,
    with Cross's tangential restitution for grippy surfaces; docs/physics.md). Each row is the
    compiled kernel.

    Args:
        v: Ball velocities, shape (N, 3), m/s.
        w: Ball angular velocities, shape (N, 3), rad/s.
        n: Unit surface normals pointing from the surface to the ball centre, shape (N, 3).
        v_surface: Velocity of the surface point in contact, shape (N, 3), m/s.
        contact: (restitution e0, slope e1 [s/m], friction mu, grip) (`contact_tuple`).
        radius: Ball radius, m.

    Returns:
        (v', w'), each shape (N, 3).

    """
    rows = [np.ascontiguousarray(a, dtype=float).reshape(-1, 3) for a in (v, w, n, v_surface)]
    v_new, w_new = np.empty_like(rows[0]), np.empty_like(rows[0])
    contact = tuple(float(c) for c in contact)
    for i in range(rows[0].shape[0]):
        v_new[i], w_new[i] = rebound_kernel(*(a[i].copy() for a in rows), contact,
                                            float(radius))
    return v_new, w_new


def table_rebound(
    v: np.ndarray, w: np.ndarray, params: BallParams
) -> tuple[np.ndarray, np.ndarray]:
    """Rebound on the (static) table surface, normal +z.

    Args:
        v: Ball velocities, shape (N, 3), m/s.
        w: Ball angular velocities, shape (N, 3), rad/s.
        params: Coefficients (the table's, radius).

    Returns:
        (v', w'), each shape (N, 3).

    """
    n = np.zeros_like(v)
    n[:, 2] = 1.0
    return impulse_rebound(v, w, n, np.zeros_like(v), contact_tuple(params, "table"),
                           params.radius)


def paddle_rebound(
    v: np.ndarray,
    w: np.ndarray,
    n_W: np.ndarray,
    v_surface_W: np.ndarray,
    params: BallParams,
) -> tuple[np.ndarray, np.ndarray]:
    """Rebound on the paddle face (inverted rubber), relative to the paddle's motion.

    Args:
        v: Ball velocity v_WB_W, shape (3,), m/s.
        w: Ball angular velocity w_WB, shape (3,), rad/s.
        n_W: Unit normal of the struck face pointing toward the ball, shape (3,).
        v_surface_W: Velocity of the paddle's material point in contact, shape (3,), m/s.
        params: Coefficients (the paddle's, radius).

    Returns:
        (v', w'), each shape (3,).

    """
    v_new, w_new = impulse_rebound(
        np.asarray(v, float)[None], np.asarray(w, float)[None], np.asarray(n_W, float)[None],
        np.asarray(v_surface_W, float)[None], contact_tuple(params, "paddle"), params.radius)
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

