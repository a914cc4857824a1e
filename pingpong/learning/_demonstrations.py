"""Synthetic, seeded strike demonstrations (forehand and backhand) and the SADMP learned from them.

The paper (Zhao et al. 2014, sec. 5.2) records a human's paddle at 8 ms (125 Hz) with motion
capture, striking toward two points (forehand and backhand, given in frame R). We have no such
recording, so `generate_demonstrations` produces a stand-in by a deterministic seeded procedure:

1. A designed blade-centre path in W per repetition: from the robot's ready pose
   a rest-to-rest quintic to a backswing point behind the striking point, a quintic from rest to
   the striking point arriving with the impact velocity (zero acceleration), and a quintic
   follow-through that comes to rest. The face normal turns from the ready normal to the impact
   normal (slerp, minimum-jerk timing), and 40 % of the way back in the follow-through.
2. Human-like variation between repetitions (all from ``numpy.random.default_rng(seed)``):
   phase durations +-10 %, backswing amplitude +-15 %, impact speed, striking-point jitter
   (2 cm per axis), impact-normal jitter (about 3 deg), motion-capture noise (1 mm per axis).
3. Kinematic feasibility: every path is solved by `pingpong.robot.trajectory_ik` (knots
   20 ms apart, joint limits and minimum distance); a draw that is unreachable or whose joint
   spline jumps between IK branches (a joint faster than twice its velocity limit) is redrawn
   (from the same generator, so still deterministic); the joint spline is sampled at 125 Hz,
   and the *recorded* pose (position plus noise, orientation quaternion) is the forward
   kinematics of that spline. So every sample is a pose our arm reaches.

Frames: W world (table centre, y toward the opponent, z up); P paddle (+z the forehand normal).

Joint-space recordings (kinesthetic teaching: time stamps and the arm's seven joint angles,
written by `save_joint_demonstrations`) are read by the same `load_demonstrations`, which turns
them into paddle paths by the arm's forward kinematics: the strike model, its goals (striking
points) and its faces live in W, where the planner asks for them (docs/generalization.md).
"""

from __future__ import annotations

import dataclasses
import json
import logging
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from pingpong import data_path
from pingpong.exceptions import ModelError, PingpongError, UnreachablePoseError
from pingpong.robot import (
    ArmKinematics,
    Face,
    RobotDescription,
    RobotSpec,
    cache_dir,
    describe_robot,
    feasible_stroke,
    humanoid,
)

__all__ = [
    "DEMO_RATE_HZ",
    "DEMONSTRATIONS_FILE",
    "Demonstration",
    "DemonstrationError",
    "generate_demonstrations",
    "load_demonstrations",
    "robot_demonstrations",
    "save_demonstrations",
    "save_joint_demonstrations",
    "strokes_refusal",
]

_LOG = logging.getLogger(__name__)

