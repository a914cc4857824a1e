"""Synthetic, seeded strike demonstrations (forehand and backhand) and the SADMP learned from them.

The paper (Zhao et al. 2014, sec. 5.2) records a human's paddle at 8 ms (125 Hz) with motion
capture, striking toward two points (forehand and backhand, given in frame R). We have no such
recording, so `generate_demonstrations` produces a stand-in by a deterministic seeded procedure:

1. A designed blade-centre path in W per repetition: from a common ready pose (``READY_P_WP``)
   a rest-to-rest quintic to a backswing point behind the striking point, a quintic from rest to
   the striking point arriving with the impact velocity (zero acceleration), and a quintic
   follow-through that comes to rest. The face normal turns from the ready normal to the impact
   normal (slerp, minimum-jerk timing), and 40 % of the way back in the follow-through.
2. Human-like variation between repetitions (all from ``numpy.random.default_rng(seed)``):
   phase durations +-10 %, backswing amplitude +-15 %, impact speed, striking-point jitter
   (2 cm per axis), impact-normal jitter (about 3 deg), motion-capture noise (1 mm per axis).
3. Kinematic feasibility: every path is solved by `ArmKinematics.solve_trajectory` (knots
   20 ms apart, joint limits and minimum distance); a draw that is unreachable or whose joint
   spline jumps between IK branches (a joint faster than twice its velocity limit) is redrawn
   (from the same generator, so still deterministic); the joint spline is sampled at 125 Hz,
   and the *recorded* pose (position plus noise, orientation quaternion) is the forward
   kinematics of that spline. So every sample is a pose our arm reaches.

Frames: W world (table centre, y toward the opponent, z up); P paddle (+z the forehand normal).
"""

from __future__ import annotations

import dataclasses
import json
import logging
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from pydrake.common.eigen_geometry import Quaternion
from pydrake.math import RotationMatrix
from scipy.interpolate import CubicSpline

from pingpong.exceptions import PingpongError, UnreachablePoseError
from pingpong.robot import (
    PAPER_STRIKING_POINTS_R,
    READY_N_FOREHAND_W,
    READY_P_WP,
    ArmKinematics,
    Face,
    JointTrajectory,
    p_W_from_R,
)
from sadmp import StyleAdaptiveDMP

__all__ = [
    "DEMO_RATE_HZ",
    "DEMONSTRATIONS_FILE",
    "Demonstration",
    "DemonstrationError",
    "approach",
    "attach_style_faces",
    "demonstration_face",
    "generate_demonstrations",
    "learn_strike_model",
    "load_demonstrations",
    "save_demonstrations",
    "style_faces",
]

_LOG = logging.getLogger(__name__)

DEMO_RATE_HZ: float = 125.0
"""Sample rate of the demonstrations, as the paper's motion capture (8 ms) [Hz]."""
DEMONSTRATIONS_FILE: Path = (
    Path(__file__).resolve().parents[2] / "scenarios" / "demonstrations" / "strokes.json"
)
"""The shipped demonstrations."""
_KNOT_DT = 0.02  # s between IK knots of a demonstration
_QD_FACTOR = 2.0  # -, a draw faster than this times a joint's velocity limit is an IK jump
_STYLES = {
    # backswing offset from the striking point [m], impact direction (unit), speed range [m/s],
    # impact face normal (before jitter), phase durations (ready->backswing, ->impact,
    # follow-through) [s].
    "forehand": dict(backswing=[0.18, -0.12, -0.10], direction=[-0.35, 0.85, 0.40],
                     speed=(2.4, 3.2), normal=[-0.20, 0.95, 0.25], durations=(0.25, 0.22, 0.15)),
    "backhand": dict(backswing=[-0.22, -0.18, -0.05], direction=[0.70, 0.55, 0.35],
                     speed=(2.2, 3.0), normal=[0.15, 0.95, 0.25], durations=(0.25, 0.22, 0.15)),
}


class DemonstrationError(PingpongError, ValueError):
    """A demonstration file or record is invalid (the message names the field and value)."""


@dataclasses.dataclass
class Demonstration:
    """One recorded paddle stroke.

    Attributes:
        id: Name of the demonstration (e.g. ``"fh_03"``).
        t: Time stamps from the start, shape (T,) [s], 125 Hz.
        p_WP: Blade-centre positions in W, shape (T, 3) [m].
        quat_WP: Paddle orientations in W as unit quaternions (w, x, y, z), shape (T, 4).
        t_impact: Time of the impact (the ball contact of the recording) [s].
        label: The demonstrator's own name of the stroke ("forehand"/"backhand"); kept for
            checks only: learning never reads it.

    """

    id: str
    t: np.ndarray
    p_WP: np.ndarray
    quat_WP: np.ndarray
    t_impact: float
    label: str = ""

    def to_dict(self) -> dict:
        """Plain-data form (lists), rounded to 0.1 mm / 1e-6."""
        return {
            "id": self.id,
            "label": self.label,
            "t_impact": round(float(self.t_impact), 6),
            "t": np.round(self.t, 6).tolist(),
            "p_WP": np.round(self.p_WP, 6).tolist(),
            "quat_WP_wxyz": np.round(self.quat_WP, 6).tolist(),
        }


