"""The compiled striking-point choice gives the same bits as the Python loop it replaced.

The reference below is the Python implementation of `choose_strike_point` (and of the
footwork's reach interval and gentlest move) as it was before the kernels; every field of the
choice (floats compared bit for bit), and the reason when nothing is reachable, must agree on
seeded random balls, bases, previous choices, faces and robots (fixed and stepping).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from pingpong.ball import DEFAULT_SUBSET, BallParams, load_ball_states, state_from_record
from pingpong.perception import PredictorParams, cross_plane
from pingpong.robot import Face, RobotDescription, RobotSpec, SteppingParams, humanoid
from pingpong.strike import (
    StrikePoint,
    axis_motion,
    candidate_planes,
    choose_strike_point,
    gentlest_motion,
    reach_interval,
    reachable_box,
)
from pingpong.strike._choice_kernel import stance_kernel, stepping_limits
from pingpong.strike._footwork import move_duration

FACES = ((Face.FOREHAND,), (Face.BACKHAND,), (Face.FOREHAND, Face.BACKHAND),
         (Face.BACKHAND, Face.FOREHAND))


# --- the reference: the Python implementation before the kernels -------------------------------

def ref_reach_interval(x0: float, v0: float, T: float, v_max: float, a_max: float,
                       lo: float, hi: float) -> tuple[float, float]:
    stop = float(np.clip(x0 + v0 * abs(v0) / (2.0 * a_max), lo, hi))
    out = []
    for end in (lo, hi):
        if axis_motion(0.0, x0, v0, end, v_max, a_max).duration <= T:
            out.append(end)
            continue
        near, far = stop, end
        for _ in range(30):
            mid = 0.5 * (near + far)
            if axis_motion(0.0, x0, v0, mid, v_max, a_max).duration <= T:
                near = mid
            else:
                far = mid
        out.append(near)
    return out[0], out[1]


def ref_limits(step: SteppingParams) -> tuple[tuple[float, float, float, float], ...]:
    return ((step.v_max_x, step.a_max_x, *step.x_range),
            (step.v_max_y, step.a_max_y, *step.y_range))


def ref_reachable_box(step: SteppingParams, base: np.ndarray, T: float) -> np.ndarray:
    T = max(T, 0.0)
    return np.array([ref_reach_interval(base[k], base[2 + k], T, *lim)
                     for k, lim in enumerate(ref_limits(step))])


def ref_gentlest_motion(t0: float, x0: float, v0: float, x1: float, v_max: float,
                        a_max: float, T: float):
    fast = axis_motion(t0, x0, v0, x1, v_max, a_max)
    if fast.duration >= T or fast.duration == 0.0:
        return fast
    lo, hi = 0.0, a_max
    for _ in range(20):
        mid = 0.5 * (lo + hi)
        if mid > 0.0 and move_duration(x0, v0, x1, v_max, mid) <= T:
            hi = mid
        else:
            lo = mid
    return axis_motion(t0, x0, v0, x1, v_max, hi)


def ref_reach_bound(x0: float, v0: float, T: float, v_max: float, a_max: float, stop: float,
                    end: float) -> float:
    if move_duration(x0, v0, end, v_max, a_max) <= T:
        return end
    near, far = stop, end
    for _ in range(30):
        mid = 0.5 * (near + far)
        if move_duration(x0, v0, mid, v_max, a_max) <= T:
            near = mid
        else:
            far = mid
    return near


def ref_stance(step: SteppingParams, base: np.ndarray, T: float, desired: np.ndarray,
               box: list[np.ndarray]) -> np.ndarray:
    T = max(T, 0.0)
    stance = np.array(desired, dtype=float)
    for k, (v_max, a_max, lo, hi) in enumerate(ref_limits(step)):
        d, x0, v0 = float(desired[k]), float(base[k]), float(base[2 + k])
        stop = x0 + v0 * abs(v0) / (2.0 * a_max)
        if not lo <= stop <= hi:
            if not box:
                box.append(ref_reachable_box(step, base, T))
            stance[k] = np.clip(d, box[0][k, 0], box[0][k, 1])
        elif lo <= d <= hi and move_duration(x0, v0, d, v_max, a_max) <= T:
            continue
        elif d <= stop:
            stance[k] = max(d, ref_reach_bound(x0, v0, T, v_max, a_max, stop, lo))
        else:
            stance[k] = min(d, ref_reach_bound(x0, v0, T, v_max, a_max, stop, hi))
    return stance


def ref_reason(r: np.ndarray, robot: RobotDescription) -> str:
    ws = robot.workspace
    lo = np.array([ws.x_W[0], ws.y_range[0], ws.z_W[0]])
    hi = np.array([ws.x_W[1], ws.y_range[1], ws.z_W[1]])
    out = np.maximum(lo - r, r - hi)
    k = int(np.argmax(out))
    if k == 2:
        return "high" if r[2] > hi[2] else "low"
    return ("wide", "deep")[k]


def ref_choose(x: np.ndarray, t_now: float, bounced_near: bool, robot: RobotDescription,
               faces: tuple[Face, ...], base: np.ndarray, ball_params: BallParams,
               predictor: PredictorParams, min_time: float, t_base_free: float = -np.inf,
               previous: StrikePoint | None = None, hysteresis: float = 0.02
               ) -> StrikePoint | str:
    ys = candidate_planes(robot, predictor.flight_dy)
    X0 = np.repeat(np.asarray(x, dtype=float)[None, :9], ys.size, axis=0)
    cross = cross_plane(X0, ys, ball_params, predictor.horizon, predictor.step,
                        require_bounce=False)
    need = 0 if bounced_near else 1
    step = robot.stepping
    found: list[StrikePoint] = []
    worst_reason = "no_bounce" if np.any(cross.valid) else "no_crossing"
    nearest = -np.inf
    for k in range(ys.size):
        if not cross.valid[k] or cross.n_bounces[k] < need:
            continue
        if cross.n_bounces[k] > need:
            worst_reason = "double_bounce" if nearest == -np.inf else worst_reason
            continue
        t_k = t_now + float(cross.t[k])
        p_k = cross.X[k, 0:3]
        if t_k - t_now < min_time:
            worst_reason, nearest = "late", max(nearest, -1.0)
            continue
        T_k = 0.0 if step is None else t_k - step.settle_time - max(t_now, t_base_free)
        box: list[np.ndarray] = []
        for face in faces:
            c = robot.comfort[face]
            stance = np.zeros(2)
            if step is not None:
                stance = ref_stance(step, base, T_k, p_k[:2] - c[:2], box)
            r = p_k - np.array([stance[0], stance[1], 0.0])
            margin = float(robot.workspace.margin(r))
            if margin < 0.0:
                if margin > nearest:
                    worst_reason, nearest = ref_reason(r, robot), margin
                continue
            score = min(margin, 0.1) - 0.5 * float(np.linalg.norm(r - c))
            found.append(StrikePoint(float(ys[k]), t_k, p_k.copy(), face, stance, margin, score))
    if not found:
        return worst_reason
    best = max(found, key=lambda c: c.score)
    if previous is not None:
        same = [c for c in found if abs(c.y - previous.y) < 1e-9 and c.face is previous.face]
        if same and best.score < same[0].score + hysteresis:
            return same[0]
    return best


# --- helpers -------------------------------------------------------------------------------------

def _bits(v: object) -> bytes:
    return np.asarray(v, dtype=float).tobytes()


def assert_same_choice(new: StrikePoint | str, ref: StrikePoint | str) -> None:
    """Equal reasons, or equal points: every float bit for bit, the same types and face."""
    if isinstance(ref, str) or isinstance(new, str):
        assert new == ref
        return
    for name in ("y", "t", "margin", "score"):
        a, b = getattr(new, name), getattr(ref, name)
        assert type(a) is type(b) and _bits(a) == _bits(b), (name, a, b)
    assert new.face is ref.face
    for name in ("p_WS", "stance"):
        a, b = getattr(new, name), getattr(ref, name)
        assert a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes(), name


def _random_base(rng: np.random.Generator) -> np.ndarray:
    """A base reference; a quarter near a range's end moving out (the braking point outside)."""
    if rng.uniform() < 0.25:
        sign = rng.choice([-1.0, 1.0], 2)
        return np.concatenate([sign * [0.95, 0.28], sign * rng.uniform(0.5, 2.0, 2) * [1.0, 0.8]])
    return np.concatenate([rng.uniform(-0.9, 0.9, 2) * [1.0, 0.3],
                           rng.uniform(-2.0, 2.0, 2) * [1.0, 0.5]])


