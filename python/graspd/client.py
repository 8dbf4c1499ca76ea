"""A gRPC client of a running graspd server (``graspd serve``), over the stubs generated at
build time from proto/graspd/v1/graspd.proto (``graspd.v1``).

Requests take the same arguments as the in-process :func:`graspd.score` and
:func:`graspd.plan` (the core's field names and values), and results are the same typed
objects (:class:`~graspd.types.Plan`, :class:`~graspd.types.PlannedGrasp`,
:class:`~graspd.types.GraspScore`), so the same seeded plan gives the same grasps either way.
Errors are :class:`~graspd.errors.GraspdError` subclasses chosen by the server's
``graspd-error-kind`` metadata, with its ``graspd-error-field``.

Units: metres, kilograms, newtons, radians, seconds.
"""

from __future__ import annotations

import os
from typing import Any, Dict, Iterable, Iterator, List, Mapping, Optional, Sequence, Union

import grpc

from . import _convert
from ._requests import GraspsLike, jsonable, plan_request, score_request
from .errors import GraspdError, Overloaded, error_for
from .types import GraspScore, MeshInfo, MeshReport, Metric, Plan, PlannedGrasp, PlanProgress
from .v1 import graspd_pb2 as pb
from .v1 import graspd_pb2_grpc as rpc

__all__ = ["Client", "PlanStream", "ScoreStream"]

CHUNK = 1 << 20
"""Upload chunk size (bytes; each gRPC message must stay under 4 MiB)."""

_CODE_KINDS = {
    grpc.StatusCode.INVALID_ARGUMENT: "invalid_argument",
    grpc.StatusCode.NOT_FOUND: "not_found",
    grpc.StatusCode.RESOURCE_EXHAUSTED: "overloaded",
    grpc.StatusCode.DEADLINE_EXCEEDED: "deadline_exceeded",
    grpc.StatusCode.CANCELLED: "cancelled",
    grpc.StatusCode.UNAVAILABLE: "unavailable",
    grpc.StatusCode.UNAUTHENTICATED: "unauthenticated",
}


def _error(e: grpc.RpcError) -> GraspdError:
    """The GraspdError of a failed call."""
    meta: Dict[str, str] = {}
    try:
        for k, v in e.trailing_metadata() or ():
            meta[k] = v if isinstance(v, str) else v.decode("utf-8", "replace")
    except Exception:  # a channel-level failure has no metadata
        pass
    code = e.code() if hasattr(e, "code") else None
    kind = meta.get("graspd-error-kind") or _CODE_KINDS.get(code, "internal")
    details = e.details() if hasattr(e, "details") else str(e)
    err = error_for(kind, details or str(code), meta.get("graspd-error-field"))
    if isinstance(err, Overloaded) and "retry-after" in meta:
        try:
            err.retry_after = float(meta["retry-after"])
        except ValueError:
            pass
    return err


def _mesh_info(m: Any) -> MeshInfo:
    r = _convert.to_dict(m.report)
    r.setdefault("bounding_box", {"min": [0.0] * 3, "max": [0.0] * 3})
    return MeshInfo(
        id=m.id,
        name=m.name,
        format=m.format,
        units=m.units,
        size_bytes=int(m.size_bytes),
        created_unix_ms=int(m.created_unix_ms),
        report=MeshReport.from_dict(r),
    )


def _mesh_id(mesh: Union[str, MeshInfo]) -> str:
    return mesh.id if isinstance(mesh, MeshInfo) else str(mesh)


class PlanStream:
    """The events of a streamed plan, as they come: :class:`~graspd.types.PlanProgress`,
    each :class:`~graspd.types.PlannedGrasp` as soon as it is final, then the closing
    :class:`~graspd.types.Plan` (the summary with every grasp). :meth:`result` reads the
    rest and returns the Plan; :meth:`cancel` stops the planner."""

    def __init__(self, call: Any) -> None:
        self._call = call
        self._grasps: List[PlannedGrasp] = []
        self._plan: Optional[Plan] = None

    def __iter__(self) -> Iterator[Union[PlanProgress, PlannedGrasp, Plan]]:
        try:
            for ev in self._call:
                kind = ev.WhichOneof("event")
                if kind == "progress":
                    p = ev.progress
                    phase = _convert._enum_name(pb.PlanPhase.DESCRIPTOR, p.phase) or "unspecified"
                    yield PlanProgress(phase=phase, done=int(p.done), total=int(p.total))
                elif kind == "grasp":
                    g = PlannedGrasp(_convert.to_dict(ev.grasp))
                    self._grasps.append(g)
                    yield g
                elif kind == "summary":
                    d = _convert.to_dict(ev.summary)
                    d.pop("grasps", None)
                    d["grasps"] = list(self._grasps)
                    d.setdefault("message", None)
                    self._plan = Plan(d)
                    yield self._plan
        except grpc.RpcError as e:
            raise _error(e) from None

    def result(self) -> Plan:
        """Reads the stream to its end and returns the plan."""
        for _ in self:
            pass
        if self._plan is None:
            raise error_for("internal", "the plan stream ended without a summary")
        return self._plan

    def cancel(self) -> None:
        """Cancels the call (the server stops planning)."""
        self._call.cancel()


