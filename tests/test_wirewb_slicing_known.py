"""Slicing and crossings on shapes with known answers (pure layer and OCC)."""
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from WireWorkbench.errors import WireWBError
from WireWorkbench.geometry import polyline
from WireWorkbench.geometry.crossings import build_structure
from WireWorkbench.geometry.meshgen import uv_sphere
from WireWorkbench.geometry.planes import check_distinct, parse_plane
from WireWorkbench.geometry.slicing import section_mesh
from WireWorkbench.geometry.structure import Contour, Plane

AXES = [(1, 0, 0), (0, 1, 0), (0, 0, 1)]


def sphere_structure(radius=10.0, rings=24, segments=48):
    points, triangles = uv_sphere(radius, rings, segments)
    contours = []
    for k, normal in enumerate(AXES):
        plane = Plane((0, 0, 0), normal)
        (loop,) = section_mesh(points, triangles, plane)
        contours.append(Contour(k + 1, plane, loop.points, loop.closed))
    return build_structure(contours, 1e-6 * radius)


def test_sphere_mesh_three_great_circles_and_six_crossings():
    radius, segments = 10.0, 48
    structure = sphere_structure(radius, segments=segments)
    assert [c.closed for c in structure.contours] == [True] * 3
    # a great circle through a 48-gon mesh is (nearly) the inscribed 48-gon
    inscribed = 2 * segments * radius * math.sin(math.pi / segments)
    sagitta = radius * (1 - math.cos(math.pi / segments))
    for contour in structure.contours:
        length = polyline.length(contour.points, True)
        assert inscribed - 1e-9 <= length <= 2 * math.pi * radius
        assert abs(length - 2 * math.pi * radius) <= 2 * math.pi * sagitta
    assert len(structure.crossings) == 6
    expected = {tuple(s * radius * np.array(a)) for a in AXES for s in (1, -1)}
    got = {tuple(np.round(c.point, 9) + 0.0) for c in structure.crossings}
    assert got == {tuple(np.round(p, 9) + 0.0) for p in expected}
    for crossing in structure.crossings:   # x_c is a vertex of both polylines
        for side in (0, 1):
            contour = structure.contour(crossing.contours[side])
            assert np.allclose(contour.points[crossing.vertices[side]], crossing.point, atol=1e-12)


def test_plane_that_misses_says_so():
    points, triangles = uv_sphere(10.0)
    with pytest.raises(WireWBError, match="misses the shape"):
        section_mesh(points, triangles, Plane((0, 0, 11), (0, 0, 1)))


def test_plane_syntax():
    assert np.allclose(parse_plane("z=10").origin, (0, 0, 10))
    plane = parse_plane("origin=0,0,5 normal=0,0.2,1")
    assert np.allclose(plane.normal, np.array([0, 0.2, 1]) / np.linalg.norm([0, 0.2, 1]))
    for bad in ("z=", "w=3", "origin=1,2 normal=0,0,1", "origin=0,0,0 normal=0,0,0", "hello"):
        with pytest.raises(WireWBError):
            parse_plane(bad)


def test_coinciding_planes_are_refused():
    with pytest.raises(WireWBError, match="planes 1 and 2 coincide"):
        check_distinct([parse_plane("z=1"), parse_plane("origin=3,4,1 normal=0,0,-5")], 1e-9)