def _random_ball(rng: np.random.Generator, rally: list[np.ndarray]) -> np.ndarray:
    """A ball toward the robot: a rally ball perturbed, or drawn from the opponent's side."""
    if rng.uniform() < 0.6:
        x = rally[int(rng.integers(len(rally)))].copy()
        x[0:6] += rng.normal(0.0, [0.05, 0.05, 0.03, 0.3, 0.3, 0.3])
        return x
    p = rng.uniform([-0.7, -0.4, 0.05], [0.7, 1.5, 0.5])
    v = rng.uniform([-2.0, -8.0, -1.5], [2.0, -2.5, 2.5])
    return np.concatenate([p, v, rng.normal(0.0, 40.0, 3)])


def _random_previous(rng: np.random.Generator, ys: np.ndarray, args: tuple, t_free: float
                     ) -> StrikePoint | None:
    """None, the choice for a nearby state, or a random plane and face."""
    u = rng.uniform()
    if u < 0.4:
        x = args[0] + rng.normal(0.0, 0.02, 9)
        previous = ref_choose(x, *args[1:], t_base_free=t_free)
        return None if isinstance(previous, str) else previous
    if u < 0.7:
        face = (Face.FOREHAND, Face.BACKHAND)[int(rng.integers(2))]
        return StrikePoint(float(ys[int(rng.integers(ys.size))]), 0.0, np.zeros(3), face,
                           np.zeros(2), 0.0, 0.0)
    return None


