"""Reachable criterion, per-ball metrics, summaries (contract 3), plots and the evaluation."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from pingpong.ball import (
    BallParams,
    paper_point_balls,
    record_from_state,
    rollout,
    shoot_velocity,
)
from pingpong.evaluation import (
    BallResult,
    ball_metrics,
    ball_seed,
    balls_for,
    load_strike_model,
    plot_hit_map,
    plot_landing_map,
    reachability,
    run_ball,
    summarize,
)
from pingpong.robot import humanoid, paper_striking_points_W
from pingpong.scenario import load_scenario

P_W0 = np.array([0.0, 1.4, 0.3])  # m, a launch point on the opponent's side


def _state(p_W_goal: list[float], duration: float, with_table: bool,
           t_bounce: float | None = None) -> dict:
    """A ball state flying from P_W0 to p_W_goal in duration (through a bounce if with_table);
    the shooting starts from a drag-free flight to y = -0.6 m in t_bounce."""
    params = BallParams()
    goal = np.array(p_W_goal, float)
    aim, t_aim = (goal, duration) if t_bounce is None else (
        np.array([goal[0], -0.6, params.radius]), t_bounce)
    v_guess = (aim - P_W0) / t_aim + [0.0, 0.0, 0.5 * params.gravity * t_aim]
    v0 = shoot_velocity(P_W0, np.zeros(3), goal, duration, v_guess, params, with_table)
    assert v0 is not None
    return record_from_state("hand", np.concatenate([P_W0, v0, np.zeros(3)]))


def _bounces_before(state: dict, t_end: float) -> list[float]:
    """y of the table bounces before t_end."""
    return [float(b[1][1]) for b in rollout(state, t_end, 0.001).bounces if b[0] < t_end]


def test_paper_point_flights_are_reachable() -> None:
    """A ball bouncing once on our half and crossing inside the box is reachable."""
    scenario = load_scenario("paper_table_tennis")
    for ball in _paper_balls(scenario, 3):
        r = reachability(ball.state, scenario)
        assert r.reachable, r.reason
        assert abs(r.p_W_cross[1] - scenario.predictor.y_strike) < 1e-9
        assert r.t_bounce < r.t_cross <= scenario.simulation.max_time


def test_lob_above_the_box_is_not_reachable() -> None:
    """A high ball bouncing on our half and crossing above the box's 0.6 m is not reachable."""
    scenario = load_scenario("rally_fixed")
    # first bounce at y = -0.9 m after 1.0 s (the 0.88 table: 0.9 s bounced below 0.6 m)
    state = _state([0.1, -0.9, 0.02], 1.0, False)
    bounces = _bounces_before(state, 1.2)
    assert len(bounces) == 1 and bounces[0] == pytest.approx(-0.9, abs=0.01)
    r = reachability(state, scenario)
    assert not r.reachable and "z =" in r.reason
    assert r.p_W_cross[2] > 0.6


def test_wide_ball_is_not_reachable() -> None:
    """Crossing 5 cm beyond the box's half-width |x - x_c| is not reachable; 5 cm inside is."""
    scenario = load_scenario("rally_fixed")
    box = humanoid().workspace
    for dx, expected in ((box.half_width + 0.05, False), (box.half_width - 0.05, True)):
        state = _state([box.x_centre + dx, -1.5, 0.3], 0.75, True, t_bounce=0.5)
        bounces = _bounces_before(state, 0.75)
        assert len(bounces) == 1 and bounces[0] < 0.0
        r = reachability(state, scenario)
        assert r.reachable is expected, r.reason


def test_full_toss_without_a_bounce_is_not_reachable() -> None:
    """A ball that reaches the plane in the box without bouncing first is not reachable."""
    scenario = load_scenario("rally_fixed")
    state = _state([0.1, -1.5, 0.3], 0.45, False)
    assert _bounces_before(state, 0.45) == []
    r = reachability(state, scenario)
    assert not r.reachable and r.reason.startswith("0 bounces")


def test_outgoing_and_netted_balls_are_not_reachable() -> None:
    """A ball moving away from the robot, and one stopped by the net, are not reachable."""
    scenario = load_scenario("rally_fixed")
    away = record_from_state("away", np.array([0.0, -1.2, 0.3, 0.0, 5.0, 1.0, 0, 0, 0]))
    assert not reachability(away, scenario).reachable
    netted = record_from_state("net", np.array([0.0, 1.0, 0.12, 0.0, -6.0, 0.0, 0, 0, 0]))
    r = reachability(netted, scenario)
    assert not r.reachable and "net" in r.reason


def _result(ball_id: str, hit: bool, returned: bool, landing: float | None) -> BallResult:
    return BallResult(
        id=ball_id, method="sadmp", hit=hit, returned=returned, net_cleared=returned,
        t_hit_planned=0.7 if hit else None, t_contact=0.702 if hit else None,
        contact_offset_m=0.01 if hit else None, landing_error_m=landing,
        p_W_landing=[0.1, 0.7, 0.02] if landing is not None else None,
        p_WS_planned=[0.1, -1.5, 0.3], planning_latency_s=[0.004, 0.006], n_plans=2,
        peak_torque_ratio=0.5)