DEMO_RATE_HZ: float = 125.0
"""Sample rate of the demonstrations, as the paper's motion capture (8 ms) [Hz]."""
DEMONSTRATIONS_FILE: Path = data_path("scenarios", "demonstrations", "strokes.json")
"""The shipped demonstrations."""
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
        q: The arm's joint angles at the time stamps, shape (T, 7) [rad], when known (the
            generated strokes, a joint-space recording); None otherwise. Learning reads the
            paddle path only (the forward kinematics of a joint-space recording).

    """

    id: str
    t: np.ndarray
    p_WP: np.ndarray
    quat_WP: np.ndarray
    t_impact: float
    label: str = ""
    q: np.ndarray | None = None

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


def generate_demonstrations(seed: int = 0, n_per_style: int = 10,
                            robot: RobotDescription | None = None) -> list[Demonstration]:
    """Generate seeded forehand and backhand demonstrations (see the module docstring).

    Args:
        seed: Seed of every random draw.
        n_per_style: Repetitions per style (>= 2).
        robot: The robot whose kinematics, ready pose and comfortable striking points (its
            ``comfort``; the humanoid's are the paper's two points) the strokes use; the
            humanoid if None.

    Returns:
        ``2 * n_per_style`` demonstrations, forehands first.

    Raises:
        DemonstrationError: If n_per_style < 2.
        DemonstrationError: If no feasible stroke is found in 50 draws (a design bug).

    """
    if n_per_style < 2:
        raise DemonstrationError(f"n_per_style must be >= 2, got n_per_style={n_per_style}")
    rng = np.random.default_rng(seed)
    robot = robot or humanoid()
    kin = ArmKinematics(robot=robot.spec, posture=robot.posture, seeds=robot.seeds)
    q_ready = kin.solve_pose(robot.ready_p_WP, robot.ready_n_forehand_W, Face.FOREHAND)
    demos: list[Demonstration] = []
    for style in ("forehand", "backhand"):
        face = Face.FOREHAND if style == "forehand" else Face.BACKHAND
        for i in range(n_per_style):
            try:
                traj, t_impact = feasible_stroke(kin, style, face, q_ready, rng, robot)
            except UnreachablePoseError as err:
                raise DemonstrationError(f"{robot.name}: {err}") from err
            t = np.arange(0.0, traj.times[-1] + 1e-9, 1.0 / DEMO_RATE_HZ)
            p_rec = np.zeros((t.size, 3))
            quat = np.zeros((t.size, 4))
            q = np.array([traj.q(tk) for tk in t])
            for k in range(t.size):
                X_WP = kin.forward_kinematics(q[k])
                p_rec[k] = X_WP.translation()
                qk = X_WP.rotation().ToQuaternion()
                quat[k] = [qk.w(), qk.x(), qk.y(), qk.z()]
            p_rec += rng.normal(0.0, 0.001, p_rec.shape)
            prefix = "fh" if style == "forehand" else "bh"
            demos.append(Demonstration(f"{prefix}_{i:02d}", t, p_rec, quat, t_impact, style, q))
            _LOG.debug("demonstration %s: %d samples, %d full IK solves", demos[-1].id, t.size,
                       traj.full_solves)
    return demos


def robot_demonstrations(robot: RobotDescription, seed: int = 0, n_per_style: int = 10
                         ) -> Path:
    """The demonstrations of a robot other than the humanoid, generated once and cached.

    The strokes are `generate_demonstrations` of the robot's own kinematics (its comfortable
    points and ready pose), stored in the cache folder of `pingpong.robot.cache_dir` under
    the robot's key.

    Args:
        robot: The robot.
        seed: Seed of the strokes' draws.
        n_per_style: Repetitions per style.

    Returns:
        The demonstrations file (the shipped one for the humanoid).

    """
    if robot.key == "humanoid":
        return DEMONSTRATIONS_FILE
    path = cache_dir() / "demonstrations" / f"{robot.key}_s{seed}_n{n_per_style}.json"
    if not path.is_file():
        _LOG.info("generating the demonstrations of %s (cached in %s)", robot.name, path)
        tmp = path.with_suffix(".tmp")
        save_demonstrations(generate_demonstrations(seed, n_per_style, robot), tmp, seed)
        tmp.replace(path)
    return path


def strokes_refusal(spec: RobotSpec) -> str | None:
    """Why a robot placed as ``spec`` cannot make the designed strokes, or None if it can.

    Its description (`pingpong.robot.describe_robot`) and its demonstrations
    (`robot_demonstrations`, default seed and count) are derived, and cached as a run of
    the scenario would cache them; a refusal of either is the reason.
    """
    try:
        robot_demonstrations(describe_robot(spec))
    except (DemonstrationError, UnreachablePoseError, ModelError) as err:
        return str(err)
    return None


def save_demonstrations(demos: Sequence[Demonstration], path: str | Path, seed: int) -> Path:
    """Write demonstrations (their paddle strokes in W) to a JSON file.

    Args:
        demos: The demonstrations.
        path: Output file (its folder is made if it is missing).
        seed: The seed they were generated with (stored in the file).

    Returns:
        The path written.

    """
    return _write_demonstrations(
        path, seed, "W", "SYNTHETIC paddle strokes (not a recording): "
                         "pingpong.learning.generate_demonstrations",
        {"t": "s", "p_WP": "m", "quat_WP_wxyz": "unit quaternion (w, x, y, z)"},
        [d.to_dict() for d in demos])


def save_joint_demonstrations(demos: Sequence[Demonstration], path: str | Path,
                              seed: int) -> Path:
    """Write the joint angles of demonstrations (a kinesthetic-teaching recording) to JSON.

    The arguments and the file's header are `save_demonstrations`' (``frame`` is
    ``"joints"``); ``demos`` must have joint angles ``q``, and each record holds ``t`` [s] and
    ``q`` (T, 7) [rad] instead of the paddle path. Returns the path written.
    """
    return _write_demonstrations(
        path, seed, "joints", "SYNTHETIC joint-space strokes (not a recording): the joint "
                              "splines of pingpong.learning.generate_demonstrations",
        {"t": "s", "q": "rad, the arm's seven joints root to tip"},
        [{"id": d.id, "label": d.label, "t_impact": round(float(d.t_impact), 6),
          "t": np.round(d.t, 6).tolist(), "q": np.round(d.q, 7).tolist()} for d in demos])


def _write_demonstrations(path: str | Path, seed: int, frame: str, description: str,
                          units: dict[str, str], records: list[dict]) -> Path:
    """Write a demonstrations file (compact JSON), its folder made if it is missing."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    data = {"description": description, "seed": int(seed), "rate_hz": DEMO_RATE_HZ,
            "frame": frame, "units": units, "demonstrations": records}
    path.write_text(json.dumps(data, separators=(",", ":")), encoding="utf-8")
    return path


