"""What to change when a robot cannot make a stroke: which field, which way, and by how much.

`placement_advice` samples the arm's joint space (seeded) and compares the blade centres and
face normals it reaches with the stroke's striking point and normal: the point out of reach
(too far, too low, too high: the nearest blade centre and the shortfall along each axis of W),
or the face turned away from the stroke's normal (the best angle the arm gives near the point).
The first is ``robot.X_WB``'s translation; the second ``robot.X_FH`` (the paddle mount) or the
base's yaw. Either way ``pingpong place SCENARIO.yaml`` searches a placement.
"""

from __future__ import annotations

import numpy as np

from pingpong.exceptions import UnreachablePoseError

from ._kinematics import ArmKinematics
from ._model import Face, JointLimits, face_normal_sign

__all__ = ["UnreachableStrokeError", "joint_samples", "placement_advice"]

_SAMPLES = 20000  # joint samples of the reach estimate
_NEAR = 0.10  # m, a blade centre this close to the striking point reaches it
_FACING_DEG = 45.0  # deg, a face normal further than this from the stroke's is turned away
_PLACE = "run `pingpong place SCENARIO.yaml` to search a placement"


def joint_samples(limits: JointLimits, n: int, seed: int) -> np.ndarray:
    """``n`` seeded joint configurations uniform within the limits (+-pi at most), (n, 7)."""
    lo, hi = np.maximum(limits.lower, -np.pi), np.minimum(limits.upper, np.pi)
    return lo + np.random.default_rng(seed).random((n, 7)) * (hi - lo)


def placement_advice(kin: ArmKinematics, p_WS: np.ndarray, n_W: np.ndarray, face: Face,
                     seed: int = 0) -> str:
    """Which field to change so that the arm reaches ``p_WS`` with ``face`` along ``n_W``.

    Args:
        kin: The arm's kinematics (its robot section's placement and mount).
        p_WS: The striking point (blade centre), shape (3,) [m], W.
        n_W: The face's normal there, unit, shape (3,), W.
        face: The face.
        seed: Seed of the joint samples.

    Returns:
        One sentence naming ``robot.X_WB`` or ``robot.X_FH``, the direction and the distance.

    """
    X = [kin.forward_kinematics(qk) for qk in joint_samples(kin.limits, _SAMPLES, seed)]
    p = np.array([x.translation() for x in X])
    n = face_normal_sign(face) * np.array([x.rotation().matrix()[:, 2] for x in X])
    gap = np.asarray(p_WS, dtype=float) - p
    dist = np.linalg.norm(gap, axis=1)
    k = int(np.argmin(dist))
    if dist[k] > _NEAR:
        g = gap[k]
        horizontal = float(np.hypot(g[0], g[1]))
        if abs(g[2]) > horizontal:
            way = "too low" if g[2] > 0.0 else "too high"
        else:
            way = "too far"
        return (f"robot.X_WB: the striking point {np.round(p_WS, 2).tolist()} m is out of "
                f"reach, {way}: the nearest blade centre is {dist[k]:.2f} m short (move the "
                f"base by about {np.round(g, 2).tolist()} m in W); {_PLACE}")
    near = dist <= _NEAR
    angle = np.degrees(np.arccos(np.clip(n[near] @ np.asarray(n_W, dtype=float), -1.0, 1.0)))
    best = float(angle.min())
    if best > _FACING_DEG:
        return (f"robot.X_FH: the {face.value} face is facing away: near the striking point "
                f"{np.round(p_WS, 2).tolist()} m its normal turns at best {best:.0f} deg from "
                f"the stroke's {np.round(n_W, 2).tolist()} (change the paddle mount robot.X_FH "
                f"or the base's yaw in robot.X_WB); {_PLACE}")
    return (f"robot.X_WB / robot.X_FH: the striking point and normal are reached (within "
            f"{_NEAR:.2f} m, {best:.0f} deg) but not the stroke's path within the joint and "
            f"velocity limits; move the base nearer the striking point or {_PLACE}")


class UnreachableStrokeError(UnreachablePoseError):
    """No designed stroke of a style is feasible; the message says what to change."""

    def __init__(self, style: str, draws: int, advice: str) -> None:
        super().__init__(0, np.inf, np.inf, f"no feasible {style} stroke in {draws} draws")
        self.args = (f"no feasible {style} stroke in {draws} draws: {advice}",)
