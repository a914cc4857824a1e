"""Validation of the ball physics on analytic cases and on real recorded rally states."""

from __future__ import annotations

import numpy as np
import pytest

from pingpong.ball import (
    DEFAULT_SUBSET,
    BallDataError,
    BallModelError,
    BallParams,
    PaddleMotion,
    advance,
    kinetic_energy,
    load_ball_states,
    paddle_rebound,
    rk4_step,
    rollout,
    simulate,
    table_rebound,
)


def _state(p, v, w=(0.0, 0.0, 0.0)) -> np.ndarray:
    return np.concatenate([np.asarray(p, float), np.asarray(v, float), np.asarray(w, float)])


def test_drop_rebound_height_is_e_squared_times_drop_height() -> None:
    """Without drag a ball dropped from h rebounds to e^2 h (within 0.1 mm)."""
    params = BallParams(k_drag=0.0, k_magnus=0.0, lift_max=0.0)
    h = 0.30
    t, X, events = simulate(_state([0.1, 0.5, h + params.radius], [0, 0, 0]), 0.9, 0.001, params)
    bounce = next(e for e in events if e.kind == "table")
    after = X[t > bounce.t + 0.01]
    rebound = after[:, 2].max() - params.radius
    assert rebound == pytest.approx(params.table_restitution**2 * h, abs=1e-4)
    assert bounce.t == pytest.approx(np.sqrt(2 * h / params.gravity), abs=1e-6)


def test_drag_free_flight_matches_parabola() -> None:
    """Without drag and lift the flight equals p0 + v0 t - g t^2 / 2 (to 1 micrometre)."""
    params = BallParams(k_drag=0.0, k_magnus=0.0, lift_max=0.0)
    x0 = _state([0.0, 1.0, 0.5], [0.3, -3.0, 2.0], [10.0, 20.0, 30.0])
    t, X, events = simulate(x0, 0.3, 0.002, params)
    assert not events
    expected = x0[0:3] + np.outer(t, x0[3:6]) + np.outer(0.5 * t**2, [0, 0, -params.gravity])
    assert np.max(np.abs(X[:, 0:3] - expected)) < 1e-6


def test_drag_slows_the_ball() -> None:
    """With drag, a horizontal ball loses speed at the rate k_d |v|^2 initially."""
    params = BallParams(k_magnus=0.0)
    x0 = _state([0.0, 1.0, 0.5], [0.0, -6.0, 0.0])
    _, X, _ = simulate(x0, 0.002, 0.001, params)
    dv = (X[-1, 4] - X[0, 4]) / 0.002
    assert dv == pytest.approx(params.k_drag * 36.0, rel=1e-2)


def test_table_rebound_never_gains_energy() -> None:
    """Random seeded impacts: kinetic (translation + spin) energy never increases."""
    rng = np.random.default_rng(3)
    params = BallParams()
    v = rng.normal(0, 4, (500, 3))
    v[:, 2] = -np.abs(v[:, 2]) - 0.1
    w = rng.normal(0, 80, (500, 3))
    v2, w2 = table_rebound(v, w, params)
    for k in range(500):
        e0 = kinetic_energy(np.concatenate([np.zeros(3), v[k], w[k]]), params)
        e1 = kinetic_energy(np.concatenate([np.zeros(3), v2[k], w2[k]]), params)
        assert e1 <= e0 * (1 + 1e-12)
        assert v2[k, 2] == pytest.approx(-params.table_restitution * v[k, 2])


def test_paddle_rebound_never_gains_energy_in_paddle_frame() -> None:
    """Random seeded paddle impacts (translating paddle): energy relative to it never increases."""
    rng = np.random.default_rng(4)
    params = BallParams()
    for _ in range(300):
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        v_p = rng.normal(0, 3, 3)
        v = v_p - n * rng.uniform(0.5, 8) + rng.normal(0, 3, 3) * 0.5
        if (v - v_p) @ n >= 0:
            continue
        w = rng.normal(0, 80, 3)
        v2, w2 = paddle_rebound(v, w, n, v_p, params)
        e0 = kinetic_energy(np.concatenate([np.zeros(3), v, w]), params, v_p)
        e1 = kinetic_energy(np.concatenate([np.zeros(3), v2, w2]), params, v_p)
        assert e1 <= e0 * (1 + 1e-12)
        v_n = (v - v_p) @ n
        e = min(max(params.paddle_restitution + params.paddle_restitution_slope * v_n, 0.0), 1.0)
        assert (v2 - v_p) @ n == pytest.approx(-e * v_n)


def _bounce_out(w_x: float) -> np.ndarray:
    params = BallParams(k_magnus=0.0)
    v = np.array([[0.0, -4.0, -3.0]])
    w = np.array([[w_x, 0.0, 0.0]])
    return table_rebound(v, w, params)[0][0]


