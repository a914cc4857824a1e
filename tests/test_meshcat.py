import shutil
import subprocess

import numpy as np
import pytest
from matplotlib.image import imread

from pingpong.robot import (
    ArmKinematics,
    forehand_swing_targets,
    paper_striking_points_W,
    trajectory_ik,
)
from pingpong.viz import record_swing_html, start_meshcat

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    times, p_WP, n_W, face = forehand_swing_targets(duration=0.3, num_knots=16)
    traj = trajectory_ik(ArmKinematics(), times, p_WP, n_W, face)
    meshcat = start_meshcat(port=0)
    targets = np.stack(list(paper_striking_points_W().values()))
    out = tmp_path_factory.mktemp("meshcat") / "swing.html"
    path, result = record_swing_html(traj, out, meshcat, planned_p_WP=p_WP, targets_W=targets)
    return path, result


def test_recording_is_one_self_contained_html(recording):
    """The recording is a single HTML file with the viewer inlined and no external scripts."""
    path, result = recording
    html = path.read_text(encoding="utf-8")
    assert html.lstrip().lower().startswith("<!doctype html") or "<html" in html[:500].lower()
    assert "<script" in html
    assert 'src="http' not in html and "src='http" not in html
    assert len(html) > 100_000  # three.js/meshcat are inlined
    assert result.t[-1] == pytest.approx(0.3)


@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (needed for screenshots)")
def test_screenshot_shows_table_and_red_paddle(recording, tmp_path):
    """Headless Chromium renders the HTML with the blue table and the red paddle face in view."""
    path, _ = recording
    png = tmp_path / "shot.png"
    cmd = [
        CHROMIUM,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        f"--screenshot={png}",
        "--window-size=1024,768",
        # The shot is taken when loading stops, at the latest after 10 s. No virtual time budget:
        # with it, this Chromium stalled before its screenshot in 8 of 20 runs here (0 of 20
        # without it, the machine loaded as in CI).
        "--timeout=10000",
        path.as_uri(),
    ]
    # Output to a file, not a pipe: Chromium's helper processes can outlive it holding a pipe
    # open. Should Chromium still stall, two more tries with a fresh profile (the picture is
    # checked either way).
    for attempt in range(3):
        profile = f"--user-data-dir={tmp_path / f'profile{attempt}'}"
        with (tmp_path / "chromium.log").open("w") as log:
            try:
                subprocess.run([*cmd, profile], check=True, timeout=45, stdout=log,
                               stderr=subprocess.STDOUT)
                break
            except subprocess.TimeoutExpired:
                if attempt == 2:
                    raise
    img = imread(png)[..., :3]
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    table = (b > 0.35) & (b > r + 0.25) & (b > g + 0.15)
    red = (r > 0.5) & (g < 0.2) & (b < 0.2)
    assert table.mean() > 0.05, f"table pixels {table.mean():.3f}"
    assert red.sum() > 200, f"red paddle pixels {red.sum()}"
