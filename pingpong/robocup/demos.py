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
ends at a random 60–85 % of the motion, and measurement noise (1.5 mm, 0.5°) at 60 Hz. Every
number above is a field of :class:`~.config.DemoParams` (its defaults generate the bundled
``scenarios/robocup/demos.json``).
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
from sadmp import minimum_jerk

from .config import DemoParams, FieldParams
from .field import grid_point, shooting_pose, start_pose

__all__ = [
    "DEFAULT_DEMOS",
    "Demonstration",
    "DemoDataError",
    "filter_demos",
    "generate_demos",
    "load_demos",
    "save_demos",
]

#: The bundled synthetic demonstrations (a file location, see scenarios/robocup/README.md).
DEFAULT_DEMOS: Path = (Path(__file__).resolve().parent.parent.parent / "scenarios" / "robocup"
                       / "demos.json")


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


def _one(ball_name: str, style: str, rng: np.random.Generator, params: DemoParams,
         field: FieldParams) -> Demonstration:
    """One demonstration; the draws of ``rng`` are in the order of the bundled data."""
    shape = params.styles[style]
    ball = grid_point(ball_name, field).position
    pose = shooting_pose(ball, field)
    start = start_pose(field)
    u = (field.target_xy - ball) / np.linalg.norm(field.target_xy - ball)
    bulge = shape.bulge * (1 + params.shape_spread * rng.uniform(-1, 1))
    approach = shape.approach * (1 + params.shape_spread * rng.uniform(-1, 1))
    p_app = pose[:2] - approach * u
    chord = p_app - start[:2]
    normal = shape.side * np.array([-chord[1], chord[0]]) / np.linalg.norm(chord)
    along = 0.5 + params.along_spread * rng.uniform(-1, 1)
    p_mid = start[:2] + along * chord + bulge * normal
    duration = params.duration * (1 + params.duration_spread * rng.uniform(-1, 1))
    (k1, dk1), (k2, dk2) = params.bulge_knot, params.approach_knot
    knots = np.array([0.0, (k1 + dk1 * rng.uniform(-1, 1)) * duration,
                      (k2 + dk2 * rng.uniform(-1, 1)) * duration, duration])
    spline = CubicSpline(knots, np.stack([start[:2], p_mid, p_app, pose[:2]]), axis=0,
                         bc_type="clamped")
    lead = rng.uniform(*params.lead_range)
    tail = rng.uniform(*params.tail_range)
    n = int(round((lead + duration + tail) * params.rate_hz)) + 1
    t = np.arange(n) / params.rate_hz
    tm = np.clip(t - lead, 0.0, duration)
    xy = spline(tm)
    turn_end = rng.uniform(*params.turn_end_range) * duration
    w0, w1 = start[2], start[2] + (pose[2] - start[2])  # no wrap: |Δ| < π on this grid
    w = w0 + (w1 - w0) * minimum_jerk(tm / turn_end)
    x = np.column_stack([xy, w])
    x[:, :2] += rng.normal(0.0, params.position_noise, (n, 2))
    x[:, 2] += rng.normal(0.0, math.radians(params.heading_noise_deg), n)
    x[:, 2] = np.unwrap(x[:, 2])
    return Demonstration(ball_name, style, t, x)


def generate_demos(params: DemoParams | None = None,
                   field: FieldParams | None = None) -> list[Demonstration]:
    """Draw the synthetic demonstrations, ``params.n_per_goal`` per demonstrated ball.

    Args:
        params: Generator settings, seed included (default :class:`~.config.DemoParams`():
            the bundled data); same settings → identical data.
        field: Geometry (default :class:`~.config.FieldParams`()).

    Raises:
        DemoDataError: ``n_per_goal`` < 1 or a style has no :class:`~.config.StyleShape`.
    """
    params, field = params or DemoParams(), field or FieldParams()
    n = params.n_per_goal
    if isinstance(n, bool) or int(n) != n or n < 1:
        raise DemoDataError(f"n_per_goal must be an integer >= 1, got {n!r}")
    for ball, style in params.goals:
        if style not in params.styles:
            raise DemoDataError(f"goal {ball}: style {style!r} has no StyleShape")
    rng = np.random.default_rng(params.seed)
    return [_one(name, style, rng, params, field) for name, style in params.goals
            for _ in range(int(n))]


