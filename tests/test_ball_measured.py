"""The ball physics against measurements and its reference-data conventions (docs/physics.md).

Lift saturates with the spin parameter and spin decays in flight; the table and the rubber
lose more at higher normal speed; the rubber's grip reverses spin; the defaults fly held-out
launcher flights (tests/data/pam, a set-up left out of the fit) through their bounce; a
record's ``spin_source`` is honoured and checked; DeepMind's fitted spins keep their recorded
flight; elite strokes are drawn as their figures say.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pam_helpers as ph
import pytest

from pingpong.ball import (
    DEFAULT_SUBSET,
    BallDataError,
    BallModelError,
    BallParams,
    Strokes,
    deepmind_params,
    load_ball_states,
    paddle_rebound,
    rk4_step,
    simulate,
    state_from_record,
    stroke_balls,
    table_rebound,
)

PARAMS = BallParams()


def _lift(w: float, v: float = 10.0) -> float:
    """Lift acceleration [m/s^2] of a ball at v [m/s] along -y with topspin w [rad/s] along x."""
    X = np.array([[0.0, 0.0, 1.0, 0.0, -v, 0.0, w, 0.0, 0.0]])
    no_spin = X.copy()
    no_spin[0, 6] = 0.0
    h = 1e-4
    return float((rk4_step(no_spin, h, PARAMS)[0, 5] - rk4_step(X, h, PARAMS)[0, 5]) / h)


def test_lift_saturates_with_the_spin_parameter_and_spin_decays() -> None:
    """Doubling a heavy spin adds far less than double the lift; the spin decays slowly."""
    a1, a2, a4 = _lift(150.0), _lift(300.0), _lift(600.0)
    assert 0.0 < a1 < a2 < a4
    assert a4 / a2 < 1.6 and a2 / a1 < 1.8
    c_l = a2 / (PARAMS.k_aero * 100.0)
    assert c_l == pytest.approx(PARAMS.lift_max * 0.6 / (0.6 + PARAMS.lift_half_spin), rel=1e-3)
    x0 = np.array([0.0, 1.0, 0.3, 0.0, -10.0, 1.0, 300.0, 0.0, 0.0])
    _, X, _ = simulate(x0, 0.3, 0.01, PARAMS)
    assert 0.8 * 300.0 < X[-1, 6] < 300.0


def test_restitution_falls_with_normal_speed_on_table_and_rubber() -> None:
    """e(v_n) = e0 - slope |v_n| (a faster impact loses more), within [0, 1]."""
    for surface in ("table", "paddle"):
        e = []
        for vn in (1.0, 3.0, 8.0):
            v = np.array([[0.0, 0.0, -vn]])
            n = np.array([0.0, 0.0, 1.0])
            out = (table_rebound(v, np.zeros((1, 3)), PARAMS)[0][0] if surface == "table"
                   else paddle_rebound(v[0], np.zeros(3), n, np.zeros(3), PARAMS)[0])
            e.append(out[2] / vn)
        slope = getattr(PARAMS, f"{surface}_restitution_slope")
        assert e[0] == pytest.approx(getattr(PARAMS, f"{surface}_restitution") - slope,
                                     abs=1e-9)
        assert e[0] >= e[1] - 1e-12 >= e[2] - 2e-12 and (slope == 0.0 or e[0] > e[2])


def _slip(v: np.ndarray, w: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Tangential velocity (3,) [m/s] of the contact point -r n of a ball on a still face."""
    s = v + np.cross(w, -PARAMS.radius * n)
    return s - (s @ n) * n


def test_rubber_grip_reverses_the_contact_slip_where_a_rolling_contact_stops_it() -> None:
    """A spinning ball on a still face: grip leaves the slip reversed (-grip times), rolling
    leaves none, and the grippy rubber adds the spin that reversal needs."""
    v, w, n = np.array([0.0, -3.0, -3.0]), np.array([400.0, 0.0, 0.0]), np.array([0, 0, 1.0])
    v_g, w_g = paddle_rebound(v, w, n, np.zeros(3), PARAMS)
    v_r, w_r = paddle_rebound(v, w, n, np.zeros(3),
                              BallParams(paddle_grip=0.0, paddle_friction=2.0))
    before = _slip(v, w, n)
    np.testing.assert_allclose(_slip(v_g, w_g, n), -PARAMS.paddle_grip * before, atol=1e-9)
    np.testing.assert_allclose(_slip(v_r, w_r, n), 0.0, atol=1e-9)
    assert abs(w_g[0] - w[0]) > abs(w_r[0] - w[0])


