"""`describe_robot`: the description of any seven-DoF arm, derived from its model and cached.

For the project's humanoid the description is `humanoid()`. For another arm:

1. The model is loaded (`add_robot` names a missing file, too few revolute joints, an unknown
   frame or joint) and its placement checked: at its first feasible posture no part of the
   robot may be inside the table.
2. An IK sweep (`sweep_workspace`) over a grid in front of the robot gives the striking box.
3. The comfortable points: the forehand point at 60 % and the backhand point at 35 % of the
   box's width (x of W, from its left end), at mid depth and 60 % of its height, each moved to
   the nearest grid point its face reaches; the ready pose 0.1 m behind their midpoint. Its
   normal is the one of a few candidates (the humanoid's, face up and to the left, first)
   from which most designed strokes (`pingpong.robot.feasible_stroke`, the demonstrations'
   design; 4 seeded draws per style) are feasible; where none is feasible as designed, the
   strokes slowed to the arm's velocity limits (`pingpong.robot.stroke_time_scale`) are
   tried. The posture is its IK solution.

The result is stored as JSON in the cache folder (``$PINGPONG_CACHE_DIR``, else
``~/.cache/pingpong``), keyed by a hash of the model file and the robot section.
"""

from __future__ import annotations

import hashlib
import json
import logging
from pathlib import Path

import numpy as np
from pydrake.systems.framework import DiagramBuilder

from pingpong._validation import renamed
from pingpong.exceptions import ModelError, UnreachablePoseError

from ._advice import placement_advice
from ._assembly import resolve_model
from ._description import RobotDescription, StrikingWorkspace, humanoid
from ._import import cache_dir
from ._kinematics import ArmKinematics
from ._lean import lean_geometry
from ._model import READY_N_FOREHAND_W, Face, add_arm_and_table, make_parser
from ._spec import RobotSpec
from ._strokes import feasible_stroke, stroke_design
from ._sweep import SWEEP_NORMAL_W, sweep_workspace

__all__ = ["cache_dir", "check_placement", "describe_robot"]

_LOG = logging.getLogger(__name__)
_VERSION = 4  # bump when the derivation changes (invalidates the cache)
_GRID_X = np.round(np.arange(-0.9, 1.31, 0.1), 3)
_GRID_Y = np.array([-1.75, -1.65, -1.55, -1.45, -1.35])
_GRID_Z = np.round(np.arange(0.05, 0.71, 0.075), 3)
_READY_NORMALS = (READY_N_FOREHAND_W, np.array([-0.3, 0.9, 0.3]), np.array([0.0, 0.6, 0.8]),
                  np.array([0.5, 0.5, 0.7]), np.array([0.0, 0.0, 1.0]))
_TRIAL_STROKES = 4  # designed strokes per style tried for each candidate ready normal


def _key(spec: RobotSpec, model_file: Path) -> str:
    h = hashlib.sha256(model_file.read_bytes())
    X_WB = spec.X_WB.GetDeterministicValue().GetAsMatrix34()
    X_FH = spec.X_FH.GetDeterministicValue().GetAsMatrix34()
    fields = [_VERSION, spec.base_frame, spec.arm_joints, spec.paddle_frame,
              np.round(X_WB, 9).tolist(), np.round(X_FH, 9).tolist(), stroke_design()]
    if spec.velocity_limits:  # (a section without them keeps its key)
        fields.append(sorted(spec.velocity_limits.items()))
    h.update(json.dumps(fields).encode())
    return h.hexdigest()[:20]