def save_demos(path: str | Path, demos: list[Demonstration],
               params: DemoParams | None = None) -> None:
    """Write ``demos`` as JSON (times in s, poses in m and rad, rounded to 1e-6).

    Args:
        path: Output file.
        demos: The demonstrations.
        params: The settings that generated them (their seed and rate are recorded).
    """
    params = params or DemoParams()
    data = {
        "description": "SYNTHETIC demonstrations of the SSL shooting task, generated by "
                       "pingpong.robocup.demos.generate_demos(DemoParams(seed)); see README.md",
        "seed": params.seed, "rate_hz": params.rate_hz, "frame": "F: goal-mouth centre, x "
        "along the goal line, y into the field; W from +x, counter-clockwise",
        "units": {"t": "s", "x": "m", "y": "m", "W": "rad"},
        "demonstrations": [{"ball": d.ball, "style": d.style,
                            "t": np.round(d.t, 6).tolist(), "x": np.round(d.x, 6).tolist()}
                           for d in demos],
    }
    text = json.dumps(data, separators=(",", ":"))
    Path(path).write_text(text.replace('{"ball"', '\n{"ball"') + "\n", encoding="utf-8")


def _record(path: Path, i: int, rec: object) -> Demonstration:
    if not isinstance(rec, dict):
        raise DemoDataError(f"{path}: demonstration #{i} is not a JSON object")
    for key in ("ball", "style", "t", "x"):
        if key not in rec:
            raise DemoDataError(f"{path}: demonstration #{i} is missing field {key!r}")
    try:
        t, x = np.asarray(rec["t"], dtype=float), np.asarray(rec["x"], dtype=float)
    except (TypeError, ValueError) as err:
        raise DemoDataError(f"{path}: demonstration #{i}: t and x must be numbers") from err
    if t.ndim != 1 or x.shape != (t.shape[0], 3):
        raise DemoDataError(f"{path}: demonstration #{i}: t {t.shape} and x {x.shape} "
                            "must be (T,) and (T, 3)")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(x))):
        raise DemoDataError(f"{path}: demonstration #{i} has non-finite values")
    return Demonstration(str(rec["ball"]), str(rec["style"]), t, x)


def load_demos(path: str | Path = DEFAULT_DEMOS) -> list[Demonstration]:
    """Read demonstrations written by :func:`save_demos`.

    Raises:
        DemoDataError: The file cannot be read (missing, a directory, no permission), is not
            UTF-8 JSON, or a demonstration lacks a field or has bad shapes or values.
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError as err:
        raise DemoDataError(f"{path}: no such file") from err
    except IsADirectoryError as err:
        raise DemoDataError(f"{path}: is a directory, not a file") from err
    except OSError as err:
        raise DemoDataError(f"{path}: cannot be read ({err.strerror or err})") from err
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        raise DemoDataError(f"{path}: not valid UTF-8 JSON ({err})") from err
    if not isinstance(data, dict) or not isinstance(data.get("demonstrations"), list):
        raise DemoDataError(f"{path}: missing list field 'demonstrations'")
    return [_record(path, i, rec) for i, rec in enumerate(data["demonstrations"])]


def filter_demos(demos: list[Demonstration], cutoff_hz: float) -> list[Demonstration]:
    """Zero-phase low-pass the poses, as an SSL vision tracker would, before learning.

    A second-order Butterworth filter run forwards and backwards (no lag). Without it the
    vision noise differentiated twice dominates the forcing targets at the ends of the
    demonstrations (eq. 6) and the last kernel weights grow large.

    Args:
        demos: Demonstrations sampled at a constant rate.
        cutoff_hz: Cut-off frequency, Hz, below the Nyquist frequency (the experiment uses
            :attr:`~.config.ExperimentParams.filter_cutoff_hz`).

    Raises:
        DemoDataError: A demonstration is not uniformly sampled, too short, or the cut-off is
            not below its Nyquist frequency.
    """
    out = []
    for i, d in enumerate(demos):
        dt = np.diff(d.t)
        if d.t.shape[0] < 16 or not dt[0] > 0 or not np.allclose(dt, dt[0], rtol=1e-3):
            raise DemoDataError(f"demonstration #{i}: needs >= 16 uniform samples to filter")
        nyquist = 0.5 / dt[0]
        if not 0.0 < cutoff_hz < nyquist:
            raise DemoDataError(f"cutoff_hz must be in (0, {nyquist:g}), got {cutoff_hz!r}")
        b, a = butter(2, cutoff_hz / nyquist)
        out.append(Demonstration(d.ball, d.style, d.t, filtfilt(b, a, d.x, axis=0)))
    return out
