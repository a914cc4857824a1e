"""A rally whose robots run alone between the stops (the strike systems beside the diagram, the
ball an `IntervalBall` with both paddles) gives the results of the diagram with the
`BallSystem` and the strike systems' per-step events in it, bit for bit."""

from __future__ import annotations

import dataclasses
import json

import numpy as np

from pingpong.rally import RallySimulation
from pingpong.scenario import REPO_ROOT, load_scenario

_SERVES = REPO_ROOT / "scenarios" / "data" / "serves.json"


def test_the_interval_rally_gives_the_diagram_rally(strike_model) -> None:
    scenario = load_scenario("rally")
    scenario = dataclasses.replace(scenario, rally=dataclasses.replace(scenario.rally,
                                                                       max_hits=3))
    serve = json.loads(_SERVES.read_text())[0]
    runs = {}
    for in_diagram in (True, False):
        sim = RallySimulation(scenario, (strike_model, strike_model), ball_in_diagram=in_diagram)
        assert (sim.players[0].own_context is None) == in_diagram == (sim.interval is None)
        runs[in_diagram] = sim.run(str(serve["id"]), serve, 7)
    a, b = runs[True], runs[False]
    assert len(a.contacts) >= 3  # both robots struck (the contacts are compared)
    assert a.t_log.tobytes() == b.t_log.tobytes()
    assert a.p_WB_log.tobytes() == b.p_WB_log.tobytes()
    for field in ("hits", "ended_by", "end_reason", "end_detail", "chances",
                  "simulated_time_s"):
        assert getattr(a, field) == getattr(b, field), field
    assert len(a.contacts) == len(b.contacts)
    for ha, hb in zip(a.contacts, b.contacts, strict=True):
        assert (ha.by, ha.t, ha.returned, ha.landing_error_m) == (
            hb.by, hb.t, hb.returned, hb.landing_error_m)
        for name in ("p_W_contact", "target_W", "landing_W"):
            va, vb = getattr(ha, name), getattr(hb, name)
            assert (va is None) == (vb is None), name
            assert va is None or np.asarray(va).tobytes() == np.asarray(vb).tobytes(), name
