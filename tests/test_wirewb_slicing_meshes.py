"""Slicing the real meshes of ../shared/data/meshes, checked against FreeCAD's own tools."""
import numpy as np
import pytest

from conftest import shared_path
from WireWorkbench.geometry import polyline
from WireWorkbench.geometry.polyline import distance_to_polyline, point_segment_distance
from WireWorkbench.geometry.structure import Plane

CLOSED_MESHES = ["teddy.obj", "spot.obj", "bunny_8k.obj", "duck.obj", "blub_fish.obj", "bob.obj",
                 "torus.stl", "sphere.ply", "cow_pinch_vertex.obj"]


def load(name):
    from WireWorkbench.cad.shapes import load_shape_file
    kind, (points, triangles) = load_shape_file(shared_path("meshes", name))
    assert kind == "mesh"
    return points, triangles


def centre_planes(points):
    centre = (points.min(axis=0) + points.max(axis=0)) / 2
    return [Plane(centre, axis) for axis in np.eye(3)] + [Plane(centre, (1.0, 0.7, 0.4))]


def general_planes(points):
    """Planes near the centre that pass through no mesh vertex.

    Mesh.crossSections breaks or doubles loops where the plane holds mesh
    vertices (as the centre planes of symmetric meshes do), so the comparison
    with it uses planes in general position.
    """
    low, high = points.min(axis=0), points.max(axis=0)
    origin = low + (high - low) * np.array([0.5123, 0.4871, 0.5037])
    return [Plane(origin, axis) for axis in np.eye(3)] + [Plane(origin, (1.0, 0.7, 0.4))]


def mesh_cross_sections(name, plane):
    import FreeCAD
    import Mesh
    mesh = Mesh.Mesh(shared_path("meshes", name))
    (polylines,) = mesh.crossSections([(FreeCAD.Vector(*plane.origin), FreeCAD.Vector(*plane.normal))], 1e-6)
    return [np.array([(p.x, p.y, p.z) for p in line]) for line in polylines]


def hausdorff(a, a_closed, b, b_closed):
    return max(distance_to_polyline(a, b, b_closed).max(), distance_to_polyline(b, a, a_closed).max())


@pytest.mark.parametrize("name", CLOSED_MESHES)
def test_closed_mesh_contours_are_exact_and_match_mesh_cross_sections(freecad, name):
    from WireWorkbench.cad.slicing import section_mesh_occ
    points, triangles = load(name)
    size = float(np.linalg.norm(points.max(axis=0) - points.min(axis=0)))
    edges = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    for plane in general_planes(points):
        loops = section_mesh_occ(points, triangles, plane)
        reference = mesh_cross_sections(name, plane)
        # Mesh.crossSections works in single precision: compare at that precision
        mesh_length = sum(np.linalg.norm(np.diff(r, axis=0), axis=1).sum() for r in reference)
        our_length = sum(polyline.length(loop.points, True) for loop in loops)
        assert abs(mesh_length - our_length) <= 1e-5 * our_length
        for ref in reference:
            assert min(distance_to_polyline(ref, loop.points, True).max() for loop in loops) <= 1e-5 * size
        assert len(loops) == len(reference)
        for loop in loops:
            assert loop.closed
            assert np.abs(plane.signed_distance(loop.points)).max() <= 1e-6
            near = plane.signed_distance(points[edges]).prod(axis=1) <= 0   # edges that reach the plane
            on_mesh = point_segment_distance(loop.points, points[edges[near, 0]], points[edges[near, 1]])
            assert on_mesh.max() <= 1e-6
            covered = np.min([distance_to_polyline(loop.points, r, False) for r in reference], axis=0)
            assert covered.max() <= 1e-5 * size


@pytest.mark.parametrize("name", ["teddy.obj", "torus.stl"])
def test_fast_path_equals_sectioning_the_whole_occ_shape(freecad, name):
    import FreeCAD
    import Part
    from WireWorkbench.cad.slicing import section_mesh_occ
    points, triangles = load(name)
    whole = Part.Shape()
    whole.makeShapeFromMesh(([tuple(p) for p in points], [tuple(int(i) for i in t) for t in triangles]), 1e-7)
    size = float(np.linalg.norm(points.max(axis=0) - points.min(axis=0)))
    for plane in centre_planes(points)[:3]:
        loops = section_mesh_occ(points, triangles, plane)
        wires = whole.slice(FreeCAD.Vector(*plane.normal), float(plane.origin @ plane.normal))
        assert len(loops) == len(wires)
        for wire in wires:
            vertices = np.array([(v.X, v.Y, v.Z) for v in wire.Vertexes])
            best = min(hausdorff(vertices, False, loop.points, True) for loop in loops)
            assert best <= 1e-9 * size
            assert any(len(loop.points) == len(vertices) for loop in loops)


