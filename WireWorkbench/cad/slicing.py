"""Contours of meshes and solids by OpenCASCADE sections.

Meshes: the pure geometry.slicing finds the mesh edges that cross the plane
(only triangles that straddle it), OCC intersects exactly those edges with
the plane (GeomAPI line/surface intersection), and the triangles join the
points into loops.  B-rep solids: OCC's section (Part.Shape.slice) gives the
wires, discretized to a chordal tolerance.  Either way the result is plain
data: a geometry.structure.Structure with crossings inserted as vertices.
"""
import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import WireWBError
from ..geometry import polyline
from ..geometry.crossings import build_structure, resample_structure
from ..geometry.mesh_files import coincident_loops, without_repeated_triangles
from ..geometry.planes import check_distinct
from ..geometry.slicing import Loop, mesh_edges_report, section_mesh
from ..geometry.vectors import diagonal, format_vector
from ..geometry.structure import Contour, Structure
from .freecad_env import import_freecad
from .shapes import load_shape_file

DEFAULT_DEFLECTION = 0.05   # mm, chordal tolerance for curved B-rep sections
MIN_LOOP_POINTS = 3


@dataclass
class SliceResult:
    structure: Structure
    warnings: list = field(default_factory=list)
    plane_of_contour: dict = field(default_factory=dict)   # contour id -> index of its plane


def occ_edge_intersector(plane):
    """intersect(points, edges, distances) computing edge/plane points with OCC."""
    FreeCAD = import_freecad()
    import Part
    surface = Part.Plane(FreeCAD.Vector(*plane.origin), FreeCAD.Vector(*plane.normal))

    def intersect(points, edges, distances):
        out = np.empty((len(edges), 3))
        for k, (a, b) in enumerate(edges):
            segment = Part.LineSegment(FreeCAD.Vector(*points[a]), FreeCAD.Vector(*points[b]))
            hits, _ = segment.intersect(surface)
            if not hits:  # OCC found none where the signs say there is one: rounding at an end
                t = distances[a] / (distances[a] - distances[b])
                out[k] = points[a] + t * (points[b] - points[a])
            else:
                out[k] = (hits[0].X, hits[0].Y, hits[0].Z)
        return out
    return intersect


def section_mesh_occ(points, triangles, plane, scale=None):
    return section_mesh(points, triangles, plane, intersect=occ_edge_intersector(plane), scale=scale)


def section_brep(shape, plane, deflection=DEFAULT_DEFLECTION):
    """Loops where a plane cuts a B-rep shape, as polylines within `deflection` mm."""
    FreeCAD = import_freecad()
    offset = float(np.dot(plane.origin, plane.normal))
    wires = shape.slice(FreeCAD.Vector(*plane.normal), offset)
    if not wires:
        bb = shape.BoundBox
        raise WireWBError("the plane through %s with normal %s misses the shape (bounding box %s)"
                          % (format_vector(plane.origin), format_vector(plane.normal),
                             "%.4g..%.4g, %.4g..%.4g, %.4g..%.4g"
                             % (bb.XMin, bb.XMax, bb.YMin, bb.YMax, bb.ZMin, bb.ZMax)))
    loops = []
    for wire in wires:
        pts = np.array([(p.x, p.y, p.z) for p in wire.discretize(Deflection=deflection)])
        loops.append(Loop(pts, bool(wire.isClosed())))
    return loops


def section_loops(kind, data, plane, size, deflection=DEFAULT_DEFLECTION, min_loop_length=0.0,
                  warnings=None):
    """Clean loops of one plane, longest first (a stable order for contour objects).

    Loops with fewer than three points or shorter than min_loop_length are
    dropped, with a note appended to `warnings`.
    """
    loops = (section_mesh_occ(*data, plane, scale=size) if kind == "mesh"
             else section_brep(data, plane, deflection))
    kept = []
    for loop in loops:
        points = polyline.clean(loop.points, loop.closed, 1e-9 * size)
        closed = loop.closed and len(points) >= MIN_LOOP_POINTS
        loop_length = polyline.length(points, closed) if len(points) > 1 else 0.0
        if len(points) < MIN_LOOP_POINTS or loop_length < min_loop_length:
            if warnings is not None:
                why = ("fewer than %d distinct points" % MIN_LOOP_POINTS if len(points) < MIN_LOOP_POINTS
                       else "shorter than %.3g mm" % min_loop_length)
                warnings.append("dropped a degenerate loop of %d points and %.3g mm (%s)"
                                % (len(points), loop_length, why))
            continue
        kept.append((loop_length, Loop(points, closed)))
    kept.sort(key=lambda item: -item[0])
    return [loop for _, loop in kept]


