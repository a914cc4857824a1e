"""Joint-space demonstrations (kinesthetic teaching) become paddle strokes; bad files refused."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pingpong.learning import (
    DEMONSTRATIONS_FILE,
    DemonstrationError,
    learn_strike_model,
    load_demonstrations,
    save_joint_demonstrations,
)

JOINTS_FILE = DEMONSTRATIONS_FILE.parent / "strokes_joints.json"


@pytest.fixture(scope="module")
def joint_demos():
    return load_demonstrations(JOINTS_FILE)


def test_joint_recording_is_the_paddle_strokes(joint_demos):
    """The shipped joint-space strokes, by forward kinematics, are the shipped paddle strokes
    (those carry 1 mm motion-capture noise: within 5 mm), with the same impacts and labels."""
    paddle = load_demonstrations()
    assert [d.id for d in joint_demos] == [d.id for d in paddle]
    for j, p in zip(joint_demos, paddle, strict=True):
        assert j.q.shape == (j.t.size, 7)
        np.testing.assert_allclose(j.t, p.t, atol=1e-6)
        assert j.t_impact == pytest.approx(p.t_impact, abs=1e-6) and j.label == p.label
        assert np.abs(j.p_WP - p.p_WP).max() < 0.005
        np.testing.assert_allclose(np.linalg.norm(j.quat_WP, axis=1), 1.0, atol=1e-9)


def test_save_and_load_round_trip(joint_demos, tmp_path):
    """save_joint_demonstrations writes what load_demonstrations reads back."""
    path = tmp_path / "j.json"
    save_joint_demonstrations(joint_demos[:2], path, seed=0)
    back = load_demonstrations(path)
    np.testing.assert_allclose(back[1].q, joint_demos[1].q, atol=1e-7)
    np.testing.assert_allclose(back[1].p_WP, joint_demos[1].p_WP, atol=1e-5)


def _bad_file(tmp_path: Path, change) -> Path:
    data = json.loads(JOINTS_FILE.read_text(encoding="utf-8"))
    data["demonstrations"] = data["demonstrations"][:2]
    change(data["demonstrations"][1])
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    return path


def _drop_joint(r: dict) -> None:
    r["q"] = [row[:6] for row in r["q"]]


def _time_back(r: dict) -> None:
    r["t"][5] = r["t"][3]


def _nan(r: dict) -> None:
    r["q"][7][2] = float("nan")


@pytest.mark.parametrize(("change", "message"), [
    (_drop_joint, r"record 'fh_01': field 'q' has 6 joint angles a sample, the arm has 7"),
    (_time_back, r"record 'fh_01': field 't' is not strictly increasing at sample 5"),
    (_nan, r"record 'fh_01': field 'q' has a NaN or inf at sample 7"),
])
def test_bad_joint_files_are_refused_naming_the_field(tmp_path, change, message):
    """A wrong joint count, time going back or a NaN is a DemonstrationError naming it."""
    with pytest.raises(DemonstrationError, match=message):
        load_demonstrations(_bad_file(tmp_path, change))


def test_strike_model_learns_from_joint_recordings(joint_demos):
    """The strike model fitted on the joint recordings has two styles, one per face."""
    model = learn_strike_model(joint_demos)
    assert {f.value for f in model.style_faces_} == {"forehand", "backhand"}
    assert model.principal_goals.shape == (2, 3)


@pytest.mark.slow
def test_learn_cli_refuses_a_bad_joint_file_in_one_line(tmp_path):
    """``pingpong learn --demos`` with a NaN joint angle exits 2 with one line naming it."""
    out = tmp_path / "n.json"
    bad = subprocess.run([sys.executable, "-m", "pingpong.cli", "learn", "--demos",
                          str(_bad_file(tmp_path, _nan)), "--out", str(out)],
                         capture_output=True, text=True, timeout=600)
    assert bad.returncode == 2
    lines = bad.stderr.strip().splitlines()
    assert len(lines) == 1 and "field 'q' has a NaN or inf at sample 7" in lines[0], lines
    assert not out.exists()
