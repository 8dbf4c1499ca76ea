"""ROS 2 message dicts of planned grasps, without any ROS dependency.

The functions return plain dicts whose keys are exactly the field names of the ROS 2
messages (``moveit_msgs/msg/Grasp``, ``geometry_msgs/msg/PoseStamped``,
``geometry_msgs/msg/PoseArray``), nested as the messages are, so that a node fills real
messages with ``rosidl_runtime_py.set_message_fields(msg, d)`` (see
examples/ros2/graspd_grasps_node.py). Units are ROS's: metres, quaternions (x, y, z, w),
seconds + nanoseconds, newtons.
"""

from __future__ import annotations

import math
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Union

import numpy as np

from .types import FingerPosture, HandMotion, Plan, PlannedGrasp, Pose

__all__ = [
    "MOVEIT_GRASP_FIELDS",
    "POSE_STAMPED_FIELDS",
    "to_moveit_grasp",
    "to_pose_stamped",
    "to_pose_array",
]

MOVEIT_GRASP_FIELDS = (
    "id",
    "pre_grasp_posture",
    "grasp_posture",
    "grasp_pose",
    "grasp_quality",
    "pre_grasp_approach",
    "post_grasp_retreat",
    "post_place_retreat",
    "max_contact_force",
    "allowed_touch_objects",
)
"""The fields of moveit_msgs/msg/Grasp, in its order."""

POSE_STAMPED_FIELDS = ("header", "pose")
"""The fields of geometry_msgs/msg/PoseStamped."""

PoseLike = Union[Pose, Mapping[str, Any], np.ndarray, Sequence[Sequence[float]]]
"""A :class:`~graspd.types.Pose`, a dict {"position": [x, y, z], "orientation": [x, y, z, w]}
(the core's robot JSON) or a 4x4 matrix."""


def _stamp(stamp: Optional[Union[float, Mapping[str, int]]]) -> Dict[str, int]:
    """builtin_interfaces/Time from seconds (float) or a {sec, nanosec} dict (default 0: "the
    latest available transform" to tf2)."""
    if stamp is None:
        return {"sec": 0, "nanosec": 0}
    if isinstance(stamp, Mapping):
        return {"sec": int(stamp["sec"]), "nanosec": int(stamp["nanosec"])}
    return _duration(float(stamp))


def _duration(seconds: float) -> Dict[str, int]:
    sec = math.floor(seconds)
    return {"sec": int(sec), "nanosec": int(round((seconds - sec) * 1e9))}


def _header(frame_id: str, stamp: Any = None) -> Dict[str, Any]:
    return {"stamp": _stamp(stamp), "frame_id": str(frame_id)}


def _pose(pose: PoseLike) -> Pose:
    if isinstance(pose, Pose):
        return pose
    if isinstance(pose, Mapping):
        return Pose.from_dict(pose)
    return Pose.from_matrix(pose)


def _pose_msg(pose: PoseLike) -> Dict[str, Any]:
    """geometry_msgs/Pose."""
    p = _pose(pose)
    x, y, z = (float(v) for v in p.position)
    qx, qy, qz, qw = (float(v) for v in p.orientation)
    return {"position": {"x": x, "y": y, "z": z}, "orientation": {"x": qx, "y": qy, "z": qz, "w": qw}}


def to_pose_stamped(pose: PoseLike, frame_id: str, stamp: Any = None) -> Dict[str, Any]:
    """A geometry_msgs/msg/PoseStamped dict of ``pose`` (a Pose, a robot-JSON pose dict or a
    4x4 matrix; m) in ``frame_id``; ``stamp`` seconds or {sec, nanosec} (default 0)."""
    return {"header": _header(frame_id, stamp), "pose": _pose_msg(pose)}


def _posture(p: FingerPosture, frame_id: str, seconds: float, stamp: Any) -> Dict[str, Any]:
    """trajectory_msgs/JointTrajectory with one point reached at ``seconds``."""
    return {
        "header": _header(frame_id, stamp),
        "joint_names": list(p.joint_names),
        "points": [
            {
                "positions": [float(v) for v in p.positions],
                "velocities": [],
                "accelerations": [],
                "effort": [],
                "time_from_start": _duration(seconds),
            }
        ],
    }


