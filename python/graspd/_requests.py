"""Python arguments to the core's request JSON (shared by the in-process API and the client).

Nothing is defaulted or validated here beyond shapes: a field left ``None`` is left out of
the request, so it takes graspd-core's default, and every value is checked by the core
(in-process) or the server.
"""

from __future__ import annotations

import json
from enum import Enum
from typing import Any, Dict, List, Mapping, Optional, Sequence, Union

import numpy as np

from .errors import InvalidArgument

GraspsLike = Union[np.ndarray, Sequence[Any]]
"""Grasps: an array of contact pairs (K, 2, 3) or (2, 3), of tip poses (K, 4, 4) or (4, 4), or
a sequence of grasp dicts ({"contacts", "normals", "tip_pose", "opening"}) or of planned
grasps (their tip pose and opening)."""


def jsonable(v: Any) -> Any:
    """``v`` with numpy arrays and scalars, enums and tuples turned into JSON values (``None``
    kept: in a nested settings dict it is the JSON null, e.g. no ``grip_force_limit``)."""
    if isinstance(v, Enum):
        return v.value
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, Mapping):
        return {str(k): jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [jsonable(x) for x in v]
    return v


def _default(v: Any) -> Any:
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, Enum):
        return v.value
    if isinstance(v, Mapping):
        return dict(v)
    raise TypeError(f"{type(v).__name__} is not JSON serialisable")


def dumps(v: Any) -> str:
    """The JSON of a request (numpy values and enums as JSON values). An infinite or NaN
    number goes out as such and the core refuses it by name."""
    return json.dumps(v, default=_default, allow_nan=True)


def grasp_specs(
    grasps: GraspsLike,
    normals: Optional[Any] = None,
    openings: Optional[Any] = None,
) -> List[Dict[str, Any]]:
    """The core's ``GraspSpec`` dicts of ``grasps`` (see :data:`GraspsLike`); ``normals``
    (K, 2, 3) go with contact pairs, ``openings`` (a width or K widths, m) with tip poses."""
    if isinstance(grasps, (list, tuple)) and grasps and not _is_numeric(grasps):
        if normals is not None or openings is not None:
            raise InvalidArgument("normals and openings go with array grasps; put them in each grasp", field="grasps")
        return [_one_spec(g, i) for i, g in enumerate(grasps)]
    a = np.asarray(grasps, dtype=np.float64)
    if a.ndim >= 2 and a.shape[-2:] == (2, 3):
        contacts = a.reshape(-1, 2, 3)
        k = len(contacts)
        specs: List[Dict[str, Any]] = [{"contacts": c.tolist()} for c in contacts]
        if normals is not None:
            n = np.asarray(normals, dtype=np.float64).reshape(-1, 2, 3)
            if len(n) != k:
                raise InvalidArgument(f"{len(n)} normal pairs for {k} contact pairs", field="normals")
            for s, ni in zip(specs, n):
                s["normals"] = ni.tolist()
        if openings is not None:
            for s, o in zip(specs, _openings(openings, k)):
                s["opening"] = o
        return specs
    if a.ndim >= 2 and a.shape[-2:] == (4, 4):
        if normals is not None:
            raise InvalidArgument("normals go with contact pairs, not tip poses", field="normals")
        poses = a.reshape(-1, 4, 4)
        specs = [{"tip_pose": p.tolist()} for p in poses]
        if openings is not None:
            for s, o in zip(specs, _openings(openings, len(poses))):
                s["opening"] = o
        return specs
    raise InvalidArgument(
        f"grasps of shape {a.shape}: expected contact pairs (K, 2, 3), tip poses (K, 4, 4) or a list of grasp dicts",
        field="grasps",
    )


def _is_numeric(seq: Sequence[Any]) -> bool:
    first = seq[0]
    return isinstance(first, (list, tuple, np.ndarray, float, int, np.generic))


def _openings(openings: Any, k: int) -> List[float]:
    o = np.asarray(openings, dtype=np.float64).reshape(-1)
    if o.size == 1:
        return [float(o[0])] * k
    if o.size != k:
        raise InvalidArgument(f"{o.size} openings for {k} grasps", field="openings")
    return [float(x) for x in o]


def _one_spec(g: Any, i: int) -> Dict[str, Any]:
    if isinstance(g, Mapping):
        return dict(g)
    tip_pose = getattr(g, "tip_pose", None)
    if tip_pose is not None:
        spec: Dict[str, Any] = {"tip_pose": np.asarray(tip_pose, dtype=np.float64).tolist()}
        opening = getattr(g, "opening", None)
        if opening is not None:
            spec["opening"] = float(opening)
        return spec
    raise InvalidArgument(f"grasp {i} is a {type(g).__name__}: expected a dict or a planned grasp", field=f"grasps[{i}]")


def score_request(
    grasps: GraspsLike,
    metrics: Optional[Sequence[Any]],
    normals: Optional[Any],
    openings: Optional[Any],
    settings: Optional[Mapping[str, Any]],
    settings_kw: Mapping[str, Any],
) -> Dict[str, Any]:
    """``{"grasps": [...], "settings": {...}}``: the settings are ``settings`` updated by the
    keyword settings, with ``metrics`` when given."""
    s: Dict[str, Any] = dict(settings or {})
    s.update({k: v for k, v in settings_kw.items() if v is not None})
    if metrics is not None:
        s["metrics"] = [str(m.value if isinstance(m, Enum) else m) for m in metrics]
    return {"grasps": grasp_specs(grasps, normals, openings), "settings": s}


def plan_request(gripper: Any, fields: Mapping[str, Any]) -> Dict[str, Any]:
    """A ``PlanRequest`` dict: ``gripper`` (a preset name, a preset with overrides, or a full
    gripper dict) and every other field given (``None`` left out)."""
    req: Dict[str, Any] = {k: v for k, v in fields.items() if v is not None}
    if gripper is not None:
        req["gripper"] = gripper
    return req
