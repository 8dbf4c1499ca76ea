"""The ROS helpers: moveit_msgs/Grasp and geometry_msgs/PoseStamped dicts, field by field."""

from __future__ import annotations

import math

import numpy as np
import pytest

import graspd
from graspd import ros

# The ROS 2 message definitions these dicts mirror (field names, nesting).
HEADER = {"stamp", "frame_id"}
TIME = {"sec", "nanosec"}
POSE = {"position", "orientation"}
POINT = {"x", "y", "z"}
QUAT = {"x", "y", "z", "w"}
TRAJECTORY = {"header", "joint_names", "points"}
TRAJECTORY_POINT = {"positions", "velocities", "accelerations", "effort", "time_from_start"}
GRIPPER_TRANSLATION = {"direction", "desired_distance", "min_distance"}
VECTOR3_STAMPED = {"header", "vector"}
GRASP = [
    "id", "pre_grasp_posture", "grasp_posture", "grasp_pose", "grasp_quality", "pre_grasp_approach",
    "post_grasp_retreat", "post_place_retreat", "max_contact_force", "allowed_touch_objects",
]

# A planned grasp as the core writes it, with the robot output's documented shape: a hand
# 0.1 m above a grasp centre at (0.01, 0.02, 0.05), approaching straight down (tip z = -z).
ROBOT = {
    "frame_id": "object",
    "hand_frame": "panda_hand",
    "hand_pose": {"position": [0.01, 0.02, 0.15], "orientation": [1.0, 0.0, 0.0, 0.0]},
    "pre_grasp_pose": {"position": [0.01, 0.02, 0.2], "orientation": [1.0, 0.0, 0.0, 0.0]},
    "approach": {"direction": [0.0, 0.0, -1.0], "desired_distance": 0.05, "min_distance": 0.025},
    "retreat": {"direction": [0.0, 0.0, 1.0], "desired_distance": 0.1, "min_distance": 0.05},
    "pre_grasp_posture": {"joint_names": ["j1", "j2"], "positions": [0.03, 0.03]},
    "grasp_posture": {"joint_names": ["j1", "j2"], "positions": [0.02, 0.02]},
    "grip_force": 70.0,
}
TIP = [[1, 0, 0, 0.01], [0, -1, 0, 0.02], [0, 0, -1, 0.05], [0, 0, 0, 1]]
GRASP_DICT = {
    "rank": 2, "candidate": 7, "score": 0.75, "contacts": [[0.01, 0.0, 0.05], [0.01, 0.04, 0.05]],
    "normals": [[0, -1, 0], [0, 1, 0]], "contact_distance": 0.04, "opening": 0.05, "tip_pose": TIP,
    "position": [0.01, 0.02, 0.05], "quaternion": [1.0, 0.0, 0.0, 0.0], "approach_direction": [0, 0, -1],
    "approach_angle": 0.0, "clearance_margin": 0.3, "valid_fraction": 0.5, "metrics": {},
    "pad_faces": [-0.02, 0.02], "gripper_boxes": [], "failed_checks": [], "robot": ROBOT,
}


def check_header(h, frame):
    assert set(h) == HEADER and set(h["stamp"]) == TIME and h["frame_id"] == frame


def check_pose(p):
    assert set(p) == POSE and set(p["position"]) == POINT and set(p["orientation"]) == QUAT


def check_grasp_msg(m, frame):
    assert list(m) == GRASP == list(ros.MOVEIT_GRASP_FIELDS)
    for k in ("pre_grasp_posture", "grasp_posture"):
        t = m[k]
        assert set(t) == TRAJECTORY
        check_header(t["header"], frame)
        [pt] = t["points"]
        assert set(pt) == TRAJECTORY_POINT and set(pt["time_from_start"]) == TIME
        assert len(pt["positions"]) == len(t["joint_names"])
    assert set(m["grasp_pose"]) == set(ros.POSE_STAMPED_FIELDS)
    check_header(m["grasp_pose"]["header"], frame)
    check_pose(m["grasp_pose"]["pose"])
    for k in ("pre_grasp_approach", "post_grasp_retreat", "post_place_retreat"):
        g = m[k]
        assert set(g) == GRIPPER_TRANSLATION and set(g["direction"]) == VECTOR3_STAMPED
        check_header(g["direction"]["header"], frame)
        assert set(g["direction"]["vector"]) == POINT
        assert 0 <= g["min_distance"] <= g["desired_distance"]
    assert isinstance(m["id"], str) and isinstance(m["allowed_touch_objects"], list)
    assert isinstance(m["grasp_quality"], float) and isinstance(m["max_contact_force"], float)


