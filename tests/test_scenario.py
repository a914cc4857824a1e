"""Typed strike scenarios: the shipped ones load, bad fields are named with their values."""

from __future__ import annotations

from pathlib import Path

import pytest

from pingpong.ball import RallyFile
from pingpong.scenario import (
    METHODS,
    REPO_ROOT,
    SCENARIO_FILE,
    ScenarioError,
    load_scenario,
    resolve_path,
    scenario_names,
)


def test_shipped_scenarios_load_and_cover_every_ball_source() -> None:
    """rally, launcher and paper_table_tennis load, validate, and use the three ball sources."""
    names = scenario_names()
    assert {"rally", "launcher", "paper_table_tennis"} <= set(names)
    kinds = {type(load_scenario(n).balls).__name__ for n in names}
    assert kinds == {"RallyFile", "Launcher", "PaperPoints"}
    for n in names:
        s = load_scenario(n)
        assert s.method in METHODS
        if isinstance(s.balls, RallyFile):
            assert resolve_path(s.balls.file).is_file()


def test_rally_keeps_the_attribution_beside_its_data() -> None:
    """The rally subset's CC-BY attribution stays in scenarios/data/README.md."""
    text = (REPO_ROOT / "scenarios" / "data" / "README.md").read_text()
    assert "CC-BY 4.0" in text and "D'Ambrosio" in text
    assert resolve_path(load_scenario("rally").balls.file).name == "rallies_subset.json"


@pytest.mark.parametrize(
    ("yaml_body", "field", "value"),
    [
        ("method: blend", "method", "'blend'"),
        ("balls: !Cannon {count: 2}", "balls", "!Cannon"),
        ("balls: {count: -3}", "balls.count", "-3"),
        ("balls: {count: many}", "balls.count", "'many'"),
        ("planner: {lock_time: 0.0}", "planner.lock_time", "0.0"),
        ("random_seed: 1.5", "random_seed", "1.5"),
        ("balls: !Launcher {p_min: [0, 0]}", "balls.p_min", "[0.0, 0.0]"),
        ("balls: !Launcher {first: 2}", "balls.first", "unknown field"),
        ("balls: !Launcher {count: 0}", "balls.count", "!Launcher"),
        ("ball: {k_drag: fast}", "ball.k_drag", "'fast'"),
        ("colour: red", "colour", "unknown field"),
        # Inverted or negative launcher ranges and a negative first index.
        ("balls: !Launcher {flight_time_min: 0.6, flight_time_max: 0.5}",
         "balls.flight_time_min", "0.6"),
        ("balls: !PaperPoints {spin_max: -1.0}", "balls.spin_max", "-1.0"),
        ("balls: {first: -1}", "balls.first", "-1"),
        ("balls: !Launcher {bounce_min: [0.5, -1.0], bounce_max: [0.4, -0.5]}",
         "balls.bounce_min", "[0.5, -1.0]"),
    ],
)
def test_bad_field_names_field_and_value(tmp_path: Path, yaml_body: str, field: str,
                                         value: str) -> None:
    """A bad field raises ScenarioError whose message names the field and the value."""
    path = tmp_path / "bad.yaml"
    path.write_text("bad:\n  " + yaml_body + "\n")
    with pytest.raises(ScenarioError) as info:
        load_scenario("bad", path)
    assert field in str(info.value) and value in str(info.value)


def test_unknown_scenario_name_lists_the_choices() -> None:
    """An unknown name is refused and the known names are listed."""
    with pytest.raises(ScenarioError, match="rally"):
        load_scenario("no_such_scenario", SCENARIO_FILE)


def test_resolve_path_is_relative_to_the_repository() -> None:
    """Relative scenario paths resolve against the repository root; absolute ones stay."""
    assert resolve_path("scenarios/strike.yaml") == SCENARIO_FILE
    assert resolve_path("/tmp/x.json") == Path("/tmp/x.json")
