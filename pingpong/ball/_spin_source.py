"""Where a recorded ball's spin comes from, and DeepMind's fitted states turned into ours.

A ball record may carry ``"spin_source"``: ``"measured"`` (a physical spin, used as is) or
``"deepmind_mujoco"`` (the default when the key is absent). DeepMind's rally states carry
spins fitted with its MuJoCo ball model, whose lift is linear in the spin (a = k_m w x v,
k_m = 0.008, drag 0.13 1/m, no spin decay) and whose table is livelier (restitution 0.97,
friction 0.1): effective spins, several times below the physical ones under a lift that
saturates with the spin parameter. `convert_deepmind_spin` finds the state under the
project's model whose flight keeps the recorded one (DeepMind's model, table included, flown
from the recorded state) up to the ball's bounce on the robot's half (y < 0): least squares
on the positions every 10 ms and on that bounce's point (weighted as five samples: where the
ball lands on the robot's half matters most to the robot). A flight without an earlier
bounce (a rally ball) keeps its recorded position and velocity and has its spin fitted; a
flight that bounces first on the server's half (a serve) has its velocity fitted too, since
no spin makes up for the other table at that bounce. Each spin component stays within ``MAX_SPIN``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import replace

import numba
import numpy as np
from scipy.optimize import least_squares

from ._step_kernel import step_row, step_rows_kernel
from ._table import BallModelError, BallParams, ball_phys

__all__ = ["DEEPMIND_MUJOCO", "MEASURED", "SPIN_SOURCES", "deepmind_params",
           "convert_deepmind_spin", "reference_flight", "spin_source"]

MEASURED = "measured"
DEEPMIND_MUJOCO = "deepmind_mujoco"
SPIN_SOURCES = (MEASURED, DEEPMIND_MUJOCO)

_STEP = 0.005  # s, step of the matched flights (bounces located inside a step)
_SAMPLE = 2  # steps between matched positions (10 ms)
_LONGEST = 1.5  # s, longest flight matched
_LANDING_STEPS = 60  # steps flown past the reference's end to find a flight's landing
_LANDING_WEIGHT = 5.0  # -, weight of the landing on the robot's half (against one sample)
_FD_V, _FD_W = 1e-5, 1e-3  # forward-difference steps of the fit [m/s, rad/s]
#: Largest converted spin per axis [rad/s] (elite strokes reach about 1,000 rad/s).
MAX_SPIN = 1500.0


def spin_source(record: dict) -> str:
    """The record's ``spin_source`` (``deepmind_mujoco`` if absent), checked.

    Raises:
        BallModelError: Any other value (the message names the field and the value).
    """
    value = record.get("spin_source", DEEPMIND_MUJOCO)
    if value not in SPIN_SOURCES:
        raise BallModelError(f"ball state field 'spin_source' must be one of {SPIN_SOURCES}, "
                             f"got {value!r} (id {record.get('id')!r})")
    return value


def deepmind_params(params: BallParams) -> BallParams:
    """DeepMind's MuJoCo ball model in our terms.

    Linear lift 0.008, drag 0.13 1/m, no spin decay; its table's restitution 0.97 and friction
    0.1 (rolling cap, no grip). The ball, gravity and the paddle are those of ``params``.
    """
    return replace(params, k_magnus=0.008, k_drag=0.13, lift_max=0.0, spin_decay=0.0,
                   table_restitution=0.97, table_restitution_slope=0.0, table_friction=0.1,
                   table_grip=0.0)


@numba.njit("Tuple((float64[:, :, ::1], float64[:, ::1]))(float64[:, ::1], int64, "
            "UniTuple(float64, 16))", cache=True, nogil=True)
def _fly_kernel(X0: np.ndarray, n: int, phys: tuple) -> tuple[np.ndarray, np.ndarray]:
    """`_fly` compiled: `step_row` of each row (the table, net and floor events included)."""
    rows, radius = X0.shape[0], phys[5]
    out = np.empty((rows, n // _SAMPLE, 3))
    landing = np.empty((rows, 2))
    x, xn, work, ev = np.empty((1, 9)), np.empty((1, 9)), np.empty((1, 9)), np.empty(6)
    for i in range(rows):
        for j in range(9):
            x[0, j] = X0[i, j]
        found, moving = False, True
        for k in range(1, n + _LANDING_STEPS + 1):
            if moving:
                moving = step_row(x, _STEP, phys, xn, work, ev)
            else:
                for j in range(9):
                    xn[0, j] = x[0, j]
                ev[0] = math.nan
            if not found and not math.isnan(ev[0]) and ev[2] < 0.0:
                landing[i, 0], landing[i, 1], found = ev[1], ev[2], True
            elif (not found and math.isnan(ev[0]) and x[0, 2] >= radius > xn[0, 2]
                  and xn[0, 1] < 0.0):
                frac = (x[0, 2] - radius) / (x[0, 2] - xn[0, 2])
                landing[i, 0] = x[0, 0] + frac * (xn[0, 0] - x[0, 0])
                landing[i, 1] = x[0, 1] + frac * (xn[0, 1] - x[0, 1])
                found = True
            for j in range(9):
                x[0, j] = xn[0, j]
            if k <= n - n % _SAMPLE and k % _SAMPLE == 0:
                for j in range(3):
                    out[i, k // _SAMPLE - 1, j] = x[0, j]
            if k >= n and found:
                break
        if not found:
            landing[i, 0], landing[i, 1] = x[0, 0], x[0, 1]
    return out, landing


def _fly(X0: np.ndarray, n: int, phys: tuple) -> tuple[np.ndarray, np.ndarray]:
    """Positions every _SAMPLE steps of n steps of the rows X0 (N, 9), and their landings.

    The table, net and floor events of `step_row` included (a stopped row stays). Returns
    (positions (N, n // _SAMPLE, 3) [m], the first descent through z = radius on the robot's
    half (y < 0) of each row, a table bounce or interpolated off the table, within
    n + _LANDING_STEPS steps (x, y) (N, 2) [m]; the last position where there is none).
    """
    return _fly_kernel(np.ascontiguousarray(X0, dtype=float), int(n), phys)


def reference_flight(x0: np.ndarray, params: BallParams) -> tuple[int, int]:
    """The steps and earlier bounces of DeepMind's model flown from the recorded state x0 (9,).

    Returns (steps of _STEP to the last 10 ms sample before the robot-half bounce, table
    bounces before that bounce). The flight ends at the first table bounce on the robot's
    half (y < 0), the net, the floor, or after _LONGEST.
    """
    phys = ball_phys(deepmind_params(params))
    X = np.ascontiguousarray(x0[None], dtype=float)
    alive = np.ones(1, dtype=bool)
    earlier = 0
    for k in range(1, int(_LONGEST / _STEP) + 1):
        X, ev = step_rows_kernel(X, _STEP, alive, phys)
        if not math.isnan(ev[0, 0]):
            if ev[0, 2] < 0.0:
                return max(k - 1, _SAMPLE), earlier
            earlier += 1
        if not alive[0]:
            return max(k - 1, _SAMPLE), earlier
    return int(_LONGEST / _STEP), earlier


def convert_deepmind_spin(x: np.ndarray, params: BallParams) -> np.ndarray:
    """The state x (9,) with its DeepMind-fitted spin replaced by ours (module docstring).

    Args:
        x: Recorded state [p, v, w], shape (9,) [m, m/s, rad/s], W.
        params: The project's ball model.

    Returns:
        The state with the converted spin, shape (9,).
    """
    return np.array(_convert(tuple(float(a) for a in x), _key(params)))


def _key(params: BallParams) -> tuple:
    """A hashable key of ``params`` (the conversion's cache)."""
    return tuple(sorted(vars(params).items()))


def _first_spin(x0: np.ndarray, params: BallParams) -> np.ndarray:
    """The start of the spin fit (3,) [rad/s].

    DeepMind's spin across the velocity scaled to the same lift at the start under C_L(S)
    (20 times where C_L cannot reach it), within MAX_SPIN; its spin along the velocity, which
    lifts in neither model, as recorded.
    """
    w_dm = x0[6:9]
    speed = max(float(np.linalg.norm(x0[3:6])), 1e-6)
    s_dm = params.radius * float(np.linalg.norm(np.cross(w_dm, x0[3:6]))) / speed**2
    need = 0.008 * s_dm / (params.k_aero * params.radius)  # the C_L DeepMind's lift has
    scale = 20.0
    if params.lift_max > 0.0 and need < 0.95 * params.lift_max:
        scale = params.lift_half_spin * need / (params.lift_max - need) / max(s_dm, 1e-12)
    v_hat = x0[3:6] / speed
    w_par = (w_dm @ v_hat) * v_hat  # lifts in neither model: kept as recorded
    w_perp = w_dm - w_par
    norm = max(float(np.linalg.norm(w_perp)), 1e-12)
    return np.clip(w_par + w_perp * min(scale, MAX_SPIN / norm * 0.99),
                   -0.99 * MAX_SPIN, 0.99 * MAX_SPIN)


def _starts(x0: np.ndarray, params: BallParams, earlier: int) -> list[np.ndarray]:
    """The spins (3,) [rad/s] the fit starts from.

    `_first_spin`; for a serve also DeepMind's own and none (its fit has local minima: the
    best of the three is kept).
    """
    first = _first_spin(x0, params)
    return [first] if not earlier else [first, x0[6:9].copy(), np.zeros(3)]


@functools.lru_cache(maxsize=4096)
def _convert(x: tuple, key: tuple) -> tuple:
    """`convert_deepmind_spin` of a state tuple (cached: a record is converted once)."""
    params = BallParams(**dict(key))
    x0 = np.array(x)
    if not np.any(x0[6:9]):
        return x
    n, earlier = reference_flight(x0, params)
    target, target_landing = (a[0] for a in _fly(x0[None], n, ball_phys(deepmind_params(
        params))))
    phys = ball_phys(params)
    free = slice(3, 9) if earlier else slice(6, 9)  # a serve: velocity and spin
    n_free = free.stop - free.start
    steps = np.array([_FD_V] * 3 + [_FD_W] * 3)[6 - n_free:]
    cache: dict = {}

    def flights(theta: np.ndarray) -> np.ndarray:
        key_ = theta.tobytes()
        if key_ not in cache:
            X = np.repeat(x0[None], len(theta) + 1, axis=0)
            X[:, free] = theta
            X[1:, free] += np.diag(steps)
            cache.clear()
            flown, landing = _fly(X, n, phys)
            cache[key_] = np.concatenate([(flown - target).reshape(len(X), -1), _LANDING_WEIGHT * (
                landing - target_landing)], axis=1)
        return cache[key_]

    def residual(theta: np.ndarray) -> np.ndarray:
        return flights(theta)[0]

    def jacobian(theta: np.ndarray) -> np.ndarray:
        d = flights(theta)
        return ((d[1:] - d[0]) / steps[:, None]).T

    bound = np.concatenate([np.full(n_free - 3, np.inf), np.full(3, MAX_SPIN)])
    best = None
    for w_start in _starts(x0, params, earlier):
        start = np.concatenate([x0[3:6][:n_free - 3], w_start])
        scale = np.concatenate([np.ones(n_free - 3), np.full(3, max(
            1.0, float(np.linalg.norm(w_start))))])
        sol = least_squares(residual, start, jac=jacobian, bounds=(-bound, bound),
                            x_scale=scale, max_nfev=60)
        if np.all(np.isfinite(sol.x)) and (best is None or sol.cost < best.cost):
            best = sol
    theta = best.x if best is not None else x0[free]
    out = x0.copy()
    out[free] = theta
    if not np.all(np.isfinite(out)):
        raise BallModelError(f"spin conversion failed for the state {np.round(x0, 3)}")
    return tuple(float(a) for a in out)
