"""Placement found for you: the base pose X_WB and paddle mount X_FH that cover the most balls.

`place_robot` searches, for a robot section's model, where to stand it and how to mount the
paddle so that the arm covers the most rally balls:

1. A reach map of the arm in its base frame B: ``n_samples`` seeded joint configurations drawn
   uniformly within the joint limits (continuous joints within +-pi), each kept if the static
   gravity torque of the arm with its paddle is within the effort limits. For each paddle
   mount (the handle along the flange's z, or the face's normal along it) and each kept
   sample: the blade centre, the face normal in B, and the fastest blade speed along the
   normal whose least-norm joint velocities (the blade's translational Jacobian) are within
   ``QD_FACTOR`` times the joint velocity limits (the demonstrations' own check).
2. The balls: each legal ball's true flight after its bounce on the robot's half, sampled every
   20 ms where the ball is 1.1-2.1 m behind the table centre and above the table's height,
   each sample with the face normal that returns it (the racket law with a ballistic flight
   of ``_FLIGHT_TIME`` to the centre of the opponent's half) and the paddle speed along that
   normal the return needs (the racket law's, with the paddle's restitution at the ball's
   normal speed). A rally ball mostly needs a block: 0.1-1 m/s.
3. A ball is covered when one of its samples lies within ``_RADIUS`` of a sample's blade
   centre with the normal within ``_ANGLE_DEG`` (a k-d tree on position and weighted normal,
   either face), and that sample's fastest speed is at least the one needed (one tree per
   speed class of ``_SPEED_CLASSES``: a ball sample queries the samples of the first class at
   or above its need). A grid over the base's position and yaw about z (the base stays behind
   the table's end), both mounts, then a finer grid around the best, maximise the covered
   balls.
4. The fine grid's best placements are checked in turn by ``accept`` (`pingpong place`: the
   arm's designed strokes are feasible there, `pingpong.learning.strokes_refusal`); the
   first accepted is returned.

The result is seeded and reproducible. It is a kinematic proxy (no table clearance of the
links, no stroke timing): `pingpong evaluate` with the printed section gives the figures.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Callable

import numpy as np
from pydrake.common.schema import Rotation, Transform
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import DiagramBuilder
from scipy.spatial import cKDTree

from pingpong.ball import BallParams, simulate, state_from_record
from pingpong.exceptions import ModelError

from ._advice import joint_samples
from ._model import add_arm_and_table, joint_limits
from ._spec import RobotSpec
from ._strokes import QD_FACTOR

__all__ = ["MOUNTS", "Placement", "ball_targets", "place_robot"]

_LOG = logging.getLogger(__name__)
#: m/s, the blade speeds along the normal the reach map is split at (module docstring, 3)
_SPEED_CLASSES = (0.25, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0)
#: Paddle mounts X_FH (rpy in deg): the handle along the flange's z (the face's normal along
#: the flange's -y), or the face's normal along the flange's z (the handle along its x).
MOUNTS = {"handle_along_z": [90.0, -90.0, 0.0], "face_along_z": [0.0, 0.0, 0.0]}
_RADIUS = 0.05  # m, blade centre to striking point
_ANGLE_DEG = 30.0  # deg, face normal to the returning normal
_FLIGHT_TIME = 0.5  # s, of the return to the opponent's half (for the returning normal)
_TARGET_W = np.array([0.0, 0.9, 0.0])  # m, the return's aim (centre of the opponent's half)
_TABLE_END_Y = -1.37  # m
_GRID = dict(x=np.arange(-0.4, 0.81, 0.2), y=np.arange(-2.4, -1.49, 0.15),
             z=np.arange(-0.76, 0.25, 0.12), yaw=np.arange(0.0, 360.0, 45.0))


@dataclasses.dataclass(frozen=True)
class Placement:
    """A placement and the balls it covers.

    Attributes:
        spec: The robot section with the found ``X_WB`` and ``X_FH``.
        mount_rpy_deg: The mount's rotation as written in `MOUNTS` (for the YAML).
        covered: Balls covered (module docstring, step 3).
        legal: Balls that bounce on the robot's half (the ones that can be covered).
        balls: All balls given.

    """

    spec: RobotSpec
    covered: int
    legal: int
    balls: int
    mount_rpy_deg: list[float] | None = None

    @property
    def coverage(self) -> float:
        """Covered fraction of the legal balls."""
        return self.covered / self.legal if self.legal else 0.0

    def yaml(self) -> str:
        """The ``robot:`` section to paste into a scenario."""
        s = self.spec
        lines = ["robot:", f"  model: {s.model}", f"  base_frame: {s.base_frame}"]
        lines += _transform_lines("X_WB", s.X_WB)
        if s.arm_joints:
            lines.append(f"  arm_joints: [{', '.join(s.arm_joints)}]")
        lines.append(f"  paddle_frame: {s.paddle_frame}")
        lines += _transform_lines("X_FH", s.X_FH, self.mount_rpy_deg)
        lines.append(f"  base: {s.base}")
        if s.packages:
            lines.append("  packages: {" + ", ".join(f"{k}: {v}" for k, v in
                                                    s.packages.items()) + "}")
        if s.fix_inertia:
            lines.append("  fix_inertia: true")
        if s.velocity_limits:
            lines.append("  velocity_limits: {" + ", ".join(f"{k}: {v:g}" for k, v in
                                                           s.velocity_limits.items()) + "}")
        return "\n".join(lines) + "\n"


def _transform_lines(name: str, X: Transform, rpy: list[float] | None = None) -> list[str]:
    R = X.GetDeterministicValue()
    rpy = np.rad2deg(RollPitchYaw(R.rotation()).vector()) if rpy is None else rpy
    t = [round(float(v), 3) for v in R.translation()]
    return [f"  {name}:", f"    translation: {t}",
            f"    rotation: !Rpy {{ deg: {[round(float(v), 1) for v in rpy]} }}"]


def _transform(p: np.ndarray, rpy_deg: list[float]) -> Transform:
    X = Transform()
    X.translation = [float(v) for v in p]
    X.rotation = Rotation()
    X.rotation.set_rpy_deg([float(v) for v in rpy_deg])
    return X


def ball_targets(states: list[dict], params: BallParams | None = None
                 ) -> tuple[list[np.ndarray], int]:
    """Per legal ball, its samples [p_WS (3), n_W (3), speed m/s] (K, 7); the legal count.

    The speed is the paddle's along n_W that returns the ball (module docstring, step 2).
    """
    params = params or BallParams()
    out, legal = [], 0
    for state in states:
        t, X, events = simulate(state_from_record(state), 1.5, 0.02, params)
        ours = [e for e in events if e.kind == "table" and e.p_WB[1] < 0.0]
        if not ours or any(e.kind in ("net", "floor") and e.t < ours[0].t for e in events):
            continue
        legal += 1
        keep = (t > ours[0].t) & (X[:, 1] < -1.1) & (X[:, 1] > -2.1) & (X[:, 2] > 0.0)
        p, v_in = X[keep, 0:3], X[keep, 3:6]
        v_out = (_TARGET_W - p) / _FLIGHT_TIME + np.array([0.0, 0.0, 4.905 * _FLIGHT_TIME])
        n = v_out - v_in
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        v_in_n, v_out_n = np.sum(v_in * n, axis=1), np.sum(v_out * n, axis=1)
        e = np.clip(params.paddle_restitution
                    - params.paddle_restitution_slope * np.abs(v_in_n), 0.0, 1.0)
        speed = np.abs(v_out_n + e * v_in_n) / (1.0 + e)
        out.append(np.hstack([p, n, speed[:, None]]))
    return out, legal


def _samples(spec: RobotSpec, n_samples: int, seed: int) -> dict[str, tuple]:
    """The reach map per mount (module docstring).

    Of the samples within the torque limits: p_BP (K, 3), the forehand normal n_B (K, 3), and
    the fastest blade speed along it within ``QD_FACTOR`` times the velocity limits (K,) [m/s].
    """
    probe = dataclasses.replace(spec, X_WB=_transform(np.zeros(3), [0.0, 0.0, 0.0]),
                                X_FH=_transform(np.zeros(3), [0.0, 0.0, 0.0]), base="fixed")
    builder = DiagramBuilder()
    scene = add_arm_and_table(builder, time_step=0.0, robot=probe)
    plant = scene.plant
    context = plant.CreateDefaultContext()
    limits = joint_limits(plant, scene.robot)
    arm = scene.layout.arm
    F = plant.GetFrameByName(spec.paddle_frame, scene.arm)
    X_HP = plant.CalcRelativeTransform(context, F, scene.paddle.body_frame())  # (X_FH = I)
    q_all = joint_samples(limits, n_samples, seed)
    X_BF, J_F, ok = [], [], []
    base = plant.world_frame()
    q = plant.GetPositions(context)
    for qk in q_all:
        q[arm] = qk
        plant.SetPositions(context, q)
        tau_g = plant.CalcGravityGeneralizedForces(context)[arm]
        ok.append(np.all(np.abs(tau_g) <= limits.effort))
        X_BF.append(plant.CalcRelativeTransform(context, base, F).GetAsMatrix4())
        J_F.append(plant.CalcJacobianSpatialVelocity(
            context, JacobianWrtVariable.kV, F, np.zeros(3), base, base)[:, arm])
    X_BF, J_F, ok = np.array(X_BF), np.array(J_F), np.array(ok)
    out = {}
    for name, rpy in MOUNTS.items():
        X_FP = (RigidTransform(RollPitchYaw(np.deg2rad(rpy)), np.zeros(3)) @ X_HP).GetAsMatrix4()
        X_BP = X_BF @ X_FP
        p, n = X_BP[:, 0:3, 3], X_BP[:, 0:3, 2]
        r = p - X_BF[:, 0:3, 3]  # from F's origin to the blade centre, in B
        J_v = J_F[:, 3:6] + np.cross(J_F[:, 0:3].transpose(0, 2, 1), r[:, None, :]
                                     ).transpose(0, 2, 1)
        qd_per_speed = np.abs(np.einsum("kij,kj->ki", np.linalg.pinv(J_v[ok]), n[ok]))
        fastest = np.min(QD_FACTOR * limits.velocity / np.maximum(qd_per_speed, 1e-12), axis=1)
        out[name] = (p[ok], n[ok], fastest)
        _LOG.info("placement reach map, mount %s: %d of %d samples within the torque limits",
                  name, int(ok.sum()), n_samples)
    return out


def _rotation(yaw_deg: float) -> np.ndarray:
    return RotationMatrix.MakeZRotation(np.deg2rad(yaw_deg)).matrix()


class _Scorer:
    """Covered balls of a base pose and mount (module docstring, step 3)."""

    def __init__(self, maps: dict[str, tuple], targets: list[np.ndarray]):
        self._w = _RADIUS / (2.0 * np.sin(np.deg2rad(_ANGLE_DEG) / 2.0))
        self._maps = maps
        self._trees: dict[tuple[str, int], cKDTree | None] = {}
        self._points = np.vstack(targets) if targets else np.zeros((0, 7))
        self._ball = np.concatenate([np.full(len(t), i) for i, t in enumerate(targets)]
                                    ) if targets else np.zeros(0, dtype=int)
        # each ball sample's speed class: the first at or above its need (past the last: none)
        self._class = np.searchsorted(np.asarray(_SPEED_CLASSES), self._points[:, 6])
        self._n_balls = len(targets)

    def _tree(self, mount: str, k: int) -> cKDTree | None:
        """The k-d tree of the blade centres and (weighted) face normals in B, both faces.

        Only the samples whose fastest speed is at least ``_SPEED_CLASSES[k]`` are in it.
        """
        key = (mount, k)
        if key not in self._trees:
            p, n, fastest = self._maps[mount]
            fast = fastest >= _SPEED_CLASSES[k]
            rows = np.vstack([np.hstack([p[fast], self._w * sign * n[fast]])
                              for sign in (1.0, -1.0)])
            self._trees[key] = cKDTree(rows) if len(rows) else None
        return self._trees[key]

    def __call__(self, mount: str, p_WB: np.ndarray, yaw_deg: float) -> np.ndarray:
        """Per base position p_WB (P, 3): [balls covered, samples covered], (P, 2) int."""
        P = len(p_WB)
        if mount not in self._maps or not self._n_balls:
            return np.zeros((P, 2), dtype=int)
        R = _rotation(yaw_deg)
        hit = np.zeros((P, len(self._points)), dtype=bool)
        for k in range(len(_SPEED_CLASSES)):
            cols = np.nonzero(self._class == k)[0]
            tree = self._tree(mount, k) if len(cols) else None
            if tree is None:
                continue
            s_B = (self._points[None, cols, 0:3] - p_WB[:, None, :]) @ R  # (P, C, 3)
            n_B = np.broadcast_to(self._w * self._points[cols, 3:6] @ R, s_B.shape)
            d, _ = tree.query(np.concatenate([s_B, n_B], axis=2).reshape(-1, 6), k=1,
                              distance_upper_bound=_RADIUS)
            hit[:, cols] = np.isfinite(d).reshape(P, -1)
        balls = np.zeros((P, self._n_balls), dtype=bool)
        rows, cols = np.nonzero(hit)
        balls[rows, self._ball[cols]] = True
        return np.stack([balls.sum(axis=1), hit.sum(axis=1)], axis=1)


def _search(score: _Scorer, grid: dict[str, np.ndarray], mounts=tuple(MOUNTS), keep: int = 1
            ) -> list[tuple[tuple, tuple[int, int]]]:
    """The ``keep`` best (mount, p_WB, yaw) over a grid, by covered balls then covered samples.

    Best first, each with its (balls, samples). Base positions less than 0.1 m behind the
    table's end are left out.
    """
    X, Y, Z = np.meshgrid(grid["x"], grid["y"], grid["z"], indexing="ij")
    p = np.stack([X.ravel(), Y.ravel(), Z.ravel()], axis=1)
    p = p[p[:, 1] <= _TABLE_END_Y - 0.1]
    found = []
    for mount in mounts:
        for yaw in grid["yaw"]:
            scores = score(mount, p, float(yaw))
            for k in np.lexsort((-scores[:, 1], -scores[:, 0]))[:keep]:  # most balls, samples
                found.append(((mount, p[k], float(yaw)), tuple(int(v) for v in scores[k])))
    found.sort(key=lambda item: item[1], reverse=True)  # (stable: the grid's order on ties)
    return found[:keep]


def place_robot(spec: RobotSpec, states: list[dict], params: BallParams | None = None,
                seed: int = 0, n_samples: int = 20000,
                accept: Callable[[RobotSpec], str | None] | None = None,
                tries: int = 8) -> Placement:
    """Search the base pose and paddle mount that cover the most balls (module docstring).

    Args:
        spec: The robot section (its model, frames and joints; X_WB and X_FH are searched).
        states: Ball states (rally-file records, frame W).
        params: The ball's physics (defaults if None).
        seed: Seed of the reach map's joint samples.
        n_samples: Joint samples of the reach map.
        accept: A check of a placed section beyond the proxy (e.g. that the designed strokes
            are feasible there): None to accept it, else the reason it is refused. The
            fine grid's placements are checked best first.
        tries: Placements checked at most.

    Returns:
        The best placement found (base fixed) that ``accept`` accepts.

    Raises:
        ModelError: None of the ``tries`` best placements is accepted (the last reason).

    """
    maps = _samples(spec, n_samples, seed)
    targets, legal = ball_targets(states, params)
    score = _Scorer(maps, targets)
    (((coarse_mount, p, yaw), _),) = _search(score, _GRID)
    fine = dict(x=p[0] + np.arange(-0.1, 0.11, 0.05), y=p[1] + np.arange(-0.1, 0.11, 0.05),
                z=p[2] + np.arange(-0.08, 0.09, 0.04), yaw=yaw + np.arange(-20.0, 21.0, 10.0))
    reason = ""
    for (mount, p, yaw), (covered, _) in _search(score, fine, (coarse_mount,), keep=tries):
        placed = dataclasses.replace(spec, X_WB=_transform(np.round(p, 3),
                                                           [0.0, 0.0, yaw % 360.0]),
                                     X_FH=_transform(np.zeros(3), MOUNTS[mount]), base="fixed")
        reason = None if accept is None else accept(placed)
        if reason is None:
            _LOG.info("placement: %d of %d legal balls covered (mount %s)", covered, legal,
                      mount)
            return Placement(placed, covered, legal, len(states), MOUNTS[mount])
        _LOG.info("placement at %s, yaw %.0f deg (%d balls covered) refused: %s",
                  np.round(p, 3).tolist(), yaw % 360.0, covered, reason)
    raise ModelError(f"pingpong place: none of the {tries} placements covering the most balls "
                     f"is accepted; the last: {reason}")
