"""Control wiring of the arm: inverse dynamics with the reference acceleration fed forward.

Diagram fragment (one implementation for every arm simulation):
reference [q, q-dot, q-double-dot] of every plant position (3 n: the base axes, if stepping, and
the seven arm joints) -> ``Demultiplexer`` -> ``InverseDynamicsController`` (desired state
[q, q-dot] and desired acceleration; estimated state from the plant) -> ``Saturation`` at the
model's effort limits -> the plant's actuation. The controller tracks base and arm together; its
model is a continuous-time plant of the same robot alone (no table).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.controllers import InverseDynamicsController
from pydrake.systems.framework import DiagramBuilder, InputPort, OutputPort
from pydrake.systems.primitives import Demultiplexer, Saturation

from pingpong._validation import Checked, param
from pingpong.exceptions import ScenarioError

from ._assembly import RobotHandles
from ._model import ArmScene, add_arm, make_parser

__all__ = ["ArmController", "ControllerParams", "add_arm_controller"]


@dataclasses.dataclass
class ControllerParams(Checked):
    """Gains of the inverse-dynamics controller, the same for every joint.

    The gains act on the joint errors in acceleration units (the controller multiplies by the
    arm's mass matrix), so they do not depend on the arm's inertia: the commanded acceleration is
    q-double-dot_ref + kp (q_ref - q) + kd (q-dot_ref - q-dot) + ki integral(q_ref - q).
    At kp 900 (30 rad/s) the humanoid's lean joints gave way under the swing: at the impact the
    shoulder girdle turned at up to 0.35 rad/s with its reference at rest, 0.02-0.09 m/s of
    the paddle's velocity (first rally balls); at 3600 the paddle's velocity error moves the
    returns' landings by a median 6 mm instead of 27 mm (docs/physics.md).
    """

    _error = ScenarioError

    # 1/s^2, position gain (natural frequency sqrt(kp) = 60 rad/s)
    kp: float = param(3600.0, gt=0.0, unit="1/s^2")
    kd: float = param(120.0, gt=0.0, unit="1/s")  # velocity gain (critically damped: 2 sqrt(kp))
    ki: float = param(0.0, ge=0.0, unit="1/s^3")  # integral gain


@dataclasses.dataclass
class ArmController:
    """Handles of the wired controller.

    Attributes:
        reference: Input of the joint reference [q rad, q-dot rad/s, q-double-dot rad/s^2],
            size 3 n for the plant's n positions (base axes and arm, in the plant's order:
            `pingpong.robot.RobotLayout.compose`; 21 for a fixed arm).
        controller: The ``InverseDynamicsController``.
        command: Output of the commanded (unsaturated) actuation, size n_u [N m, N].
        applied: Output of the applied (saturated) actuation, size n_u [N m, N].
        effort_limit: The model's effort limits per actuator, shape (n_u,) [N m, N].
    """

    reference: InputPort
    controller: InverseDynamicsController
    command: OutputPort
    applied: OutputPort
    effort_limit: np.ndarray


def _controller_plant(robot: RobotHandles) -> MultibodyPlant:
    """The controller's model: the same robot alone in a finalized continuous-time plant."""
    plant = MultibodyPlant(time_step=0.0)
    add_arm(plant, make_parser(plant), robot.spec, stepping=robot.stepping)
    plant.Finalize()
    return plant


def add_arm_controller(
    builder: DiagramBuilder, scene: ArmScene, params: ControllerParams | None = None,
    prefix: str = "",
) -> ArmController:
    """Add the inverse-dynamics controller of the arm and wire it to the plant (module doc).

    Args:
        builder: The builder holding ``scene`` (from ``add_arm_and_table``).
        scene: The arm scene whose actuation input and state output are connected.
        params: Controller gains; defaults if None.
        prefix: Prefix of the added systems' names (a second robot in the same diagram).

    Returns:
        The handles; ``reference`` still has to be connected.

    Raises:
        ValueError: A gain is negative or not finite.
    """
    params = params or ControllerParams()
    params.validate()
    plant = scene.plant
    actuators = [plant.get_joint_actuator(i) for i in plant.GetJointActuatorIndices()]
    effort = np.array([a.effort_limit() for a in actuators])
    ctrl_plant = _controller_plant(scene.robot)
    n = ctrl_plant.num_positions()
    controller = builder.AddNamedSystem(
        f"{prefix}inverse_dynamics_controller",
        InverseDynamicsController(
            ctrl_plant,
            kp=np.full(n, params.kp),
            ki=np.full(n, params.ki),
            kd=np.full(n, params.kd),
            has_reference_acceleration=True,
        ),
    )
    demux = builder.AddNamedSystem(f"{prefix}joint_reference_demux", Demultiplexer([2 * n, n]))
    saturation = builder.AddNamedSystem(f"{prefix}effort_saturation", Saturation(-effort, effort))
    builder.Connect(demux.get_output_port(0), controller.get_input_port_desired_state())
    builder.Connect(demux.get_output_port(1), controller.get_input_port_desired_acceleration())
    builder.Connect(
        plant.get_state_output_port(), controller.get_input_port_estimated_state()
    )
    builder.Connect(controller.get_output_port_control(), saturation.get_input_port())
    builder.Connect(saturation.get_output_port(), plant.get_actuation_input_port())
    return ArmController(demux.get_input_port(), controller, controller.get_output_port_control(),
                         saturation.get_output_port(), effort)