def crossing_tolerance(kind, size, deflection=DEFAULT_DEFLECTION):
    """How far apart two contours' points on their planes' line may be and still cross.

    Mesh contours meet at the same triangle point (float rounding only); discretized
    B-rep contours each interpolate their own chord, up to the deflection off.
    """
    return 1e-6 * size if kind == "mesh" else 2.0 * deflection + 1e-6 * size


def shape_size(kind, data):
    return diagonal(data[0]) if kind == "mesh" else float(data.BoundBox.DiagonalLength)


def slice_shape(kind, data, planes, spacing=None, tolerance=None, deflection=DEFAULT_DEFLECTION,
                min_loop_length=None):
    """Slice a loaded shape ("mesh", (points, triangles)) or ("brep", Part.Shape) with planes.

    Returns a SliceResult whose contours are numbered from 1 in plane order.
    Open loops (from open meshes) are kept and reported; loops shorter than
    min_loop_length (default 1 % of the shape's size) or with fewer than
    three points are dropped and reported.
    """
    if not planes:
        raise WireWBError("no slice planes given; add at least one plane")
    if not (math.isfinite(deflection) and deflection > 0):
        raise WireWBError("the chordal tolerance (deflection) must be a positive number of mm, got %g"
                          % deflection)
    size = shape_size(kind, data)
    tolerance = tolerance if tolerance is not None else crossing_tolerance(kind, size, deflection)
    min_loop_length = min_loop_length if min_loop_length is not None else 0.01 * size
    check_distinct(planes, tolerance)
    warnings = []
    if kind == "mesh":
        triangles, repeated = without_repeated_triangles(data[1])
        if repeated:
            warnings.append("%d triangles repeat others: the mesh has overlapping shells; each is "
                            "sliced once" % repeated)
            data = (data[0], triangles)
        boundary, non_manifold = mesh_edges_report(data[1])
        if boundary:
            warnings.append("the mesh is open (%d boundary edges): its contours may be open wires, "
                            "which are still valid" % boundary)
        if non_manifold:
            warnings.append("the mesh has %d non-manifold edges: contours end where they meet one"
                            % non_manifold)
    contours, plane_of = [], {}
    for index, plane in enumerate(planes):
        try:
            loops = section_loops(kind, data, plane, size, deflection, min_loop_length, warnings)
        except WireWBError as exc:
            raise WireWBError("plane %d: %s" % (index + 1, exc)) from None
        for i, j in coincident_loops(loops, tolerance):
            warnings.append("contours %d and %d of plane %d coincide: the shape has overlapping shells "
                            "there; remove one" % (len(contours) + i + 1, len(contours) + j + 1, index + 1))
        for loop in loops:
            contours.append(Contour(len(contours) + 1, plane, loop.points, loop.closed))
            plane_of[len(contours)] = index
            if not loop.closed:
                warnings.append("plane %d: contour %d is open (the mesh has a hole there)"
                                % (index + 1, len(contours)))
    if not contours:
        raise WireWBError("the planes give no usable contour: every loop was degenerate; "
                          "move the planes into the thick of the shape")
    structure = build_structure(contours, tolerance)
    for touch in structure.touches:
        warnings.append("contours %d and %d touch without crossing near %s (gap %.3g mm)"
                        % (touch["contours"][0], touch["contours"][1], format_vector(touch["point"]), touch["gap"]))
    if spacing:
        structure = resample_structure(structure, spacing)
    return SliceResult(structure, warnings, plane_of)


def slice_shape_file(path, planes, spacing=None, **options):
    kind, data = load_shape_file(path)
    return slice_shape(kind, data, planes, spacing, **options)
