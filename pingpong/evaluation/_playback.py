"""The strike system's reference played back by a Drake delay line, with no Python per step.

The loop drives the captures (`Player.capture`): the strike system's state changes only at
the simulator's stops, so its ``reference`` output between two stops is known at each stop:
its values at the plant steps to come. `ReferencePlayback` holds them in the discrete state of
a ``DiscreteTimeDelay`` (a shift register: its output at the k-th plant step from now is the
k-th sample held), filled at each stop by `StrikeSystem.reference_at` in one compiled
call. The controller then reads the reference from Drake's C++ at every step.

The plant steps are at t_n = n dt, as Drake computes its periodic events' times; the samples
are the reference at the first t_n at or after the stop and those after it. At each t_n the
plant's update and the loggers read the sample the output port would have computed there.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import Context, DiagramBuilder, OutputPort
from pydrake.systems.primitives import ConstantVectorSource, DiscreteTimeDelay

from pingpong.strike import StrikeSystem

__all__ = ["ReferencePlayback"]


class ReferencePlayback:
    """The reference of a strike system at the coming plant steps, in a delay line.

    Args:
        builder: The builder of the diagram.
        strike: The strike system (in its own context: `Player.own_context`).
        time_step: The plant's step dt [s].
        horizon: The longest time between two fills [s] (the camera's period).
        name: The delay line's name.
    """

    def __init__(self, builder: DiagramBuilder, strike: StrikeSystem, time_step: float,
                 horizon: float, name: str) -> None:
        self.strike, self.time_step = strike, time_step
        size = strike.GetOutputPort("reference").size()
        # Samples at the steps from the first at or after a stop to the next stop's, and one.
        self.steps = int(math.ceil(horizon / time_step - 1e-9)) + 2
        self.line = builder.AddNamedSystem(name, DiscreteTimeDelay(time_step, self.steps - 1,
                                                                   size))
        filler = builder.AddSystem(ConstantVectorSource(np.zeros(size)))
        builder.Connect(filler.get_output_port(), self.line.get_input_port())

    @property
    def output(self) -> OutputPort:
        """The reference, as the strike system's ``reference`` would give it at each step."""
        return self.line.get_output_port()

    def fill(self, root: Context, strike_context: Context) -> None:
        """Hold the reference at the plant steps from the root context's time on.

        ``strike_context`` is the strike system's (`Player.strike_context`).
        """
        t = root.get_time()
        dt = self.time_step
        n0 = math.ceil(t / dt)
        while n0 > 0 and (n0 - 1) * dt >= t:
            n0 -= 1
        while n0 * dt < t:
            n0 += 1
        times = np.arange(n0, n0 + self.steps, dtype=float) * dt
        values = self.strike.reference_at(strike_context, times)
        self.line.GetMyMutableContextFromRoot(root).SetDiscreteState(0, values.ravel())
