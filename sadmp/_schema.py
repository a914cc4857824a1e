"""Validation of the plain-data (JSON) form of the saved models (private).

Every ``from_dict`` checks its input here before building anything, so that a model file with
a missing field, a value of the wrong type, a NaN or inf, or arrays whose shapes disagree with
one another raises :class:`~sadmp.exceptions.ModelFileError` naming the field, instead of
loading and producing wrong trajectories later. The shapes are checked against the model's
own counts: D DoFs (one entry of ``system.kernels`` per DoF), N_d kernels of DoF d (its
``centers``), M styles (``n_styles``) and P points per PDM trajectory (``n_points``).

Messages read ``<field>: <problem>``, e.g. ``principal_weights: expected 2 styles (n_styles),
got 1``; nested fields are written ``system.kernels[1].centers`` and array entries
``goal[2]``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .exceptions import ModelFileError

__all__ = ["check_system", "check_dmp", "check_sadmp", "check_pdm", "describe"]

#: One axis of an expected array shape: (size or None for "any, but the same in every row",
#: what the entries are, which field the size comes from).
Axis = tuple[int | None, str, str]

_LEARNING = ("lstsq", "lms")
_INT_LIMIT = 2**62  # integer arrays (labels, kernel counts) must fit an int64


def describe(value: object) -> str:
    """Short JSON-flavoured description of a value for error messages."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f"the string {value[:40]!r}"
    if isinstance(value, list):
        return f"an array of {len(value)}"
    if isinstance(value, dict):
        return "an object"
    return repr(value)


def _join(prefix: str, key: str) -> str:
    return f"{prefix}.{key}" if prefix else key


def _object(value: object, name: str) -> dict:
    if not isinstance(value, dict):
        raise ModelFileError(f"{name}: expected a JSON object, got {describe(value)}")
    return value


def _get(data: dict, key: str, prefix: str) -> object:
    if key not in data:
        raise ModelFileError(f"{_join(prefix, key)}: missing field")
    return data[key]


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _as_float(value: int | float) -> float:
    """``float(value)``; inf for integers beyond the float range (JSON allows any length)."""
    try:
        return float(value)
    except OverflowError:
        return math.inf if value > 0 else -math.inf


def _number(value: object, name: str) -> float:
    """A finite JSON number (not a boolean, string or null)."""
    if not _is_number(value):
        raise ModelFileError(f"{name}: expected a number, got {describe(value)}")
    v = _as_float(value)  # type: ignore[arg-type]
    if not math.isfinite(v):
        raise ModelFileError(f"{name}: expected a finite number, got {v}")
    return v


def _positive(value: object, name: str) -> float:
    v = _number(value, name)
    if v <= 0.0:
        raise ModelFileError(f"{name}: expected a number > 0, got {value!r}")
    return v


def _in_range(value: object, name: str, low: float, high: float, closed_low: bool) -> float:
    v = _number(value, name)
    if not ((low <= v if closed_low else low < v) and v < high):
        bracket = "[" if closed_low else "("
        raise ModelFileError(f"{name}: expected a number in {bracket}{low}, {high}), "
                             f"got {value!r}")
    return v


def _integer(value: object, name: str, minimum: int | None = None) -> int:
    if not isinstance(value, int) or isinstance(value, bool):
        raise ModelFileError(f"{name}: expected an integer, got {describe(value)}")
    if minimum is not None and value < minimum:
        raise ModelFileError(f"{name}: expected an integer >= {minimum}, got {value}")
    return value


def _boolean(value: object, name: str) -> bool:
    if not isinstance(value, bool):
        raise ModelFileError(f"{name}: expected true or false, got {describe(value)}")
    return value


def _index(name: str, idx: tuple[int, ...]) -> str:
    return f"{name}[{', '.join(str(i) for i in idx)}]" if idx else name


