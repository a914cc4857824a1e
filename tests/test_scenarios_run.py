"""Every shipped scenario runs end to end, briefly (as Drake's hardware_sim tests do).

Each named scenario of every YAML file in ``scenarios/`` is evaluated on one ball through the
command line: it must load, build its simulation, strike or skip with a reason, and write a
contract-3 JSON.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from pingpong.scenario import scenario_names

#: Long end-to-end runs: in the slow group that .ci/run also runs.
pytestmark = pytest.mark.slow

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
CASES = [(f, n) for f in sorted(SCENARIOS.glob("*.yaml")) for n in scenario_names(f)]


def test_scenarios_are_found() -> None:
    """The shipped scenario files hold the three named scenarios at least."""
    assert {"rally", "launcher", "paper_table_tennis"} <= {n for _, n in CASES}


@pytest.mark.parametrize(("file", "name"), CASES, ids=[f"{f.stem}:{n}" for f, n in CASES])
def test_scenario_runs_one_ball(tmp_path: Path, file: Path, name: str) -> None:
    """One ball of the scenario gives a ball record with a known outcome and a summary."""
    out = tmp_path / "out.json"
    proc = subprocess.run(
        [sys.executable, "-m", "pingpong.cli", "evaluate", str(file), "--scenario-name", name,
         "--count", "1", "--no-progress", "--json", str(out)],
        capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    data = json.loads(out.read_text())
    assert data["summary"]["balls"] == 1 and len(data["balls"]) == 1
    ball = data["balls"][0]
    assert isinstance(ball["hit"], bool) and isinstance(ball["returned"], bool)
    # A swing has a face; a ball left alone says why.
    assert (ball["face"] in ("forehand", "backhand")) != bool(ball["skipped_reason"])
    if name == "paper_table_tennis":  # its balls pass the paper's points, all within reach
        assert ball["hit"] and ball["returned"]