def test_moveit_grasp_of_a_known_grasp():
    g = graspd.PlannedGrasp(GRASP_DICT)
    m = ros.to_moveit_grasp(g, allowed_touch_objects=["pawn"])
    check_grasp_msg(m, "object")
    assert m["id"] == "object/2" and m["grasp_quality"] == 0.75 and m["max_contact_force"] == 70.0
    assert m["allowed_touch_objects"] == ["pawn"]
    assert m["grasp_pose"]["pose"] == {
        "position": {"x": 0.01, "y": 0.02, "z": 0.15}, "orientation": {"x": 1.0, "y": 0.0, "z": 0.0, "w": 0.0}}
    assert m["pre_grasp_approach"] == {
        "direction": {"header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": "object"},
                      "vector": {"x": 0.0, "y": 0.0, "z": -1.0}},
        "desired_distance": 0.05, "min_distance": 0.025}
    assert m["post_grasp_retreat"]["direction"]["vector"] == {"x": 0.0, "y": 0.0, "z": 1.0}
    assert m["post_place_retreat"]["direction"]["vector"] == {"x": -0.0, "y": -0.0, "z": 1.0}
    assert m["pre_grasp_posture"]["joint_names"] == ["j1", "j2"]
    assert m["pre_grasp_posture"]["points"][0]["positions"] == [0.03, 0.03]
    assert m["grasp_posture"]["points"][0]["positions"] == [0.02, 0.02]
    assert m["grasp_posture"]["points"][0]["time_from_start"] == {"sec": 0, "nanosec": 500_000_000}
    m2 = ros.to_moveit_grasp(g, id="g", frame_id="world", posture_time=1.25)
    check_grasp_msg(m2, "world")
    assert m2["allowed_touch_objects"] == ["world"]
    assert m2["id"] == "g" and m2["grasp_posture"]["points"][0]["time_from_start"] == {"sec": 1, "nanosec": 250_000_000}


def test_pose_stamped_from_each_kind_of_pose():
    want = {
        "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": "f"},
        "pose": {"position": {"x": 0.01, "y": 0.02, "z": 0.05}, "orientation": {"x": 1.0, "y": 0.0, "z": 0.0, "w": 0.0}},
    }
    assert ros.to_pose_stamped({"position": [0.01, 0.02, 0.05], "orientation": [1, 0, 0, 0]}, "f") == want
    got = ros.to_pose_stamped(np.array(TIP, dtype=float), "f")
    assert list(got) == list(ros.POSE_STAMPED_FIELDS)
    assert got["pose"]["position"] == want["pose"]["position"]
    q = got["pose"]["orientation"]
    assert [q["x"], q["y"], q["z"], q["w"]] == pytest.approx([1, 0, 0, 0])
    stamped = ros.to_pose_stamped(graspd.Pose.from_dict(ROBOT["hand_pose"]), "f", stamp=12.5)
    assert stamped["header"]["stamp"] == {"sec": 12, "nanosec": 500_000_000}


def test_quaternions_round_trip():
    rng = np.random.default_rng(0)
    for _ in range(50):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        m = graspd.Pose(position=np.zeros(3), orientation=q).matrix()
        back = graspd.Pose.from_matrix(m).orientation
        assert np.allclose(back, q) or np.allclose(back, -q)
        assert np.allclose(m[:3, :3] @ m[:3, :3].T, np.eye(3))


def test_a_real_plan(pawn_path):
    plan = graspd.plan(graspd.Mesh.load(pawn_path), "franka-hand", candidates=100, top=2, seed=0)
    assert all(g.robot is not None for g in plan)
    for g in plan:
        m = ros.to_moveit_grasp(g, plan)
        check_grasp_msg(m, "pawn")
        assert m["id"] == f"pawn/{g.rank}" and m["allowed_touch_objects"] == ["pawn"]
        assert m["grasp_quality"] == g.score and m["max_contact_force"] == g.robot.grip_force
        p = m["grasp_pose"]["pose"]["position"]
        assert [p["x"], p["y"], p["z"]] == g.robot.hand_pose.position.tolist()
        assert m["grasp_posture"]["joint_names"] == ["panda_finger_joint1", "panda_finger_joint2"]
    arr = ros.to_pose_array(plan)
    assert set(arr) == {"header", "poses"} and arr["header"]["frame_id"] == "pawn" and len(arr["poses"]) == 2
    for p in arr["poses"]:
        check_pose(p)
    tips = ros.to_pose_array(plan, which="tip_pose")
    assert tips["poses"][0]["position"]["z"] == pytest.approx(plan[0].position[2])
    q = tips["poses"][0]["orientation"]
    assert math.isclose(sum(v * v for v in q.values()), 1.0)


def test_a_grasp_without_robot_output():
    d = dict(GRASP_DICT)
    del d["robot"]
    g = graspd.PlannedGrasp(d)
    assert g.robot is None
    with pytest.raises(ValueError):
        ros.to_moveit_grasp(g)
