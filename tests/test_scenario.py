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
    """rally, launcher, paper_table_tennis and elite load, validate, and use the four ball
    sources."""
    names = scenario_names()
    assert {"rally", "launcher", "paper_table_tennis", "elite"} <= set(names)
    kinds = {type(load_scenario(n).balls).__name__ for n in names}
    assert kinds == {"RallyFile", "Launcher", "PaperPoints", "Strokes"}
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
        ("planner: {lock_time: -0.1}", "planner.lock_time", "-0.1"),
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
        # Every section: ranges and finiteness, with the unit after the value.
        ("planner: {swing_time: -1.0}", "planner.swing_time", "got -1.0 s"),
        ("planner: {landing_target: [.nan, 0.8, 0]}", "planner.landing_target[0]", "got nan m"),
        ("planner: {landing_target: [0.0, 1.5, 0]}", "planner.landing_target[1]", "got 1.5 m"),
        ("planner: {landing_target: [-0.8, 0.5, 0]}", "planner.landing_target[0]", "-0.8 m"),
        ("planner: {landing_target: [0.0, -0.5, 0]}", "planner.landing_target[1]", "-0.5 m"),
        ("simulation: {time_step: 0.5}", "simulation.time_step", "got 0.5 s"),
        ("simulation: {controller: {kp: .inf}}", "simulation.controller.kp", "got inf 1/s^2"),
        ("ik: {position_tolerance: 0.0}", "ik.position_tolerance", "got 0.0 m"),
        ("estimator: {meas_sigma: -0.002}", "estimator.meas_sigma", "got -0.002 m"),
        ("estimator: {max_step: 0}", "estimator.max_step", "got 0.0 s"),
        ("estimator: {max_rejections: 0}", "estimator.max_rejections", "got 0"),
        ("random_seed: -1", "random_seed", "got -1"),
        ("ball: {table_restitution: 1.5}", "ball.table_restitution", "got 1.5"),
        ("camera: {latency: .nan}", "camera.latency", "got nan s"),
        ("predictor: {y_strike: 0.2}", "predictor.y_strike", "got 0.2 m"),
        ("predictor: {step: 3.0}", "predictor.step", "3.0 s"),
        ("striking: {landing_tolerance: 0}", "striking.landing_tolerance", "got 0.0 m"),
        ("striking: {min_net_margin: 0.3}", "striking.min_net_margin",
         "striking.low_net_clearance"),
        ("striking: {low_net_clearance: 0.5}", "striking.low_net_clearance",
         "striking.net_clearance"),
        ("balls: !Launcher {flight_time_max: .nan}", "balls.flight_time_max", "nan s"),
        ("balls: {first: 100000}", "balls.first", "1000"),
        ("balls: {file: no_such.json}", "balls.file", "file not found"),
        ("model: no_such_model.json", "model", "file not found"),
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


def test_resolve_path_defaults_to_the_shipped_data_or_takes_a_base() -> None:
    """A relative default names the shipped data; with a base (a YAML file's folder) it is
    relative to that; absolute paths stay."""
    assert resolve_path("scenarios/strike.yaml") == SCENARIO_FILE
    assert resolve_path("data/x.json", "/somewhere") == Path("/somewhere/data/x.json")
    assert resolve_path("/tmp/x.json") == Path("/tmp/x.json")
    assert resolve_path("/tmp/x.json", "/elsewhere") == Path("/tmp/x.json")


def test_paths_in_a_yaml_file_are_relative_to_its_folder(tmp_path: Path,
                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    """balls.file, demonstrations and model written in a YAML file resolve against the file's
    folder, whatever the working directory; fields left out name the shipped data."""
    from pingpong.ball import DEFAULT_SUBSET
    from pingpong.learning import DEMONSTRATIONS_FILE

    (tmp_path / "s" / "d").mkdir(parents=True)
    (tmp_path / "s" / "d" / "b.json").write_text(DEFAULT_SUBSET.read_text())
    (tmp_path / "s" / "x.yaml").write_text("x:\n  balls: !RallyFile {file: d/b.json}\n"
                                           "y:\n  demonstrations: ../strokes.json\n")
    (tmp_path / "strokes.json").write_text(DEMONSTRATIONS_FILE.read_text())
    monkeypatch.chdir(tmp_path.parent)
    x = load_scenario("x", tmp_path / "s" / "x.yaml")
    assert Path(x.balls.file) == tmp_path / "s" / "d" / "b.json"
    assert Path(x.demonstrations) == DEMONSTRATIONS_FILE
    y = load_scenario("y", tmp_path / "s" / "x.yaml")
    assert Path(y.demonstrations).resolve() == tmp_path / "strokes.json"
    assert Path(y.balls.file) == DEFAULT_SUBSET


def test_shipped_scenario_file_uses_paths_relative_to_itself() -> None:
    """scenarios/strike.yaml names its rally data relative to its own folder."""
    text = SCENARIO_FILE.read_text()
    assert "file: data/rallies_subset.json" in text and "file: scenarios/" not in text
