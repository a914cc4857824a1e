"""Oracle: our DMP against movement_primitives' DMP(smooth_scaling=True).

The same model — same kernels, K = α_y β_y, D = α_y, their weights = K × ours — must change
its rollout in the same way when the goal changes. Their integrator is Euler at int_dt, ours
exact, so the two differ by a small integration error.
"""

from __future__ import annotations

import numpy as np
import pytest
from sadmp_fixtures import demo_3d

import sadmp

mp_dmp = pytest.importorskip("movement_primitives.dmp")


@pytest.mark.parametrize("offset", [[0.2, -0.15, 0.3], [-0.5, 0.4, 0.1]])
def test_goal_change_matches_movement_primitives(offset):
    """The change a new goal makes to the rollout agrees within 3 mm."""
    t, x = demo_3d(501)
    ours = sadmp.DMP(n_kernels=30).fit(t, x)
    theirs = mp_dmp.DMP(n_dims=3, execution_time=1.0, dt=0.002, n_weights_per_dim=30,
                        smooth_scaling=True, int_dt=0.0005)
    np.testing.assert_allclose(theirs.forcing_term.centers, ours.system_.kernels.centers[0])
    np.testing.assert_allclose(theirs.forcing_term.widths, ours.system_.kernels.widths[0])
    assert ours.K == pytest.approx(float(theirs.alpha_y[0] * theirs.beta_y[0]))
    theirs.forcing_term.weights_ = ours.weights_ * ours.K
    goal = x[-1] + np.array(offset)
    theirs.configure(start_y=x[0], goal_y=x[-1])
    _, y0 = theirs.open_loop()
    theirs.configure(start_y=x[0], goal_y=goal)
    _, y1 = theirs.open_loop()
    a, b = ours.rollout(dt=0.002), ours.rollout(goal=goal, dt=0.002)
    n = min(len(y0), len(a.t))
    change_theirs, change_ours = (y1 - y0)[:n], (b.x - a.x)[:n]
    assert np.abs(change_ours).max() > 0.1  # the goal change matters
    assert np.abs(change_theirs - change_ours).max() < 3e-3
