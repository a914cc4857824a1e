"""Synthetic, human-like demonstrations of the SSL shooting task (paper §5.1, Figure 7b).

The paper's demonstrations were recorded with SSL-Vision (60 Hz) while a person moved the robot
by hand; they are not published. These are **synthetic**: a deterministic, seeded procedure
draws 10 approaches to each demonstrated shooting pose (balls at B1 and H4), each in its own
style, all starting at E5 facing the target:

* ``"swing"`` (ball at B1): swings wide around the ball's outer side (the right of the
  start→approach chord, away from the goal) and comes in along the shooting line from behind;
  the heading turns counter-clockwise.
* ``"over"`` (ball at H4): curves over the top of the ball (the left of the chord, away from
  the goal) and drops onto the shooting line from behind; the heading turns clockwise.

Each demonstration is a clamped cubic spline through start → bulge point → approach point
(behind the ball on the shooting line) → shooting pose, with seeded variation of the duration
(±8 %), the bulge amplitude (±15 %) and position along the chord, the approach distance
(±15 %), a still lead-in (0.1–0.3 s) and tail (0.2–0.3 s), a minimum-jerk heading turn that
ends at a random 60–85 % of the motion, and measurement noise (1.5 mm, 0.5°) at 60 Hz.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.signal import butter, filtfilt

from pingpong.exceptions import PingpongError

from .field import TARGET, grid_point, shooting_pose, start_pose

__all__ = [
    "DEFAULT_DEMOS",
    "DEMO_GOALS",
    "DEMO_SEED",
    "Demonstration",
    "DemoDataError",
    "filter_demos",
    "generate_demos",
    "load_demos",
    "save_demos",
]

#: The bundled synthetic demonstrations (see scenarios/robocup/README.md).
DEFAULT_DEMOS: Path = (Path(__file__).resolve().parent.parent.parent / "scenarios" / "robocup"
                       / "demos.json")
#: Demonstrated ball positions and their style names.
DEMO_GOALS: dict[str, str] = {"B1": "swing", "H4": "over"}
#: Seed of the bundled data.
DEMO_SEED: int = 2014

_RATE_HZ = 60.0
_POS_NOISE = 0.0015  # m, SSL-Vision-like
_HEADING_NOISE_DEG = 0.5


class DemoDataError(PingpongError):
    """A demonstration file is malformed (the message names the demonstration and field)."""


@dataclass(frozen=True)
class Demonstration:
    """One demonstration.

    Attributes:
        ball: Grid point name of the ball (``"B1"`` or ``"H4"``).
        style: Style name the generator used (not given to the learner).
        t: Time stamps, shape (T,), s.
        x: Poses (x, y, W), shape (T, 3), m, m, rad (W unwrapped, continuous).
    """

    ball: str
    style: str
    t: np.ndarray
    x: np.ndarray


def _min_jerk(s: np.ndarray) -> np.ndarray:
    s = np.clip(s, 0.0, 1.0)
    return s**3 * (10 - 15 * s + 6 * s**2)


def _one(ball_name: str, style: str, rng: np.random.Generator) -> Demonstration:
    ball = grid_point(ball_name).position
    pose = shooting_pose(ball)
    start = start_pose()
    u = (TARGET - ball) / np.linalg.norm(TARGET - ball)
    side = -1.0 if style == "swing" else 1.0  # -1: right of the chord, +1: left
    bulge = (0.22 if style == "swing" else 0.14) * (1 + 0.15 * rng.uniform(-1, 1))
    approach = (0.30 if style == "swing" else 0.24) * (1 + 0.15 * rng.uniform(-1, 1))
    p_app = pose[:2] - approach * u
    chord = p_app - start[:2]
    normal = side * np.array([-chord[1], chord[0]]) / np.linalg.norm(chord)
    along = 0.5 + 0.06 * rng.uniform(-1, 1)
    p_mid = start[:2] + along * chord + bulge * normal
    duration = 2.4 * (1 + 0.08 * rng.uniform(-1, 1))
    knots = np.array([0.0, (0.42 + 0.04 * rng.uniform(-1, 1)) * duration,
                      (0.76 + 0.03 * rng.uniform(-1, 1)) * duration, duration])
    spline = CubicSpline(knots, np.stack([start[:2], p_mid, p_app, pose[:2]]), axis=0,
                         bc_type="clamped")
    lead = rng.uniform(0.1, 0.3)
    tail = rng.uniform(0.2, 0.3)
    n = int(round((lead + duration + tail) * _RATE_HZ)) + 1
    t = np.arange(n) / _RATE_HZ
    tm = np.clip(t - lead, 0.0, duration)
    xy = spline(tm)
    turn_end = rng.uniform(0.60, 0.85) * duration
    w0, w1 = start[2], start[2] + (pose[2] - start[2])  # no wrap: |Δ| < π on this grid
    w = w0 + (w1 - w0) * _min_jerk(tm / turn_end)
    x = np.column_stack([xy, w])
    x[:, :2] += rng.normal(0.0, _POS_NOISE, (n, 2))
    x[:, 2] += rng.normal(0.0, math.radians(_HEADING_NOISE_DEG), n)
    x[:, 2] = np.unwrap(x[:, 2])
    return Demonstration(ball_name, style, t, x)


def generate_demos(seed: int = DEMO_SEED, n_per_goal: int = 10) -> list[Demonstration]:
    """Draw the synthetic demonstrations, ``n_per_goal`` per demonstrated ball, B1 first.

    Args:
        seed: Seed of the numpy Generator (same seed → identical data).
        n_per_goal: Demonstrations per ball position, ≥ 1.

    Raises:
        DemoDataError: ``n_per_goal`` < 1.
    """
    if int(n_per_goal) != n_per_goal or n_per_goal < 1:
        raise DemoDataError(f"n_per_goal must be an integer >= 1, got {n_per_goal!r}")
    rng = np.random.default_rng(seed)
    return [_one(name, style, rng) for name, style in DEMO_GOALS.items()
            for _ in range(int(n_per_goal))]


def save_demos(path: str | Path, demos: list[Demonstration], seed: int) -> None:
    """Write ``demos`` as JSON (times in s, poses in m and rad, rounded to 1e-6)."""
    data = {
        "description": "SYNTHETIC demonstrations of the SSL shooting task, generated by "
                       "pingpong.robocup.demos.generate_demos(seed); see README.md",
        "seed": seed, "rate_hz": _RATE_HZ, "frame": "F: goal-mouth centre, x along the goal "
        "line, y into the field; W from +x, counter-clockwise",
        "units": {"t": "s", "x": "m", "y": "m", "W": "rad"},
        "demonstrations": [{"ball": d.ball, "style": d.style,
                            "t": np.round(d.t, 6).tolist(), "x": np.round(d.x, 6).tolist()}
                           for d in demos],
    }
    text = json.dumps(data, separators=(",", ":"))
    Path(path).write_text(text.replace('{"ball"', '\n{"ball"') + "\n", encoding="utf-8")


def load_demos(path: str | Path = DEFAULT_DEMOS) -> list[Demonstration]:
    """Read demonstrations written by :func:`save_demos`.

    Raises:
        DemoDataError: Not valid JSON or a demonstration lacks a field or has bad shapes.
        FileNotFoundError: The file does not exist.
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as err:
        raise DemoDataError(f"{path}: not valid JSON ({err})") from err
    if not isinstance(data, dict) or "demonstrations" not in data:
        raise DemoDataError(f"{path}: missing field 'demonstrations'")
    out = []
    for i, rec in enumerate(data["demonstrations"]):
        for key in ("ball", "style", "t", "x"):
            if key not in rec:
                raise DemoDataError(f"{path}: demonstration #{i} is missing field {key!r}")
        t, x = np.asarray(rec["t"], dtype=float), np.asarray(rec["x"], dtype=float)
        if t.ndim != 1 or x.shape != (t.shape[0], 3):
            raise DemoDataError(f"{path}: demonstration #{i}: t {t.shape} and x {x.shape} "
                                "must be (T,) and (T, 3)")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(x))):
            raise DemoDataError(f"{path}: demonstration #{i} has non-finite values")
        out.append(Demonstration(str(rec["ball"]), str(rec["style"]), t, x))
    return out