@pytest.fixture(scope="module")
def rally_balls() -> list[np.ndarray]:
    return [state_from_record(r) for r in load_ball_states(DEFAULT_SUBSET)[:200]
            if r["vel_y"] < -2.0]


# --- the properties ------------------------------------------------------------------------------

@pytest.mark.parametrize("base", ["fixed", "stepping"])
def test_the_choice_is_the_python_loops_bit_for_bit(base: str,
                                                    rally_balls: list[np.ndarray]) -> None:
    """On seeded random balls, bases, times, faces and previous choices every field of the
    choice (or the reason) equals the reference's; the cases reach every branch."""
    robot = humanoid(RobotSpec(base=base))
    rng = np.random.default_rng(2024 if base == "fixed" else 2025)
    bp, pp = BallParams(), PredictorParams(strike_point="flight")
    ys = candidate_planes(robot, pp.flight_dy)
    outcomes: dict[str, int] = {}
    kept = switched = 0
    for _ in range(600):
        x = _random_ball(rng, rally_balls)
        faces = FACES[int(rng.integers(len(FACES)))]
        t_now = float(rng.uniform(0.0, 2.0))
        t_free = -np.inf if rng.uniform() < 0.2 else t_now + float(rng.uniform(-0.1, 0.3))
        args = (x, t_now, bool(rng.uniform() < 0.2), robot, faces, _random_base(rng), bp, pp,
                float(rng.uniform(0.05, 0.45)))
        previous = _random_previous(rng, ys, args, t_free)
        kw = {"t_base_free": t_free, "previous": previous,
              "hysteresis": float(rng.choice([0.0, 0.02, 0.1]))}
        ref = ref_choose(*args, **kw)
        assert_same_choice(choose_strike_point(*args, **kw), ref)
        key = ref if isinstance(ref, str) else "point"
        outcomes[key] = outcomes.get(key, 0) + 1
        if previous is not None and not isinstance(ref, str):
            same = abs(ref.y - previous.y) < 1e-9 and ref.face is previous.face
            kept, switched = kept + same, switched + (not same)
    assert outcomes.get("point", 0) > 150 and kept > 20 and switched > 20
    assert {"late", "no_crossing"} <= outcomes.keys() and len(outcomes) >= 5, outcomes