def check_placement(spec: RobotSpec, q: np.ndarray | None = None) -> None:
    """Raise ModelError naming ``robot.X_WB`` if the robot at ``q`` is inside the table.

    Args:
        spec: The robot section.
        q: Arm joint angles, shape (7,) [rad]; the model's default (zero) posture if None.

    """
    builder = DiagramBuilder()
    scene = add_arm_and_table(builder, time_step=0.0, robot=spec, stepping=False)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant = scene.plant
    plant_context = plant.GetMyMutableContextFromRoot(context)
    if q is not None:
        plant.SetPositions(plant_context, np.asarray(q, dtype=float))
    inspector = scene.scene_graph.model_inspector()
    table = set(plant.GetBodyIndices(scene.table))
    query = scene.scene_graph.get_query_output_port().Eval(
        scene.scene_graph.GetMyContextFromRoot(context))
    for pair in query.ComputeSignedDistancePairwiseClosestPoints(0.0):
        bodies = [plant.GetBodyFromFrameId(inspector.GetFrameId(g)) for g in (pair.id_A,
                                                                              pair.id_B)]
        inside = [b for b in bodies if b.index() not in table]
        if pair.distance < 0.0 and len(inside) == 1:
            p = spec.X_WB.GetDeterministicValue().translation()
            raise ModelError(f"robot.X_WB: puts the robot inside the table (its body "
                             f"{inside[0].name()!r} is {-pair.distance * 100:.1f} cm deep), "
                             f"got translation {np.round(p, 3).tolist()} m")


def _nearest_reached(sweep, face: Face, p: np.ndarray, kin: ArmKinematics) -> np.ndarray:
    """The grid point nearest ``p`` that ``face`` reaches."""
    ok = np.argwhere(sweep.reached[face])
    if ok.size == 0:
        raise ModelError(f"robot: the arm reaches no striking point with its {face.value} face "
                         f"in front of it (IK sweep): "
                         f"{placement_advice(kin, p, SWEEP_NORMAL_W, face)}")
    pts = np.stack([sweep.x[ok[:, 0]], sweep.y[ok[:, 1]], sweep.z[ok[:, 2]]], axis=1)
    return pts[int(np.argmin(np.linalg.norm(pts - p, axis=1)))]


def _stroke_successes(kin: ArmKinematics, ready: np.ndarray, n: np.ndarray,
                      comfort: dict[Face, np.ndarray], workspace: StrikingWorkspace,
                      time_scale: float | None) -> tuple[int, np.ndarray | None]:
    """Designed strokes of each style that are feasible from a ready pose (the fewer of the two).

    The strokes are slowed by ``time_scale`` (None: `pingpong.robot.stroke_time_scale`).

    Sets ``kin.posture``: zero to solve the ready pose, then the ready posture for the strokes.
    """
    kin.posture = np.zeros(7)
    try:
        q = kin.solve_pose(ready, n, Face.FOREHAND)
    except UnreachablePoseError:
        return -1, None
    kin.posture = q
    trial = RobotDescription("trial", kin.scene.robot.spec, ready, n, q, kin.seeds, comfort,
                             workspace)
    rng = np.random.default_rng(0)
    counts = []
    for face in (Face.FOREHAND, Face.BACKHAND):
        ok = 0
        for _ in range(_TRIAL_STROKES):
            try:
                feasible_stroke(kin, face.value, face, q, rng, trial, max_draws=1,
                                advise=False, time_scale=time_scale)
                ok += 1
            except UnreachablePoseError:
                pass
        counts.append(ok)
    return min(counts), q