def _translation(m: HandMotion, frame_id: str, stamp: Any) -> Dict[str, Any]:
    """moveit_msgs/GripperTranslation."""
    x, y, z = (float(v) for v in m.direction)
    return {
        "direction": {"header": _header(frame_id, stamp), "vector": {"x": x, "y": y, "z": z}},
        "desired_distance": float(m.desired_distance),
        "min_distance": float(m.min_distance),
    }


def _frame(grasp: PlannedGrasp, plan: Optional[Plan], frame_id: Optional[str]) -> str:
    if frame_id:
        return frame_id
    if grasp.robot is not None and grasp.robot.frame_id:
        return grasp.robot.frame_id
    if plan is not None and plan.frame_id:
        return plan.frame_id
    return "mesh"


def to_moveit_grasp(
    grasp: PlannedGrasp,
    plan: Optional[Plan] = None,
    *,
    id: Optional[str] = None,
    frame_id: Optional[str] = None,
    posture_time: float = 0.5,
    allowed_touch_objects: Optional[Iterable[str]] = None,
    stamp: Any = None,
) -> Dict[str, Any]:
    """A moveit_msgs/msg/Grasp dict of a planned grasp (its ``robot`` output): the hand pose
    as ``grasp_pose``, the approach and the retreat (``post_place_retreat`` is the approach
    reversed, back out along it), the finger joints open and closed (each reached after
    ``posture_time`` s), ``grasp_quality`` the planner's score and ``max_contact_force`` the
    grip force (N). The frame is ``frame_id``, else the grasp's, else the plan's. ``id``
    defaults to "FRAME/RANK"; ``allowed_touch_objects``: the collision-object ids the hand may
    touch (default the frame's name, the object's own id when the object is published under
    it), as the README's "From a grasp to a robot" maps them. ``stamp``: every header's time
    (seconds or {sec, nanosec}; default 0, "the latest transform" to tf2)."""
    robot = grasp.robot
    if robot is None:
        raise ValueError(
            "this planned grasp has no robot output (a graspd older than its robot field?): "
            "to_moveit_grasp needs grasp.robot"
        )
    frame = _frame(grasp, plan, frame_id)
    back = HandMotion(
        direction=-robot.approach.direction,
        desired_distance=robot.approach.desired_distance,
        min_distance=robot.approach.min_distance,
    )
    return {
        "id": id if id is not None else f"{frame}/{grasp.rank}",
        "pre_grasp_posture": _posture(robot.pre_grasp_posture, frame, posture_time, stamp),
        "grasp_posture": _posture(robot.grasp_posture, frame, posture_time, stamp),
        "grasp_pose": to_pose_stamped(robot.hand_pose, frame, stamp),
        "grasp_quality": float(grasp.score),
        "pre_grasp_approach": _translation(robot.approach, frame, stamp),
        "post_grasp_retreat": _translation(robot.retreat, frame, stamp),
        "post_place_retreat": _translation(back, frame, stamp),
        "max_contact_force": float(robot.grip_force),
        "allowed_touch_objects": [frame] if allowed_touch_objects is None else [str(o) for o in allowed_touch_objects],
    }


def to_pose_array(
    grasps: Union[Plan, Iterable[PlannedGrasp]],
    frame_id: Optional[str] = None,
    which: str = "hand_pose",
    stamp: Any = None,
) -> Dict[str, Any]:
    """A geometry_msgs/msg/PoseArray dict of the grasps' poses: ``which`` is "hand_pose"
    (the hand frame, from the robot output), "pre_grasp_pose" or "tip_pose" (the tip frame
    at the grasp centre); ``stamp`` as in :func:`to_moveit_grasp`."""
    plan = grasps if isinstance(grasps, Plan) else None
    items: List[PlannedGrasp] = list(grasps)
    frame = frame_id or (_frame(items[0], plan, None) if items else (plan.frame_id if plan else None) or "mesh")
    poses = []
    for g in items:
        if which == "tip_pose":
            poses.append(_pose_msg(g.tip_pose))
        else:
            if g.robot is None:
                raise ValueError(f"grasp {g.rank} has no robot output for {which}")
            poses.append(_pose_msg(getattr(g.robot, which)))
    return {"header": _header(frame, stamp), "poses": poses}
