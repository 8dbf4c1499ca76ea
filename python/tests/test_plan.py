"""Planning in-process on the sample pawn: seeded, identical to the CLI's, events, the GIL."""

from __future__ import annotations

import json
import subprocess
import threading
import time

import numpy as np
import pytest

import graspd
from conftest import strip_timings

REQ = dict(candidates=200, top=3, seed=3, score={"seed": 3})


@pytest.fixture(scope="module")
def pawn(pawn_path):
    return graspd.Mesh.load(pawn_path)


def test_plan_shape(pawn):
    plan = graspd.plan(pawn, "franka-hand", **REQ)
    assert len(plan) == 3 and plan.reason is None and plan.message is None
    assert plan.metric == "lift_probability" and not plan.cancelled
    assert plan.gripper["name"] == "franka-hand"
    assert [g.rank for g in plan] == [1, 2, 3]
    assert plan[0].score >= plan[1].score >= plan[2].score
    for g in plan:
        assert g.contacts.shape == (2, 3) and g.normals.shape == (2, 3) and g.tip_pose.shape == (4, 4)
        assert g.contact_distance == pytest.approx(np.linalg.norm(g.contacts[1] - g.contacts[0]))
        assert plan.gripper["min_opening"] <= g.contact_distance <= g.opening <= plan.gripper["max_opening"]
        np.testing.assert_allclose(g.tip_pose[:3, 3], g.position)
        np.testing.assert_allclose(g.tip_pose[:3, 2], g.approach_direction, atol=1e-12)
        assert g.metric("force_closure") is True
        assert 0.0 <= g.metric("lift_probability") <= 1.0
        assert g.metric(graspd.Metric.ROBUST_FORCE_CLOSURE) == g.metrics["robust_force_closure"]["p"]
    assert plan.stats["scored"] == 200


def test_robot_output(pawn):
    plan = graspd.plan(pawn, "franka-hand", **REQ)
    assert plan.frame_id == "pawn"  # the file's name, as the CLI names it
    for g in plan:
        r = g.robot
        assert r is not None, "the planner gives each grasp a robot output"
        assert r.frame_id == "pawn" and r.hand_frame == "panda_hand"
        assert r.hand_pose.position.shape == (3,) and r.hand_pose.orientation.shape == (4,)
        assert np.linalg.norm(r.hand_pose.orientation) == pytest.approx(1.0)
        # The pre-grasp pose is the hand pose backed off along the approach.
        back = r.hand_pose.position - r.approach.desired_distance * r.approach.direction
        np.testing.assert_allclose(r.pre_grasp_pose.position, back, atol=1e-9)
        np.testing.assert_allclose(r.approach.direction, g.approach_direction, atol=1e-9)
        # The hand frame shares the tip frame's orientation.
        np.testing.assert_allclose(r.hand_pose.matrix()[:3, :3], g.tip_pose[:3, :3], atol=1e-9)
        assert r.grasp_posture.joint_names == r.pre_grasp_posture.joint_names
        assert len(r.grasp_posture.positions) == len(r.grasp_posture.joint_names) == 2
        assert np.all(r.grasp_posture.positions <= r.pre_grasp_posture.positions)
        assert r.grip_force > 0
    framed = graspd.plan(pawn, "franka-hand", robot={"frame_id": "table_object"}, **REQ)
    assert framed.frame_id == "table_object" and framed[0].robot.frame_id == "table_object"


def test_seeded_plan_is_identical_twice(pawn):
    a = graspd.plan(pawn, "franka-hand", **REQ)
    b = graspd.plan(pawn, "franka-hand", **REQ)
    assert strip_timings(a.raw) == strip_timings(b.raw)
    c = graspd.plan(pawn, "franka-hand", **dict(REQ, seed=4))
    assert strip_timings(a.raw["grasps"]) != strip_timings(c.raw["grasps"])


def test_identical_to_the_cli(pawn, pawn_path, graspd_bin):
    cli = subprocess.run(
        [graspd_bin, "plan", "--mesh", str(pawn_path), "--gripper", "franka-hand", "--candidates", "200",
         "--top", "3", "--seed", "3", "--json"],
        check=True, capture_output=True, text=True,
    )
    ours = graspd.plan(pawn, "franka-hand", **REQ)
    assert strip_timings(json.loads(cli.stdout)) == strip_timings(ours.raw)


