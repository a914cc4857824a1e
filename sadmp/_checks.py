"""Input validation shared by the :mod:`sadmp` modules (private)."""

from __future__ import annotations

import math

import numpy as np

from .exceptions import InvalidDemonstrationError, InvalidParameterError

__all__ = ["MAX_STEPS", "as_demo", "as_vector", "finite_vector", "goal_velocity_like",
           "grid_steps", "kernel_count", "kernel_counts", "positive"]

#: The most grid steps one rollout may take (10 million: 80 MB a DoF and output).
MAX_STEPS = 10_000_000


def as_demo(t: object, x: object, name: str = "demonstration") -> tuple[np.ndarray, np.ndarray]:
    """Validate one demonstration and return it as float arrays.

    Args:
        t: Time stamps, shape (T,), in seconds, strictly increasing.
        x: Samples, shape (T,) or (T, D).
        name: How to call the demonstration in error messages.

    Returns:
        ``(t, x)`` with ``t`` shape (T,) and ``x`` shape (T, D).

    Raises:
        InvalidDemonstrationError: on NaN/inf, fewer than two samples, mismatched
            lengths or non-increasing times.
    """
    t_arr = np.asarray(t, dtype=float)
    x_arr = np.asarray(x, dtype=float)
    if t_arr.ndim != 1:
        raise InvalidDemonstrationError(f"{name}: t must have shape (T,), got {t_arr.shape}")
    if x_arr.ndim == 1:
        x_arr = x_arr[:, None]
    if x_arr.ndim != 2:
        raise InvalidDemonstrationError(f"{name}: x must have shape (T, D), got {x_arr.shape}")
    if t_arr.shape[0] != x_arr.shape[0]:
        raise InvalidDemonstrationError(
            f"{name}: t has {t_arr.shape[0]} samples but x has {x_arr.shape[0]}"
        )
    if t_arr.shape[0] < 2:
        raise InvalidDemonstrationError(
            f"{name}: needs at least two samples, got {t_arr.shape[0]}"
        )
    if not np.all(np.isfinite(t_arr)):
        i = int(np.flatnonzero(~np.isfinite(t_arr))[0])
        raise InvalidDemonstrationError(f"{name}: t[{i}] is {t_arr[i]} (not finite)")
    if not np.all(np.isfinite(x_arr)):
        i, d = (int(v) for v in np.argwhere(~np.isfinite(x_arr))[0])
        raise InvalidDemonstrationError(f"{name}: x[{i}, {d}] is {x_arr[i, d]} (not finite)")
    dt = np.diff(t_arr)
    if np.any(dt <= 0.0):
        i = int(np.flatnonzero(dt <= 0.0)[0])
        raise InvalidDemonstrationError(
            f"{name}: times must increase strictly, but t[{i}]={t_arr[i]!r} "
            f"and t[{i + 1}]={t_arr[i + 1]!r}"
        )
    return t_arr, x_arr


def as_vector(value: object, n_dims: int, name: str) -> np.ndarray:
    """Return ``value`` as a finite float vector of shape (n_dims,) (scalars broadcast)."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n_dims, float(arr))
    arr = arr.reshape(-1) if arr.ndim == 2 and 1 in arr.shape else arr
    if arr.shape != (n_dims,):
        raise InvalidParameterError(f"{name} must have shape ({n_dims},), got {arr.shape}")
    return finite_vector(arr, name)


def finite_vector(arr: np.ndarray, name: str) -> np.ndarray:
    """Raise if ``arr`` (any shape) holds NaN or inf, naming the first bad entry."""
    if not np.isfinite(arr).all():
        idx = tuple(int(i) for i in np.argwhere(~np.isfinite(arr))[0])
        where = f"{name}[{', '.join(str(i) for i in idx)}]" if idx else name
        raise InvalidParameterError(f"{where} is {arr[idx]} (not finite)")
    return arr


def goal_velocity_like(goal_velocity: object, goal: np.ndarray) -> np.ndarray:
    """A requested final velocity for goals (D,) or (B, D): a scalar, (D,) or their shape."""
    gd = np.asarray(goal_velocity, dtype=float)
    d = goal.shape[-1]
    if gd.ndim != 0 and gd.shape != (d,) and gd.shape != goal.shape:
        raise InvalidParameterError(f"goal_velocity must have shape ({d},) or the goal's "
                                    f"shape {goal.shape}, got {gd.shape}")
    return finite_vector(gd, "goal_velocity")


def positive(value: float, name: str) -> float:
    """Return ``value`` as float if it is finite and > 0, else raise."""
    v = float(value)
    if not math.isfinite(v) or v <= 0.0:
        raise InvalidParameterError(f"{name} must be a finite number > 0, got {value!r}")
    return v


def candidates(values: object, name: str, allow_inf: bool = False) -> tuple[float, ...]:
    """Return a non-empty list of candidates as a tuple of positive floats, else raise.

    Each is finite and > 0 (`positive`); with ``allow_inf`` also ``inf``.
    """
    try:
        items = tuple(values)
    except TypeError:
        raise InvalidParameterError(f"{name} must be a list of numbers, got {values!r}") from None
    if not items:
        raise InvalidParameterError(f"{name} must hold at least one candidate, got {values!r}")
    return tuple(math.inf if allow_inf and v == math.inf else positive(v, name) for v in items)


def _is_count(value: object) -> bool:
    return isinstance(value, int | np.integer) and not isinstance(value, bool) and value >= 2


def kernel_count(value: object, name: str = "n_kernels") -> int:
    """``value`` if it is one kernel count (an int >= 2), else raise."""
    if not _is_count(value):
        raise InvalidParameterError(f"{name} must be an integer >= 2, got {value!r}")
    return int(value)  # type: ignore[arg-type]


def kernel_counts(value: object, name: str = "n_kernels") -> int | tuple[int, ...]:
    """``value`` if it is a kernel count (an int >= 2) or a sequence of them, else raise."""
    if _is_count(value):
        return int(value)  # type: ignore[arg-type]
    if isinstance(value, list | tuple) and value and all(_is_count(v) for v in value):
        return tuple(int(v) for v in value)
    raise InvalidParameterError(
        f"{name} must be an integer >= 2 or a non-empty list of them, got {value!r}")


def grid_steps(duration: float, dt: float) -> int:
    """The number of grid steps of ``duration`` at ``dt``; raise above `MAX_STEPS`."""
    steps = duration / dt
    if not steps <= MAX_STEPS:
        raise InvalidParameterError(
            f"duration / dt must be at most {MAX_STEPS} steps, got {duration!r} / {dt!r} = "
            f"{steps:.3g}")
    return int(round(steps))
