"""Shape sources for the slicing pipeline (geometry.sectioning), by OpenCASCADE sections.

Meshes: the pure geometry.slicing finds the mesh edges that cross the plane
(only triangles that straddle it), OCC intersects exactly those edges with
the plane (GeomAPI line/surface intersection), and the triangles join the
points into loops.  B-rep solids: OCC's section (Part.Shape.slice) gives the
wires, discretized to a chordal tolerance.  Everything after the sections
(plane checks, loop cleaning, crossings, resampling) is the core's.
"""
import math

import numpy as np

from ..errors import WireWBError
from ..geometry.sectioning import slice_source
from ..geometry.slicing import Loop, MeshSource
from ..geometry.vectors import format_vector
from .freecad_env import import_freecad
from .shapes import load_shape_file

DEFAULT_DEFLECTION = 0.05   # mm, chordal tolerance for curved B-rep sections


def occ_edge_intersector(plane):
    """intersect(points, edges, distances) computing edge/plane points with OCC."""
    FreeCAD = import_freecad()
    import Part
    surface = Part.Plane(FreeCAD.Vector(*plane.origin), FreeCAD.Vector(*plane.normal))

    def intersect(points, edges, distances):
        vector, segment = FreeCAD.Vector, Part.LineSegment
        # plain floats: numpy scalars make each FreeCAD call several times slower
        starts, ends = points[edges[:, 0]].tolist(), points[edges[:, 1]].tolist()
        out = []
        for k, (start, end) in enumerate(zip(starts, ends)):
            hits, _ = segment(vector(*start), vector(*end)).intersect(surface)
            if not hits:  # OCC found none where the signs say there is one: rounding at an end
                a, b = edges[k]
                t = distances[a] / (distances[a] - distances[b])
                out.append(points[a] + t * (points[b] - points[a]))
            else:
                out.append((hits[0].X, hits[0].Y, hits[0].Z))
        return np.array(out, dtype=float).reshape(-1, 3)
    return intersect


def mesh_source(points, triangles):
    """A mesh ShapeSource with OCC's exact edge/plane intersections."""
    return MeshSource(points, triangles, occ_edge_intersector)


def section_mesh_occ(points, triangles, plane):
    return mesh_source(points, triangles).section(plane)


class BrepSource:
    """A B-rep shape as a ShapeSource, sections discretized within `deflection` mm.

    Discretized contours each interpolate their own chord, so two may be up to
    the deflection off on their planes' common line and still cross.
    """

    def __init__(self, shape, deflection=DEFAULT_DEFLECTION):
        if not (math.isfinite(deflection) and deflection > 0):
            raise WireWBError("the chordal tolerance (deflection) must be a positive number of mm, got %g"
                              % deflection)
        self.shape = shape
        self.deflection = float(deflection)
        self.size = float(shape.BoundBox.DiagonalLength)
        self.crossing_tolerance = 2.0 * self.deflection + 1e-6 * self.size

    def section(self, plane):
        FreeCAD = import_freecad()
        offset = float(np.dot(plane.origin, plane.normal))
        wires = self.shape.slice(FreeCAD.Vector(*plane.normal), offset)
        if not wires:
            bb = self.shape.BoundBox
            raise WireWBError("the plane through %s with normal %s misses the shape (bounding box %s)"
                              % (format_vector(plane.origin), format_vector(plane.normal),
                                 "%.4g..%.4g, %.4g..%.4g, %.4g..%.4g"
                                 % (bb.XMin, bb.XMax, bb.YMin, bb.YMax, bb.ZMin, bb.ZMax)))
        return [Loop(np.array([(p.x, p.y, p.z) for p in wire.discretize(Deflection=self.deflection)]),
                     bool(wire.isClosed())) for wire in wires]

    def notes(self):
        return []


def shape_source(kind, data, deflection=DEFAULT_DEFLECTION):
    """The ShapeSource of a loaded shape ("mesh", (points, triangles)) or ("brep", Part.Shape)."""
    return mesh_source(*data) if kind == "mesh" else BrepSource(data, deflection)


def slice_shape(kind, data, planes, spacing=None, tolerance=None, deflection=DEFAULT_DEFLECTION,
                min_loop_length=None):
    """Slice a loaded shape with planes (geometry.sectioning.slice_source): a SliceResult."""
    return slice_source(shape_source(kind, data, deflection), planes, spacing, tolerance, min_loop_length)


def slice_shape_file(path, planes, spacing=None, **options):
    kind, data = load_shape_file(path)
    return slice_shape(kind, data, planes, spacing, **options)


def source_of(obj, deflection=DEFAULT_DEFLECTION):
    """The ShapeSource of a document object (a mesh is converted to arrays here, once)."""
    from .convert import source_data
    return shape_source(*source_data(obj), deflection)
