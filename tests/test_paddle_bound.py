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