def test_torus_gives_two_loops_per_plane_of_the_known_lengths(freecad):
    from WireWorkbench.cad.slicing import slice_shape
    points, triangles = load("torus.stl")   # major radius 1, minor radius 0.5, axis z
    centre = (points.min(axis=0) + points.max(axis=0)) / 2
    result = slice_shape("mesh", (points, triangles), [Plane(centre, a) for a in np.eye(3)])
    assert [result.plane_of_contour[c.id] for c in result.structure.contours] == [0, 0, 1, 1, 2, 2]
    lengths = [polyline.length(c.points, True) for c in result.structure.contours]
    expected = [np.pi, np.pi, np.pi, np.pi, 3 * np.pi, np.pi]   # 2 pi r: minor circles, then 1.5 and 0.5
    assert np.allclose(lengths, expected, rtol=2e-3)   # inscribed polygons of 50 and 100 sides
    # the two axial sections each meet the equatorial circles at 4 points, and each other at none
    assert len(result.structure.crossings) == 8


@pytest.mark.parametrize("name", ["airplane.ply", "truck.obj"])
def test_open_and_non_manifold_meshes_give_open_contours_and_say_so(freecad, name):
    from WireWorkbench.cad.slicing import slice_shape
    points, triangles = load(name)
    centre = (points.min(axis=0) + points.max(axis=0)) / 2
    result = slice_shape("mesh", (points, triangles), [Plane(centre, a) for a in np.eye(3)])
    assert any("the mesh is open" in w for w in result.warnings)
    assert any("non-manifold" in w for w in result.warnings)
    assert any(not c.closed for c in result.structure.contours)
    for contour in result.structure.contours:
        assert np.abs(contour.plane.signed_distance(contour.points)).max() <= 1e-6


def test_coincident_vertices_drop_degenerate_loops_with_a_note(freecad):
    from WireWorkbench.cad.slicing import slice_shape
    points, triangles = load("cow.off")
    centre = (points.min(axis=0) + points.max(axis=0)) / 2
    result = slice_shape("mesh", (points, triangles), [Plane(centre, a) for a in np.eye(3)])
    assert all(len(c.points) >= 3 for c in result.structure.contours)
    # merged, the cow's two coincident vertices make one edge of four triangles: said, not hidden
    assert any("degenerate loop" in w for w in result.warnings)
    assert all("degenerate loop" in w or "1 non-manifold edges" in w for w in result.warnings)


@pytest.mark.parametrize("name", ["airplane.ply", "truck.obj", "teddy.obj", "cow.off"])
def test_edge_report_counts_as_a_row_wise_unique_does(name):
    """The int64-key count of boundary and non-manifold edges against an independent
    count of the sorted index pairs (numpy's row-wise unique)."""
    from WireWorkbench.geometry.slicing import mesh_edges_report
    _, triangles = load(name)
    pairs = np.sort(np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]]), axis=1)
    _, counts = np.unique(pairs, axis=0, return_counts=True)
    assert mesh_edges_report(triangles) == (int(np.sum(counts == 1)), int(np.sum(counts > 2)))


@pytest.mark.parametrize("name", CLOSED_MESHES + ["airplane.ply", "truck.obj", "cow.off"])
def test_mesh_arrays_are_what_mesh_topology_says(freecad, name):
    """The binary-PLY conversion against Mesh.Topology, point for point (both merged the
    same way); a placed mesh too."""
    import Mesh
    from WireWorkbench.cad.shapes import mesh_arrays, topology_arrays
    from WireWorkbench.geometry.mesh_files import merge_coincident_vertices
    mesh = Mesh.Mesh(shared_path("meshes", name))
    placed = mesh.copy()
    placed.Placement = freecad.Placement(freecad.Vector(1, 2, 3), freecad.Rotation(10, 20, 30))
    for candidate in (mesh, placed):
        points, triangles = mesh_arrays(candidate)
        expected_points, expected_triangles = merge_coincident_vertices(*topology_arrays(candidate))
        assert np.array_equal(points, expected_points) and np.array_equal(triangles, expected_triangles)