def _joint_record(path: Path, r: dict, i: int, kin: ArmKinematics) -> Demonstration:
    """One joint-space record (t, q (T, 7), t_impact) as a paddle stroke by forward kinematics."""
    name = f"{path}: record {r.get('id', f'#{i}')!r}"
    try:
        t = np.asarray(r["t"], dtype=float)
        q = np.asarray(r["q"], dtype=float)
        t_impact = float(r["t_impact"])
    except (KeyError, TypeError, ValueError) as err:
        raise DemonstrationError(f"{name}: missing or bad field {err}") from err
    if t.ndim != 1 or t.size < 4:
        raise DemonstrationError(f"{name}: field 't' must be a list of >= 4 time stamps")
    if q.ndim != 2 or q.shape[0] != t.size:
        raise DemonstrationError(f"{name}: field 'q' must hold one row per time stamp "
                                 f"({t.size}), got shape {q.shape}")
    if q.shape[1] != 7:
        raise DemonstrationError(f"{name}: field 'q' has {q.shape[1]} joint angles a sample, "
                                 f"the arm has 7")
    for field, arr in (("t", t), ("q", q), ("t_impact", np.array([t_impact]))):
        bad = np.flatnonzero(~np.all(np.isfinite(arr.reshape(arr.shape[0], -1)), axis=1))
        if bad.size:
            raise DemonstrationError(f"{name}: field {field!r} has a NaN or inf at sample "
                                     f"{int(bad[0])}")
    back = np.flatnonzero(np.diff(t) <= 0.0)
    if back.size:
        k = int(back[0]) + 1
        raise DemonstrationError(f"{name}: field 't' is not strictly increasing at sample {k} "
                                 f"({t[k - 1]} then {t[k]})")
    p = np.zeros((t.size, 3))
    quat = np.zeros((t.size, 4))
    for k in range(t.size):
        X_WP = kin.forward_kinematics(q[k])
        p[k] = X_WP.translation()
        qk = X_WP.rotation().ToQuaternion()
        quat[k] = [qk.w(), qk.x(), qk.y(), qk.z()]
    return Demonstration(str(r.get("id", f"#{i}")), t - t[0], p, quat, t_impact - t[0],
                         str(r.get("label", "")), q)


def load_demonstrations(path: str | Path = DEMONSTRATIONS_FILE,
                        robot: RobotDescription | None = None) -> list[Demonstration]:
    """Load demonstrations: paddle strokes (`save_demonstrations`) or joint-space recordings.

    A file whose records hold joint angles ``q`` (`save_joint_demonstrations`: time stamps
    ``t`` [s], ``q`` (T, 7) [rad] of the arm's joints root to tip, ``t_impact`` [s]) is a
    kinesthetic-teaching recording of the arm: each sample becomes the paddle pose of the
    arm's forward kinematics (``q`` is kept on the demonstration).

    Args:
        path: JSON file.
        robot: The arm of joint-space recordings (default: the humanoid).

    Returns:
        The demonstrations.

    Raises:
        DemonstrationError: A record lacks a field, has inconsistent shapes, a wrong joint
            count, a NaN or inf, or time stamps that do not increase (names the field).

    """
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as err:
        raise DemonstrationError(f"{path}: cannot read it as JSON ({err})") from err
    if not isinstance(data, dict) or "demonstrations" not in data:
        raise DemonstrationError(f"{path}: expected an object with a 'demonstrations' list, got "
                                 f"{type(data).__name__}")
    records = data["demonstrations"]
    if not isinstance(records, list):
        raise DemonstrationError(f"{path}: field 'demonstrations' must be a list")
    if any(isinstance(r, dict) and "q" in r for r in records):
        robot = robot or humanoid()
        kin = ArmKinematics(robot=robot.spec, posture=robot.posture, seeds=robot.seeds)
        demos = [_joint_record(path, r if isinstance(r, dict) else {}, i, kin)
                 for i, r in enumerate(records)]
        _check_impacts(path, demos)
        return demos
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
        demos.append(demo)
    _check_impacts(path, demos)
    return demos


def _check_impacts(path: Path, demos: Sequence[Demonstration]) -> None:
    """Every demonstration's impact lies within its time stamps."""
    for demo in demos:
        if not demo.t[0] <= demo.t_impact <= demo.t[-1]:
            raise DemonstrationError(
                f"{path}: record {demo.id!r}: t_impact={demo.t_impact} outside the time stamps")


def main() -> None:
    """Regenerate the shipped demonstrations (seed 0, 10 per style)."""
    logging.basicConfig(level=logging.INFO)
    path = save_demonstrations(generate_demonstrations(0, 10), DEMONSTRATIONS_FILE, seed=0)
    _LOG.info("wrote %s", path)


if __name__ == "__main__":
    main()