class ScoreStream:
    """The results of a streamed score, as they finish (not in request order): a
    :class:`~graspd.types.GraspScore`, or the :class:`~graspd.errors.GraspdError` of a grasp
    that could not be scored (its ``field`` names it). :meth:`result` collects them in
    request order."""

    def __init__(self, call: Any) -> None:
        self._call = call

    def __iter__(self) -> Iterator[Union[GraspScore, GraspdError]]:
        try:
            for r in self._call:
                if r.WhichOneof("result") == "error":
                    e = r.error
                    err = error_for(e.kind, e.message, e.field or None)
                    setattr(err, "index", int(r.index))
                    yield err
                else:
                    d = _convert.to_dict(r.score)
                    d["index"] = int(r.index)
                    yield GraspScore(d)
        except grpc.RpcError as e:
            raise _error(e) from None

    def result(self, on_error: str = "raise") -> List[Union[GraspScore, GraspdError]]:
        """Every result in request order; a failed grasp raises its error (``on_error=
        "raise"``) or stands in its place (``"return"``)."""
        items = sorted(self, key=lambda r: getattr(r, "index", 0))
        if on_error == "raise":
            for r in items:
                if isinstance(r, GraspdError):
                    raise r
        return items

    def cancel(self) -> None:
        """Cancels the call."""
        self._call.cancel()