def test_summary_rates_over_all_and_reachable_follow_contract_3() -> None:
    """Rates are over all balls with the reachable subset beside them; the JSON has no NaN."""
    scenario = load_scenario("paper_table_tennis")
    ok_state = _paper_balls(scenario, 1)[0].state
    away = record_from_state("away", np.array([0.0, -1.2, 0.3, 0.0, 5.0, 1.0, 0, 0, 0]))
    cases = [("a", ok_state, _result("a", True, True, 0.2)),
             ("b", ok_state, _result("b", True, False, float("nan"))),
             ("c", ok_state, _result("c", False, False, None)),
             ("d", away, _result("d", False, False, None))]
    records = [ball_metrics(res, reachability(st, scenario), 1.0) for _, st, res in cases]
    summary = summarize(records, [c[2] for c in cases], scenario_name="t", method="sadmp",
                        seed=2, jobs=1, wall_time_s=4.0)
    text = json.dumps({"summary": summary, "balls": records}, allow_nan=False)
    data = json.loads(text)
    s = data["summary"]
    assert (s["balls"], s["reachable"]) == (4, 3)
    assert s["hit_rate"] == pytest.approx(0.5) and s["return_rate"] == pytest.approx(0.25)
    assert s["hit_rate_reachable"] == pytest.approx(2 / 3)
    assert s["return_rate_reachable"] == pytest.approx(1 / 3)
    assert s["landing_error_median_m"] == pytest.approx(0.2)
    assert s["planning_latency_median_s"] == pytest.approx(0.005)
    assert data["balls"][1]["landing_error_m"] is None  # NaN becomes null
    assert data["balls"][0]["timing_error_s"] == pytest.approx(0.002)
    for b in data["balls"]:
        assert isinstance(b["reachable"], bool) and isinstance(b["hit"], bool)
        assert isinstance(b["returned"], bool)
        assert b["landing_error_m"] is None or math.isfinite(b["landing_error_m"])


@pytest.fixture()
def figures(monkeypatch: pytest.MonkeyPatch) -> list:
    """The figures the plot functions close after saving them, kept for inspection."""
    import matplotlib.pyplot as plt

    kept: list = []
    monkeypatch.setattr(plt, "close", lambda fig=None: kept.append(fig))
    return kept


def _points(ax) -> int:
    """Number of scattered points on an axes."""
    return sum(len(c.get_offsets()) for c in ax.collections)


def test_plots_are_written_from_records(tmp_path: Path, figures: list) -> None:
    """The landing map draws each landed ball and the target; the hit map one panel a method
    with each ball's true crossing and planned point (hits and misses), and the paper's points."""
    scenario = load_scenario("paper_table_tennis")
    ball = _paper_balls(scenario, 1)[0]
    reach = reachability(ball.state, scenario)
    records = [ball_metrics(_result("a", True, True, 0.2), reach, 1.0),
               ball_metrics(_result("b", False, False, None), reach, 1.0)]
    landing = plot_landing_map(records, [0.0, 0.8, 0.0], tmp_path / "landing.png")
    hits = plot_hit_map({"sadmp": records, "nearest_dmp": records[::-1]}, -1.5,
                        tmp_path / "hits.png")
    assert landing.is_file() and hits.is_file()
    (land_ax,), hit_fig = figures[0].axes, figures[1]
    assert _points(land_ax) == 1 + 1  # one landed ball, the target star
    assert "1 of 2 balls landed" in land_ax.get_title()
    assert [ax.get_title().split(":")[0] for ax in hit_fig.axes] == ["sadmp", "nearest_dmp"]
    n_paper = len(paper_striking_points_W())
    for ax in hit_fig.axes:
        # Per ball: the true crossing and the planned point; plus the paper's points.
        assert _points(ax) == 2 * len(records) + n_paper
        assert "1 of 2 balls hit" in ax.get_title()


@pytest.mark.slow
def test_evaluate_is_deterministic_and_independent_of_jobs() -> None:
    """The same seed gives the same per-ball outcomes, with 1 or 2 worker processes."""
    from pingpong.evaluation import evaluate

    scenario = load_scenario("rally")
    balls = balls_for(scenario, count=2)
    s1, one = evaluate(scenario, balls, jobs=1, progress=False)
    s2, two = evaluate(scenario, balls, jobs=2, progress=False)
    timing = ("wall_time_s", "planning_latency_median_s")
    strip = [{k: v for k, v in e.record.items() if k not in timing} for e in one]
    assert strip == [{k: v for k, v in e.record.items() if k not in timing} for e in two]
    assert s1["hit_rate"] == s2["hit_rate"] and s1["balls"] == 2


