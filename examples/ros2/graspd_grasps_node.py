#!/usr/bin/env python3
"""A ROS 2 node that plans grasps with a running graspd server and publishes them for MoveIt.

It uploads a mesh (or uses a stored one), streams a plan over gRPC with the graspd Python
package's Client (``pip install ./python``), converts each planned grasp with
``graspd.ros.to_moveit_grasp`` and publishes:

* ``~/grasps`` (moveit_msgs/msg/Grasp): one message per grasp, best first, each as soon as the
  planner has fixed it;
* ``~/grasp_poses`` (geometry_msgs/msg/PoseArray): the hand poses of the whole plan;
* ``~/best_grasp_pose`` (geometry_msgs/msg/PoseStamped): the best grasp's hand pose.

All three are latched (transient local), so a pick pipeline started later still gets them.
Every pose is in the frame ``frame_id``: publish the object's pose under that TF frame (and
use it as the object's collision-object id, which the grasps allow the hand to touch).

Parameters: ``address`` (graspd gRPC, default 127.0.0.1:50051), ``api_key``, ``mesh`` (a
file to upload) or ``mesh_id`` (a stored mesh), ``units`` (of the file: m, mm, cm, in),
``gripper`` (sawyer, robotiq-2f85, franka-hand), ``top``, ``candidates``, ``seed``,
``frame_id`` (default "object"), ``period`` (s between plans; 0 plans once).

    ros2 run ... or: python3 examples/ros2/graspd_grasps_node.py --ros-args \\
        -p mesh:=meshes/pawn.obj -p gripper:=franka-hand -p frame_id:=pawn

Needs rclpy, moveit_msgs, geometry_msgs and rosidl_runtime_py (a sourced ROS 2 install); not
run by the test suite (python/tests/test_ros.py checks the dicts' field names instead).
"""

from __future__ import annotations

import sys

import rclpy
from geometry_msgs.msg import PoseArray, PoseStamped
from moveit_msgs.msg import Grasp
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile
from rosidl_runtime_py.set_message import set_message_fields

import graspd
from graspd import ros


class GraspdGraspsNode(Node):
    def __init__(self) -> None:
        super().__init__("graspd_grasps")
        p = self.declare_parameter
        self.address = p("address", "127.0.0.1:50051").value
        api_key = p("api_key", "").value
        self.mesh_path = p("mesh", "").value
        self.mesh_id = p("mesh_id", "").value
        self.units = p("units", "m").value
        self.gripper = p("gripper", "franka-hand").value
        self.top = int(p("top", 5).value)
        self.candidates = int(p("candidates", 1000).value)
        self.seed = int(p("seed", 0).value)
        self.frame_id = p("frame_id", "object").value
        period = float(p("period", 0.0).value)

        latched = QoSProfile(depth=max(self.top, 1), durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.grasps_pub = self.create_publisher(Grasp, "~/grasps", latched)
        last = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.poses_pub = self.create_publisher(PoseArray, "~/grasp_poses", last)
        self.best_pub = self.create_publisher(PoseStamped, "~/best_grasp_pose", last)
        self.client = graspd.Client(self.address, api_key=api_key or None, timeout=300)

        self.plan_and_publish()
        if period > 0:
            self.create_timer(period, self.plan_and_publish)

    def _stamp(self) -> dict:
        t = self.get_clock().now().to_msg()
        return {"sec": t.sec, "nanosec": t.nanosec}

    def _mesh(self) -> str:
        if self.mesh_id:
            return self.mesh_id
        if not self.mesh_path:
            raise ValueError("set the parameter mesh (a file to upload) or mesh_id (a stored mesh)")
        info = self.client.upload(self.mesh_path, units=self.units)
        for w in info.report.warnings:
            self.get_logger().warning(f"mesh: {w}")
        self.mesh_id = info.id
        return info.id

    def plan_and_publish(self) -> None:
        plan = None
        try:
            stream = self.client.plan(
                self._mesh(), self.gripper, top=self.top, candidates=self.candidates, seed=self.seed,
                robot={"frame_id": self.frame_id},
            )
            for event in stream:
                if isinstance(event, graspd.PlannedGrasp):
                    msg = Grasp()
                    set_message_fields(msg, ros.to_moveit_grasp(event, stamp=self._stamp()))
                    self.grasps_pub.publish(msg)
                    self.get_logger().info(
                        f"grasp {event.rank}: score {event.score:.3f}, opening {event.opening * 1e3:.1f} mm")
                elif isinstance(event, graspd.Plan):
                    plan = event
            if plan is None or not plan.grasps:
                self.get_logger().warning(f"no grasp: {plan.message if plan else 'the stream ended early'}")
                return
            poses = PoseArray()
            set_message_fields(poses, ros.to_pose_array(plan, stamp=self._stamp()))
            self.poses_pub.publish(poses)
            best = PoseStamped()
            set_message_fields(best, ros.to_pose_stamped(plan.grasps[0].robot.hand_pose, plan.frame_id, stamp=self._stamp()))
            self.best_pub.publish(best)
            self.get_logger().info(f"published {len(plan.grasps)} grasps in frame {plan.frame_id}")
        except graspd.GraspdError as e:
            where = f" ({e.field})" if e.field else ""
            self.get_logger().error(f"graspd {e.kind}{where}: {e.message}")


def main(argv=None) -> int:
    rclpy.init(args=argv)
    node = GraspdGraspsNode()
    try:
        rclpy.spin(node)
    except KeyboardInterrupt:
        pass
    finally:
        node.client.close()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
