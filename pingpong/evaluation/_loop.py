"""The loop's actuation delay: the planner's reference reaches the arm's controller late."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import Context, DiagramBuilder, InputPort
from pydrake.systems.primitives import DiscreteTimeDelay

from pingpong.strike import StrikeSystem

__all__ = ["connect_reference", "reset_delay"]


def connect_reference(builder: DiagramBuilder, strike: StrikeSystem, reference: InputPort,
                      delay: float, time_step: float) -> DiscreteTimeDelay | None:
    """Connect the strike system's reference to the controller, through the actuation delay.

    Args:
        builder: The builder holding both.
        strike: The strike system (its ``reference`` leads its plans by ``delay``).
        reference: The controller's reference input.
        delay: The actuation delay [s], rounded to whole plant steps (0: a direct connection).
        time_step: The plant's step [s].

    Returns:
        The delay line (None without a delay).
    """
    steps = int(round(delay / time_step))
    if steps == 0:
        builder.Connect(strike.GetOutputPort("reference"), reference)
        return None
    size = strike.GetOutputPort("reference").size()
    line = builder.AddNamedSystem(f"{strike.get_name()}_actuation_delay",
                                  DiscreteTimeDelay(time_step, steps, size))
    builder.Connect(strike.GetOutputPort("reference"), line.get_input_port())
    builder.Connect(line.get_output_port(), reference)
    return line


def reset_delay(line: DiscreteTimeDelay, root: Context, strike: StrikeSystem) -> None:
    """Fill the delay line with the strike system's current reference (the arm at rest)."""
    value = np.asarray(strike.GetOutputPort("reference").Eval(strike.GetMyContextFromRoot(root)))
    state = line.GetMyMutableContextFromRoot(root).get_mutable_discrete_state(0)
    state.SetFromVector(np.tile(value, state.size() // value.size))