def test_a_process_warms_up_once_on_its_first_diagram(monkeypatch: pytest.MonkeyPatch) -> None:
    """The process's first diagram flies one warm-up ball before its first ball; a diagram
    built later (another scenario) does not, and the balls' records are those of a diagram
    that never warmed up."""
    import pingpong.evaluation._evaluate as evaluate_module
    from pingpong.evaluation import StrikeSimulation

    monkeypatch.setattr(evaluate_module, "_WORKER", {})
    flown: list[str] = []
    run = StrikeSimulation.run

    def counted(self: StrikeSimulation, ball_id: str, *args: object, **kwargs: object) -> object:
        flown.append(ball_id)
        return run(self, ball_id, *args, **kwargs)

    monkeypatch.setattr(StrikeSimulation, "run", counted)
    scenario = load_scenario("rally")
    model = load_strike_model(scenario)
    (ball_id, state), = balls_for(scenario, count=1)
    first = run_ball(scenario, model, 0, ball_id, state)
    other = dataclasses.replace(scenario, random_seed=1)
    run_ball(other, model, 0, ball_id, state)
    assert flown == ["warm-up", ball_id, ball_id]
    cold = StrikeSimulation(scenario, model).run(ball_id, state, ball_seed(scenario.random_seed, 0))
    assert first.result.p_W_landing == cold.p_W_landing
    assert first.result.t_contact == cold.t_contact and first.result.n_plans == cold.n_plans


def test_pca_figure_from_the_learned_model(tmp_path: Path, figures: list) -> None:
    """The PCA figure draws the demonstrations' clusters and the evaluated strikes."""
    from pingpong.evaluation import load_strike_model, plot_pca_styles

    scenario = load_scenario("rally")
    model = load_strike_model(scenario)
    emb = np.asarray(model.pdm_.embedding_)
    reach = reachability(_paper_balls(load_scenario("paper_table_tennis"), 1)[0].state,
                         scenario)
    records = []
    for k, s in enumerate(np.linspace(0.0, 1.0, 5)):
        res = _result(str(k), True, True, 0.1)
        res.pca_embedding = ((1 - s) * emb[0] + s * emb[-1]).tolist()
        res.p_WS_planned = [0.1 * k, -1.5, 0.3]
        records.append(ball_metrics(res, reach, 1.0))
    path = plot_pca_styles(model, {"sadmp": records, "nearest_dmp": records}, tmp_path / "p.png")
    assert path.is_file()
    panels = [ax for ax in figures[-1].axes if ax.get_title()]  # (the colour bar has none)
    assert [ax.get_title() for ax in panels] == [f"{m}: 5 reproduced strikes"
                                                 for m in ("sadmp", "nearest_dmp")]
    for ax in panels:  # every demonstration in the PCA plane, and the five strikes
        assert _points(ax) == len(emb) + len(records)


def test_paper_points_are_struck_at_the_paper_points() -> None:
    """A ball of the paper_table_tennis scenario is struck at its paper point: the ball centre
    at contact is within 1 cm of the point and within 1 cm of the blade centre in its plane."""
    from pingpong.evaluation import balls_for, load_strike_model, run_ball
    from pingpong.robot import PAPER_STRIKING_POINTS_R, p_W_from_R

    scenario = load_scenario("paper_table_tennis")
    (ball_id, state), = balls_for(scenario, count=1)
    out = run_ball(scenario, load_strike_model(scenario), 0, ball_id, state)
    assert out.result.hit, out.result.skipped_reason
    p_paper = p_W_from_R(PAPER_STRIKING_POINTS_R["new_1"])
    assert np.linalg.norm(np.array(out.result.p_W_contact) - p_paper) < 0.01
    assert out.result.contact_offset_m < 0.01


def _paper_balls(scenario, n):
    """The scenario's !PaperPoints balls (with their targets), n of them."""
    return paper_point_balls(dataclasses.replace(scenario.balls, count=n),
                             paper_striking_points_W(),
                             scenario.ball, scenario.random_seed)


@pytest.mark.parametrize(("near_bounces", "fault"), [(1, None), (0, "volley"),
                                                      (2, "double_bounce")])
def test_a_touch_counts_as_a_hit_only_after_one_bounce_on_our_half(near_bounces: int,
                                                                   fault: str | None) -> None:
    """A touch before the bounce on the robot's half or after a second is a fault, no hit."""
    from pingpong.ball import BallEvent
    from pingpong.evaluation._outcome import fill_contact
    from pingpong.evaluation._results import BallResult

    scenario = load_scenario("rally")
    events = [BallEvent("table", 0.2, np.array([0.0, 0.6, 0.02]))]  # the server's half
    events += [BallEvent("table", 0.5 + 0.2 * k, np.array([0.0, -0.5 - 0.4 * k, 0.02]))
               for k in range(near_bounces)]
    t_touch = 1.0
    events += [BallEvent("paddle", t_touch, np.array([0.0, -1.5, 0.3]), np.zeros(2), "forehand"),
               BallEvent("table", 1.5, np.array([0.1, 0.9, 0.02]))]  # lands on the other half
    res = BallResult(id="b", method="sadmp", landing_target=[0.0, 0.8, 0.0])
    x_end = np.array([0.1, 1.2, 0.1, 0.0, 3.0, -1.0, 0.0, 0.0, 0.0])  # past the net
    fill_contact(res, scenario, events[-2], events, x_end, 2.0)
    assert res.contact_fault == fault
    assert res.hit is (fault is None) and res.returned is (fault is None)
    assert res.t_contact == t_touch  # the touch is recorded either way