def filter_demos(demos: list[Demonstration], cutoff_hz: float = 5.0) -> list[Demonstration]:
    """Zero-phase low-pass the poses, as an SSL vision tracker would, before learning.

    A second-order Butterworth filter run forwards and backwards (no lag). Without it the
    vision noise differentiated twice dominates the forcing targets at the ends of the
    demonstrations (eq. 6) and the last kernel weights grow large.

    Args:
        demos: Demonstrations sampled at a constant rate.
        cutoff_hz: Cut-off frequency, Hz, below the Nyquist frequency.

    Raises:
        DemoDataError: A demonstration is not uniformly sampled, too short, or the cut-off is
            not below its Nyquist frequency.
    """
    out = []
    for i, d in enumerate(demos):
        dt = np.diff(d.t)
        if d.t.shape[0] < 16 or not np.allclose(dt, dt[0], rtol=1e-3):
            raise DemoDataError(f"demonstration #{i}: needs >= 16 uniform samples to filter")
        nyquist = 0.5 / dt[0]
        if not 0.0 < cutoff_hz < nyquist:
            raise DemoDataError(f"cutoff_hz must be in (0, {nyquist:g}), got {cutoff_hz!r}")
        b, a = butter(2, cutoff_hz / nyquist)
        out.append(Demonstration(d.ball, d.style, d.t, filtfilt(b, a, d.x, axis=0)))
    return out
