"""The arm's compiled bounds, read once per kinematics: clearance, reach and blade (see each).

`compiled_bounds` reads the clearance bound's geometry from the scene and checks it against
Drake's distances at a few postures (and, for a robot that leans, at a lean), then derives the
reach bound from the chain and the blade test from the clearance bound.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from pydrake.systems.framework import Context

from ._blade import BladeClash
from ._chain import ArmChain
from ._clearance import ClearanceBound
from ._lean import LeanGeometry
from ._model import ArmScene
from ._reach import ReachBound

__all__ = ["compiled_bounds"]


def compiled_bounds(scene: ArmScene, context: Context, chain: ArmChain,
                    limits: tuple[np.ndarray, np.ndarray], posture: np.ndarray,
                    lean: LeanGeometry | None,
                    positions: Callable[[np.ndarray, np.ndarray, float], np.ndarray]
                    ) -> tuple[ClearanceBound | None, ReachBound, BladeClash | None]:
    """(clearance bound or None, reach bound, blade test or None) of an arm's scene.

    Args:
        scene: The arm's scene (plant, scene graph, robot handles, layout).
        context: The diagram's root context holding both (its positions are changed).
        chain: The arm's chain.
        limits: The joint limits (lower, upper), each (7,) [rad].
        posture: The ready posture, shape (7,) [rad].
        lean: The robot's lean, or None.
        positions: The plant's positions at (q (7,) [rad], stance (2,) [m], lean [rad]).

    """
    lo, hi = limits
    stance = np.array([0.3, -0.2]) if scene.layout.base.size else np.zeros(2)
    postures = [posture, lo + 0.3 * (hi - lo), lo + 0.8 * (hi - lo)]
    samples = [(q, stance, 0.0) for q in postures]
    if lean is not None:  # (leaning two thirds of the way: the trunk's placement)
        samples.append((posture, stance, lean.lo + 2 / 3 * (lean.hi - lean.lo)))
    clearance = ClearanceBound.from_scene(
        scene.plant, scene.scene_graph, context, chain, scene.robot, lean,
        [(q, b, angle, positions(q, b, angle)) for q, b, angle in samples])
    return (clearance, ReachBound.from_chain(chain, lo, hi, postures),
            BladeClash.from_clearance(clearance, chain))
