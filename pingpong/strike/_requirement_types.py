"""The striking requirement's types: its parameters, its two results and its error.

`pingpong.strike._requirement` computes them (`fast_requirement`, `solve_strike`).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from pingpong._validation import Checked, param
from pingpong.ball import BallModelError

from ._contact import FACE_RULES

__all__ = ["FastRequirement", "StrikeError", "StrikeRequirement", "StrikingParams"]


class StrikeError(BallModelError):
    """No valid return was found (the message names the quantity and its value)."""


@dataclasses.dataclass
class StrikingParams(Checked):
    """Parameters of the return planning (each a scenario parameter)."""

    _error = StrikeError

    # m, aimed height of the ball's bottom above the net top
    net_clearance: float = param(0.25, ge=0.0, le=2.0, unit="m")
    # m, the aimed height of a second try when the arm cannot make net_clearance's return
    # (no such return, or its knots unreachable or jumping): a flatter return, e.g. of a ball
    # taken over the table; equal to net_clearance (the default): no second try
    low_net_clearance: float = param(0.25, ge=0.0, le=2.0, at_most="net_clearance", unit="m")
    # m, required clearance of the ball's bottom over the net top
    min_net_margin: float = param(0.05, ge=0.0, le=1.0, at_most="low_net_clearance", unit="m")
    horizon: float = param(3.0, gt=0.0, le=10.0, unit="s")  # longest flight searched
    # s, RK4 step of the shooting flight
    step: float = param(0.01, gt=0.0, le=0.1, at_most="horizon", unit="s")
    # m, accepted landing error of the shooting solution
    landing_tolerance: float = param(0.005, gt=0.0, le=0.1, unit="m")
    # m/s, W: paddle velocity at contact minus the commanded v_WP_W (bench_aim.py --measure N).
    paddle_velocity_bias: list[float] = param([0.0, 0.0, 0.0], length=3, unit="m/s")
    # The face normal and paddle velocity chosen for v_out: mirror | along_normal (`_contact`).
    face_rule: str = param("along_normal", choices=FACE_RULES)


@dataclasses.dataclass(frozen=True)
class StrikeRequirement:
    """What the paddle must do at the striking point (`solve_strike`).

    Attributes:
        v_out: Required outgoing ball velocity, shape (3,), m/s, frame W.
        paddle_normal_W: Unit paddle normal n (toward the outgoing ball), shape (3,).
        paddle_speed: Paddle speed along n by the racket law (no friction), m/s.
        v_WP_W_mirror: Paddle velocity of the racket law along n, paddle_speed * n, shape (3,),
            m/s.
        v_WP_W: Paddle velocity that gives v_out through `paddle_rebound` with the paddle
            friction (equals v_WP_W_mirror when the friction is zero), shape (3,), m/s.
        w_out: Ball spin after the rebound with v_WP_W, shape (3,), rad/s.
        flight_time: Time from the strike to the landing, s.
        landing_W: Predicted landing point (ball centre), shape (3,), m.
        net_margin: Clearance of the ball's bottom above the net top, m.
    """

    v_out: np.ndarray
    paddle_normal_W: np.ndarray
    paddle_speed: float
    v_WP_W_mirror: np.ndarray
    v_WP_W: np.ndarray
    w_out: np.ndarray
    flight_time: float
    landing_W: np.ndarray
    net_margin: float


@dataclasses.dataclass(frozen=True)
class FastRequirement:
    """What the paddle must do at the striking point (`fast_requirement`).

    Attributes:
        v_out: Outgoing ball velocity, shape (3,) [m/s], W.
        paddle_normal_W: Unit normal of the striking face toward the outgoing ball, shape (3,).
        v_WP_W: Commanded paddle velocity at impact (the swing's goal velocity): the contact's
            velocity minus ``paddle_velocity_bias``, shape (3,) [m/s], W.
        landing_W: Predicted landing point (ball centre), shape (3,) [m].
        net_margin: Clearance of the ball's bottom over the net top [m].
        v_WP_W_contact: Paddle velocity at contact that gives v_out through
            `pingpong.ball.paddle_rebound`, shape (3,) [m/s], W.
        w_out: Ball spin after that rebound, shape (3,) [rad/s], W.

    """

    v_out: np.ndarray
    paddle_normal_W: np.ndarray
    v_WP_W: np.ndarray
    landing_W: np.ndarray
    net_margin: float
    v_WP_W_contact: np.ndarray
    w_out: np.ndarray
