"""Uses the Python client that openapi-python-client generated from a running graspd's
/openapi.json (scripts/openapi-client generates it, installs it in a virtualenv and runs
this with that virtualenv's Python).

First, that nothing was left out: a module for every operation of the document, a model
for every object and enum schema. Then, against the server: upload a mesh's raw bytes,
get it, fetch its geometry (GLB bytes), plan on it (grasps come back, for that mesh), read
the same plan as an NDJSON stream with the generated event models, score grasps whose
force-closure failures parse as the failure models, delete the mesh, and see it gone.
Every response parses into the generated models with no field the document does not
declare (the models' `additional_properties` stay empty).

Usage: check_client.py --url http://HOST:PORT --mesh meshes/pawn.obj
"""

import argparse
import io
import json
import pathlib
import re
import sys

import attrs
import httpx

import graspd_client
from graspd_client import Client
from graspd_client.api.grasps import plan_grasps, score_grasps
from graspd_client.api.meshes import (
    delete_mesh,
    get_mesh,
    get_mesh_geometry,
    list_meshes,
    upload_mesh,
)
from graspd_client.models import (
    CustomSupportPlane,
    DegenerateFailure,
    GraspSpec,
    MeshInfo,
    NoInternalForceFailure,
    OutsideConeFailure,
    Plane,
    PlanGraspEvent,
    PlanProgressEvent,
    PlanRequest,
    PlanResponse,
    PlanSummaryEvent,
    Problem,
    RankDeficientFailure,
    ScoreRequest,
    ScoreResponse,
    ScoreSettings,
    SupportPlaneKind,
)
from graspd_client.models.metric import Metric
from graspd_client.types import File


def fail(message):
    sys.stdout.flush()
    print(f"openapi-client: {message}", file=sys.stderr)
    sys.exit(1)


def check(condition, message):
    if not condition:
        fail(message)


def snake(name):
    """openapi-python-client's module name of a schema or operation name."""
    return re.sub(r"(?<=[a-z0-9])(?=[A-Z])", "_", name).lower()


def nothing_left_out(doc):
    """A module for every operation, a model for every object or enum schema."""
    root = pathlib.Path(graspd_client.__file__).parent
    ops = 0
    for path, item in doc["paths"].items():
        for method, op in item.items():
            module = root / "api" / op["tags"][0] / f"{snake(op['operationId'])}.py"
            check(module.is_file(), f"no module for {method.upper()} {path} ({module})")
            ops += 1
    models = 0
    for name, schema in doc["components"]["schemas"].items():
        if "oneOf" in schema or "anyOf" in schema:
            continue  # a union: a type annotation of its members, no class of its own
        module = root / "models" / f"{snake(name)}.py"
        check(module.is_file(), f"no model for schema {name} ({module})")
        models += 1
    print(f"generated: {ops} operations, {models} models, none left out")


