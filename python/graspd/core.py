"""graspd-core in-process: meshes, scoring and planning, with the GIL released while they run.

The requests are graspd-core's own (``ScoreSettings``, ``GraspSpec``, ``PlanRequest``): every
keyword argument is a field of theirs, named and valued as in the REST API's JSON, left out
when ``None`` so that the core's default applies, and checked by the core (an unknown or
bad field raises :class:`~graspd.errors.InvalidArgument` naming it).
"""

from __future__ import annotations

import json
import os
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Union

import numpy as np

from . import _native
from ._requests import GraspsLike, dumps, plan_request, score_request
from .errors import GraspdError, error_for
from .types import GraspScore, MeshReport, Metric, Plan, PlannedGrasp, PlanProgress

__all__ = ["Mesh", "score", "plan", "gripper", "PRESETS"]

PRESETS: List[str] = list(_native.presets())
"""The gripper presets: "sawyer", "robotiq-2f85", "franka-hand"."""

PathLike = Union[str, "os.PathLike[str]"]


class Mesh:
    """A repaired triangle mesh in metres (welded, oriented outward), ready to score and plan
    on. Build one with :meth:`load`, :meth:`load_bytes` or :meth:`from_arrays`. Immutable;
    safe to share between threads."""

    __slots__ = ("_native", "_report", "units")

    def __init__(self, native: Any, units: str = "m") -> None:
        self._native = native
        self._report: Optional[MeshReport] = None
        self.units: str = units
        """The units the coordinates were converted from."""

    @classmethod
    def load(
        cls,
        path: PathLike,
        units: str = "m",
        format: Optional[str] = None,
        name: Optional[str] = None,
    ) -> "Mesh":
        """Loads a mesh file (OBJ, STL, PLY or OFF; ``format`` ``None`` or "auto" detects it)
        whose coordinates are in ``units`` ("m", "mm", "cm", "in"), converted to metres.

        Raises :class:`~graspd.errors.MeshError` for data that is no usable mesh,
        :class:`~graspd.errors.InvalidArgument` (``field`` "units" or "format") for a bad
        option, :class:`~graspd.errors.GraspdIOError` for a file that cannot be read."""
        return cls(_native.Mesh.load(os.fspath(path), units, format, name), units)

    @classmethod
    def load_bytes(
        cls,
        data: bytes,
        units: str = "m",
        format: Optional[str] = None,
        name: Optional[str] = None,
    ) -> "Mesh":
        """Loads a mesh from a file's bytes (see :meth:`load`); ``name``'s extension breaks
        format-detection ties."""
        return cls(_native.Mesh.load_bytes(bytes(data), units, format, name), units)

    @classmethod
    def from_arrays(cls, vertices: Any, faces: Any, units: str = "m") -> "Mesh":
        """A mesh of ``vertices`` (N, 3) float (in ``units``) and triangles ``faces`` (M, 3)
        of 0-based vertex indices, repaired like a loaded file."""
        v = np.ascontiguousarray(vertices, dtype="<f8")
        f = np.asarray(faces)
        if v.ndim != 2 or v.shape[1] != 3:
            raise error_for("invalid_argument", f"vertices must be an (N, 3) array, got shape {v.shape}", "vertices")
        if f.ndim != 2 or f.shape[1] != 3:
            raise error_for("invalid_argument", f"faces must be an (M, 3) array, got shape {f.shape}", "faces")
        if f.size and not np.issubdtype(f.dtype, np.integer):
            if not np.all(np.mod(f, 1) == 0):
                raise error_for("invalid_argument", "faces must hold integer vertex indices", "faces")
        f = np.ascontiguousarray(f, dtype="<i8")
        return cls(_native.Mesh.from_buffers(v.tobytes(), f.tobytes(), units), units)

    def report(self) -> MeshReport:
        """The mesh report: triangles, vertices, components, watertight, bounding box and
        extents (m), area (m²), volume (m³), centre of mass (m), inertia per kg (m²) and
        the warnings (what repair changed, the units warning)."""
        if self._report is None:
            self._report = MeshReport.from_dict(json.loads(self._native.report_json()))
        return self._report

    @property
    def vertices(self) -> np.ndarray:
        """The repaired vertices, (N, 3) float64 (m; a read-only copy)."""
        a = np.frombuffer(self._native.vertices_bytes(), dtype="<f8").reshape(-1, 3)
        return a

    @property
    def faces(self) -> np.ndarray:
        """The repaired triangles, (M, 3) int64 vertex indices (0-based)."""
        return np.frombuffer(self._native.faces_bytes(), dtype="<u4").reshape(-1, 3).astype(np.int64)

    @property
    def name(self) -> Optional[str]:
        """The file name (or the name given), if any."""
        return self._native.name

    def __repr__(self) -> str:
        return repr(self._native)


def _as_native(mesh: Any) -> Any:
    if isinstance(mesh, Mesh):
        return mesh._native
    if isinstance(mesh, (str, os.PathLike)):
        return Mesh.load(mesh)._native
    raise TypeError(f"expected a graspd.Mesh or a path, got {type(mesh).__name__}")


