"""Typed views of graspd-core's results, with numpy arrays.

Every object is built from the core's own JSON (in-process) or from the equivalent gRPC
message turned into the same shape (:mod:`graspd.client`), so both doors give identical
objects. Each keeps the dictionary it came from as ``raw``.

Units are SI throughout: metres (m), kilograms (kg), newtons (N), radians (rad), seconds
(s). Poses are 4x4 homogeneous matrices (rotation and translation in m) of the tip frame:
origin at the grasp centre, y the closing axis, z the approach direction (from the gripper
into the object), in the mesh's frame. Quaternions are (x, y, z, w).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from enum import Enum
from typing import Any, Dict, Iterator, List, Mapping, Optional, Sequence, Union

import numpy as np

__all__ = [
    "Metric",
    "MeshReport",
    "MeshInfo",
    "Pose",
    "HandMotion",
    "FingerPosture",
    "RobotGrasp",
    "GraspScore",
    "PlannedGrasp",
    "PlanProgress",
    "Plan",
]


class Metric(str, Enum):
    """A grasp quality metric (its value is the name the core's JSON uses)."""

    FORCE_CLOSURE = "force_closure"
    """Two-contact line test and the general test (bool)."""
    GRAVITY_RESISTANCE = "gravity_resistance"
    """Least total contact force holding the object against gravity (N; lower is better)."""
    FERRARI_CANNY = "ferrari_canny"
    """Sampled Ferrari-Canny (1/N; higher is better)."""
    FERRARI_CANNY_EXACT = "ferrari_canny_exact"
    """Exact L2 Ferrari-Canny, certified (1/N; higher is better)."""
    FERRARI_CANNY_L1 = "ferrari_canny_l1"
    """Ferrari-Canny's L1 epsilon (N, torques times ``torque_scaling``)."""
    WRENCH_VOLUME = "wrench_volume"
    """6-D volume of the L1 wrench hull (N^6)."""
    ROBUST_FORCE_CLOSURE = "robust_force_closure"
    """Probability of force closure under contact (or pose) noise (0 to 1)."""
    LIFT_PROBABILITY = "lift_probability"
    """Probability that the pads close on and lift the object under pose noise (0 to 1)."""

    def __str__(self) -> str:
        return self.value


class _ArrayEq:
    """Equality of dataclasses holding numpy arrays: field by field, arrays element-wise."""

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        for f in fields(self):  # type: ignore[arg-type]
            if not f.compare:
                continue
            a, b = getattr(self, f.name), getattr(other, f.name)
            if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
                if not np.array_equal(a, b):
                    return False
            elif a != b:
                return False
        return True

    __hash__ = None  # type: ignore[assignment]


def _num(x: Any) -> Any:
    """The core writes infinities as the strings "inf" / "-inf"."""
    if isinstance(x, str):
        if x in ("inf", "+inf", "Infinity"):
            return math.inf
        if x in ("-inf", "-Infinity"):
            return -math.inf
        if x == "NaN":
            return math.nan
    return x


def _fix_inf(v: Any) -> Any:
    if isinstance(v, dict):
        return {k: _fix_inf(x) for k, x in v.items()}
    if isinstance(v, list):
        return [_fix_inf(x) for x in v]
    return _num(v)


def _arr(v: Any, shape: Optional[Sequence[int]] = None) -> np.ndarray:
    a = np.asarray(v, dtype=np.float64)
    if shape is not None:
        a = a.reshape(shape)
    a.setflags(write=False)
    return a


def _opt_arr(v: Any, shape: Optional[Sequence[int]] = None) -> Optional[np.ndarray]:
    return None if v is None else _arr(v, shape)


def _headline(raw: Mapping[str, Any], metric: str) -> Any:
    """A metric's one value: the probability of the probability metrics, the number of the
    others, the bool of force closure; ``None`` when not computed."""
    v = raw.get(metric)
    if isinstance(v, dict):
        if "p" in v:
            return _num(v["p"])
        if "value" in v:
            return _num(v["value"])
    return _num(v)


@dataclass(frozen=True, eq=False)
class MeshReport(_ArrayEq):
    """What a repaired mesh is (graspd-core's ``MeshReport``; lengths in m)."""

    triangles: int
    """Triangles after repair."""
    vertices: int
    """Vertices after welding."""
    components: int
    """Edge-connected components."""
    watertight: bool
    """Every edge is shared by exactly two oppositely oriented triangles."""
    bbox_min: np.ndarray
    """Smallest x, y, z of the axis-aligned bounding box (m)."""
    bbox_max: np.ndarray
    """Largest x, y, z (m)."""
    area: float
    """Surface area (m²)."""
    volume: float
    """Enclosed volume (m³; approximate if not watertight)."""
    center_of_mass: np.ndarray
    """Centre of mass for uniform density (m)."""
    inertia: np.ndarray
    """Inertia about the centre of mass per kilogram (m²; times the mass in kg for kg·m²), 3x3."""
    warnings: List[str]
    """What repair changed and anything suspicious (the units warning among them)."""
    raw: Dict[str, Any] = field(repr=False, compare=False)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "MeshReport":
        bb = d["bounding_box"]
        return cls(
            triangles=int(d["triangles"]),
            vertices=int(d["vertices"]),
            components=int(d["components"]),
            watertight=bool(d["watertight"]),
            bbox_min=_arr(bb["min"], (3,)),
            bbox_max=_arr(bb["max"], (3,)),
            area=float(d["area"]),
            volume=float(d["volume"]),
            center_of_mass=_arr(d["center_of_mass"], (3,)),
            inertia=_arr(d["inertia"], (3, 3)),
            warnings=list(d.get("warnings", [])),
            raw=dict(d),
        )

    @property
    def extents(self) -> np.ndarray:
        """Size of the bounding box along x, y, z (m)."""
        return self.bbox_max - self.bbox_min

    @property
    def units_warning(self) -> Optional[str]:
        """The warning that the mesh's size suggests other units (``None`` when its size is
        plausible in metres)."""
        for w in self.warnings:
            if w.startswith("bounding box is"):
                return w
        return None


@dataclass(frozen=True)
class MeshInfo:
    """A mesh stored on a graspd server."""

    id: str
    """Content address: 32 lowercase hex digits."""
    name: str
    """Display name given at upload ("" for none)."""
    format: str
    """The format the bytes were read as (obj, stl, ply, off)."""
    units: str
    """The units the coordinates were converted from (m, mm, cm, in)."""
    size_bytes: int
    """Size of the uploaded file (bytes)."""
    created_unix_ms: int
    """Upload time (ms since the Unix epoch)."""
    report: MeshReport
    """The mesh report."""

    def __str__(self) -> str:
        return self.id


@dataclass(frozen=True, eq=False)
class Pose(_ArrayEq):
    """A pose (geometry_msgs/Pose): ``position`` (m) and ``orientation`` as a unit quaternion
    (x, y, z, w)."""

    position: np.ndarray
    orientation: np.ndarray

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "Pose":
        return cls(position=_arr(d["position"], (3,)), orientation=_arr(d["orientation"], (4,)))

    @classmethod
    def from_matrix(cls, m: Any) -> "Pose":
        """The pose of a 4x4 homogeneous matrix."""
        m = np.asarray(m, dtype=np.float64).reshape(4, 4)
        return cls(position=_arr(m[:3, 3]), orientation=_arr(_quat_from_rotation(m[:3, :3])))

    def matrix(self) -> np.ndarray:
        """The 4x4 homogeneous matrix."""
        x, y, z, w = self.orientation / np.linalg.norm(self.orientation)
        m = np.eye(4)
        m[:3, :3] = [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
        m[:3, 3] = self.position
        return m


def _quat_from_rotation(r: np.ndarray) -> np.ndarray:
    """A unit quaternion (x, y, z, w, w >= 0) of a rotation matrix (Shepperd's method)."""
    t = np.trace(r)
    if t > 0:
        s = 2.0 * math.sqrt(1.0 + t)
        q = [(r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s, 0.25 * s]
    elif r[0, 0] > r[1, 1] and r[0, 0] > r[2, 2]:
        s = 2.0 * math.sqrt(1.0 + r[0, 0] - r[1, 1] - r[2, 2])
        q = [0.25 * s, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s, (r[2, 1] - r[1, 2]) / s]
    elif r[1, 1] > r[2, 2]:
        s = 2.0 * math.sqrt(1.0 + r[1, 1] - r[0, 0] - r[2, 2])
        q = [(r[0, 1] + r[1, 0]) / s, 0.25 * s, (r[1, 2] + r[2, 1]) / s, (r[0, 2] - r[2, 0]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + r[2, 2] - r[0, 0] - r[1, 1])
        q = [(r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, 0.25 * s, (r[1, 0] - r[0, 1]) / s]
    u = np.asarray(q, dtype=np.float64)
    u /= np.linalg.norm(u)
    return -u if u[3] < 0 else u


@dataclass(frozen=True, eq=False)
class HandMotion(_ArrayEq):
    """A straight motion of the hand (moveit_msgs/GripperTranslation): a unit ``direction``
    in the mesh frame, the ``desired_distance`` and the ``min_distance`` that still counts (m)."""

    direction: np.ndarray
    desired_distance: float
    min_distance: float

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "HandMotion":
        return cls(
            direction=_arr(d["direction"], (3,)),
            desired_distance=float(d["desired_distance"]),
            min_distance=float(d["min_distance"]),
        )


@dataclass(frozen=True, eq=False)
class FingerPosture(_ArrayEq):
    """Finger joint positions (m for prismatic joints, rad for revolute ones)."""

    joint_names: List[str]
    positions: np.ndarray

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "FingerPosture":
        return cls(joint_names=list(d["joint_names"]), positions=_arr(d["positions"]))


@dataclass(frozen=True, eq=False)
class RobotGrasp(_ArrayEq):
    """What a robot needs to execute a planned grasp, all in ``frame_id`` (m, quaternions
    x, y, z, w, N): the fields a MoveIt pick (moveit_msgs/Grasp) takes."""

    frame_id: str
    """The frame of every pose and direction: the mesh's."""
    hand_frame: str
    """The hand's mounting frame, whose pose ``hand_pose`` is."""
    hand_pose: Pose
    """The hand frame at the grasp."""
    pre_grasp_pose: Pose
    """The hand frame before the approach."""
    approach: HandMotion
    """From the pre-grasp pose to the grasp."""
    retreat: HandMotion
    """After closing."""
    pre_grasp_posture: FingerPosture
    """Finger joints at the pre-grasp opening."""
    grasp_posture: FingerPosture
    """Finger joints closed on the object."""
    grip_force: float
    """The grip force to command (N)."""
    raw: Dict[str, Any] = field(repr=False, compare=False)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "RobotGrasp":
        return cls(
            frame_id=str(d["frame_id"]),
            hand_frame=str(d["hand_frame"]),
            hand_pose=Pose.from_dict(d["hand_pose"]),
            pre_grasp_pose=Pose.from_dict(d["pre_grasp_pose"]),
            approach=HandMotion.from_dict(d["approach"]),
            retreat=HandMotion.from_dict(d["retreat"]),
            pre_grasp_posture=FingerPosture.from_dict(d["pre_grasp_posture"]),
            grasp_posture=FingerPosture.from_dict(d["grasp_posture"]),
            grip_force=float(_num(d["grip_force"])),
            raw=dict(d),
        )


class GraspScore:
    """The scores of one grasp (graspd-core's ``GraspScore``). Metrics not requested are
    ``None``; ``raw`` holds every detail (force-closure failures, the gravity forces per
    finger, confidence intervals, timings)."""

    __slots__ = (
        "index",
        "contacts",
        "normals",
        "normals_from",
        "tip_pose",
        "opening",
        "force_closure",
        "gravity_resistance",
        "ferrari_canny",
        "ferrari_canny_exact",
        "ferrari_canny_l1",
        "wrench_volume",
        "robust_force_closure",
        "lift_probability",
        "collision",
        "warnings",
        "timing_s",
        "raw",
    )

    index: int
    """Index of the grasp in the request."""
    contacts: np.ndarray
    """The two contacts used, (2, 3) (m)."""
    normals: np.ndarray
    """Their outward unit normals, (2, 3)."""
    normals_from: Optional[str]
    """Where the normals came from: "input", "mesh" or "closing_fingers"."""
    tip_pose: np.ndarray
    """The tip pose used, 4x4 (m)."""
    opening: float
    """Opening before closing (m)."""
    force_closure: Optional[bool]
    gravity_resistance: Optional[float]
    """N; ``inf`` when no contact forces hold the object."""
    ferrari_canny: Optional[float]
    """1/N."""
    ferrari_canny_exact: Optional[float]
    """1/N."""
    ferrari_canny_l1: Optional[float]
    """N."""
    wrench_volume: Optional[float]
    """N^6."""
    robust_force_closure: Optional[float]
    """Probability (its interval and counts in ``raw``)."""
    lift_probability: Optional[float]
    """Probability (its interval and failure counts in ``raw``)."""
    collision: Optional[Dict[str, Any]]
    """The collision check of the tip pose, when the settings name a gripper."""
    warnings: List[str]
    timing_s: Dict[str, float]
    """Wall-clock seconds per metric."""
    raw: Dict[str, Any]

    def __init__(self, d: Mapping[str, Any]) -> None:
        d = _fix_inf(dict(d))
        self.raw = d
        self.index = int(d.get("index", 0))
        self.contacts = _arr(d["contacts"], (2, 3))
        self.normals = _arr(d["normals"], (2, 3))
        self.normals_from = d.get("normals_from")
        self.tip_pose = _arr(d["tip_pose"], (4, 4))
        self.opening = float(d["opening"])
        self.force_closure = d.get("force_closure")
        for m in ("gravity_resistance", "ferrari_canny", "ferrari_canny_exact", "ferrari_canny_l1"):
            v = d.get(m)
            setattr(self, m, None if v is None else float(v))
        self.wrench_volume = _headline(d, "wrench_volume")
        self.robust_force_closure = _headline(d, "robust_force_closure")
        self.lift_probability = _headline(d, "lift_probability")
        self.collision = d.get("collision")
        self.warnings = list(d.get("warnings", []))
        self.timing_s = dict(d.get("timing_s", {}))

    def value(self, metric: Union[str, Metric]) -> Any:
        """The one value of ``metric`` (``None`` when not computed)."""
        return _headline(self.raw, str(metric))

    def __repr__(self) -> str:
        shown = {m.value: self.value(m) for m in Metric if self.value(m) is not None}
        return f"GraspScore(index={self.index}, {shown})"


class PlannedGrasp:
    """One planned grasp (graspd-core's ``PlannedGrasp``), best first by ``rank``."""

    __slots__ = (
        "rank",
        "candidate",
        "score",
        "contacts",
        "normals",
        "contact_distance",
        "opening",
        "tip_pose",
        "position",
        "quaternion",
        "approach_direction",
        "approach_angle",
        "clearance_margin",
        "valid_fraction",
        "metrics",
        "pad_faces",
        "gripper_boxes",
        "failed_checks",
        "robot",
        "raw",
    )

    rank: int
    """1 = best."""
    candidate: int
    """Index of the candidate it came from."""
    score: float
    """The ranking metric's value (higher is better; gravity resistance negated)."""
    contacts: np.ndarray
    """Pad contacts, (2, 3) (m)."""
    normals: np.ndarray
    """Outward unit normals, (2, 3)."""
    contact_distance: float
    """Distance between the contacts (m)."""
    opening: float
    """Pre-grasp opening (m)."""
    tip_pose: np.ndarray
    """Tip pose, 4x4 (m)."""
    position: np.ndarray
    """Tip position (m)."""
    quaternion: np.ndarray
    """Tip orientation (x, y, z, w)."""
    approach_direction: np.ndarray
    """Unit approach direction (mesh frame)."""
    approach_angle: float
    """Ring angle of the approach (rad; 0 = most downward)."""
    clearance_margin: float
    """Width of the collision-free run of approach angles around it (rad)."""
    valid_fraction: float
    """Fraction of the checked approach directions that were collision-free."""
    metrics: Dict[str, Any]
    """Every requested metric on its pad contacts: the core's ``GraspScore`` as a dict
    (infinities as ``float('inf')``); :meth:`metric` gives one value."""
    pad_faces: np.ndarray
    """Where each finger's inner face stopped, tip-frame y (m)."""
    gripper_boxes: List[Dict[str, Any]]
    """The closed gripper's boxes in the tip frame (m)."""
    failed_checks: List[str]
    """Checks its pad contacts fail (only with ``include_failing``)."""
    robot: Optional[RobotGrasp]
    """Robot output (hand pose, pre-grasp pose, approach, retreat, finger joints, grip
    force), when the planner gives it."""
    raw: Dict[str, Any]

    def __init__(self, d: Mapping[str, Any]) -> None:
        d = dict(d)
        self.raw = d
        self.rank = int(d["rank"])
        self.candidate = int(d.get("candidate", 0))
        self.score = float(_num(d["score"]))
        self.contacts = _arr(d["contacts"], (2, 3))
        self.normals = _arr(d["normals"], (2, 3))
        self.contact_distance = float(d["contact_distance"])
        self.opening = float(d["opening"])
        self.tip_pose = _arr(d["tip_pose"], (4, 4))
        self.position = _arr(d["position"], (3,))
        self.quaternion = _arr(d["quaternion"], (4,))
        self.approach_direction = _arr(d["approach_direction"], (3,))
        self.approach_angle = float(d["approach_angle"])
        self.clearance_margin = float(d["clearance_margin"])
        self.valid_fraction = float(d["valid_fraction"])
        self.metrics = _fix_inf(dict(d.get("metrics") or {}))
        self.pad_faces = _arr(d.get("pad_faces", [0.0, 0.0]), (2,))
        self.gripper_boxes = list(d.get("gripper_boxes", []))
        self.failed_checks = list(d.get("failed_checks", []))
        robot = d.get("robot")
        self.robot = RobotGrasp.from_dict(robot) if robot else None

    def metric(self, metric: Union[str, Metric]) -> Any:
        """The one value of ``metric`` for this grasp (``None`` when not computed)."""
        return _headline(self.metrics, str(metric))

    def __repr__(self) -> str:
        p = ", ".join(f"{v:.4f}" for v in self.position)
        return (
            f"PlannedGrasp(rank={self.rank}, score={self.score:.4f}, opening={self.opening:.4f} m, "
            f"position=({p}) m)"
        )


@dataclass(frozen=True)
class PlanProgress:
    """Progress of a plan phase: ``done`` of ``total`` (the units are the phase's)."""

    phase: str
    """"sampled", "scored" or "approach_searched"."""
    done: int
    total: int


class Plan:
    """A plan (graspd-core's ``PlanResult``): the ranked grasps and what to know about them.
    Iterating, ``len`` and indexing go over ``grasps``."""

    __slots__ = (
        "grasps",
        "reason",
        "message",
        "warnings",
        "metric",
        "stats",
        "gripper",
        "support_plane",
        "cancelled",
        "frame_id",
        "mesh_id",
        "raw",
    )

    grasps: List[PlannedGrasp]
    """Best first (at most ``top``)."""
    reason: Optional[str]
    """Why there are none, when there are none ("no_candidates_in_reach", ...)."""
    message: Optional[str]
    """The reason as a sentence."""
    warnings: List[str]
    """E.g. the mesh's units warning."""
    metric: Optional[str]
    """The metric that ranked the grasps."""
    stats: Dict[str, Any]
    """Counts and timings (s)."""
    gripper: Dict[str, Any]
    """The gripper used, every dimension (m; ``max_grip_force`` N)."""
    support_plane: Any
    """The support plane checked against: "none" or {"custom": {"point", "normal"}}."""
    cancelled: bool
    frame_id: Optional[str]
    """The frame of every pose and direction (when the planner names it)."""
    mesh_id: Optional[str]
    """The stored mesh planned on (over gRPC)."""
    raw: Dict[str, Any]

    def __init__(self, d: Mapping[str, Any]) -> None:
        d = dict(d)
        self.raw = d
        self.grasps = [g if isinstance(g, PlannedGrasp) else PlannedGrasp(g) for g in d.get("grasps", [])]
        self.reason = d.get("reason")
        self.message = d.get("message")
        self.warnings = list(d.get("warnings", []))
        self.metric = d.get("metric")
        self.stats = dict(d.get("stats", {}))
        self.gripper = dict(d.get("gripper", {}))
        self.support_plane = d.get("support_plane")
        self.cancelled = bool(d.get("cancelled", False))
        self.frame_id = d.get("frame_id")
        self.mesh_id = d.get("mesh_id")

    def __len__(self) -> int:
        return len(self.grasps)

    def __iter__(self) -> Iterator[PlannedGrasp]:
        return iter(self.grasps)

    def __getitem__(self, i: int) -> PlannedGrasp:
        return self.grasps[i]

    def __repr__(self) -> str:
        if not self.grasps:
            return f"Plan(no grasps: {self.reason})"
        return f"Plan({len(self.grasps)} grasps by {self.metric}, best score {self.grasps[0].score:.4f})"
