"""The lean's geometry: where the arm's mount goes when the trunk leans (``lean_range_deg``).

The two lean joints (``stepping.lean_joints``: the waist, then the shoulder girdle) are revolute
about parallel axes. The controller holds the girdle at minus the waist's angle theta, so the
mount stays level and moves as the lever l (from the waist's axis to the girdle's, W) turns
about the waist's axis a (unit, W). With f = a x l / |l| the forward direction and h = |l|:

    offset(theta) = h sin(theta) f - (1 - cos(theta)) l        [m, W]

(Rodrigues' formula for l perpendicular to a). For the humanoid, h = 0.58 m and f = +y of W:
30 deg take the mount 0.29 m toward the table and 0.08 m down. The geometry is read once per
robot section from its model, at the nominal stance.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import pickle

import numba
import numpy as np

from pingpong.exceptions import ModelError

from ._spec import RobotSpec

__all__ = ["LeanGeometry", "lean_geometry", "lean_offset"]


@dataclasses.dataclass(frozen=True)
class LeanGeometry:
    """The lean of a stepping robot (module docstring).

    Attributes:
        axis_W: The waist's axis a, unit, shape (3,), W.
        lever_W: The lever l from the waist's axis to the girdle's, shape (3,) [m], W.
        lo: Lower end of the lean's range [rad].
        hi: Upper end of the lean's range [rad].
        v_max: Speed limit [rad/s].
        a_max: Acceleration limit [rad/s^2].

    """

    axis_W: np.ndarray
    lever_W: np.ndarray
    lo: float
    hi: float
    v_max: float
    a_max: float

    @property
    def height(self) -> float:
        """The lever's length h = |l| [m]."""
        return float(np.linalg.norm(self.lever_W))

    @functools.cached_property
    def forward_W(self) -> np.ndarray:
        """The forward direction f = a x l / |l|, unit, shape (3,), W."""
        return np.cross(self.axis_W, self.lever_W) / self.height

    def offset_W(self, theta: float) -> np.ndarray:
        """The mount's move at lean angle theta [rad], shape (3,) [m], W (`lean_offset`)."""
        return lean_offset(self._arrays, float(theta))

    def offsets_W(self, theta: np.ndarray) -> np.ndarray:
        """`offset_W` of each angle of ``theta`` (n,) [rad]: shape (n, 3) [m], W."""
        out = np.empty((np.size(theta), 3))
        for i, angle in enumerate(np.asarray(theta, dtype=float).ravel()):
            out[i] = lean_offset(self._arrays, float(angle))
        return out

    def arrays(self) -> np.ndarray:
        """[h, f (3), l (3), lo, hi, v_max, a_max] as the compiled kernels take it, shape (11,)."""
        return self._arrays.copy()

    @functools.cached_property
    def _arrays(self) -> np.ndarray:
        return np.array([self.height, *self.forward_W, *self.lever_W, self.lo, self.hi,
                         self.v_max, self.a_max], dtype=float)


@numba.njit("float64[::1](float64[::1], float64)", cache=True, nogil=True)
def lean_offset(lean: np.ndarray, theta: float) -> np.ndarray:
    """The mount's move offset(theta) (module docstring), shape (3,) [m], W.

    ``lean`` is `LeanGeometry.arrays` (11,), ``theta`` the lean angle [rad].
    """
    s, c = math.sin(theta), 1.0 - math.cos(theta)
    out = np.empty(3)
    for i in range(3):
        out[i] = lean[0] * s * lean[1 + i] - c * lean[4 + i]
    return out


def lean_geometry(spec: RobotSpec) -> LeanGeometry | None:
    """The lean of a robot section, or None where it has none (a fixed base, or the lean off).

    Raises:
        ModelError: The lean joints are missing, not revolute, beyond their limits, or their
            axes are not parallel; the message names the ``robot.stepping.<field>``.

    """
    if spec.base != "stepping" or not spec.stepping.leans:
        return None
    return _read(pickle.dumps(spec))


@functools.lru_cache(maxsize=16)
def _read(spec_bytes: bytes) -> LeanGeometry:
    """`lean_geometry` of a section given pickled (the cache's key)."""
    from pydrake.multibody.plant import MultibodyPlant

    from ._assembly import add_robot
    from ._model import make_parser

    spec = pickle.loads(spec_bytes)
    plant = MultibodyPlant(0.0)
    handles = add_robot(plant, make_parser(plant), spec, stepping=True)
    plant.Finalize()
    context = plant.CreateDefaultContext()
    waist, girdle = handles.lean_joints
    X_WJ = waist.frame_on_child().CalcPoseInWorld(context)
    axis = X_WJ.rotation().multiply(waist.revolute_axis())
    axis_g = girdle.frame_on_child().CalcPoseInWorld(context).rotation().multiply(
        girdle.revolute_axis())
    if abs(abs(float(axis @ axis_g)) - 1.0) > 1e-9:
        raise ModelError(f"robot.stepping.lean_joints: the axes of {waist.name()!r} and "
                         f"{girdle.name()!r} must be parallel, got {axis} and {axis_g} in W")
    lever = girdle.frame_on_child().CalcPoseInWorld(context).translation() - X_WJ.translation()
    lever = lever - float(lever @ axis) * axis
    if np.linalg.norm(lever) < 1e-3:
        raise ModelError(f"robot.stepping.lean_joints: {girdle.name()!r} lies on the axis of "
                         f"{waist.name()!r}: the lean would not move the arm's mount")
    step = spec.stepping
    lo, hi = step.lean_range
    return LeanGeometry(axis / np.linalg.norm(axis), lever, lo, hi, float(step.lean_v_max),
                        float(step.lean_a_max))
