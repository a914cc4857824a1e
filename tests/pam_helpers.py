"""The measured launcher flights of tests/data/pam/ (BSD-3, MPI-IS) and their fits.

A flight is sampled at camera frames (``frames``: frames between samples); its times are
``t_k = frame_period * cumsum(frames)``. Positions are in the lab's frame; `to_world` moves
them into W: the table plane found from the bounces to z = 0, the median bounce point to
(0, -0.6) so that the flights fly toward the robot over the net as in W.

`fit_before` fits the state at the first sample to the samples before the bounce with the
project's flight model (`pingpong.ball.simulate`); `predict` flies it through the bounce.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

from pingpong.ball import BallParams, rk4_step, simulate

DATA = Path(__file__).resolve().parent / "data" / "pam" / "launcher_flights.json"
HELD_OUT = "new_ball_gun"  # the set-up left out of every fit
#: Samples after the bounce that the bounce is judged on (about 0.25 s).
AFTER = 24
#: The camera frame period [s] and the table plane z [m] of the lab, fitted (docs/physics.md).
FRAME_PERIOD = 1.0 / 180.0
TABLE_Z_LAB = -0.4525
#: The lab table's fit on the three training set-ups (tests/benchmarks/bench_physics.py).
LAB_TABLE = {"k_drag": 0.11, "table_restitution": 0.927, "table_friction": 0.2}
#: Largest launcher spin per axis [rad/s] a fit may find (a launcher's balls carry little).
SPIN_BOUND = 300.0
_BOUNCE_W = (0.0, -0.6)  # where the median bounce point is put in W [m]


@dataclasses.dataclass
class Flight:
    """One measured flight in W: times t (T,) [s], positions p (T, 3) [m], bounce index."""

    name: str
    t: np.ndarray
    p: np.ndarray
    bounce: int


def _bounce(z: np.ndarray) -> int:
    """Index of the sample nearest the table bounce (the first low local minimum of z)."""
    low = float(np.min(z[: len(z) * 2 // 3])) + 0.03
    for i in range(2, len(z) - 2):
        if z[i] < low and z[i] <= z[i - 1] and z[i] <= z[i + 1] and z[i + 2] > z[i]:
            return i
    raise ValueError("no bounce in the flight")


def load(frame_period: float = FRAME_PERIOD, table_z: float = TABLE_Z_LAB
         ) -> dict[str, list[Flight]]:
    """The flights per launcher set-up, in W (module docstring)."""
    data = json.loads(DATA.read_text())["setups"]
    raw = {k: [(f["file"], np.array(f["p_mm"], float) / 1000.0, np.array(f["frames"]))
               for f in v] for k, v in data.items()}
    bounces = np.array([p[_bounce(p[:, 2])] for v in raw.values() for _, p, _ in v])
    centre = np.median(bounces[:, 0:2], axis=0)
    shift = np.array([_BOUNCE_W[0] - centre[0], _BOUNCE_W[1] - centre[1], -table_z])
    return {k: [Flight(name, frame_period * np.concatenate([[0.0], np.cumsum(frames)]),
                       p + shift, _bounce(p[:, 2])) for name, p, frames in v]
            for k, v in raw.items()}


def fly(x0: np.ndarray, t: np.ndarray, params: BallParams) -> np.ndarray:
    """Positions (T, 3) [m] at the sample times t (T,) [s] of the flight from x0 (9,)."""
    n = np.rint(t / FRAME_PERIOD).astype(int) if np.allclose(
        t / FRAME_PERIOD, np.rint(t / FRAME_PERIOD)) else None
    if n is not None:
        _, X, _ = simulate(x0, float(n[-1]) * FRAME_PERIOD, FRAME_PERIOD, params)
        return X[n, 0:3]
    _, X, _ = simulate(x0, float(t[-1]), 0.001, params)
    return X[np.rint(t / 0.001).astype(int), 0:3]


def fly_free(X0: np.ndarray, t: np.ndarray, params: BallParams, substeps: int = 2
             ) -> np.ndarray:
    """Positions (N, T, 3) [m] of free flights (no table) from X0 (N, 9) at the times t (T,).

    ``substeps`` RK4 steps (`pingpong.ball.rk4_step`, batched) between samples.
    """
    X = np.ascontiguousarray(X0, dtype=float).copy()
    out = np.empty((X.shape[0], t.size, 3))
    out[:, 0] = X[:, 0:3]
    for k in range(1, t.size):
        h = (t[k] - t[k - 1]) / substeps
        for _ in range(substeps):
            X = rk4_step(X, h, params)
        out[:, k] = X[:, 0:3]
    return out


def fit_before(flight: Flight, params: BallParams) -> np.ndarray:
    """The state (9,) at the first sample that best flies the samples before the bounce.

    Least squares on the positions (scipy's trust region, the spin within ``SPIN_BOUND``),
    the Jacobian by forward differences flown in one batch.
    """
    k = flight.bounce - 1
    t, p = flight.t[:k], flight.p[:k]
    v0 = (p[3] - p[0]) / (t[3] - t[0])
    v0[2] += 0.5 * params.gravity * (t[3] - t[0])
    steps = np.array([1e-5] * 3 + [1e-4] * 3 + [0.5] * 3)

    def fun(x: np.ndarray) -> np.ndarray:
        return (fly_free(x[None], t, params)[0] - p).ravel()

    def jac(x: np.ndarray) -> np.ndarray:
        X = np.tile(x, (10, 1))
        X[1:] += np.diag(steps)
        P = fly_free(X, t, params).reshape(10, -1)
        return ((P[1:] - P[0]) / steps[:, None]).T

    bound = np.array([np.inf] * 6 + [SPIN_BOUND] * 3)
    sol = least_squares(fun, np.concatenate([p[0], v0, np.zeros(3)]), jac=jac, bounds=(-bound,
                        bound), x_scale=np.array([0.01] * 3 + [0.1] * 3 + [20.0] * 3),
                        max_nfev=200)
    return sol.x


def after_errors(flight: Flight, x0: np.ndarray, params: BallParams) -> np.ndarray:
    """Position errors (AFTER,) [m] of the predicted flight on the samples after the bounce."""
    idx = np.arange(flight.bounce + 1, min(flight.bounce + 1 + AFTER, len(flight.t)))
    pred = fly(x0, flight.t[:idx[-1] + 1], params)[idx]
    return np.linalg.norm(pred - flight.p[idx], axis=1)


def params_with(base: BallParams, **changes: float) -> BallParams:
    """``base`` with the given coefficients (a fit's candidate)."""
    return dataclasses.replace(base, **changes)


def median_after_error(flights: list[Flight], params: BallParams) -> float:
    """Median [m] over flights and samples of `after_errors` (each flight fitted before)."""
    errors = [after_errors(f, fit_before(f, params), params) for f in flights]
    return float(np.median(np.concatenate(errors))) if errors else math.nan
