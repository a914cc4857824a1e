"""The ``pingpong`` command line, run as a subprocess (like Drake's examples)."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest
from cli_helpers import PINGPONG, without_timing

from pingpong.ball import DEFAULT_SUBSET, load_ball_states


def _run(*args: str, timeout: float = 240.0) -> subprocess.CompletedProcess:
    return subprocess.run([*PINGPONG, *args], capture_output=True, text=True, timeout=timeout)




@pytest.mark.parametrize("sub", [None, "run", "evaluate", "plots", "learn"])
def test_help_of_every_subcommand(sub: str | None) -> None:
    """``--help`` works for the command and each subcommand (exit 0, a usage line), speaks
    plainly (no reST markup, no files the user does not have) and says what --count takes."""
    proc = _run(*([sub] if sub else []), "--help", timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("usage: pingpong")
    assert "``" not in proc.stdout and "DESIGN.md" not in proc.stdout
    assert "contract" not in proc.stdout.lower()
    if sub in ("run", "evaluate"):
        assert "'all'" in " ".join(proc.stdout.split())
    if sub == "plots":
        assert "landing_<method>.png" in proc.stdout


@pytest.mark.slow
def test_plots_writes_the_figures_its_help_promises(tmp_path: Path) -> None:
    """``pingpong plots`` writes a landing map per JSON file, the hit map and (with strikes in
    the PCA space) the PCA figure, and refuses two files of the same method."""
    out = tmp_path / "out.json"
    proc = _run("evaluate", "rally", "--count", "1", "--json", str(out), "--no-progress")
    assert proc.returncode == 0, proc.stderr
    proc = _run("plots", str(out), "--out", str(tmp_path / "figs"), timeout=120)
    assert proc.returncode == 0, proc.stderr
    written = {p.name for p in (tmp_path / "figs").iterdir()}
    assert {"landing_sadmp.png", "hit_map.png"} <= written
    proc = _run("plots", str(out), str(out), "--out", str(tmp_path / "figs"), timeout=60)
    assert proc.returncode == 2 and "one file per method" in proc.stderr


@pytest.mark.slow
def test_relative_paths_are_relative_to_the_working_directory(tmp_path: Path) -> None:
    """A relative --balls, --json and SCENARIO are looked up in the working directory; the
    paths written in a YAML file are relative to its folder."""
    records = load_ball_states(DEFAULT_SUBSET)[:3]
    ids = [str(r["id"]) for r in records if r["vel_y"] < 0]
    (tmp_path / "sub" / "data").mkdir(parents=True)
    (tmp_path / "sub" / "data" / "b.json").write_text(json.dumps(records))
    (tmp_path / "sub" / "mine.yaml").write_text("mine:\n  balls: !RallyFile {file: data/b.json}\n")
    for args in (["sub/mine.yaml", "--count", "1"],
                 ["rally", "--balls", "sub/data/b.json", "--count", "all"]):
        proc = subprocess.run([*PINGPONG, "evaluate", *args, "--json", "o.json", "--no-progress"],
                              cwd=tmp_path, capture_output=True, text=True, timeout=240)
        assert proc.returncode == 0, proc.stderr
        got = [b["id"] for b in json.loads((tmp_path / "o.json").read_text())["balls"]]
        assert got == (ids[:1] if "1" in args else ids)


def test_bad_scenario_field_exits_2_naming_field_and_value(tmp_path: Path) -> None:
    """A mistyped field exits with code 2; stderr names the field and the value, no traceback."""
    path = tmp_path / "bad.yaml"
    path.write_text("mine:\n  balls: !Launcher\n    count: lots\n")
    proc = _run("evaluate", str(path), "--json", str(tmp_path / "out.json"), timeout=60)
    assert proc.returncode == 2
    assert "balls.count" in proc.stderr and "'lots'" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert not (tmp_path / "out.json").exists()


def test_unknown_scenario_name_exits_2() -> None:
    """An unknown scenario name exits with code 2, names the option that gave it and lists the
    known names."""
    proc = _run("run", "no_such_scenario", "--count", "1", timeout=60)
    assert proc.returncode == 2
    assert "rally" in proc.stderr and "Traceback" not in proc.stderr
    # The error is the last line (a fresh clone first says which kernels it compiles).
    assert proc.stderr.splitlines()[-1].startswith("pingpong run: error: SCENARIO: ")
    proc = _run("run", "rally", "--scenario-name", "no_such_scenario", timeout=60)
    assert proc.returncode == 2
    assert proc.stderr.splitlines()[-1].startswith("pingpong run: error: --scenario-name: ")


def test_bad_ball_file_exits_2_naming_the_record(tmp_path: Path) -> None:
    """A --balls file with a record lacking a field exits 2 naming the record and the field."""
    path = tmp_path / "states.json"
    path.write_text(json.dumps([{"id": 7, "pos_x": 0.0}]))
    proc = _run("evaluate", "rally", "--balls", str(path), "--json", str(tmp_path / "o.json"),
                timeout=60)
    assert proc.returncode == 2
    assert "7" in proc.stderr and "pos_y" in proc.stderr and "Traceback" not in proc.stderr


@pytest.mark.slow
def test_evaluate_json_follows_contract_3_and_the_seed(tmp_path: Path) -> None:
    """``evaluate --balls`` writes contract 3's JSON; the same seed gives the same JSON with
    one or two worker processes (wall-clock fields aside)."""
    states = tmp_path / "states.json"
    states.write_text(json.dumps(load_ball_states(DEFAULT_SUBSET)[:3]))
    outs = []
    for k in range(2):
        out = tmp_path / f"out{k}.json"
        proc = _run("evaluate", "rally", "--balls", str(states), "--count", "2", "--json",
                    str(out), "--no-progress", "--jobs", str(k + 1))
        assert proc.returncode == 0, proc.stderr
        outs.append(json.loads(out.read_text()))
    data = outs[0]
    s = data["summary"]
    for key, kind in (("balls", int), ("reachable", int), ("hit_rate", float),
                      ("return_rate", float)):
        assert isinstance(s[key], kind), key
    assert s["landing_error_median_m"] is None or isinstance(s["landing_error_median_m"], float)
    assert "hit_rate_reachable" in s and "return_rate_reachable" in s
    assert s["balls"] == len(data["balls"]) == 2
    ids = [str(r["id"]) for r in load_ball_states(DEFAULT_SUBSET)[:3] if r["vel_y"] < 0][:2]
    assert [b["id"] for b in data["balls"]] == ids
    for b in data["balls"]:
        assert {"id", "reachable", "hit", "returned", "landing_error_m"} <= set(b)
        assert all(isinstance(b[k], bool) for k in ("reachable", "hit", "returned"))
    first, second = without_timing(outs[0]), without_timing(outs[1])
    for key in ("jobs", "jobs_requested"):  # what ran, recorded: the only difference
        assert (first["summary"].pop(key), second["summary"].pop(key)) == (1, 2)
    assert first["summary"]["interrupted"] is False and first["summary"]["balls_requested"] == 2
    assert first == second


@pytest.mark.slow
def test_learned_model_file_is_used_by_a_scenario(tmp_path: Path) -> None:
    """``pingpong learn`` writes a model that a scenario's ``model`` field then uses."""
    model = tmp_path / "model.json"
    proc = _run("learn", "--out", str(model), timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert model.is_file()
    scenario = tmp_path / "mine.yaml"
    scenario.write_text(f"mine:\n  model: {model}\n  balls:\n    count: 1\n")
    out = tmp_path / "out.json"
    proc = _run("evaluate", str(scenario), "--json", str(out), "--no-progress")
    assert proc.returncode == 0, proc.stderr
    assert json.loads(out.read_text())["summary"]["scenario"] == "mine"


def test_scenario_argument_is_a_name_or_a_file(tmp_path: Path) -> None:
    """SCENARIO is a name in the scenario file, or a YAML path whose first scenario is used
    unless --scenario-name picks another; --scenario-file changes the file names refer to."""
    from pingpong.cli import resolve_scenario

    path = tmp_path / "two.yaml"
    path.write_text("first:\n  random_seed: 5\nsecond:\n  random_seed: 6\n")
    assert resolve_scenario("launcher", None, None)[0] == "launcher"
    assert resolve_scenario(str(path), None, None)[1].random_seed == 5
    assert resolve_scenario(str(path), None, "second")[1].random_seed == 6
    assert resolve_scenario("second", str(path), None)[0] == "second"
    assert resolve_scenario(None, str(path), None)[0] == "first"


@pytest.mark.slow
def test_run_prints_metrics_and_writes_a_recording(tmp_path: Path) -> None:
    """``pingpong run --count 1 --record F.html``: prints each ball's outcome (saying what "in
    the arm's reach" means) and the summary, writes one self-contained HTML recording, and
    prints no Meshcat URL (no live view was asked for)."""
    html = tmp_path / "strike.html"
    proc = _run("run", "--count", "1", "--record", str(html))
    assert proc.returncode == 0, proc.stderr
    assert "Meshcat" not in proc.stdout and "hit rate" in proc.stdout
    assert "in the arm's reach:" in proc.stdout and "true flight" in proc.stdout
    text = html.read_text()
    assert text.lstrip().lower().startswith("<!doctype html") or "<html" in text[:2000].lower()
    assert len(text) > 100_000
