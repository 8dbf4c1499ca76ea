"""Between the core's JSON shapes and the gRPC messages of proto/graspd/v1/graspd.proto.

The proto's fields are the core's field names (snake_case), with three differences that
these two walks undo: points and poses are flat ``repeated double`` (6 numbers for two
points, 16 for a 4x4 pose, 9 for a 3x3 matrix) where the JSON nests them; enum values are
``PREFIX_NAME`` where the JSON has ``name``; and a gripper or support plane the JSON may give
as a bare name is a message. Walking the message descriptors keeps this independent of the
proto's message list (new fields convert by name).
"""

from __future__ import annotations

import re
from typing import Any, Dict, Mapping, Optional

import numpy as np
from google.protobuf.descriptor import Descriptor, EnumDescriptor, FieldDescriptor
from google.protobuf.message import Message

from .errors import InvalidArgument

# Flat proto fields that are nested arrays in the JSON, by element count.
_SHAPES = {
    "contacts": {6: (2, 3)},
    "normals": {6: (2, 3)},
    "tip_pose": {16: (4, 4)},
    "inertia": {9: (3, 3)},
}


def _repeated(f: FieldDescriptor) -> bool:
    # protobuf >= 5 has is_repeated (7 dropped label).
    rep = getattr(f, "is_repeated", None)
    if rep is not None:
        return bool(rep)
    return f.label == FieldDescriptor.LABEL_REPEATED  # pragma: no cover


def _enum_prefix(enum: EnumDescriptor) -> str:
    return re.sub(r"(?<!^)(?=[A-Z])", "_", enum.name).upper() + "_"


def _enum_number(enum: EnumDescriptor, value: Any, path: str) -> int:
    if isinstance(value, int) and not isinstance(value, bool):
        return value
    name = str(getattr(value, "value", value))
    prefix = _enum_prefix(enum)
    v = enum.values_by_name.get(prefix + name.upper()) or enum.values_by_name.get(name)
    if v is None:
        known = ", ".join(n[len(prefix) :].lower() for n in enum.values_by_name if not n.endswith("_UNSPECIFIED"))
        raise InvalidArgument(f"unknown variant `{name}`, expected one of {known}", field=path)
    return v.number


def _enum_name(enum: EnumDescriptor, number: int) -> Optional[str]:
    v = enum.values_by_number.get(number)
    if v is None or v.name.endswith("_UNSPECIFIED"):
        return None
    prefix = _enum_prefix(enum)
    return v.name[len(prefix) :].lower() if v.name.startswith(prefix) else v.name.lower()


def _flat(value: Any) -> list:
    return np.asarray(value, dtype=np.float64).reshape(-1).tolist()


def fill(msg: Message, d: Mapping[str, Any], path: str = "") -> Message:
    """Sets ``msg``'s fields from the core-shaped dict ``d`` (``None`` values left unset)."""
    desc: Descriptor = msg.DESCRIPTOR
    for key, value in d.items():
        if value is None:
            # The JSON null of "no grip force limit" is its own proto field.
            if key == "grip_force_limit" and "no_grip_force_limit" in desc.fields_by_name:
                msg.no_grip_force_limit = True
            continue
        fpath = f"{path}.{key}" if path else key
        f = desc.fields_by_name.get(key)
        if f is None:
            raise InvalidArgument(f"unknown field `{key}` (not in the gRPC message {desc.name})", field=fpath)
        repeated = _repeated(f)
        if f.type == FieldDescriptor.TYPE_MESSAGE:
            if f.message_type.GetOptions().map_entry:
                getattr(msg, key).update(value)
            elif repeated:
                for i, item in enumerate(value):
                    fill(getattr(msg, key).add(), _message_dict(f.message_type, item), f"{fpath}[{i}]")
            else:
                sub = getattr(msg, key)
                sub.SetInParent()
                fill(sub, _message_dict(f.message_type, value), fpath)
        elif f.type == FieldDescriptor.TYPE_ENUM:
            if repeated:
                getattr(msg, key).extend(_enum_number(f.enum_type, v, f"{fpath}[{i}]") for i, v in enumerate(value))
            else:
                setattr(msg, key, _enum_number(f.enum_type, value, fpath))
        elif repeated:
            if f.type in (FieldDescriptor.TYPE_DOUBLE, FieldDescriptor.TYPE_FLOAT):
                getattr(msg, key).extend(_flat(value))
            else:
                getattr(msg, key).extend(value)
        else:
            try:
                setattr(msg, key, value)
            except (TypeError, ValueError) as e:
                raise InvalidArgument(f"invalid value {value!r}: {e}", field=fpath) from None
    return msg


def _message_dict(desc: Descriptor, value: Any) -> Mapping[str, Any]:
    """The dict for a message field: a gripper may be a preset name, a support plane "auto",
    "none" or {"custom": {...}}."""
    if desc.name == "Gripper" and isinstance(value, str):
        return {"name": value}
    if desc.name == "SupportPlane":
        if isinstance(value, str):
            return {"kind": value}
        if isinstance(value, Mapping) and "custom" in value:
            return {"kind": "custom", **value["custom"]}
    if not isinstance(value, Mapping):
        raise InvalidArgument(f"expected an object for {desc.name}, got {type(value).__name__}")
    return value


def to_dict(msg: Message) -> Dict[str, Any]:
    """The core-shaped dict of ``msg``: fields with presence (messages, ``optional``
    scalars, oneof members) only when set; enums as names (``None`` for unspecified); flat
    points and poses nested."""
    desc: Descriptor = msg.DESCRIPTOR
    out: Dict[str, Any] = {}
    for f in desc.fields:
        key = f.name
        repeated = _repeated(f)
        if not repeated and f.has_presence and not msg.HasField(key):
            continue
        value = getattr(msg, key)
        if f.type == FieldDescriptor.TYPE_MESSAGE:
            if f.message_type.GetOptions().map_entry:
                out[key] = dict(value)
            elif repeated:
                out[key] = [_message_value(v) for v in value]
            else:
                out[key] = _message_value(value)
        elif f.type == FieldDescriptor.TYPE_ENUM:
            if repeated:
                out[key] = [_enum_name(f.enum_type, v) for v in value]
            else:
                out[key] = _enum_name(f.enum_type, value)
        elif repeated:
            vals = list(value)
            shape = _SHAPES.get(key, {}).get(len(vals))
            out[key] = np.asarray(vals).reshape(shape).tolist() if shape else vals
        else:
            out[key] = value
    return out


def _message_value(msg: Message) -> Any:
    if msg.DESCRIPTOR.name == "SupportPlane":
        kind = _enum_name(msg.DESCRIPTOR.fields_by_name["kind"].enum_type, msg.kind) or "auto"
        if kind == "custom":
            return {"custom": {"point": list(msg.point), "normal": list(msg.normal)}}
        return kind
    return to_dict(msg)

