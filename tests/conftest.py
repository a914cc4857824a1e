"""Session-wide fixtures: the expensive objects every test module shares, built once.

Fixtures here are read-only by contract: a test that needs to change one makes a copy
(``copy.deepcopy``) so that no test depends on another's order or outcome.
"""

from __future__ import annotations

import pytest

from pingpong.learning import Demonstration, learn_strike_model, load_demonstrations
from pingpong.robot import ArmKinematics


@pytest.fixture(scope="session")
def demonstrations() -> list[Demonstration]:
    """The shipped (synthetic) strike demonstrations."""
    return load_demonstrations()


@pytest.fixture(scope="session")
def strike_model(demonstrations: list[Demonstration]):
    """The SADMP strike model learned from the shipped demonstrations (seed 0), learned once."""
    return learn_strike_model(demonstrations, seed=0)


@pytest.fixture(scope="session")
def arm_kinematics() -> ArmKinematics:
    """The humanoid arm's kinematics (IK, FK, Jacobians): a Drake plant built once."""
    return ArmKinematics()
