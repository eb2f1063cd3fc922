"""Conversions between FreeCAD objects and plain data (placements, polylines, sources)."""
import numpy as np

from ..errors import WireWBError
from ..geometry.structure import Plane
from .freecad_env import import_freecad
from .shapes import mesh_arrays


def placement_plane(placement):
    """The xy plane of a Placement as a Plane (origin, normal)."""
    FreeCAD = import_freecad()
    normal = placement.Rotation.multVec(FreeCAD.Vector(0, 0, 1))
    base = placement.Base
    return Plane((base.x, base.y, base.z), (normal.x, normal.y, normal.z))


def plane_placement(plane):
    """A Placement whose xy plane is the given Plane."""
    FreeCAD = import_freecad()
    rotation = FreeCAD.Rotation(FreeCAD.Vector(0, 0, 1), FreeCAD.Vector(*plane.normal))
    return FreeCAD.Placement(FreeCAD.Vector(*plane.origin), rotation)


def source_data(obj):
    """("mesh", (points, triangles)) or ("brep", shape) for a document object to slice."""
    if obj is None:
        raise WireWBError("no source shape: select a mesh or a solid first")
    if obj.isDerivedFrom("Mesh::Feature"):
        return "mesh", mesh_arrays(obj.Mesh)
    shape = getattr(obj, "Shape", None)
    if shape is None or shape.isNull() or not shape.Faces:
        raise WireWBError("%s is neither a mesh nor a solid or shell: nothing to slice" % obj.Label)
    return "brep", shape


def polyline_wire(points, closed):
    """A Part wire through the points (a loop closes back to its first point)."""
    FreeCAD = import_freecad()
    import Part
    vectors = [FreeCAD.Vector(*p) for p in np.asarray(points, dtype=float)]
    if closed:
        vectors.append(vectors[0])
    return Part.makePolygon(vectors)


def vectors_to_array(vectors):
    return np.array([(v.x, v.y, v.z) for v in vectors], dtype=float).reshape(-1, 3)