def _array(value: object, name: str, axes: Sequence[Axis], *, integer: bool = False
           ) -> np.ndarray:
    """A rectangular array of finite numbers with the expected shape.

    Args:
        value: The nested JSON lists.
        name: The field, for messages.
        axes: One :data:`Axis` per dimension.
        integer: Entries must be JSON integers (then an int array is returned).

    Returns:
        The array (float, or int if ``integer``).
    """
    level: list[tuple[tuple[int, ...], object]] = [((), value)]
    shape: list[int] = []
    for size, noun, source in axes:
        expected, first = size, ()
        what = f"{size} {noun}" if size is not None else noun
        for idx, item in level:
            if not isinstance(item, list):
                raise ModelFileError(
                    f"{_index(name, idx)}: expected an array of {what}, got {describe(item)}")
            if expected is None:
                expected = len(item)
                first = idx
            elif len(item) != expected:
                if size is not None:
                    raise ModelFileError(f"{_index(name, idx)}: expected {size} {noun} "
                                         f"({source}), got {len(item)}")
                raise ModelFileError(f"{_index(name, idx)}: expected {expected} {noun} like "
                                     f"{_index(name, first)}, got {len(item)}")
        shape.append(0 if expected is None else expected)
        level = [(idx + (i,), sub) for idx, item in level for i, sub in enumerate(item)]
    for idx, leaf in level:
        if not _is_number(leaf) or (integer and not isinstance(leaf, int)):
            word = "an integer" if integer else "a number"
            raise ModelFileError(f"{_index(name, idx)}: expected {word}, got {describe(leaf)}")
        if integer and not -_INT_LIMIT < leaf < _INT_LIMIT:  # type: ignore[operator]
            raise ModelFileError(f"{_index(name, idx)}: integer {leaf} is out of range")
        if not integer and not math.isfinite(_as_float(leaf)):  # type: ignore[arg-type]
            raise ModelFileError(f"{_index(name, idx)}: expected a finite number, "
                                 f"got {_as_float(leaf)}")  # type: ignore[arg-type]
    kind = int if integer else float
    return np.array([leaf for _, leaf in level], dtype=kind).reshape(shape)


def _smoothing(data: dict, prefix: str) -> None:
    value = data.get("smoothing")
    if value is None or value == "auto":
        return
    name = _join(prefix, "smoothing")
    if not _is_number(value):
        raise ModelFileError(f"{name}: expected null, \"auto\" or a number >= 0, "
                             f"got {describe(value)}")
    if _number(value, name) < 0.0:
        raise ModelFileError(f"{name}: expected a number >= 0, got {value!r}")


def _padding(weights: np.ndarray, counts: Sequence[int], name: str) -> None:
    """Slots past a DoF's kernel count are padding and hold weight 0 (see KernelBank)."""
    for d, n in enumerate(counts):
        if np.any(weights[..., d, n:] != 0.0):
            raise ModelFileError(
                f"{name}: DoF {d} has {n} kernels (system.kernels[{d}]) but non-zero "
                f"weights past them: the kernel count does not match the weights")


# -- the parts ------------------------------------------------------------------------------
def check_system(value: object, prefix: str = "system") -> tuple[int, ...]:
    """Validate a :meth:`DMPSystem.to_dict` and return the kernel count of each DoF."""
    data = _object(value, prefix or "system")
    for key in ("K", "D", "alpha"):
        _positive(_get(data, key, prefix), _join(prefix, key))
    _boolean(_get(data, "final_velocity", prefix), _join(prefix, "final_velocity"))
    name = _join(prefix, "kernels")
    kernels = _get(data, "kernels", prefix)
    if not isinstance(kernels, list) or not kernels:
        raise ModelFileError(f"{name}: expected a non-empty array (one kernel set per DoF), "
                             f"got {describe(kernels)}")
    counts = []
    for d, k in enumerate(kernels):
        kname = f"{name}[{d}]"
        k = _object(k, kname)
        c = _array(_get(k, "centers", kname), f"{kname}.centers",
                   [(None, "kernel centres", "")])
        if c.size < 1:
            raise ModelFileError(f"{kname}.centers: expected at least one kernel centre")
        if np.any((c <= 0.0) | (c > 1.0)):
            i = int(np.flatnonzero((c <= 0.0) | (c > 1.0))[0])
            raise ModelFileError(f"{kname}.centers[{i}]: expected a phase in (0, 1], "
                                 f"got {float(c[i])}")
        h = _array(_get(k, "widths", kname), f"{kname}.widths",
                   [(c.size, "kernel widths", f"{kname}.centers")])
        if np.any(h <= 0.0):
            i = int(np.flatnonzero(h <= 0.0)[0])
            raise ModelFileError(f"{kname}.widths[{i}]: expected a width > 0, got {float(h[i])}")
        counts.append(int(c.size))
    return tuple(counts)


