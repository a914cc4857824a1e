"""Table geometry, ball parameters and the types of the ball model (ITTF dimensions)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from pingpong._validation import Checked, param
from pingpong.exceptions import PingpongError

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


class BallModelError(PingpongError, ValueError):
    """A ball-model input is invalid (the message names the field and its value)."""


@dataclass
class BallParams(Checked):
    """Physical coefficients of the ball, table and paddle (each a scenario parameter).

    Flight (`pingpong.ball._kernels`, docs/physics.md): drag ``-k_drag |v| v``; lift
    ``k_aero C_L(S) |v|^2 (w_perp_hat x v_hat)`` with ``k_aero = rho pi r^2 / (2 m)``, the spin
    parameter ``S = r |w_perp| / |v|`` of the spin across the velocity and
    ``C_L(S) = lift_max S / (S + lift_half_spin)`` (rising
    with S, saturating); a linear Magnus term ``k_magnus w x v`` (0 here: the form of
    DeepMind's MuJoCo ball model, kept to fly its recorded spins); spin decay
    ``dw/dt = -(3/2) k_aero spin_decay |v| w``. Rebounds: normal restitution
    ``e(v_n) = restitution - restitution_slope |v_n|`` (in [0, 1]), Coulomb friction capped by
    a tangential restitution ``grip`` of the contact point's slip (0: it rolls; > 0: the slip
    reverses elastically, as on grippy rubber), thin shell I = 2/3 m r^2.
    """

    _error = BallModelError

    radius: float = param(0.02, gt=0.0, le=0.1, unit="m")  # 40 mm ball (ITTF)
    mass: float = param(0.0027, gt=0.0, le=1.0, unit="kg")  # 2.7 g (ITTF)
    gravity: float = param(9.81, gt=0.0, le=100.0, unit="m/s^2")  # acting along -z of W
    # kg/m^3, rho (20 C, sea level)
    air_density: float = param(1.2, ge=0.0, le=10.0, unit="kg/m^3")
    # 1/m; rho pi r^2 C_D / (2 m): C_D 0.47 (docs/physics.md)
    k_drag: float = param(0.13, ge=0.0, le=10.0, unit="1/m")
    # -, saturation C_L of C_L(S) (docs/physics.md)
    lift_max: float = param(0.5, ge=0.0, le=1.0)
    # -, S where C_L(S) is half of lift_max (docs/physics.md)
    lift_half_spin: float = param(0.9, gt=0.0, le=10.0)
    # -, linear Magnus a = k_m w x v (0 here; DeepMind's MuJoCo model: 0.008)
    k_magnus: float = param(0.0, ge=0.0, le=1.0)
    # -, moment coefficient of the air's torque on the spin (docs/physics.md)
    spin_decay: float = param(0.012, ge=0.0, le=1.0)
    # -, e; elite match bounces 0.88 at 2.4 m/s (docs/physics.md)
    table_restitution: float = param(0.88, ge=0.0, le=1.0)
    # s/m, fall of e with the normal speed (not supported by the data: 0)
    table_restitution_slope: float = param(0.0, ge=0.0, le=1.0, unit="s/m")
    # -, sliding mu (docs/physics.md)
    table_friction: float = param(0.25, ge=0.0, le=2.0)
    # -, tangential restitution of the slip (0: rolls)
    table_grip: float = param(0.0, ge=0.0, le=1.0)
    # -, e at zero normal speed (inverted rubber)
    paddle_restitution: float = param(0.90, ge=0.0, le=1.0)
    # s/m, e falls with the impact speed (rubber)
    paddle_restitution_slope: float = param(0.012, ge=0.0, le=1.0, unit="s/m")
    # -, sliding mu on inverted rubber
    paddle_friction: float = param(0.6, ge=0.0, le=2.0)
    # -, tangential restitution of the slip on rubber
    paddle_grip: float = param(0.25, ge=0.0, le=1.0)
    # m, radius of the blade disc around the origin of frame P
    paddle_radius: float = param(0.075, gt=0.0, le=0.5, unit="m")
    # s, longest RK4 sub-step of the truth simulation
    max_substep: float = param(0.001, gt=0.0, le=0.01, unit="s")

    @property
    def k_aero(self) -> float:
        """The factor k_aero = rho pi r^2 / (2 m) [1/m] of the aerodynamic forces over m."""
        return self.air_density * math.pi * self.radius**2 / (2.0 * self.mass)


def flight_tuple(params: BallParams) -> tuple[float, ...]:
    """The flight coefficients of the kernels (`pingpong.ball._kernels.rk4_row`).

    Returns:
        (k_magnus, k_drag [1/m], gravity [m/s^2], k_lift [-], lift_half_spin, radius [m],
        k_spin [1/m]): the lift ``(k_magnus + k_lift / (1 + S / lift_half_spin)) w x v`` with
        ``k_lift = k_aero lift_max r / lift_half_spin``, and ``dw/dt = -k_spin |v| w``.
    """
    k_aero = params.k_aero
    return (float(params.k_magnus), float(params.k_drag), float(params.gravity),
            float(k_aero * params.lift_max * params.radius / params.lift_half_spin),
            float(params.lift_half_spin), float(params.radius),
            float(1.5 * k_aero * params.spin_decay))


def contact_tuple(params: BallParams, surface: str) -> tuple[float, float, float, float]:
    """(restitution, restitution_slope [s/m], friction, grip) of "table" or "paddle"."""
    return tuple(float(getattr(params, f"{surface}_{name}")) for name in (
        "restitution", "restitution_slope", "friction", "grip"))


def ball_phys(params: BallParams) -> tuple[float, ...]:
    """The coefficients the step kernels take (`pingpong.ball._step_kernel`), from ``params``.

    Returns:
        16 floats: `flight_tuple` (7), the table's `contact_tuple` (4), the paddle's (4), the
        blade radius [m].
    """
    return (*flight_tuple(params), *contact_tuple(params, "table"),
            *contact_tuple(params, "paddle"), float(params.paddle_radius))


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