@settings(max_examples=40, deadline=None)
@given(st.floats(-0.9, 0.9), st.floats(0, 2 * math.pi), st.floats(0.05, math.pi - 0.05))
def test_section_points_lie_on_plane_and_surface(offset, azimuth, polar):
    radius = 10.0
    points, triangles = uv_sphere(radius, 16, 32)
    normal = (math.sin(polar) * math.cos(azimuth), math.sin(polar) * math.sin(azimuth), math.cos(polar))
    plane = Plane(np.array(normal) * offset * radius, normal)
    loops = section_mesh(points, triangles, plane)
    assert len(loops) == 1 and loops[0].closed
    pts = loops[0].points
    assert np.abs(plane.signed_distance(pts)).max() <= 1e-9
    # on the faceted sphere: between the inscribed polyhedron's inner radius and r
    r = np.linalg.norm(pts, axis=1)
    assert r.max() <= radius + 1e-9 and r.min() >= radius * math.cos(math.pi / 16) ** 2 - 1e-9


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(0, 47), min_size=1, max_size=6, unique=True), st.floats(0.3, 5.0))
def test_resampling_keeps_crossing_vertices_exactly(keep, spacing):
    angle = np.linspace(0, 2 * np.pi, 48, endpoint=False)
    loop = np.stack([10 * np.cos(angle), 6 * np.sin(angle), np.zeros(48)], axis=1)
    new, indices = polyline.resample(loop, True, spacing, keep)
    for old, idx in zip(keep, indices):
        assert np.array_equal(new[idx], loop[old])
    gaps = np.linalg.norm(np.diff(np.vstack([new, new[:1]]), axis=0), axis=1)
    assert gaps.max() <= spacing + 1e-9 or len(new) == len(set(keep))
    assert polyline.length(new, True) <= polyline.length(loop, True) + 1e-9


def test_resample_open_polyline_keeps_ends():
    line = np.array([[0, 0, 0], [10, 0, 0], [10, 10, 0]], dtype=float)
    new, (middle,) = polyline.resample(line, False, 1.0, [1])
    assert np.array_equal(new[0], line[0]) and np.array_equal(new[-1], line[-1])
    assert np.array_equal(new[middle], line[1]) and len(new) == 21


def test_touching_contours_are_reported_not_counted():
    # two circles in perpendicular planes whose common line only grazes one of them
    angle = np.linspace(0, 2 * np.pi, 64, endpoint=False)
    a = Contour(1, Plane((0, 0, 0), (0, 0, 1)),
                np.stack([10 * np.cos(angle), 10 * np.sin(angle), 0 * angle], axis=1))
    b = Contour(2, Plane((10.0005, 0, 0), (1, 0, 0)),
                np.stack([10.0005 + 0 * angle, 5 * np.cos(angle), 5 + 5 * np.sin(angle) - 0.0001], axis=1))
    structure = build_structure([a, b], tolerance=1e-6, touch_tolerance=0.01)
    assert structure.crossings == []
    assert structure.touches and structure.touches[0]["contours"] == [1, 2]


def test_occ_sphere_solid_three_circles(freecad):
    import Part
    from WireWorkbench.cad.slicing import slice_shape
    radius, deflection = 25.0, 0.01
    result = slice_shape("brep", Part.makeSphere(radius),
                         [Plane((0, 0, 0), a) for a in AXES], deflection=deflection)
    contours = result.structure.contours
    assert len(contours) == 3 and all(c.closed for c in contours)
    for contour in contours:
        length = polyline.length(contour.points, True)
        # an inscribed polygon whose chords deviate at most `deflection` from the circle
        assert 2 * math.pi * (radius - deflection) <= length <= 2 * math.pi * radius
    assert len(result.structure.crossings) == 6
    expected = np.array([s * radius * np.array(a) for a in AXES for s in (1, -1)])
    for crossing in result.structure.crossings:
        assert np.linalg.norm(expected - crossing.point, axis=1).min() <= 2 * deflection


def test_the_built_in_example_is_reproducible(tmp_path):
    """examples/blob.obj is exactly what meshgen.blob and write_obj make (our own, CC0)."""
    import os
    from WireWorkbench import ROOT
    from WireWorkbench.geometry.meshgen import blob, write_obj
    path = tmp_path / "blob.obj"
    write_obj(str(path), *blob(), comment="WireWorkbench built-in example (generated by "
              "WireWorkbench.geometry.meshgen.blob, CC0)")
    assert path.read_bytes() == open(os.path.join(ROOT, "examples", "blob.obj"), "rb").read()
