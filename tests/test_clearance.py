"""The compiled clearance bound never exceeds Drake's distances, and `is_clear` decides as Drake.

For both shipped arms (the humanoid on its stepping base, leaning, the industrial arm on its
pedestal): each collision pair's bound against Drake's signed distance of that pair, at postures
all over the joint ranges, stances over the base's range and leans over the lean's; the
placements of the geometries that are not on the arm against Drake's poses of them; `is_clear`
against Drake's ``min_distance >= ik.min_distance`` at postures near the table, where the two
differ most often; and the bound clearing the ready posture, upright and leaning (what makes it
worth having). No timing asserted here.
"""

from __future__ import annotations

import numpy as np
import pytest

from pingpong.robot import ArmKinematics, Face
from pingpong.robot._clearance import clearance_bound
from pingpong.scenario import load_scenario


@pytest.fixture(scope="module", params=["rally", "rally_industrial"])
def kin(request: pytest.FixtureRequest) -> ArmKinematics:
    return ArmKinematics(robot=load_scenario(request.param).robot)


def _drake_pairs(kin: ArmKinematics, q: np.ndarray) -> dict[tuple[int, int], float]:
    """Drake's signed distance of every collision pair at q and the kinematics' stance."""
    kin._set_q(q, at_stance=True)
    query = kin.scene.scene_graph.get_query_output_port().Eval(kin._sg_context)
    return {tuple(sorted((p.id_A.get_value(), p.id_B.get_value()))): p.distance
            for p in query.ComputeSignedDistancePairwiseClosestPoints(np.inf)}


def _stances(kin: ArmKinematics, rng: np.random.Generator) -> np.ndarray:
    return rng.uniform(-0.7, 0.7, 2) if kin.layout.base.size else np.zeros(2)


def _set_stance(kin: ArmKinematics, rng: np.random.Generator) -> None:
    """A random stance and, for a robot that leans, a random lean over its range."""
    lean = 0.0 if kin.lean is None else float(rng.uniform(kin.lean.lo, kin.lean.hi))
    kin.set_stance(_stances(kin, rng), lean)


def test_the_humanoid_leans() -> None:
    """The rally's humanoid has a lean, and its trunk and pelvis carry collision geometry."""
    kin = ArmKinematics(robot=load_scenario("rally").robot)
    assert kin.lean is not None and kin.lean.hi > kin.lean.lo
    assert {-3, -4} <= set(kin.clearance.carriers.tolist())


def test_placements_are_drakes_poses(kin: ArmKinematics) -> None:
    """Each geometry not on the arm, placed, is Drake's pose less the mount's offset (1e-12)."""
    c = kin.clearance
    rng = np.random.default_rng(5)
    query = kin.scene.scene_graph.get_query_output_port()
    inspector = query.Eval(kin._sg_context).inspector()
    ids = {g.get_value(): g for p in inspector.GetCollisionCandidates() for g in p}
    for _ in range(20):
        _set_stance(kin, rng)
        kin._set_q(rng.uniform(kin.limits.lower, kin.limits.upper), at_stance=True)
        poses = query.Eval(kin._sg_context)
        place_R, place_p = kin.placements
        for g in np.flatnonzero(c.carriers < 0):
            X_WG = poses.GetPoseInWorld(ids[int(c.ids[g])])
            row = -int(c.carriers[g]) - 1
            np.testing.assert_allclose(place_R[row] @ c.R_CG[g], X_WG.rotation().matrix(),
                                       atol=1e-12)
            np.testing.assert_allclose(place_R[row] @ c.p_CG[g] + place_p[row],
                                       X_WG.translation() - kin.mount_offset_W, atol=1e-12)
    kin.set_stance(np.zeros(2))


def test_every_pairs_bound_is_at_most_its_distance(kin: ArmKinematics) -> None:
    """Per pair, bound <= Drake's distance + 1e-12 m, at 150 random postures, stances, leans."""
    c = kin.clearance
    assert c is not None
    rng = np.random.default_rng(3)
    checked = 0
    for _ in range(150):
        q = rng.uniform(kin.limits.lower, kin.limits.upper)
        _set_stance(kin, rng)
        drake = _drake_pairs(kin, q)
        for a, b in c.pairs:
            key = tuple(sorted((int(c.ids[a]), int(c.ids[b]))))
            bound = clearance_bound(*kin.chain.arrays, q, *kin.placements, c.kinds, c.carriers,
                                    c.R_CG, c.p_CG, c.dims, np.array([[a, b]]))
            assert bound <= drake[key] + 1e-12, (key, bound, drake[key], q)
            checked += 1
    kin.set_stance(np.zeros(2))
    assert checked == 150 * c.pairs.shape[0]


def test_is_clear_decides_as_drakes_distance(kin: ArmKinematics) -> None:
    """Postures reaching down to the table and in front of the torso, both verdicts present."""
    rng = np.random.default_rng(4)
    ready = kin.forward_kinematics(kin.posture).translation()
    verdicts = []
    for _ in range(120):
        # Over the table's end, from 5 cm into its surface (z = 0) to 12 cm above it.
        target = np.array([ready[0], ready[1], 0.0]) + rng.uniform([-0.3, -0.1, -0.05],
                                                                   [0.3, 0.3, 0.12])
        q, _ = kin.refine_dls(kin.posture, target, rng.normal(size=3), Face.FOREHAND,
                              max_iterations=30)
        _set_stance(kin, rng)
        expected = kin.min_distance(q) >= kin.options.min_distance
        assert kin.is_clear(q) == expected, q
        verdicts.append(expected)
    kin.set_stance(np.zeros(2))
    assert any(verdicts) and not all(verdicts)


def test_the_bound_clears_the_ready_posture(kin: ArmKinematics) -> None:
    """At the ready posture the bound alone shows the margin (no Drake query needed there).

    Upright and, for a robot that leans, at the ends of the lean's range.
    """
    leans = [0.0] if kin.lean is None else [0.0, kin.lean.lo, kin.lean.hi]
    for lean in leans:
        placements = kin.clearance.placements(np.zeros(2), lean)
        assert kin.clearance.bound(kin.chain, kin.posture, placements) >= kin.options.min_distance


def test_placements_refuse_a_bad_stance_or_lean_naming_them() -> None:
    """A stance not of shape (2,), or a lean on the pedestal arm, raises naming the field."""
    kin = ArmKinematics(robot=load_scenario("rally_industrial").robot)
    with pytest.raises(ValueError, match=r"stance: must have shape \(2,\)"):
        kin.clearance.placements(np.zeros(3))
    with pytest.raises(ValueError, match="lean_angle: the robot has no lean"):
        kin.clearance.placements(np.zeros(2), 0.2)
