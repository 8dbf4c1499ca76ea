"""The gRPC client against a graspd server started on loopback (GRASPD_BIN)."""

from __future__ import annotations

import numpy as np
import pytest

import graspd
from conftest import API_KEY, strip_timings

PAWN_ID = "32408f580a44e83d34fdd0e4783b1c1c"  # meshes/pawn.obj in metres, preloaded


@pytest.fixture(scope="module")
def client(server):
    with graspd.Client(server, timeout=120) as c:
        yield c


@pytest.fixture(scope="module")
def pawn(pawn_path):
    return graspd.Mesh.load(pawn_path)


def test_upload_get_list_delete(client, box_path, pawn_path):
    info = client.upload(box_path, units="mm", name="box-mm.stl")
    assert len(info.id) == 32 and info.name == "box-mm.stl" and info.units == "mm" and info.format == "stl"
    assert info.size_bytes == box_path.stat().st_size
    local = graspd.Mesh.load(box_path, units="mm").report()
    assert info.report.triangles == local.triangles and info.report.watertight
    np.testing.assert_allclose(info.report.extents, local.extents)
    assert info.report.volume == local.volume
    np.testing.assert_allclose(info.report.inertia, local.inertia)
    assert info.report.units_warning == local.units_warning is not None
    # Idempotent, from bytes too.
    assert client.upload(box_path.read_bytes(), units="mm", name="box-mm.stl", format="stl").id == info.id
    assert client.get(info.id) == client.get(info)
    ids = [m.id for m in client.list(page_size=2)]
    assert info.id in ids and PAWN_ID in ids and ids == sorted(ids)
    assert [m.id for m in client.list(name="box-mm.stl")] == [info.id]
    client.delete(info.id)
    with pytest.raises(graspd.NotFound) as e:
        client.get(info.id)
    assert e.value.kind == "not_found" and info.id in e.value.message


def test_the_same_plan_as_in_process(client, pawn):
    req = dict(candidates=200, top=3, seed=3, score={"seed": 3}, robot={"frame_id": "pawn"})
    stream = client.plan(PAWN_ID, "franka-hand", **req)
    events = list(stream)
    progress = [e for e in events if isinstance(e, graspd.PlanProgress)]
    grasps = [e for e in events if isinstance(e, graspd.PlannedGrasp)]
    assert progress and [g.rank for g in grasps] == [1, 2, 3]
    remote = events[-1]
    assert isinstance(remote, graspd.Plan) and remote.grasps == grasps
    assert remote.mesh_id == PAWN_ID
    local = graspd.plan(pawn, "franka-hand", **req)
    assert len(remote) == len(local) == 3
    assert remote.metric == local.metric and remote.reason is None and remote.warnings == local.warnings
    assert remote.frame_id == local.frame_id == "pawn"
    assert remote.gripper == local.gripper
    assert strip_timings(remote.stats) == strip_timings(local.stats)
    for r, g in zip(remote, local):
        assert (r.rank, r.candidate, r.score, r.opening, r.failed_checks) == (g.rank, g.candidate, g.score, g.opening, g.failed_checks)
        for a in ("contacts", "normals", "tip_pose", "position", "quaternion", "approach_direction", "pad_faces"):
            np.testing.assert_array_equal(getattr(r, a), getattr(g, a), err_msg=a)
        for m in graspd.Metric:
            assert r.metric(m) == g.metric(m), m
        assert r.gripper_boxes == g.gripper_boxes
        assert r.robot is not None and r.robot == g.robot


def test_result_collects_the_plan(client):
    plan = client.plan(PAWN_ID, candidates=100, top=2, seed=0).result()
    assert len(plan) == 2 and plan.gripper["name"] == "sawyer"
    # Over gRPC the frame defaults to the mesh id.
    assert plan.frame_id == PAWN_ID and plan[0].robot.frame_id == PAWN_ID