def _check_common(data: dict, counts: tuple[int, ...]) -> None:
    """Fields shared by DMP and StyleAdaptiveDMP: n_kernels, overlap, learning, ..."""
    n_kernels = _array(_get(data, "n_kernels", ""), "n_kernels",
                       [(len(counts), "DoFs", "system.kernels")], integer=True)
    for d, (n, c) in enumerate(zip(n_kernels.tolist(), counts, strict=True)):
        if n != c:
            raise ModelFileError(f"n_kernels[{d}]: {n} kernels, but system.kernels[{d}] has "
                                 f"{c} centres")
    _in_range(_get(data, "overlap", ""), "overlap", 0.0, 1.0, closed_low=False)
    learning = _get(data, "learning", "")
    if learning not in _LEARNING:
        raise ModelFileError(f"learning: expected one of {list(_LEARNING)}, "
                             f"got {describe(learning)}")
    if _number(_get(data, "regularization", ""), "regularization") < 0.0:
        raise ModelFileError(f"regularization: expected a number >= 0, "
                             f"got {data['regularization']!r}")
    _smoothing(data, "")


def _dofs(n_dims: int) -> Axis:
    return (n_dims, "DoFs", "one per system.kernels entry")


def _kernel_slots(counts: tuple[int, ...]) -> Axis:
    return (max(counts), "weights", "the largest kernel count in system.kernels")


def check_dmp(value: object) -> None:
    """Validate a :meth:`DMP.to_dict`."""
    data = _object(value, "model")
    counts = check_system(_get(data, "system", ""))
    _check_common(data, counts)
    d = len(counts)
    w = _array(_get(data, "weights", ""), "weights", [_dofs(d), _kernel_slots(counts)])
    _padding(w, counts, "weights")
    start = _array(_get(data, "start", ""), "start", [_dofs(d)])
    goal = _array(_get(data, "goal", ""), "goal", [_dofs(d)])
    _array(_get(data, "goal_velocity", ""), "goal_velocity", [_dofs(d)])
    _positive(_get(data, "duration", ""), "duration")
    if np.array_equal(start, goal):
        raise ModelFileError(f"goal: equals start {start.tolist()} in every DoF "
                             f"(no movement was learned)")


def check_sadmp(value: object) -> None:
    """Validate a :meth:`StyleAdaptiveDMP.to_dict` (with its PDM)."""
    data = _object(value, "model")
    counts = check_system(_get(data, "system", ""))
    _check_common(data, counts)
    d = len(counts)
    m = _integer(_get(data, "n_styles", ""), "n_styles", minimum=2)
    p = _integer(_get(data, "n_points", ""), "n_points", minimum=4)
    _in_range(_get(data, "onset_fraction", ""), "onset_fraction", 0.0, 1.0, closed_low=True)
    _integer(_get(data, "seed", ""), "seed")
    if data.get("nearest_scale") is not None:
        scale = _array(data["nearest_scale"], "nearest_scale", [_dofs(d)])
        if np.any(scale <= 0.0):
            i = int(np.flatnonzero(scale <= 0.0)[0])
            raise ModelFileError(f"nearest_scale[{i}]: expected a number > 0, "
                                 f"got {float(scale[i])}")
    styles: Axis = (m, "styles", "n_styles")
    w = _array(_get(data, "principal_weights", ""), "principal_weights",
               [styles, _dofs(d), _kernel_slots(counts)])
    _padding(w, counts, "principal_weights")
    _array(_get(data, "principal_goals", ""), "principal_goals", [styles, _dofs(d)])
    tau = _array(_get(data, "principal_durations", ""), "principal_durations", [styles])
    if np.any(tau <= 0.0):
        i = int(np.flatnonzero(tau <= 0.0)[0])
        raise ModelFileError(f"principal_durations[{i}]: expected a duration > 0, "
                             f"got {float(tau[i])}")
    _array(_get(data, "principal_goal_velocities", ""), "principal_goal_velocities",
           [styles, _dofs(d)])
    _array(_get(data, "start", ""), "start", [_dofs(d)])
    check_pdm(_get(data, "pdm", ""), "pdm", n_dims=d, n_styles=m, n_points=p)
    if "local_members" in data:
        _check_members(data["local_members"])
    if "local_member_spaces" in data:  # local_space="both": each member's space
        spaces = data["local_member_spaces"]
        if not (isinstance(spaces, list) and len(spaces) == len(data.get("local_members", []))
                and all(v in ("trajectory", "weights") for v in spaces)):
            raise ModelFileError("local_member_spaces: expected 'trajectory' or 'weights' for "
                                 f"each of local_members, got {spaces!r}")
    if "demo_trajectories" in data:  # (n, n_points, D) on normalised time
        _array(data["demo_trajectories"], "demo_trajectories",
               [(None, "demonstrations", ""), (p, "points", "n_points"), _dofs(d)])