def score(
    mesh: Union[Mesh, PathLike],
    grasps: GraspsLike,
    metrics: Optional[Sequence[Union[str, Metric]]] = None,
    *,
    normals: Optional[Any] = None,
    openings: Optional[Any] = None,
    settings: Optional[Mapping[str, Any]] = None,
    on_error: str = "raise",
    **settings_kw: Any,
) -> List[Union[GraspScore, GraspdError]]:
    """Scores grasps on ``mesh``, in parallel, one result per grasp in order.

    ``grasps``: contact pairs (K, 2, 3) (m; with ``normals`` (K, 2, 3), outward, or read from
    the mesh), tip poses (K, 4, 4) (with ``openings``, m, a width or K widths; the fingers
    close from there), or a list of grasp dicts / planned grasps. ``metrics``: names or
    :class:`~graspd.types.Metric` (default: every metric but exact Ferrari-Canny, the L1
    epsilon and the wrench volume). The other settings are graspd-core's ``ScoreSettings``
    fields, as keywords or a ``settings`` dict: ``mu``, ``gamma`` (m), ``num_facets``,
    ``cone``, ``contact_model``, ``mass`` (kg), ``g`` (m/s²), ``gravity_direction``,
    ``frame``, ``samples``, ``sigma`` (m), ``rotation_sigma`` (rad), ``rfc_mode``, ``seed``,
    ``exact_tolerance``, ``torque_scaling`` (1/m), ``grip_force_limit`` (N),
    ``default_opening`` (m), ``gripper``, ``standoff`` (m), ``approach_d_theta`` (rad),
    ``support_plane``, ``lift`` (dict). Grasp ``i`` draws its Monte Carlo samples with seed
    ``seed + i``, as on every door (CLI, REST, gRPC).

    A grasp that cannot be resolved raises :class:`~graspd.errors.InvalidArgument` (field
    ``grasps[i]...``); with ``on_error="return"`` its place holds that exception instead and
    the others are still returned.
    """
    if on_error not in ("raise", "return"):
        raise ValueError('on_error must be "raise" or "return"')
    req = score_request(grasps, metrics, normals, openings, settings, settings_kw)
    out = json.loads(_native.score(_as_native(mesh), dumps(req)))
    results: List[Union[GraspScore, GraspdError]] = []
    for r in out["results"]:
        if "error" in r:
            e = r["error"]
            err = error_for(e["kind"], e["message"], e.get("field"))
            if on_error == "raise":
                raise err
            results.append(err)
        else:
            results.append(GraspScore(r))
    return results


PlanEventCallback = Callable[[Union[PlanProgress, PlannedGrasp]], Any]


def plan(
    mesh: Union[Mesh, PathLike],
    gripper: Optional[Union[str, Mapping[str, Any]]] = None,
    *,
    top: Optional[int] = None,
    candidates: Optional[int] = None,
    seed: Optional[int] = None,
    metric: Optional[Union[str, Metric]] = None,
    on_event: Optional[PlanEventCallback] = None,
    **fields: Any,
) -> Plan:
    """Plans grasps on ``mesh`` (graspd-core's planner), best first.

    ``gripper``: a preset name ("sawyer", the default, "robotiq-2f85", "franka-hand"), a
    preset with overrides (``{"name": "franka-hand", "max_opening": 0.07}``, m; N for
    ``max_grip_force``) or a full custom gripper dict. ``top``: grasps to return (default
    5); ``candidates``: candidates to sample and score (default 1000); ``seed`` (default 0):
    the planner's seed (the metrics' own is ``score={"seed": ...}``; the CLI's ``--seed``
    sets both): the same request gives the same plan as the CLI's; ``metric``: the ranking metric (default
    "lift_probability"). Any other ``PlanRequest`` field as a keyword: ``sampler``,
    ``attempts_per_candidate``, ``adaptive``, ``min_score``, ``d_theta`` (rad), ``standoff``
    (m), ``approach_cone`` ({"direction", "max_angle"}, rad), ``support_plane`` ("auto",
    "none" or {"custom": {"point", "normal"}}), ``nms_distance`` (m), ``nms_angle`` (rad),
    ``score`` (a ``ScoreSettings`` dict), ``include_failing``, ``robot`` (robot-output
    settings: ``frame_id`` (default the mesh file's name without its extension, as on the
    command line), ``hand_frame``, ``finger_joint_names``, ``retreat_distance`` (m), ...).

    ``on_event``, when given, is called from the planner's threads with each
    :class:`~graspd.types.PlanProgress` (throttled) and each
    :class:`~graspd.types.PlannedGrasp` as soon as it is final; if it raises, the plan stops
    and the exception propagates. The GIL is released while the planner runs.
    """
    req = plan_request(gripper, dict(fields, top=top, candidates=candidates, seed=seed, metric=metric))
    native = _as_native(mesh)
    # The robot output's frame defaults to the mesh file's name without its extension, as
    # the command line's `plan` names it.
    robot = req.get("robot")
    if (robot is None or isinstance(robot, dict)) and not (robot or {}).get("frame_id") and native.name:
        stem = os.path.splitext(os.path.basename(native.name))[0]
        if stem.strip():
            req["robot"] = dict(robot or {}, frame_id=stem)
    cb = None
    if on_event is not None:

        def cb(event_json: str) -> None:
            e = json.loads(event_json)
            kind = e.pop("event", None)
            if kind == "progress":
                on_event(PlanProgress(phase=e["phase"], done=int(e["done"]), total=int(e["total"])))
            elif kind == "grasp":
                on_event(PlannedGrasp(e))

    return Plan(json.loads(_native.plan(native, dumps(req), cb)))


def gripper(choice: Union[str, Mapping[str, Any]]) -> Dict[str, Any]:
    """The full gripper (every dimension, m; ``max_grip_force`` N) that ``choice`` names: a
    preset name, a preset with overrides, or a custom gripper; validated by the core."""
    return json.loads(_native.resolve_gripper(dumps(choice)))
