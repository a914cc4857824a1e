"""``pingpong rally`` (contract 7): two robots in one simulation play a real serve."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest
from cli_helpers import PINGPONG, without_timing

from pingpong.scenario import REPO_ROOT

_BALLS = REPO_ROOT / "scenarios" / "data" / "rallies_subset.json"
_SERVE_ID = 2739  # the subset's first incoming ball, as the serve (two returns: ~20 s wall)


@pytest.fixture(scope="module")
def one_rally(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, Path]:
    """One rally of two returns from one real incoming ball, through the command line."""
    folder = tmp_path_factory.mktemp("rally")
    serve = [s for s in json.loads(_BALLS.read_text()) if s["id"] == _SERVE_ID]
    serves = folder / "serve.json"
    serves.write_text(json.dumps(serve))
    out = folder / "out.json"
    done = subprocess.run([*PINGPONG, "rally", "--serves", str(serves), "--max-hits", "2",
                           "--json", str(out), "--plots", str(folder), "--no-progress"],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return json.loads(out.read_text()), folder


def test_the_json_holds_the_contract(one_rally: tuple[dict, Path]) -> None:
    data, folder = one_rally
    summary = data["summary"]
    for key, kind in (("rallies", int), ("hits_median", float), ("hits_mean", float),
                      ("hits_max", int), ("landing_error_median_m", float)):
        assert isinstance(summary[key], kind), key
    (rally,) = data["rallies"]
    assert rally["id"] == str(_SERVE_ID)
    assert isinstance(rally["hits"], int) and isinstance(rally["ended_by"], str | None)
    assert summary["rallies"] == 1 and summary["hits_max"] == rally["hits"]
    assert (folder / "rally_lengths_sadmp.png").stat().st_size > 10_000
    assert (folder / "rally_landing_sadmp.png").stat().st_size > 10_000


def test_each_return_is_the_other_robots_incoming_ball(one_rally: tuple[dict, Path]) -> None:
    """The robots strike in turn, each at its own end, and each return lands on the other
    half: the same ball flies on after every contact, in one simulation."""
    (rally,) = one_rally[0]["rallies"]
    assert rally["hits"] == 2 and rally["end_reason"] == "max_hits"
    assert rally["ended_by"] is None
    contacts = rally["contacts"]
    assert [c["by"] for c in contacts] == ["near", "far"]
    for c in contacts:
        own = -1.0 if c["by"] == "near" else 1.0
        assert c["p_W_contact"][1] * own > 1.0  # struck at its own end of the table
        assert c["returned"] and c["landing_W"][1] * own < 0.0  # landed on the other half
    assert contacts[1]["t_s"] > contacts[0]["t_s"] + 0.3
    assert rally["returns_near"] == 1 and rally["returns_far"] == 1


def test_each_return_lands_within_30_cm_of_its_target(one_rally: tuple[dict, Path]) -> None:
    """Both returns of the rally land within 0.3 m of the robot's landing target."""
    (rally,) = one_rally[0]["rallies"]
    assert all(c["landing_error_m"] < 0.3 for c in rally["contacts"])


def test_bad_rally_options_exit_2_naming_them(tmp_path: Path) -> None:
    missing = subprocess.run([*PINGPONG, "rally", "--serves", str(tmp_path / "none.json"),
                              "--json", str(tmp_path / "o.json")],
                             capture_output=True, text=True, timeout=120)
    assert missing.returncode == 2 and "--serves: file not found" in missing.stderr
    zero = subprocess.run([*PINGPONG, "rally", "--max-hits", "0", "--json",
                           str(tmp_path / "o.json")], capture_output=True, text=True,
                          timeout=120)
    assert zero.returncode == 2 and "--max-hits" in zero.stderr
    assert without_timing({"wall_time_s": 1}) == {}