def _derive(spec: RobotSpec) -> dict:
    """The derived geometry (module docstring), as plain data."""
    kin = ArmKinematics(robot=spec, posture=np.zeros(7))  # one IK scene for every step
    lo_hi = kin.limits
    seeds = (0.5 * (lo_hi.lower + lo_hi.upper), np.clip(np.full(7, 0.5), lo_hi.lower,
                                                         lo_hi.upper))
    kin.posture, kin.seeds = np.clip(np.zeros(7), lo_hi.lower, lo_hi.upper), seeds
    sweep = sweep_workspace(kin, _GRID_X, _GRID_Y, _GRID_Z)
    try:
        (x0, x1), (y0, y1), (z0, z1) = sweep.box()
    except UnreachablePoseError as err:
        centre = np.array([np.median(_GRID_X), np.median(_GRID_Y), np.median(_GRID_Z)])
        raise ModelError("robot: the arm reaches no striking point in front of the table (IK "
                         f"sweep): {placement_advice(kin, centre, SWEEP_NORMAL_W, Face.FOREHAND)}"
                         ) from err
    y_mid = 0.5 * (y0 + y1)
    comfort = {face: _nearest_reached(sweep, face, np.array([x0 + f * (x1 - x0), y_mid,
                                                             z0 + 0.6 * (z1 - z0)]), kin)
               for face, f in ((Face.FOREHAND, 0.6), (Face.BACKHAND, 0.35))}
    ready = 0.5 * (comfort[Face.FOREHAND] + comfort[Face.BACKHAND]) - np.array([0.0, 0.1, 0.0])
    box = StrikingWorkspace(y_mid, (x0, x1), (z0, z1), (y0, y1))
    best: tuple[int, np.ndarray | None, np.ndarray | None] = (-1, None, None)
    # The design's own timing first; slowed to the arm's limits where none of it is feasible.
    for time_scale in (1.0, None):
        for n in _READY_NORMALS:
            n = n / np.linalg.norm(n)
            ok, q = _stroke_successes(kin, ready, n, comfort, box, time_scale)
            _LOG.info("ready normal %s: %d of %d designed strokes of each style feasible "
                      "(%s)", np.round(n, 2).tolist(), ok, _TRIAL_STROKES,
                      "slowed to the arm's limits" if time_scale is None else "as designed")
            if ok > best[0]:
                best = (ok, n, q)
        if best[0] > 0:
            break
    _, n, posture = best
    if n is None:
        raise ModelError("robot: no ready pose: the arm reaches none of the ready normals at "
                         f"{np.round(ready, 3).tolist()} m (its comfortable points' midpoint)")
    plane = float(sweep.y[np.argmin(np.abs(sweep.y - y_mid))])
    return {"workspace": {"y_W": plane, "x_W": [x0, x1], "z_W": [z0, z1], "y_range": [y0, y1]},
            "comfort": {f.value: p.tolist() for f, p in comfort.items()},
            "ready_p_WP": ready.tolist(), "ready_n_forehand_W": n.tolist(),
            "posture": posture.tolist(), "seeds": [s.tolist() for s in seeds]}


def describe_robot(spec: RobotSpec | None = None, *, use_cache: bool = True
                   ) -> RobotDescription:
    """The description of a robot section (see the module docstring).

    Args:
        spec: The robot section (None: the humanoid).
        use_cache: Read and write the cache folder.

    Returns:
        The description.

    Raises:
        ModelError: A bad model or placement; the message names the ``robot.<field>``.

    """
    spec = spec or RobotSpec()
    try:
        spec.validate()
    except ValueError as err:
        raise ModelError(renamed(err, RobotSpec, "robot")) from err
    lean_geometry(spec)  # (a bad lean section fails here, before any ball)
    if spec.is_humanoid():
        return humanoid(spec)
    model_file = resolve_model(_package_parser(), spec)
    key = _key(spec, model_file)
    path = cache_dir() / "robots" / f"{key}.json"
    if use_cache and path.is_file():
        data = json.loads(path.read_text())
    else:
        check_placement(spec)
        _LOG.info("deriving the description of %s (IK sweep, ~1 min; cached in %s)",
                  spec.model, path)
        data = _derive(spec)
        check_placement(spec, np.array(data["posture"]))
        if use_cache:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps(data, indent=1))
    w = data["workspace"]
    return RobotDescription(
        name=Path(spec.model).stem, spec=spec,
        ready_p_WP=np.array(data["ready_p_WP"]),
        ready_n_forehand_W=np.array(data["ready_n_forehand_W"]),
        posture=np.array(data["posture"]), seeds=tuple(np.array(s) for s in data["seeds"]),
        comfort={Face(k): np.array(v) for k, v in data["comfort"].items()},
        workspace=StrikingWorkspace(w["y_W"], tuple(w["x_W"]), tuple(w["z_W"]),
                                    tuple(w["y_range"])), key=key)


def _package_parser():
    """A parser that knows the ``pingpong_models`` package (to resolve ``package://`` URLs)."""
    from pydrake.multibody.plant import MultibodyPlant

    return make_parser(MultibodyPlant(0.0))