def _unit(v: Sequence[float] | np.ndarray) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def _quintic(p0: np.ndarray, v0: np.ndarray, p1: np.ndarray, v1: np.ndarray, T: float,
             t: np.ndarray) -> np.ndarray:
    """Quintic with zero end accelerations: positions at times t in [0, T], shape (len(t), 3)."""
    A = np.array([[1, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0], [0, 0, 2, 0, 0, 0],
                  [1, T, T**2, T**3, T**4, T**5], [0, 1, 2 * T, 3 * T**2, 4 * T**3, 5 * T**4],
                  [0, 0, 2, 6 * T, 12 * T**2, 20 * T**3]], dtype=float)
    b = np.stack([p0, v0, np.zeros(3), p1, v1, np.zeros(3)])
    c = np.linalg.solve(A, b)
    return np.vander(t, 6, increasing=True) @ c


def _slerp(a: np.ndarray, b: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Spherical interpolation of unit vectors a -> b at fractions s, shape (len(s), 3)."""
    omega = float(np.arccos(np.clip(a @ b, -1.0, 1.0)))
    if omega < 1e-9:
        return np.tile(a, (len(s), 1))
    s = np.asarray(s)[:, None]
    return (np.sin((1 - s) * omega) * a + np.sin(s * omega) * b) / np.sin(omega)


def _designed_path(style: str, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray,
                                                                  np.ndarray, float]:
    """A designed stroke on the 20 ms knot grid: times (K,), p_WP (K, 3), n_W (K, 3), t_impact."""
    spec = _STYLES[style]
    p_S = p_W_from_R(PAPER_STRIKING_POINTS_R[style]) + rng.normal(0.0, 0.02, 3)
    T1, T2, T3 = (d * rng.uniform(0.9, 1.1) for d in spec["durations"])
    p_B = p_S + rng.uniform(0.85, 1.15) * np.asarray(spec["backswing"])
    v_S = rng.uniform(*spec["speed"]) * _unit(np.asarray(spec["direction"])
                                               + rng.normal(0.0, 0.05, 3))
    # The follow-through decelerates within the arm's forward reach: it ends 30 % of the
    # free-flight distance further sideways and up, 5 cm nearer the robot than the impact.
    p_F = p_S + 0.3 * T3 * v_S * np.array([1.0, 0.0, 1.0]) - np.array([0.0, 0.05, 0.0])
    n_S = _unit(np.asarray(spec["normal"]) + rng.normal(0.0, 0.05, 3))
    sign = 1.0 if style == "forehand" else -1.0
    n_R = sign * READY_N_FOREHAND_W
    t_impact = T1 + T2
    n_knots = int(np.ceil((T1 + T2 + T3) / _KNOT_DT))
    times = np.unique(np.concatenate([np.linspace(0.0, T1 + T2 + T3, n_knots + 1), [t_impact]]))
    p = np.zeros((times.size, 3))
    z3 = np.zeros(3)
    m1, m2, m3 = times <= T1, (times > T1) & (times <= t_impact), times > t_impact
    p[m1] = _quintic(READY_P_WP, z3, p_B, z3, T1, times[m1])
    p[m2] = _quintic(p_B, z3, p_S, v_S, T2, times[m2] - T1)
    p[m3] = _quintic(p_S, v_S, p_F, z3, T3, times[m3] - t_impact)
    s = np.clip(times / t_impact, 0.0, 1.0)
    n = _slerp(n_R, n_S, 10 * s**3 - 15 * s**4 + 6 * s**5)
    # Follow-through: the wrist relaxes, the normal turns 40 % of the way back to the ready one.
    s_f = (times[m3] - t_impact) / T3
    n[m3] = _slerp(n_S, _slerp(n_S, n_R, np.array([0.4]))[0], 10 * s_f**3 - 15 * s_f**4
                   + 6 * s_f**5)
    return times, p, n, t_impact


def _feasible_stroke(kin: ArmKinematics, style: str, face: Face, q_ready: np.ndarray,
                     rng: np.random.Generator, max_draws: int = 50) -> tuple[JointTrajectory,
                                                                             float]:
    """Draw designed strokes until one is reachable with no IK branch jump (joint speeds)."""
    for _ in range(max_draws):
        times, p, n, t_impact = _designed_path(style, rng)
        try:
            traj = kin.solve_trajectory(times, p, n, face, q_seed=q_ready)
        except UnreachablePoseError:
            continue
        t_fine = np.linspace(times[0], times[-1], 200)
        qd = np.array([traj.qd(t) for t in t_fine])
        if np.all(np.abs(qd) <= _QD_FACTOR * kin.limits.velocity):
            return traj, t_impact
    raise DemonstrationError(f"no feasible {style} stroke in max_draws={max_draws} draws")


def generate_demonstrations(seed: int = 0, n_per_style: int = 10) -> list[Demonstration]:
    """Generate seeded forehand and backhand demonstrations (see the module docstring).

    Args:
        seed: Seed of every random draw.
        n_per_style: Repetitions per style (>= 2).

    Returns:
        ``2 * n_per_style`` demonstrations, forehands first.

    Raises:
        DemonstrationError: If n_per_style < 2.
        DemonstrationError: If no feasible stroke is found in 50 draws (a design bug).

    """
    if n_per_style < 2:
        raise DemonstrationError(f"n_per_style must be >= 2, got n_per_style={n_per_style}")
    rng = np.random.default_rng(seed)
    kin = ArmKinematics()
    q_ready = kin.solve_pose(READY_P_WP, READY_N_FOREHAND_W, Face.FOREHAND)
    demos: list[Demonstration] = []
    for style in ("forehand", "backhand"):
        face = Face.FOREHAND if style == "forehand" else Face.BACKHAND
        for i in range(n_per_style):
            traj, t_impact = _feasible_stroke(kin, style, face, q_ready, rng)
            t = np.arange(0.0, traj.times[-1] + 1e-9, 1.0 / DEMO_RATE_HZ)
            p_rec = np.zeros((t.size, 3))
            quat = np.zeros((t.size, 4))
            for k, tk in enumerate(t):
                X_WP = kin.forward_kinematics(traj.q(tk))
                p_rec[k] = X_WP.translation()
                qk = X_WP.rotation().ToQuaternion()
                quat[k] = [qk.w(), qk.x(), qk.y(), qk.z()]
            p_rec += rng.normal(0.0, 0.001, p_rec.shape)
            prefix = "fh" if style == "forehand" else "bh"
            demos.append(Demonstration(f"{prefix}_{i:02d}", t, p_rec, quat, t_impact, style))
            _LOG.debug("demonstration %s: %d samples, %d full IK solves", demos[-1].id, t.size,
                       traj.full_solves)
    return demos


def save_demonstrations(demos: Sequence[Demonstration], path: str | Path, seed: int) -> Path:
    """Write demonstrations to a JSON file.

    Args:
        demos: The demonstrations.
        path: Output file.
        seed: The seed they were generated with (stored in the file).

    Returns:
        The path written.

    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    data = {
        "description": "SYNTHETIC paddle strokes (not a recording): "
                       "pingpong.learning.generate_demonstrations",
        "seed": int(seed),
        "rate_hz": DEMO_RATE_HZ,
        "frame": "W",
        "units": {"t": "s", "p_WP": "m", "quat_WP_wxyz": "unit quaternion (w, x, y, z)"},
        "demonstrations": [d.to_dict() for d in demos],
    }
    path.write_text(json.dumps(data, separators=(",", ":")), encoding="utf-8")
    return path


def load_demonstrations(path: str | Path = DEMONSTRATIONS_FILE) -> list[Demonstration]:
    """Load demonstrations written by `save_demonstrations`.

    Args:
        path: JSON file.

    Returns:
        The demonstrations.

    Raises:
        DemonstrationError: A record lacks a field or has inconsistent shapes (names it).

    """
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        records = data["demonstrations"]
    except (OSError, ValueError, KeyError, TypeError) as err:
        raise DemonstrationError(f"{path}: cannot read field 'demonstrations' ({err})") from err
    demos = []
    for i, r in enumerate(records):
        try:
            t = np.asarray(r["t"], dtype=float)
            p = np.asarray(r["p_WP"], dtype=float)
            quat = np.asarray(r["quat_WP_wxyz"], dtype=float)
            demo = Demonstration(str(r["id"]), t, p, quat, float(r["t_impact"]),
                                 str(r.get("label", "")))
        except (KeyError, TypeError, ValueError) as err:
            raise DemonstrationError(f"{path}: record #{i}: missing or bad field {err}") from err
        if p.shape != (t.size, 3) or quat.shape != (t.size, 4):
            raise DemonstrationError(
                f"{path}: record {demo.id!r}: p_WP shape {p.shape} / quat_WP_wxyz shape "
                f"{quat.shape} do not match t of length {t.size}")
        if not t[0] <= demo.t_impact <= t[-1]:
            raise DemonstrationError(
                f"{path}: record {demo.id!r}: t_impact={demo.t_impact} outside the time stamps")
        demos.append(demo)
    return demos


def approach(demo: Demonstration) -> tuple[np.ndarray, np.ndarray]:
    """The approach part of a demonstration: from the start up to the impact.

    The 125 Hz samples before the impact plus one sample at ``t_impact``, interpolated by a
    cubic spline through all samples (so the goal is the striking point and the end velocity
    the impact velocity).

    Args:
        demo: A demonstration.

    Returns:
        (t (T,) [s], p_WP (T, 3) [m]).

    """
    spline = CubicSpline(demo.t, demo.p_WP, axis=0)
    keep = demo.t < demo.t_impact - 1e-6
    t = np.concatenate([demo.t[keep], [demo.t_impact]])
    return t, spline(t)


def demonstration_face(demo: Demonstration) -> Face:
    """The face that hit in a demonstration, from its orientation at the impact.

    The face whose outward normal (+z of P for the forehand face, -z for the backhand face)
    points toward the opponent (+y of W) at the sample nearest the impact.

    Args:
        demo: A demonstration.

    Returns:
        The face.

    """
    k = int(np.argmin(np.abs(demo.t - demo.t_impact)))
    R_WP = RotationMatrix(Quaternion(demo.quat_WP[k] / np.linalg.norm(demo.quat_WP[k])))
    z_P_W = R_WP.matrix()[:, 2]
    return Face.FOREHAND if z_P_W[1] > 0.0 else Face.BACKHAND


def style_faces(labels: np.ndarray, demos: Sequence[Demonstration]) -> list[Face]:
    """The face of each PDM style: the majority face of its member demonstrations.

    Args:
        labels: PDM style of each demonstration, shape (n,).
        demos: The demonstrations, in the same order.

    Returns:
        One face per style, in style order.

    Raises:
        DemonstrationError: If a style has no member.

    """
    labels = np.asarray(labels, dtype=int)
    faces = np.array([demonstration_face(d) is Face.FOREHAND for d in demos])
    out = []
    for k in range(int(labels.max()) + 1):
        members = faces[labels == k]
        if members.size == 0:
            raise DemonstrationError(f"style {k} has no member demonstration (labels={labels})")
        out.append(Face.FOREHAND if members.mean() >= 0.5 else Face.BACKHAND)
    return out


def learn_strike_model(demos: Sequence[Demonstration], seed: int = 0,
                       n_kernels: int = 15) -> StyleAdaptiveDMP:
    """Learn the two-style SADMP of the blade centre from the approach parts of demonstrations.

    PDM clusters the approaches without labels; each style's DMP ends at its striking point
    with its impact velocity (final-velocity form). The face of each style is derived from the
    demonstrations' orientations (`style_faces`) and stored on the model as ``style_faces_``
    (list of `Face`, one per style, in ``principal_goals`` order).

    Args:
        demos: The demonstrations.
        seed: Seed of the PDM's k-means.
        n_kernels: Kernels N per DoF.

    Returns:
        The fitted model (D = 3: x, y, z of p_WP in W).

    """
    model = StyleAdaptiveDMP(n_styles=2, n_kernels=n_kernels, final_velocity=True, seed=seed)
    model.fit([approach(d) for d in demos])
    model.style_faces_ = style_faces(model.pdm_.labels_, demos)
    _LOG.info("strike model: goals %s, faces %s", np.round(model.principal_goals, 3).tolist(),
              [f.value for f in model.style_faces_])
    return model


def attach_style_faces(model: StyleAdaptiveDMP, demos: Sequence[Demonstration]
                       ) -> StyleAdaptiveDMP:
    """Set ``model.style_faces_`` of a model loaded with ``sadmp.load_model``.

    ``sadmp``'s files do not hold the faces; they hold the PDM labels of the demonstrations
    the model was fitted on, which with those demonstrations give the faces again.

    Args:
        model: A fitted model (e.g. loaded from a file).
        demos: The demonstrations it was fitted on, in the same order.

    Returns:
        The same model, with ``style_faces_`` set.

    Raises:
        DemonstrationError: The number of demonstrations differs from the model's labels.

    """
    labels = np.asarray(model.pdm_.labels_)
    if labels.size != len(demos):
        raise DemonstrationError(f"demos: {len(demos)} demonstrations for a model fitted on "
                                 f"{labels.size}")
    model.style_faces_ = style_faces(labels, demos)
    return model


def main() -> None:
    """Regenerate the shipped demonstrations (seed 0, 10 per style)."""
    logging.basicConfig(level=logging.INFO)
    path = save_demonstrations(generate_demonstrations(0, 10), DEMONSTRATIONS_FILE, seed=0)
    _LOG.info("wrote %s", path)


if __name__ == "__main__":
    main()