def test_topspin_kicks_forward_and_low_backspin_the_other_way() -> None:
    """Topspin leaves the table faster along the flight and flatter than backspin.

    With Coulomb sliding a no-spin and a backspin ball lose the same speed (both slide), so
    backspin is only required to be no faster than no spin; it is strictly slower than topspin,
    and its spin is reduced/reversed toward rolling.
    """
    # Ball moving along -y: topspin (top moving along the flight) is w_x > 0.
    none, top, back = _bounce_out(0.0), _bounce_out(150.0), _bounce_out(-150.0)
    assert -top[1] > -none[1] >= -back[1] - 1e-12
    assert -top[1] > -back[1] + 0.1
    angle = [np.arctan2(v[2], -v[1]) for v in (top, none, back)]
    assert angle[0] < angle[1] <= angle[2] + 1e-12
    assert angle[0] < angle[2] - 0.01
    # In flight the Magnus force pushes topspin down and backspin up.
    params = BallParams()
    x_top = _state([0, 1.0, 0.3], [0, -5.0, 0], [100.0, 0, 0])
    x_back = _state([0, 1.0, 0.3], [0, -5.0, 0], [-100.0, 0, 0])
    z_top = simulate(x_top, 0.1, 0.001, params)[1][-1, 2]
    z_back = simulate(x_back, 0.1, 0.001, params)[1][-1, 2]
    assert z_top < z_back - 0.01


def test_swept_paddle_contact_is_not_missed_by_a_fast_stroke() -> None:
    """A paddle crossing the whole ball in one 1 ms step (30 m/s) still hits it once."""
    params = BallParams()
    x = _state([0.0, -1.5, 0.3], [0.0, -1.0, 0.0])
    paddle = PaddleMotion(
        p_WP=np.array([0.0, -1.53, 0.3]),
        R_WP=np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]]),  # +z of P along +y of W
        v_WP_W=np.array([0.0, 30.0, 0.0]),
    )
    events: list = []
    X1 = advance(x[None], 0.001, params, np.ones(1, bool), events=events, paddle=paddle)
    assert [e.kind for e in events] == ["paddle"]
    assert events[0].face == "forehand"
    assert X1[0, 4] > 20.0
    assert np.linalg.norm(events[0].offset_P) < 1e-5
    assert events[0].t == pytest.approx(0.01 / 31.0, abs=1e-6)
    # The same stroke beside the blade disc passes without contact.
    miss = PaddleMotion(p_WP=paddle.p_WP + np.array([0.2, 0, 0]), R_WP=paddle.R_WP,
                        v_WP_W=paddle.v_WP_W)
    events.clear()
    X2 = advance(x[None], 0.001, params, np.ones(1, bool), events=events, paddle=miss)
    assert not events and X2[0, 4] < 0


def test_net_stops_a_low_ball() -> None:
    """A ball crossing y = 0 below the net top is stopped and recorded as a net event."""
    state = {"pos_x": 0.0, "pos_y": 0.5, "pos_z": 0.08, "vel_x": 0.0, "vel_y": -5.0,
             "vel_z": 0.0, "w_vel_x": 0.0, "w_vel_y": 0.0, "w_vel_z": 0.0}
    t, X, events = simulate(np.array(list(state.values())), 0.3, 0.001)
    assert events[0].kind == "net"
    assert np.allclose(X[-1, 3:6], 0.0) and abs(X[-1, 1]) < 1e-9


def test_rollout_grid_and_unpacking() -> None:
    """rollout returns the integer grid t_i = i dt and unpacks as (t, p, bounces)."""
    record = load_ball_states(DEFAULT_SUBSET)[0]
    t, p, bounces = rollout(record, 0.7, 0.01)
    assert t.shape == (71,) and p.shape == (71, 3)
    assert np.array_equal(t, np.arange(71) * 0.01)
    assert p[0] == pytest.approx([record["pos_x"], record["pos_y"], record["pos_z"]])
    assert all(isinstance(b[0], float) and b[1].shape == (3,) for b in bounces)


def test_rollout_rejects_bad_input() -> None:
    """Missing fields and a non-positive dt raise errors naming the field."""
    with pytest.raises(BallModelError, match="vel_z"):
        rollout({"pos_x": 0, "pos_y": 0, "pos_z": 0.3, "vel_x": 0, "vel_y": 0,
                 "w_vel_x": 0, "w_vel_y": 0, "w_vel_z": 0}, 0.1, 0.01)
    with pytest.raises(BallModelError, match="dt"):
        rollout(load_ball_states(DEFAULT_SUBSET)[0], 0.1, 0.0)


def test_loader_names_record_and_field(tmp_path) -> None:
    """A non-finite value is reported with the record id and the field name."""
    path = tmp_path / "bad.json"
    path.write_text('[{"id": 7, "pos_x": 0, "pos_y": 0, "pos_z": NaN, "vel_x": 0, "vel_y": 0,'
                    ' "vel_z": 0, "w_vel_x": 0, "w_vel_y": 0, "w_vel_z": 0}]')
    with pytest.raises(BallDataError, match=r"id 7 field 'pos_z'"):
        load_ball_states(path)