def test_gripper_choices(pawn):
    full = graspd.gripper("franka-hand")
    assert full["name"] == "franka-hand" and 0 < full["max_opening"] < 1
    narrow = graspd.plan(pawn, {"name": "franka-hand", "max_opening": 0.045}, candidates=100, top=2, seed=0)
    assert narrow.gripper["max_opening"] == 0.045
    assert all(g.opening <= 0.045 + 1e-12 for g in narrow)
    custom = dict(full, name="my-hand")
    mine = graspd.plan(pawn, custom, candidates=100, top=2, seed=0)
    assert mine.gripper["name"] == "my-hand"
    preset = graspd.plan(pawn, "franka-hand", candidates=100, top=2, seed=0)
    assert [g.raw["tip_pose"] for g in mine] == [g.raw["tip_pose"] for g in preset]


def test_empty_plan_says_why():
    big = graspd.Mesh.from_arrays(
        np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]]) * 0.5,
        [[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4], [2, 3, 7], [2, 7, 6], [1, 2, 6],
         [1, 6, 5], [0, 4, 7], [0, 7, 3]],
    )
    plan = graspd.plan(big, "franka-hand", candidates=50)
    assert len(plan) == 0
    assert plan.reason in ("no_candidates_in_reach", "none_in_force_closure")
    # The sentence says why, with the sizes.
    assert "more than twice the gripper's largest opening" in plan.message


def test_events(pawn):
    events = []
    plan = graspd.plan(pawn, "franka-hand", on_event=events.append, **REQ)
    grasps = [e for e in events if isinstance(e, graspd.PlannedGrasp)]
    progress = [e for e in events if isinstance(e, graspd.PlanProgress)]
    assert [g.rank for g in grasps] == [1, 2, 3]
    assert [g.raw for g in grasps] == [g.raw for g in plan]
    assert {p.phase for p in progress} >= {"sampled", "scored"}
    assert all(0 <= p.done <= p.total for p in progress)


def test_a_raising_callback_stops_the_plan(pawn):
    class Stop(Exception):
        pass

    def cb(event):
        raise Stop

    t = time.perf_counter()
    with pytest.raises(Stop):
        graspd.plan(pawn, "franka-hand", candidates=5000, top=3, on_event=cb)
    assert time.perf_counter() - t < 10


def test_the_gil_is_released_while_planning(pawn):
    """Plans in one thread while this thread keeps running Python: with the GIL held for each
    plan, this loop would advance only between plans (a tick or two each), not throughout."""
    done = threading.Event()
    result = {}

    def work():
        # Plans until a quarter of a second has passed, however fast one plan is.
        plans, start = [], time.perf_counter()
        while time.perf_counter() - start < 0.25:
            plans.append(graspd.plan(pawn, "franka-hand", candidates=400, top=3, seed=len(plans)))
        result["plans"] = plans
        done.set()

    th = threading.Thread(target=work)
    ticks = 0
    th.start()
    start = time.perf_counter()
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    elapsed = time.perf_counter() - start
    th.join()
    plans = result["plans"]
    assert plans and all(len(p) == 3 for p in plans)
    assert elapsed >= 0.25
    # About one tick per 1 ms sleep (fewer on a loaded machine): the loop ran throughout the
    # plans; with the GIL held for each plan it would have ticked once or twice per plan.
    assert ticks > 4 * len(plans) + 10 and ticks > elapsed / 0.001 * 0.1, (ticks, len(plans), elapsed)


def test_plans_in_two_threads_match_sequential(pawn):
    seq = [graspd.plan(pawn, "franka-hand", candidates=100, top=2, seed=s) for s in (0, 1)]
    out = [None, None]

    def run(i):
        out[i] = graspd.plan(pawn, "franka-hand", candidates=100, top=2, seed=i)

    ts = [threading.Thread(target=run, args=(i,)) for i in (0, 1)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    assert [strip_timings(p.raw) for p in out] == [strip_timings(p.raw) for p in seq]


def test_plan_takes_a_path(pawn_path):
    plan = graspd.plan(str(pawn_path), candidates=50, top=1, seed=0)
    assert plan.gripper["name"] == "sawyer" and len(plan) == 1
