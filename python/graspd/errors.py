"""The exceptions of graspd, in-process and over gRPC alike.

Every error is a :class:`GraspdError` with

* ``kind``: the service's error kind name (``"invalid_argument"``, ``"invalid_mesh"``,
  ``"too_large"``, ``"not_found"``, ``"io"``, ``"overloaded"``, ``"deadline_exceeded"``,
  ``"cancelled"``, ``"unavailable"``, ``"unauthenticated"``, ``"internal"``, ...);
* ``field``: the offending request field as a JSON path (``"score.mu"``,
  ``"gripper.max_opening"``, ``"grasps[3].contacts"``, ``"units"``), or ``None``;
* ``message``: graspd-core's (or the server's) sentence saying what is wrong.

Its subclass is chosen by the kind (:func:`error_for`); the ones a caller is likely to
catch also derive from the matching built-in exception (``ValueError``, ``LookupError``,
``OSError``, ``TimeoutError``).
"""

from __future__ import annotations

from typing import Dict, Optional, Type

__all__ = [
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
    "error_for",
]


class GraspdError(Exception):
    """A graspd error: ``kind``, ``field`` (or ``None``) and ``message``."""

    kind: str = "internal"

    def __init__(self, message: str, kind: Optional[str] = None, field: Optional[str] = None) -> None:
        super().__init__(message)
        self.message: str = message
        if kind is not None:
            self.kind = kind
        self.field: Optional[str] = field or None

    def __str__(self) -> str:
        if self.field and not self.message.startswith(self.field):
            return f"{self.field}: {self.message}"
        return self.message

    def __repr__(self) -> str:
        return f"{type(self).__name__}(kind={self.kind!r}, field={self.field!r}, message={self.message!r})"


class InvalidArgument(GraspdError, ValueError):
    """A request field is malformed or out of range (``field`` names it)."""

    kind = "invalid_argument"


class MeshError(GraspdError, ValueError):
    """The data is not a usable mesh (parse or repair failed): kind ``invalid_mesh``."""

    kind = "invalid_mesh"


class TooLarge(GraspdError, ValueError):
    """A size limit was exceeded (mesh bytes, triangles, vertices, grasps per request)."""

    kind = "too_large"


class NotFound(GraspdError, LookupError):
    """No such mesh (server)."""

    kind = "not_found"


class GraspdIOError(GraspdError, OSError):
    """A file could not be read."""

    kind = "io"


class Overloaded(GraspdError):
    """The server is at capacity; retry later (``retry_after`` seconds when it said)."""

    kind = "overloaded"
    retry_after: Optional[float] = None


class DeadlineExceeded(GraspdError, TimeoutError):
    """The deadline passed before the work was done."""

    kind = "deadline_exceeded"


class Cancelled(GraspdError):
    """The call was cancelled."""

    kind = "cancelled"


class Unavailable(GraspdError):
    """The server (or its mesh store) cannot be reached, or is shutting down."""

    kind = "unavailable"


class Unauthenticated(GraspdError):
    """Missing or wrong API key."""

    kind = "unauthenticated"


class InternalError(GraspdError):
    """A bug: a valid request could not be finished."""

    kind = "internal"


_BY_KIND: Dict[str, Type[GraspdError]] = {
    "invalid_argument": InvalidArgument,
    "unsupported_media_type": InvalidArgument,
    "invalid_mesh": MeshError,
    "too_large": TooLarge,
    "message_too_large": TooLarge,
    "not_found": NotFound,
    "io": GraspdIOError,
    "overloaded": Overloaded,
    "insufficient_storage": Overloaded,
    "deadline_exceeded": DeadlineExceeded,
    "cancelled": Cancelled,
    "unavailable": Unavailable,
    "unauthenticated": Unauthenticated,
    "internal": InternalError,
}


def error_for(kind: str, message: str, field: Optional[str] = None) -> GraspdError:
    """The exception of ``kind`` (its subclass; :class:`GraspdError` for an unknown kind)."""
    cls = _BY_KIND.get(kind, GraspdError)
    return cls(message, kind=kind, field=field)
