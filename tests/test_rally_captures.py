"""A rally whose strike systems sit beside the diagram (the loop takes their captures) gives the
results of one whose per-step events take them, bit for bit."""

from __future__ import annotations

import dataclasses
import json

import numpy as np

from pingpong.rally import RallySimulation
from pingpong.scenario import REPO_ROOT, load_scenario

_SERVES = REPO_ROOT / "scenarios" / "data" / "serves.json"


def test_external_captures_give_the_per_step_rally(strike_model) -> None:
    scenario = load_scenario("rally")
    scenario = dataclasses.replace(scenario, rally=dataclasses.replace(scenario.rally,
                                                                       max_hits=3))
    serve = json.loads(_SERVES.read_text())[0]
    runs = {}
    for captures in ("per_step", "external"):
        sim = RallySimulation(scenario, (strike_model, strike_model), captures=captures)
        assert (sim.players[0].own_context is None) == (captures == "per_step")
        runs[captures] = sim.run(str(serve["id"]), serve, 7)
    a, b = runs["per_step"], runs["external"]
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
