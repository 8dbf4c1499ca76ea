"""Errors become exceptions with the core's kind, field and message."""

from __future__ import annotations

import numpy as np
import pytest

import graspd
from graspd.errors import error_for


@pytest.fixture(scope="module")
def pawn(pawn_path):
    return graspd.Mesh.load(pawn_path)


def test_bad_units(pawn_path):
    with pytest.raises(graspd.InvalidArgument) as e:
        graspd.Mesh.load(pawn_path, units="furlong")
    assert e.value.kind == "invalid_argument"
    assert e.value.field == "units"
    assert "furlong" in e.value.message and "expected one of m, mm, cm, in" in e.value.message
    assert isinstance(e.value, ValueError) and isinstance(e.value, graspd.GraspdError)


def test_bad_format(pawn_path):
    with pytest.raises(graspd.InvalidArgument) as e:
        graspd.Mesh.load(pawn_path, format="dwg")
    assert e.value.field == "format"


def test_missing_file_is_an_os_error(tmp_path):
    with pytest.raises(graspd.GraspdIOError) as e:
        graspd.Mesh.load(tmp_path / "nothing.obj")
    assert e.value.kind == "io" and isinstance(e.value, OSError)
    assert "nothing.obj" in e.value.message


def test_not_a_mesh():
    with pytest.raises(graspd.MeshError) as e:
        graspd.Mesh.load_bytes(b"hello, this is not a mesh\n")
    assert e.value.kind == "invalid_mesh" and e.value.field is None
    assert "not a recognised mesh" in e.value.message


def test_face_index_out_of_range():
    with pytest.raises(graspd.InvalidArgument) as e:
        graspd.Mesh.from_arrays(np.eye(3), [[0, 1, 3]])
    assert e.value.field == "faces" and "vertex 3" in e.value.message
    with pytest.raises(graspd.InvalidArgument) as e:
        graspd.Mesh.from_arrays(np.eye(3)[:, :2], [[0, 1, 2]])
    assert e.value.field == "vertices"


def test_unknown_gripper_preset(pawn):
    with pytest.raises(graspd.InvalidArgument) as e:
        graspd.plan(pawn, "franka-handy", candidates=10)
    assert e.value.kind == "invalid_argument" and e.value.field == "gripper"
    assert "unknown gripper preset `franka-handy`" in e.value.message
    assert "sawyer, robotiq-2f85, franka-hand" in e.value.message


def test_gripper_override_in_millimetres(pawn):
    with pytest.raises(graspd.InvalidArgument) as e:
        graspd.plan(pawn, {"name": "franka-hand", "max_opening": 70}, candidates=10)
    assert e.value.field == "gripper.max_opening"
    assert "at most 1 m" in e.value.message


def test_incomplete_custom_gripper(pawn):
    with pytest.raises(graspd.InvalidArgument) as e:
        graspd.plan(pawn, {"name": "my-hand", "max_opening": 0.05}, candidates=10)
    assert e.value.field == "gripper"
    assert "missing field `min_opening`" in e.value.message


def test_unknown_and_bad_plan_fields(pawn):
    with pytest.raises(graspd.InvalidArgument) as e:
        graspd.plan(pawn, candidatez=10)
    assert e.value.field == "candidatez" and "unknown field `candidatez`" in e.value.message
    with pytest.raises(graspd.InvalidArgument) as e:
        graspd.plan(pawn, top=0)
    assert e.value.field == "top" and "must be between 1 and" in e.value.message
    with pytest.raises(graspd.InvalidArgument) as e:
        graspd.plan(pawn, score={"mu": -1})
    assert e.value.field == "score.mu"
    with pytest.raises(graspd.InvalidArgument) as e:
        graspd.plan(pawn, score={"muu": 1})
    assert e.value.field == "score" and "unknown field `muu`" in e.value.message
    with pytest.raises(graspd.InvalidArgument) as e:
        graspd.plan(pawn, metric="luck")
    assert e.value.field == "metric" and "unknown variant `luck`" in e.value.message


def test_bad_score_settings(pawn):
    with pytest.raises(graspd.InvalidArgument) as e:
        graspd.score(pawn, np.zeros((1, 2, 3)) + [[0, 0, 0.03], [0, 0.02, 0.03]], mu=-0.5)
    assert e.value.field == "settings.mu"


def test_error_classes_by_kind():
    for kind, cls in [
        ("invalid_argument", graspd.InvalidArgument),
        ("invalid_mesh", graspd.MeshError),
        ("not_found", graspd.NotFound),
        ("overloaded", graspd.Overloaded),
        ("deadline_exceeded", graspd.DeadlineExceeded),
        ("unauthenticated", graspd.Unauthenticated),
        ("something_new", graspd.GraspdError),
    ]:
        e = error_for(kind, "what", "f")
        assert type(e) is cls and e.kind == kind and e.field == "f" and e.message == "what"
    assert str(error_for("invalid_argument", "must be positive", "score.mu")) == "score.mu: must be positive"
