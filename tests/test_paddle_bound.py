"""The paddle bound holds: the paddle's origin within ``radius`` of the centre, at most the
bound's speed, and `paddle_clear` only for balls the paddle cannot reach in a period."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from pingpong.robot import add_arm_and_table, paddle_bound, paddle_clear
from pingpong.scenario import load_scenario


@pytest.mark.parametrize("name", ["rally", "rally_fixed", "rally_industrial"])
def test_bound_holds_at_random_states(name: str) -> None:
    scenario = load_scenario(name)
    scene = add_arm_and_table(DiagramBuilder(), time_step=0.001, robot=scenario.robot)
    plant, paddle = scene.plant, scene.paddle
    bound = paddle_bound(plant, paddle)
    assert bound is not None
    assert bound.radius > 0.5
    assert len(bound.revolute_v) >= 7
    context = plant.CreateDefaultContext()
    rng = np.random.default_rng(3)
    n_q, n_v = plant.num_positions(), plant.num_velocities()
    for _ in range(300):
        x = np.concatenate([rng.uniform(-3.0, 3.0, n_q), rng.uniform(-20.0, 20.0, n_v)])
        plant.SetPositionsAndVelocities(context, x)
        p_WP = plant.EvalBodyPoseInWorld(context, paddle).translation()
        v_WP = plant.EvalBodySpatialVelocityInWorld(context, paddle).translational()
        centre = bound.center0 + bound.axes_W.T @ x[bound.prismatic_q]
        assert np.linalg.norm(p_WP - centre) <= bound.radius + 1e-9
        speed = (np.abs(x[bound.prismatic_v]) @ np.linalg.norm(bound.axes_W, axis=1)
                 + np.abs(x[bound.revolute_v]) @ bound.revolute_r)
        assert np.linalg.norm(v_WP) <= speed + 1e-9
        # A ball at the paddle is never clear; one far beyond the bound is.
        ball = np.concatenate([p_WP, np.zeros(3)])
        assert not paddle_clear(bound, ball, x, 0.001, 0.095)
        far = centre + np.array([0.0, 0.0, bound.radius + 0.2 + 0.05 * speed])
        assert paddle_clear(bound, np.concatenate([far, np.zeros(3)]), x, 0.001, 0.095)
        nan = x.copy()
        nan[bound.revolute_v[0]] = np.nan
        assert not paddle_clear(bound, np.concatenate([far, np.zeros(3)]), nan, 0.001, 0.095)


@pytest.mark.parametrize("name", ["rally", "rally_industrial"])
def test_reference_bound_holds_near_and_far(name: str) -> None:
    """From a reference state, the paddle's origin moves at most sum |a_i| |dq_i| + r_j
    |dtheta_j|; `paddle_clear` with the reference clears a ball the sphere alone cannot, and
    never one at the paddle."""
    scenario = load_scenario(name)
    scene = add_arm_and_table(DiagramBuilder(), time_step=0.001, robot=scenario.robot)
    plant, paddle = scene.plant, scene.paddle
    bound = paddle_bound(plant, paddle)
    assert bound is not None and bound.revolute_q.size == bound.revolute_v.size
    context = plant.CreateDefaultContext()
    rng = np.random.default_rng(11)
    n_q, n_v = plant.num_positions(), plant.num_velocities()
    lengths = np.linalg.norm(bound.axes_W, axis=1)
    tighter = 0
    for k in range(300):
        x_ref = np.concatenate([rng.uniform(-3.0, 3.0, n_q), rng.uniform(-5.0, 5.0, n_v)])
        x = x_ref + np.concatenate([rng.normal(0.0, [0.01, 0.1, 1.0][k % 3], n_q),
                                    rng.normal(0.0, 1.0, n_v)])
        plant.SetPositionsAndVelocities(context, x_ref)
        p_ref = np.array(plant.EvalBodyPoseInWorld(context, paddle).translation())
        plant.SetPositionsAndVelocities(context, x)
        p_WP = np.array(plant.EvalBodyPoseInWorld(context, paddle).translation())
        moved = (np.abs(x[bound.prismatic_q] - x_ref[bound.prismatic_q]) @ lengths
                 + np.abs(x[bound.revolute_q] - x_ref[bound.revolute_q]) @ bound.revolute_r)
        assert np.linalg.norm(p_WP - p_ref) <= moved + 1e-9
        reference = (p_ref, x_ref)
        ball = np.concatenate([p_WP, np.zeros(3)])
        assert not paddle_clear(bound, ball, x, 0.001, 0.095, reference)
        # A ball 5 cm beyond what the paddle can have moved (and its period's travel) is clear.
        speed = (np.abs(x[bound.prismatic_v]) @ lengths
                 + np.abs(x[bound.revolute_v]) @ bound.revolute_r)
        away = rng.normal(size=3)
        near = p_ref + away / np.linalg.norm(away) * (moved + 0.095 + 0.06 + 0.002 * speed)
        clear = paddle_clear(bound, np.concatenate([near, np.zeros(3)]), x, 0.001, 0.095,
                             reference)
        assert clear
        sphere = paddle_clear(bound, np.concatenate([near, np.zeros(3)]), x, 0.001, 0.095)
        tighter += not sphere
        # A NaN in the reference leaves the sphere's test alone.
        assert paddle_clear(bound, np.concatenate([near, np.zeros(3)]), x, 0.001, 0.095,
                            (p_ref * np.nan, x_ref)) == sphere
    assert tighter > 100  # the reference clears balls inside the sphere's bound
