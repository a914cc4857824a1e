"""The arm's inverse dynamics: the joint torques of a motion, gravity included."""

from __future__ import annotations

import weakref

import numpy as np
from pydrake.multibody.tree import MultibodyForces

from ._kinematics import ArmKinematics

__all__ = ["joint_torques"]

#: Per kinematics: (its plant's own context, forces, plant state, accelerations), made once
_SCRATCH: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def joint_torques(kin: ArmKinematics, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
                  ) -> np.ndarray:
    """The arm's joint torques (7,) [N m] at q, q-dot, q-double-dot (each (7,) [rad, /s, /s^2]).

    Gravity included, no external force, the base axes at zero and at rest. (Drake's
    ``CalcInverseDynamics`` leaves out the force elements, gravity among them: it is added.)
    """
    plant = kin.plant
    scratch = _SCRATCH.get(kin)
    if scratch is None:
        n_q, n_v = plant.num_positions(), plant.num_velocities()
        scratch = _SCRATCH[kin] = (plant.CreateDefaultContext(), MultibodyForces(plant),
                                   np.zeros(n_q + n_v), np.zeros(n_v))
    context, forces, x, a = scratch
    arm, n_q = kin.layout.arm, plant.num_positions()
    x[arm], x[n_q + arm], a[arm] = q, qd, qdd
    plant.SetPositionsAndVelocities(context, x)
    return (plant.CalcInverseDynamics(context, a, forces)
            - plant.CalcGravityGeneralizedForces(context))[arm]
