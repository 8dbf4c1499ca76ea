"""graspd: grasp planning for two-finger parallel-jaw grippers.

In-process (graspd-core through PyO3; the GIL is released while it computes)::

    import graspd
    mesh = graspd.Mesh.load("meshes/pawn.obj")            # units="mm" for a file in mm
    plan = graspd.plan(mesh, "franka-hand", top=3, seed=0)
    g = plan.grasps[0]
    print(g.robot.hand_pose.position, g.robot.grasp_posture.positions)

Against a running server (gRPC; stubs generated at build time from proto/)::

    with graspd.Client("127.0.0.1:50051") as c:
        m = c.upload("meshes/pawn.obj")
        plan = c.plan(m.id, "franka-hand", top=3).result()

:mod:`graspd.ros` turns planned grasps into moveit_msgs/Grasp and PoseStamped dicts.
Units are SI: metres, kilograms, newtons, radians, seconds.
"""

from __future__ import annotations

from typing import Any

from . import ros
from ._native import CORE_VERSION
from .core import PRESETS, Mesh, gripper, plan, score
from .errors import (
    Cancelled,
    DeadlineExceeded,
    GraspdError,
    GraspdIOError,
    InternalError,
    InvalidArgument,
    MeshError,
    NotFound,
    Overloaded,
    TooLarge,
    Unauthenticated,
    Unavailable,
)
from .types import (
    FingerPosture,
    GraspScore,
    HandMotion,
    MeshInfo,
    MeshReport,
    Metric,
    Plan,
    PlannedGrasp,
    PlanProgress,
    Pose,
    RobotGrasp,
)

__version__ = "0.1.0"

__all__ = [
    "CORE_VERSION",
    "PRESETS",
    "Client",
    "Mesh",
    "gripper",
    "plan",
    "score",
    "ros",
    "Metric",
    "MeshReport",
    "MeshInfo",
    "GraspScore",
    "Plan",
    "PlannedGrasp",
    "PlanProgress",
    "Pose",
    "HandMotion",
    "FingerPosture",
    "RobotGrasp",
    "GraspdError",
    "InvalidArgument",
    "MeshError",
    "TooLarge",
    "NotFound",
    "GraspdIOError",
    "Overloaded",
    "DeadlineExceeded",
    "Cancelled",
    "Unavailable",
    "Unauthenticated",
    "InternalError",
]


def __getattr__(name: str) -> Any:
    # The client imports grpc and the generated stubs: only when asked for.
    if name == "Client":
        from .client import Client

        return Client
    raise AttributeError(f"module 'graspd' has no attribute {name!r}")