def test_the_stance_is_the_python_clip_bit_for_bit() -> None:
    """The compiled stance equals the reference's, also where the braking point lies outside
    an axis's range (the whole reach interval) and with no time left."""
    step = SteppingParams()
    rng = np.random.default_rng(7)
    for _ in range(3000):
        base = _random_base(rng)
        desired = rng.uniform(-1.3, 1.3, 2) * [1.0, 0.45]
        T = float(rng.choice([0.0, -0.05, rng.uniform(0.0, 0.9)]))
        stance = np.array(stance_kernel(stepping_limits(step), base, T, desired[0], desired[1]))
        assert stance.tobytes() == ref_stance(step, base, T, desired, []).tobytes()


def test_reach_interval_and_the_gentlest_move_are_the_python_ones_bit_for_bit() -> None:
    """`reach_interval` (so `reachable_box`) and `gentlest_motion` equal the reference's."""
    step = SteppingParams()
    rng = np.random.default_rng(3)
    for _ in range(1000):
        x0, v0, x1 = rng.uniform(-1.0, 1.0), rng.uniform(-2.5, 2.5), rng.uniform(-1.0, 1.0)
        T = float(rng.uniform(-0.1, 1.2))
        got = reach_interval(x0, v0, T, 2.0, 10.0, -1.0, 1.0)
        want = ref_reach_interval(x0, v0, T, 2.0, 10.0, -1.0, 1.0)
        assert _bits(got) == _bits(want)
        base = _random_base(rng)
        assert reachable_box(step, base, T).tobytes() == ref_reachable_box(step, base, T).tobytes()
        move, ref = (f(0.1, x0, v0, x1, 2.0, 10.0, T)
                     for f in (gentlest_motion, ref_gentlest_motion))
        assert (move.t0, move.x0, move.v0) == (ref.t0, ref.x0, ref.v0)
        assert _bits(move.durations) == _bits(ref.durations)
        assert _bits(move.accelerations) == _bits(ref.accelerations)
        assert not math.isnan(move.duration)


@pytest.mark.parametrize("base", ["fixed", "stepping"])
def test_ties_go_to_the_first_candidate_as_in_the_python_loop(
        base: str, rally_balls: list[np.ndarray]) -> None:
    """With both faces at one comfortable point every face scores the same: the first face
    listed wins (Python's ``max``), and a repeated face keeps its first point."""
    robot = humanoid(RobotSpec(base=base))
    c = robot.comfort[Face.FOREHAND]
    twin = dataclasses.replace(robot, comfort={Face.FOREHAND: c, Face.BACKHAND: c.copy()})
    bp, pp = BallParams(), PredictorParams(strike_point="flight")
    n_points = 0
    for x in rally_balls[:40]:
        for faces in ((Face.FOREHAND, Face.BACKHAND), (Face.BACKHAND, Face.FOREHAND),
                      (Face.FOREHAND, Face.FOREHAND)):
            args = (x, 0.0, False, twin, faces, np.zeros(4), bp, pp, 0.12)
            ref = ref_choose(*args, t_base_free=0.1)
            assert_same_choice(choose_strike_point(*args, t_base_free=0.1), ref)
            if not isinstance(ref, str):
                n_points += 1
                assert ref.face is faces[0]
                kw = {"t_base_free": 0.1, "previous": ref, "hysteresis": 0.0}
                assert_same_choice(choose_strike_point(*args, **kw), ref_choose(*args, **kw))
    assert n_points > 30