def test_real_rally_states_give_plausible_flights() -> None:
    """Bundled real states: most incoming balls bounce once on the robot's half in 0.2-0.8 s."""
    records = load_ball_states(DEFAULT_SUBSET)[:200]
    incoming = [r for r in records if r["vel_y"] < 0]
    landed, times = 0, []
    for r in incoming:
        t, p, bounces = rollout(r, 1.0, 0.005, BallParams(max_substep=0.005))
        assert np.all(np.isfinite(p))
        if bounces and bounces[0][1][1] < 0:
            landed += 1
            times.append(bounces[0][0])
    assert landed / len(incoming) > 0.8
    assert 0.3 < float(np.median(times)) < 0.55
    assert min(times) > 0.1 and max(times) < 1.0


def test_simulate_until_its_first_event_gives_the_same_bits() -> None:
    """``until_event``: the rollout stops at the step of its first event (here a table
    bounce), with the states, times and event of the full rollout up to it, bit for bit."""
    x0 = np.array([0.1, -0.6, 0.5, 0.2, 3.0, 1.0, 30.0, -10.0, 5.0])
    t, states, events = simulate(x0, 2.0, 0.002)
    t_cut, states_cut, events_cut = simulate(x0, 2.0, 0.002, until_event=True)
    assert events and events[0].kind == "table" and len(events_cut) == 1
    i = int(np.searchsorted(t, events[0].t))  # the step the bounce falls in
    assert t_cut.size == i + 1 < t.size
    assert t_cut.tobytes() == t[:i + 1].tobytes()
    assert states_cut.tobytes() == states[:i + 1].tobytes()
    assert (events_cut[0].kind, events_cut[0].t) == (events[0].kind, events[0].t)
    assert np.asarray(events_cut[0].p_WB).tobytes() == np.asarray(events[0].p_WB).tobytes()


def test_rk4_step_rejects_a_step_array_of_the_wrong_length() -> None:
    """Three steps for two states are an error, not a silent broadcast."""
    with pytest.raises(ValueError, match="3 steps for 2 states"):
        rk4_step(np.zeros((2, 9)), np.full((3, 1), 0.01), BallParams())


def test_states_of_the_wrong_size_are_refused_by_name() -> None:
    """A state without its spin is an error naming the argument and shape, not a kernel's."""
    from pingpong.perception import cross_plane, fly_to_planes

    params = BallParams()
    with pytest.raises(BallModelError, match=r"fly_to_planes: x .*\(6,\)"):
        fly_to_planes(np.zeros(6), np.array([-1.0]), params)
    with pytest.raises(BallModelError, match=r"cross_plane: X0 .*\(2, 6\)"):
        cross_plane(np.zeros((2, 6)), -1.0, params)
    # Planes given as a list are taken as an array.
    assert fly_to_planes(np.zeros(9), [-1.0, -1.2], params).valid.shape == (2,)


def test_a_crossing_in_the_step_of_a_bounce_lies_on_its_plane_within_the_flight() -> None:
    """A ball that bounces and crosses its plane in one 80 ms step, slow along y after the
    bounce (a sigma point of a rally ball's filter, 500 rad/s of spin): the crossing is on the
    plane, within the flight, and where a 2 ms step puts it (the backward search from the
    step's end once went 3.4 s out, to a state of 1e2 m/s)."""
    from pingpong.perception import cross_plane

    x0 = np.array([-0.269648835778782, 0.7884751617070909, 0.7229677614926858,
                   -0.016070044818326676, -3.5518751103148487, -0.35005547631961714,
                   -202.73034748566047, 158.52728090424796, 439.9531811490146])
    coarse, fine = (cross_plane(x0[None], -1.15, BallParams(), 2.0, step, True)
                    for step in (0.08, 0.002))
    assert coarse.valid[0] and fine.valid[0]
    assert 0.0 < coarse.t[0] < 2.0
    assert abs(coarse.X[0, 1] + 1.15) < 1e-4
    assert abs(coarse.t[0] - fine.t[0]) < 1e-4
    np.testing.assert_allclose(coarse.X[0, :6], fine.X[0, :6], atol=1e-3)


def test_a_plane_crossed_just_before_the_bounce_is_not_crossed_after_it() -> None:
    """A ball that crosses its plane 15 ms before bouncing behind it, both in one 80 ms step:
    with a bounce required the crossing is not valid, as with 2 ms steps, and without it the
    crossing is before the bounce (the bounce's step once counted it as after)."""
    from pingpong.ball import simulate
    from pingpong.perception import cross_plane

    x0 = np.array([-0.1639, 0.8181, 0.5426, -0.3201, -6.5282, -0.0632, -272.2843, 76.8796,
                   -373.1207])
    y = -1.2196
    _, _, events = simulate(x0, 1.0, 0.001, BallParams())
    t_bounce = next(e.t for e in events if e.kind == "table")
    for step in (0.08, 0.002):
        assert not cross_plane(x0[None], y, BallParams(), 2.0, step, True).valid[0]
        free = cross_plane(x0[None], y, BallParams(), 2.0, step, False)
        assert free.valid[0] and free.t[0] < t_bounce
        assert not free.bounced[0]
