"""Meshes in-process: loading, arrays, the report, units."""

from __future__ import annotations

import numpy as np
import pytest

import graspd

# A closed cube [0, a]^3 as 8 vertices and 12 outward triangles.
CUBE_V = np.array(
    [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]],
    dtype=float,
)
CUBE_F = np.array(
    [
        [0, 2, 1], [0, 3, 2],  # bottom (z = 0), normal -z
        [4, 5, 6], [4, 6, 7],  # top
        [0, 1, 5], [0, 5, 4],  # y = 0
        [2, 3, 7], [2, 7, 6],  # y = 1
        [1, 2, 6], [1, 6, 5],  # x = 1
        [0, 4, 7], [0, 7, 3],  # x = 0
    ]
)


def test_unit_cube_from_arrays_closed_form():
    m = graspd.Mesh.from_arrays(CUBE_V, CUBE_F)
    r = m.report()
    assert (r.triangles, r.vertices, r.components) == (12, 8, 1)
    assert r.watertight
    assert r.volume == pytest.approx(1.0, abs=1e-12)
    assert r.area == pytest.approx(6.0, abs=1e-12)
    np.testing.assert_allclose(r.extents, [1, 1, 1], atol=1e-12)
    np.testing.assert_allclose(r.center_of_mass, [0.5, 0.5, 0.5], atol=1e-12)
    # A solid cube of side a: I = a²/6 per kg about each axis through its centre.
    np.testing.assert_allclose(r.inertia, np.eye(3) / 6.0, atol=1e-12)
    assert r.units_warning is None


def test_cube_in_millimetres_is_converted_to_metres():
    m = graspd.Mesh.from_arrays(CUBE_V * 40.0, CUBE_F, units="mm")  # a 4 cm cube
    r = m.report()
    np.testing.assert_allclose(r.extents, [0.04] * 3, atol=1e-15)
    assert r.volume == pytest.approx(0.04**3, rel=1e-12)
    np.testing.assert_allclose(m.vertices.max(axis=0), [0.04] * 3, atol=1e-15)


def test_inward_faces_are_turned_outward():
    m = graspd.Mesh.from_arrays(CUBE_V, CUBE_F[:, ::-1])  # every face wound inwards
    assert m.report().volume == pytest.approx(1.0, abs=1e-12)


def test_load_pawn_and_arrays(pawn_path):
    m = graspd.Mesh.load(pawn_path)
    r = m.report()
    assert r.watertight and r.triangles == 4992 and r.vertices == 2498
    assert m.name == "pawn.obj"
    v, f = m.vertices, m.faces
    assert v.shape == (r.vertices, 3) and v.dtype == np.float64
    assert f.shape == (r.triangles, 3) and f.dtype == np.int64
    np.testing.assert_allclose(v.min(axis=0), r.bbox_min)
    np.testing.assert_allclose(v.max(axis=0), r.bbox_max)
    # The arrays rebuild the same solid.
    again = graspd.Mesh.from_arrays(v, f).report()
    assert again.volume == pytest.approx(r.volume, rel=1e-12)
    assert again.triangles == r.triangles


def test_load_bytes_with_format_and_units(box_path):
    data = box_path.read_bytes()
    m = graspd.Mesh.load_bytes(data, units="m", format="stl")
    np.testing.assert_allclose(m.report().extents, [0.05, 0.04, 0.06], atol=1e-9)
    mm = graspd.Mesh.load(box_path, units="mm")
    r = mm.report()
    np.testing.assert_allclose(r.extents, [0.05e-3, 0.04e-3, 0.06e-3], atol=1e-12)
    # Read in the wrong units, the report says so.
    assert r.units_warning is not None and "mm across" in r.units_warning
    assert r.units_warning in r.warnings


def test_metric_enum_names():
    assert graspd.Metric("lift_probability") is graspd.Metric.LIFT_PROBABILITY
    assert str(graspd.Metric.FERRARI_CANNY) == "ferrari_canny"
    assert graspd.PRESETS == ["sawyer", "robotiq-2f85", "franka-hand"]