class Client:
    """A client of a graspd server's gRPC API.

    ``address``: "host:port". ``api_key``: sent as ``authorization: Bearer KEY`` (the
    server's ``--api-key``). ``tls``: ``False`` (plaintext), ``True`` (TLS with the system's
    roots), a PEM root certificate (bytes, or a path to one) for a server with its own
    certificate, or ready ``grpc.ChannelCredentials``. ``timeout``: the default deadline of
    each call (s; ``None`` for none). Use as a context manager, or call :meth:`close`."""

    def __init__(
        self,
        address: str = "127.0.0.1:50051",
        api_key: Optional[str] = None,
        tls: Union[bool, bytes, str, "os.PathLike[str]", grpc.ChannelCredentials] = False,
        *,
        timeout: Optional[float] = 120.0,
        options: Optional[Sequence[tuple]] = None,
    ) -> None:
        opts = list(options or []) + [
            ("grpc.max_receive_message_length", 64 * 1024 * 1024),
        ]
        if tls is False or tls is None:
            self._channel = grpc.insecure_channel(address, options=opts)
        else:
            if isinstance(tls, grpc.ChannelCredentials):
                creds = tls
            elif tls is True:
                creds = grpc.ssl_channel_credentials()
            elif isinstance(tls, bytes):
                creds = grpc.ssl_channel_credentials(root_certificates=tls)
            else:
                with open(os.fspath(tls), "rb") as f:
                    creds = grpc.ssl_channel_credentials(root_certificates=f.read())
            self._channel = grpc.secure_channel(address, creds, options=opts)
        self._stub = rpc.GraspPlannerStub(self._channel)
        self._metadata = [("authorization", f"Bearer {api_key}")] if api_key else None
        self.timeout = timeout
        self.address = address

    def close(self) -> None:
        """Closes the channel."""
        self._channel.close()

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def _t(self, timeout: Optional[float]) -> Optional[float]:
        return self.timeout if timeout is None else timeout

    def upload(
        self,
        source: Union[str, "os.PathLike[str]", bytes],
        units: str = "m",
        format: str = "auto",
        name: Optional[str] = None,
        *,
        timeout: Optional[float] = None,
    ) -> MeshInfo:
        """Uploads a mesh file (a path, or its bytes) whose coordinates are in ``units``
        ("m", "mm", "cm", "in"), in chunks; returns the stored mesh (idempotent: the same
        bytes and options give the same id). ``name`` defaults to the file's name."""
        if isinstance(source, (bytes, bytearray, memoryview)):
            data = bytes(source)
            name = name or ""
        else:
            path = os.fspath(source)
            with open(path, "rb") as f:
                data = f.read()
            name = name if name is not None else os.path.basename(path)

        def messages() -> Iterable[Any]:
            yield pb.UploadMeshRequest(header=pb.UploadMeshHeader(name=name, format=format or "auto", units=units))
            for i in range(0, len(data), CHUNK):
                yield pb.UploadMeshRequest(chunk=data[i : i + CHUNK])

        try:
            m = self._stub.UploadMesh(messages(), timeout=self._t(timeout), metadata=self._metadata)
        except grpc.RpcError as e:
            raise _error(e) from None
        return _mesh_info(m)

    def get(self, mesh: Union[str, MeshInfo], *, timeout: Optional[float] = None) -> MeshInfo:
        """A stored mesh's metadata and report."""
        try:
            m = self._stub.GetMesh(
                pb.GetMeshRequest(mesh_id=_mesh_id(mesh)), timeout=self._t(timeout), metadata=self._metadata
            )
        except grpc.RpcError as e:
            raise _error(e) from None
        return _mesh_info(m)

    def list(
        self, name: Optional[str] = None, page_size: Optional[int] = None, *, timeout: Optional[float] = None
    ) -> List[MeshInfo]:
        """Every stored mesh (with ``name``: only those of that display name), in id order,
        reading every page."""
        out: List[MeshInfo] = []
        token = ""
        while True:
            req = pb.ListMeshesRequest(page_token=token)
            if page_size is not None:
                req.page_size = page_size
            if name is not None:
                req.name = name
            try:
                page = self._stub.ListMeshes(req, timeout=self._t(timeout), metadata=self._metadata)
            except grpc.RpcError as e:
                raise _error(e) from None
            out.extend(_mesh_info(m) for m in page.meshes)
            token = page.next_page_token
            if not token:
                return out

    def delete(self, mesh: Union[str, MeshInfo], *, timeout: Optional[float] = None) -> None:
        """Deletes a stored mesh."""
        try:
            self._stub.DeleteMesh(
                pb.DeleteMeshRequest(mesh_id=_mesh_id(mesh)), timeout=self._t(timeout), metadata=self._metadata
            )
        except grpc.RpcError as e:
            raise _error(e) from None

    def score(
        self,
        mesh: Union[str, MeshInfo],
        grasps: GraspsLike,
        metrics: Optional[Sequence[Union[str, Metric]]] = None,
        *,
        normals: Optional[Any] = None,
        openings: Optional[Any] = None,
        settings: Optional[Mapping[str, Any]] = None,
        timeout: Optional[float] = None,
        **settings_kw: Any,
    ) -> ScoreStream:
        """Scores grasps on a stored mesh (arguments as :func:`graspd.score`); returns the
        stream of results as they finish (``.result()`` for all of them in order)."""
        req = jsonable(score_request(grasps, metrics, normals, openings, settings, settings_kw))
        msg = pb.ScoreGraspsRequest(mesh_id=_mesh_id(mesh))
        for i, g in enumerate(req["grasps"]):
            _convert.fill(msg.grasps.add(), g, f"grasps[{i}]")
        if req["settings"]:
            _convert.fill(msg.settings, req["settings"], "settings")
        return ScoreStream(self._stub.ScoreGrasps(msg, timeout=self._t(timeout), metadata=self._metadata))

    def plan(
        self,
        mesh: Union[str, MeshInfo],
        gripper: Optional[Union[str, Mapping[str, Any]]] = None,
        *,
        top: Optional[int] = None,
        candidates: Optional[int] = None,
        seed: Optional[int] = None,
        metric: Optional[Union[str, Metric]] = None,
        timeout: Optional[float] = None,
        **fields: Any,
    ) -> PlanStream:
        """Plans grasps on a stored mesh (arguments as :func:`graspd.plan`); returns the
        stream of events (``.result()`` for the :class:`~graspd.types.Plan`)."""
        req = jsonable(plan_request(gripper, dict(fields, top=top, candidates=candidates, seed=seed, metric=metric)))
        msg = _convert.fill(pb.PlanGraspsRequest(mesh_id=_mesh_id(mesh)), req)
        return PlanStream(self._stub.PlanGrasps(msg, timeout=self._t(timeout), metadata=self._metadata))