def declared(value, where="response"):
    """No field of `value` (a generated model, recursively) is undeclared. (A map, such as
    `timing_s`, is a model with no field of its own: its entries are its
    `additional_properties`.)"""
    if isinstance(value, list):
        for i, v in enumerate(value):
            declared(v, f"{where}[{i}]")
    elif attrs.has(type(value)):
        fields = [f.name for f in attrs.fields(type(value)) if f.name != "additional_properties"]
        extra = getattr(value, "additional_properties", {})
        check(not fields or not extra, f"{where} ({type(value).__name__}): undeclared fields {sorted(extra)}")
        for name in fields:
            declared(getattr(value, name), f"{where}.{name}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--url", required=True)
    ap.add_argument("--mesh", required=True)
    args = ap.parse_args()
    mesh = pathlib.Path(args.mesh)
    client = Client(base_url=args.url, timeout=httpx.Timeout(120.0), raise_on_unexpected_status=True)

    doc = httpx.get(f"{args.url}/openapi.json").json()
    nothing_left_out(doc)

    # Upload: the body is the file's raw bytes.
    data = mesh.read_bytes()
    r = upload_mesh.sync_detailed(
        client=client,
        body=File(payload=io.BytesIO(data), file_name=mesh.name, mime_type="application/octet-stream"),
        name=mesh.name,
    )
    check(r.status_code == 200 and isinstance(r.parsed, MeshInfo), f"upload: {r.status_code} {r.content!r}")
    info = r.parsed
    declared(info, "upload")
    check(re.fullmatch(r"[0-9a-f]{32}", info.id), f"upload: id {info.id!r}")
    check(info.name == mesh.name and info.size_bytes == len(data), f"upload: {info.to_dict()}")
    check(r.headers.get("location") == f"/v1/meshes/{info.id}", f"upload: Location {r.headers.get('location')}")
    print(f"uploaded {mesh} ({len(data)} bytes): mesh {info.id}, {info.report.triangles} triangles")

    got = get_mesh.sync(info.id, client=client)
    check(isinstance(got, MeshInfo) and got.id == info.id, f"get: {got}")
    declared(got, "get")
    page = list_meshes.sync(client=client, name=mesh.name)
    check(any(m.id == info.id for m in page.meshes), f"list: {page.to_dict()}")

    glb = get_mesh_geometry.sync(info.id, client=client)
    check(isinstance(glb, File), f"geometry: {glb}")
    check(glb.payload.read(4) == b"glTF", "geometry: not a GLB")

    # Plan, with a custom support plane under the mesh.
    bottom = info.report.bounding_box.min_[2]
    request = PlanRequest(
        candidates=300,
        top=3,
        support_plane=CustomSupportPlane(custom=Plane(point=[0.0, 0.0, bottom], normal=[0.0, 0.0, 1.0])),
    )
    plan = plan_grasps.sync(info.id, client=client, body=request)
    check(isinstance(plan, PlanResponse), f"plan: {plan}")
    declared(plan, "plan")
    s = plan.summary
    check(s.mesh_id == info.id, f"plan: summary.mesh_id {s.mesh_id} != {info.id}")
    check(len(plan.grasps) > 0 and s.grasps == len(plan.grasps), f"plan: {len(plan.grasps)} grasps, summary {s.grasps}")
    check([g.rank for g in plan.grasps] == list(range(1, len(plan.grasps) + 1)), "plan: ranks")
    check(isinstance(s.support_plane, CustomSupportPlane), f"plan: support_plane {s.support_plane}")
    best = plan.grasps[0]
    print(
        f"planned {len(plan.grasps)} grasps on mesh {s.mesh_id} ({s.metric.value}): "
        f"best score {best.score:.3f}, opening {best.opening * 1000:.1f} mm"
    )
    # The default plane (auto) resolves to a custom one; `none` stays `none`.
    none = plan_grasps.sync(
        info.id, client=client, body=PlanRequest(candidates=100, top=1, support_plane=SupportPlaneKind.NONE)
    )
    check(none.summary.support_plane == SupportPlaneKind.NONE, f"plan: {none.summary.support_plane}")

    # The same plan as an NDJSON stream: each line parses as its event's model.
    events = {"progress": PlanProgressEvent, "grasp": PlanGraspEvent, "summary": PlanSummaryEvent}
    seen = []
    body = request.to_dict()
    with httpx.stream(
        "POST",
        f"{args.url}/v1/meshes/{info.id}/plan",
        json=body,
        headers={"Accept": "application/x-ndjson"},
        timeout=120.0,
    ) as stream:
        check(stream.status_code == 200, f"plan stream: {stream.status_code}")
        for line in stream.iter_lines():
            if not line:
                continue
            raw = json.loads(line)
            event = events[raw["event"]].from_dict(raw)
            declared(event, f"plan stream {raw['event']}")
            seen.append(event)
    grasps = [e for e in seen if isinstance(e, PlanGraspEvent)]
    check(isinstance(seen[-1], PlanSummaryEvent), "plan stream: no summary last")
    check(seen[-1].mesh_id == info.id, "plan stream: summary mesh id")
    check([g.contacts for g in grasps] == [g.contacts for g in plan.grasps], "plan stream: not the JSON plan's grasps")
    print(f"plan stream: {len(seen)} events ({len(grasps)} grasps), the same grasps")

    # Scores whose force closure fails: the failures parse as their kinds' models.
    score = score_grasps.sync(
        info.id,
        client=client,
        body=ScoreRequest(
            grasps=[GraspSpec(contacts=[[0.0, 0.0, 0.01], [0.005, 0.0, 0.01]], normals=[[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]])],
            settings=ScoreSettings(metrics=[Metric.FORCE_CLOSURE]),
        ),
    )
    check(isinstance(score, ScoreResponse), f"score: {score}")
    declared(score, "score")
    failures = score.results[0].score.force_closure_detail.failures
    kinds = (OutsideConeFailure, RankDeficientFailure, NoInternalForceFailure, DegenerateFailure)
    check(failures and all(isinstance(f, kinds) and f.message for f in failures), f"score: failures {failures}")
    print("score: failures " + ", ".join(f.kind.value for f in failures))

    # Delete, then it is gone.
    r = delete_mesh.sync_detailed(info.id, client=client)
    check(r.status_code == 204, f"delete: {r.status_code} {r.content!r}")
    client_ok = Client(base_url=args.url)
    gone = get_mesh.sync_detailed(info.id, client=client_ok)
    check(gone.status_code == 404 and isinstance(gone.parsed, Problem), f"get after delete: {gone.status_code}")
    print(f"deleted mesh {info.id}: 404 afterwards ({gone.parsed.title})")
    print("openapi-client: ok")


if __name__ == "__main__":
    main()
