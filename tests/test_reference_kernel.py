"""The compiled plant reference (`reference_kernel`) has the bits of the Python reference.

`PlanReference` evaluates a planning state's reference in one compiled call; the Python
reference is `PlanningState.reference` composed by `RobotLayout.compose`. They are compared at
every time a simulation asked for, for robots with and without a stepping base and lean, with
latency (pending plans), and with a previous ball's plan held (a rally's next ball), at times
over the whole of each plan: before its swing, on the spline, in the return and after it.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from pingpong.evaluation import StrikeSimulation, balls_for
from pingpong.scenario import load_scenario
from pingpong.strike import PlanningState, PlanReference, pack_reference, reference_kernel


def _python(ref: PlanReference, planning: PlanningState, t: float) -> np.ndarray:
    arm, base = planning.reference(t + ref.actuation, ref.ready)
    return ref.layout.compose(arm, base)


def _recorded(name: str, strike_model, count: int, monkeypatch: pytest.MonkeyPatch
              ) -> tuple[PlanReference, list[tuple[PlanningState, np.ndarray]]]:
    """The (state, times) a simulation of ``count`` balls asked the reference for.

    (The evaluation's loop asks for the times of each interval at once, `PlanReference.many`.)
    """
    calls: list[tuple[PlanningState, np.ndarray]] = []
    original = PlanReference.many

    def recording(self, planning, times):
        calls.append((planning, np.array(times, float)))
        return original(self, planning, times)

    monkeypatch.setattr(PlanReference, "many", recording)
    scenario = load_scenario(name)
    sim = StrikeSimulation(scenario, strike_model)
    for i, (ball_id, state) in enumerate(balls_for(scenario, count=count)):
        sim.run(ball_id, state, scenario.random_seed + i)
    monkeypatch.setattr(PlanReference, "many", original)
    return sim.strike._reference, calls


@pytest.mark.parametrize(("name", "count"), [("rally", 2), ("rally_fixed", 1),
                                             ("rally_latency20", 1)])
def test_kernel_reference_is_the_python_reference(strike_model, name: str, count: int,
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    ref, calls = _recorded(name, strike_model, count, monkeypatch)
    states = {id(planning): planning for planning, _ in calls}
    assert sum(p.plan is not None for p in states.values()) >= 2
    if name == "rally_latency20":
        assert any(p.pending is not None for p in states.values())
    for planning, times in calls:
        rows = ref.many(planning, times)
        for t, row in zip(times, rows, strict=True):
            python = _python(ref, planning, float(t))
            assert row.tobytes() == python.tobytes(), t
            assert ref(planning, float(t)).tobytes() == python.tobytes(), t
    # Every piece of the last plans, and each plan held before another (a rally's next ball).
    plans = [p.plan for p in states.values() if p.plan is not None][-2:]
    assert len(plans) == 2
    a, b = plans
    held = [PlanningState(None, -math.inf, hold=a),
            PlanningState(b, 0.0, hold=a),
            PlanningState(None, 0.0, hold=a, pending=(b.t_start + 0.01, b))]
    for planning in held:
        times = np.linspace(a.t_start - 0.1, a.t_end + a.return_time + 0.1, 401)
        fresh = PlanReference(ref.ready, ref.layout, ref.actuation)
        for t in (*times, b.t_start, b.t_start - 1e-13, a.t_end, a.t_end + a.return_time):
            value = fresh(planning, float(t))
            assert value.tobytes() == _python(ref, planning, float(t)).tobytes(), t


def test_pack_refuses_an_axis_with_too_many_pieces(strike_model,
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    import dataclasses

    from pingpong.strike import MAX_PIECES

    ref, calls = _recorded("rally", strike_model, 1, monkeypatch)
    plan = next(p.plan for p, _ in reversed(calls) if p.plan is not None)
    axis = plan.base.axes[0]
    long = dataclasses.replace(axis, durations=(0.01,) * (MAX_PIECES + 1),
                               accelerations=(0.0,) * (MAX_PIECES + 1))
    bad = dataclasses.replace(plan, base=dataclasses.replace(plan.base, axes=(long, axis)))
    with pytest.raises(ValueError, match=f"7 pieces, more than MAX_PIECES = {MAX_PIECES}"):
        pack_reference(PlanningState(bad, 0.0), ref.ready, ref.layout)
    out = np.empty(ref.ready_out.size)
    reference_kernel(0.0, *pack_reference(PlanningState(plan, 0.0), ref.ready, ref.layout), out)
    assert np.all(np.isfinite(out))
