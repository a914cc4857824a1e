"""``pingpong sweep``: a grid of methods x scenario fields in one pool, one JSON per cell."""

from __future__ import annotations

import dataclasses
import json
import subprocess
from pathlib import Path

import pytest
from cli_helpers import PINGPONG, without_timing

from pingpong.evaluation import balls_for, evaluate, parse_overrides, sweep_cells
from pingpong.scenario import ScenarioError, load_scenario

METHODS = ("sadmp", "backhand_only")
SIGMAS = ("0.001", "0.004")  # m, camera.sigma


def _run(*args: str, timeout: float = 300.0) -> subprocess.CompletedProcess:
    return subprocess.run([*PINGPONG, "sweep", *args], capture_output=True, text=True,
                          timeout=timeout)


@pytest.mark.slow
def test_sweep_writes_every_cell_equal_to_a_plain_evaluation(tmp_path: Path) -> None:
    """2 methods x 2 camera noises, one ball (in reach: sadmp hits it, backhand_only does
    not), two local workers: one JSON per cell, the table (printed and in summary.md) with a
    row per cell, the plot; each cell's JSON equals ``evaluate`` of that method on the
    scenario with that camera.sigma (wall-clock fields and jobs aside)."""
    out = tmp_path / "sweep"
    proc = _run("rally", "--methods", ",".join(METHODS), "--set",
                f"camera.sigma={','.join(SIGMAS)}", "--count", "1", "--jobs", "2", "--out",
                str(out), "--no-progress")
    assert proc.returncode == 0, proc.stderr
    names = {f"{m}__camera.sigma={s}.json" for m in METHODS for s in SIGMAS}
    # Beside the cells: the log of finished balls (for --resume) and the folder's lock file.
    assert {p.name for p in out.iterdir()} == names | {"summary.md", "sweep.png", "sweep.jsonl",
                                                       ".pingpong.lock"}
    assert len((out / "sweep.jsonl").read_text().splitlines()) == 1 + len(names)
    assert (out / "sweep.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    table = (out / "summary.md").read_text().splitlines()
    assert table[0].startswith("| method | overrides | balls | reachable | hit rate |")
    rows = table[2:]
    assert len(rows) == 4 and all(row in proc.stdout for row in table)
    base = load_scenario("rally")
    balls = balls_for(base, count=1)
    for k, (method, sigma) in enumerate((m, s) for m in METHODS for s in SIGMAS):
        cell = json.loads((out / f"{method}__camera.sigma={sigma}.json").read_text())
        assert cell["sweep"] == {"method": method, "overrides": {"camera.sigma": sigma}}
        scenario = dataclasses.replace(base, camera=dataclasses.replace(base.camera,
                                                                       sigma=float(sigma)))
        summary, done = evaluate(scenario, balls, method=method, jobs=1, progress=False,
                                 scenario_name="rally")
        plain = without_timing({"summary": summary, "balls": [e.record for e in done]})
        got = without_timing({"summary": cell["summary"], "balls": cell["balls"]})
        for data in (plain, got):
            data["summary"].pop("jobs"), data["summary"].pop("jobs_requested")
        assert got == plain, (method, sigma)
        s = cell["summary"]
        assert rows[k].startswith(f"| `{method}` | `camera.sigma={sigma}` | {s['balls']} | "
                                  f"{s['reachable']} |")


@pytest.mark.parametrize(("spec", "message"), [
    ("camera.nosie=0.1", "camera.nosie: unknown field (fields of camera: rate_hz, sigma"),
    ("camera.sigma=abc", "camera.sigma: expected a number, got 'abc'"),
    ("camera.sigma=0.001,0.5", "camera.sigma: must be in [0, 0.1] m, got 0.5 m"),
    ("balls.count=1.5", "balls.count: expected an integer, got '1.5'"),
    ("planner.landing_target[3]=0.5", "planner.landing_target[3]: index 3 is out of range"),
    ("planner.landing_target=0.5", "planner.landing_target: cannot be swept"),
    ("camera.sigma", "--set: expected FIELD=V1,V2"),
    ("method=sadmp", "--set: method: sweep the methods with --methods"),
])
def test_bad_override_names_the_field(spec: str, message: str) -> None:
    """An unknown field or a bad value is refused before anything runs, naming the field."""
    with pytest.raises(ScenarioError) as err:
        parse_overrides([spec], load_scenario("rally"))
    assert str(err.value).startswith(message), str(err.value)


def test_overrides_build_the_grid_in_order() -> None:
    """Cells go method by method, the last field fastest; list components and integers too."""
    base = load_scenario("launcher")
    overrides = parse_overrides(["planner.landing_target[1]=0.5,0.9", "balls.count=2"], base)
    cells = sweep_cells(base, ["sadmp", "nearest_dmp"], overrides)
    assert [(c.method, c.label) for c in cells] == [
        (m, f"planner.landing_target[1]={y} balls.count=2") for m in ("sadmp", "nearest_dmp")
        for y in ("0.5", "0.9")]
    assert cells[1].scenario.planner.landing_target[1] == 0.9
    assert base.planner.landing_target[1] != 0.9  # the base scenario is not changed
    assert all(len(c.balls) == 2 for c in cells)


def test_sweep_command_line_errors_exit_2(tmp_path: Path) -> None:
    """A bad --set or --methods exits 2 with one line naming it; no output is written."""
    out = tmp_path / "sweep"
    proc = _run("rally", "--methods", "sadmp", "--set", "camera.latency=0,9", "--out",
                str(out), timeout=120)
    assert proc.returncode == 2
    # One line, the last (a fresh clone first says which kernels it compiles).
    error = [line for line in proc.stderr.splitlines() if ": info: compiling" not in line]
    assert len(error) == 1
    assert error[0].startswith("pingpong sweep: error: camera.latency: must be in [0, 0.5]")
    assert "Traceback" not in proc.stderr and not any(out.glob("*.json"))
    proc = _run("rally", "--methods", "sadmp,nope", "--out", str(out), timeout=120)
    assert proc.returncode == 2 and "--methods" in proc.stderr and "'nope'" in proc.stderr