def test_the_same_scores_as_in_process(client, pawn):
    plan = graspd.plan(pawn, "franka-hand", candidates=100, top=2, seed=0)
    contacts = np.stack([g.contacts for g in plan])
    kw = dict(metrics=["force_closure", "gravity_resistance", "robust_force_closure"], samples=200, seed=5)
    remote = client.score(PAWN_ID, contacts, **kw).result()
    local = graspd.score(pawn, contacts, **kw)
    assert [s.index for s in remote] == [0, 1]
    for r, g in zip(remote, local):
        np.testing.assert_array_equal(r.contacts, g.contacts)
        np.testing.assert_array_equal(r.normals, g.normals)
        assert (r.force_closure, r.gravity_resistance, r.robust_force_closure) == (
            g.force_closure, g.gravity_resistance, g.robust_force_closure)
        assert r.normals_from == g.normals_from == "mesh"


def test_no_grip_force_limit_over_grpc(client):
    side = [[[-0.025, 0, 0.03], [0.025, 0, 0.03]]]
    box = "526471380e52a220bb69fdbc4ad16664"  # meshes/box.stl, preloaded
    [limited] = client.score(box, side, ["gravity_resistance"]).result()
    [free] = client.score(box, side, ["gravity_resistance"], settings={"grip_force_limit": None}).result()
    assert limited.raw["gravity"]["holds"] is True and free.raw["gravity"].get("holds") is None


def test_score_stream_item_errors(client):
    grasps = np.array([[[-0.02, 0, 0.05], [0.02, 0, 0.05]], [[0, 0, 0.05], [0, 0, 0.05]]])
    items = list(client.score(PAWN_ID, grasps, metrics=["force_closure"]))
    assert len(items) == 2
    errors = [i for i in items if isinstance(i, graspd.GraspdError)]
    assert len(errors) == 1 and errors[0].field == "grasps[1]" and "coincide" in errors[0].message
    with pytest.raises(graspd.InvalidArgument):
        client.score(PAWN_ID, grasps, metrics=["force_closure"]).result()
    out = client.score(PAWN_ID, grasps, metrics=["force_closure"]).result(on_error="return")
    assert isinstance(out[0], graspd.GraspScore) and isinstance(out[1], graspd.InvalidArgument)


def test_errors_carry_kind_and_field(client):
    with pytest.raises(graspd.InvalidArgument) as e:
        client.plan(PAWN_ID, "franka-handy", candidates=10).result()
    assert e.value.kind == "invalid_argument" and e.value.field == "gripper"
    assert "unknown gripper preset" in e.value.message
    with pytest.raises(graspd.InvalidArgument) as e:
        client.plan(PAWN_ID, score={"mu": -1}, candidates=10).result()
    assert e.value.field == "score.mu"
    with pytest.raises(graspd.NotFound):
        client.plan("0123456789abcdef0123456789abcdef", candidates=10).result()
    with pytest.raises(graspd.InvalidArgument) as e:
        client.plan(PAWN_ID, candidatez=10)
    assert e.value.field == "candidatez"
    with pytest.raises(graspd.InvalidArgument) as e:
        client.plan(PAWN_ID, metric="luck")
    assert e.value.field == "metric"
    with pytest.raises(graspd.MeshError) as e:
        client.upload(b"not a mesh at all\n", name="x.obj")
    assert e.value.kind == "invalid_mesh"


def test_unreachable_server_is_unavailable():
    with graspd.Client("127.0.0.1:1", timeout=5) as c:
        with pytest.raises(graspd.Unavailable):
            c.list()


def test_api_key(keyed_server):
    with graspd.Client(keyed_server, timeout=30) as anonymous:
        with pytest.raises(graspd.Unauthenticated) as e:
            anonymous.list()
        assert e.value.kind == "unauthenticated"
    with graspd.Client(keyed_server, api_key="wrong", timeout=30) as wrong:
        with pytest.raises(graspd.Unauthenticated):
            wrong.get(PAWN_ID)
    with graspd.Client(keyed_server, api_key=API_KEY, timeout=30) as c:
        assert PAWN_ID in [m.id for m in c.list()]
        assert len(c.plan(PAWN_ID, candidates=50, top=1).result()) == 1