def _check_members(members: object) -> None:
    """``local_members``: a non-empty list of [h (> 0 or None: ∞), ρ > 0, π ≥ 0]."""
    if not isinstance(members, list) or not members:
        raise ModelFileError(f"local_members: expected a non-empty list, got {members!r}")
    for i, row in enumerate(members):
        ok = isinstance(row, list) and len(row) == 3 and all(
            v is None and k == 0 or isinstance(v, int | float) and not isinstance(v, bool)
            and np.isfinite(v) and (v >= 0.0 if k == 2 else v > 0.0) for k, v in enumerate(row))
        if not ok:
            raise ModelFileError(f"local_members[{i}]: expected [h > 0 or null, ridge > 0, "
                                 f"weight >= 0], got {row!r}")


def check_pdm(
    value: object,
    prefix: str = "pdm",
    *,
    n_dims: int | None = None,
    n_styles: int | None = None,
    n_points: int | None = None,
) -> None:
    """Validate a :meth:`PointDistributionModel.to_dict`.

    Args:
        value: The plain data.
        prefix: Field name of the PDM in the enclosing model (``"pdm"``), for messages.
        n_dims: D of the enclosing model, or ``None`` to take it from ``common_start``.
        n_styles: M of the enclosing model, or ``None`` to take it from the PDM.
        n_points: P of the enclosing model, or ``None`` to take it from the PDM.
    """
    data = _object(value, prefix or "pdm")

    def field(key: str) -> tuple[object, str]:
        return _get(data, key, prefix), _join(prefix, key)

    m = _integer(*field("n_styles"), minimum=1)
    if n_styles is not None and m != n_styles:
        raise ModelFileError(f"{_join(prefix, 'n_styles')}: {m}, but n_styles is {n_styles}")
    p = _integer(*field("n_points"), minimum=4)
    if n_points is not None and p != n_points:
        raise ModelFileError(f"{_join(prefix, 'n_points')}: {p}, but n_points is {n_points}")
    n_components = _integer(*field("n_components"), minimum=2)
    _in_range(*field("onset_fraction"), 0.0, 1.0, closed_low=True)
    _integer(*field("seed"))
    _integer(*field("n_init"), minimum=1)
    value, name = field("common_start")
    start = _array(value, name, [(n_dims, "DoFs", "one per system.kernels entry")])
    d = start.shape[0]
    if d < 1:
        raise ModelFileError(f"{name}: expected at least one DoF")
    value, name = field("labels")
    labels = _array(value, name, [(None, "demonstration labels", "")], integer=True)
    n = labels.shape[0]
    if n < 2:
        raise ModelFileError(f"{name}: expected at least 2 demonstrations, got {n}")
    if m > n:
        raise ModelFileError(f"{name}: {n} demonstrations cannot fill {m} styles (n_styles)")
    bad = np.flatnonzero((labels < 0) | (labels >= m))
    if bad.size:
        raise ModelFileError(f"{name}[{int(bad[0])}]: style {int(labels[bad[0]])} is not in "
                             f"0..{m - 1} (n_styles)")
    empty = np.flatnonzero(np.bincount(labels, minlength=m) == 0)
    if empty.size:
        raise ModelFileError(f"{name}: style {int(empty[0])} has no member demonstration")
    n_comp = min(n_components, n, p * d)
    demos: Axis = (n, "demonstrations", _join(prefix, "labels"))
    comps: Axis = (n_comp, "components", "min(n_components, demonstrations, n_points*DoFs)")
    coords: Axis = (p * d, "values", "n_points*DoFs")
    _array(*field("embedding"), [demos, comps])
    _array(*field("explained_variance_ratio"), [comps])
    _array(*field("pca_mean"), [coords])
    _array(*field("pca_components"), [comps, coords])
    value, name = field("principal_trajectories")
    if not isinstance(value, list) or len(value) != m:
        got = len(value) if isinstance(value, list) else describe(value)
        raise ModelFileError(f"{name}: expected {m} styles (n_styles), got {got}")
    for k, pair in enumerate(value):
        if not isinstance(pair, list) or len(pair) != 2:
            raise ModelFileError(f"{name}[{k}]: expected a [t, x] pair, got {describe(pair)}")
        t = _array(pair[0], f"{name}[{k}][0]", [(p, "time stamps", "n_points")])
        if np.any(np.diff(t) <= 0.0):
            raise ModelFileError(f"{name}[{k}][0]: time stamps must increase strictly")
        _array(pair[1], f"{name}[{k}][1]",
               [(p, "samples", "n_points"), (d, "DoFs", "one per system.kernels entry")])
