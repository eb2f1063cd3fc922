"""FreeCAD shapes in, plain numpy data out: meshes, B-rep solids, files."""
import contextlib
import itertools
import os
import tempfile

import numpy as np

from ..errors import WireWBError
from ..geometry.mesh_files import check_mesh_file, merge_coincident_vertices
from ..limits import check_coordinates
from .freecad_env import import_freecad

MESH_EXTENSIONS = (".obj", ".stl", ".off", ".ply", ".ast", ".bms")   # FreeCAD writes AMF, never reads it
BREP_EXTENSIONS = (".step", ".stp", ".iges", ".igs", ".brep", ".brp")
SHAPE_EXTENSIONS = MESH_EXTENSIONS + BREP_EXTENSIONS + (".fcstd",)


def mesh_arrays(mesh, where="the mesh"):
    """(points (N, 3), triangles (T, 3)) of a Mesh.Mesh, by index topology, coordinates
    bounded and coincident vertices merged (FreeCAD merges them for STL only).

    FreeCAD keeps mesh points in single precision; without a placement its
    binary PLY writer hands them over exactly, about 5 times faster than
    Mesh.Topology at a million triangles.  A placed mesh goes through
    Topology, which applies the placement in double precision.
    """
    if mesh.CountFacets == 0:
        raise WireWBError("the mesh has no triangles")
    arrays = _arrays_by_ply(mesh) if mesh.Placement.isIdentity() else None
    points, triangles = arrays if arrays is not None else topology_arrays(mesh)
    points, triangles = merge_coincident_vertices(check_coordinates(points, where), triangles)
    if not len(triangles):
        raise WireWBError("%s has no triangle with three distinct corners" % where)
    return points, triangles


PLY_HEADER = (b"element vertex %d\nproperty float32 x\nproperty float32 y\nproperty float32 z\n"
              b"element face %d\nproperty list uchar int vertex_index\nend_header\n")
PLY_FACE = np.dtype([("count", "u1"), ("corners", "<i4", (3,))])


def _arrays_by_ply(mesh):
    """mesh_arrays through FreeCAD's binary PLY writer, or None for any other layout."""
    with tempfile.TemporaryDirectory(prefix="wirewb-") as folder:
        path = os.path.join(folder, "mesh.ply")
        mesh.write(path)
        with open(path, "rb") as handle:
            raw = handle.read()
    end = raw.find(b"end_header\n") + len(b"end_header\n")
    points, facets = mesh.CountPoints, mesh.CountFacets
    if not raw[:end].endswith(PLY_HEADER % (points, facets)) or \
            len(raw) != end + 12 * points + PLY_FACE.itemsize * facets:
        return None
    faces = np.frombuffer(raw, dtype=PLY_FACE, count=facets, offset=end + 12 * points)
    if not (faces["count"] == 3).all():
        return None
    return (np.frombuffer(raw, dtype="<f4", count=3 * points, offset=end).reshape(-1, 3).astype(float),
            faces["corners"].astype(np.int64))


def topology_arrays(mesh):
    """mesh_arrays through Mesh.Topology (any mesh, placement applied)."""
    points, facets = mesh.Topology
    if not facets:
        raise WireWBError("the mesh has no triangles")
    # fromiter over the flattened sequences: about twice as fast as building tuples
    flat_points = itertools.chain.from_iterable(points)
    flat_facets = itertools.chain.from_iterable(facets)
    return (np.fromiter(flat_points, float, count=3 * len(points)).reshape(-1, 3),
            np.fromiter(flat_facets, np.int64, count=3 * len(facets)).reshape(-1, 3))


def load_shape_file(path):
    """Read a shape file: returns ("mesh", (points, triangles)) or ("brep", Part.Shape)."""
    if not os.path.isfile(path):
        raise WireWBError("no such file: %s" % path)
    ext = os.path.splitext(path)[1].lower()
    if ext not in SHAPE_EXTENSIONS:
        raise WireWBError("%s: unsupported file type '%s'; use one of %s"
                          % (path, ext, ", ".join(e[1:].upper() for e in SHAPE_EXTENSIONS)))
    import_freecad()
    if ext in MESH_EXTENSIONS:
        return "mesh", mesh_arrays(read_mesh(path), path)
    if ext == ".fcstd":
        return shape_from_document(path)
    import Part
    try:
        shape = Part.read(path)
    except Exception as exc:
        raise WireWBError("%s is not a readable CAD file: %s" % (path, exc)) from None
    return "brep", _check_brep(shape, path)


def read_mesh(path):
    """The Mesh.Mesh of a mesh file, with at least one triangle."""
    import_freecad()
    import Mesh
    check_mesh_file(path)   # FreeCAD hangs on some malformed files
    try:
        mesh = Mesh.Mesh(path)
    except Exception as exc:  # FreeCAD raises bare Exceptions for unreadable files
        raise WireWBError("%s is not a readable mesh: %s" % (path, exc)) from None
    if mesh.CountFacets == 0:
        raise WireWBError("%s is not a mesh: no triangles could be read" % path)
    return mesh


def check_scale(factor):
    if not (np.isfinite(factor) and factor > 0):
        raise WireWBError("--scale must be a positive number, got %g" % factor)
    return float(factor)


def scaled_shape(kind, data, factor):
    """A loaded shape scaled about the origin by `factor` (a new object; 1: the same)."""
    if check_scale(factor) == 1.0:
        return data
    if kind == "mesh":
        points, triangles = data
        return points * factor, triangles
    shape = data.copy()
    shape.scale(factor)
    return shape


def _check_brep(shape, where):
    if shape.isNull() or not shape.Faces:
        raise WireWBError("%s holds no faces to slice" % where)
    return shape


@contextlib.contextmanager
def opened_document(path):
    """A FreeCAD document opened hidden to read from, closed again unchanged."""
    FreeCAD = import_freecad()
    try:
        doc = FreeCAD.openDocument(path, True)   # 'hidden': FreeCAD 0.20 and later
    except Exception as exc:  # FreeCAD raises bare Exceptions for unreadable files
        raise WireWBError("%s is not a readable FreeCAD document: %s" % (path, exc)) from None
    try:
        yield doc
    finally:
        FreeCAD.closeDocument(doc.Name)


def shape_from_document(path):
    """The first mesh or solid/shell of a FreeCAD document, without changing it."""
    with opened_document(path) as doc:
        for obj in doc.Objects:
            if obj.isDerivedFrom("Mesh::Feature") and obj.Mesh.CountFacets:
                return "mesh", mesh_arrays(obj.Mesh)
        for obj in doc.Objects:
            shape = getattr(obj, "Shape", None)
            if shape is not None and not shape.isNull() and (shape.Solids or shape.Shells):
                return "brep", shape.copy()
        raise WireWBError("%s has no mesh, solid or shell to slice" % path)