def test_the_fitted_lab_table_flies_the_held_out_set_up_better_than_the_old_table() -> None:
    """Held-out launcher flights: the table fitted on the other set-ups (docs/physics.md) puts
    the flight after the bounce nearer the samples than the old table (e 0.97, mu 0.1)."""
    flights = ph.load()[ph.HELD_OUT]
    fitted = BallParams(max_substep=0.002, **ph.LAB_TABLE)
    old = BallParams(max_substep=0.002, k_drag=fitted.k_drag, table_restitution=0.97,
                     table_friction=0.1)
    assert ph.median_after_error(flights, fitted) < ph.median_after_error(flights, old)


def test_a_spin_source_other_than_the_two_is_refused_naming_the_field(tmp_path) -> None:
    """'spin_source' must be measured or deepmind_mujoco: in a file and in a record."""
    record = dict(load_ball_states(DEFAULT_SUBSET)[0], spin_source="guessed")
    path = tmp_path / "balls.json"
    path.write_text(json.dumps([record]))
    with pytest.raises(BallDataError, match="spin_source.*'guessed'"):
        load_ball_states(path)
    with pytest.raises(BallModelError, match="spin_source"):
        state_from_record(record)


def test_deepmind_spins_keep_their_recorded_flight_and_measured_spins_are_kept() -> None:
    """Converted states bounce first nearer DeepMind's model's bounce than the recorded spin
    flown in the project's model (and within 8 cm); a measured spin is used unchanged."""
    for record in [r for r in load_ball_states(DEFAULT_SUBSET) if r["vel_y"] < 0.0][:3]:
        measured = state_from_record({**record, "spin_source": "measured"})
        assert measured[6] == record["w_vel_x"]
        converted = state_from_record(record)
        assert np.any(converted[6:9] != measured[6:9])
        _, _, ref = simulate(measured, 1.5, 0.002, deepmind_params(PARAMS))
        _, _, new = simulate(converted, 1.5, 0.002, PARAMS)
        _, _, raw = simulate(measured, 1.5, 0.002, PARAMS)
        first = [next(e for e in ev if e.kind == "table").p_WB for ev in (ref, new, raw)]
        gap = np.linalg.norm(first[0] - first[1])
        assert gap < np.linalg.norm(first[0] - first[2]) and gap < 0.08


def test_a_converted_serve_keeps_both_recorded_bounces() -> None:
    """A serve's converted state (velocity and spin fitted through the server-half bounce)
    bounces on both halves like DeepMind's model with the recorded state: each bounce nearer
    than the recorded state flown in the project's model, the robot-half one within 10 cm."""
    serves = Path(__file__).resolve().parents[1] / "scenarios" / "data" / "serves.json"
    for record in load_ball_states(serves)[:3]:
        measured = state_from_record({**record, "spin_source": "measured"})
        converted = state_from_record(record)
        flights = [simulate(x, 1.5, 0.002, p)[2] for x, p in (
            (measured, deepmind_params(PARAMS)), (converted, PARAMS), (measured, PARAMS))]
        tables = [[e.p_WB for e in ev if e.kind == "table"][:2] for ev in flights]
        assert all(len(t) == 2 for t in tables[:2])
        assert tables[0][0][1] > 0.0 > tables[0][1][1]
        gap = np.linalg.norm(tables[0][1] - tables[1][1])
        raw = (np.linalg.norm(tables[0][1] - tables[2][1]) if len(tables[2]) == 2
               else np.inf)
        assert gap < raw and gap < 0.10


def test_strokes_are_drawn_in_their_ranges_and_land_on_the_robots_half() -> None:
    """Seeded elite strokes: speeds in [3, 28] m/s, spins up to 1100 rad/s, all three kinds."""
    balls = stroke_balls(Strokes(count=12), PARAMS, 0)
    assert [b.id for b in balls] == [b.id for b in stroke_balls(Strokes(count=12), PARAMS, 0)]
    speeds = [np.linalg.norm([b.state[k] for k in ("vel_x", "vel_y", "vel_z")]) for b in balls]
    spins = [np.linalg.norm([b.state[k] for k in ("w_vel_x", "w_vel_y", "w_vel_z")])
             for b in balls]
    assert 3.0 <= min(speeds) and max(speeds) <= 28.0 * 1.02
    assert max(spins) <= 1100.0 + 1e-6 and all(b.state["spin_source"] == "measured"
                                               for b in balls)
    assert all(b.p_W_target[1] < 0.0 for b in balls)
