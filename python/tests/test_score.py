"""Scoring in-process against closed forms on the sample box (5 x 4 x 6 cm, z from 0 to 6 cm)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import graspd

M, G, MU = 0.25, 9.81, 0.5
# Two contacts on opposite faces through the centre of mass, the weight carried half by each
# contact's friction: each presses m g / (2 mu) and rubs m g / 2, so sum |f_i| = m g sqrt(1 + 1/mu²).
HOLD = M * G * math.sqrt(1.0 + 1.0 / MU**2)
SIDE = [[-0.025, 0.0, 0.03], [0.025, 0.0, 0.03]]


@pytest.fixture(scope="module")
def box(box_path):
    return graspd.Mesh.load(box_path)


def test_contact_pair_closed_form(box):
    [s] = graspd.score(box, np.array([SIDE]), metrics=["force_closure", "gravity_resistance"])
    assert s.index == 0
    assert s.force_closure is True
    assert s.gravity_resistance == pytest.approx(HOLD, rel=1e-6)
    assert s.normals_from == "mesh"
    np.testing.assert_allclose(s.normals, [[-1, 0, 0], [1, 0, 0]], atol=1e-9)
    assert s.ferrari_canny is None and s.robust_force_closure is None  # not asked for
    assert {"force_closure", "gravity_resistance"} <= set(s.timing_s)


def test_exact_cone_and_given_normals(box):
    [s] = graspd.score(
        box, SIDE, normals=[[-1, 0, 0], [1, 0, 0]], metrics=[graspd.Metric.GRAVITY_RESISTANCE], cone="exact"
    )
    assert s.normals_from == "input"
    assert s.gravity_resistance == pytest.approx(HOLD, rel=1e-6)


def test_tip_pose_closes_the_pads(box):
    com = box.report().center_of_mass
    tip = np.eye(4)
    tip[:3, :3] = np.diag([-1.0, 1.0, -1.0])  # y closes along world y, z points down
    tip[:3, 3] = com
    [s] = graspd.score(box, tip, openings=0.05, metrics=["force_closure", "gravity_resistance"])
    assert s.normals_from == "closing_fingers"
    # The Sawyer pads close on y = ±2 cm, their band's middle at z = 4.4 cm (as the core's
    # score example derives).
    np.testing.assert_allclose(np.abs(s.contacts[:, 1]), [0.02, 0.02], atol=1e-6)
    np.testing.assert_allclose(s.contacts[:, 2], [0.044, 0.044], atol=1e-6)
    assert s.gravity_resistance == pytest.approx(HOLD, rel=1e-6)
    np.testing.assert_allclose(s.tip_pose, tip, atol=1e-12)
    assert s.opening == 0.05


def test_batch_in_order_with_a_bad_grasp(box):
    grasps = np.array([SIDE, [[0, 0, 0.03], [0, 0, 0.03]], [[0, -0.02, 0.03], [0, 0.02, 0.03]]])
    with pytest.raises(graspd.InvalidArgument) as e:
        graspd.score(box, grasps, metrics=["force_closure"])
    assert e.value.field == "grasps[1]" and "coincide" in e.value.message
    out = graspd.score(box, grasps, metrics=["force_closure"], on_error="return")
    assert [type(r) for r in out] == [graspd.GraspScore, graspd.InvalidArgument, graspd.GraspScore]
    assert [out[0].index, out[2].index] == [0, 2]
    assert out[0].force_closure and out[2].force_closure


def test_seeded_monte_carlo_is_repeatable_and_seeded_per_grasp(box):
    kw = dict(metrics=["robust_force_closure", "ferrari_canny"], samples=300)
    a = graspd.score(box, np.array([SIDE, SIDE]), seed=7, **kw)
    b = graspd.score(box, np.array([SIDE]), seed=7, **kw)
    c = graspd.score(box, np.array([SIDE]), seed=8, **kw)
    assert 0.0 < a[0].robust_force_closure <= 1.0
    # Grasp i of a batch draws with seed + i (as on every door): the same grasp at the same
    # place scores the same, and the second grasp of a batch as a lone grasp with seed + 1.
    assert a[0].robust_force_closure == b[0].robust_force_closure
    assert a[1].robust_force_closure == c[0].robust_force_closure
    assert a[0].ferrari_canny == b[0].ferrari_canny
    assert a[0].raw["robust_force_closure"]["samples"] == 300


def test_planned_grasps_can_be_scored_again(pawn_path):
    pawn = graspd.Mesh.load(pawn_path)
    plan = graspd.plan(pawn, "franka-hand", candidates=100, top=2, seed=0)
    scores = graspd.score(pawn, plan.grasps, metrics=["force_closure"], gripper="franka-hand")
    assert len(scores) == len(plan.grasps)
    for s, g in zip(scores, plan.grasps):
        np.testing.assert_allclose(s.tip_pose, g.tip_pose, rtol=1e-9, atol=1e-12)
        assert s.collision is not None and s.collision["collides"] is False


def test_no_grip_force_limit_is_json_null(box):
    [limited] = graspd.score(box, [SIDE], ["gravity_resistance"])
    [free] = graspd.score(box, [SIDE], ["gravity_resistance"], settings={"grip_force_limit": None})
    assert limited.raw["gravity"]["holds"] is True
    assert free.raw["gravity"].get("holds") is None
    assert free.gravity_resistance == limited.gravity_resistance
